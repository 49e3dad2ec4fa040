//! Chart: resolution and defocus targets at three depths.
//!
//! Three opaque dark panels side by side: the far one (layer 0) on the left, the middle one (layer
//! N/2) in the centre, the near one (layer N-1) on the right (with fewer than three layers, panels
//! share layers). Each panel carries bar groups of three white bars, vertical and horizontal, with
//! periods halving from an eighth of the panel width down to 2 pixels (the Nyquist limit), and a
//! 36-spoke Siemens star whose centre, where spokes are finer than a pixel, is grey. Focusing on one
//! panel shows the others blurred by their defocus. The chart is the same for every seed.

use rph_core::optics::Optics;

use super::paint::{Canvas, Rgb, Shape};
use super::{Layers, SceneParams};
use crate::mpi::{Mpi, MpiError};

const WHITE: Rgb = [1.0, 1.0, 1.0];
const PANEL: Rgb = [0.02, 0.02, 0.02];
/// Spokes of the Siemens star (white sectors).
pub const SPOKES: usize = 36;

/// Bar periods (pixels) for a panel `panel_w` pixels wide: from `panel_w / 8` halving down to 2.
pub fn periods(panel_w: f64) -> Vec<f64> {
    let mut p = (panel_w / 8.0).floor().max(2.0);
    let mut v = Vec::new();
    while p >= 2.0 && v.len() < 12 {
        v.push(p);
        p = (p / 2.0).floor();
    }
    v
}

/// Antialiased coverage of the Siemens star's white sectors at `p`.
fn star(p: [f64; 2], c: [f64; 2], radius: f64) -> f32 {
    let (dx, dy) = (p[0] - c[0], p[1] - c[1]);
    let r = dx.hypot(dy);
    let outside = (0.5 - (r - radius)).clamp(0.0, 1.0) as f32;
    let sector = std::f64::consts::PI / SPOKES as f64;
    // Inside the radius where a sector is narrower than a pixel the pattern is unresolvable: mean grey.
    if r * sector < 1.0 {
        return 0.5 * outside;
    }
    let a = dy.atan2(dx).rem_euclid(std::f64::consts::TAU);
    let k = (a / sector).floor();
    let inside = (k as i64).rem_euclid(2) == 0;
    let edge = r * (a - k * sector).min((k + 1.0) * sector - a);
    let cov = if inside { 0.5 + edge } else { 0.5 - edge };
    cov.clamp(0.0, 1.0) as f32 * outside
}

fn panel(canvas: &mut Canvas, x0: f64, y0: f64, pw: f64, ph: f64) {
    canvas.shape(&Shape::Rect([x0, y0], [x0 + pw, y0 + ph]), |_| PANEL);
    let margin = (pw * 0.05).max(1.0);
    let mut x = x0 + margin;
    let bar_len = ph * 0.3;
    for period in periods(pw) {
        let bar = period / 2.0;
        // Three vertical bars, then three horizontal ones below them.
        for i in 0..3 {
            let bx = x + i as f64 * period;
            canvas.shape(&Shape::Rect([bx, y0 + margin], [bx + bar, y0 + margin + bar_len]), |_| WHITE);
            let by = y0 + 2.0 * margin + bar_len + i as f64 * period;
            canvas.shape(&Shape::Rect([x, by], [x + 3.0 * period - bar, by + bar]), |_| WHITE);
        }
        x += 3.0 * period + margin;
        if x > x0 + pw - margin {
            break;
        }
    }
    let radius = (pw.min(ph * 0.45) * 0.4).max(1.0);
    let c = [x0 + pw / 2.0, y0 + ph - margin - radius];
    let bounds = [c[0] - radius - 1.0, c[1] - radius - 1.0, c[0] + radius + 1.0, c[1] + radius + 1.0];
    canvas.paint_in(bounds, |p| star(p, c, radius), |_| WHITE);
}

/// The chart scene (seed-independent).
pub fn chart(params: &SceneParams, optics: &Optics) -> Result<Mpi, MpiError> {
    let mut layers = Layers::new(params, optics);
    let n = layers.count();
    let (w, h) = (params.width as f64, params.height as f64);
    let pw = w / 3.0;
    for (k, layer) in [0, n / 2, n.saturating_sub(1)].into_iter().enumerate() {
        panel(layers.at(layer), k as f64 * pw + pw * 0.02, h * 0.05, pw * 0.96, h * 0.9);
    }
    layers.into_mpi(optics)
}
