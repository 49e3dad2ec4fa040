//! What an LAE learned, as pictures and one number pair: `s` and `b` of a frame, a validation scene's
//! reconstruction and error with and without the LAE, and the split of the error energy into a smooth part
//! (contrast, vignetting, colour balance: what a per-pixel gain and bias can cancel in every scene) and a
//! fine part (speckle grains and edges, which depend on the scene and the phases together).

use std::path::Path;

use super::TrainError;
use crate::failed::Context;
use serde::Serialize;

use crate::grid::{Grid, Plane};
use crate::io::image::{Encoding, write_rgb8};

/// Box radius of the smooth part: 9 x 9 px averages some 20 speckle grains at 256 x 160 (a grain is about
/// `lambda z / (N p)` = 1.7 x 2.9 px at 520 nm, 95 mm, 10.8 um), so speckle survives in it at ~1/20 of
/// its energy while contrast and vignetting, smooth over tens of pixels, pass whole.
pub const SMOOTH_RADIUS: usize = 4;

/// Error energy of one reconstruction after the least-squares scale, split by a box low-pass.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct ErrorSplit {
    /// PSNR (dB, peak 1) of the whole error.
    pub total_db: f64,
    /// PSNR if only the smooth part of the error were left.
    pub smooth_db: f64,
    /// PSNR if only the fine part were left.
    pub fine_db: f64,
}

fn box_blur(v: &[f64], w: usize, h: usize, r: usize) -> Vec<f64> {
    let pass = |src: &[f64], horizontal: bool| -> Vec<f64> {
        let mut out = vec![0.0; w * h];
        for y in 0..h {
            for x in 0..w {
                let (c, n) = if horizontal { (x, w) } else { (y, h) };
                let (a, b) = (c.saturating_sub(r), (c + r).min(n - 1));
                let sum: f64 = (a..=b).map(|k| if horizontal { src[y * w + k] } else { src[k * w + x] }).sum();
                out[y * w + x] = sum / (b - a + 1) as f64;
            }
        }
        out
    };
    pass(&pass(v, true), false)
}

/// `k recon - target` with the least-squares `k` (as `psnr_least_squares`).
pub fn scaled_error(recon: &[f64], target: &[f64]) -> Vec<f64> {
    let (rt, rr) = recon.iter().zip(target).fold((0.0, 0.0), |(a, b), (&r, &t)| (a + r * t, b + r * r));
    let k = if rr > 0.0 && (rt / rr).is_finite() { rt / rr } else { 0.0 };
    recon.iter().zip(target).map(|(&r, &t)| k * r - t).collect()
}

fn db(energy: f64, n: usize) -> f64 {
    let mse = energy / n.max(1) as f64;
    if mse > 0.0 { (10.0 * (1.0 / mse).log10()).min(100.0) } else { 100.0 }
}

/// The smooth / fine split of `recon`'s error against `target` (`w x h`).
pub fn split_error(recon: &[f64], target: &[f64], w: usize, h: usize) -> ErrorSplit {
    let e = scaled_error(recon, target);
    let smooth = box_blur(&e, w, h, SMOOTH_RADIUS);
    let total: f64 = e.iter().map(|v| v * v).sum();
    let s: f64 = smooth.iter().map(|v| v * v).sum();
    let f: f64 = e.iter().zip(&smooth).map(|(a, b)| (a - b) * (a - b)).sum();
    ErrorSplit { total_db: db(total, e.len()), smooth_db: db(s, e.len()), fine_db: db(f, e.len()) }
}

/// The intensity point-spread function of the SLM aperture along one axis, sampled at the pixels: a
/// point at distance `z` seen through an aperture of `n` pixels of pitch `p` has the coherent PSF
/// `sinc(n p x / (lambda z))`, so `|PSF|^2` at pixel offset `d` is `sinc^2(d n p^2 / (lambda z))`
/// (normalised sinc), truncated at +-`radius` and normalised to sum 1.
pub fn aperture_psf(n: usize, pitch_m: f64, wavelength_m: f64, z_m: f64, radius: usize) -> Vec<f64> {
    let k = n as f64 * pitch_m * pitch_m / (wavelength_m * z_m);
    let sinc2 =
        |u: f64| if u == 0.0 { 1.0 } else { ((std::f64::consts::PI * u).sin() / (std::f64::consts::PI * u)).powi(2) };
    let v: Vec<f64> = (0..=2 * radius).map(|i| sinc2((i as f64 - radius as f64) * k)).collect();
    let s: f64 = v.iter().sum();
    v.into_iter().map(|x| x / s).collect()
}

/// `target` blurred by the separable intensity PSF `(kx, ky)` (odd lengths), zero outside the frame: what
/// random-phase frames average to as T grows when amplitude discard adds no error of its own, since
/// random phases make the pixels' fields add in intensity. It shows how much of the error is resolution
/// that the SLM aperture cannot carry at this frame size, which no LAE of the phases can buy back.
pub fn incoherent_blur(target: &[f64], w: usize, h: usize, kx: &[f64], ky: &[f64]) -> Vec<f64> {
    let rows = blur_axis(target, w, h, kx, Axis::X);
    blur_axis(&rows, w, h, ky, Axis::Y)
}

#[derive(Clone, Copy)]
enum Axis {
    X,
    Y,
}

/// One pass of [`incoherent_blur`]: `src` convolved with the centred odd kernel `k` along `axis`, zero
/// outside the frame.
fn blur_axis(src: &[f64], w: usize, h: usize, k: &[f64], axis: Axis) -> Vec<f64> {
    let r = k.len() / 2;
    let (len, step) = match axis {
        Axis::X => (w, 1),
        Axis::Y => (h, w),
    };
    let mut out = vec![0.0; w * h];
    for y in 0..h {
        for x in 0..w {
            let at = match axis {
                Axis::X => x,
                Axis::Y => y,
            };
            let base = y * w + x - at * step;
            out[y * w + x] = k
                .iter()
                .enumerate()
                .filter_map(|(i, k)| (at + i).checked_sub(r).filter(|&c| c < len).map(|c| k * src[base + c * step]))
                .sum();
        }
    }
    out
}

/// One tile of a picture sheet: a plane mapped linearly from `[lo, hi]` to grey.
pub struct Tile<'a> {
    /// `w * h` values.
    pub values: &'a [f64],
    /// Value shown black.
    pub lo: f64,
    /// Value shown white.
    pub hi: f64,
}

/// The `lo, hi` that show `v` without its outer 0.5 % (robust to a few extreme pixels).
pub fn robust_range(v: &[f64]) -> (f64, f64) {
    let mut s: Vec<f64> = v.iter().copied().filter(|x| x.is_finite()).collect();
    if s.is_empty() {
        return (0.0, 1.0);
    }
    s.sort_by(f64::total_cmp);
    let at = |q: f64| s[((s.len() - 1) as f64 * q).round() as usize];
    let (lo, hi) = (at(0.005), at(0.995));
    if hi > lo { (lo, hi) } else { (lo, lo + 1.0) }
}

/// Writes tiles of `w x h` in rows of `columns`, 4 px apart, as one grey PNG (values written as display
/// values, not sRGB-encoded, so the grey level is proportional to the value).
pub fn write_sheet(path: &Path, tiles: &[Tile], w: usize, h: usize, columns: usize) -> Result<(), TrainError> {
    let gap = 4;
    let rows = tiles.len().div_ceil(columns.max(1));
    let (sw, sh) = (columns * (w + gap) - gap, rows * (h + gap) - gap);
    let mut sheet = vec![1.0f32; sw * sh];
    for (i, t) in tiles.iter().enumerate() {
        let (ox, oy) = ((i % columns) * (w + gap), (i / columns) * (h + gap));
        for y in 0..h {
            for x in 0..w {
                let v = ((t.values[y * w + x] - t.lo) / (t.hi - t.lo)).clamp(0.0, 1.0);
                sheet[(oy + y) * sw + ox + x] = if v.is_finite() { v as f32 } else { 0.0 };
            }
        }
    }
    let g = Grid::from_vec(sw, sh, sheet).context("the picture sheet")?;
    write_rgb8(path, [&g, &g, &g], Encoding::Encoded).with_context(|| format!("writing {}", path.display()))?;
    Ok(())
}

/// A plane from a `w * h` vector (for the metrics).
pub fn plane(w: usize, h: usize, v: Vec<f64>) -> Result<Plane, TrainError> {
    Ok(Plane::from_vec(w, h, v).context("a plane of the run's size")?)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn split_separates_a_smooth_ramp_from_a_checkerboard() {
        let (w, h) = (64, 40);
        let target = vec![0.5; w * h];
        // A ramp error is smooth: its fine part is only the box's edge effect, far below the smooth part.
        let ramp: Vec<f64> = (0..w * h).map(|i| 0.5 + 0.05 * ((i % w) as f64 / w as f64 - 0.5)).collect();
        let s = split_error(&ramp, &target, w, h);
        assert!(s.smooth_db + 10.0 < s.fine_db, "{s:?}");
        // A 0.5 +- 0.05 checkerboard against 0.5: k = 0.25 / 0.2525, so the error is +0.04455 / -0.05446,
        // mse 0.002475 (26.06 dB). Its mean (-0.00495, mse 2.45e-5: 46.1 dB) is the smooth part; the box
        // keeps 1/81 of the alternating rest (same sign; more at the edges), so the fine part is that rest times
        // (80/81)^2: 26.11 + 0.11 = 26.22 dB.
        let cb: Vec<f64> = (0..w * h).map(|i| 0.5 + if (i % w + i / w) % 2 == 0 { 0.05 } else { -0.05 }).collect();
        let c = split_error(&cb, &target, w, h);
        assert!((c.total_db - 26.06).abs() < 0.01, "{c:?}");
        assert!((c.fine_db - 26.22).abs() < 0.05 && (c.smooth_db - 46.1).abs() < 1.0, "{c:?}");
    }

    #[test]
    fn aperture_psf_has_its_zeros_at_lambda_z_over_the_aperture() {
        // n p^2 / (lambda z) = 1/2 exactly (n = 100, p = 1e-5, lambda z = 2e-8): zeros at even offsets.
        let k = aperture_psf(100, 1e-5, 5e-7, 0.04, 8);
        assert_eq!(k.len(), 17);
        assert!((k.iter().sum::<f64>() - 1.0).abs() < 1e-12);
        for d in [2usize, 4, 6, 8] {
            assert!(k[8 + d] < 1e-30 && k[8 - d] < 1e-30, "{d}: {}", k[8 + d]);
        }
        // Offset 1: sinc^2(1/2) = 4 / pi^2 relative to the centre.
        assert!((k[9] / k[8] - 4.0 / std::f64::consts::PI.powi(2)).abs() < 1e-12);
        // The blur keeps a constant image's interior and halves nothing at the centre of a large frame.
        let (w, h) = (40, 30);
        let b = incoherent_blur(&vec![1.0; w * h], w, h, &k, &k);
        assert!((b[15 * w + 20] - 1.0).abs() < 1e-12 && b[0] < 0.9, "{} {}", b[15 * w + 20], b[0]);
    }
}
