//! Writes a tile-periodic LAE (format version 3, or 4 with an edge gain map) for the default optics, so
//! that the cost of applying a display-size encoder can be measured without training one: one P x P cell
//! per layer, frame and colour, scale 0.8..1.0 and bias 0..0.04 in patterns, gains 1..1.3 rising towards
//! the edges, bound to seed 1, the default optics and the period.
//!
//! `cargo run --release -p rph-tests --example tile_lae -- OUT.rlae [P] [FRAMES] [CxR]` (P = 64, FRAMES =
//! 8, no map), then
//! `rph holo MPI --out A --frames 8 --seed 1 --phase-period P` against `rph holo MPI --out B --lae OUT.rlae`
//! (docs/TRAINING.md "Tile-shared encoders" has the measured cost).

use rph_core::lae::{LaeBinding, LaeHeader, Storage, optics_fingerprint, write};
use rph_core::optics::OpticsParams;
use rph_core::phase::Period;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let out = args.get(1).expect("usage: tile_lae OUT.rlae [P] [FRAMES] [CxR]");
    let p: u32 = args.get(2).map_or(64, |s| s.parse().expect("P: a whole number"));
    let frames: u32 = args.get(3).map_or(8, |s| s.parse().expect("FRAMES: a whole number"));
    let gain_map: Option<(u32, u32)> = args.get(4).map(|s| {
        let (c, r) = s.split_once('x').expect("CxR: nodes, e.g. 13x8");
        (c.parse().expect("C: a whole number"), r.parse().expect("R: a whole number"))
    });
    let optics = OpticsParams::default().validate().expect("the default optics");
    let period = Period::new(p, p).expect("P >= 1");
    let header = LaeHeader {
        storage: Storage::I8,
        layers: optics.layer_count(),
        frames,
        colours: 3,
        width: optics.width(),
        height: optics.height(),
        tile_width: p.min(32),
        tile_height: p.min(32),
        binding: Some(LaeBinding { seed: 1, optics: optics_fingerprint(&optics), period: Some(period) }),
        gain_map,
    };
    let mut buf = vec![0u8; write::file_len(&header).expect("a valid header")];
    write::start(&header, &mut buf).expect("start");
    for ((l, t, c), tile) in header.records() {
        let (x0, y0, w, h) = header.tile_rect(tile.0, tile.1);
        let (s, b): (Vec<f32>, Vec<f32>) = (y0..y0 + h)
            .flat_map(|y| (x0..x0 + w).map(move |x| (x, y)))
            .map(|(x, y)| {
                let k = (x * 7 + y * 3 + l + 5 * t + 11 * c) % 17;
                (0.8 + k as f32 / 80.0, ((x + y + l) % 5) as f32 / 100.0)
            })
            .unzip();
        write::put_tile(&header, &mut buf, (l, t, c), tile, &s, &b).expect("a tile");
        if let (Some((mx, my)), (0, 0)) = (gain_map, tile) {
            let edge = |i: u32, n: u32| i.min(n - 1 - i) as f32 / n as f32;
            let g: Vec<f32> =
                (0..my).flat_map(|j| (0..mx).map(move |i| 1.3 - 0.6 * edge(i, mx).min(edge(j, my)))).collect();
            write::put_gain(&header, &mut buf, (l, t, c), &g).expect("a gain map");
        }
    }
    write::finish(&header, &mut buf).expect("finish");
    std::fs::write(out, &buf).expect("writing the file");
    let map = gain_map.map_or(String::new(), |(c, r)| format!(", {c} x {r} gain maps"));
    println!("wrote {out}: {} bytes, {p} x {p} cell{map}, {frames} frames, 21 layers, 3 colours, seed 1", buf.len());
}
