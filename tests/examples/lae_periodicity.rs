//! Does a trained tile-periodic LAE print its tile into the image? The reconstruction's error with the
//! LAE against amplitude discard with the same periodic phases (and with free per-pixel phases, the
//! metric's null), in focus and defocused, at T = 1 and at the file's T: focal-stack PSNR and the
//! harmonic excess at the LAE's period (`rph_host::metrics::periodicity`: the error's power at the
//! period's harmonics over its power half-way between them; 0 dB when nothing repeats).
//!
//! `cargo run --release -p rph-tests --example lae_periodicity -- RUN_DIR [SCENE_SEED] [OUT]`: RUN_DIR an
//! `rph train` output (its `optics.toml` and `lae_i8.rlae`, format version 3 or 4), SCENE_SEED the seed
//! of a `random` scene on those optics (default 9000, the first validation scene), OUT a folder for
//! 256 x 256 crops of the reconstructions (default: none). Green. Planes: every layer's distance (each in
//! focus for its own layer) and, for a one-layer (2D) run, the same image seen 2.5 and 5 mm nearer the
//! SLM (defocused by half and all of the default volume's depth).

use std::path::{Path, PathBuf};
use std::sync::Arc;

use indicatif::ProgressBar;
use rph_core::optics::Colour;
use rph_host::engine::{EngineOptions, core_holograms};
use rph_host::grid::{Grid, Plane};
use rph_host::holo::Levels;
use rph_host::io::image::{Encoding, write_rgb8};
use rph_host::io::lae_file::LaeData;
use rph_host::metrics::{least_squares_scale, periodicity::harmonic_excess_db, psnr::psnr_least_squares};
use rph_host::reference::asm::{AsmOptions, AsmPropagator};
use rph_host::reference::target_stack::{TargetStackParams, target_focal_stack_of};
use rph_host::reference::viewer::focal_stack;
use rph_host::scene::{SceneKind, SceneParams};

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let run = PathBuf::from(args.first().expect("usage: lae_periodicity RUN_DIR [SCENE_SEED] [OUT]"));
    let scene_seed: u64 = args.get(1).map_or(9000, |s| s.parse().expect("SCENE_SEED: a whole number"));
    let out: Option<PathBuf> = args.get(2).map(PathBuf::from);
    if let Some(o) = &out {
        std::fs::create_dir_all(o).expect("OUT: cannot create it");
    }
    let optics = rph_host::config::load_optics(Some(&run.join("optics.toml"))).expect("RUN_DIR/optics.toml");
    let lae = Arc::new(LaeData::load(&run.join("lae_i8.rlae")).expect("RUN_DIR/lae_i8.rlae"));
    let period = lae.period().expect("a tile-periodic LAE (format version 3 or 4)");
    let (frames, seed) = (lae.header().frames, lae.seed().unwrap_or(1));
    let colour = Colour::Green;
    let (w, h) = (optics.width() as usize, optics.height() as usize);
    let mut distances: Vec<f64> = optics.layers().map(|l| l.distance_m).collect();
    if distances.len() == 1 {
        distances.extend([distances[0] - 0.0025, distances[0] - 0.005]);
    }
    let mpi = SceneKind::Random.generate(&SceneParams::for_optics(scene_seed, &optics), &optics).expect("scene");
    let stack = TargetStackParams { focus_m: Some(distances.clone()), ..TargetStackParams::default() };
    let targets: Vec<Plane> = target_focal_stack_of(&mpi, &optics, &stack, &[colour])
        .expect("targets")
        .into_iter()
        .map(|mut v| v.remove(0))
        .collect();
    let (px, py) = (period.x() as usize, period.y() as usize);
    println!(
        "{w} x {h}, {} layer(s), T = {frames}, seed {seed}, period {px} x {py}, random scene {scene_seed}, {}",
        optics.layer_count(),
        colour.name()
    );
    println!("planes (mm from the SLM): {:?}", distances.iter().map(|d| (d * 1e4).round() / 10.0).collect::<Vec<_>>());
    println!();
    println!("| encoder | phases | T | PSNR per plane (dB) | harmonic excess per plane (dB) |");
    println!("|---|---|---|---|---|");
    let prop = AsmPropagator::new();
    let cases =
        [("amplitude discard", None, false), ("amplitude discard", Some(period), false), ("LAE", Some(period), true)];
    for (name, phase_period, with_lae) in cases {
        let options = EngineOptions {
            phase_period,
            lae: with_lae.then(|| lae.clone()),
            ..EngineOptions::new(vec![colour], frames, seed, Levels::Continuous)
        };
        let (set, _) = core_holograms(&mpi, &optics, &options, &ProgressBar::hidden()).expect("holograms");
        let phases = set.phases(colour).expect("the colour's phases").to_vec();
        let label = if phase_period.is_some() { format!("period {px} x {py}") } else { "free".to_string() };
        for t in [1, frames] {
            let recon =
                focal_stack(&prop, &phases[..t as usize], &optics, colour, Some(&distances), &AsmOptions::default())
                    .expect("focal stack");
            let (mut psnr, mut excess) = (Vec::new(), Vec::new());
            for (j, (r, target)) in recon.iter().zip(&targets).enumerate() {
                let peak = target.data().iter().fold(0.0f64, |m, &v| m.max(v));
                psnr.push(psnr_least_squares(r, target, peak).expect("PSNR").db);
                let s = least_squares_scale(r, target).expect("scale");
                let error = Plane::from_fn(w, h, |x, y| s * r.data()[y * w + x] - target.data()[y * w + x]);
                excess.push(harmonic_excess_db(&error, (px, py)).expect("excess"));
                if let Some(o) = &out
                    && j == 0
                {
                    let file = format!("{}_{}_t{t}.png", if with_lae { "lae" } else { "ad" }, label.replace(' ', ""));
                    let side = 256.min(w).min(h);
                    save_crop(&o.join(file), r, s, ((w - side) / 2, (h - side) / 2), side);
                }
            }
            let show = |v: &[f64]| v.iter().map(|x| format!("{x:.2}")).collect::<Vec<_>>().join(" / ");
            println!("| {name} | {label} | {t} | {} | {} |", show(&psnr), show(&excess));
        }
    }
}

/// A `side x side` crop of `plane` at `at`, scaled by `s` and shown as grey in [0, 1] (sRGB-encoded by
/// the writer).
fn save_crop(path: &Path, plane: &Plane, s: f64, (x0, y0): (usize, usize), side: usize) {
    let w = plane.shape().0;
    let g = Grid::from_fn(side, side, |x, y| (s * plane.data()[(y0 + y) * w + x0 + x]).clamp(0.0, 1.0) as f32);
    write_rgb8(path, [&g, &g, &g], Encoding::Linear).expect("writing a picture");
}
