//! Carrying a tile-shared LAE trained in a window over to a larger frame of the same optics
//! (`rph transfer`, docs/TRAINING.md "Training in a window").
//!
//! Why it works: with tile-periodic phases the phase of pixel (x, y) depends only on (x mod P_x, y mod P_y),
//! not on the frame's size, and the shared cell is the same at every copy; so the cell trained on a
//! window serves any frame as it is (its records are copied byte for byte). What depends on the frame is
//! the edge gain map: the light the long hop spreads past the aperture is lost near each edge, by an amount
//! that depends on the distance to that edge. A window wider than two spreads has the full frame's edge
//! profile along each of its edges and an interior in the middle, so the full frame's gain at pixel X is
//! the window's at the pixel the same distance from the same edge ([`window_position`]), and the window's
//! middle for the full frame's interior. The full frame's map is that function sampled at its own nodes
//! (bilinear between them, as the format decodes it).

use rph_core::lae::{LaeBinding, LaeHeader, MAX_GAIN, optics_fingerprint, write};
use rph_core::optics::Optics;

use super::TrainError;
use super::error::refuse_unless;
use crate::io::lae_file::LaeData;

/// The window pixel (real) whose distance to the nearer edge equals that of frame pixel `p` (of `frame`
/// pixels) to the same edge, for a window of `window` pixels: the left half keeps its distance to the
/// left edge, the right half to the right edge, and whatever lies farther from both than the window's
/// half maps to the window's middle.
pub fn window_position(p: f64, frame: u32, window: u32) -> f64 {
    let (frame, window) = (f64::from(frame), f64::from(window));
    let middle = (window - 1.0) / 2.0;
    if p <= (frame - 1.0) / 2.0 { p.min(middle) } else { (p - (frame - window)).max(middle) }
}

/// The bilinear gain of a map of `nodes` (columns, rows; row-major `values`) over a `width x height`
/// frame at real position (x, y), with the nodes where [`rph_core::lae::gain_node`] puts them.
fn bilinear(values: &[f64], nodes: (u32, u32), (width, height): (u32, u32), (x, y): (f64, f64)) -> f64 {
    let axis = |p: f64, pixels: u32, n: u32| {
        let u = if pixels < 2 { 0.0 } else { p * f64::from(n - 1) / f64::from(pixels - 1) };
        let i = (u.floor().max(0.0) as u32).min(n - 2);
        (i as usize, (u - f64::from(i)).clamp(0.0, 1.0))
    };
    let ((i, tx), (j, ty)) = (axis(x, width, nodes.0), axis(y, height, nodes.1));
    let at = |i: usize, j: usize| values[j * nodes.0 as usize + i];
    let top = at(i, j) * (1.0 - tx) + at(i + 1, j) * tx;
    let bottom = at(i, j + 1) * (1.0 - tx) + at(i + 1, j + 1) * tx;
    top * (1.0 - ty) + bottom * ty
}

/// Nodes along a `pixels`-long axis at (about, and at most) the pixel spacing of a `nodes`-node axis of
/// `window` pixels: the default map of the full frame resolves the edge profile as finely as the window's.
pub fn nodes_at_spacing(pixels: u32, window: u32, nodes: u32) -> u32 {
    let spacing = f64::from(window.max(2) - 1) / f64::from(nodes.max(2) - 1);
    let n = (f64::from(pixels.max(2) - 1) / spacing).ceil() as u32 + 1;
    n.clamp(2, pixels.max(2))
}

/// The LAE file (bytes) of `source`, a tile-periodic LAE (format version 3 or 4) trained for `optics` at
/// the source's frame size, carried over to `optics`' own frame size: the header bound to `optics`, the
/// cell records as they are, and with a gain map one of `nodes` (default [`nodes_at_spacing`] per axis)
/// sampled from the source's map by [`window_position`].
pub fn transfer(source: &LaeData, optics: &Optics, nodes: Option<(u32, u32)>) -> Result<Vec<u8>, TrainError> {
    let h = *source.header();
    let name = source.name();
    let Some(binding) = h.binding else {
        return Err(TrainError::Mismatch(format!(
            "{name}: a format version 1 LAE has no phase binding; only a tile-periodic LAE (version 3 or 4) \
             can be carried to another frame size"
        )));
    };
    if binding.period.is_none() {
        return Err(TrainError::Mismatch(format!(
            "{name}: a per-pixel LAE (no phase period) cannot be carried to another frame size: its parameters \
             are the trained frame's own pixels (train with --period P)"
        )));
    }
    let mut at_source = *optics.params();
    (at_source.width, at_source.height) = (h.width, h.height);
    let trained_for = at_source.validate().map_err(|e| TrainError::Setting(format!("--config: {e}")))?;
    if optics_fingerprint(&trained_for) != binding.optics {
        return Err(TrainError::Mismatch(format!(
            "{name}: trained for other optics than --config at its own {} x {} (pass the run's optics.toml \
             as --config)",
            h.width, h.height
        )));
    }
    let (width, height) = (optics.width(), optics.height());
    if let Some(p) = binding.period {
        refuse_unless!(
            p.x() <= width && p.y() <= height,
            "--resolution {width}x{height}: smaller than {name}'s phase period {} x {}",
            p.x(),
            p.y()
        );
    }
    let map = match (h.gain_map, nodes) {
        (Some(_), Some((nc, nr))) => {
            refuse_unless!(
                (2..=width).contains(&nc) && (2..=height).contains(&nr),
                "--edge-map {nc}x{nr}: expected 2..={width} columns and 2..={height} rows of nodes (the frame)"
            );
            Some((nc, nr))
        }
        (Some((c, r)), None) => Some((nodes_at_spacing(width, h.width, c), nodes_at_spacing(height, h.height, r))),
        (None, Some((nc, nr))) => {
            return Err(TrainError::Setting(format!(
                "--edge-map {nc}x{nr}: {name} has no edge gain map (format version 3) to carry over"
            )));
        }
        (None, None) => None,
    };
    let target = LaeHeader {
        width,
        height,
        binding: Some(LaeBinding { optics: optics_fingerprint(optics), ..binding }),
        gain_map: map,
        ..h
    };
    let fail = |what: &str, e: rph_core::lae::LaeError| TrainError::Mismatch(format!("{name}: {what}: {e}"));
    let len = write::file_len(&target).map_err(|e| fail("the carried-over header", e))?;
    crate::budget::check(crate::budget::Estimate(len as u64), "the carried-over LAE", "--edge-map")?;
    let mut out = vec![0u8; len];
    write::start(&target, &mut out).map_err(|e| fail("starting the file", e))?;
    // The cell records lie between the header and the maps, the same bytes at any frame size.
    let bytes = source.bytes();
    let (from, to) = (h.header_len(), h.gain_map_offset(0));
    out[target.header_len()..target.gain_map_offset(0)].copy_from_slice(&bytes[from..to]);
    if let (Some(src_nodes), Some(dst_nodes)) = (h.gain_map, map) {
        let file = source.file().map_err(|e| fail("reading", e))?;
        let (sc, sr) = src_nodes;
        // Each target node's position in the window, once for every plane.
        let xs: Vec<f64> =
            (0..dst_nodes.0).map(|i| window_position(node_position(i, width, dst_nodes.0), width, h.width)).collect();
        let ys: Vec<f64> = (0..dst_nodes.1)
            .map(|j| window_position(node_position(j, height, dst_nodes.1), height, h.height))
            .collect();
        let mut values = vec![0.0f64; (sc * sr) as usize];
        let mut gains = vec![0.0f32; (dst_nodes.0 * dst_nodes.1) as usize];
        for l in 0..h.layers {
            for t in 0..h.frames {
                for c in 0..h.colours {
                    for (k, v) in values.iter_mut().enumerate() {
                        let node = ((k as u32) % sc, (k as u32) / sc);
                        *v = f64::from(file.gain((l, t, c), node).map_err(|e| fail("its gain map", e))?);
                    }
                    for (k, g) in gains.iter_mut().enumerate() {
                        let (i, j) = (k % dst_nodes.0 as usize, k / dst_nodes.0 as usize);
                        let v = bilinear(&values, src_nodes, (h.width, h.height), (xs[i], ys[j]));
                        *g = (v as f32).clamp(0.0, MAX_GAIN);
                    }
                    write::put_gain(&target, &mut out, (l, t, c), &gains).map_err(|e| fail("the carried map", e))?;
                }
            }
        }
    }
    write::finish(&target, &mut out).map_err(|e| fail("finishing the file", e))?;
    Ok(out)
}

/// One LAE file of a [`merge_colours`]: its name (for messages), its bytes, and the colours to take from it.
pub struct ColourSource<'a> {
    /// The file as given.
    pub name: &'a str,
    /// The whole file.
    pub bytes: &'a [u8],
    /// The colours this file provides.
    pub colours: &'a [rph_core::optics::Colour],
}

/// One file of several of the same frame, phases and optics (each colour trained in its own run and
/// window, then carried to the same frame and map nodes): the first file's bytes with each listed
/// colour's planes (records and gain maps) copied from the file that lists it. Why not one run: the
/// trainer's state grows with the colours, and red needs a wider window than blue (its spread is longer),
/// so each colour trains on its own window. Refused unless every header is the first one's (storage,
/// layers, frames, colours, size, tiles, seed, period, optics, map nodes) and each colour is listed once.
pub fn merge_colours(sources: &[ColourSource]) -> Result<Vec<u8>, TrainError> {
    let Some(first) = sources.first() else {
        return Err(TrainError::Setting("--lae: expected at least one file".into()));
    };
    let parse = |s: &ColourSource| {
        rph_core::lae::LaeHeader::decode(s.bytes).map_err(|e| TrainError::Mismatch(format!("{}: {e}", s.name)))
    };
    let h = parse(first)?;
    let mut out = first.bytes.to_vec();
    let mut taken: Vec<(rph_core::optics::Colour, &str)> = Vec::new();
    for source in sources {
        let theirs = parse(source)?;
        if theirs != h {
            return Err(TrainError::Mismatch(format!(
                "{}: its header differs from {}'s ({}): only files of the same phases, optics, frame, storage \
                 and map nodes merge (carry each with `rph transfer` to the same --resolution and --edge-map)",
                source.name,
                first.name,
                header_difference(&theirs, &h)
            )));
        }
        for &colour in source.colours {
            if let Some((_, other)) = taken.iter().find(|(c, _)| *c == colour) {
                return Err(TrainError::Mismatch(format!(
                    "{} is trained in both {other} and {}: keep one of them",
                    colour.name(),
                    source.name
                )));
            }
            taken.push((colour, source.name));
            let c = colour.index() as u32;
            if c >= h.colours {
                continue;
            }
            let record = h.tile_record_len() * h.tiles_across() as usize * h.tiles_down() as usize;
            let map = h.gain_map_len() * 4;
            for l in 0..h.layers {
                for t in 0..h.frames {
                    let plane =
                        h.plane_index(l, t, c).map_err(|e| TrainError::Mismatch(format!("{}: {e}", source.name)))?;
                    let at = h.header_len() + plane * record;
                    out[at..at + record].copy_from_slice(&source.bytes[at..at + record]);
                    let at = h.gain_map_offset(plane);
                    out[at..at + map].copy_from_slice(&source.bytes[at..at + map]);
                }
            }
        }
    }
    write::finish(&h, &mut out).map_err(|e| TrainError::Mismatch(format!("finishing the merged file: {e}")))?;
    Ok(out)
}

/// The first field in which two LAE headers differ, as "field: a vs b".
fn header_difference(a: &LaeHeader, b: &LaeHeader) -> String {
    let fields: [(&str, String, String); 8] = [
        ("storage", format!("{:?}", a.storage), format!("{:?}", b.storage)),
        ("layers", a.layers.to_string(), b.layers.to_string()),
        ("frames", a.frames.to_string(), b.frames.to_string()),
        ("colours", a.colours.to_string(), b.colours.to_string()),
        ("size", format!("{} x {}", a.width, a.height), format!("{} x {}", b.width, b.height)),
        ("tiles", format!("{} x {}", a.tile_width, a.tile_height), format!("{} x {}", b.tile_width, b.tile_height)),
        ("edge gain map", format!("{:?}", a.gain_map), format!("{:?}", b.gain_map)),
        ("binding (seed, period, optics)", format!("{:?}", a.binding), format!("{:?}", b.binding)),
    ];
    fields
        .iter()
        .find(|(_, x, y)| x != y)
        .map_or("the same header".into(), |(what, x, y)| format!("{what}: {x} vs {y}"))
}

/// Where node `i` of `nodes` lies along an axis of `pixels` (as [`rph_core::lae::gain_node`] places it): pixel
/// `i (pixels - 1) / (nodes - 1)`, not necessarily whole.
fn node_position(i: u32, pixels: u32, nodes: u32) -> f64 {
    if nodes < 2 { 0.0 } else { f64::from(i) * f64::from(pixels.max(1) - 1) / f64::from(nodes - 1) }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rph_core::lae::{LaeFile, Storage};
    use rph_core::optics::OpticsParams;
    use rph_core::phase::Period;

    fn optics(width: u32, height: u32) -> Optics {
        OpticsParams { width, height, ..OpticsParams::default() }.validate().unwrap()
    }

    /// The header of a test window for `optics(w, h)`: 2 layers, 1 frame, seed 7, period and tiles 8 x 4.
    fn window_header(w: u32, h: u32, colours: u32, nodes: Option<(u32, u32)>) -> LaeHeader {
        let binding = LaeBinding { seed: 7, optics: optics_fingerprint(&optics(w, h)), period: Period::new(8, 4) };
        LaeHeader {
            storage: Storage::I16,
            layers: 2,
            frames: 1,
            colours,
            width: w,
            height: h,
            tile_width: 8,
            tile_height: 4,
            binding: Some(binding),
            gain_map: nodes,
        }
    }

    /// A window LAE for `optics(w, h)`: period 8 x 4, one colour, a smooth cell and a gain map of `nodes`
    /// whose every node has its own value.
    fn window(w: u32, h: u32, nodes: Option<(u32, u32)>) -> LaeData {
        let header = window_header(w, h, 1, nodes);
        let mut buf = vec![0u8; write::file_len(&header).unwrap()];
        write::start(&header, &mut buf).unwrap();
        for ((l, t, c), (tx, ty)) in header.records() {
            let s: Vec<f32> = (0..32).map(|i| 1.0 + 0.01 * i as f32 - 0.1 * l as f32).collect();
            let b: Vec<f32> = (0..32).map(|i| 0.002 * i as f32).collect();
            write::put_tile(&header, &mut buf, (l, t, c), (tx, ty), &s, &b).unwrap();
        }
        if let Some((nc, nr)) = nodes {
            for l in 0..2 {
                let g: Vec<f32> = (0..nc * nr).map(|k| 0.5 + 0.37 * ((k * 7 + l * 3) % 11) as f32 / 11.0).collect();
                write::put_gain(&header, &mut buf, (l, 0, 0), &g).unwrap();
            }
        }
        write::finish(&header, &mut buf).unwrap();
        LaeData::from_bytes("window.rlae", buf).unwrap()
    }

    fn rows(data: &[u8], plane: (u32, u32, u32), y: u32) -> (Vec<f32>, Vec<f32>) {
        let f = LaeFile::parse(data).unwrap();
        let w = f.header().width as usize;
        let (mut s, mut b) = (vec![0.0; w], vec![0.0; w]);
        f.row(plane, y, &mut s, &mut b).unwrap();
        (s, b)
    }

    #[test]
    fn window_positions_keep_the_distance_to_the_nearer_edge() {
        // Frame 129, window 65: the left half keeps x, the right half x - 64, the rest the middle (32).
        for (p, want) in
            [(0.0, 0.0), (10.0, 10.0), (32.0, 32.0), (40.0, 32.0), (64.0, 32.0), (100.0, 36.0), (128.0, 64.0)]
        {
            assert_eq!(window_position(p, 129, 65), want, "pixel {p}");
        }
        // The same size maps every pixel to itself; a smaller frame keeps both edges.
        assert!((0..65).all(|p| window_position(f64::from(p), 65, 65) == f64::from(p)));
        assert_eq!((window_position(20.0, 41, 65), window_position(21.0, 41, 65)), (20.0, 45.0));
        assert_eq!(nodes_at_spacing(129, 65, 9), 17);
        assert_eq!(nodes_at_spacing(1280, 512, 9), 22);
        assert_eq!(nodes_at_spacing(800, 512, 9), 14);
    }

    #[test]
    fn the_same_frame_size_gives_the_same_file() {
        let src = window(65, 33, Some((9, 5)));
        let out = transfer(&src, &optics(65, 33), None).unwrap();
        assert_eq!(out, src.bytes());
    }

    /// The carried file's gains equal the window's at the pixel the same distance from the same edge, the
    /// interior the window's middle, and its cell is the window's at the pixel's own cell coordinates.
    /// Nodes 8 px apart in both files, so that the two bilinear interpolations share their knots and
    /// agree up to f32 rounding of the weights (a few ulp of the gain: 1e-5 here).
    #[test]
    fn gains_near_each_edge_are_the_windows_and_the_interior_its_middle() {
        let src = window(65, 33, Some((9, 5)));
        let out = transfer(&src, &optics(129, 65), None).unwrap();
        let h = *LaeFile::parse(&out).unwrap().header();
        assert_eq!((h.width, h.height, h.gain_map), (129, 65, Some((17, 9))));
        let file = LaeFile::parse(src.bytes()).unwrap();
        for l in 0..2 {
            let cell = file.tile(l, 0, 0, 0, 0).unwrap();
            for y in 0..65 {
                let wy = window_position(f64::from(y), 65, 33) as u32;
                let (full, _) = rows(&out, (l, 0, 0), y);
                let (win, _) = rows(src.bytes(), (l, 0, 0), wy);
                for x in 0..129u32 {
                    let wx = window_position(f64::from(x), 129, 65) as u32;
                    let g_full = full[x as usize] / cell.scale(x % 8, y % 4);
                    let g_win = win[wx as usize] / cell.scale(wx % 8, wy % 4);
                    assert!((g_full - g_win).abs() <= 1e-5, "layer {l} ({x}, {y}) <- ({wx}, {wy}): {g_full} {g_win}");
                }
            }
        }
    }

    /// A 3-colour window LAE for `optics(w, h)` (seed 7, period 8 x 4) in which only colour `trained` has
    /// a cell and a map (the others the identity, as `rph train` writes untrained colours).
    fn window_rgb(w: u32, h: u32, nodes: (u32, u32), trained: u32) -> LaeData {
        let header = window_header(w, h, 3, Some(nodes));
        let mut buf = vec![0u8; write::file_len(&header).unwrap()];
        write::start(&header, &mut buf).unwrap();
        for l in 0..2 {
            let s: Vec<f32> = (0..32).map(|i| 1.0 + 0.01 * (i + trained) as f32 - 0.1 * l as f32).collect();
            let b: Vec<f32> = (0..32).map(|i| 0.002 * (i * (trained + 1)) as f32).collect();
            write::put_tile(&header, &mut buf, (l, 0, trained), (0, 0), &s, &b).unwrap();
            let g: Vec<f32> =
                (0..nodes.0 * nodes.1).map(|k| 0.6 + 0.3 * ((k * 5 + l + trained) % 7) as f32 / 7.0).collect();
            write::put_gain(&header, &mut buf, (l, 0, trained), &g).unwrap();
        }
        write::finish(&header, &mut buf).unwrap();
        LaeData::from_bytes(&format!("window{trained}.rlae"), buf).unwrap()
    }

    /// Green trained in a 65 x 33 window and red in an 81 x 41 one, both carried to 129 x 65 with the same
    /// nodes: the merged file's green rows are the green file's, its red rows the red file's, blue the
    /// identity; a colour given twice and files of other nodes are refused.
    #[test]
    fn colours_trained_apart_merge_into_one_file() {
        use rph_core::optics::Colour;
        let target = optics(129, 65);
        let green = transfer(&window_rgb(65, 33, (9, 5), 1), &target, Some((17, 9))).unwrap();
        let red = transfer(&window_rgb(81, 41, (11, 6), 0), &target, Some((17, 9))).unwrap();
        let part = |name, bytes, colours| ColourSource { name, bytes, colours };
        let merged = merge_colours(&[
            part("green", &green[..], &[Colour::Green][..]),
            part("red", &red[..], &[Colour::Red][..]),
        ])
        .unwrap();
        assert!(LaeFile::parse(&merged).is_ok(), "the merged file's checksum and layout hold");
        for l in 0..2 {
            for y in [0, 17, 40, 64] {
                assert_eq!(rows(&merged, (l, 0, 1), y), rows(&green, (l, 0, 1), y), "green layer {l} row {y}");
                assert_eq!(rows(&merged, (l, 0, 0), y), rows(&red, (l, 0, 0), y), "red layer {l} row {y}");
                assert_ne!(rows(&red, (l, 0, 0), y), rows(&green, (l, 0, 0), y), "the two files differ in red");
                let (s, b) = rows(&merged, (l, 0, 2), y);
                assert!(s.iter().all(|&v| v == 1.0) && b.iter().all(|&v| v == 0.0), "blue stays the identity");
            }
        }
        let e =
            merge_colours(&[part("a", &green[..], &[Colour::Green][..]), part("b", &green[..], &[Colour::Green][..])])
                .unwrap_err()
                .to_string();
        assert!(e.contains("green is trained in both a and b"), "{e}");
        let coarse = transfer(&window_rgb(81, 41, (11, 6), 0), &target, Some((9, 5))).unwrap();
        let e =
            merge_colours(&[part("g", &green[..], &[Colour::Green][..]), part("r", &coarse[..], &[Colour::Red][..])])
                .unwrap_err()
                .to_string();
        assert!(e.contains("edge gain map: Some((9, 5)) vs Some((17, 9))"), "{e}");
    }

    #[test]
    fn per_pixel_files_and_other_optics_are_refused() {
        let src = window(65, 33, Some((9, 5)));
        // Trained for 65 x 33 of the default optics: another wavelength is refused.
        let mut p = *optics(129, 65).params();
        p.wavelengths_m[1] = 530e-9;
        let e = transfer(&src, &p.validate().unwrap(), None).unwrap_err().to_string();
        assert!(e.contains("other optics"), "{e}");
        // A map wider than the frame, and a map asked of a file without one.
        let e = transfer(&src, &optics(129, 65), Some((130, 9))).unwrap_err().to_string();
        assert!(e.contains("--edge-map 130x9"), "{e}");
        let no_map = window(65, 33, None);
        assert!(
            transfer(&no_map, &optics(129, 65), Some((9, 5))).unwrap_err().to_string().contains("no edge gain map")
        );
        // Without a map the header alone changes: same records, the new size and optics.
        let out = transfer(&no_map, &optics(129, 65), None).unwrap();
        let h = *LaeFile::parse(&out).unwrap().header();
        assert_eq!((h.width, h.height), (129, 65));
        assert_eq!(h.binding.unwrap().optics, optics_fingerprint(&optics(129, 65)));
        // A per-pixel (version 2) file.
        let mut header = *no_map.header();
        header.binding = Some(LaeBinding { period: None, ..header.binding.unwrap() });
        (header.tile_width, header.tile_height) = (8, 4);
        let mut v2 = vec![0u8; write::file_len(&header).unwrap()];
        write::start(&header, &mut v2).unwrap();
        write::finish(&header, &mut v2).unwrap();
        let per_pixel = LaeData::from_bytes("v2.rlae", v2).unwrap();
        let e = transfer(&per_pixel, &optics(129, 65), None).unwrap_err().to_string();
        assert!(e.contains("per-pixel"), "{e}");
        // A frame smaller than the period.
        let e = transfer(&src, &optics(4, 4), None).unwrap_err().to_string();
        assert!(e.contains("--resolution 4x4") && e.contains("period 8 x 4"), "{e}");
    }
}
