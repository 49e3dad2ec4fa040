//! Float64 reference optics: the yardstick every fast path is measured against.
