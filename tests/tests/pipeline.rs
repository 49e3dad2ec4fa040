//! The core pipeline (rph_core::pipeline through rph_host::engine) against the same pipeline in f64 with
//! the same kernels and phases, end to end: the core's hologram through the engine's entry point
//! (`rph_core::Plan::frame` via `core_holograms`), the f64 front field through the core's long hop.

use num_complex::Complex32;
use rph_core::crsd::{F32, Q12};
use rph_core::longhop::{FullFrame, HopWork};
use rph_core::optics::{Colour, Optics, OpticsParams};
use rph_core::phase::{Period, RandomPhase};
use rph_core::quantise::{PhaseLevels, phase_of};
use rph_host::engine::{EngineOptions, LongHopFft, core_holograms, front_field, gap_kernels};
use rph_host::holo::Levels;
use rph_host::mpi::Mpi;
use rph_host::scene::{SceneKind, SceneParams};
use rph_host::test_support::rel_l2;
use rph_tests::pipeline_f64::{front_f64, rms_wrapped, to_c32};

fn small() -> (Optics, Mpi) {
    let optics = OpticsParams { width: 64, height: 48, ..OpticsParams::default() }.validate().unwrap();
    assert_eq!(optics.layer_count(), 21);
    let mpi = SceneKind::Pillars.generate(&SceneParams { seed: 1, width: 64, height: 48 }, &optics).unwrap();
    (optics, mpi)
}

fn options() -> EngineOptions {
    EngineOptions::new(vec![Colour::Green], 1, 5, Levels::Continuous)
}

fn slm_phase(optics: &Optics, colour: Colour, front: &[Complex32]) -> Vec<f32> {
    let hop = FullFrame::new(optics, colour, 0.0).unwrap();
    let mut work = vec![Complex32::new(0.0, 0.0); hop.work_len()];
    let mut column = vec![Complex32::new(0.0, 0.0); hop.column_len()];
    let mut out = vec![Complex32::new(0.0, 0.0); front.len()];
    hop.run(&hop.microfft().unwrap(), front, &mut out, HopWork::new(&mut work, &mut column)).unwrap();
    out.iter().map(|&v| phase_of(v)).collect()
}

#[test]
fn core_matches_f64_pipeline() {
    let (optics, mpi) = small();
    let o = options();
    for colour in [Colour::Green, Colour::Red] {
        let kernels = gap_kernels(&optics, colour, &o).unwrap();
        let exact = front_f64(&mpi, &optics, colour, 0, RandomPhase::new(o.seed), &kernels);
        let (q, sq) = front_field::<Q12>(&mpi, &optics, colour, 0, &kernels, &o).unwrap();
        let (f, _) = front_field::<F32>(&mpi, &optics, colour, 0, &kernels, &o).unwrap();
        let (eq, ef) = (rel_l2(&q, &exact), rel_l2(&f, &exact));
        // Measured (64 x 48 pillars, 21 layers): Q4.12 1.1e-3 (green) / 1.4e-3 (red), f32 8e-7 / 1e-6.
        println!("{}: front relative L2: Q4.12 {eq:.2e} ({} saturated), f32 {ef:.2e}", colour.name(), sq.saturated);
        assert!(eq <= 2e-3, "{eq}");
        assert!(ef <= 1e-5, "{ef}");
        let pe = slm_phase(&optics, colour, &to_c32(&exact));
        // The whole chain through the entry point, with the same long hop (microfft grid, hard edge).
        let oc = EngineOptions { colours: vec![colour], taper: 0.0, long_hop_fft: LongHopFft::Microfft, ..o.clone() };
        let (set, _) = core_holograms(&mpi, &optics, &oc, &indicatif::ProgressBar::hidden()).unwrap();
        let pq: Vec<f32> = set.phases(colour).unwrap()[0].data().iter().map(|&p| p as f32).collect();
        let rms = rms_wrapped(&pq, &pe);
        let levels = PhaseLevels::uniform(4).unwrap();
        let same = pq.iter().zip(&pe).filter(|(a, b)| levels.nearest(**a) == levels.nearest(**b)).count();
        let frac = same as f64 / pe.len() as f64;
        println!(
            "{}: SLM phase RMS wrapped difference {rms:.2e} rad, same 4-bit level {:.2} %",
            colour.name(),
            frac * 100.0
        );
        assert!(rms <= 0.01, "{rms}");
        assert!(frac >= 0.99, "{frac}");
    }
}

/// Tile-periodic phases through the core (each row composited one period at a time, the counters wrapped
/// per piece) against the f64 pipeline taking every pixel's phase modulo the period: the same bound as
/// with free phases (the C-RSD steps are the same; only the phases differ). A period as large as the
/// frame is bit-identical to none, and a small one really changes the field.
#[test]
fn periodic_phases_match_the_f64_pipeline() {
    let (optics, mpi) = small();
    let colour = Colour::Green;
    let free = options();
    let kernels = gap_kernels(&optics, colour, &free).unwrap();
    let (a, _) = front_field::<Q12>(&mpi, &optics, colour, 0, &kernels, &free).unwrap();
    for (px, py) in [(16, 12), (7, 5), (64, 48)] {
        let period = Period::new(px, py);
        let o = EngineOptions { phase_period: period, ..free.clone() };
        let (q, _) = front_field::<Q12>(&mpi, &optics, colour, 0, &kernels, &o).unwrap();
        let exact = front_f64(&mpi, &optics, colour, 0, RandomPhase::with_period(o.seed, period), &kernels);
        let eq = rel_l2(&q, &exact);
        println!("period {px}x{py}: front relative L2 against f64 {eq:.2e}");
        assert!(eq <= 2e-3, "{px}x{py}: {eq}");
        if (px, py) == (64, 48) {
            assert!(q == a, "a period of the frame's size must change nothing");
        } else {
            assert!(rel_l2(&q, &a) > 0.1, "{px}x{py}: the periodic field should differ from the free one");
        }
    }
}

#[test]
fn skipping_and_bands_are_bit_identical() {
    let (optics, mpi) = small();
    let o = options();
    let kernels = gap_kernels(&optics, Colour::Blue, &o).unwrap();
    let (a, sa) = front_field::<Q12>(&mpi, &optics, Colour::Blue, 0, &kernels, &o).unwrap();
    for (skip, band) in [(false, u32::MAX), (true, 7), (false, 16)] {
        let ob = EngineOptions { skip, band, ..o.clone() };
        let (b, sb) = front_field::<Q12>(&mpi, &optics, Colour::Blue, 0, &kernels, &ob).unwrap();
        assert!(a == b, "skip {skip} band {band}");
        if !skip {
            assert_eq!(sb.step_skipped + sb.composite_skipped, 0);
        }
    }
    println!("pillars 64 x 48, skipping: {sa:?}");
    assert!(sa.step_skipped + sa.composite_skipped > 0);
}

#[test]
fn core_holograms_report_and_unused_colour() {
    let (optics, mut mpi) = small();
    // Remove all blue light: the blue colour is then skipped (zero phases).
    let layers: Vec<_> = mpi
        .layers()
        .iter()
        .cloned()
        .map(|mut l| {
            l.colour[2].data_mut().iter_mut().for_each(|v| *v = 0.0);
            l
        })
        .collect();
    mpi = Mpi::new(mpi.diopters().to_vec(), layers).unwrap();
    let o = EngineOptions { colours: vec![Colour::Green, Colour::Blue], levels: Levels::Uniform(4), ..options() };
    let (set, report) = core_holograms(&mpi, &optics, &o, &indicatif::ProgressBar::hidden()).unwrap();
    assert_eq!(set.colours(), &[Colour::Green, Colour::Blue]);
    assert_eq!(report.colours_skipped, vec!["blue".to_string()]);
    assert!(set.phases(Colour::Blue).unwrap()[0].data().iter().all(|&p| p == 0.0));
    assert!(report.seconds_per_frame > 0.0 && report.working_set_bytes > 0 && report.crsd_halo_rows == 80);
    assert!(report.work.step_done > 0);
}

/// A sparse scene: a rectangle on 10 % of the pixels of 3 of the 21 layers.
fn sparse(optics: &Optics, like: &Mpi) -> Mpi {
    use rph_host::grid::Grid;
    use rph_host::mpi::MpiLayer;
    let (w, h) = (optics.width() as usize, optics.height() as usize);
    // 20 x 15 of 64 x 48 = 9.8 %.
    let inside = |x: usize, y: usize| (22..42).contains(&x) && (16..31).contains(&y);
    let layers = (0..like.layer_count())
        .map(|l| {
            if [5, 10, 15].contains(&l) {
                let c = Grid::from_fn(w, h, |x, y| if inside(x, y) { 0.6 } else { 0.0 });
                let a = Grid::from_fn(w, h, |x, y| if inside(x, y) { 1.0 } else { 0.0 });
                MpiLayer { colour: [c.clone(), c.clone(), c], alpha: a }
            } else {
                MpiLayer::transparent(w, h)
            }
        })
        .collect();
    Mpi::new(like.diopters().to_vec(), layers).unwrap()
}

#[test]
fn host_levers_keep_the_holograms() {
    // Skipping, the per-thread band split, a small band and AVX2 or SSE2, on the pillars and on a sparse
    // scene: bit-identical holograms (these levers are exact).
    let (optics, pillars) = small();
    let hidden = indicatif::ProgressBar::hidden();
    for mpi in [pillars.clone(), sparse(&optics, &pillars)] {
        let o = EngineOptions { colours: Colour::ALL.to_vec(), levels: Levels::Uniform(4), ..options() };
        let (a, ra) = core_holograms(&mpi, &optics, &o, &hidden).unwrap();
        for ob in [
            EngineOptions { skip: false, ..o.clone() },
            EngineOptions { split_bands: false, ..o.clone() },
            EngineOptions { band: 5, ..o.clone() },
            EngineOptions { allow_avx2: false, ..o.clone() },
        ] {
            let (b, _) = core_holograms(&mpi, &optics, &ob, &hidden).unwrap();
            for c in Colour::ALL {
                assert!(a.phases(c) == b.phases(c), "{c:?} {ob:?}");
            }
        }
        // The long-hop FFT is not an exact lever (different grids, hence different zero padding and wrap
        // of the hard-edged impulse response's tails); its accuracy is tested against the f64 hop in
        // tests/tests/longhop.rs. Here: the host's default grid is the smaller one.
        let om = EngineOptions { long_hop_fft: rph_host::engine::LongHopFft::Microfft, ..o.clone() };
        let (_, rm) = core_holograms(&mpi, &optics, &om, &hidden).unwrap();
        assert!(rm.long_hop_grid.0 * rm.long_hop_grid.1 > ra.long_hop_grid.0 * ra.long_hop_grid.1);
        assert!(ra.work.composite_skipped > 0);
    }
}
