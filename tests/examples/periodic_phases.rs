//! Tile-periodic random phases without an encoder, against independent per-pixel phases, on the demo
//! scene (`pillars`, seed 0) at the display's size: the focal-stack PSNR of the amplitude-discarded
//! holograms against the target focal stack, and how much of the reconstruction's error repeats with the
//! tile (`rph_host::metrics::periodicity`: the error's power at the tile's harmonics over its power
//! elsewhere, 0 dB when nothing repeats).
//!
//! `cargo run --release -p rph-tests --example periodic_phases -- [COLOUR] [PERIODS] [OUT]`: COLOUR one of
//! r, g, b (default g), PERIODS comma-separated (default 256,128,64,32), OUT a folder for the pictures
//! (default: none). T = 1 and T = 8 from the same frames (the first one, and all eight); planes: every
//! layer's distance (21), each in focus for its own layer and defocused for the others. The free-phase
//! rows, measured at every period, give the metric's null on this scene (error that does not repeat).

use std::path::PathBuf;
use std::time::Instant;

use indicatif::ProgressBar;
use rph_core::optics::{Colour, Optics, OpticsParams};
use rph_core::phase::Period;
use rph_host::engine::{EngineOptions, core_holograms};
use rph_host::grid::{Grid, Plane};
use rph_host::holo::Levels;
use rph_host::io::image::{Encoding, write_rgb8};
use rph_host::metrics::{least_squares_scale, periodicity::harmonic_excess_db, psnr::psnr_least_squares};
use rph_host::reference::asm::{AsmOptions, AsmPropagator};
use rph_host::reference::target_stack::{TargetStackParams, target_focal_stack_of};
use rph_host::reference::viewer::focal_stack;
use rph_host::scene::{SceneKind, SceneParams};

const FRAMES: u32 = 8;

struct Row {
    label: String,
    frames: u32,
    psnr_db: Vec<f64>,
    /// Per period measured at (one, except in the working row of the free phases), per plane.
    excess_db: Vec<Vec<f64>>,
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let colour = match args.first().map(String::as_str).unwrap_or("g") {
        "r" => Colour::Red,
        "b" => Colour::Blue,
        _ => Colour::Green,
    };
    let periods: Vec<usize> = args
        .get(1)
        .map_or("256,128,64,32", String::as_str)
        .split(',')
        .map(|p| p.trim().parse().expect("PERIODS: comma-separated whole numbers"))
        .collect();
    let out: Option<PathBuf> = args.get(2).map(PathBuf::from);
    if let Some(o) = &out {
        std::fs::create_dir_all(o).expect("OUT: cannot create it");
    }
    let optics: Optics = OpticsParams::default().validate().expect("default optics");
    let (w, h) = (optics.width() as usize, optics.height() as usize);
    let t0 = Instant::now();
    let mpi = SceneKind::Pillars.generate(&SceneParams::for_optics(0, &optics), &optics).expect("scene");
    let distances: Vec<f64> = optics.layers().map(|l| l.distance_m).collect();
    let targets: Vec<Plane> = target_focal_stack_of(&mpi, &optics, &TargetStackParams::default(), &[colour])
        .expect("targets")
        .into_iter()
        .map(|mut v| v.remove(0))
        .collect();
    eprintln!(
        "{} x {}, {} planes, {}: scene and targets in {:.1} s",
        w,
        h,
        distances.len(),
        colour.name(),
        t0.elapsed().as_secs_f64()
    );
    let prop = AsmPropagator::new();
    let mut rows: Vec<Row> = Vec::new();
    let mut cases: Vec<Option<usize>> = vec![None];
    cases.extend(periods.iter().map(|&p| Some(p)));
    for case in cases {
        let t = Instant::now();
        let options = EngineOptions {
            phase_period: case.and_then(|p| Period::new(p as u32, p as u32)),
            ..EngineOptions::new(vec![colour], FRAMES, 0, Levels::Continuous)
        };
        let (set, _) = core_holograms(&mpi, &optics, &options, &ProgressBar::hidden()).expect("holograms");
        let phases = set.phases(colour).expect("the colour's phases").to_vec();
        let label = case.map_or("independent".to_string(), |p| format!("period {p}"));
        for frames in [1, FRAMES] {
            let recon = focal_stack(
                &prop,
                &phases[..frames as usize],
                &optics,
                colour,
                Some(&distances),
                &AsmOptions::default(),
            )
            .expect("focal stack");
            // The free rows are measured at every period asked for: the metric's null on this scene.
            let at: Vec<usize> = case.map_or(periods.clone(), |p| vec![p]);
            let mut row =
                Row { label: label.clone(), frames, psnr_db: Vec::new(), excess_db: vec![Vec::new(); at.len()] };
            for (j, (r, target)) in recon.iter().zip(&targets).enumerate() {
                let peak = target.data().iter().fold(0.0f64, |m, &v| m.max(v));
                row.psnr_db.push(psnr_least_squares(r, target, peak).expect("PSNR").db);
                let s = least_squares_scale(r, target).expect("scale");
                let error = Plane::from_fn(w, h, |x, y| s * r.data()[y * w + x] - target.data()[y * w + x]);
                for (k, &p) in at.iter().enumerate() {
                    row.excess_db[k].push(harmonic_excess_db(&error, (p, p)).expect("excess"));
                }
                if let Some(o) = &out
                    && (j == 0 || j == distances.len() / 2)
                {
                    let name = format!("{}_t{frames}_plane{j:02}.png", label.replace(' ', ""));
                    save_crop(&o.join(name), r, s, (w / 2 - 128, h / 2 - 128), 256);
                }
            }
            for (k, &p) in at.iter().enumerate() {
                let label = if case.is_some() { row.label.clone() } else { format!("independent, at period {p}") };
                rows.push(Row {
                    label,
                    frames,
                    psnr_db: row.psnr_db.clone(),
                    excess_db: vec![row.excess_db[k].clone()],
                });
            }
        }
        eprintln!("{label}: {:.1} s", t.elapsed().as_secs_f64());
    }
    println!("| phases | T | mean PSNR (dB) | PSNR - independent (dB) | harmonic excess mean / max (dB) |");
    println!("|---|---|---|---|---|");
    for r in &rows {
        let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
        let base = rows
            .iter()
            .find(|b| b.label.starts_with("independent") && b.frames == r.frames)
            .map_or(0.0, |b| mean(&b.psnr_db));
        let max = r.excess_db[0].iter().fold(f64::NEG_INFINITY, |m, &v| m.max(v));
        println!(
            "| {} | {} | {:.2} | {:+.2} | {:.2} / {:.2} |",
            r.label,
            r.frames,
            mean(&r.psnr_db),
            mean(&r.psnr_db) - base,
            mean(&r.excess_db[0]),
            max
        );
    }
    println!(
        "(per plane PSNR, first row: {:?})",
        rows[0].psnr_db.iter().map(|v| (v * 100.0).round() / 100.0).collect::<Vec<_>>()
    );
    eprintln!("total {:.1} s", t0.elapsed().as_secs_f64());
}

/// A `side x side` crop of `plane` at `at`, scaled by `s` and shown as grey in [0, 1] (sRGB-encoded by
/// the writer).
fn save_crop(path: &std::path::Path, plane: &Plane, s: f64, (x0, y0): (usize, usize), side: usize) {
    let w = plane.shape().0;
    let g = Grid::from_fn(side, side, |x, y| (s * plane.data()[(y0 + y) * w + x0 + x]).clamp(0.0, 1.0) as f32);
    write_rgb8(path, [&g, &g, &g], Encoding::Linear).expect("writing a picture");
}
