//! `rph scene`: generate a test scene and write it as an MPI directory.

use std::path::PathBuf;

use anyhow::{Context, Result};

use super::{ConfigOpt, OutputOpt};
use crate::io::atomic::Existing;
use crate::io::mpi_dir::{self, SaveOptions};
use crate::scene::{SceneKind, SceneParams};

/// Arguments of `rph scene`.
#[derive(clap::Args, Debug)]
pub struct SceneArgs {
    /// Which scene: pillars (occlusion and parallax), planes (textured planes), random (the training
    /// distribution: random textured shapes at random depths) or chart (resolution and defocus chart).
    #[arg(value_parser = parse_kind)]
    kind: SceneKind,
    /// Output MPI directory (layer_NN.png + mpi.toml); refused if it exists and is not empty, unless --force.
    #[arg(long, value_name = "DIR")]
    out: PathBuf,
    /// Seed: the same seed always gives the same scene.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// MPI width in pixels [default: the optics' SLM width].
    #[arg(long)]
    width: Option<usize>,
    /// MPI height in pixels [default: the optics' SLM height].
    #[arg(long)]
    height: Option<usize>,
    /// Write 8-bit PNGs instead of 16-bit.
    #[arg(long)]
    eight_bit: bool,
    #[command(flatten)]
    config: ConfigOpt,
    #[command(flatten)]
    output: OutputOpt,
}

fn parse_kind(s: &str) -> Result<SceneKind, String> {
    s.parse::<SceneKind>().map_err(|e| e.to_string())
}

/// Runs `rph scene`.
pub fn run(args: &SceneArgs) -> Result<()> {
    let optics = crate::config::load_optics(args.config.config.as_deref())?;
    let mut params = SceneParams::for_optics(args.seed, &optics);
    for (given, slot, name) in
        [(args.width, &mut params.width, "--width"), (args.height, &mut params.height, "--height")]
    {
        if let Some(v) = given {
            anyhow::ensure!((1..=32_768).contains(&v), "{name} {v}: expected 1..=32768 pixels");
            *slot = v;
        }
    }
    let mpi = args.kind.generate(&params, &optics).with_context(|| format!("scene {}", args.kind))?;
    let options = SaveOptions {
        depth: if args.eight_bit { crate::io::image::Depth::Eight } else { crate::io::image::Depth::Sixteen },
        existing: if args.output.force { Existing::Replace } else { Existing::Refuse },
        ..SaveOptions::default()
    };
    mpi_dir::save_mpi(&args.out, &mpi, &options)?;
    let occupied = mpi.layers().iter().filter(|l| !l.is_empty()).count();
    eprintln!(
        "wrote {} ({} scene, seed {}, {} x {}, {} layers, {} with content)",
        args.out.display(),
        args.kind,
        args.seed,
        mpi.width(),
        mpi.height(),
        mpi.layer_count(),
        occupied
    );
    Ok(())
}
