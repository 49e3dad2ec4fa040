//! `rph holo`: an MPI directory in, a hologram directory out.

use std::path::PathBuf;

use anyhow::Result;
use rph_core::optics::Colour;

use super::progress::Progress;
use super::{ConfigOpt, OutputOpt};
use crate::holo::{HoloOptions, Levels, reference_holograms};
use crate::io::atomic::{self, Existing};
use crate::io::holo_dir;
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
    /// Time-multiplexed frames per colour.
    #[arg(long, default_value_t = 1)]
    frames: u32,
    /// Seed of the random phases.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Colours to compute: any of r, g, b.
    #[arg(long, default_value = "rgb", value_parser = parse_colours)]
    colours: ColourSet,
    /// SLM phase levels after amplitude discard: none (continuous), plm (TI PLM 16 levels) or uniform:BITS.
    #[arg(long, default_value = "none")]
    levels: Levels,
    /// No progress bars.
    #[arg(long)]
    quiet: bool,
    #[command(flatten)]
    config: ConfigOpt,
    #[command(flatten)]
    output: OutputOpt,
}

/// The colours of `--colours`, in the order given.
#[derive(Clone, Debug, PartialEq)]
struct ColourSet(Vec<Colour>);

fn parse_colours(s: &str) -> Result<ColourSet, String> {
    let mut out = Vec::new();
    for ch in s.chars() {
        let c = match ch {
            'r' => Colour::Red,
            'g' => Colour::Green,
            'b' => Colour::Blue,
            _ => return Err(format!("{s:?}: expected letters from r, g, b (e.g. rgb or g)")),
        };
        if out.contains(&c) {
            return Err(format!("{s:?}: colour {ch} given twice"));
        }
        out.push(c);
    }
    if out.is_empty() {
        return Err("empty: expected letters from r, g, b".into());
    }
    Ok(ColourSet(out))
}

/// Runs `rph holo`.
pub fn run(args: &HoloArgs) -> Result<()> {
    let existing = if args.output.force { Existing::Replace } else { Existing::Refuse };
    atomic::check_target(&args.out, existing)?;
    let optics = crate::config::load_optics(args.config.config.as_deref())?;
    let mpi = mpi_dir::load_mpi(&args.mpi_dir)?;
    let options =
        HoloOptions { colours: args.colours.0.clone(), frames: args.frames, seed: args.seed, levels: args.levels };
    let progress = Progress::new(args.quiet);
    let bar = progress.bar(0, "reference holograms");
    let set = reference_holograms(&mpi, &optics, &options, &bar)?;
    bar.finish_and_clear();
    holo_dir::save_holo(&args.out, &set, existing)?;
    progress.note(&format!("wrote {}", args.out.display()));
    Ok(())
}
