//! Deterministic test scenes, generated as MPIs from a seed.
