//! `rph train`: learn linear amplitude encoders (LAE) for the core pipeline's phases.

use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::Args;

use super::ConfigOpt;
use super::progress::Progress;
use super::values::ColourSet;
use crate::train::schedule::Decay;
use crate::train::trainer::{Mode, Sampling, Settings, Trainer, train};
use rph_core::phase::Period;

/// Arguments of `rph train`.
#[derive(Args, Debug)]
pub struct TrainArgs {
    #[command(flatten)]
    config: ConfigOpt,
    /// Output directory: checkpoint.bin, lae.rlae (i16), lae_i8.rlae, scale.npy, bias.npy, report.json,
    /// log.csv. Created if missing; an existing checkpoint there is only continued with --resume.
    #[arg(long, value_name = "PATH")]
    out: PathBuf,
    /// Training resolution WxH (the LAE only fits runs at this size).
    #[arg(long, value_name = "WxH", default_value = "256x160", value_parser = parse_resolution)]
    resolution: (u32, u32),
    /// Time-multiplexed frames T, trained jointly (1..=1024).
    #[arg(long, default_value_t = 8, value_parser = clap::value_parser!(u32).range(1..=1024))]
    frames: u32,
    /// Layers in 3D (the optics' layer table is rebuilt with this count over the same diopter range).
    #[arg(long, default_value_t = 21)]
    layers: u32,
    /// Total Adam steps (with --resume: including those already done).
    #[arg(long, default_value_t = 1000)]
    steps: u64,
    /// Continue from OUT/checkpoint.bin (same settings; --steps may grow).
    #[arg(long)]
    resume: bool,
    /// Start from this LAE file instead of the identity: one trained for the same phases (--seed,
    /// --period, --frames), optics and --resolution, with the same --edge-map nodes if it has a map (a
    /// file without one starts the maps at 1). To fine-tune an encoder trained in a smaller window, carry
    /// it to this run's size first with `rph transfer --resolution WxH --edge-map CxR`. The report gives
    /// its validation before the first step. (--weight-decay still pulls towards the identity, not
    /// towards this file.)
    #[arg(long, value_name = "FILE", conflicts_with = "resume")]
    init: Option<PathBuf>,
    /// 2d: one opaque layer and one focal plane; 3d: every layer, the focal stack at every layer.
    #[arg(long, default_value = "3d", value_enum)]
    mode: Mode,
    /// 2D training images: every .png of this folder, resampled to the resolution (validation stays on
    /// random scenes).
    #[arg(long, value_name = "DIR")]
    images: Option<PathBuf>,
    /// Seed of the random phases: the LAE is tied to it (use the same --seed in rph holo / demo).
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Tile-periodic phases and one shared encoder cell: the phases repeat every P x P (or PxQ) pixels and
    /// so do s and b, trained as one P x Q cell per layer and frame with the gradients of all its copies
    /// summed (docs/TRAINING.md "Tile-shared encoders"). The LAE file stores the cell (format version 3)
    /// and binds the period: use it with the same --phase-period (rph holo takes it from the file).
    #[arg(long, value_name = "P|PxQ", value_parser = super::values::parse_period)]
    period: Option<Period>,
    /// With --period: an edge gain map per layer and frame, COLUMNSxROWS nodes (bilinear between them)
    /// multiplying the shared cell, so that the frame's edge zone (where light spread past the SLM is
    /// lost) gets its own brightness while the cell keeps the speckle correction. The LAE file is then
    /// format version 4. About one node per long-hop spread, e.g. 9x6 at 1280x800 and 100 mm. For a frame
    /// too large to train (3D at display size), train a window wider and taller than two long-hop spreads
    /// and carry its file to the full frame with `rph transfer`.
    #[arg(long, value_name = "COLUMNSxROWS", value_parser = super::values::parse_nodes)]
    edge_map: Option<(u32, u32)>,
    /// Colours to train: any of r, g, b (e.g. "g" or "rgb").
    #[arg(long, default_value = "g", value_parser = super::values::parse_colours)]
    colours: ColourSet,
    /// Peak Adam learning rate (after --warmup; then --decay).
    #[arg(long, default_value_t = 0.02)]
    lr: f64,
    /// Steps of linear learning-rate warm-up.
    #[arg(long, default_value_t = 50)]
    warmup: u64,
    /// After the warm-up: cosine (to --lr-final x --lr at --schedule-steps) or constant.
    #[arg(long, default_value = "cosine", value_enum)]
    decay: Decay,
    /// The step at which the cosine reaches its floor (default: --steps). A resume keeps the checkpoint's,
    /// so a run cut short and resumed follows its original plan.
    #[arg(long)]
    schedule_steps: Option<u64>,
    /// The cosine's floor as a fraction of --lr.
    #[arg(long, default_value_t = 0.05)]
    lr_final: f64,
    /// Learning rate of the bias b as a multiple of --lr (s and b have different units: s multiplies an
    /// amplitude in [0, 1], b adds to it).
    #[arg(long, default_value_t = 1.0)]
    lr_bias_scale: f64,
    /// Decoupled weight decay towards the identity (s -> 1, b -> 0) per unit learning rate: a regulariser
    /// against fitting single scenes.
    #[arg(long, default_value_t = 0.0)]
    weight_decay: f64,
    /// fresh: a new random scene at every step (seeds --train-first + step mod --train-count), so no scene
    /// repeats; pool: --train-count scenes prepared once and drawn at random (--images is always a pool).
    #[arg(long, default_value = "fresh", value_enum)]
    sampling: Sampling,
    /// Validate and export the exponential moving average of the parameters with this decay (0: the last
    /// step's parameters). 0.99 averages about the last 100 steps: one scene per step makes Adam's steps
    /// jitter around the optimum, and the average removes most of that jitter without lowering the rate.
    #[arg(long, default_value_t = 0.0)]
    average: f64,
    /// Shape-count multiplier of the fresh training scenes (validation keeps the plain `random` scenes):
    /// in 3D a `random` scene covers each of the 21 layers only sparsely, and a layer's s and b get a
    /// gradient only where it has content, so denser training scenes give every parameter more updates
    /// per step at the same cost.
    #[arg(long, default_value_t = 1.0)]
    train_density: f64,
    /// Focal planes sampled per step in 3D (validation always uses all).
    #[arg(long, default_value_t = 3)]
    planes_per_step: usize,
    /// Training scenes: `random` seeds FIRST..FIRST+COUNT.
    #[arg(long, default_value_t = 100_000)]
    train_first: u64,
    /// Number of training scenes (with --sampling fresh, the seeds cycle after this many steps).
    #[arg(long, default_value_t = 1_000_000)]
    train_count: u64,
    /// Validation scenes: seeds FIRST..FIRST+COUNT (must not overlap the training seeds).
    #[arg(long, default_value_t = 9000)]
    val_first: u64,
    /// Number of validation scenes (the same seeds for every run, so runs compare).
    #[arg(long, default_value_t = 12)]
    val_count: u64,
    /// Steps between checkpoints (an interruption loses at most this many).
    #[arg(long, default_value_t = 50)]
    checkpoint_every: u64,
    /// Steps between validations.
    #[arg(long, default_value_t = 100)]
    validate_every: u64,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
}

fn parse_resolution(s: &str) -> Result<(u32, u32), String> {
    super::values::parse_wxh(s, 1..=u32::MAX, "256x160")
}

/// The trainer's colour indices, ascending.
fn colour_indices(set: &ColourSet) -> Vec<usize> {
    let mut v: Vec<usize> = set.0.iter().map(|c| c.index()).collect();
    v.sort_unstable();
    v
}

/// Runs `rph train`.
pub fn run(args: &TrainArgs) -> Result<()> {
    let base = crate::config::load_optics(args.config.config.as_deref())?;
    let settings = Settings {
        mode: args.mode,
        width: args.resolution.0,
        height: args.resolution.1,
        layers: if args.mode == Mode::TwoD { 1 } else { args.layers },
        frames: args.frames,
        seed: args.seed,
        colours: colour_indices(&args.colours),
        lr: args.lr,
        planes_per_step: args.planes_per_step,
        train_seeds: (args.train_first, args.train_count),
        val_seeds: (args.val_first, args.val_count),
        images: args.images.clone(),
        checkpoint_every: args.checkpoint_every,
        validate_every: args.validate_every,
        sampling: args.sampling,
        warmup: args.warmup,
        decay: args.decay,
        schedule_steps: args.schedule_steps.unwrap_or(args.steps),
        lr_final: args.lr_final,
        lr_bias_scale: args.lr_bias_scale,
        weight_decay: args.weight_decay,
        train_density: args.train_density,
        average: args.average,
        period: args.period.map(|p| (p.x(), p.y())),
        edge_map: args.edge_map,
        init: args.init.clone(),
    };
    settings.check()?;
    let ckpt = args.out.join("checkpoint.bin");
    if ckpt.exists() && !args.resume {
        anyhow::bail!(
            "{} already holds a checkpoint: pass --resume to continue it, or choose another --out",
            args.out.display()
        );
    }
    if args.resume && !ckpt.exists() {
        anyhow::bail!("--resume: {} does not exist (nothing to continue)", ckpt.display());
    }
    if args.out.exists() && !args.out.is_dir() {
        anyhow::bail!("--out {}: exists and is not a directory", args.out.display());
    }
    let progress = Progress::new(args.quiet);
    progress.note("preparing scenes, targets and models ...");
    // Everything that can refuse the run does so before the output directory is made.
    let mut trainer = Trainer::new(&base, settings)?;
    if let Some(path) = &args.init {
        let lae = crate::io::lae_file::LaeData::load(path)?;
        crate::train::init::start_from(&mut trainer, &lae)?;
        progress.note(&format!("starting from {}", path.display()));
    }
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("{}: cannot create the directory", args.out.display()))?;
    if args.resume {
        trainer.resume(&ckpt)?;
        progress.note(&format!("resumed at step {}", trainer.step));
    }
    let sh = trainer.shape();
    let (l, t, c) = (sh.layers, sh.frames, trainer.states.len());
    let area = match trainer.settings.period {
        Some((px, py)) => format!("one {px}x{py} cell"),
        None => format!("{}x{}", sh.w, sh.h),
    };
    let map = match trainer.settings.edge_map {
        Some((mx, my)) => format!(" + {l} x {t} x {c} edge gain maps of {mx}x{my} nodes"),
        None => String::new(),
    };
    progress.note(&format!(
        "{} parameters ({l} layers x {t} frames x {c} colours x {area} x 2{map})",
        trainer.parameter_count()
    ));
    let grids: Vec<String> = trainer.grids().iter().map(|(w, h)| format!("{w}x{h}")).collect();
    progress.note(&format!("long-hop / viewer FFT grid per colour: {}", grids.join(", ")));
    let bar = progress.bar(args.steps, "training");
    let report = train(&mut trainer, args.steps, &args.out, &bar)?;
    bar.finish();
    let mut csv = String::from("step,loss,val_psnr_db,it_per_s\n");
    for p in &report.history {
        let v = p.val_psnr.map_or(String::new(), |v| format!("{v:.4}"));
        csv += &format!("{},{:.6},{},{:.4}\n", p.step, p.loss, v, p.it_per_s);
    }
    crate::io::atomic::write_file(&args.out.join("log.csv"), csv.as_bytes())?;
    crate::io::atomic::write_file(&args.out.join("report.json"), serde_json::to_string_pretty(&report)?.as_bytes())?;
    say_out!(
        "validation PSNR: amplitude discard {:.2} dB, LAE {:.2} dB (gain {:+.2} dB); i16 file {:.2} dB, i8 file {:.2} dB",
        report.baseline.mean_db,
        report.trained.mean_db,
        report.trained.mean_db - report.baseline.mean_db,
        report.exported_i16.mean_db,
        report.exported_i8.mean_db
    )?;
    if let Some(s) = &report.start {
        say_out!(
            "the --init file before the first step: {:.2} dB (gain {:+.2} dB)",
            s.mean_db,
            s.mean_db - report.baseline.mean_db
        )?;
    }
    let (a, b) = (report.split_baseline, report.split_trained);
    say_out!(
        "targets blurred by the SLM aperture's intensity PSF (the many-frame limit of random phases): {:.2} dB",
        report.incoherent_limit_db
    )?;
    say_out!(
        "error split (PSNR of each part alone): amplitude discard smooth {:.2} / fine {:.2} dB, LAE smooth {:.2} / \
         fine {:.2} dB (smooth: {}x{} px box; see maps.png)",
        a.smooth_db,
        a.fine_db,
        b.smooth_db,
        b.fine_db,
        2 * crate::train::maps::SMOOTH_RADIUS + 1,
        2 * crate::train::maps::SMOOTH_RADIUS + 1
    )?;
    if let (Some(i), Some(e)) = (report.trained.interior_db, report.trained.edge_db) {
        let (bi, be) = (report.baseline.interior_db.unwrap_or(f64::NAN), report.baseline.edge_db.unwrap_or(f64::NAN));
        say_out!(
            "interior (farther than the long hop's spread from every edge): {bi:.2} -> {i:.2} dB ({:+.2}); \
             edge zone {be:.2} -> {e:.2} dB ({:+.2})",
            i - bi,
            e - be
        )?;
    }
    if let Some(x) = report.harmonic_excess_db {
        say_out!(
            "harmonic excess of the error at the phase period (0 dB: nothing repeats): amplitude discard {:.2} dB, \
             LAE {:.2} dB",
            x.baseline,
            x.trained
        )?;
    }
    say_out!(
        "{} steps in {:.1} s ({:.3} it/s); wrote {}",
        report.steps,
        report.train_seconds,
        report.it_per_s,
        args.out.display()
    )?;
    Ok(())
}
