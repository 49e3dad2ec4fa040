//! `rph transfer`: a tile-periodic LAE trained in a window, carried over to the full frame.

use std::io::Write as _;
use std::path::PathBuf;

use anyhow::{Context, Result};
use rph_core::lae::LaeFile;
use rph_core::optics::Colour;

use super::{ConfigOpt, OutputOpt};
use crate::io::atomic::{Existing, OutputFile};
use crate::io::lae_file::LaeData;

/// Arguments of `rph transfer`.
#[derive(clap::Args, Debug)]
pub struct TransferArgs {
    /// The window's LAE: a tile-periodic file (format version 3 or 4) that `rph train --period` wrote.
    #[arg(long, value_name = "FILE")]
    lae: PathBuf,
    /// The optics the LAE was trained for (the run's optics.toml); the output is for these optics at
    /// --resolution.
    #[command(flatten)]
    config: ConfigOpt,
    /// The frame to carry it to, WIDTHxHEIGHT (the display's, e.g. 1280x800).
    #[arg(long, value_name = "WxH", value_parser = parse_frame)]
    resolution: (u32, u32),
    /// Nodes of the output's edge gain map, COLUMNSxROWS (default: the window map's node spacing over the
    /// new frame, so that the edge profile keeps its resolution).
    #[arg(long, value_name = "COLUMNSxROWS", value_parser = super::values::parse_nodes)]
    edge_map: Option<(u32, u32)>,
    /// The output LAE file; refused if it exists, unless --force.
    #[arg(long, value_name = "FILE")]
    out: PathBuf,
    #[command(flatten)]
    force: OutputOpt,
}

/// Whether colour `c` of the file is plain amplitude discard (every tile's steps 0, every gain 1): an
/// untrained colour, whose window size does not matter.
fn is_identity(file: &LaeFile, c: Colour) -> bool {
    let h = *file.header();
    let c = c.index() as u32;
    if c >= h.colours {
        return true;
    }
    let (nc, nr) = h.gain_map.unwrap_or((0, 0));
    let plane_is_identity = |l: u32, t: u32| {
        let tiles = (0..h.tiles_down()).all(|ty| {
            (0..h.tiles_across()).all(|tx| file.tile(l, t, c, tx, ty).is_ok_and(|tile| tile.steps() == (0.0, 0.0)))
        });
        tiles && (0..nr).all(|j| (0..nc).all(|i| file.gain((l, t, c), (i, j)).is_ok_and(|g| g == 1.0)))
    };
    (0..h.layers).all(|l| (0..h.frames).all(|t| plane_is_identity(l, t)))
}

fn parse_frame(s: &str) -> Result<(u32, u32), String> {
    super::values::parse_wxh(s, 1..=rph_core::optics::MAX_SIDE, "1280x800")
}

/// Runs `rph transfer`.
pub fn run(args: &TransferArgs) -> Result<()> {
    let base = crate::config::load_optics(args.config.config.as_deref())?;
    let mut params = *base.params();
    (params.width, params.height) = args.resolution;
    let optics =
        params.validate().map_err(|e| anyhow::anyhow!("--resolution {}x{}: {e}", params.width, params.height))?;
    let output = OutputFile::create(&args.out, Existing::from_force(args.force.force))?;
    let source = LaeData::load(&args.lae)?;
    let bytes = crate::train::transfer::transfer(&source, &optics, args.edge_map)?;
    let carried =
        LaeData::from_bytes(&args.out.display().to_string(), bytes).context("reading the carried-over LAE back")?;
    let (h, t) = (source.header(), carried.header());
    // The window must hold each edge's whole profile (one long-hop spread) and something between them.
    let file = source.file().map_err(|e| anyhow::anyhow!("{}: {e}", args.lae.display()))?;
    for colour in Colour::ALL.into_iter().filter(|&c| !is_identity(&file, c)) {
        let spread = optics.long_hop_padding_px(colour);
        if h.width <= 2 * spread || h.height <= 2 * spread {
            say_err!(
                "warning: {}: the window {} x {} is not wider and taller than two long-hop spreads in {} \
                 ({spread} px each): its edge zones overlap, so its edge gains are not the full frame's",
                args.lae.display(),
                h.width,
                h.height,
                colour.name()
            );
            break;
        }
    }
    output.commit_with(|w| w.write_all(carried.bytes())).with_context(|| format!("writing {}", args.out.display()))?;
    let map =
        |m: Option<(u32, u32)>| m.map_or("no edge gain map".to_string(), |(c, r)| format!("a {c} x {r} edge gain map"));
    say_out!(
        "{}: {} x {} -> {} x {} ({} layers, {} frames, {} colours, {} phases, {} -> {}), {} bytes",
        args.out.display(),
        h.width,
        h.height,
        t.width,
        t.height,
        t.layers,
        t.frames,
        t.colours,
        crate::engine::phases_name(t.period()),
        map(h.gain_map),
        map(t.gain_map),
        carried.bytes().len()
    )?;
    Ok(())
}
