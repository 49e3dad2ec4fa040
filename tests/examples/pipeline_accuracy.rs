//! The C-RSD approximation itself: the core pipeline (Q4.12, default kernel: separable band fit K = 9) with
//! the core's full-frame long hop, against the host's exact f64 reference (`composite`: band-limited ASM per
//! gap, same phases, same hard-edged long hop, spread padding), on a dense and a sparse scene.
//!
//! `cargo run --profile test -p rph-tests --example pipeline_accuracy [WIDTH HEIGHT]` (default 256 x 160).

use num_complex::{Complex32, Complex64};
use rph_core::crsd::Q12;
use rph_core::longhop::{FullFrame, HopWork};
use rph_core::optics::{Colour, OpticsParams};
use rph_core::quantise::phase_of;
use rph_host::engine::{EngineOptions, front_field, gap_kernels};
use rph_host::holo::Levels;
use rph_host::reference::asm::AsmPropagator;
use rph_host::reference::composite::{CompositeOptions, composite};
use rph_host::reference::phases::CorePhases;
use rph_host::scene::{SceneKind, SceneParams};
use rph_host::test_support::rel_l2;
use rph_tests::pipeline_f64::rms_wrapped;

fn main() {
    let args: Vec<usize> = std::env::args().skip(1).filter_map(|a| a.parse().ok()).collect();
    let (w, h) = (args.first().copied().unwrap_or(256), args.get(1).copied().unwrap_or(160));
    let optics =
        OpticsParams { width: w as u32, height: h as u32, ..OpticsParams::default() }.validate().expect("optics");
    let prop = AsmPropagator::new();
    println!(
        "{w} x {h}, {} layers; core Q4.12 separable band-fit K = 9 vs exact per-gap ASM (f64)",
        optics.layer_count()
    );
    println!("scene    coverage  colour  SLM-field rel L2  SLM phase RMS (rad)");
    for kind in [SceneKind::Pillars, SceneKind::Chart] {
        let mpi = kind.generate(&SceneParams { seed: 1, width: w, height: h }, &optics).expect("scene");
        let cover: f64 =
            mpi.layers().iter().map(|l| l.alpha.data().iter().map(|&a| a as f64).sum::<f64>()).sum::<f64>()
                / (w * h * mpi.layer_count()) as f64;
        for colour in Colour::ALL {
            let o = EngineOptions::new(vec![colour], 1, 5, Levels::Continuous);
            let kernels = gap_kernels(&optics, colour, &o).expect("kernels");
            let (front, _) = front_field::<Q12>(&mpi, &optics, colour, 0, &kernels, &o).expect("pipeline");
            let hop = FullFrame::new(&optics, colour, 0.0).expect("hop");
            let mut work = vec![Complex32::new(0.0, 0.0); hop.work_len()];
            let mut column = vec![Complex32::new(0.0, 0.0); hop.column_len()];
            let mut slm = vec![Complex32::new(0.0, 0.0); w * h];
            hop.run(
                &hop.microfft().expect("power-of-two grid"),
                &front,
                &mut slm,
                HopWork::new(&mut work, &mut column),
            )
            .expect("hop");
            let exact =
                composite(&prop, &mpi, &optics, colour, 0, &CorePhases::new(5), None, &CompositeOptions::default())
                    .expect("reference");
            let e: Vec<Complex64> = exact.data().to_vec();
            let pe: Vec<f32> = e.iter().map(|v| phase_of(Complex32::new(v.re as f32, v.im as f32))).collect();
            let pc: Vec<f32> = slm.iter().map(|&v| phase_of(v)).collect();
            println!(
                "{:<8} {:>7.1} %  {:<6}  {:>16.3}  {:>19.3}",
                kind.name(),
                cover * 100.0,
                colour.name(),
                rel_l2(&slm, &e),
                rms_wrapped(&pc, &pe)
            );
        }
    }
}
