//! End-to-end tests of the `rph` binary: what a user types, what they get back.

mod common;

use common::{failed, ok, rph};

use std::path::Path;

/// A small display so the whole chain runs in seconds: 48 x 32 px, 5 layers over 0-6 D.
const SMALL: &str = "[slm]\nwidth = 48\nheight = 32\n[volume]\nlayers = 5\n";

/// Writes an LAE file with the core writer: every (layer, frame, colour) gets scale `s` and, on layer 1
/// only, bias `b`; tiles 16 x 12.
fn write_lae(path: &Path, dims: (u32, u32, u32, u32, u32), s: f32, b: f32) {
    std::fs::write(path, common::lae_bytes(dims, (16, 12), s, b)).unwrap();
}

/// A directory holding `small.toml` (the small display) and `mpi`, its pillars scene (seed 3).
fn small_scene() -> tempfile::TempDir {
    let tmp = tempfile::tempdir().unwrap();
    std::fs::write(tmp.path().join("small.toml"), SMALL).unwrap();
    ok(&rph(&["scene", "pillars", "--out", "mpi", "--config", "small.toml", "--seed", "3"], tmp.path()));
    tmp
}

#[test]
fn holo_applies_an_lae_file_and_refuses_one_that_does_not_fit() {
    let tmp = small_scene();
    let d = tmp.path();
    let holo = |lae: &str, out: &str, extra: &[&str]| {
        let mut args = vec!["holo", "mpi", "--out", out, "--config", "small.toml", "--frames", "2", "--quiet"];
        if !lae.is_empty() {
            args.extend(["--lae", lae]);
        }
        args.extend(extra);
        rph(&args, d)
    };
    write_lae(&d.join("good.lae"), (5, 2, 3, 48, 32), 0.9, 0.05);
    write_lae(&d.join("identity.lae"), (5, 2, 3, 48, 32), 1.0, 0.0);
    ok(&holo("", "plain", &[]));
    ok(&holo("identity.lae", "identity", &[]));
    ok(&holo("good.lae", "good", &[]));
    let read = |p: &str| std::fs::read(d.join(p)).unwrap();
    assert_eq!(read("plain/phase_green_001.npy"), read("identity/phase_green_001.npy"));
    assert_ne!(read("plain/phase_green_001.npy"), read("good/phase_green_001.npy"));
    let report: serde_json::Value = serde_json::from_slice(&read("good/report.json")).unwrap();
    assert_eq!(report["lae"], "good.lae");
    let manifest = String::from_utf8(read("good/holo.json")).unwrap();
    assert!(manifest.contains("LAE good.lae"), "{manifest}");
    // The f64 reference applies the same LAE.
    ok(&holo("good.lae", "reference", &["--engine", "reference", "--colours", "g"]));
    let report: serde_json::Value = serde_json::from_slice(&read("reference/report.json")).unwrap();
    assert_eq!(report["lae"], "good.lae");
    assert!(String::from_utf8(read("reference/holo.json")).unwrap().contains("LAE good.lae"));

    for (name, dims, needles) in [
        ("layers.lae", (4, 2, 3, 48, 32), ["layers = 4", "5 layers"]),
        ("frames.lae", (5, 1, 3, 48, 32), ["frames = 1", "2 frames"]),
        ("colours.lae", (5, 2, 2, 48, 32), ["colours = 2", "colour blue"]),
        ("width.lae", (5, 2, 3, 40, 32), ["width = 40", "is 48"]),
        ("height.lae", (5, 2, 3, 48, 24), ["height = 24", "is 32"]),
    ] {
        write_lae(&d.join(name), dims, 1.0, 0.0);
        let err = failed(&holo(name, "bad", &[]));
        assert!(err.contains(name) && needles.iter().all(|n| err.contains(n)), "{err}");
        assert!(!d.join("bad").exists());
    }
    let mut bytes = read("good.lae");
    bytes[60] ^= 0x40;
    std::fs::write(d.join("corrupt.lae"), bytes).unwrap();
    let err = failed(&holo("corrupt.lae", "bad", &[]));
    assert!(err.contains("corrupt.lae") && err.contains("checksum mismatch"), "{err}");
    std::fs::write(d.join("short.lae"), b"RLAE").unwrap();
    let err = failed(&holo("short.lae", "bad", &[]));
    assert!(err.contains("short.lae") && err.contains("4 bytes"), "{err}");
    let err = failed(&holo("missing.lae", "bad", &[]));
    assert!(err.contains("missing.lae") && err.contains("cannot read"), "{err}");
    assert!(!d.join("bad").exists());
}

#[test]
fn config_show_prints_the_layer_table_and_rejects_bad_files() {
    let tmp = tempfile::tempdir().unwrap();
    let out = ok(&rph(&["config", "--show"], tmp.path()));
    assert!(out.contains("21 layers") && out.contains("100.000000") && out.contains("284"), "{out}");
    std::fs::write(tmp.path().join("bad.toml"), "[slm]\npitch_um = -3\n").unwrap();
    let err = failed(&rph(&["config", "--config", "bad.toml", "--show"], tmp.path()));
    assert!(err.contains("bad.toml") && err.contains("slm.pitch_um = -3") && err.contains("expected > 0"), "{err}");
    std::fs::write(tmp.path().join("typo.toml"), "[slm]\npitch_mm = 0.01\n").unwrap();
    let err = failed(&rph(&["config", "--config", "typo.toml", "--show"], tmp.path()));
    assert!(err.contains("typo.toml") && err.contains("pitch_mm"), "{err}");
    let err = failed(&rph(&["config", "--config", "missing.toml", "--show"], tmp.path()));
    assert!(err.contains("missing.toml"), "{err}");
}

#[test]
fn scene_holo_sim_chain_writes_scored_pictures() {
    let tmp = small_scene();
    let d = tmp.path();
    assert!(d.join("mpi/mpi.toml").is_file() && d.join("mpi/layer_04.png").is_file());
    ok(&rph(&["holo", "mpi", "--out", "holo", "--config", "small.toml", "--frames", "2", "--quiet"], d));
    assert!(d.join("holo/holo.json").is_file() && d.join("holo/phase_blue_001.npy").is_file());
    ok(&rph(&["sim", "holo", "--out", "sim", "--mpi", "mpi", "--quiet"], d));
    for f in ["focal_00.png", "focal_04.png", "target_02.png", "view_left.png", "parallax_red_cyan.png"] {
        assert!(d.join("sim").join(f).is_file(), "missing {f}");
    }
    let m: serde_json::Value = serde_json::from_slice(&std::fs::read(d.join("sim/metrics.json")).unwrap()).unwrap();
    let planes = m["planes"].as_array().unwrap();
    assert_eq!(planes.len(), 5);
    let psnr = planes[2]["scores"]["green"]["psnr_linear_ls_db"].as_f64().unwrap();
    // Two random-phase frames are speckled (so linear-intensity PSNR is low), but must still carry the
    // picture: the reconstruction matches its own target better than the same target mirrored left-right
    // (same statistics, wrong structure). The reconstruction is recomputed here through the library.
    let optics = rph_host::config::load_optics(Some(&d.join("small.toml"))).unwrap();
    let mpi = rph_host::io::mpi_dir::load_mpi(&d.join("mpi")).unwrap();
    let set = rph_host::io::holo_dir::load_holo(&d.join("holo")).unwrap();
    let green = rph_core::optics::Colour::Green;
    let z = optics.layer(2).unwrap().distance_m;
    let prop = rph_host::reference::asm::AsmPropagator::new();
    let opts = rph_host::reference::asm::AsmOptions::default();
    let recon =
        rph_host::reference::viewer::focal_stack(&prop, set.phases(green).unwrap(), &optics, green, Some(&[z]), &opts)
            .unwrap()
            .remove(0);
    let target = rph_host::reference::target_stack::target_plane(&mpi, &optics, z, 1.0).unwrap()[1].clone();
    let mirrored = rph_host::grid::Plane::from_fn(48, 32, |x, y| target[(47 - x, y)]);
    let own = rph_host::metrics::psnr_least_squares(&recon, &target, 1.0).unwrap().db;
    let wrong = rph_host::metrics::psnr_least_squares(&recon, &mirrored, 1.0).unwrap().db;
    eprintln!("green plane 2: {own:.2} dB against its target, {wrong:.2} dB against the mirrored target");
    assert!((own - psnr).abs() < 1e-9, "metrics.json {psnr} vs library {own}");
    assert!(own > wrong + 1.0, "{own} vs mirrored {wrong}");
    // A second run into the same output is refused, before any work.
    let err = failed(&rph(&["sim", "holo", "--out", "sim", "--quiet"], d));
    assert!(err.contains("sim") && err.contains("--force"), "{err}");
    ok(&rph(&["sim", "holo", "--out", "sim", "--quiet", "--force", "--planes", "0,4"], d));
    // An MPI for other optics is refused with both sides named.
    ok(&rph(&["scene", "planes", "--out", "mpi21", "--width", "48", "--height", "32"], d));
    let err = failed(&rph(&["sim", "holo", "--out", "sim2", "--mpi", "mpi21", "--quiet"], d));
    assert!(err.contains("21 layers") && err.contains("5"), "{err}");
    assert!(!d.join("sim2").exists(), "nothing half-written");
}

#[test]
fn bad_inputs_name_the_file_and_write_nothing() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let err = failed(&rph(&["sim", "nowhere", "--out", "sim", "--quiet"], d));
    assert!(err.contains("nowhere") && err.contains("holo.json"), "{err}");
    assert!(!d.join("sim").exists());
    std::fs::create_dir(d.join("broken")).unwrap();
    std::fs::write(d.join("broken/holo.json"), "{\"format\": \"rph-holo\"").unwrap();
    let err = failed(&rph(&["sim", "broken", "--out", "sim", "--quiet"], d));
    assert!(err.contains("holo.json") && err.contains("not a valid hologram manifest"), "{err}");
    let err = failed(&rph(&["holo", "nompi", "--out", "h", "--quiet"], d));
    assert!(err.contains("nompi"), "{err}");
    assert!(!d.join("h").exists());
    let err = failed(&rph(&["scene", "pilars", "--out", "x"], d));
    assert!(err.contains("expected one of pillars, planes, random, chart"), "{err}");
}

#[test]
fn propagate_round_trips_a_field_through_npy() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    // A smooth, band-limited 64 x 48 field, written through the library's own npy writer.
    let field = rph_host::grid::Field::from_fn(64, 48, |x, y| {
        let r2 = (x as f64 - 32.0).powi(2) + (y as f64 - 24.0).powi(2);
        num_complex::Complex64::from_polar((-r2 / 50.0).exp(), 0.01 * x as f64)
    });
    rph_host::io::npy::write_field(&d.join("in.npy"), &field).unwrap();
    let common = ["--wavelength-nm", "520", "--padding", "none"];
    ok(&rph(
        &[&["propagate", "--input", "in.npy", "--output", "mid.npy", "--distance-mm", "2"][..], &common].concat(),
        d,
    ));
    ok(&rph(
        &[&["propagate", "--input", "mid.npy", "--output", "back.npy", "--distance-mm", "-2"][..], &common].concat(),
        d,
    ));
    let back = rph_host::io::npy::read_field(&d.join("back.npy")).unwrap();
    // Periodic hops: H(z) H(-z) = 1 in band, so only FFT rounding remains (the reference's own test bound).
    assert!(rph_host::metrics::relative_l2(&back, &field).unwrap() < 1e-10);
    let err = failed(&rph(
        &[&["propagate", "--input", "in.npy", "--output", "mid.npy", "--distance-mm", "2"][..], &common].concat(),
        d,
    ));
    assert!(err.contains("mid.npy") && err.contains("--force"), "{err}");
    let err = failed(&rph(
        &["propagate", "--input", "in.npy", "--output", "o.npy", "--distance-mm", "1", "--wavelength-nm", "25000"],
        d,
    ));
    assert!(err.contains("--wavelength-nm = 25000") && err.contains("expected < 21600"), "{err}");
    assert!(!d.join("o.npy").exists());
}

#[test]
fn every_subcommand_has_help_that_says_what_it_reads_and_writes() {
    let tmp = tempfile::tempdir().unwrap();
    for (cmd, words) in [
        ("config", ["TOML", "layer"]),
        ("scene", ["MPI", "seed"]),
        ("propagate", [".npy", "distance"]),
        ("holo", ["MPI", "phase"]),
        ("sim", ["holo.json", "metrics.json"]),
        ("stream", ["MPI", "rph stream seq --config small.toml --device emulated"]),
    ] {
        let out = ok(&rph(&[cmd, "--help"], tmp.path()));
        for w in words {
            assert!(out.contains(w), "`rph {cmd} --help` lacks {w:?}:\n{out}");
        }
    }
}

/// `rph holo mpi --out OUT` on the small scene (one frame, quiet) with `extra` flags.
fn small_holo(d: &Path, out: &str, extra: &[&str]) -> std::process::Output {
    let mut args = vec!["holo", "mpi", "--out", out, "--config", "small.toml", "--frames", "1", "--quiet"];
    args.extend(extra);
    rph(&args, d)
}

#[test]
fn holo_merge_gaps_runs_and_refuses_an_unbounded_design_or_no_skip() {
    let tmp = small_scene();
    let d = tmp.path();
    let holo = |out: &str, extra: &[&str]| small_holo(d, out, extra);
    ok(&holo("merged", &["--merge-gaps", "2"]));
    let report: serde_json::Value =
        serde_json::from_slice(&std::fs::read(d.join("merged/report.json")).unwrap()).unwrap();
    assert!(report["work"]["merged_steps"].as_u64().is_some(), "{}", report["work"]);
    let e = failed(&holo("crop", &["--merge-gaps", "2", "--kernel-design", "crop"]));
    assert!(e.contains("--merge-gaps 2 needs a gain-constrained kernel design"), "{e}");
    assert!(!d.join("crop").exists(), "nothing is written for a refused run");
    let e = failed(&holo("noskip", &["--merge-gaps", "2", "--no-skip"]));
    assert!(e.contains("--no-skip") || e.contains("cannot be used with"), "{e}");
}

#[test]
fn an_empty_target_is_said_not_scored_and_a_single_plane_set_up_is_scored_without_views() {
    use rph_host::grid::Grid;
    use rph_host::io::mpi_dir::{SaveOptions, save_mpi};
    use rph_host::mpi::{Mpi, MpiLayer};
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    std::fs::write(d.join("small.toml"), SMALL).unwrap();
    let clear =
        || MpiLayer { colour: std::array::from_fn(|_| Grid::new(48, 32, 0.0f32)), alpha: Grid::new(48, 32, 0.0f32) };
    let mpi = Mpi::new(vec![0.0, 1.5, 3.0, 4.5, 6.0], (0..5).map(|_| clear()).collect()).unwrap();
    save_mpi(&d.join("clear"), &mpi, &SaveOptions::default()).unwrap();
    ok(&rph(&["holo", "clear", "--out", "h", "--config", "small.toml", "--quiet"], d));
    ok(&rph(&["sim", "h", "--out", "s", "--mpi", "clear", "--planes", "2", "--quiet"], d));
    let metrics: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("s/metrics.json")).unwrap()).unwrap();
    let green = &metrics["planes"][0]["scores"]["green"];
    assert!(green.as_str().is_some_and(|s| s.starts_with("empty target")), "{green}");

    // One plane at 100 mm: the plane is scored, the pupil views are skipped with a note.
    let flat = "[slm]\nwidth = 48\nheight = 32\n[volume]\nlayers = 1\ndiopter_min = 0.0\ndiopter_max = 0.0\n\
                far_layer_mm = 100.0\nnear_layer_mm = 100.0\n";
    std::fs::write(d.join("2d.toml"), flat).unwrap();
    ok(&rph(&["scene", "planes", "--out", "m2", "--config", "2d.toml"], d));
    ok(&rph(&["holo", "m2", "--out", "h2", "--config", "2d.toml", "--quiet"], d));
    let out = rph(&["sim", "h2", "--out", "s2", "--mpi", "m2", "--quiet"], d);
    let note = String::from_utf8_lossy(&out.stderr).into_owned();
    ok(&out);
    assert!(note.contains("pupil views skipped"), "{note}");
    let metrics: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("s2/metrics.json")).unwrap()).unwrap();
    assert!(metrics["planes"][0]["scores"]["green"]["psnr_linear_ls_db"].as_f64().is_some_and(f64::is_finite));
    assert!(metrics["views"]["skipped"].is_string());
    ok(&rph(&["demo", "--quick", "--config", "2d.toml", "--out", "d2", "--quiet"], d));
    assert!(std::fs::read_to_string(d.join("d2/index.html")).unwrap().contains("pupil views skipped"));
}

#[test]
fn a_fresh_clone_s_missing_out_folder_is_created_and_errors_on_a_closed_pipe_exit_1() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    std::fs::write(d.join("small.toml"), SMALL).unwrap();
    ok(&rph(&["scene", "pillars", "--config", "small.toml", "--out", "out/deep/mpi"], d));
    assert!(d.join("out/deep/mpi/mpi.toml").is_file());
    // stderr a closed pipe (its reading end closed before rph starts): the error cannot be printed, and
    // the exit code still says 1, not a panic's 101.
    let closed = || {
        let (reader, writer) = std::io::pipe().unwrap();
        drop(reader);
        writer
    };
    let status = |args: &[&str], closed_stdout: bool| {
        let mut cmd = std::process::Command::new(env!("CARGO_BIN_EXE_rph"));
        cmd.args(args).current_dir(d).stderr(closed());
        if closed_stdout {
            cmd.stdout(closed());
        }
        cmd.status().unwrap().code()
    };
    assert_eq!(status(&["config", "--config", "missing.toml", "--show"], false), Some(1));
    // stdout a closed pipe while printing the layer table: exit 1 again.
    assert_eq!(status(&["config", "--show"], true), Some(1));
}

/// `--phase-period`: a period as large as the frame gives the default holograms byte for byte, a small one
/// other holograms (named in holo.json's description); 0 and a malformed value are refused when the flags
/// are parsed (exit 2), before anything is written.
#[test]
fn holo_phase_period_runs_and_refuses_what_it_cannot_use() {
    let tmp = small_scene();
    let d = tmp.path();
    let holo = |out: &str, extra: &[&str]| small_holo(d, out, extra);
    let phases = |dir: &str| -> Vec<Vec<u8>> {
        let mut names: Vec<_> = std::fs::read_dir(d.join(dir))
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| p.extension().is_some_and(|x| x == "npy"))
            .collect();
        names.sort();
        names.iter().map(|p| std::fs::read(p).unwrap()).collect()
    };
    ok(&holo("free", &[]));
    ok(&holo("whole", &["--phase-period", "4096"]));
    ok(&holo("tiled", &["--phase-period", "8x4"]));
    assert!(!phases("free").is_empty());
    assert_eq!(phases("whole"), phases("free"), "a period of at least the frame changes nothing");
    assert_ne!(phases("tiled"), phases("free"));
    let holo_json = std::fs::read_to_string(d.join("tiled/holo.json")).unwrap();
    assert!(holo_json.contains("tile-periodic 8 x 4"), "{holo_json}");
    for (bad, why) in [("0", "1..=32768"), ("8x0", "WIDTHxHEIGHT"), ("eight", "WIDTHxHEIGHT")] {
        let out = holo("bad", &["--phase-period", bad]);
        assert_eq!(out.status.code(), Some(2), "{bad}");
        let e = String::from_utf8_lossy(&out.stderr);
        assert!(e.contains("--phase-period") && e.contains(why), "{bad}: {e}");
    }
    // With --lae the period must be the file's (docs/LAE_FORMAT.md version 3; tests/train_cli.rs); a file
    // that cannot be read is refused before anything is written.
    let out = holo("bad", &["--phase-period", "8", "--lae", "x.rlae"]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("x.rlae"));
    assert!(!d.join("bad").exists(), "nothing is written for a refused run");
}
