//! Seconds per RGB frame of the core engine (`rph_host::engine::core_holograms`, what `rph holo` runs) at
//! 1280 x 800, 21 layers, default kernel, Q4.12, with each speed lever switched off in turn, on three
//! scenes built in memory (no PNG I/O in the timing):
//! - `pillars`: the `rph scene pillars` scene;
//! - `dense`: every layer covered everywhere (alpha 0.5, a texture in every colour);
//! - `sparse`: content on 10 % of the pixels (one centred rectangle) of 3 of the 21 layers (5, 10, 15).
//!
//! `cargo run --release -p rph-tests --example engine_speed -- [FRAMES] [REPS]` (default 1 frame, 3
//! repetitions; the minimum is printed, the machine being shared). It also checks that the sparse scene's
//! holograms are identical with skipping on and off. A third argument `pillars` runs only the first row
//! (for profiling; only that scene is built). CPU seconds (all threads) are printed too: on a shared machine they move less than
//! wall time.

use std::time::Instant;

use indicatif::ProgressBar;
use rph_core::optics::{Colour, Optics, OpticsParams};
use rph_host::engine::{EngineOptions, EngineReport, LongHopFft, core_holograms};
use rph_host::grid::Grid;
use rph_host::holo::Levels;
use rph_host::mpi::{Mpi, MpiLayer};
use rph_host::scene::{SceneKind, SceneParams};

fn dense(optics: &Optics, pillars: &Mpi) -> Mpi {
    let (w, h) = (optics.width() as usize, optics.height() as usize);
    let layers = (0..pillars.layer_count())
        .map(|l| {
            let tex =
                |c: usize| Grid::from_fn(w, h, move |x, y| 0.25 + 0.25 * (((x / 7 + y / 5 + l + c) % 4) as f32) / 3.0);
            MpiLayer { colour: [tex(0), tex(1), tex(2)], alpha: Grid::new(w, h, 0.5) }
        })
        .collect();
    Mpi::new(pillars.diopters().to_vec(), layers).expect("dense MPI")
}

fn sparse(optics: &Optics, pillars: &Mpi) -> Mpi {
    let (w, h) = (optics.width() as usize, optics.height() as usize);
    // 405 x 253 = 102,465 pixels = 10.0 % of 1280 x 800.
    let (rw, rh) = ((w as f64 * 0.3162).round() as usize, (h as f64 * 0.3162).round() as usize);
    let (x0, y0) = ((w - rw) / 2, (h - rh) / 2);
    let inside = move |x: usize, y: usize| x >= x0 && x < x0 + rw && y >= y0 && y < y0 + rh;
    let layers = (0..pillars.layer_count())
        .map(|l| {
            if [5, 10, 15].contains(&l) {
                let c = Grid::from_fn(w, h, move |x, y| if inside(x, y) { 0.6 } else { 0.0 });
                let a = Grid::from_fn(w, h, move |x, y| if inside(x, y) { 1.0 } else { 0.0 });
                MpiLayer { colour: [c.clone(), c.clone(), c], alpha: a }
            } else {
                MpiLayer::transparent(w, h)
            }
        })
        .collect();
    Mpi::new(pillars.diopters().to_vec(), layers).expect("sparse MPI")
}

/// CPU seconds of this process so far (all threads, user + system), from /proc (0 where absent).
fn cpu_seconds() -> f64 {
    let stat = std::fs::read_to_string("/proc/self/stat").unwrap_or_default();
    let fields: Vec<&str> = stat.rsplit(')').next().unwrap_or("").split_whitespace().collect();
    let tick = |i: usize| fields.get(i).and_then(|v| v.parse::<f64>().ok()).unwrap_or(0.0);
    (tick(11) + tick(12)) / 100.0 // utime, stime in clock ticks (USER_HZ = 100 on Linux)
}

/// The fastest of `reps` runs: wall seconds per frame, CPU seconds per frame, its report.
fn time(mpi: &Mpi, optics: &Optics, o: &EngineOptions, reps: usize) -> (f64, f64, EngineReport) {
    let mut best: Option<(f64, f64, EngineReport)> = None;
    for _ in 0..reps {
        let (t, c) = (Instant::now(), cpu_seconds());
        let (_, report) = core_holograms(mpi, optics, o, &ProgressBar::hidden()).expect("core holograms");
        let s = t.elapsed().as_secs_f64() / o.frames as f64;
        let cpu = (cpu_seconds() - c) / o.frames as f64;
        if best.as_ref().is_none_or(|b| s < b.0) {
            best = Some((s, cpu, report));
        }
    }
    best.expect("reps >= 1")
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let frames: u32 = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(1);
    let reps: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(3).max(1);
    let only_first = args.get(3).is_some_and(|s| s == "pillars");
    let optics = OpticsParams::default().validate().expect("default optics");
    let (w, h) = (optics.width() as usize, optics.height() as usize);
    let pillars = SceneKind::Pillars.generate(&SceneParams { seed: 0, width: w, height: h }, &optics).expect("pillars");
    let mut scenes = vec![("pillars", pillars.clone())];
    if !only_first {
        scenes.push(("dense", dense(&optics, &pillars)));
        scenes.push(("sparse", sparse(&optics, &pillars)));
    }
    let base = EngineOptions::new(Colour::ALL.to_vec(), frames, 0, Levels::TiPlm);
    let levers: Vec<(&str, EngineOptions)> = vec![
        ("all levers", base.clone()),
        ("no AVX-512 (AVX2 passes)", EngineOptions { allow_avx512: false, ..base.clone() }),
        ("no AVX2 (SSE2 passes)", EngineOptions { allow_avx2: false, ..base.clone() }),
        ("one band per colour", EngineOptions { split_bands: false, ..base.clone() }),
        ("two bands per colour (band 400)", EngineOptions { band: 400, ..base.clone() }),
        ("atan2 quantiser", EngineOptions { fast_phase: false, ..base.clone() }),
        ("unfused long hop", EngineOptions { long_hop_fft: LongHopFft::RustfftUnfused, ..base.clone() }),
        ("microfft 2048^2 long hop", EngineOptions { long_hop_fft: LongHopFft::Microfft, ..base.clone() }),
        ("skipping off", EngineOptions { skip: false, ..base.clone() }),
    ];
    println!("{w} x {h}, {} layers, T = {frames}, min of {reps}", optics.layer_count());
    println!(
        "| scene | configuration | s per RGB frame | CPU s per frame | setup s | steady s per frame | kernels | C-RSD | long hop | \
         quantise | composited / skipped (M pixel-layers) | long-hop grid |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|");
    // One untimed run first, so that the first row does not pay for the process's first page faults and
    // the thread pool's start.
    let _ = core_holograms(&scenes[0].1, &optics, &base, &ProgressBar::hidden());
    let mut dense_s = 0.0;
    for (name, mpi) in &scenes {
        for (lever, o) in &levers {
            if *name != "pillars" && !matches!(*lever, "all levers" | "skipping off") {
                continue;
            }
            if only_first && !(*name == "pillars" && *lever == "all levers") {
                continue;
            }
            let (s, cpu, r) = time(mpi, &optics, o, reps);
            let st = r.stages;
            println!(
                "| {name} | {lever} | {s:.3} | {cpu:.2} | {:.3} | {:.3} | {:.3} | {:.3} | {:.3} | {:.3} | {:.1} / {:.1} | {} x {} |",
                r.setup_seconds,
                r.steady_seconds_per_frame,
                st.kernels,
                st.crsd,
                st.long_hop,
                st.quantise,
                r.work.composite_done as f64 / 1e6,
                r.work.composite_skipped as f64 / 1e6,
                r.long_hop_grid.0,
                r.long_hop_grid.1
            );
            if *name == "dense" && *lever == "all levers" {
                dense_s = r.steady_seconds_per_frame;
            }
            if *name == "sparse" && *lever == "all levers" {
                println!(
                    "| sparse | dense / sparse (steady) | {:.1}x | | | | | | | | | |",
                    dense_s / r.steady_seconds_per_frame
                );
            }
        }
    }
    if only_first {
        return;
    }
    let (_, sp) = &scenes[2];
    let on = core_holograms(sp, &optics, &base, &ProgressBar::hidden()).expect("skip on").0;
    let off =
        core_holograms(sp, &optics, &EngineOptions { skip: false, ..base }, &ProgressBar::hidden()).expect("off").0;
    let same = Colour::ALL.iter().all(|&c| on.phases(c) == off.phases(c));
    println!("sparse scene, skipping on vs off: holograms identical = {same}");
    assert!(same);
}
