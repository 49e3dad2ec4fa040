//! Pillars: the occlusion and parallax test.
//!
//! A textured wall fills layer 0 (0 D, far). Nine pillars stand in three depth rows of three: the back
//! row is farthest (lowest diopter), the front row nearest. Each row is shifted sideways against the
//! one behind it by less than the pillars' half-widths, so in the centre view every front pillar hides
//! part of the one behind it, and moving the pupil reveals or hides more of it. Pillars sit on nine
//! distinct layers spread over layers 1..N-1 when the optics has at least ten layers (fewer layers are
//! shared), each a distinct hue, shaded like a lit cylinder.

use rph_core::optics::Optics;

use super::paint::{Shape, hue, shade, texture};
use super::{Layers, SceneParams, spread};
use crate::mpi::{Mpi, MpiError};
use crate::rng::SplitMix64;

/// Where pillar `k` (row `k / 3`, 0 = back; column `k % 3`) stands: its rectangle, in pixels.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pillar {
    /// Layer index.
    pub layer: usize,
    /// Left, top, right, bottom, pixels.
    pub rect: [f64; 4],
}

/// The nine pillars' layers and rectangles (back row first), as [`pillars`] draws them.
pub fn layout(params: &SceneParams, optics: &Optics) -> Vec<Pillar> {
    let mut rng = SplitMix64::new(params.seed).fork(1);
    let (w, h) = (params.width as f64, params.height as f64);
    let layers = spread(1, optics.layer_count() as usize, 9);
    (0..9)
        .map(|k| {
            let (row, col) = ((k / 3) as f64, (k % 3) as f64);
            let cx = w * (0.2 + 0.3 * col + 0.07 * (row - 1.0) + rng.range(-0.01, 0.01));
            let half = w * (0.045 + 0.0125 * row);
            let top = h * (0.12 + rng.range(-0.04, 0.04) - 0.03 * row);
            let bottom = h * (0.72 + 0.1 * row);
            Pillar { layer: layers[k], rect: [cx - half, top, cx + half, bottom] }
        })
        .collect()
}

/// The pillars scene.
pub fn pillars(params: &SceneParams, optics: &Optics) -> Result<Mpi, MpiError> {
    let mut rng = SplitMix64::new(params.seed);
    let mut layers = Layers::new(params, optics);
    let s = params.width.min(params.height).max(1) as f64;
    let wall_seed = rng.next_u64();
    let cell = s * rng.range(0.06, 0.1);
    let tint = [rng.range(0.3, 0.5) as f32, rng.range(0.3, 0.5) as f32, rng.range(0.4, 0.6) as f32];
    layers.at(0).paint(
        |_| 1.0,
        |p| {
            let t = 0.5 * texture::checker(p, cell, 0.6) + 0.5 * texture::noise(p, s * 0.05, wall_seed);
            shade(tint, t, 0.2)
        },
    );
    let hue0 = rng.next_f64();
    for (k, pillar) in layout(params, optics).into_iter().enumerate() {
        let colour = hue(hue0 + k as f64 / 9.0);
        let [x0, y0, x1, y1] = pillar.rect;
        let radius = (x1 - x0) * 0.25;
        let grain = rng.next_u64();
        let shape = Shape::RoundRect([x0, y0], [x1, y1], radius);
        layers.at(pillar.layer).shape(&shape, |p| {
            // Cylinder shading: brightest a third of the way across, plus a fine grain.
            let u = ((p[0] - x0) / (x1 - x0)).clamp(0.0, 1.0);
            let light = (std::f64::consts::PI * (u - 0.33)).cos().max(0.0) as f32;
            shade(colour, 0.8 * light + 0.2 * texture::noise(p, s * 0.01, grain), 0.15)
        });
    }
    layers.into_mpi(optics)
}
