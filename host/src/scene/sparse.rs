//! Sparse: the skipping benchmark's scene. Three layers of the nearer half (the middle layer, one
//! between, the nearest) each carry a few textured discs covering about 10 % of that layer's pixels;
//! every other layer is transparent.
//!
//! Most pixel-layers are empty, the field is zero until the middle layer (so the gaps before it need no
//! step) and most rows of each occupied layer are transparent: the scene where skipping pays. `rph
//! bench` runs it next to a dense one.

use rph_core::optics::Optics;

use super::paint::{Rgb, Shape, shade, texture};
use super::{Layers, SceneParams, spread};
use crate::mpi::{Mpi, MpiError};
use crate::rng::SplitMix64;

/// Fraction of a layer's pixels the discs cover (before they overlap one another).
pub const COVERAGE: f64 = 0.10;
/// Discs per occupied layer.
const DISCS: usize = 3;

/// The sparse scene.
pub fn sparse(params: &SceneParams, optics: &Optics) -> Result<Mpi, MpiError> {
    let mut rng = SplitMix64::new(params.seed).fork(7);
    let mut layers = Layers::new(params, optics);
    let (w, h) = (params.width as f64, params.height as f64);
    // DISCS discs of radius r cover DISCS pi r^2 = COVERAGE w h.
    let r = (COVERAGE * w * h / (DISCS as f64 * std::f64::consts::PI)).sqrt();
    let n = optics.layer_count() as usize;
    for layer in spread(n / 2, n, 3) {
        for _ in 0..DISCS {
            let c = [rng.range(r, (w - r).max(r)), rng.range(r, (h - r).max(r))];
            let colour: Rgb = [rng.range(0.2, 1.0) as f32, rng.range(0.2, 1.0) as f32, rng.range(0.2, 1.0) as f32];
            let (period, seed) = (r * rng.range(0.1, 0.3), rng.next_u64());
            layers.at(layer).shape(&Shape::Disc(c, r), |p| shade(colour, texture::noise(p, period, seed), 0.3));
        }
    }
    layers.into_mpi(optics)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rph_core::optics::OpticsParams;

    /// Three layers are occupied, each covering 10 % of its pixels less the discs' overlap (at most
    /// the full 10 %, and with three discs of this size at least about half of it).
    #[test]
    fn three_layers_about_ten_percent() {
        let optics = OpticsParams { width: 320, height: 200, ..OpticsParams::default() }.validate().unwrap();
        let mpi = sparse(&SceneParams::for_optics(3, &optics), &optics).unwrap();
        let occupied: Vec<f64> = mpi
            .layers()
            .iter()
            .filter(|l| !l.is_empty())
            .map(|l| l.alpha.data().iter().map(|&a| a as f64).sum::<f64>() / l.alpha.len() as f64)
            .collect();
        assert_eq!(occupied.len(), 3, "{occupied:?}");
        for c in occupied {
            assert!((0.05..=COVERAGE + 0.005).contains(&c), "coverage {c}");
        }
    }
}
