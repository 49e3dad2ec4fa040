//! A float64 version of the core's C-RSD compositing (same kernels, same phases, same zero boundary), to
//! measure the core pipeline's arithmetic against.

use num_complex::{Complex32, Complex64};
use rph_core::kernel::Kernel;
use rph_core::optics::{Colour, Optics};
use rph_host::mpi::Mpi;
use rph_host::reference::phases::CorePhases;

/// One 2-D C-RSD step in f64 with zero outside the frame: `out(x, y) = sum tap(dx, dy) in(x - dx, y - dy)`.
pub fn step_f64(kernel: &Kernel, input: &[Complex64], w: usize, h: usize) -> Vec<Complex64> {
    let r = kernel.r() as i64;
    let mut out = vec![Complex64::new(0.0, 0.0); w * h];
    for y in 0..h as i64 {
        for x in 0..w as i64 {
            let mut acc = Complex64::new(0.0, 0.0);
            for dy in -r..=r {
                let yy = y - dy;
                if yy < 0 || yy >= h as i64 {
                    continue;
                }
                for dx in -r..=r {
                    let xx = x - dx;
                    if xx < 0 || xx >= w as i64 {
                        continue;
                    }
                    acc += kernel.tap(dx as i32, dy as i32) * input[yy as usize * w + xx as usize];
                }
            }
            out[y as usize * w + x as usize] = acc;
        }
    }
    out
}

/// The front field (after the last layer) of one colour and frame in f64: `kernels[l - 1]` is the gap before
/// layer `l`; amplitude `sqrt(colour)`, the core's phases ([`CorePhases`]).
pub fn front_f64(
    mpi: &Mpi,
    optics: &Optics,
    colour: Colour,
    frame: u32,
    seed: u64,
    kernels: &[Kernel],
) -> Vec<Complex64> {
    let (w, h) = (mpi.width(), mpi.height());
    let phases = CorePhases::new(seed);
    let mut u = vec![Complex64::new(0.0, 0.0); w * h];
    for l in 0..optics.layer_count() as usize {
        if l > 0 {
            u = step_f64(&kernels[l - 1], &u, w, h);
        }
        let layer = mpi.layer(l);
        for y in 0..h {
            for x in 0..w {
                let a = layer.alpha[(x, y)] as f64;
                if a == 0.0 {
                    continue;
                }
                let amp = (layer.colour[colour.index()][(x, y)].max(0.0) as f64).sqrt();
                let e = Complex64::from_polar(amp, phases.pixel(colour, frame, l as u32, x, y));
                let v = &mut u[y * w + x];
                *v = *v * (1.0 - a) + e * a;
            }
        }
    }
    u
}

/// Relative L2 distance `|a - b| / |b|`.
pub fn rel_l2(a: &[Complex32], b: &[Complex64]) -> f64 {
    let num: f64 = a.iter().zip(b).map(|(x, y)| (Complex64::new(x.re as f64, x.im as f64) - y).norm_sqr()).sum();
    let den: f64 = b.iter().map(|y| y.norm_sqr()).sum();
    (num / den).sqrt()
}

/// The f32 samples of an f64 field.
pub fn to_c32(v: &[Complex64]) -> Vec<Complex32> {
    v.iter().map(|x| Complex32::new(x.re as f32, x.im as f32)).collect()
}

/// RMS of the wrapped phase difference, radians.
pub fn rms_wrapped(a: &[f32], b: &[f32]) -> f64 {
    let tau = std::f64::consts::TAU;
    let s: f64 = a
        .iter()
        .zip(b)
        .map(|(&x, &y)| {
            let d = (x as f64 - y as f64).rem_euclid(tau);
            let d = if d > std::f64::consts::PI { d - tau } else { d };
            d * d
        })
        .sum();
    (s / a.len() as f64).sqrt()
}
