//! Random: the training distribution.
//!
//! A random number of shapes (4 to 23): discs, rectangles and convex polygons of random size, colour
//! and texture, each on a random layer, so a varying number of layers is occupied and nearer shapes
//! occlude farther ones. Half of the scenes also get an opaque textured backdrop on layer 0. Edges are
//! antialiased (fractional alpha), and a quarter of the shapes are semi-transparent.

use rph_core::optics::Optics;

use super::paint::{Rgb, Shape, shade, texture};
use super::{Layers, SceneParams};
use crate::mpi::{Mpi, MpiError};
use crate::rng::SplitMix64;

/// The random scene.
pub fn random(params: &SceneParams, optics: &Optics) -> Result<Mpi, MpiError> {
    random_dense(params, optics, 1.0)
}

/// The random scene with `density` times as many shapes (rounded; at least 1): training data in which
/// every layer is covered more often, so each layer's per-pixel LAE parameters get a gradient in more steps.
/// `density = 1` is [`random`] exactly (the same draws in the same order); a non-finite or non-positive
/// density counts as 1.
pub fn random_dense(params: &SceneParams, optics: &Optics, density: f64) -> Result<Mpi, MpiError> {
    let density = if density.is_finite() && density > 0.0 { density.min(64.0) } else { 1.0 };
    let mut rng = SplitMix64::new(params.seed);
    let mut layers = Layers::new(params, optics);
    let n = layers.count();
    let (w, h) = (params.width as f64, params.height as f64);
    let s = w.min(h).max(1.0);
    if rng.chance(0.5) {
        let (seed, scale) = (rng.next_u64(), s * rng.range(0.02, 0.2));
        let c: Rgb = [rng.range(0.05, 0.6) as f32, rng.range(0.05, 0.6) as f32, rng.range(0.05, 0.6) as f32];
        layers.at(0).paint(|_| 1.0, |p| shade(c, texture::noise(p, scale, seed), 0.3));
    }
    let shapes = (((4 + rng.below(20)) as f64 * density).round() as usize).max(1);
    for _ in 0..shapes {
        let layer = rng.below(n);
        let c = [rng.range(0.0, w), rng.range(0.0, h)];
        let r = s * rng.range(0.04, 0.25);
        let shape = match rng.below(3) {
            0 => Shape::Disc(c, r),
            1 => {
                let (hw, hh) = (r * rng.range(0.3, 1.5), r * rng.range(0.3, 1.5));
                Shape::Rect([c[0] - hw, c[1] - hh], [c[0] + hw, c[1] + hh])
            }
            _ => {
                // A convex polygon: 3 to 8 points on a circle at sorted random angles.
                let k = 3 + rng.below(6);
                let mut angles: Vec<f64> = (0..k).map(|_| rng.range(0.0, std::f64::consts::TAU)).collect();
                angles.sort_by(f64::total_cmp);
                Shape::Polygon(angles.iter().map(|a| [c[0] + r * a.cos(), c[1] + r * a.sin()]).collect())
            }
        };
        let colour: Rgb = [rng.next_f64() as f32, rng.next_f64() as f32, rng.next_f64() as f32];
        let opacity = if rng.chance(0.25) { rng.range(0.3, 0.9) as f32 } else { 1.0 };
        let (kind, period, angle, seed) =
            (rng.below(4), s * rng.range(0.01, 0.08), rng.range(0.0, 3.2), rng.next_u64());
        layers.at(layer).paint_in(
            shape.bounds(),
            |p| shape.coverage(p) * opacity,
            |p| {
                let t = match kind {
                    0 => 1.0,
                    1 => texture::stripes(p, period, angle, 0.0),
                    2 => texture::checker(p, period, 0.3),
                    _ => texture::noise(p, period, seed),
                };
                shade(colour, t, 0.2)
            },
        );
    }
    layers.into_mpi(optics)
}
