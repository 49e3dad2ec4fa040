//! Round trips, and one test per way a directory can be wrong.

use super::*;
use rph_core::optics::OpticsParams;
use std::fs;

fn sample_mpi(w: usize, h: usize, diopters: &[f64]) -> Mpi {
    let layers = (0..diopters.len())
        .map(|l| {
            let c = |k: usize| Grid::from_fn(w, h, |x, y| ((x * 7 + y * 3 + l * 5 + k * 11) % 17) as f32 / 16.0);
            let alpha = Grid::from_fn(w, h, |x, y| ((x + y + l) % 5) as f32 / 4.0);
            MpiLayer { colour: [c(0), c(1), c(2)], alpha }
        })
        .collect();
    Mpi::new(diopters.to_vec(), layers).unwrap()
}

fn max_diff(a: &Mpi, b: &Mpi) -> f32 {
    let mut d = 0.0f32;
    for (la, lb) in a.layers().iter().zip(b.layers()) {
        for (pa, pb) in la.colour.iter().chain([&la.alpha]).zip(lb.colour.iter().chain([&lb.alpha])) {
            for (x, y) in pa.data().iter().zip(pb.data()) {
                d = d.max((x - y).abs());
            }
        }
    }
    d
}

fn saved(options: SaveOptions) -> (tempfile::TempDir, std::path::PathBuf, Mpi) {
    let t = tempfile::tempdir().unwrap();
    let dir = t.path().join("mpi");
    let mpi = sample_mpi(6, 4, &[0.0, 0.5, 2.0]);
    save_mpi(&dir, &mpi, &options).unwrap();
    (t, dir, mpi)
}

fn load_err(dir: &Path) -> String {
    load_mpi(dir).unwrap_err().to_string()
}

#[test]
fn round_trips_at_16_and_8_bits_and_linear() {
    let (_t, dir, mpi) = saved(SaveOptions::default());
    let mut names: Vec<_> =
        fs::read_dir(&dir).unwrap().map(|e| e.unwrap().file_name().into_string().unwrap()).collect();
    names.sort();
    assert_eq!(names, ["layer_00.png", "layer_01.png", "layer_02.png", "mpi.toml"]);
    let back = load_mpi(&dir).unwrap();
    assert_eq!(back.diopters(), mpi.diopters());
    assert!(max_diff(&back, &mpi) < 2e-4, "{}", max_diff(&back, &mpi));
    let (_t, dir, mpi) = saved(SaveOptions { depth: Depth::Eight, ..Default::default() });
    // 8-bit sRGB: worst step near 1.0 is 1 - srgb_to_linear(254/255) ~ 0.0087, half of it by rounding.
    assert!(max_diff(&load_mpi(&dir).unwrap(), &mpi) < 0.0045);
    let (_t, dir, mpi) = saved(SaveOptions { encoding: ColourEncoding::Linear, ..Default::default() });
    assert!(max_diff(&load_mpi(&dir).unwrap(), &mpi) <= 0.5 / 65535.0 + 1e-7);
    let text = fs::read_to_string(dir.join(MANIFEST)).unwrap();
    assert!(text.contains("colour_encoding = \"linear\"") && text.contains("bit_depth = 16"), "{text}");
}

#[test]
fn srgb_files_are_decoded_to_linear() {
    let t = tempfile::tempdir().unwrap();
    let dir = t.path().join("m");
    let half = Grid::new(1, 1, 0.5f32);
    let layer = MpiLayer { colour: [half.clone(), half.clone(), half.clone()], alpha: Grid::new(1, 1, 1.0) };
    save_mpi(&dir, &Mpi::new(vec![0.0], vec![layer]).unwrap(), &SaveOptions::default()).unwrap();
    let img = image::read_png(&dir.join("layer_00.png")).unwrap();
    // Linear 0.5 is stored as sRGB 0.7354 (IEC 61966-2-1).
    assert!((img.rgba[(0, 0)][0] - 0.735_357).abs() < 2e-5);
}

#[test]
fn save_refuses_a_full_directory_unless_replacing() {
    let (_t, dir, mpi) = saved(SaveOptions::default());
    let e = save_mpi(&dir, &mpi, &SaveOptions::default()).unwrap_err().to_string();
    assert!(e.contains("not empty"), "{e}");
    let two = sample_mpi(3, 2, &[1.0, 2.0]);
    save_mpi(&dir, &two, &SaveOptions { existing: Existing::Replace, ..Default::default() }).unwrap();
    assert_eq!(load_mpi(&dir).unwrap().layer_count(), 2);
}

#[test]
fn manifest_keys_are_checked() {
    let ok = "version = 1\nwidth = 4\nheight = 2\nbit_depth = 8\ndiopters = [0.0, 1.5]\n";
    let m = parse_manifest(ok, "m.toml").unwrap();
    assert_eq!(m.colour_encoding, ColourEncoding::Srgb);
    assert_eq!(parse_manifest(&m.to_toml(), "rt").unwrap(), m);
    for (text, needle) in [
        (format!("{ok}colour = \"srgb\"\n"), "colour"),
        (ok.replace("version = 1", "version = 2"), "version = 2"),
        (ok.replace("width = 4", ""), "width"),
        (ok.replace("width = 4", "width = 0"), "width = 0"),
        (ok.replace("height = 2", "height = 40000"), "height = 40000"),
        (ok.replace("height = 2", "height = -2"), "height"),
        (ok.replace("bit_depth = 8", "bit_depth = 12"), "bit_depth = 12"),
        (ok.replace("[0.0, 1.5]", "[]"), "0 entries"),
        (ok.replace("[0.0, 1.5]", "[0.0, 0.0]"), "diopters[1] = 0"),
        (ok.replace("[0.0, 1.5]", "[1.0, 0.5]"), "diopters[1] = 0.5"),
        (ok.replace("[0.0, 1.5]", "[0.0, nan]"), "diopters[1] = NaN"),
        (ok.replace("[0.0, 1.5]", "[-1.0, inf]"), "diopters[0] = -1"),
        (format!("{ok}colour_encoding = \"gamma\"\n"), "gamma"),
        ("version = \"one\"".to_string(), "version"),
    ] {
        let e = parse_manifest(&text, "m.toml").unwrap_err().to_string();
        assert!(e.starts_with("m.toml: ") && e.contains(needle), "{needle}: {e}");
    }
}

#[test]
fn missing_manifest_or_directory() {
    let t = tempfile::tempdir().unwrap();
    assert!(load_err(t.path()).contains("mpi.toml: missing"));
    assert!(load_err(&t.path().join("nope")).contains("no such directory"));
    fs::write(t.path().join(MANIFEST), [0xff, 0xfe]).unwrap();
    assert!(load_err(t.path()).contains("UTF-8"));
}

#[test]
fn layer_files_must_match_the_diopters() {
    let (_t, dir, _) = saved(SaveOptions::default());
    fs::copy(dir.join("layer_00.png"), dir.join("layer_03.png")).unwrap();
    let e = load_err(&dir);
    assert!(e.contains("layer_03.png") && e.contains("unexpected"), "{e}");
    fs::remove_file(dir.join("layer_03.png")).unwrap();
    fs::write(dir.join("layer_1.png"), b"").unwrap();
    assert!(load_err(&dir).contains("layer_1.png"));
    fs::remove_file(dir.join("layer_1.png")).unwrap();
    fs::write(dir.join("notes.txt"), b"ignored").unwrap();
    assert!(load_mpi(&dir).is_ok());
    fs::remove_file(dir.join("layer_01.png")).unwrap();
    let e = load_err(&dir);
    assert!(e.contains("layer_01.png") && e.contains("missing"), "{e}");
}

#[test]
fn each_png_is_checked_and_named() {
    let (_t, dir, mpi) = saved(SaveOptions::default());
    let layer = |p: &str| dir.join(p);
    // Wrong size.
    let small = sample_mpi(5, 4, &[0.0]);
    fs::write(layer("layer_01.png"), encode_layer(small.layer(0), &SaveOptions::default()).unwrap()).unwrap();
    let e = load_err(&dir);
    assert!(e.contains("layer_01.png") && e.contains("5 x 4"), "{e}");
    // Wrong bit depth.
    let eight = SaveOptions { depth: Depth::Eight, ..Default::default() };
    fs::write(layer("layer_01.png"), encode_layer(mpi.layer(1), &eight).unwrap()).unwrap();
    let e = load_err(&dir);
    assert!(e.contains("layer_01.png") && e.contains("8-bit"), "{e}");
    // No alpha.
    let rgb = image::encode_png(6, 4, 3, Depth::Sixteen, &[0.5; 72]).unwrap();
    fs::write(layer("layer_02.png"), rgb).unwrap();
    fs::write(layer("layer_01.png"), encode_layer(mpi.layer(1), &SaveOptions::default()).unwrap()).unwrap();
    let e = load_err(&dir);
    assert!(e.contains("layer_02.png") && e.contains("without an alpha channel"), "{e}");
    // Grey + alpha is accepted.
    let ga = image::encode_png(6, 4, 2, Depth::Sixteen, &[0.5; 48]).unwrap();
    fs::write(layer("layer_02.png"), ga).unwrap();
    let back = load_mpi(&dir).unwrap();
    assert_eq!(back.layer(2).colour[1][(3, 3)], srgb_to_linear(32768.0 / 65535.0));
    // Garbage.
    fs::write(layer("layer_00.png"), b"not a png").unwrap();
    let e = load_err(&dir);
    assert!(e.contains("layer_00.png") && e.contains("not a valid PNG"), "{e}");
}

#[test]
fn checks_against_the_optics() {
    let p = OpticsParams { width: 6, height: 4, layers: Some(3), diopter_max: 6.0, ..OpticsParams::default() };
    let optics = p.validate().unwrap();
    assert_eq!(check_against_optics(&sample_mpi(6, 4, &[0.0, 3.0, 6.0]), &optics), Ok(()));
    assert_eq!(check_against_optics(&sample_mpi(6, 4, &[0.0, 3.0 + 5e-10, 6.0]), &optics), Ok(()));
    assert_eq!(
        check_against_optics(&sample_mpi(6, 4, &[0.0, 6.0]), &optics),
        Err(OpticsMismatch::LayerCount { mpi: 2, optics: 3 })
    );
    assert_eq!(
        check_against_optics(&sample_mpi(6, 4, &[0.0, 3.1, 6.0]), &optics),
        Err(OpticsMismatch::Diopter { index: 1, mpi: 3.1, optics: 3.0 })
    );
    let e = check_against_optics(&sample_mpi(5, 4, &[0.0, 3.0, 6.0]), &optics).unwrap_err();
    assert_eq!(e.to_string(), "the MPI is 5x4, the SLM 6x4 (width x height)");
}
