//! The fixed random phases of the layers, as an input to compositing.
//!
//! The product's phases come from the core's counter-based generator (DESIGN section 3), written
//! elsewhere; the reference takes any [`PhaseSource`], so it can be fed exactly those phases. For tests and
//! demos, [`SplitMixPhases`] is a simple deterministic host generator. It is *not* the core's generator:
//! LAEs trained against one do not fit the other.

use std::f64::consts::TAU;

use rph_core::optics::Colour;

use crate::grid::Plane;
use crate::rng::{GOLDEN_GAMMA, mix64};

/// The phase plane (radians) of layer `layer` in frame `frame` of a colour, `width` x `height`.
///
/// Any `Fn(Colour, u32, u32, usize, usize) -> Plane` is a source. A plane of another shape is an error
/// where it is used, not a panic.
pub trait PhaseSource {
    /// The phase plane of (colour, frame, layer).
    fn phase(&self, colour: Colour, frame: u32, layer: u32, width: usize, height: usize) -> Plane;
}

impl<F: Fn(Colour, u32, u32, usize, usize) -> Plane> PhaseSource for F {
    fn phase(&self, colour: Colour, frame: u32, layer: u32, width: usize, height: usize) -> Plane {
        self(colour, frame, layer, width, height)
    }
}

/// Uniform phases in [0, 2 pi) from SplitMix64 hashes of (seed, colour, frame, layer, x, y): any pixel
/// can be produced alone, and the same arguments always give the same bits.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct SplitMixPhases {
    /// The seed.
    pub seed: u64,
}

impl SplitMixPhases {
    /// The generator of a seed.
    pub fn new(seed: u64) -> Self {
        SplitMixPhases { seed }
    }

    /// The phase of one pixel, in [0, 2 pi).
    pub fn pixel(&self, colour: Colour, frame: u32, layer: u32, x: usize, y: usize) -> f64 {
        let plane = mix64(
            mix64(self.seed.wrapping_add(GOLDEN_GAMMA))
                ^ ((colour.index() as u64) << 62)
                ^ ((frame as u64) << 31)
                ^ layer as u64,
        );
        let h = mix64(plane ^ mix64(((y as u64) << 32 ^ x as u64).wrapping_add(GOLDEN_GAMMA)));
        // 53 random bits -> [0, 1); times 2 pi rounds below 2 pi (2 pi (1 - 2^-53) is nearer the float
        // below 2 pi), and the guard keeps that a fact rather than an argument.
        let p = (h >> 11) as f64 * (1.0 / (1u64 << 53) as f64) * TAU;
        if p < TAU { p } else { 0.0 }
    }
}

impl PhaseSource for SplitMixPhases {
    fn phase(&self, colour: Colour, frame: u32, layer: u32, width: usize, height: usize) -> Plane {
        Plane::from_fn(width, height, |x, y| self.pixel(colour, frame, layer, x, y))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn deterministic_uniform_and_distinct_per_plane() {
        let g = SplitMixPhases::new(7);
        let a = g.phase(Colour::Green, 1, 2, 64, 64);
        assert_eq!(a, SplitMixPhases::new(7).phase(Colour::Green, 1, 2, 64, 64));
        assert!(a.data().iter().all(|&p| (0.0..TAU).contains(&p)));
        // Mean of 4096 uniform samples on [0, 2 pi): pi +- 2 pi / sqrt(12 * 4096) = 0.028 (1 sigma); 5 sigma.
        let mean = a.data().iter().sum::<f64>() / 4096.0;
        assert!((mean - std::f64::consts::PI).abs() < 0.15, "{mean}");
        for other in [
            g.phase(Colour::Red, 1, 2, 64, 64),
            g.phase(Colour::Green, 0, 2, 64, 64),
            g.phase(Colour::Green, 1, 3, 64, 64),
            SplitMixPhases::new(8).phase(Colour::Green, 1, 2, 64, 64),
        ] {
            let same = a.data().iter().zip(other.data()).filter(|(x, y)| x == y).count();
            assert_eq!(same, 0);
        }
        // A tile is the same as the matching part of the full plane.
        assert_eq!(a[(10, 20)], g.pixel(Colour::Green, 1, 2, 10, 20));
    }
}
