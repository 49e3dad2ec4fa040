//! `rph sim`: what a viewer sees of a hologram directory.

use std::path::PathBuf;

use anyhow::{Context, Result};
use serde_json::json;

use super::OutputOpt;
use super::progress::Progress;
use crate::io::atomic::{AtomicDir, Existing};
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
    for (flag, v) in [("--pupil-radius-mm", args.pupil_radius_mm), ("--pupil-offset-mm", args.pupil_offset_mm)] {
        let ok = v.is_finite() && if flag == "--pupil-radius-mm" { v > 0.0 } else { v >= 0.0 };
        anyhow::ensure!(
            ok,
            "{flag} {v}: expected a finite number of millimetres, {}",
            if flag == "--pupil-radius-mm" { "> 0" } else { ">= 0" }
        );
    }
    let progress = Progress::new(args.quiet);
    // Claimed before minutes of work: a refusal comes first, and nothing appears until it is whole.
    let out = AtomicDir::create(&args.out, Existing::from_force(args.output.force))?;
    let set = holo_dir::load_holo(&args.holo_dir)?;
    let mpi = match args.mpi.as_deref() {
        Some(dir) => Some(mpi_dir::load_mpi_for(dir, set.optics(), None).with_context(|| {
            format!(
                "--mpi {}: compared with the optics in {}",
                dir.display(),
                args.holo_dir.join(holo_dir::MANIFEST).display()
            )
        })?),
        None => None,
    };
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
    if let Some(why) = &result.views_skipped {
        progress.warn(&format!("note: {why}"));
    }
    let source = json!({
        "holo_dir": args.holo_dir.display().to_string(),
        "mpi_dir": args.mpi.as_ref().map(|p| p.display().to_string()),
        "frames": set.frames(),
        "colours": set.colours().iter().map(|c| c.name()).collect::<Vec<_>>(),
        "description": set.description(),
    });
    sim::report::write_into(&out, &result, source)?;
    let dir = out.commit()?;
    progress.note(&format!("wrote {}", dir.display()));
    Ok(())
}
