//! Finite-difference checks of every reverse stage and of the whole chain (f64, central differences,
//! relative error <= 1e-4), and the forward model against the core engine.
//!
//! Tolerance: a central difference with step h has truncation error ~h^2 |f'''| / 6 and rounding error
//! ~eps |f| / h; with h = 1e-5 on O(1) quantities both are ~1e-10, far below the 1e-4 bound, which leaves
//! room for the rare L1 kink crossed inside [x - h, x + h].

use num_complex::Complex64;
use rph_core::optics::{Colour, Optics, OpticsParams};
use rph_core::phase::RandomPhase;

use super::fft::PaddedFft;
use super::model::{ColourModel, Params, default_kernels, discard, discard_adjoint};
use super::step::{evaluate, loss_only};
use super::testing::{dot, random_field};
use crate::rng::SplitMix64;

/// A small display: 24 x 16 pixels, 3 layers 4.5-5 mm from the SLM (0.25 mm gaps, a 64 x 64 hop grid).
pub(crate) fn small_optics(w: u32, h: u32, layers: u32) -> Optics {
    OpticsParams {
        width: w,
        height: h,
        layers: Some(layers),
        far_layer_m: 4.5e-3,
        near_layer_m: 5e-3,
        ..Default::default()
    }
    .validate()
    .expect("valid small optics")
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / a.abs().max(b.abs()).max(1e-300)
}

#[test]
fn padded_propagation_adjoint_matches_finite_differences() {
    let (w, h) = (12, 8);
    let fft = PaddedFft::<f64>::new(w, h, 32, 16);
    let hcoef = random_field(32, 16, 9);
    let u = random_field(w, h, 1);
    let c = random_field(w, h, 2);
    let mut work = vec![Complex64::default(); fft.len()];
    let f = |u: &[Complex64]| {
        let mut out = vec![Complex64::default(); w * h];
        let mut work = vec![Complex64::default(); fft.len()];
        fft.propagate(u, &hcoef, &mut out, &mut work);
        dot(&c, &out).re
    };
    let mut g = vec![Complex64::default(); w * h];
    fft.propagate_adjoint(&c, &hcoef, &mut g, &mut work);
    for i in [0, 5, 50, 95] {
        for (dir, part) in [(Complex64::new(1.0, 0.0), 0), (Complex64::new(0.0, 1.0), 1)] {
            let hs = 1e-5;
            let (mut a, mut b) = (u.clone(), u.clone());
            a[i] += dir * hs;
            b[i] -= dir * hs;
            let fd = (f(&a) - f(&b)) / (2.0 * hs);
            let an = if part == 0 { g[i].re } else { g[i].im };
            assert!(rel(fd, an) <= 1e-4, "pixel {i} part {part}: {fd} vs {an}");
        }
    }
}

#[test]
fn discard_adjoint_matches_finite_differences_and_is_nan_free_at_zero() {
    let mut v = random_field(6, 1, 3);
    let c = random_field(6, 1, 4);
    let f = |v: &[Complex64]| dot(&c, &discard(v)).re;
    let g = discard_adjoint(&v, &discard(&v), &c);
    for i in 0..6 {
        for part in 0..2 {
            let d = if part == 0 { Complex64::new(1e-6, 0.0) } else { Complex64::new(0.0, 1e-6) };
            let (mut a, mut b) = (v.clone(), v.clone());
            a[i] += d;
            b[i] -= d;
            let fd = (f(&a) - f(&b)) / 2e-6;
            let an = if part == 0 { g[i].re } else { g[i].im };
            assert!(rel(fd, an) <= 1e-4, "{i} {part}: {fd} vs {an}");
        }
    }
    v[2] = Complex64::new(0.0, 0.0);
    let g = discard_adjoint(&v, &discard(&v), &c);
    assert_eq!(discard(&v)[2], Complex64::new(1.0, 0.0));
    assert!(g.iter().all(|z| z.re.is_finite() && z.im.is_finite()) && g[2] == Complex64::new(0.0, 0.0));
}

/// A small random 3-layer problem: random s, b, amplitudes, alphas (one layer partly transparent) and
/// targets; returns the model, the sample and the parameters.
fn small_problem(separable: bool) -> (ColourModel<f64>, super::model::Sample, Params) {
    let optics = small_optics(24, 16, 3);
    let colour = Colour::Green;
    let mut kernels = default_kernels(&optics, colour).unwrap();
    if !separable {
        kernels = kernels
            .iter()
            .map(|k| {
                let spec = rph_core::kernel::KernelSpec { k: 5, separable: false, ..*k.spec() };
                rph_core::kernel::Kernel::design(&spec).unwrap()
            })
            .collect();
    }
    let planes: Vec<f64> = optics.layers().map(|l| l.distance_m).collect();
    let model = ColourModel::new(&optics, colour, 2, RandomPhase::new(11), &kernels, &planes).unwrap();
    let n = model.pixels();
    let mut r = SplitMix64::new(21);
    let layers = (0..3)
        .map(|l| {
            Some(super::model::LayerInput {
                amp: (0..n).map(|_| r.next_f64()).collect(),
                alpha: (0..n)
                    .map(|_| {
                        if l == 0 {
                            1.0
                        } else if r.chance(0.3) {
                            0.0
                        } else {
                            r.next_f64()
                        }
                    })
                    .collect(),
            })
        })
        .collect();
    let targets = (0..3).map(|_| (0..n).map(|_| r.next_f64()).collect()).collect();
    let sample = super::model::Sample { layers, targets };
    let mut p = Params::identity(3, 2, n);
    p.s.iter_mut().for_each(|v| *v += 0.3 * r.range(-1.0, 1.0));
    p.b.iter_mut().for_each(|v| *v = 0.2 * r.range(-1.0, 1.0));
    (model, sample, p)
}

#[test]
fn whole_chain_gradient_matches_finite_differences() {
    for separable in [true, false] {
        let (model, sample, p) = small_problem(separable);
        for planes in [vec![0usize, 1, 2], vec![2]] {
            let e = evaluate(&model, &sample, &p, &planes);
            assert!((e.loss - loss_only(&model, &sample, &p, &planes)).abs() < 1e-12);
            let mut r = SplitMix64::new(99);
            // Random directional derivatives over all of s and b, and single entries of each layer.
            let n = p.s.len();
            let dir_s: Vec<f64> = (0..n).map(|_| r.range(-1.0, 1.0)).collect();
            let dir_b: Vec<f64> = (0..n).map(|_| r.range(-1.0, 1.0)).collect();
            let an: f64 = dir_s.iter().zip(&e.gs).chain(dir_b.iter().zip(&e.gb)).map(|(d, g)| d * g).sum();
            let h = 1e-5;
            let shifted = |sign: f64| {
                let mut q = p.clone();
                q.s.iter_mut().zip(&dir_s).for_each(|(v, d)| *v += sign * h * d);
                q.b.iter_mut().zip(&dir_b).for_each(|(v, d)| *v += sign * h * d);
                loss_only(&model, &sample, &q, &planes)
            };
            let fd = (shifted(1.0) - shifted(-1.0)) / (2.0 * h);
            assert!(rel(fd, an) <= 1e-4, "separable {separable} planes {planes:?}: fd {fd} vs {an}");
            for (i, which) in [(5usize, 0), (384 + 100, 1), (4 * 384 + 200, 0), (5 * 384 + 7, 1)] {
                let g = if which == 0 { e.gs[i] } else { e.gb[i] };
                let at = |sign: f64| {
                    let mut q = p.clone();
                    if which == 0 {
                        q.s[i] += sign * h
                    } else {
                        q.b[i] += sign * h
                    }
                    loss_only(&model, &sample, &q, &planes)
                };
                let fd = (at(1.0) - at(-1.0)) / (2.0 * h);
                // Entries whose derivative is ~0 (a transparent pixel) are compared absolutely.
                assert!(rel(fd, g) <= 1e-4 || (fd - g).abs() < 1e-12, "entry {i}/{which}: fd {fd} vs {g}");
            }
        }
    }
}

/// The forward model against the core engine (`rph holo`'s core path) on a small real-geometry run:
/// 64 x 40 pixels, 21 layers at the default 95-100 mm, a `random` scene, 2 frames, green, with a random
/// LAE exported to the core's format (i16 codes). The model's discard phase is compared with the engine's
/// SLM phase by RMS wrapped difference weighted by |V| (pixels where |V| ~ 0 have no defined phase).
///
/// Bounds: the engine's f32 arithmetic differs from the f64 model by f32 rounding over 20 steps and an
/// f32 FFT (measured 1.3e-6 rad; bound 1e-5); its Q4.12 arithmetic adds the documented 5e-4 - 1.4e-3 relative field error
/// (docs/DESIGN.md section 4), i.e. ~1e-3 rad of phase (measured 1.5e-3): the issue's ~3e-3 rad bound. The LAE is applied in both
/// from the same decoded file (the model reads it back with `params_from_lae`).
#[test]
fn forward_model_matches_the_core_engine() {
    use std::sync::Arc;

    use crate::engine::{Arithmetic, EngineOptions, core_holograms};
    use crate::holo::Levels;
    use crate::io::lae_file::LaeData;
    use crate::metrics::phase::{PhaseErrorOptions, PhaseWeighting, field_phase_error};
    use crate::train::data::layer_inputs;
    use crate::train::export::{Shape, lae_bytes, params_from_lae};
    use crate::train::model::Sample;

    let optics = OpticsParams { width: 64, height: 40, ..Default::default() }.validate().unwrap();
    let colour = Colour::Green;
    let mpi =
        crate::scene::SceneKind::Random.generate(&crate::scene::SceneParams::for_optics(3, &optics), &optics).unwrap();
    let (frames, seed) = (2usize, 17u64);
    let shape = Shape { layers: 21, frames, w: 64, h: 40 };
    let mut r = SplitMix64::new(8);
    let mut p = Params::identity(21, frames, 64 * 40);
    p.s.iter_mut().for_each(|v| *v += 0.2 * r.range(-1.0, 1.0));
    p.b.iter_mut().for_each(|v| *v = 0.1 * r.range(-1.0, 1.0));
    let bytes = lae_bytes(shape, &[colour], std::slice::from_ref(&p), rph_core::lae::Storage::I16, None, None).unwrap();
    let lae = LaeData::from_bytes("test.rlae", bytes).unwrap();
    let p = params_from_lae(&lae, &[colour]).unwrap().remove(0);
    let kernels = default_kernels(&optics, colour).unwrap();
    let model = ColourModel::<f64>::new(&optics, colour, frames, RandomPhase::new(seed), &kernels, &[]).unwrap();
    let sample = Sample { layers: layer_inputs(&mpi, colour), targets: Vec::new() };
    let bar = indicatif::ProgressBar::hidden();
    for (arith, bound) in [(Arithmetic::F32, 1e-5), (Arithmetic::Fixed, 3e-3)] {
        let mut opts = EngineOptions::new(vec![colour], frames as u32, seed, Levels::Continuous);
        opts.arithmetic = arith;
        opts.lae = Some(Arc::new(lae.clone()));
        let (set, _) = core_holograms(&mpi, &optics, &opts, &bar).unwrap();
        for t in 0..frames {
            let v = model.slm_field(&sample, &p, t);
            let mine = crate::grid::Field::from_vec(64, 40, v).unwrap();
            let core = set.phases(colour).unwrap()[t].map(|&ph| Complex64::from_polar(1.0, ph));
            let e = field_phase_error(
                &mine,
                &core,
                &PhaseErrorOptions { remove_offset: false, weighting: PhaseWeighting::Amplitude },
            )
            .unwrap();
            eprintln!("{arith:?} frame {t}: weighted phase RMS {:.2e} rad", e.rms_rad);
            assert!(e.rms_rad <= bound, "{arith:?} frame {t}: {} rad > {bound}", e.rms_rad);
        }
    }
}

#[test]
fn the_parameter_average_is_the_running_mean_then_an_exponential_window() {
    use super::trainer::average_weight;
    // With weight max(1 - decay, 1/t) the average of x_1..x_t is their plain mean while t <= 1/(1 - decay)
    // (here 10 steps), whatever it started from; afterwards a step moves it by (1 - decay) of the gap.
    let mut avg = Params { s: vec![123.0], b: vec![-7.0] };
    for t in 1..=10u64 {
        let x = Params { s: vec![t as f64], b: vec![2.0 * t as f64] };
        avg.follow(&x, average_weight(0.9, t));
    }
    assert!((avg.s[0] - 5.5).abs() < 1e-12 && (avg.b[0] - 11.0).abs() < 1e-12, "{avg:?}");
    avg.follow(&Params { s: vec![15.5], b: vec![11.0] }, average_weight(0.9, 11));
    assert!((avg.s[0] - 6.5).abs() < 1e-12 && (avg.b[0] - 11.0).abs() < 1e-12, "{avg:?}");
}

#[test]
fn checkpoints_keep_the_parameter_average_and_the_gain_maps() {
    use super::adam::Adam;
    use super::checkpoint::{ColourState, GainState, Meta, load, save};
    let tmp = tempfile::tempdir().unwrap();
    let p = tmp.path().join("c.bin");
    let arr = |k: f64| (0..6).map(|i| k + i as f64 * 0.25).collect::<Vec<f64>>();
    let maps = |k: f64| (0..4).map(|i| k - i as f64 * 0.125).collect::<Vec<f64>>();
    let state = |avg: bool, gain: bool| ColourState {
        params: Params { s: arr(1.0), b: arr(2.0) },
        adam_s: Adam { m: arr(3.0), v: arr(4.0) },
        adam_b: Adam { m: arr(5.0), v: arr(6.0) },
        average: avg.then(|| Params { s: arr(7.0), b: arr(8.0) }),
        gain: gain.then(|| GainState {
            maps: maps(9.0),
            adam: Adam { m: maps(10.0), v: maps(11.0) },
            average: avg.then(|| maps(12.0)),
        }),
    };
    for (averaged, gain) in [(false, false), (true, false), (false, true), (true, true)] {
        let meta = Meta {
            settings: serde_json::json!({}),
            step: 9,
            history: Vec::new(),
            len: 6,
            colours: 2,
            baseline: None,
            start: None,
            averaged,
            gain_len: if gain { 4 } else { 0 },
        };
        let states = vec![state(averaged, gain), state(averaged, gain)];
        save(&p, &meta, &states).unwrap();
        let (m, s) = load(&p).unwrap();
        assert_eq!((m, s), (meta, states));
    }
    // A file cut inside the averages is refused, not read short.
    let bytes = std::fs::read(&p).unwrap();
    std::fs::write(&p, &bytes[..bytes.len() - 8]).unwrap();
    assert!(load(&p).unwrap_err().to_string().contains("truncated"), "cut file accepted");
}
