extern crate std;
use std::vec;
use std::vec::Vec;

use super::*;

fn header(storage: Storage) -> LaeHeader {
    LaeHeader {
        storage,
        layers: 2,
        frames: 3,
        colours: 3,
        width: 10,
        height: 7,
        tile_width: 4,
        tile_height: 4,
        binding: None,
        gain_map: None,
    }
}

fn value(l: u32, t: u32, c: u32, x: u32, y: u32) -> (f32, f32) {
    let k = (l * 7 + t * 5 + c * 3) as f32;
    (0.5 + 0.01 * (x as f32 + 2.0 * y as f32) + 0.02 * k, -0.1 + 0.003 * (x * y) as f32 + 0.001 * k)
}

fn build(h: &LaeHeader) -> Vec<u8> {
    let mut buf = vec![0u8; write::file_len(h).unwrap()];
    write::start(h, &mut buf).unwrap();
    for ((l, t, c), (tx, ty)) in h.records() {
        let (x0, y0, w, hh) = h.tile_rect(tx, ty);
        let (s, b): (Vec<f32>, Vec<f32>) =
            (y0..y0 + hh).flat_map(|y| (x0..x0 + w).map(move |x| value(l, t, c, x, y))).unzip();
        write::put_tile(h, &mut buf, (l, t, c), (tx, ty), &s, &b).unwrap();
    }
    write::finish(h, &mut buf).unwrap();
    buf
}

#[test]
fn crc32_check_value() {
    assert_eq!(crc32(b"123456789"), 0xCBF4_3926);
    assert_eq!(crc32(b""), 0);
}

#[test]
fn round_trip_within_the_stated_quantisation_error() {
    for storage in [Storage::I8, Storage::I16] {
        let h = header(storage);
        let buf = build(&h);
        let f = LaeFile::parse(&buf).unwrap();
        assert_eq!(*f.header(), h);
        let mut worst = 0.0f32;
        for l in 0..2 {
            for t in 0..3 {
                for c in 0..3 {
                    for ty in 0..2 {
                        for tx in 0..3 {
                            let tile = f.tile(l, t, c, tx, ty).unwrap();
                            let (s_step, b_step) = tile.steps();
                            let (w, hh) = tile.size();
                            let (x0, y0) = tile.origin();
                            for y in 0..hh {
                                for x in 0..w {
                                    let (sv, bv) = value(l, t, c, x0 + x, y0 + y);
                                    let es = (tile.scale(x, y) - sv).abs();
                                    let eb = (tile.bias(x, y) - bv).abs();
                                    assert!(es <= s_step / 2.0 + 1e-6 && eb <= b_step / 2.0 + 1e-6);
                                    worst = worst.max(es);
                                }
                            }
                        }
                    }
                }
            }
        }
        // Scales here lie within 0.5 of 1: i8 error <= 0.5 / 254 = 2e-3, i16 <= 0.5 / 65534 = 7.6e-6.
        let bound = match storage {
            Storage::I8 => 0.5 / 254.0,
            Storage::I16 => 0.5 / 65534.0,
        };
        assert!(worst <= bound + 1e-6, "{storage:?}: {worst}");
    }
}

#[test]
fn identity_tiles_are_exact_and_apply_is_plain_discard() {
    let h = header(Storage::I8);
    let mut buf = vec![0u8; write::file_len(&h).unwrap()];
    write::start(&h, &mut buf).unwrap();
    write::finish(&h, &mut buf).unwrap();
    let f = LaeFile::parse(&buf).unwrap();
    let tile = f.tile(1, 2, 2, 2, 1).unwrap();
    assert_eq!((tile.origin(), tile.size()), ((8, 4), (2, 3)));
    let a = [0.0, 0.25, 0.5, 0.75, 1.0, 0.3];
    let mut out = [9.0f32; 6];
    tile.apply(&a, &mut out).unwrap();
    assert_eq!(out, a);
    let mut plain = [0.0f32; 6];
    apply_identity(&a, &mut plain).unwrap();
    assert_eq!(plain, a);
    apply(&a, &[1.0; 6], &[0.0; 6], &mut plain).unwrap();
    assert_eq!(plain, a);
    apply(&a, &[2.0; 6], &[0.5; 6], &mut plain).unwrap();
    assert_eq!(plain[1], 1.0);
    assert!(apply(&a, &[1.0; 5], &[0.0; 6], &mut plain).is_err());
    assert!(tile.apply(&a[..5], &mut out).is_err());
}

#[test]
fn the_reader_refuses_every_kind_of_bad_file_without_panicking() {
    let h = header(Storage::I16);
    let good = build(&h);
    let n = good.len();
    assert_eq!(LaeFile::parse(&good[..n - 1]).err(), Some(LaeError::Truncated { got: n - 1, expected: n }));
    let mut long = good.clone();
    long.push(0);
    assert_eq!(LaeFile::parse(&long).err(), Some(LaeError::TrailingBytes { got: n + 1, expected: n }));
    assert_eq!(LaeFile::parse(&good[..10]).err(), Some(LaeError::Truncated { got: 10, expected: HEADER_LEN }));
    let mut bad = good.clone();
    bad[0] = b'X';
    assert_eq!(LaeFile::parse(&bad).err(), Some(LaeError::Magic));
    let mut bad = good.clone();
    bad[4] = 5;
    assert_eq!(LaeFile::parse(&bad).err(), Some(LaeError::Version(5)));
    // A v1 file relabelled v2, v3 or v4 is refused: its length no longer fits the longer header (or its CRC).
    for version in [2, 3, 4] {
        let mut bad = good.clone();
        bad[4] = version;
        assert!(LaeFile::parse(&bad).is_err());
    }
    let mut bad = good.clone();
    bad[6] = 3;
    assert_eq!(LaeFile::parse(&bad).err(), Some(LaeError::Storage(3)));
    let mut bad = good.clone();
    bad[100] ^= 1;
    assert!(matches!(LaeFile::parse(&bad), Err(LaeError::Checksum { .. })));
    // A NaN step with a matching checksum.
    let mut bad = good.clone();
    bad[HEADER_LEN..HEADER_LEN + 4].copy_from_slice(&f32::NAN.to_le_bytes());
    let crc = crc32(&bad[..n - 4]);
    bad[n - 4..].copy_from_slice(&crc.to_le_bytes());
    assert_eq!(LaeFile::parse(&bad).err(), Some(LaeError::Step { tile: 0 }));
    // A finite but huge step (the lae_file fuzz target's finding, fuzz/regressions/lae_file/: steps near
    // 5e37 made the scale infinite and the output NaN): refused above MAX_STEP, accepted at it.
    for (step, ok) in [(5.3e37f32, false), (MAX_STEP * 1.01, false), (MAX_STEP, true)] {
        let mut bad = good.clone();
        bad[HEADER_LEN..HEADER_LEN + 4].copy_from_slice(&step.to_le_bytes());
        let crc = crc32(&bad[..n - 4]);
        bad[n - 4..].copy_from_slice(&crc.to_le_bytes());
        assert_eq!(LaeFile::parse(&bad).is_ok(), ok, "step {step}");
    }
    // Huge dimensions: refused by size, not by allocation or overflow.
    let mut bad = good.clone();
    bad[8..12].copy_from_slice(&u32::MAX.to_le_bytes());
    bad[12..16].copy_from_slice(&u32::MAX.to_le_bytes());
    assert!(LaeFile::parse(&bad).is_err());
    let f = LaeFile::parse(&good).unwrap();
    assert_eq!(f.tile(2, 0, 0, 0, 0).err(), Some(LaeError::OutOfRange));
    assert_eq!(f.tile(0, 0, 3, 0, 0).err(), Some(LaeError::OutOfRange));
    assert_eq!(f.tile(0, 0, 0, 3, 0).err(), Some(LaeError::OutOfRange));
    // Every prefix and many single-byte corruptions: no panic.
    for len in 0..n {
        let _ = LaeFile::parse(&good[..len]);
    }
    for i in 0..n {
        let mut bad = good.clone();
        bad[i] = bad[i].wrapping_add(0x5A);
        let _ = LaeFile::parse(&bad);
    }
    let zero = LaeHeader { layers: 0, ..h };
    assert_eq!(write::file_len(&zero).err(), Some(LaeError::Header("layers must be >= 1")));
    let mut buf = vec![0u8; n];
    write::start(&h, &mut buf).unwrap();
    assert_eq!(write::put_tile(&h, &mut buf, (0, 0, 0), (0, 0), &[f32::NAN; 16], &[0.0; 16]), Err(LaeError::NotFinite));
    assert!(write::put_tile(&h, &mut buf, (0, 0, 0), (0, 0), &[1.0; 15], &[0.0; 16]).is_err());
    assert!(write::start(&h, &mut buf[1..]).is_err());
}

#[test]
fn version_2_carries_the_binding_and_round_trips() {
    use super::{HEADER_LEN_V2, LaeBinding};
    let binding = LaeBinding { seed: 0x0123_4567_89ab_cdef, optics: 42, period: None };
    let h = LaeHeader { binding: Some(binding), ..header(Storage::I16) };
    let mut buf = vec![0u8; write::file_len(&h).unwrap()];
    assert_eq!(buf.len(), write::file_len(&header(Storage::I16)).unwrap() + (HEADER_LEN_V2 - HEADER_LEN));
    write::start(&h, &mut buf).unwrap();
    let s: Vec<f32> = (0..16).map(|i| 1.0 + i as f32 / 100.0).collect();
    let b: Vec<f32> = (0..16).map(|i| -(i as f32) / 50.0).collect();
    write::put_tile(&h, &mut buf, (1, 2, 0), (0, 0), &s, &b).unwrap();
    write::finish(&h, &mut buf).unwrap();
    assert_eq!(u16::from_le_bytes([buf[4], buf[5]]), 2);
    let f = LaeFile::parse(&buf).unwrap();
    assert_eq!(f.header().binding, Some(binding));
    let t = f.tile(1, 2, 0, 0, 0).unwrap();
    // i16: within max|s - 1| / 65534 = 2.3e-6 (plus f32 rounding).
    assert!((t.scale(3, 2) - s[11]).abs() < 3e-6 && (t.bias(3, 2) - b[11]).abs() < 1e-5);
    // Truncated inside the binding.
    assert_eq!(LaeFile::parse(&buf[..50]).err(), Some(LaeError::Truncated { got: 50, expected: HEADER_LEN_V2 }));
}

#[test]
fn optics_fingerprint_tells_configurations_apart() {
    use super::optics_fingerprint;
    use crate::optics::OpticsParams;
    let a = OpticsParams::default().validate().unwrap();
    assert_eq!(optics_fingerprint(&a), optics_fingerprint(&OpticsParams::default().validate().unwrap()));
    for p in [
        OpticsParams { width: 640, ..Default::default() },
        OpticsParams { pitch_m: 8e-6, ..Default::default() },
        OpticsParams { near_layer_m: 0.101, ..Default::default() },
        OpticsParams { wavelengths_m: [660e-9, 532e-9, 450e-9], ..Default::default() },
    ] {
        assert_ne!(optics_fingerprint(&a), optics_fingerprint(&p.validate().unwrap()));
    }
}

/// A version 3 header: a 5 x 3 phase period on the 10 x 7 frame, 4 x 2 storage tiles over the cell.
fn periodic(storage: Storage) -> LaeHeader {
    let binding = LaeBinding { seed: 9, optics: 7, period: crate::phase::Period::new(5, 3) };
    LaeHeader { tile_width: 4, tile_height: 2, binding: Some(binding), ..header(storage) }
}

#[test]
fn version_3_stores_one_period_cell_and_rows_repeat_it() {
    use super::HEADER_LEN_V3;
    let h = periodic(Storage::I16);
    assert_eq!((h.version(), h.header_len(), h.cell()), (3, HEADER_LEN_V3, (5, 3)));
    assert_eq!((h.tiles_across(), h.tiles_down()), (2, 2));
    // Records cover the 5 x 3 cell only: 2 x 2 tiles of 8 + 2 * 8 * 2 bytes per plane.
    let planes = 2 * 3 * 3;
    assert_eq!(write::file_len(&h).unwrap(), HEADER_LEN_V3 + planes * 4 * (8 + 32) + TRAILER_LEN);
    let buf = build(&h);
    assert_eq!(u16::from_le_bytes([buf[4], buf[5]]), 3);
    let f = LaeFile::parse(&buf).unwrap();
    assert_eq!(*f.header(), h);
    assert_eq!(LaeHeader::decode(&buf[..HEADER_LEN_V3]), Ok(h));
    // Every pixel of every row is the cell's (x mod 5, y mod 3), read through the tile it lies in.
    let (mut s, mut b) = (vec![0.0f32; 10], vec![0.0f32; 10]);
    for (l, t, c) in [(0, 0, 0), (1, 2, 2), (0, 1, 1)] {
        for y in 0..7 {
            f.row((l, t, c), y, &mut s, &mut b).unwrap();
            for x in 0..10u32 {
                let (cx, cy) = (x % 5, y % 3);
                let tile = f.tile(l, t, c, cx / 4, cy / 2).unwrap();
                let (tx, ty) = (cx % 4, cy % 2);
                assert_eq!((s[x as usize], b[x as usize]), (tile.scale(tx, ty), tile.bias(tx, ty)), "{x} {y}");
                // and within the i16 quantisation of the value written at the cell's pixel
                let (vs, vb) = value(l, t, c, cx, cy);
                assert!((s[x as usize] - vs).abs() < 2e-5 && (b[x as usize] - vb).abs() < 2e-5);
            }
        }
    }
    assert_eq!(f.row((0, 0, 0), 7, &mut s, &mut b), Err(LaeError::OutOfRange));
    assert!(matches!(f.row((0, 0, 0), 0, &mut s[1..], &mut b), Err(LaeError::BufferLength(_))));
    assert_eq!(f.row((2, 0, 0), 0, &mut s, &mut b), Err(LaeError::OutOfRange));
    // Truncated inside the period.
    assert_eq!(LaeFile::parse(&buf[..60]).err(), Some(LaeError::Truncated { got: 60, expected: HEADER_LEN_V3 }));
}

#[test]
fn rows_of_a_tiled_file_are_its_tiles() {
    let h = header(Storage::I8);
    let f_buf = build(&h);
    let f = LaeFile::parse(&f_buf).unwrap();
    let (mut s, mut b) = (vec![0.0f32; 10], vec![0.0f32; 10]);
    for y in 0..7 {
        f.row((1, 1, 2), y, &mut s, &mut b).unwrap();
        for x in 0..10u32 {
            let tile = f.tile(1, 1, 2, x / 4, y / 4).unwrap();
            assert_eq!((s[x as usize], b[x as usize]), (tile.scale(x % 4, y % 4), tile.bias(x % 4, y % 4)));
        }
    }
}

#[test]
fn version_3_refuses_periods_and_tiles_that_do_not_fit() {
    let mut bytes = build(&periodic(Storage::I8));
    // A zero period on either axis.
    for at in [56, 60] {
        let mut b = bytes.clone();
        b[at..at + 4].copy_from_slice(&0u32.to_le_bytes());
        assert!(matches!(LaeHeader::decode(&b), Err(LaeError::Header(_))), "{at}");
    }
    // A period wider than the frame, and a tile wider than the cell.
    bytes[56..60].copy_from_slice(&11u32.to_le_bytes());
    assert!(matches!(LaeHeader::decode(&bytes), Err(LaeError::Header(_))));
    let wide = LaeHeader { tile_width: 6, ..periodic(Storage::I8) };
    assert!(matches!(wide.geometry(), Err(LaeError::Header(_))));
    // A period as large as the frame is the frame: the same records as version 2.
    let whole = LaeBinding { period: crate::phase::Period::new(10, 7), ..periodic(Storage::I8).binding.unwrap() };
    let h = LaeHeader { binding: Some(whole), ..header(Storage::I8) };
    let v2 = LaeHeader { binding: Some(LaeBinding { period: None, ..whole }), ..h };
    assert_eq!(h.geometry().unwrap().0, v2.geometry().unwrap().0);
}

/// A version 4 header: the version 3 one with a 4 x 3 gain map on the 10 x 7 frame.
fn with_gain(storage: Storage) -> LaeHeader {
    LaeHeader { gain_map: Some((4, 3)), ..periodic(storage) }
}

/// Gain of node (i, j) of plane (l, t, c) written by [`build_with_gain`].
fn node_gain(l: u32, t: u32, c: u32, i: u32, j: u32) -> f32 {
    0.75 + 0.1 * i as f32 + 0.05 * j as f32 + 0.01 * (l + 2 * t + 3 * c) as f32
}

fn build_with_gain(h: &LaeHeader) -> Vec<u8> {
    let mut buf = build(h);
    let (columns, rows) = h.gain_map.unwrap();
    for ((l, t, c), (tx, ty)) in h.records() {
        if (tx, ty) == (0, 0) {
            let g: Vec<f32> = (0..rows).flat_map(|j| (0..columns).map(move |i| node_gain(l, t, c, i, j))).collect();
            write::put_gain(h, &mut buf, (l, t, c), &g).unwrap();
        }
    }
    write::finish(h, &mut buf).unwrap();
    buf
}

#[test]
fn version_4_rows_are_the_cell_times_the_bilinear_gain() {
    use super::HEADER_LEN_V4;
    let h = with_gain(Storage::I16);
    assert_eq!((h.version(), h.header_len(), h.gain_map_len()), (4, HEADER_LEN_V4, 12));
    let planes = 2 * 3 * 3;
    assert_eq!(write::file_len(&h).unwrap(), HEADER_LEN_V4 + planes * 4 * (8 + 32) + planes * 12 * 4 + TRAILER_LEN);
    // A freshly started file is the identity, gains included.
    let mut fresh = vec![0u8; write::file_len(&h).unwrap()];
    write::start(&h, &mut fresh).unwrap();
    write::finish(&h, &mut fresh).unwrap();
    let f = LaeFile::parse(&fresh).unwrap();
    assert_eq!(f.gain((1, 2, 2), (3, 2)), Ok(1.0));
    let buf = build_with_gain(&h);
    assert_eq!(u16::from_le_bytes([buf[4], buf[5]]), 4);
    let f = LaeFile::parse(&buf).unwrap();
    assert_eq!(*f.header(), h);
    assert_eq!(LaeHeader::decode(&buf[..HEADER_LEN_V4]), Ok(h));
    assert_eq!(f.gain((1, 2, 1), (2, 1)), Ok(node_gain(1, 2, 1, 2, 1)));
    assert_eq!(f.gain((0, 0, 0), (4, 0)), Err(LaeError::OutOfRange));
    // Reference: nodes at x = i 9 / 3 = 3 i and y = j 6 / 2 = 3 j, bilinear in f64, times the cell value.
    let (mut s, mut b) = (vec![0.0f32; 10], vec![0.0f32; 10]);
    for (l, t, c) in [(0, 0, 0), (1, 2, 2), (0, 1, 1)] {
        for y in 0..7u32 {
            f.row((l, t, c), y, &mut s, &mut b).unwrap();
            for x in 0..10u32 {
                let (u, v) = (x as f64 / 3.0, y as f64 / 3.0);
                let (i, j) = ((u.floor() as u32).min(2), (v.floor() as u32).min(1));
                let (fx, fy) = (u - i as f64, v - j as f64);
                let n = |i, j| node_gain(l, t, c, i, j) as f64;
                let g = n(i, j) * (1.0 - fx) * (1.0 - fy)
                    + n(i + 1, j) * fx * (1.0 - fy)
                    + n(i, j + 1) * (1.0 - fx) * fy
                    + n(i + 1, j + 1) * fx * fy;
                let tile = f.tile(l, t, c, (x % 5) / 4, (y % 3) / 2).unwrap();
                let (cs, cb) =
                    (tile.scale((x % 5) % 4, (y % 3) % 2) as f64, tile.bias((x % 5) % 4, (y % 3) % 2) as f64);
                // f32 arithmetic of a few operations on values near 1: within 1e-6 relative.
                for (got, want) in [(s[x as usize] as f64, g * cs), (b[x as usize] as f64, g * cb)] {
                    assert!((got - want).abs() <= 1e-6 * want.abs().max(1.0), "({x}, {y}): {got} vs {want}");
                }
            }
        }
    }
    // A version 3 file (the same cell, no map) gives the rows without the gain.
    let v3 = build(&periodic(Storage::I16));
    let f3 = LaeFile::parse(&v3).unwrap();
    let (mut s3, mut b3) = (vec![0.0f32; 10], vec![0.0f32; 10]);
    // (Row 5: its gains 0.883 + x / 30 are 1 at no pixel.)
    f3.row((0, 1, 1), 5, &mut s3, &mut b3).unwrap();
    f.row((0, 1, 1), 5, &mut s, &mut b).unwrap();
    assert!(s.iter().zip(&s3).all(|(a, b)| a != b), "the map changed every pixel of this row");
}

#[test]
fn version_4_refuses_bad_maps_and_bad_gains() {
    let h = with_gain(Storage::I8);
    // A map needs a period, and 2..=side nodes.
    let no_period = LaeHeader { binding: Some(LaeBinding { period: None, ..h.binding.unwrap() }), ..h };
    assert!(matches!(no_period.geometry(), Err(LaeError::Header(_))));
    for nodes in [(1, 3), (4, 1), (11, 3), (4, 8)] {
        assert!(matches!(LaeHeader { gain_map: Some(nodes), ..h }.geometry(), Err(LaeError::Header(_))), "{nodes:?}");
    }
    let mut buf = build_with_gain(&h);
    assert!(LaeFile::parse(&buf).is_ok());
    // Truncated inside the map's node counts.
    assert_eq!(LaeHeader::decode(&buf[..68]), Err(LaeError::Truncated { got: 68, expected: 72 }));
    // A NaN, a negative and a too-large gain, each with a valid checksum: refused, naming plane and node.
    let at = h.gain_map_offset(5) + 4 * 7;
    for bad in [f32::NAN, -0.5, 2.0e3] {
        buf[at..at + 4].copy_from_slice(&bad.to_le_bytes());
        write::finish(&h, &mut buf).unwrap();
        assert_eq!(LaeFile::parse(&buf), Err(LaeError::Gain { plane: 5, node: 7 }), "{bad}");
    }
    // The writer refuses them too, and a map for a header without one.
    let mut fresh = vec![0u8; write::file_len(&h).unwrap()];
    write::start(&h, &mut fresh).unwrap();
    assert_eq!(
        write::put_gain(&h, &mut fresh, (0, 0, 0), &[f32::INFINITY; 12]),
        Err(LaeError::Gain { plane: 0, node: 0 })
    );
    assert!(matches!(write::put_gain(&h, &mut fresh, (0, 0, 0), &[1.0; 11]), Err(LaeError::BufferLength(_))));
    let v3 = periodic(Storage::I8);
    let mut b3 = vec![0u8; write::file_len(&v3).unwrap()];
    assert!(matches!(write::put_gain(&v3, &mut b3, (0, 0, 0), &[]), Err(LaeError::Header(_))));
}

#[test]
fn gain_nodes_split_an_axis_evenly() {
    // 10 pixels, 4 nodes at 0, 3, 6, 9.
    assert_eq!(gain_node(0, 10, 4), (0, 0, 9));
    assert_eq!(gain_node(3, 10, 4), (1, 0, 9));
    assert_eq!(gain_node(4, 10, 4), (1, 3, 9));
    assert_eq!(gain_node(9, 10, 4), (2, 9, 9));
    assert_eq!(gain_node(50, 10, 4), (2, 9, 9));
    // 1280 pixels, 9 nodes: node i at 1279 i / 8; pixel 640 is 0.5 px past node 4 (at 639.5), 0.5 of
    // the 159.875 px to node 5: 4 / 1279.
    assert_eq!(gain_node(640, 1280, 9), (4, 4, 1279));
    assert_eq!(gain_node(5, 1, 4), (0, 0, 1));
    assert_eq!(gain_node(5, 10, 1), (0, 0, 1));
}
