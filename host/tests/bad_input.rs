//! The bad-input suite: the built `rph` binary on malformed files of every reader (MPI manifests and
//! PNGs, optics TOML, `.npy`, hologram directories, LAE files, training checkpoints), every numeric flag
//! at 0, negative, NaN and huge, and output paths that must be refused.
//!
//! Every case asserts what the README promises: a non-zero exit, no panic, exactly one error line that
//! names the file or flag at fault, no partial output (nothing at the output path, no hidden temporary
//! beside it) and any pre-existing output byte for byte unchanged.

mod common;

use common::rph;

use std::collections::BTreeMap;
use std::fs;
use std::path::{Path, PathBuf};

/// A small display so that the valid inputs are made in a second: 48 x 32 px, 5 layers over 0-6 D.
const SMALL: &str = "[slm]\nwidth = 48\nheight = 32\n[volume]\nlayers = 5\n";

/// What a case runs and what its error must name.
struct Case {
    /// A short name for failure messages.
    name: String,
    /// The arguments (relative paths are inside the case's own directory).
    args: Vec<String>,
    /// A text the error line must contain: the file or flag at fault.
    names: String,
    /// The output path that must not appear (or, if it existed before, must be unchanged).
    output: Option<String>,
}

fn case(name: &str, args: &[&str], names: &str, output: Option<&str>) -> Case {
    Case {
        name: name.to_string(),
        args: args.iter().map(|s| s.to_string()).collect(),
        names: names.to_string(),
        output: output.map(str::to_string),
    }
}

fn must(args: &[&str], dir: &Path) {
    let args: Vec<String> = args.iter().map(|s| s.to_string()).collect();
    let out = rph(&args, dir);
    assert!(out.status.success(), "setup {args:?} failed: {}", String::from_utf8_lossy(&out.stderr));
}

/// Every file under `p` with its bytes (a directory tree's full state).
fn snapshot(p: &Path) -> BTreeMap<PathBuf, Vec<u8>> {
    let mut m = BTreeMap::new();
    if p.is_file() {
        m.insert(p.to_path_buf(), fs::read(p).unwrap());
    } else if p.is_dir() {
        for e in fs::read_dir(p).unwrap() {
            m.extend(snapshot(&e.unwrap().path()));
        }
    }
    m
}

/// Hidden temporaries (`.NAME.partial-*`, `.NAME.tmp-*`, `.NAME.old-*`) beside `target`.
fn leftovers(target: &Path) -> Vec<String> {
    let name = target.file_name().unwrap().to_string_lossy().into_owned();
    let parent = target.parent().filter(|p| p.is_dir()).map(Path::to_path_buf).unwrap_or_else(|| ".".into());
    let Ok(entries) = fs::read_dir(&parent) else { return Vec::new() };
    entries
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with(&format!(".{name}.")))
        .collect()
}

/// Copies a directory tree (the fixtures each case mutates).
fn copy_dir(from: &Path, to: &Path) {
    fs::create_dir_all(to).unwrap();
    for e in fs::read_dir(from).unwrap() {
        let e = e.unwrap();
        let dest = to.join(e.file_name());
        if e.path().is_dir() {
            copy_dir(&e.path(), &dest)
        } else {
            fs::copy(e.path(), dest).unwrap();
        }
    }
}

/// Runs one case in its own copy of the fixtures and checks every promise.
fn check(fixtures: &Path, work: &Path, c: &Case, prepare: &dyn Fn(&Path)) -> Result<(), String> {
    let dir = work.join(c.name.replace(|ch: char| !ch.is_ascii_alphanumeric(), "_"));
    copy_dir(fixtures, &dir);
    prepare(&dir);
    let out_path = c.output.as_ref().map(|o| dir.join(o));
    let before = out_path.as_ref().map(|p| (p.exists(), snapshot(p)));
    let top = c.output.as_ref().and_then(|o| Path::new(o).components().next()).map(|t| dir.join(t));
    let top_existed = top.as_ref().map(|t| t.exists());
    let out = rph(&c.args, &dir);
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    let fail = |why: &str| Err(format!("{}: {why}\n  args: {:?}\n  stderr: {stderr}", c.name, c.args));
    match out.status.code() {
        Some(1) | Some(2) => {}
        other => return fail(&format!("exit code {other:?}, expected 1 (error) or 2 (usage)")),
    }
    if stderr.contains("panicked") || stderr.contains("RUST_BACKTRACE") {
        return fail("panicked");
    }
    let error_lines: Vec<&str> =
        stderr.lines().filter(|l| l.starts_with("rph: error:") || l.starts_with("error:")).collect();
    if error_lines.len() != 1 {
        return fail(&format!("{} error lines, expected exactly one", error_lines.len()));
    }
    // clap prints the flag on its error line; rph's own errors are one line too, but a TOML parse error
    // quotes the offending line below it, so the whole message is searched for the name.
    if !stderr.contains(&c.names) {
        return fail(&format!("the error does not name {:?}", c.names));
    }
    if let (Some(p), Some((existed, snap))) = (&out_path, before) {
        if existed {
            if snapshot(p) != snap {
                return fail("the pre-existing output was changed");
            }
        } else if p.exists() {
            return fail("an output appeared");
        }
        let left = leftovers(p);
        if !left.is_empty() {
            return fail(&format!("temporaries left beside the output: {left:?}"));
        }
    }
    // A missing parent the command created for its output must be gone again.
    if let (Some(top), Some(existed)) = (&top, top_existed)
        && !existed
        && top.exists()
    {
        return fail(&format!("{} was created and left behind", top.display()));
    }
    Ok(())
}

/// The valid inputs every case starts from: `small.toml`, `mpi/`, `holo/`, `field.npy`, `lae.rlae`.
fn fixtures(root: &Path) -> PathBuf {
    let f = root.join("fixtures");
    fs::create_dir_all(&f).unwrap();
    fs::write(f.join("small.toml"), SMALL).unwrap();
    must(&["scene", "pillars", "--config", "small.toml", "--out", "mpi"], &f);
    must(&["holo", "mpi", "--config", "small.toml", "--out", "holo", "--frames", "2", "--quiet"], &f);
    fs::write(f.join("field.npy"), npy_bytes("<c16", "(4, 6)", &vec![0u8; 4 * 6 * 16])).unwrap();
    must(
        &["propagate", "--input", "field.npy", "--output", "out.npy", "--distance-mm", "1", "--wavelength-nm", "520"],
        &f,
    );
    fs::remove_file(f.join("out.npy")).unwrap();
    fs::write(f.join("lae.rlae"), lae_bytes(5, 2, 3, 48, 32)).unwrap();
    must(
        &["holo", "mpi", "--config", "small.toml", "--out", "h2", "--lae", "lae.rlae", "--frames", "2", "--quiet"],
        &f,
    );
    fs::remove_dir_all(f.join("h2")).unwrap();
    f
}

/// A version 1 `.npy` file.
fn npy_bytes(descr: &str, shape: &str, data: &[u8]) -> Vec<u8> {
    let mut header = format!("{{'descr': '{descr}', 'fortran_order': False, 'shape': {shape}, }}");
    while (10 + header.len() + 1) % 64 != 0 {
        header.push(' ');
    }
    header.push('\n');
    let mut b = b"\x93NUMPY\x01\x00".to_vec();
    b.extend((header.len() as u16).to_le_bytes());
    b.extend(header.as_bytes());
    b.extend(data);
    b
}

/// An identity LAE file (version 1) written with the core's writer.
fn lae_bytes(layers: u32, frames: u32, colours: u32, width: u32, height: u32) -> Vec<u8> {
    common::lae_bytes((layers, frames, colours, width, height), (16, 16), 1.0, 0.0)
}

/// A PNG of the given colour type and size (8-bit), all samples 128.
fn png_bytes(width: u32, height: u32, colour: png::ColorType, depth: png::BitDepth) -> Vec<u8> {
    let mut out = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut out, width, height);
        enc.set_color(colour);
        enc.set_depth(depth);
        let mut w = enc.write_header().unwrap();
        let bytes_per = colour.samples() * if depth == png::BitDepth::Sixteen { 2 } else { 1 };
        w.write_image_data(&vec![128u8; width as usize * height as usize * bytes_per]).unwrap();
    }
    out
}

/// Rewrites the IHDR width and height of a PNG (and its CRC) so that it declares `w x h`.
fn png_declaring(mut png: Vec<u8>, w: u32, h: u32) -> Vec<u8> {
    png[16..20].copy_from_slice(&w.to_be_bytes());
    png[20..24].copy_from_slice(&h.to_be_bytes());
    let crc = rph_core::lae::crc32(&png[12..29]);
    png[29..33].copy_from_slice(&crc.to_be_bytes());
    png
}

fn edit_json(path: &Path, edit: impl FnOnce(&mut serde_json::Value)) {
    let mut v: serde_json::Value = serde_json::from_str(&fs::read_to_string(path).unwrap()).unwrap();
    edit(&mut v);
    fs::write(path, serde_json::to_string(&v).unwrap()).unwrap();
}

fn replace_in(path: &Path, from: &str, to: &str) {
    let text = fs::read_to_string(path).unwrap();
    assert!(text.contains(from), "{} has no {from:?}", path.display());
    fs::write(path, text.replacen(from, to, 1)).unwrap();
}

fn link_dev_zero(path: &Path) {
    let _ = fs::remove_file(path);
    std::os::unix::fs::symlink("/dev/zero", path).unwrap();
}

type Prepare = Box<dyn Fn(&Path)>;

fn none() -> Prepare {
    Box::new(|_| {})
}

/// `rph holo mpi --out h` with the small optics, on a prepared copy.
fn holo(extra: &[&str]) -> Vec<String> {
    let mut v: Vec<String> =
        ["holo", "mpi", "--config", "small.toml", "--out", "h", "--quiet"].iter().map(|s| s.to_string()).collect();
    v.extend(extra.iter().map(|s| s.to_string()));
    v
}

fn cases() -> Vec<(Case, Prepare)> {
    let mut v: Vec<(Case, Prepare)> = Vec::new();
    let mut add = |c: Case, p: Prepare| v.push((c, p));
    let holo_case =
        |name: &str, extra: &[&str], names: &str| Case { args: holo(extra), ..case(name, &[], names, Some("h")) };

    // --- MPI manifest (read by holo) ---
    let manifest = |name: &str, from: &'static str, to: &'static str| -> (Case, Prepare) {
        (holo_case(name, &[], "mpi.toml"), Box::new(move |d: &Path| replace_in(&d.join("mpi/mpi.toml"), from, to)))
    };
    for (n, from, to) in [
        ("manifest version 2", "version = 1", "version = 2"),
        ("manifest width 0", "width = 48", "width = 0"),
        ("manifest width huge", "width = 48", "width = 99999999"),
        ("manifest bit depth 12", "bit_depth = 16", "bit_depth = 12"),
        ("manifest unknown key", "version = 1", "version = 1\nlayerz = 3"),
        ("manifest syntax error", "version = 1", "version = = 1"),
        ("manifest diopters decreasing", "[0.0, 1.5", "[1.5, 0.0"),
        ("manifest diopter negative", "[0.0,", "[-1.0,"),
        ("manifest diopter nan", "[0.0,", "[nan,"),
        ("manifest diopters empty", "diopters = [0.0, 1.5, 3.0, 4.5, 6.0]", "diopters = []"),
        ("manifest encoding unknown", "colour_encoding = \"srgb\"", "colour_encoding = \"cmyk\""),
    ] {
        let (c, p) = manifest(n, from, to);
        add(c, p);
    }
    add(holo_case("manifest missing", &[], "mpi.toml"), Box::new(|d| fs::remove_file(d.join("mpi/mpi.toml")).unwrap()));
    add(holo_case("manifest is /dev/zero", &[], "mpi.toml"), Box::new(|d| link_dev_zero(&d.join("mpi/mpi.toml"))));
    add(
        holo_case("manifest not utf-8", &[], "mpi.toml"),
        Box::new(|d| fs::write(d.join("mpi/mpi.toml"), [0xff, 0xfe, 0x00]).unwrap()),
    );
    add(
        holo_case("manifest for other layers", &[], "pass the same configuration"),
        Box::new(|d| {
            let m = d.join("mpi/mpi.toml");
            replace_in(&m, "[0.0, 1.5, 3.0, 4.5, 6.0]", "[0.0, 3.0, 6.0]");
            replace_in(&m, "made_for = \"--config small.toml\"", "made_for = \"--config three.toml\"");
        }),
    );
    add(case("MPI dir missing", &["holo", "nompi", "--out", "h"], "nompi", Some("h")), none());
    add(case("MPI dir is a file", &["holo", "small.toml", "--out", "h"], "small.toml", Some("h")), none());
    // --- MPI layer PNGs ---
    let layer = |name: &str, names: &'static str, make: Box<dyn Fn(Vec<u8>) -> Vec<u8>>| -> (Case, Prepare) {
        (
            holo_case(name, &[], names),
            Box::new(move |d: &Path| {
                let p = d.join("mpi/layer_02.png");
                let bytes = make(fs::read(&p).unwrap());
                fs::write(p, bytes).unwrap();
            }),
        )
    };
    for (n, names, make) in [
        (
            "layer truncated",
            "layer_02.png",
            Box::new(|b: Vec<u8>| b[..b.len() / 2].to_vec()) as Box<dyn Fn(Vec<u8>) -> Vec<u8>>,
        ),
        ("layer empty", "layer_02.png", Box::new(|_| Vec::new())),
        ("layer not a png", "layer_02.png", Box::new(|_| b"GIF89a not a png at all".to_vec())),
        (
            "layer bad crc",
            "layer_02.png",
            Box::new(|mut b: Vec<u8>| {
                let n = b.len();
                b[n - 20] ^= 0xff;
                b
            }),
        ),
        ("layer declares 16384 x 16384", "layer_02.png", Box::new(|b| png_declaring(b, 16384, 16384))),
        (
            "layer without alpha",
            "layer_02.png",
            Box::new(|_| png_bytes(48, 32, png::ColorType::Rgb, png::BitDepth::Sixteen)),
        ),
        (
            "layer wrong size",
            "layer_02.png",
            Box::new(|_| png_bytes(40, 32, png::ColorType::Rgba, png::BitDepth::Sixteen)),
        ),
        (
            "layer wrong bit depth",
            "layer_02.png",
            Box::new(|_| png_bytes(48, 32, png::ColorType::Rgba, png::BitDepth::Eight)),
        ),
    ] {
        let (c, p) = layer(n, names, make);
        add(c, p);
    }
    add(
        holo_case("layer missing", &[], "layer_03.png"),
        Box::new(|d| fs::remove_file(d.join("mpi/layer_03.png")).unwrap()),
    );
    add(
        holo_case("stray layer", &[], "layer_07.png"),
        Box::new(|d| {
            fs::copy(d.join("mpi/layer_00.png"), d.join("mpi/layer_07.png")).unwrap();
        }),
    );
    add(holo_case("layer is /dev/zero", &[], "layer_01.png"), Box::new(|d| link_dev_zero(&d.join("mpi/layer_01.png"))));

    // --- optics TOML (read by config --show) ---
    let config = |name: &str, text: &'static str, names: &str| -> (Case, Prepare) {
        (
            case(name, &["config", "--config", "c.toml", "--show"], names, None),
            Box::new(move |d: &Path| fs::write(d.join("c.toml"), text).unwrap()),
        )
    };
    for (n, text, names) in [
        ("config syntax", "[slm\nwidth = 3\n", "c.toml"),
        ("config unknown key", "[slm]\npitch_mm = 0.01\n", "pitch_mm"),
        ("config pitch 0", "[slm]\npitch_um = 0.0\n", "slm.pitch_um"),
        ("config pitch negative", "[slm]\npitch_um = -3.0\n", "slm.pitch_um"),
        ("config pitch huge", "[slm]\npitch_um = 1e300\n", "slm.pitch_um"),
        ("config pitch nan", "[slm]\npitch_um = nan\n", "slm.pitch_um"),
        ("config width 0", "[slm]\nwidth = 0\n", "slm.width"),
        ("config width huge", "[slm]\nwidth = 1000000\n", "slm.width"),
        ("config width negative", "[slm]\nwidth = -4\n", "width"),
        ("config four wavelengths", "[light]\nwavelengths_nm = [660.0, 520.0, 450.0, 400.0]\n", "wavelengths_nm"),
        ("config two wavelengths", "[light]\nwavelengths_nm = [660.0, 520.0]\n", "wavelengths_nm"),
        ("config wavelength 0", "[light]\nwavelengths_nm = [0.0, 520.0, 450.0]\n", "wavelengths_nm[0]"),
        ("config wavelength past 2 pitch", "[light]\nwavelengths_nm = [660.0, 52000.0, 450.0]\n", "wavelengths_nm[1]"),
        ("config far layer huge", "[volume]\nfar_layer_mm = 1e300\n", "volume.far_layer_mm"),
        ("config far layer negative", "[volume]\nfar_layer_mm = -1.0\n", "volume.far_layer_mm"),
        ("config near before far", "[volume]\nnear_layer_mm = 90.0\n", "volume.near_layer_mm"),
        ("config near layer infinite", "[volume]\nnear_layer_mm = inf\n", "volume.near_layer_mm"),
        ("config layers 0", "[volume]\nlayers = 0\n", "volume.layers"),
        ("config layers huge", "[volume]\nlayers = 5000\n", "volume.layers"),
        ("config diopter min negative", "[volume]\ndiopter_min = -1.0\n", "volume.diopter_min"),
        ("config eyepiece unknown", "[volume]\neyepiece = \"fisheye\"\n", "fisheye"),
        ("config step 0", "[volume]\nmax_diopter_step = 0.0\n", "volume.max_diopter_step"),
    ] {
        let (c, p) = config(n, text, names);
        add(c, p);
    }
    add(
        case("config is /dev/zero", &["config", "--config", "z.toml", "--show"], "z.toml", None),
        Box::new(|d| link_dev_zero(&d.join("z.toml"))),
    );
    add(case("config missing", &["config", "--config", "nope.toml", "--show"], "nope.toml", None), none());
    add(
        case("config not utf-8", &["config", "--config", "c.toml", "--show"], "c.toml", None),
        Box::new(|d| fs::write(d.join("c.toml"), [b'[', 0xff, b']']).unwrap()),
    );

    // --- .npy (read by propagate) ---
    let prop = |name: &str, input: &str, extra: &[&str], names: &str| -> Case {
        let mut args: Vec<&str> =
            vec!["propagate", "--input", input, "--output", "o.npy", "--distance-mm", "1", "--wavelength-nm", "520"];
        args.extend(extra);
        case(name, &args, names, Some("o.npy"))
    };
    let npy = |name: &str, bytes: Vec<u8>| -> (Case, Prepare) {
        (prop(name, "in.npy", &[], "in.npy"), Box::new(move |d: &Path| fs::write(d.join("in.npy"), &bytes).unwrap()))
    };
    let nan = f64::NAN.to_le_bytes();
    let mut one_nan = vec![0u8; 4 * 6 * 16];
    one_nan[16 * 7..16 * 7 + 8].copy_from_slice(&nan);
    let mut one_inf = vec![0u8; 4 * 6 * 8];
    one_inf[8 * 3..8 * 4].copy_from_slice(&f64::INFINITY.to_le_bytes());
    for (n, bytes) in [
        ("npy bad magic", b"\x93NUMPX\x01\x00\x10\x00{}".to_vec()),
        ("npy empty", Vec::new()),
        ("npy truncated header", npy_bytes("<c16", "(4, 6)", &[])[..20].to_vec()),
        ("npy truncated data", npy_bytes("<c16", "(4, 6)", &[0u8; 100])),
        ("npy trailing data", npy_bytes("<c16", "(4, 6)", &[0u8; 4 * 6 * 16 + 3])),
        ("npy huge shape", npy_bytes("<c16", "(1000000, 1000000)", &[0u8; 64])),
        ("npy shape overflow", npy_bytes("<c16", "(18446744073709551615, 3)", &[])),
        ("npy three dimensions", npy_bytes("<f8", "(2, 2, 2)", &[0u8; 64])),
        ("npy int32", npy_bytes("<i4", "(2, 2)", &[0u8; 16])),
        ("npy big endian", npy_bytes(">f8", "(2, 2)", &[0u8; 32])),
        ("npy version 9", {
            let mut b = npy_bytes("<f8", "(2, 2)", &[0u8; 32]);
            b[6] = 9;
            b
        }),
        ("npy a NaN sample", npy_bytes("<c16", "(4, 6)", &one_nan)),
        ("npy an infinite sample", npy_bytes("<f8", "(4, 6)", &one_inf)),
        ("npy header garbage", npy_bytes("<f8", "(2, 2), 'extra': {", &[0u8; 32])),
    ] {
        let (c, p) = npy(n, bytes);
        add(c, p);
    }
    add(prop("npy is /dev/zero", "z.npy", &[], "z.npy"), Box::new(|d| link_dev_zero(&d.join("z.npy"))));
    add(prop("npy missing", "nope.npy", &[], "nope.npy"), none());

    // --- propagate's numeric flags ---
    for (n, flag, value) in [
        ("distance nan", "--distance-mm", "NaN"),
        ("distance infinite", "--distance-mm", "inf"),
        ("distance huge", "--distance-mm", "1e300"),
        ("wavelength 0", "--wavelength-nm", "0"),
        ("wavelength negative", "--wavelength-nm", "-520"),
        ("wavelength nan", "--wavelength-nm", "nan"),
        ("wavelength past 2 pitch", "--wavelength-nm", "30000"),
        ("pitch 0", "--pitch-um", "0"),
        ("pitch negative", "--pitch-um", "-1"),
        ("pitch huge", "--pitch-um", "1e300"),
        ("taper 2", "--taper", "2"),
        ("taper negative", "--taper", "-0.1"),
        ("taper nan", "--taper", "NaN"),
        ("padding words", "--padding", "lots"),
        ("padding negative multiple", "--padding", "spread:-1"),
    ] {
        let mut args: Vec<&str> = vec!["propagate", "--input", "field.npy", "--output", "o.npy"];
        let defaults = [("--distance-mm", "1"), ("--wavelength-nm", "520")];
        for (f, v) in defaults {
            if f != flag {
                args.extend([f, v]);
            }
        }
        args.extend([flag, value]);
        add(case(&format!("propagate {n}"), &args, flag, Some("o.npy")), none());
    }

    // --- hologram directory (read by sim and show) ---
    let sim = |name: &str, names: &str| case(name, &["sim", "holo", "--out", "s", "--quiet"], names, Some("s"));
    let holo_json = |name: &str, edit: fn(&mut serde_json::Value)| -> (Case, Prepare) {
        (sim(name, "holo.json"), Box::new(move |d: &Path| edit_json(&d.join("holo/holo.json"), edit)))
    };
    for (n, edit) in [
        ("holo frames 0", (|v: &mut serde_json::Value| v["frames"] = 0.into()) as fn(&mut serde_json::Value)),
        ("holo frames huge", |v| v["frames"] = 5000.into()),
        ("holo colours empty", |v| v["colours"] = serde_json::json!([])),
        ("holo colour unknown", |v| v["colours"] = serde_json::json!(["purple"])),
        ("holo unknown key", |v| v["extra"] = 1.into()),
        ("holo format wrong", |v| v["format"] = "rph-mpi".into()),
        ("holo pattern missing", |v| {
            v["patterns"].as_array_mut().unwrap().pop();
        }),
        ("holo wavelength mismatch", |v| v["patterns"][0]["wavelength_nm"] = 500.0.into()),
        ("holo path in file name", |v| v["patterns"][0]["npy"] = "../mpi/mpi.toml".into()),
        ("holo optics invalid", |v| v["optics"]["slm"]["pitch_um"] = (-1.0).into()),
    ] {
        let (c, p) = holo_json(n, edit);
        add(c, p);
    }
    add(
        sim("holo.json not json", "holo.json"),
        Box::new(|d| fs::write(d.join("holo/holo.json"), "{ not json").unwrap()),
    );
    add(sim("holo.json is /dev/zero", "holo.json"), Box::new(|d| link_dev_zero(&d.join("holo/holo.json"))));
    add(
        sim("holo dir missing pattern file", "phase_green_001.npy"),
        Box::new(|d| fs::remove_file(d.join("holo/phase_green_001.npy")).unwrap()),
    );
    let pattern = |name: &str, bytes: Vec<u8>| -> (Case, Prepare) {
        (
            sim(name, "phase_red_000.npy"),
            Box::new(move |d: &Path| fs::write(d.join("holo/phase_red_000.npy"), &bytes).unwrap()),
        )
    };
    let mut huge_phase = vec![0u8; 48 * 32 * 4];
    huge_phase[40..44].copy_from_slice(&1e30f32.to_le_bytes());
    let mut nan_phase = vec![0u8; 48 * 32 * 4];
    nan_phase[4..8].copy_from_slice(&f32::NAN.to_le_bytes());
    for (n, bytes) in [
        ("pattern phase 1e30", npy_bytes("<f4", "(32, 48)", &huge_phase)),
        ("pattern phase NaN", npy_bytes("<f4", "(32, 48)", &nan_phase)),
        ("pattern wrong shape", npy_bytes("<f4", "(32, 40)", &vec![0u8; 32 * 40 * 4])),
        ("pattern bytes not radians", npy_bytes("|u1", "(32, 48)", &vec![0u8; 32 * 48])),
        ("pattern truncated", npy_bytes("<f4", "(32, 48)", &[0u8; 100])),
    ] {
        let (c, p) = pattern(n, bytes);
        add(c, p);
    }
    add(
        case("show holo 1e30", &["show", "holo"], "phase_red_000.npy", None),
        Box::new(move |d: &Path| {
            let mut b = vec![0u8; 48 * 32 * 4];
            b[0..4].copy_from_slice(&1e30f32.to_le_bytes());
            fs::write(d.join("holo/phase_red_000.npy"), npy_bytes("<f4", "(32, 48)", &b)).unwrap()
        }),
    );

    // --- LAE files (holo --lae) ---
    let lae = |name: &str, make: Box<dyn Fn(Vec<u8>) -> Vec<u8>>, names: &str| -> (Case, Prepare) {
        (
            holo_case(name, &["--lae", "bad.rlae", "--frames", "2"], names),
            Box::new(move |d: &Path| {
                let b = make(fs::read(d.join("lae.rlae")).unwrap());
                fs::write(d.join("bad.rlae"), b).unwrap()
            }),
        )
    };
    for (n, make, names) in [
        ("lae empty", Box::new(|_: Vec<u8>| Vec::new()) as Box<dyn Fn(Vec<u8>) -> Vec<u8>>, "bad.rlae"),
        (
            "lae bad magic",
            Box::new(|mut b: Vec<u8>| {
                b[0] = b'X';
                b
            }),
            "bad.rlae",
        ),
        ("lae truncated", Box::new(|b: Vec<u8>| b[..b.len() - 10].to_vec()), "bad.rlae"),
        (
            "lae trailing bytes",
            Box::new(|mut b: Vec<u8>| {
                b.extend([0u8; 7]);
                b
            }),
            "bad.rlae",
        ),
        (
            "lae bad checksum",
            Box::new(|mut b: Vec<u8>| {
                let n = b.len();
                b[n - 8] ^= 1;
                b
            }),
            "bad.rlae",
        ),
        (
            "lae huge header",
            Box::new(|mut b: Vec<u8>| {
                b[8..12].copy_from_slice(&1_000_000u32.to_le_bytes());
                b
            }),
            "bad.rlae",
        ),
        ("lae other layers", Box::new(|_| lae_bytes(3, 2, 3, 48, 32)), "bad.rlae"),
        ("lae other size", Box::new(|_| lae_bytes(5, 2, 3, 32, 32)), "bad.rlae"),
    ] {
        let (c, p) = lae(n, make, names);
        add(c, p);
    }
    add(holo_case("lae is /dev/zero", &["--lae", "z.rlae"], "z.rlae"), Box::new(|d| link_dev_zero(&d.join("z.rlae"))));

    // --- training checkpoints (train --resume) ---
    let train = |name: &str, extra: &[&str], names: &str| -> Case {
        let mut args = vec![
            "train",
            "--out",
            "t",
            "--resolution",
            "32x16",
            "--layers",
            "3",
            "--frames",
            "1",
            "--steps",
            "2",
            "--quiet",
        ];
        args.extend(extra);
        case(name, &args, names, None)
    };
    add(
        train("checkpoint garbage", &["--resume"], "checkpoint.bin"),
        Box::new(|d| {
            fs::create_dir_all(d.join("t")).unwrap();
            fs::write(d.join("t/checkpoint.bin"), b"RPHCKPT1garbage").unwrap()
        }),
    );
    add(
        train("checkpoint truncated", &["--resume"], "checkpoint.bin"),
        Box::new(|d| {
            fs::create_dir_all(d.join("t")).unwrap();
            let mut b = b"RPHCKPT1".to_vec();
            let json = br#"{"steps":1}"#;
            b.extend((json.len() as u64).to_le_bytes());
            b.extend(json);
            fs::write(d.join("t/checkpoint.bin"), b).unwrap()
        }),
    );
    add(
        train("checkpoint is /dev/zero", &["--resume"], "checkpoint.bin"),
        Box::new(|d| {
            fs::create_dir_all(d.join("t")).unwrap();
            link_dev_zero(&d.join("t/checkpoint.bin"))
        }),
    );
    add(train("resume without checkpoint", &["--resume"], "checkpoint.bin"), none());

    // --- numeric flags of every command ---
    for (n, extra, names) in [
        ("holo frames 0", &["--frames", "0"][..], "--frames"),
        ("holo frames negative", &["--frames", "-1"], "--frames"),
        ("holo frames huge", &["--frames", "1000000"], "--frames"),
        ("holo frames nan", &["--frames", "NaN"], "--frames"),
        ("holo seed negative", &["--seed", "-1"], "--seed"),
        ("holo kernel size even", &["--kernel-size", "4"], "--kernel-size"),
        ("holo kernel size huge", &["--kernel-size", "99"], "--kernel-size"),
        ("holo band 0", &["--band", "0"], "--band"),
        ("holo merge gaps 0", &["--merge-gaps", "0"], "--merge-gaps"),
        ("holo merge gaps huge", &["--merge-gaps", "1000"], "--merge-gaps"),
        ("holo levels 0 bits", &["--levels", "uniform:0"], "--levels"),
        ("holo levels unknown", &["--levels", "many"], "--levels"),
        ("holo colours unknown", &["--colours", "rgx"], "--colours"),
        ("holo colours twice", &["--colours", "rr"], "--colours"),
    ] {
        add(holo_case(n, extra, names), none());
    }
    let scene = |name: &str, extra: &[&str], names: &str| -> Case {
        let mut args = vec!["scene", "pillars", "--config", "small.toml", "--out", "m"];
        args.extend(extra);
        case(name, &args, names, Some("m"))
    };
    for (n, extra, names) in [
        ("scene width 0", &["--width", "0"][..], "--width"),
        ("scene width negative", &["--width", "-5"], "--width"),
        ("scene width huge", &["--width", "99999"], "--width"),
        ("scene width nan", &["--width", "nan"], "--width"),
        ("scene too big for memory", &["--width", "32768", "--height", "32768"], "--width"),
        ("scene seed negative", &["--seed", "-3"], "--seed"),
    ] {
        add(scene(n, extra, names), none());
    }
    add(case("scene kind unknown", &["scene", "nokind", "--out", "m"], "nokind", Some("m")), none());
    let simf = |name: &str, extra: &[&str], names: &str| -> Case {
        let mut args = vec!["sim", "holo", "--out", "s", "--quiet"];
        args.extend(extra);
        case(name, &args, names, Some("s"))
    };
    for (n, extra, names) in [
        ("sim pupil radius negative", &["--pupil-radius-mm", "-1"][..], "--pupil-radius-mm"),
        ("sim pupil radius 0", &["--pupil-radius-mm", "0"], "--pupil-radius-mm"),
        ("sim pupil radius nan", &["--pupil-radius-mm", "NaN"], "--pupil-radius-mm"),
        ("sim pupil radius infinite", &["--pupil-radius-mm", "inf"], "--pupil-radius-mm"),
        ("sim pupil offset negative", &["--pupil-offset-mm", "-2"], "--pupil-offset-mm"),
        ("sim plane out of range", &["--planes", "99"], "layer 99"),
        ("sim view layer out of range", &["--view-layer", "99"], "layer 99"),
        ("sim mpi of other optics", &["--mpi", "other"], "--mpi other"),
    ] {
        let p: Prepare = if n == "sim mpi of other optics" {
            Box::new(|d: &Path| must(&["scene", "planes", "--out", "other", "--width", "48", "--height", "32"], d))
        } else {
            none()
        };
        add(simf(n, extra, names), p);
    }
    for (n, extra, names) in [
        ("train frames 0", &["--frames", "0"][..], "--frames"),
        ("train frames huge", &["--frames", "1000000"], "--frames"),
        ("train layers 0", &["--layers", "0"], "--layers"),
        ("train resolution 0", &["--resolution", "0x0"], "--resolution"),
        ("train resolution huge", &["--resolution", "99999x9"], "--resolution"),
        ("train resolution words", &["--resolution", "big"], "--resolution"),
        ("train too big for memory", &["--resolution", "32768x32768", "--layers", "1000"], "--resolution"),
        ("train lr 0", &["--lr", "0"], "--lr"),
        ("train lr negative", &["--lr", "-1"], "--lr"),
        ("train lr nan", &["--lr", "NaN"], "--lr"),
        ("train lr infinite", &["--lr", "inf"], "--lr"),
        ("train steps negative", &["--steps", "-1"], "--steps"),
        ("train average 1.5", &["--average", "1.5"], "--average"),
        ("train density 0", &["--train-density", "0"], "--train-density"),
        ("train density nan", &["--train-density", "NaN"], "--train-density"),
        ("train colours unknown", &["--colours", "q"], "--colours"),
        ("train mode unknown", &["--mode", "4d"], "--mode"),
    ] {
        let mut c = train(n, extra, names);
        c.output = Some("t".into());
        add(c, none());
    }
    let show = |name: &str, extra: &[&str], names: &str| -> Case {
        let mut args = vec!["show", "holo", "--device", "emulated"];
        args.extend(extra);
        case(name, &args, names, None)
    };
    for (n, extra, names) in [
        ("show exposure 0", &["--exposure-us", "0"][..], "--exposure-us"),
        ("show exposure negative", &["--exposure-us", "-1"], "--exposure-us"),
        ("show exposure past 24 bits", &["--exposure-us", "16777216"], "--exposure-us"),
        ("show dark negative", &["--dark-us", "-5"], "--dark-us"),
        ("show device unknown", &["--device", "projector"], "--device"),
    ] {
        add(show(n, extra, names), none());
    }
    for (n, extra, names) in [
        ("demo frames 0", &["--frames", "0"][..], "--frames"),
        ("demo frames negative", &["--frames", "-2"], "--frames"),
        ("demo levels unknown", &["--levels", "lots"], "--levels"),
        ("demo scene unknown", &["--scene", "nosuchscene"], "--scene"),
    ] {
        let mut args = vec!["demo", "--quick", "--out", "d", "--quiet"];
        args.extend(extra);
        add(case(n, &args, names, Some("d")), none());
    }
    // --- 3D content (rph render) ---
    let render = |name: &str, input: &str| {
        case(name, &["render", input, "--config", "small.toml", "--out", "r", "--quiet"], input, Some("r"))
    };
    add(
        render("render ply declaring 10^9 splats", "huge.ply"),
        Box::new(|d| {
            let header = "ply\nformat binary_little_endian 1.0\nelement vertex 1000000000\nproperty float x\nproperty float y\n\
                      property float z\nproperty float f_dc_0\nproperty float f_dc_1\nproperty float f_dc_2\nproperty float opacity\n\
                      property float scale_0\nproperty float scale_1\nproperty float scale_2\nproperty float rot_0\n\
                      property float rot_1\nproperty float rot_2\nproperty float rot_3\nend_header\n";
            let mut b = header.as_bytes().to_vec();
            b.extend([0u8; 64]);
            fs::write(d.join("huge.ply"), b).unwrap()
        }),
    );
    add(render("render glb is /dev/zero", "z.glb"), Box::new(|d| link_dev_zero(&d.join("z.glb"))));
    add(render("render obj garbage", "g.obj"), Box::new(|d| fs::write(d.join("g.obj"), "v 1 2\nf 1 2 99\n").unwrap()));
    add(render("render gltf not json", "n.gltf"), Box::new(|d| fs::write(d.join("n.gltf"), "{ nope").unwrap()));
    add(render("render unknown kind", "scene.xyz"), Box::new(|d| fs::write(d.join("scene.xyz"), "x").unwrap()));
    add(render("render rgb-d without depth", "m/layer_00.png"), Box::new(|d| copy_dir(&d.join("mpi"), &d.join("m"))));
    add(case("bench size tiny", &["bench", "--quick", "--size", "5x5", "--out", "b"], "--size", Some("b")), none());

    // --- output paths ---
    add(
        case(
            "scene into a full directory",
            &["scene", "pillars", "--config", "small.toml", "--out", "mpi"],
            "--force",
            Some("mpi"),
        ),
        none(),
    );
    add(
        case(
            "scene onto a file",
            &["scene", "pillars", "--config", "small.toml", "--out", "small.toml"],
            "small.toml",
            Some("small.toml"),
        ),
        none(),
    );
    add(
        case(
            "scene under a file",
            &["scene", "pillars", "--config", "small.toml", "--out", "small.toml/m"],
            "small.toml/m",
            Some("small.toml/m"),
        ),
        none(),
    );
    add(
        case(
            "holo into missing parents, bad MPI",
            &["holo", "nompi", "--out", "new/deeper/h"],
            "nompi",
            Some("new/deeper/h"),
        ),
        none(),
    );
    add(
        case(
            "scene into missing parents, bad config",
            &["scene", "pillars", "--config", "nope.toml", "--out", "made/here/m"],
            "nope.toml",
            Some("made/here/m"),
        ),
        none(),
    );
    add(
        case(
            "scene where nothing can be made",
            &["scene", "pillars", "--config", "small.toml", "--out", "/proc/rph-cannot/m"],
            "/proc/rph-cannot/m",
            None,
        ),
        none(),
    );
    add(
        case(
            "holo into a full directory",
            &holo(&[]).iter().map(String::as_str).collect::<Vec<_>>(),
            "--force",
            Some("h"),
        ),
        Box::new(|d| {
            fs::create_dir(d.join("h")).unwrap();
            fs::write(d.join("h/keep.txt"), "mine").unwrap()
        }),
    );
    add(case("sim into a full directory", &["sim", "holo", "--out", "mpi", "--quiet"], "--force", Some("mpi")), none());
    add(
        case(
            "propagate over an existing file",
            &[
                "propagate",
                "--input",
                "field.npy",
                "--output",
                "small.toml",
                "--distance-mm",
                "1",
                "--wavelength-nm",
                "520",
            ],
            "--force",
            Some("small.toml"),
        ),
        none(),
    );
    add(
        case(
            "propagate onto a directory",
            &["propagate", "--input", "field.npy", "--output", "mpi", "--distance-mm", "1", "--wavelength-nm", "520"],
            "mpi",
            Some("mpi"),
        ),
        none(),
    );
    add(
        case(
            "show record over an existing file",
            &["show", "holo", "--device", "emulated", "--record", "small.toml"],
            "--force",
            Some("small.toml"),
        ),
        none(),
    );
    add(
        case("show record with the mock", &["show", "holo", "--record", "cap.txt"], "--record", Some("cap.txt")),
        none(),
    );
    add(
        case(
            "train out is a file",
            &["train", "--out", "small.toml", "--resolution", "32x16", "--layers", "3", "--steps", "1"],
            "small.toml",
            Some("small.toml"),
        ),
        none(),
    );
    v
}

#[test]
fn every_malformed_input_is_refused_cleanly() {
    let tmp = tempfile::tempdir().unwrap();
    let fixtures = fixtures(tmp.path());
    let work = tmp.path().join("cases");
    let all = cases();
    assert!(all.len() >= 80, "{} cases", all.len());
    println!("{} malformed inputs", all.len());
    let failures: Vec<String> = all.iter().filter_map(|(c, p)| check(&fixtures, &work, c, p.as_ref()).err()).collect();
    assert!(failures.is_empty(), "{} of {} cases failed:\n\n{}", failures.len(), all.len(), failures.join("\n\n"));
}
