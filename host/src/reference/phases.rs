//! The fixed random phases of the layers, as an input to compositing.
//!
//! The product's phases come from the core's counter-based generator (docs/DESIGN.md section 3); the reference
//! takes any [`PhaseSource`], and [`CorePhases`] feeds it exactly the phases the core applies.

use std::f64::consts::TAU;

use rph_core::optics::Colour;

use crate::grid::Plane;
use rph_core::phase::{PHASOR_ENTRIES, RandomPhase, table_entry};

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

/// The core's counter-based phases ([`rph_core::phase::RandomPhase`]) as the reference applies them: the
/// phasor-table angle `2 pi k / 1024` of each pixel's 16-bit index, in f64. These are the phases the core
/// engine composites with, so the reference and the engine (and LAEs trained on either) agree.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct CorePhases {
    generator: RandomPhase,
}

impl CorePhases {
    /// The phases of a seed.
    pub fn new(seed: u64) -> Self {
        CorePhases { generator: RandomPhase::new(seed) }
    }

    /// The phases of a generator (tile-periodic where it has a period).
    pub fn of(generator: RandomPhase) -> Self {
        CorePhases { generator }
    }

    /// The phase of one pixel, radians in [0, 2 pi).
    pub fn pixel(&self, colour: Colour, frame: u32, layer: u32, x: usize, y: usize) -> f64 {
        let index = self.generator.index(colour, frame, layer, x as u32, y as u32);
        table_entry(index) as f64 * (TAU / PHASOR_ENTRIES as f64)
    }
}

impl PhaseSource for CorePhases {
    fn phase(&self, colour: Colour, frame: u32, layer: u32, width: usize, height: usize) -> Plane {
        let key = self.generator.plane_key(colour, frame, layer);
        Plane::from_fn(width, height, |x, y| {
            let (x, y) = self.generator.wrap(x as u32, y as u32);
            table_entry(RandomPhase::index_in(key, x, y)) as f64 * (TAU / PHASOR_ENTRIES as f64)
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn deterministic_uniform_and_distinct_per_plane() {
        let g = CorePhases::new(7);
        let a = g.phase(Colour::Green, 1, 2, 64, 64);
        assert_eq!(a, CorePhases::new(7).phase(Colour::Green, 1, 2, 64, 64));
        assert!(a.data().iter().all(|&p| (0.0..TAU).contains(&p)));
        // Mean of 4096 uniform samples (1024 levels: the discretisation moves the mean by pi / 1024) on [0, 2 pi): pi +- 2 pi / sqrt(12 * 4096) = 0.028 (1 sigma); 5 sigma.
        let mean = a.data().iter().sum::<f64>() / 4096.0;
        assert!((mean - std::f64::consts::PI).abs() < 0.15, "{mean}");
        for other in [
            g.phase(Colour::Red, 1, 2, 64, 64),
            g.phase(Colour::Green, 0, 2, 64, 64),
            g.phase(Colour::Green, 1, 3, 64, 64),
            CorePhases::new(8).phase(Colour::Green, 1, 2, 64, 64),
        ] {
            // Independent planes on 1024 levels agree at 4096 / 1024 = 4 pixels on average; more than 20
            // has Poisson probability below 1e-8.
            let same = a.data().iter().zip(other.data()).filter(|(x, y)| x == y).count();
            assert!(same <= 20, "{same} equal pixels");
        }
        // A tile is the same as the matching part of the full plane.
        assert_eq!(a[(10, 20)], g.pixel(Colour::Green, 1, 2, 10, 20));
    }
}
