//! Export of trained parameters: the core's LAE format (i16 or i8 codes, `docs/LAE_FORMAT.md`) and `.npy`
//! (f32, shape `[L, T, C, H, W]`) for Python users; and reading an LAE file back into [`Params`] to score
//! what the file really holds (quantisation included).

use std::path::Path;

use super::TrainError;
use crate::failed::Context;
use rph_core::lae::{LaeBinding, LaeHeader, Storage, write};
use rph_core::optics::Colour;

use super::model::Params;
use crate::io::lae_file::LaeData;
use crate::io::npy::{NpyArray, NpyData};

/// Tile side of exported files (clamped to the frame).
pub const TILE: u32 = 32;

/// The shape of the trained parameters.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shape {
    /// Layers.
    pub layers: usize,
    /// Frames.
    pub frames: usize,
    /// Width.
    pub w: usize,
    /// Height.
    pub h: usize,
}

/// Parameters of `colours[i]` in `params[i]`; a colour below the last trained one that was not trained is
/// stored as the identity.
fn colour_params<'a>(colours: &[Colour], params: &'a [Params], c: usize) -> Option<&'a Params> {
    trained_slot(colours, c).map(|i| &params[i])
}

/// Where channel `c` sits in the trained `colours` (and so in their parameters and maps), if trained.
fn trained_slot(colours: &[Colour], c: usize) -> Option<usize> {
    colours.iter().position(|k| k.index() == c)
}

/// The edge gain maps to export (`--edge-map`): nodes (columns, rows) and per trained colour every
/// (layer, frame) plane's nodes, back to back.
#[derive(Clone, Copy, Debug)]
pub struct Gains<'a> {
    /// Nodes per plane, (columns, rows).
    pub nodes: (u32, u32),
    /// Per trained colour (the order of `colours`).
    pub maps: &'a [Vec<f64>],
}

/// Encodes an LAE file (in memory) with all three colours, untrained ones as the identity (so that an RGB
/// run can use it; those colours are plain amplitude discard). With a period in the binding the file holds
/// each plane's top-left period cell (format version 3), and with `gains` also the edge gain maps
/// (version 4; untrained colours' maps are 1).
pub fn lae_bytes(
    shape: Shape,
    colours: &[Colour],
    params: &[Params],
    storage: Storage,
    binding: Option<LaeBinding>,
    gains: Option<Gains>,
) -> Result<Vec<u8>, TrainError> {
    let ncol = 3u32;
    let mut header = LaeHeader {
        storage,
        layers: shape.layers as u32,
        frames: shape.frames as u32,
        colours: ncol,
        width: shape.w as u32,
        height: shape.h as u32,
        tile_width: TILE,
        tile_height: TILE,
        binding,
        gain_map: gains.map(|g| g.nodes),
    };
    // Tiles fit in the area the records cover: the frame, or with a period its cell.
    let (cell_w, cell_h) = header.cell();
    (header.tile_width, header.tile_height) = (TILE.min(cell_w), TILE.min(cell_h));
    let e = |e: rph_core::lae::LaeError| crate::failed::Failed { what: "encoding the LAE".into(), cause: e.into() };
    let mut buf = vec![0u8; write::file_len(&header).map_err(e)?];
    write::start(&header, &mut buf).map_err(e)?;
    let n = shape.w * shape.h;
    for l in 0..shape.layers {
        for t in 0..shape.frames {
            for c in 0..ncol as usize {
                let Some(k) = trained_slot(colours, c) else { continue };
                let p = &params[k];
                let o = (l * shape.frames + t) * n;
                if let Some(g) = gains {
                    let per = header.gain_map_len();
                    let at = (l * shape.frames + t) * per;
                    let nodes: Vec<f32> = g.maps[k][at..at + per].iter().map(|&v| v as f32).collect();
                    write::put_gain(&header, &mut buf, (l as u32, t as u32, c as u32), &nodes).map_err(e)?;
                }
                for ty in 0..header.tiles_down() {
                    for tx in 0..header.tiles_across() {
                        // Cut at the frame, or with a period at its cell (the top-left copy: `periodic::tie`
                        // keeps every copy equal to it).
                        let (x0, y0, tw, th) = header.tile_rect(tx, ty);
                        let (x0, y0) = (x0 as usize, y0 as usize);
                        let (x1, y1) = (x0 + tw as usize, y0 + th as usize);
                        let mut s = Vec::with_capacity((x1 - x0) * (y1 - y0));
                        let mut b = Vec::with_capacity(s.capacity());
                        for y in y0..y1 {
                            for x in x0..x1 {
                                s.push(p.s[o + y * shape.w + x] as f32);
                                b.push(p.b[o + y * shape.w + x] as f32);
                            }
                        }
                        write::put_tile(&header, &mut buf, (l as u32, t as u32, c as u32), (tx, ty), &s, &b)
                            .map_err(e)?;
                    }
                }
            }
        }
    }
    write::finish(&header, &mut buf).map_err(e)?;
    Ok(buf)
}

/// Reads the planes of `colours` back from an LAE file (what the engine will apply).
pub fn params_from_lae(lae: &LaeData, colours: &[Colour]) -> Result<Vec<Params>, TrainError> {
    let r = lae.to_reference().context("reading the LAE back")?;
    let (w, h) = r.shape();
    colours
        .iter()
        .map(|&c| {
            let mut p = Params { s: Vec::new(), b: Vec::new() };
            for l in 0..r.layers() {
                for t in 0..r.frames() {
                    let (s, b) = r
                        .get(l, t, c)
                        .ok_or_else(|| TrainError::Mismatch(format!("the LAE lacks layer {l} frame {t}")))?;
                    p.s.extend_from_slice(s.data());
                    p.b.extend_from_slice(b.data());
                }
            }
            if p.s.len() != r.layers() * r.frames() * w * h {
                return Err(TrainError::Mismatch(format!(
                    "the LAE holds {} values per plane set, expected {}",
                    p.s.len(),
                    r.layers() * r.frames() * w * h
                )));
            }
            Ok(p)
        })
        .collect()
}

/// Writes `scale.npy` and `bias.npy` (f32, `[L, T, C, H, W]`, C = 3 with untrained colours at identity).
pub fn write_npy(dir: &Path, shape: Shape, colours: &[Colour], params: &[Params]) -> Result<(), TrainError> {
    let n = shape.w * shape.h;
    for (name, bias) in [("scale.npy", false), ("bias.npy", true)] {
        let mut data = Vec::with_capacity(shape.layers * shape.frames * 3 * n);
        for l in 0..shape.layers {
            for t in 0..shape.frames {
                for c in 0..3 {
                    let o = (l * shape.frames + t) * n;
                    match colour_params(colours, params, c) {
                        Some(p) => {
                            let v = if bias { &p.b } else { &p.s };
                            data.extend(v[o..o + n].iter().map(|&x| x as f32));
                        }
                        None => data.extend(std::iter::repeat_n(if bias { 0.0f32 } else { 1.0 }, n)),
                    }
                }
            }
        }
        let arr = NpyArray { shape: vec![shape.layers, shape.frames, 3, shape.h, shape.w], data: NpyData::F4(data) };
        crate::io::npy::write(&dir.join(name), &arr).with_context(|| format!("writing {name}"))?;
    }
    Ok(())
}
