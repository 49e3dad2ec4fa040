//! `rph scene`: generate a test scene and write it as an MPI directory.

use std::path::PathBuf;

use anyhow::{Context, Result};

use super::{ConfigOpt, OutputOpt};
use rph_core::optics::MAX_SIDE;

use crate::budget::{self, Estimate};
use crate::io::atomic::{AtomicDir, Existing};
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
    for (given, name) in [(args.width, "--width"), (args.height, "--height")] {
        if let Some(v) = given {
            anyhow::ensure!((1..=MAX_SIDE as usize).contains(&v), "{name} {v}: expected 1..={MAX_SIDE} pixels");
        }
    }
    // Claimed before the scene is built: a refusal comes at once, and nothing appears until it is whole.
    let out = AtomicDir::create(&args.out, Existing::from_force(args.output.force))?;
    let config = args.config.config.as_deref();
    let optics = crate::config::load_optics(config)?;
    let mut params = SceneParams::for_optics(args.seed, &optics);
    params.width = args.width.unwrap_or(params.width);
    params.height = args.height.unwrap_or(params.height);
    // Four f32 planes per layer, plus the encoded PNGs while they are written.
    let (w, h, n) = (params.width as u64, params.height as u64, optics.layer_count() as u64);
    budget::check(
        Estimate::of(4 * 4 + 8, &[w, h, n]),
        &format!("a {w} x {h} x {n}-layer scene"),
        "--width / --height",
    )?;
    let mpi = args.kind.generate(&params, &optics).with_context(|| format!("scene {}", args.kind))?;
    let options = SaveOptions {
        depth: if args.eight_bit { crate::io::image::Depth::Eight } else { crate::io::image::Depth::Sixteen },
        made_for: Some(crate::config::describe(config)),
        ..SaveOptions::default()
    };
    mpi_dir::write_mpi_into(&out, &mpi, &options)?;
    let written = out.commit()?;
    let occupied = mpi.layers().iter().filter(|l| !l.is_empty()).count();
    say_err!(
        "wrote {} ({} scene, seed {}, {} x {}, {} layers, {} with content)",
        written.display(),
        args.kind,
        args.seed,
        mpi.width(),
        mpi.height(),
        mpi.layer_count(),
        occupied
    );
    Ok(())
}
