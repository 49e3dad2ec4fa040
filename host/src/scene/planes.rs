//! Planes: a few textured planes, each on its own layer and each covering part of the view.
//!
//! Four planes (fewer with fewer layers) sit on layers spread from far to near. Each carries one
//! texture (stripes, checker, noise, rings; the order and every period, angle and colour from the
//! seed) on a rectangle covering roughly a third to a half of the frame, so they overlap pairwise and
//! every plane is partly visible. The planes are opaque inside their rectangles.

use rph_core::optics::Optics;

use super::paint::{Rgb, Shape, shade, texture};
use super::{Layers, SceneParams, spread};
use crate::mpi::{Mpi, MpiError};
use crate::rng::SplitMix64;

/// The textures, in their unshuffled order.
const TEXTURES: usize = 4;

/// The planes scene.
pub fn planes(params: &SceneParams, optics: &Optics) -> Result<Mpi, MpiError> {
    let mut rng = SplitMix64::new(params.seed);
    let mut layers = Layers::new(params, optics);
    let n = (optics.layer_count() as usize).min(4);
    let (w, h) = (params.width as f64, params.height as f64);
    let s = w.min(h).max(1.0);
    let mut order: Vec<usize> = (0..TEXTURES).collect();
    for i in (1..order.len()).rev() {
        order.swap(i, rng.below(i + 1));
    }
    // Rectangles anchored at the four quadrants, far plane top-left, so that they overlap pairwise.
    let anchors = [[0.05, 0.05], [0.4, 0.1], [0.1, 0.45], [0.45, 0.4]];
    for (k, &layer) in spread(0, optics.layer_count() as usize, n).iter().enumerate() {
        let [ax, ay] = anchors[k];
        let x0 = w * (ax + rng.range(-0.03, 0.03));
        let y0 = h * (ay + rng.range(-0.03, 0.03));
        let rect = Shape::Rect([x0, y0], [x0 + w * rng.range(0.45, 0.55), y0 + h * rng.range(0.45, 0.55)]);
        let colour: Rgb = [rng.range(0.2, 1.0) as f32, rng.range(0.2, 1.0) as f32, rng.range(0.2, 1.0) as f32];
        let period = s * rng.range(0.03, 0.08);
        let angle = rng.range(0.0, std::f64::consts::PI);
        let seed = rng.next_u64();
        let centre = [x0 + w * 0.25, y0 + h * 0.25];
        let kind = order[k];
        layers.at(layer).shape(&rect, |p| {
            let t = match kind {
                0 => texture::stripes(p, period, angle, 0.0),
                1 => texture::checker(p, period, 0.25),
                2 => texture::noise(p, period * 0.5, seed),
                _ => {
                    let r = (p[0] - centre[0]).hypot(p[1] - centre[1]);
                    texture::stripes([r, 0.0], period, 0.0, 0.0)
                }
            };
            shade(colour, t, 0.15)
        });
    }
    layers.into_mpi(optics)
}
