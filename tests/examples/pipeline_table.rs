//! The C-RSD approximation in the pipeline, tabulated: the core pipeline (Q4.12, full-frame long hop) for
//! every K in {5, 9, 13} x design {crop, bounded, band-fit} x separable {no, yes}, against the host's exact
//! f64 reference (`composite`: band-limited ASM per gap, same phases, same hard-edged long hop), green, on a
//! dense scene (synthetic MPI, every layer about half covered by random 4 x 4 blocks) and a sparse one
//! (pillars). Errors are given over the whole band and in band (both SLM-plane fields low-passed to
//! |fx|, |fy| <= 0.8 of Nyquist with the host's FFT before comparing).
//!
//! `cargo run --profile test -p rph-tests --example pipeline_table -j 1` (the table, 256 x 160);
//! `cargo run --profile test -p rph-tests --example pipeline_table -j 1 -- full` (one row at 1280 x 800:
//! default kernel, green, pillars, with the time of the core and of the reference);
//! `cargo run --profile test -p rph-tests --example pipeline_table -j 1 -- merge` (the default kernel with
//! merged steps of up to 1-4 gaps over empty layers, pillars and the bench's sparse scene, 256 x 160; add
//! `full` for 1280 x 800).

use std::time::Instant;

use num_complex::{Complex32, Complex64};
use rph_core::crsd::Q12;
use rph_core::kernel::Design;
use rph_core::longhop::{FullFrame, HopWork};
use rph_core::optics::{Colour, Optics, OpticsParams};
use rph_core::pipeline::PipelineStats;
use rph_core::quantise::phase_of;
use rph_host::engine::{EngineOptions, front_field, gap_kernels};
use rph_host::grid::Grid;
use rph_host::holo::Levels;
use rph_host::mpi::{Mpi, MpiLayer};
use rph_host::reference::asm::AsmPropagator;
use rph_host::reference::composite::{CompositeOptions, composite};
use rph_host::reference::fft::{Fft2, fftfreq};
use rph_host::reference::phases::CorePhases;
use rph_host::scene::{SceneKind, SceneParams};
use rph_host::test_support::rel_l2;
use rph_tests::pipeline_f64::{rms_wrapped, to_c32};

/// The in-band limit, a fraction of Nyquist (the kernels' design band).
const IN_BAND: f64 = 0.8;
const SEED: u64 = 5;
const COLOUR: Colour = Colour::Green;

/// A dense MPI: on every layer, each 4 x 4 block is covered (alpha 1) with probability 1/2 and has a random
/// grey level in [0.2, 1]; the diopters are those of the optics (taken from a generated scene).
fn dense(w: usize, h: usize, diopters: Vec<f64>) -> Mpi {
    let mut state = 0x9e37_79b9_7f4a_7c15u64;
    let mut next = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    let (bw, bh) = (w.div_ceil(4), h.div_ceil(4));
    let layers = diopters
        .iter()
        .map(|_| {
            let blocks: Vec<(f32, f32)> = (0..bw * bh)
                .map(|_| {
                    let on = next() < 0.5;
                    let grey = 0.2 + 0.8 * next();
                    if on { (1.0, grey as f32) } else { (0.0, 0.0) }
                })
                .collect();
            let alpha = Grid::from_fn(w, h, |x, y| blocks[(y / 4) * bw + x / 4].0);
            let grey = Grid::from_fn(w, h, |x, y| blocks[(y / 4) * bw + x / 4].1);
            MpiLayer { colour: [grey.clone(), grey.clone(), grey], alpha }
        })
        .collect();
    Mpi::new(diopters, layers).expect("dense MPI")
}

fn coverage(mpi: &Mpi) -> f64 {
    mpi.layers().iter().map(|l| l.alpha.data().iter().map(|&a| a as f64).sum::<f64>()).sum::<f64>()
        / (mpi.width() * mpi.height() * mpi.layer_count()) as f64
}

/// The field low-passed to |fx|, |fy| <= IN_BAND of Nyquist.
fn low_pass(fft: &Fft2, v: &[Complex64], w: usize, h: usize, pitch: f64) -> Vec<Complex64> {
    let mut g = Grid::from_vec(w, h, v.to_vec()).expect("shape");
    fft.forward(&mut g);
    let limit = IN_BAND * 0.5 / pitch * (1.0 + 1e-12);
    let (fx, fy) = (fftfreq(w, pitch), fftfreq(h, pitch));
    for (y, row) in g.data_mut().chunks_mut(w).enumerate() {
        for (x, s) in row.iter_mut().enumerate() {
            if fx[x].abs() > limit || fy[y].abs() > limit {
                *s = Complex64::new(0.0, 0.0);
            }
        }
    }
    fft.inverse(&mut g);
    g.data().to_vec()
}

fn c64(v: &[Complex32]) -> Vec<Complex64> {
    v.iter().map(|x| Complex64::new(x.re as f64, x.im as f64)).collect()
}

/// Whole-band and in-band (rel L2, phase RMS) of the core field against the exact one.
fn errors(fft: &Fft2, core: &[Complex32], exact: &[Complex64], w: usize, h: usize, pitch: f64) -> [f64; 4] {
    let phases = |v: &[Complex32]| v.iter().map(|&s| phase_of(s)).collect::<Vec<f32>>();
    let e32 = to_c32(exact);
    let whole = (rel_l2(core, exact), rms_wrapped(&phases(core), &phases(&e32)));
    let cl = to_c32(&low_pass(fft, &c64(core), w, h, pitch));
    let el = low_pass(fft, exact, w, h, pitch);
    let inb = (rel_l2(&cl, &el), rms_wrapped(&phases(&cl), &phases(&to_c32(&el))));
    [whole.0, whole.1, inb.0, inb.1]
}

/// The core's SLM-plane field for one kernel choice.
fn core_slm(mpi: &Mpi, optics: &Optics, o: &EngineOptions) -> Vec<Complex32> {
    core_slm_stats(mpi, optics, o).0
}

/// [`core_slm`] and the pipeline's work counters.
fn core_slm_stats(mpi: &Mpi, optics: &Optics, o: &EngineOptions) -> (Vec<Complex32>, PipelineStats) {
    let kernels = gap_kernels(optics, COLOUR, o).expect("kernels");
    let (front, stats) = front_field::<Q12>(mpi, optics, COLOUR, 0, &kernels, o).expect("pipeline");
    let hop = FullFrame::new(optics, COLOUR, 0.0).expect("hop");
    let mut work = vec![Complex32::new(0.0, 0.0); hop.work_len()];
    let mut column = vec![Complex32::new(0.0, 0.0); hop.column_len()];
    let mut slm = vec![Complex32::new(0.0, 0.0); mpi.width() * mpi.height()];
    hop.run(&hop.microfft().expect("power-of-two grid"), &front, &mut slm, HopWork::new(&mut work, &mut column))
        .expect("hop");
    (slm, stats)
}

/// The default kernel with merged steps of up to 1 (none), 2, 3 and 4 gaps, on pillars and the bench's
/// sparse scene: error against the exact f64 pipeline and the C-RSD steps done.
fn merge_table(prop: &AsmPropagator, fft: &Fft2, optics: &Optics, scenes: &[(&str, &Mpi)]) {
    let (w, h, pitch) = (optics.width() as usize, optics.height() as usize, optics.pitch());
    println!(
        "| scene | merged gaps at most | C-RSD pixel-layers stepped (M) | merged steps | whole rel L2 | in-band rel L2 | in-band phase RMS (rad) | core s |"
    );
    println!("|---|---|---|---|---|---|---|---|");
    for (name, mpi) in scenes {
        let exact = exact_slm(prop, mpi, optics);
        for m in 1..=4 {
            let o = EngineOptions {
                merge_gaps: m,
                split_bands: false,
                ..EngineOptions::new(vec![COLOUR], 1, SEED, Levels::Continuous)
            };
            let t = Instant::now();
            let (slm, stats) = core_slm_stats(mpi, optics, &o);
            let secs = t.elapsed().as_secs_f64();
            let e = errors(fft, &slm, &exact, w, h, pitch);
            println!(
                "| {name} | {m} | {:.2} | {} | {:.4} | {:.4} | {:.3} | {secs:.2} |",
                stats.step_done as f64 / 1e6,
                stats.merged_steps,
                e[0],
                e[2],
                e[3]
            );
        }
    }
}

fn exact_slm(prop: &AsmPropagator, mpi: &Mpi, optics: &Optics) -> Vec<Complex64> {
    composite(prop, mpi, optics, COLOUR, 0, &CorePhases::new(SEED), None, &CompositeOptions::default())
        .expect("reference")
        .data()
        .to_vec()
}

fn main() {
    let full = std::env::args().any(|a| a == "full");
    let (w, h) = if full { (1280, 800) } else { (256, 160) };
    let optics =
        OpticsParams { width: w as u32, height: h as u32, ..OpticsParams::default() }.validate().expect("optics");
    let prop = AsmPropagator::new();
    let fft = Fft2::new();
    let pitch = optics.pitch();
    let pillars = SceneKind::Pillars.generate(&SceneParams { seed: 1, width: w, height: h }, &optics).expect("scene");
    println!(
        "{w} x {h}, {} layers, {}; core Q4.12 vs exact per-gap ASM (f64); in band = |fx|,|fy| <= {IN_BAND} Nyquist",
        optics.layer_count(),
        COLOUR.name()
    );
    if std::env::args().any(|a| a == "merge") {
        let p = SceneParams { seed: 1, width: w, height: h };
        let sparse = rph_host::scene::sparse::sparse(&p, &optics).expect("sparse scene");
        merge_table(&prop, &fft, &optics, &[("pillars", &pillars), ("sparse", &sparse)]);
        return;
    }
    if full {
        let o = EngineOptions::new(vec![COLOUR], 1, SEED, Levels::Continuous);
        let t = Instant::now();
        let core = core_slm(&pillars, &optics, &o);
        let t_core = t.elapsed().as_secs_f64();
        let t = Instant::now();
        let exact = exact_slm(&prop, &pillars, &optics);
        let t_ref = t.elapsed().as_secs_f64();
        let e = errors(&fft, &core, &exact, w, h, pitch);
        let cover = coverage(&pillars) * 100.0;
        println!("scene pillars (coverage {cover:.1} %), default kernel (band-fit K = 9, separable)");
        println!(
            "whole rel L2 {:.4}, whole phase RMS {:.3} rad, in-band rel L2 {:.4}, in-band phase RMS {:.3} rad",
            e[0], e[1], e[2], e[3]
        );
        println!("core (kernels + pipeline + long hop) {t_core:.2} s, reference (composite) {t_ref:.2} s");
        return;
    }
    let dense = dense(w, h, pillars.diopters().to_vec());
    for (name, mpi) in [("dense", &dense), ("pillars", &pillars)] {
        println!("{name}: mean coverage {:.1} % of pixel-layers", coverage(mpi) * 100.0);
    }
    println!(
        "| scene | K | design | separable | whole rel L2 | whole phase RMS (rad) | in-band rel L2 | in-band phase RMS (rad) |"
    );
    println!("|---|---|---|---|---|---|---|---|");
    for (name, mpi) in [("dense", &dense), ("pillars", &pillars)] {
        let exact = exact_slm(&prop, mpi, &optics);
        for k in [5u32, 9, 13] {
            for design in [Design::Crop, Design::CropBounded, Design::BandFit] {
                for separable in [false, true] {
                    let o = EngineOptions {
                        kernel_size: k,
                        design,
                        separable,
                        ..EngineOptions::new(vec![COLOUR], 1, SEED, Levels::Continuous)
                    };
                    let e = errors(&fft, &core_slm(mpi, &optics, &o), &exact, w, h, pitch);
                    println!(
                        "| {name} | {k} | {} | {} | {:.4} | {:.3} | {:.4} | {:.3} |",
                        design.name(),
                        if separable { "yes" } else { "no" },
                        e[0],
                        e[1],
                        e[2],
                        e[3]
                    );
                }
            }
        }
    }
}
