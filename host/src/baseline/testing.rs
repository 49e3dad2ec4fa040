//! The small problem the baselines' tests start from.

use rph_core::optics::{Optics, OpticsParams};

use crate::grid::Plane;
use crate::reference::asm::AsmPropagator;
use crate::rng::SplitMix64;

/// The default optics cut to `w x h`, a propagator, and a uniformly random phase in [0, 2 pi) from
/// `seed`; the generator is returned for the test's own targets.
pub fn random_start(w: usize, h: usize, seed: u64) -> (Optics, AsmPropagator, SplitMix64, Plane) {
    let optics = OpticsParams { width: w as u32, height: h as u32, ..OpticsParams::default() }.validate().unwrap();
    let mut rng = SplitMix64::new(seed);
    let phase = Plane::from_fn(w, h, |_, _| rng.range(0.0, std::f64::consts::TAU));
    (optics, AsmPropagator::new(), rng, phase)
}
