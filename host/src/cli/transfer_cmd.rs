//! `rph transfer`: a tile-periodic LAE trained in a window, carried over to the full frame.

use std::io::Write as _;
use std::path::PathBuf;

use anyhow::{Context, Result};
use rph_core::lae::LaeFile;
use rph_core::optics::Colour;

use super::{ConfigOpt, OutputOpt};
use crate::io::atomic::{Existing, OutputFile};
use crate::io::lae_file::LaeData;
use crate::train::transfer::{ColourSource, merge_colours, nodes_at_spacing};

/// Arguments of `rph transfer`.
#[derive(clap::Args, Debug)]
pub struct TransferArgs {
    /// The window's LAE: a tile-periodic file (format version 3 or 4) that `rph train --period` wrote.
    /// Give it once per file to merge colours trained in separate runs (each in its own window, e.g. red
    /// in a wider one than blue): each colour comes from the file that trained it (the others hold it as
    /// the identity), all carried to the same frame and map nodes; the files must share seed, period,
    /// frames, layers, storage (i8 or i16) and optics.
    #[arg(long, value_name = "FILE", required = true)]
    lae: Vec<PathBuf>,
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
    let sources = args.lae.iter().map(|p| LaeData::load(p)).collect::<Result<Vec<_>, _>>()?;
    let mut trained = Vec::new();
    for source in &sources {
        let file = source.file().map_err(|e| anyhow::anyhow!("{}: {e}", source.name()))?;
        let colours: Vec<Colour> = Colour::ALL.into_iter().filter(|&c| !is_identity(&file, c)).collect();
        warn_small_window(source, &colours, &optics);
        trained.push(colours);
    }
    // Merged files need one map: the finest of the files' own defaults unless --edge-map says.
    let nodes = match (args.edge_map, sources.len()) {
        (None, n) if n > 1 => sources
            .iter()
            .filter_map(|s| {
                let h = s.header();
                let (c, r) = h.gain_map?;
                Some((nodes_at_spacing(optics.width(), h.width, c), nodes_at_spacing(optics.height(), h.height, r)))
            })
            .reduce(|a, b| (a.0.max(b.0), a.1.max(b.1))),
        (given, _) => given,
    };
    let carried =
        sources.iter().map(|s| crate::train::transfer::transfer(s, &optics, nodes)).collect::<Result<Vec<_>, _>>()?;
    let bytes = if carried.len() > 1 {
        let parts: Vec<ColourSource> = carried
            .iter()
            .zip(&sources)
            .zip(&trained)
            .map(|((bytes, source), colours)| ColourSource { name: source.name(), bytes, colours })
            .collect();
        merge_colours(&parts)?
    } else {
        carried.into_iter().next().unwrap_or_default()
    };
    let carried =
        LaeData::from_bytes(&args.out.display().to_string(), bytes).context("reading the carried-over LAE back")?;
    output.commit_with(|w| w.write_all(carried.bytes())).with_context(|| format!("writing {}", args.out.display()))?;
    let (h, t) = (sources[0].header(), carried.header());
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
    if sources.len() > 1 {
        for (colours, source) in trained.iter().zip(&sources) {
            let list: Vec<&str> = colours.iter().map(|c| c.name()).collect();
            let (w, h) = (source.header().width, source.header().height);
            let list = if list.is_empty() { "nothing (every colour the identity)".into() } else { list.join(", ") };
            say_out!("  {list} from {} ({w} x {h})", source.name())?;
        }
    }
    Ok(())
}

/// Warns when a trained colour's window is not wider and taller than two of its long-hop spreads: its
/// edge zones overlap, so its edge gains are not the full frame's.
fn warn_small_window(source: &LaeData, trained: &[Colour], optics: &rph_core::optics::Optics) {
    let h = source.header();
    for &colour in trained {
        let spread = optics.long_hop_padding_px(colour);
        if h.width <= 2 * spread || h.height <= 2 * spread {
            say_err!(
                "warning: {}: the window {} x {} is not wider and taller than two long-hop spreads in {} \
                 ({spread} px each): its edge zones overlap, so its edge gains are not the full frame's",
                source.name(),
                h.width,
                h.height,
                colour.name()
            );
            return;
        }
    }
}
