//! `rph holo`: an MPI directory in, a hologram directory out.

use std::path::PathBuf;
use std::sync::Arc;

use std::time::Instant;

use anyhow::{Context, Result};
use rph_core::kernel::Design;
use rph_core::phase::Period;

use super::progress::Progress;
use super::values::ColourSet;
use super::{ConfigOpt, OutputOpt};
use crate::budget::{self, Estimate};
use crate::engine::{Arithmetic, EngineOptions, core_holograms};
use crate::holo::{HoloOptions, Levels, reference_holograms_with_lae};
use crate::io::atomic::{self, AtomicDir, Existing};
use crate::io::holo_dir;
use crate::io::lae_file::LaeData;
use crate::io::mpi_dir;

/// Arguments of `rph holo`.
#[derive(clap::Args, Debug)]
pub struct HoloArgs {
    /// The MPI directory (layer_NN.png + mpi.toml); its layers must match the optics' layer table.
    mpi_dir: PathBuf,
    /// Output hologram directory (holo.json + phase_<colour>_<frame>.npy and .png); refused if it exists
    /// and is not empty, unless --force.
    #[arg(long, value_name = "DIR")]
    out: PathBuf,
    /// Time-multiplexed frames per colour, 1..=1024 [default: 1, or the --lae file's frames].
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=holo_dir::MAX_FRAMES as i64))]
    frames: Option<u32>,
    /// Seed of the random phases [default: 0, or the seed the --lae file was trained for].
    #[arg(long)]
    seed: Option<u64>,
    /// Tile-periodic random phases: each plane's phase is one random P x P (or PxQ) tile repeated over
    /// the frame (what lets a tile-shared encoder serve every copy; docs/TRAINING.md "Periodic phases");
    /// default: every pixel its own phase, or the period the --lae file was trained for (an LAE of
    /// `rph train --period`; another period than the file's is refused). A period at least the frame's size
    /// changes nothing.
    #[arg(long, value_name = "P|PxQ", value_parser = super::values::parse_period)]
    phase_period: Option<Period>,
    /// Colours to compute: any of r, g, b.
    #[arg(long, default_value = "rgb", value_parser = super::values::parse_colours)]
    colours: ColourSet,
    /// SLM phase levels after amplitude discard: none (continuous), plm (TI PLM 16 levels) or uniform:BITS.
    #[arg(long, default_value = "none")]
    levels: Levels,
    /// Which engine: core (the rph-core C-RSD pipeline, fixed point by default) or reference (exact f64
    /// ASM per gap, slow).
    #[arg(long, default_value = "core", value_parser = ["core", "reference"])]
    engine: String,
    /// C-RSD kernel side K (odd, 3..=13).
    #[arg(long, default_value_t = 9, value_parser = parse_kernel_size)]
    kernel_size: u32,
    /// C-RSD kernel design.
    #[arg(long, value_enum, default_value_t = DesignArg::BandFit)]
    kernel_design: DesignArg,
    /// Separable kernels (two 1-D passes); `--separable false` for full 2-D kernels.
    #[arg(long, default_value_t = true, action = clap::ArgAction::Set)]
    separable: bool,
    /// C-RSD field arithmetic: fixed (Q4.12) or f32.
    #[arg(long, default_value = "fixed", value_enum)]
    arithmetic: Arithmetic,
    /// Output rows per pipeline band (default: the whole frame, no halo recomputation).
    #[arg(long, value_name = "ROWS", value_parser = clap::value_parser!(u32).range(1..))]
    band: Option<u32>,
    /// A learned linear amplitude encoder file (docs/LAE_FORMAT.md): each layer's amplitude becomes
    /// s * A + b; its layers, frames, colours and size must fit the optics and the run.
    #[arg(long, value_name = "PATH")]
    lae: Option<PathBuf>,
    /// Compute zero fields and transparent rows too (the output is the same; for timing).
    #[arg(long)]
    no_skip: bool,
    /// Cross runs of transparent layers in merged steps of at most this many gaps (1: off, exact). Faster
    /// on scenes with empty layers, at a measured error (docs/ACCURACY.md, "Merged kernels": 2 gaps
    /// at K = 9 adds about a fifth to the C-RSD error against exact ASM over those gaps).
    #[arg(long, value_name = "GAPS", default_value_t = 1, conflicts_with = "no_skip",
          value_parser = clap::value_parser!(u32).range(1..=20))]
    merge_gaps: u32,
    /// No progress bars.
    #[arg(long)]
    quiet: bool,
    #[command(flatten)]
    config: ConfigOpt,
    #[command(flatten)]
    output: OutputOpt,
}

fn parse_kernel_size(s: &str) -> Result<u32, String> {
    match s.parse::<u32>() {
        Ok(k) if rph_core::kernel::SUPPORTED_K.contains(&k) => Ok(k),
        _ => Err(format!("{s:?}: expected an odd kernel size in 3..=13")),
    }
}

/// `--kernel-design`: the core's [`Design`] as clap spells it (the core is no_std and has no clap, so the
/// derive sits on this mirror).
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
enum DesignArg {
    /// Least squares inside 0.8 Nyquist with max |G| <= 1 (the default, chosen by `rph bench`).
    #[value(name = "band-fit", alias = "bandfit")]
    BandFit,
    /// Full-band least squares with max |G| <= 1: closer per frame, twice as slow.
    #[value(name = "crop-bounded", alias = "bounded")]
    CropBounded,
    /// Plain crop of the impulse response (gain above 1).
    Crop,
}

impl From<DesignArg> for Design {
    fn from(d: DesignArg) -> Design {
        match d {
            DesignArg::BandFit => Design::BandFit,
            DesignArg::CropBounded => Design::CropBounded,
            DesignArg::Crop => Design::Crop,
        }
    }
}

/// Runs `rph holo`.
pub fn run(args: &HoloArgs) -> Result<()> {
    let design = Design::from(args.kernel_design);
    if args.merge_gaps > 1 && !design.is_bounded() {
        anyhow::bail!(
            "--merge-gaps {} needs a gain-constrained kernel design (--kernel-design crop-bounded or band-fit), not {}",
            args.merge_gaps,
            design.name()
        );
    }
    // The output is claimed first: a refusal (full directory, unwritable parent) comes before any work,
    // and every file, report.json included, is written into it before the one rename.
    let out = AtomicDir::create(&args.out, Existing::from_force(args.output.force))?;
    let progress = Progress::new(args.quiet);
    let config = args.config.config.as_deref();
    let optics = crate::config::load_optics(config)?;
    let lae = args.lae.as_deref().map(LaeData::load).transpose()?;
    let (frames, seed, period) =
        super::run_phases((args.frames, args.seed, args.phase_period), (1, 0), lae.as_ref(), &progress);
    let (w, h, n) = (optics.width() as u64, optics.height() as u64, optics.layer_count() as u64);
    let patterns = Estimate::of(4, &[args.colours.0.len() as u64, frames as u64, w, h]);
    let layers = Estimate::of(16, &[n, w, h]);
    budget::check(patterns.plus(layers), "this run's MPI and phase patterns", "--frames or --colours")?;
    let mpi = mpi_dir::load_mpi_for(&args.mpi_dir, &optics, config)?;
    let options =
        HoloOptions { colours: args.colours.0.clone(), frames, seed, phase_period: period, levels: args.levels };
    let lae = match lae {
        Some(lae) => {
            if let Some(note) = lae.check_run(&optics, &options.colours, (frames, seed, period))? {
                progress.warn(&note);
            }
            Some(Arc::new(lae))
        }
        None => None,
    };
    let (set, report) = if args.engine == "reference" {
        let bar = progress.bar(0, "reference holograms");
        let start = Instant::now();
        let reference_lae = lae.as_ref().map(|l| l.to_reference()).transpose()?;
        let named = lae.as_ref().zip(reference_lae.as_ref()).map(|(l, r)| (l.name(), r));
        let set = reference_holograms_with_lae(&mpi, &optics, &options, named, &bar)?;
        bar.finish_and_clear();
        let total = start.elapsed().as_secs_f64();
        let report = serde_json::json!({
            "engine": "reference",
            "seconds_per_frame": total / frames as f64,
            "seconds_total": total,
            "lae": lae.as_ref().map(|l| l.name()),
        });
        (set, report)
    } else {
        let engine = EngineOptions {
            kernel_size: args.kernel_size,
            design,
            separable: args.separable,
            arithmetic: args.arithmetic,
            band: args.band.unwrap_or(u32::MAX),
            skip: !args.no_skip,
            merge_gaps: args.merge_gaps,
            lae: lae.clone(),
            phase_period: period,
            ..EngineOptions::new(options.colours.clone(), frames, seed, options.levels)
        };
        let bar = progress.bar(0, "core holograms");
        let (set, report) = core_holograms(&mpi, &optics, &engine, &bar)?;
        bar.finish_and_clear();
        super::warn_saturation(&progress, report.saturated, "--arithmetic f32");
        let mut json = serde_json::to_value(&report)?;
        if let Some(m) = json.as_object_mut() {
            m.insert("engine".into(), "core".into());
        }
        (set, json)
    };
    holo_dir::write_holo_into(&out, &set)?;
    let text = serde_json::to_string_pretty(&report)? + "\n";
    atomic::write_file(&out.join("report.json"), text.as_bytes()).context("writing report.json")?;
    let written = out.commit()?;
    if let Some(s) = report.get("seconds_per_frame").and_then(|v| v.as_f64()) {
        progress.note(&format!("{s:.3} s per RGB frame ({} engine)", args.engine));
    }
    progress.note(&format!("wrote {}", written.display()));
    Ok(())
}
