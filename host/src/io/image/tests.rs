//! PNG vectors from `testdata/gen_png.py` (Python zlib, independent of the png crate), sRGB values
//! from the IEC 61966-2-1 formula evaluated by hand, and round trips.

use super::*;

macro_rules! golden {
    ($name:literal) => {
        include_bytes!(concat!("../testdata/", $name)).as_slice()
    };
}

fn px(img: &DecodedPng, x: usize, y: usize) -> [f32; 4] {
    img.rgba[(x, y)]
}

#[test]
fn decodes_every_layout_to_rgba() {
    let g = decode_png(golden!("grey16_2x1.png"), "t").unwrap();
    assert_eq!((g.colour, g.bit_depth, g.rgba.shape()), (PngColour::Grey, 16, (2, 1)));
    assert_eq!((px(&g, 0, 0), px(&g, 1, 0)), ([0.0, 0.0, 0.0, 1.0], [1.0; 4]));
    let ga = decode_png(golden!("greya8_2x1.png"), "t").unwrap();
    assert_eq!((ga.colour, ga.bit_depth), (PngColour::GreyAlpha, 8));
    assert_eq!((px(&ga, 0, 0), px(&ga, 1, 0)), ([0.2, 0.2, 0.2, 1.0], [1.0, 1.0, 1.0, 0.0]));
    let rgb = decode_png(golden!("rgb8_1x2.png"), "t").unwrap();
    assert_eq!((rgb.colour, rgb.rgba.shape()), (PngColour::Rgb, (1, 2)));
    assert_eq!(px(&rgb, 0, 1), [0.0, 128.0 / 255.0, 1.0, 1.0]);
    let rgba = decode_png(golden!("rgba16_2x1.png"), "t").unwrap();
    assert_eq!((rgba.colour, rgba.bit_depth), (PngColour::Rgba, 16));
    assert_eq!(px(&rgba, 0, 0), [1.0, 0.0, 32768.0 / 65535.0, 1.0]);
    assert_eq!(px(&rgba, 1, 0), [1.0 / 65535.0, 2.0 / 65535.0, 3.0 / 65535.0, 0.0]);
    let pal = decode_png(golden!("pal8_2x1.png"), "t").unwrap();
    assert_eq!(pal.colour, PngColour::Indexed);
    assert!(!pal.colour.has_alpha());
    let e = |v: f32| v / 255.0;
    assert_eq!(px(&pal, 0, 0), [e(40.0), e(50.0), e(60.0), 1.0]);
    assert_eq!(px(&pal, 1, 0), [e(10.0), e(20.0), e(30.0), e(128.0)]);
}

#[test]
fn srgb_matches_the_standard() {
    // Hand-evaluated IEC 61966-2-1: ((0.5 + 0.055) / 1.055)^2.4 = 0.21404114..., and the inverse.
    assert!((srgb_to_linear(0.5) - 0.214_041_14).abs() < 1e-7);
    assert!((linear_to_srgb(0.214_041_14) - 0.5).abs() < 1e-6);
    assert!((linear_to_srgb(0.5) - 0.735_356_9).abs() < 1e-6);
    assert_eq!(srgb_to_linear(0.04045), (0.04045f32 as f64 / 12.92) as f32);
    assert_eq!(linear_to_srgb(0.002), (12.92 * 0.002f32 as f64) as f32);
    assert_eq!((srgb_to_linear(0.0), srgb_to_linear(1.0)), (0.0, 1.0));
    assert_eq!((linear_to_srgb(-1.0), linear_to_srgb(2.0), linear_to_srgb(f32::NAN)), (0.0, 1.0, 0.0));
    // The two branches meet (the standard's constants make the curve continuous to ~1e-7).
    let below = srgb_to_linear(0.04045);
    let above = (((0.04045f64 + 0.055) / 1.055).powf(2.4)) as f32;
    assert!((below - above).abs() < 1e-7);
    // Every 16-bit code survives decode then encode.
    for code in (0..=65535u32).step_by(97) {
        let v = code as f32 / 65535.0;
        assert_eq!(quantise(linear_to_srgb(srgb_to_linear(v)), 65535) as u32, code);
    }
}

#[test]
fn phase_levels_follow_the_convention() {
    assert_eq!(phase_to_level(0.0), 0);
    assert_eq!(phase_to_level(TAU / 256.0), 1);
    assert_eq!(phase_to_level(std::f64::consts::PI), 128);
    assert_eq!(phase_to_level(TAU * 255.4 / 256.0), 255);
    assert_eq!(phase_to_level(TAU * 255.6 / 256.0), 0, "rounds to 256 = 0 on the circle");
    assert_eq!(phase_to_level(-TAU / 256.0), 255);
    assert_eq!(phase_to_level(TAU * 1000.0 + TAU * 3.0 / 256.0), 3);
    assert_eq!((phase_to_level(f64::NAN), phase_to_level(f64::INFINITY)), (0, 0));
    for v in 0..=255u8 {
        assert_eq!(phase_to_level(level_to_phase(v)), v);
    }
    assert_eq!(level_to_phase(64), std::f64::consts::FRAC_PI_2);
}

#[test]
fn phase_png_reads_levels_and_round_trips() {
    let p = decode_phase_png(golden!("phase8_3x1.png"), "t").unwrap();
    assert_eq!(p.data(), &[0.0, std::f64::consts::FRAC_PI_2, 255.0 * TAU / 256.0]);
    let d = tempfile::tempdir().unwrap();
    let path = d.path().join("phase.png");
    let phase = Grid::from_fn(7, 3, |x, y| (x as f64 - 3.0) * 0.9 + y as f64 * 2.5);
    write_phase_png(&path, &phase).unwrap();
    let back = read_phase_png(&path).unwrap();
    for (a, b) in phase.data().iter().zip(back.data()) {
        // Nearest level on the circle: within half a step of the original phase.
        let d = (a - b).rem_euclid(TAU);
        assert!(d.min(TAU - d) <= TAU / 512.0 + 1e-12, "{a} -> {b}");
    }
    assert_eq!(phase_levels(&back), phase_levels(&phase));
    let e = decode_phase_png(golden!("grey16_2x1.png"), "p.png").unwrap_err().to_string();
    assert!(e.contains("p.png") && e.contains("16-bit grey"), "{e}");
    assert!(decode_phase_png(golden!("rgb8_1x2.png"), "p").is_err());
}

#[test]
fn writers_round_trip() {
    let d = tempfile::tempdir().unwrap();
    let p = d.path().join("g.png");
    let plane = Grid::from_fn(5, 4, |x, y| (x + 5 * y) as f32 / 19.0);
    write_grey8(&p, &plane, Encoding::Encoded).unwrap();
    let img = read_png(&p).unwrap();
    assert_eq!((img.colour, img.bit_depth), (PngColour::Grey, 8));
    assert_eq!(img.rgba.map(|v| quantise(v[0], 255)), plane.map(|&v| quantise(v, 255)));
    write_grey8(&p, &plane, Encoding::Linear).unwrap();
    let img = read_png(&p).unwrap();
    for (v, l) in img.rgba.data().iter().zip(plane.data()) {
        assert!((srgb_to_linear(v[0]) - l).abs() < 0.01, "{l}");
    }
    let (r, g, b) = (plane.clone(), plane.map(|v| 1.0 - v), plane.map(|_| 0.5));
    write_rgb8(&p, [&r, &g, &b], Encoding::Encoded).unwrap();
    let img = read_png(&p).unwrap();
    assert_eq!(img.colour, PngColour::Rgb);
    assert_eq!(img.rgba[(2, 3)], [17.0 / 19.0, 2.0 / 19.0, 0.5, 1.0].map(|v| quantise(v, 255) as f32 / 255.0));
    let samples: Vec<f32> = (0..24).map(|i| i as f32 / 23.0).collect();
    let bytes = encode_png(3, 2, 4, Depth::Sixteen, &samples).unwrap();
    let img = decode_png(&bytes, "t").unwrap();
    assert_eq!((img.colour, img.bit_depth), (PngColour::Rgba, 16));
    assert_eq!(img.rgba[(1, 1)], [16.0, 17.0, 18.0, 19.0].map(|v| quantise(v / 23.0, 65535) as f32 / 65535.0));
}

#[test]
fn writer_errors_name_the_file() {
    let d = tempfile::tempdir().unwrap();
    let e = write_grey8(&d.path().join("empty.png"), &Grid::new(0, 3, 0.0), Encoding::Linear).unwrap_err();
    assert!(e.to_string().contains("empty.png") && e.to_string().contains("0 x 3"), "{e}");
    let (a, b) = (Grid::new(2, 2, 0.0f32), Grid::new(3, 2, 0.0f32));
    assert!(write_rgb8(&d.path().join("x.png"), [&a, &a, &b], Encoding::Linear).is_err());
    assert!(encode_png(2, 2, 5, Depth::Eight, &[0.0; 20]).is_err());
    assert!(encode_png(2, 2, 1, Depth::Eight, &[0.0; 3]).is_err());
    let e = write_grey8(&d.path().join("no/dir/x.png"), &a, Encoding::Linear).unwrap_err();
    assert!(e.to_string().contains("no/dir"), "{e}");
}

#[test]
fn palette_of_partial_triples_is_refused() {
    // Found by the png_decode fuzz target: png 0.18.1 panics expanding a 14-byte PLTE.
    let g = golden!("pal8_2x1.png");
    let mut v = g[..33].to_vec();
    let plte = [10u8, 20, 30, 40, 50, 60, 70, 80];
    v.extend_from_slice(&(plte.len() as u32).to_be_bytes());
    v.extend_from_slice(b"PLTE");
    v.extend_from_slice(&plte);
    v.extend_from_slice(&[0; 4]);
    v.extend_from_slice(&g[33 + 18..]);
    let e = decode_png(&v, "p.png").unwrap_err().to_string();
    assert!(e.contains("p.png") && e.contains("PLTE chunk of 8 bytes"), "{e}");
}

#[test]
fn bad_input_is_an_error_not_a_panic() {
    let e = decode_png(golden!("bomb_header.png"), "bomb.png").unwrap_err().to_string();
    assert!(e.contains("bomb.png") && e.contains("size limit"), "{e}");
    let small = PngLimits { max_side: 1, max_pixels: 1 };
    assert!(decode_png_with(golden!("grey16_2x1.png"), "t", small).is_err());
    assert!(decode_png(b"", "t").is_err());
    assert!(decode_png(b"\x89PNG\r\n\x1a\nxxxx", "t").is_err());
    let g = golden!("rgb8_1x2.png");
    for cut in [8, 20, 33, g.len() - 13, g.len() - 1] {
        let _ = decode_png(&g[..cut], "t");
    }
    let mut flipped = g.to_vec();
    flipped[45] ^= 0xff;
    assert!(decode_png(&flipped, "t").is_err());
    let e = read_png(Path::new("definitely/missing.png")).unwrap_err().to_string();
    assert!(e.contains("missing.png"), "{e}");
}

#[test]
fn fuzz_regressions() {
    // Crash input of the png_decode target (PLTE of 14 bytes), kept as found.
    assert!(decode_png(golden!("fuzz_png_plte14.png"), "t").is_err());
}
