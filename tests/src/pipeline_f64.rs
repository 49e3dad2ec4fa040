//! The float64 front field of the core's C-RSD compositing (same kernels, same phases, same zero
//! boundary: the host's shared model, `rph_host::reference::layered`), to measure the core pipeline's
//! arithmetic against.

use num_complex::{Complex32, Complex64};
use rph_core::kernel::Kernel;
use rph_core::optics::{Colour, Optics};
use rph_core::phase::RandomPhase;
use rph_host::mpi::Mpi;
use rph_host::reference::layered::{Taps, front_crsd};
use rph_host::reference::phases::CorePhases;

/// The front field (after the last layer) of one colour and frame in f64: `kernels[l - 1]` is the gap before
/// layer `l`; amplitude `sqrt(colour)`, the core's phases ([`CorePhases`]).
pub fn front_f64(
    mpi: &Mpi,
    optics: &Optics,
    colour: Colour,
    frame: u32,
    phases: RandomPhase,
    kernels: &[Kernel],
) -> Vec<Complex64> {
    let (w, h) = (mpi.width(), mpi.height());
    let phases = CorePhases::of(phases);
    let taps: Vec<Taps> = kernels[..optics.layer_count() as usize - 1].iter().map(Taps::of).collect();
    front_crsd(&taps, w, h, |l, u| {
        let layer = mpi.layer(l);
        let mut lit = false;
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
                lit = true;
            }
        }
        lit
    })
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
