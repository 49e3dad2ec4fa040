//! Counter-based random phase: the fixed phase of every (seed, colour, frame, layer, x, y).
//!
//! Each phase is a pure function of its coordinates ([`RandomPhase::index`]), so a tile of any size at any
//! offset is bit-identical to the same region of a whole frame, and nothing is stored (docs/DESIGN.md section 3).
//! With a [`Period`] each plane is one random tile repeated over the frame (counters taken modulo the
//! period), which lets one tile of encoder parameters serve every copy (docs/DESIGN.md section 3).
//! Phases are 16-bit indices (2^16 steps per turn); [`PhasorTable`] turns an index into a unit phasor
//! without calling `sin`/`cos` per pixel.

mod hash;
mod table;

pub use hash::{GAMMA, Period, PhaseError, RandomPhase, mix64};
pub use table::{PHASOR_BITS, PHASOR_ENTRIES, PhasorTable, index_to_radians, table_entry};

#[cfg(test)]
mod tests;
