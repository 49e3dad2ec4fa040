//! Helpers shared by `tests/tests/crsd.rs` and the `crsd_table` example: periodic f64 convolution with a
//! kernel, chained core C-RSD steps on a periodic field, the exact ASM chain and error metrics.
#![allow(dead_code)]

use num_complex::{Complex32, Complex64};
use rph_core::crsd::{CrsdArith, F32, Q12};
use rph_core::kernel::Kernel;
use rph_host::grid::Field;
use rph_host::reference::{AsmOptions, AsmPropagator, Fft2};
use rph_host::rng::SplitMix64;

/// The study's pixel pitch.
pub const PITCH: f64 = 10.8e-6;
/// The layer gap.
pub const GAP: f64 = 0.25e-3;
/// Wavelengths red, green, blue.
pub const LAMBDAS: [f64; 3] = [660e-9, 520e-9, 450e-9];

/// A random-phase field with amplitude sqrt(uniform) (mean intensity 1/2).
pub fn random_phase(w: usize, h: usize, seed: u64) -> Field {
    let mut rng = SplitMix64::new(seed);
    Field::from_fn(w, h, |_, _| {
        let a = rng.next_f64().sqrt();
        Complex64::from_polar(a, std::f64::consts::TAU * rng.next_f64())
    })
}

/// Periodic convolution in f64 with the kernel's taps: `out(x, y) = sum tap(dx, dy) u(x - dx, y - dy)`.
pub fn conv_f64(kernel: &Kernel, u: &Field) -> Field {
    let (w, h) = u.shape();
    let r = kernel.r() as i32;
    let mut taps = Vec::new();
    for dy in -r..=r {
        for dx in -r..=r {
            taps.push((dx, dy, kernel.tap(dx, dy)));
        }
    }
    Field::from_fn(w, h, |x, y| {
        let mut acc = Complex64::new(0.0, 0.0);
        for &(dx, dy, t) in &taps {
            let xs = (x as i32 - dx).rem_euclid(w as i32) as usize;
            let ys = (y as i32 - dy).rem_euclid(h as i32) as usize;
            acc += t * u[(xs, ys)];
        }
        acc
    })
}

/// The periodic input tile (halo r) of a periodic field of samples.
pub fn wrap<T: Copy>(f: &[T], w: usize, h: usize, r: usize) -> Vec<T> {
    let mut out = Vec::with_capacity((w + 2 * r) * (h + 2 * r));
    for y in 0..h + 2 * r {
        for x in 0..w + 2 * r {
            out.push(f[((y + 4 * h - r) % h) * w + (x + 4 * w - r) % w]);
        }
    }
    out
}

/// One core C-RSD step of arithmetic `A` on a periodic field (separable when the kernel is); returns the
/// saturation count.
pub fn core_step<A: CrsdArith>(taps: &A::Taps, kernel: &Kernel, f: &mut [A::Sample], w: usize, h: usize) -> u32 {
    let r = kernel.r();
    let input = wrap(f, w, h, r);
    let mut out = vec![A::Sample::default(); w * h];
    let stats = if kernel.is_separable() {
        let mut scratch = vec![A::Sample::default(); w * (h + 2 * r)];
        A::step_separable(taps, &input, &mut scratch, &mut out, w, h)
    } else {
        A::step(taps, &input, &mut out, w, h)
    }
    .expect("tile sizes are consistent");
    f.copy_from_slice(&out);
    stats.saturated
}

/// A field as core samples of arithmetic `A`.
pub fn to_samples<A: CrsdArith>(u: &Field) -> Vec<A::Sample> {
    u.data().iter().map(|v| A::from_c64(*v).0).collect()
}

/// Core samples back as a field.
pub fn from_samples<A: CrsdArith>(s: &[A::Sample], w: usize, h: usize) -> Field {
    Field::from_vec(w, h, s.iter().map(|v| A::to_c64(*v)).collect()).expect("shape")
}

/// Relative L2 error `|a - b| / |b|`.
pub fn rel_l2(a: &Field, b: &Field) -> f64 {
    rph_host::test_support::rel_l2(a.data(), b.data())
}

/// Relative L2 error restricted to the square band |ux|, |uy| <= band (fractions of Nyquist).
pub fn rel_l2_band(a: &Field, b: &Field, band: f64) -> f64 {
    let fft = Fft2::new();
    let (w, h) = a.shape();
    let mut e = Field::from_fn(w, h, |x, y| a[(x, y)] - b[(x, y)]);
    let mut r = b.clone();
    fft.forward(&mut e);
    fft.forward(&mut r);
    let inside = |k: usize, n: usize| {
        let k = k.min(n - k) as f64;
        2.0 * k / n as f64 <= band + 1e-12
    };
    let (mut num, mut den) = (0.0, 0.0);
    for y in 0..h {
        for x in 0..w {
            if inside(x, w) && inside(y, h) {
                num += e[(x, y)].norm_sqr();
                den += r[(x, y)].norm_sqr();
            }
        }
    }
    (num / den).sqrt()
}

/// `steps` exact periodic ASM hops of `gap`.
pub fn asm_chain(u: &Field, lambda: f64, gap: f64, steps: usize) -> Field {
    let asm = AsmPropagator::new();
    let mut v = u.clone();
    for _ in 0..steps {
        v = asm.propagate_raw(&v, PITCH, lambda, gap, &AsmOptions::periodic()).expect("valid optics");
    }
    v
}

/// `steps` f64 kernel convolutions.
pub fn kernel_chain(kernel: &Kernel, u: &Field, steps: usize) -> Field {
    let mut v = u.clone();
    for _ in 0..steps {
        v = conv_f64(kernel, &v);
    }
    v
}

/// `steps` core f32 steps.
pub fn f32_chain(kernel: &Kernel, u: &Field, steps: usize) -> Field {
    let (w, h) = u.shape();
    let taps = F32::prepare(kernel);
    let mut s: Vec<Complex32> = to_samples::<F32>(u);
    for _ in 0..steps {
        core_step::<F32>(&taps, kernel, &mut s, w, h);
    }
    from_samples::<F32>(&s, w, h)
}

/// `steps` core Q4.12 steps; returns the field and the total saturation count.
pub fn q12_chain(kernel: &Kernel, u: &Field, steps: usize) -> (Field, u32) {
    let (w, h) = u.shape();
    let taps = Q12::prepare(kernel);
    let mut s = to_samples::<Q12>(u);
    let mut sat = 0;
    for _ in 0..steps {
        sat += core_step::<Q12>(&taps, kernel, &mut s, w, h);
    }
    (from_samples::<Q12>(&s, w, h), sat)
}
