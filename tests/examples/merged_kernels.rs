//! How a merged kernel (one step over `m` empty gaps) compares with chaining the per-gap kernel `m` times,
//! both against the exact transfer function of the `m` gaps, in the frequency domain (a white, in-band
//! random field sees exactly these numbers as its relative L2 error). The numbers go into
//! docs/ACCURACY.md ("Merged kernels").
//!
//! Run: `cargo run --release -p rph-tests --example merged_kernels`

use num_complex::Complex64;
use rph_core::kernel::{Design, Kernel, KernelSpec};
use rph_core::optics::{Colour, Optics};

/// The exact transfer function of a hop over `z`, at frequency `(ux, uy)` in fractions of Nyquist
/// (written here from docs/DESIGN.md section 3, independently of the kernel designer); 0 outside the circle.
fn exact(z: f64, wavelength: f64, pitch: f64, ux: f64, uy: f64) -> Complex64 {
    let (fx, fy) = (ux / (2.0 * pitch), uy / (2.0 * pitch));
    let s2 = wavelength * wavelength * (fx * fx + fy * fy);
    if s2 >= 1.0 {
        return Complex64::new(0.0, 0.0);
    }
    let phase = std::f64::consts::TAU * z / wavelength * (1.0 - s2).sqrt();
    Complex64::from_polar(1.0, phase)
}

/// Relative RMS error of `approx` against `truth` over the square `|ux|, |uy| <= band` (a 2-D sample grid).
fn rel_error(band: f64, truth: impl Fn(f64, f64) -> Complex64, approx: impl Fn(f64, f64) -> Complex64) -> f64 {
    let n = 121;
    let (mut num, mut den) = (0.0, 0.0);
    for i in 0..n {
        for j in 0..n {
            let ux = band * (2.0 * i as f64 / (n - 1) as f64 - 1.0);
            let uy = band * (2.0 * j as f64 / (n - 1) as f64 - 1.0);
            let t = truth(ux, uy);
            num += (approx(ux, uy) - t).norm_sqr();
            den += t.norm_sqr();
        }
    }
    (num / den).sqrt()
}

fn main() {
    let optics = Optics::default();
    let pitch = optics.pitch();
    let gaps: Vec<f64> = optics.layers().skip(1).map(|l| l.gap_before_m).collect();
    println!(
        "gaps {:.4}..{:.4} mm; errors against the exact transfer function of the m gaps (relative RMS over |u| <= band)",
        gaps.iter().cloned().fold(f64::INFINITY, f64::min) * 1e3,
        gaps.iter().cloned().fold(0.0, f64::max) * 1e3
    );
    for colour in Colour::ALL {
        let wl = optics.wavelength(colour);
        for k in [9u32, 11, 13] {
            let spec =
                KernelSpec { k, design: Design::BandFit, separable: true, ..KernelSpec::recommended(0.0, wl, pitch) };
            let one = Kernel::design(&KernelSpec { gap_m: gaps[0], ..spec }).expect("gap kernel");
            for m in 1..=8u32 {
                let z = gaps[0] * m as f64;
                let merged = Kernel::merged(&optics, colour, 0, m, &spec).expect("merged kernel");
                let chained = |ux: f64, uy: f64| one.response(ux, uy).powu(m);
                let truth = |ux: f64, uy: f64| exact(z, wl, pitch, ux, uy);
                let e = |band: f64| {
                    (rel_error(band, truth, chained), rel_error(band, truth, |ux, uy| merged.response(ux, uy)))
                };
                let (c8, m8) = e(0.8);
                let (c1, m1) = e(1.0);
                println!(
                    "{:>5} K {k:2} m {m}: z {:.3} mm | band 0.8: chained {c8:.2e} merged {m8:.2e} | full square: chained {c1:.2e} merged {m1:.2e}",
                    colour.name(),
                    z * 1e3
                );
            }
        }
    }
}
