//! `rph sim`: what a viewer sees of a hologram directory.

use std::path::PathBuf;

use anyhow::{Context, Result};
use serde_json::json;

use super::OutputOpt;
use super::progress::Progress;
use crate::io::atomic::Existing;
use crate::io::{holo_dir, mpi_dir};
use crate::sim::{self, SimOptions};

/// Arguments of `rph sim`.
#[derive(clap::Args, Debug)]
pub struct SimArgs {
    /// Hologram directory: holo.json plus the phase patterns it lists (see docs/FORMATS.md).
    holo_dir: PathBuf,
    /// Output directory for focal_LL.png, view_*.png, parallax_red_cyan.png and metrics.json; refused
    /// if it exists and is not empty, unless --force.
    #[arg(long, value_name = "DIR")]
    out: PathBuf,
    /// The MPI the holograms were made from: adds target_LL.png and PSNR / SSIM / speckle scores.
    #[arg(long, value_name = "MPI_DIR")]
    mpi: Option<PathBuf>,
    /// Layers to focus at, comma-separated indices [default: every layer].
    #[arg(long, value_delimiter = ',', value_name = "L,L,...")]
    planes: Vec<u32>,
    /// Layer the left / centre / right pupil views focus at [default: the middle layer].
    #[arg(long, value_name = "L")]
    view_layer: Option<u32>,
    /// Pupil radius of the views, millimetres (in the eyepiece's back focal plane).
    #[arg(long, default_value_t = crate::reference::viewer::DEFAULT_PUPIL_RADIUS_M * 1e3)]
    pupil_radius_mm: f64,
    /// Offset of the left and right pupils from the centre, millimetres.
    #[arg(long, default_value_t = crate::reference::viewer::DEFAULT_PUPIL_OFFSET_M * 1e3)]
    pupil_offset_mm: f64,
    /// No progress bars.
    #[arg(long)]
    quiet: bool,
    #[command(flatten)]
    output: OutputOpt,
}

/// Runs `rph sim`.
pub fn run(args: &SimArgs) -> Result<()> {
    let progress = Progress::new(args.quiet);
    let existing = if args.output.force { Existing::Replace } else { Existing::Refuse };
    // Refuse a full output directory before minutes of work, not after.
    crate::io::atomic::check_target(&args.out, existing)?;
    let set = holo_dir::load_holo(&args.holo_dir)?;
    let mpi = args.mpi.as_deref().map(mpi_dir::load_mpi).transpose()?;
    let options = SimOptions {
        planes: args.planes.clone(),
        view_layer: args.view_layer,
        pupil_radius_m: args.pupil_radius_mm / 1e3,
        pupil_offset_m: args.pupil_offset_mm / 1e3,
        ..SimOptions::default()
    };
    let bar = progress.bar(0, "simulating viewer");
    let result = sim::simulate(&set, mpi.as_ref(), &options, &bar)
        .with_context(|| format!("simulating {}", args.holo_dir.display()))?;
    bar.finish_and_clear();
    let source = json!({
        "holo_dir": args.holo_dir.display().to_string(),
        "mpi_dir": args.mpi.as_ref().map(|p| p.display().to_string()),
        "frames": set.frames(),
        "colours": set.colours().iter().map(|c| c.name()).collect::<Vec<_>>(),
        "description": set.description(),
    });
    let dir = sim::report::write(&args.out, &result, source, existing)?;
    progress.note(&format!("wrote {}", dir.display()));
    Ok(())
}
