//! `rph train` end to end: a tiny run, its checkpoint and resume, the exported files, and `rph holo --lae`
//! accepting the LAE for its own run and refusing it for another seed, frame count, size or optics.

mod common;

use common::rph;

use std::path::Path;
use std::process::Output;

fn ok(out: &Output) -> String {
    assert!(out.status.success(), "rph failed:\n{}", String::from_utf8_lossy(&out.stderr));
    String::from_utf8_lossy(&out.stdout).into_owned() + &String::from_utf8_lossy(&out.stderr)
}

fn failed(out: &Output) -> String {
    assert!(!out.status.success(), "rph should have failed; stdout:\n{}", String::from_utf8_lossy(&out.stdout));
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// 32 x 24 px, 3 layers 4.5-5 mm from the SLM: a 64 x 64 long-hop grid, so a step takes milliseconds.
const TINY: &str = "[slm]\nwidth = 32\nheight = 24\n[volume]\nlayers = 3\nfar_layer_mm = 4.5\nnear_layer_mm = 5.0\n";

/// A temporary directory holding `tiny.toml` ([`TINY`]).
fn tiny_dir() -> tempfile::TempDir {
    let tmp = tempfile::tempdir().unwrap();
    std::fs::write(tmp.path().join("tiny.toml"), TINY).unwrap();
    tmp
}

/// `rph train` on [`TINY`] into `out` for `steps`: 3 layers, 2 frames, one pooled training scene, one
/// validation scene, lr 0.05, validation and checkpoints every 5 steps.
fn tiny_train<'a>(out: &'a str, steps: &'a str) -> Vec<&'a str> {
    let mut a = vec!["train", "--config", "tiny.toml", "--out", out, "--layers", "3", "--frames", "2"];
    a.extend(["--steps", steps, "--sampling", "pool", "--train-count", "1", "--val-count", "1"]);
    a.extend(["--lr", "0.05", "--validate-every", "5", "--checkpoint-every", "5"]);
    a
}

fn report(d: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(d.join("run/report.json")).unwrap()).unwrap()
}

#[test]
fn train_resume_export_and_holo_lae() {
    let tmp = tiny_dir();
    let d = tmp.path();
    let train = |steps: &str, extra: &[&str]| {
        let mut a = vec![
            "train",
            "--config",
            "tiny.toml",
            "--out",
            "run",
            "--resolution",
            "32x24",
            "--layers",
            "3",
            "--frames",
            "2",
            "--steps",
            steps,
            "--sampling",
            "pool",
            "--decay",
            "constant",
            "--warmup",
            "0",
            "--train-count",
            "1",
            "--val-count",
            "1",
            "--lr",
            "0.05",
            "--planes-per-step",
            "3",
            "--checkpoint-every",
            "5",
            "--validate-every",
            "5",
        ];
        a.extend(extra);
        rph(&a, d)
    };
    ok(&train("20", &[]));
    let r = report(d);
    let hist = r["history"].as_array().unwrap();
    assert_eq!(hist.len(), 4, "{hist:?}");
    // One training scene, so the loss must fall: Adam at lr 0.05 on an identity start, 20 steps.
    let (first, last) = (hist[0]["loss"].as_f64().unwrap(), hist[3]["loss"].as_f64().unwrap());
    assert!(last < 0.95 * first, "loss {first} -> {last}");
    assert_eq!(r["steps"], 20);
    for f in ["checkpoint.bin", "lae.rlae", "lae_i8.rlae", "scale.npy", "bias.npy", "optics.toml", "log.csv"] {
        assert!(d.join("run").join(f).is_file(), "{f} missing");
    }
    // The f32 and file-read scores agree to the quantisation (i16: < 0.05 dB here).
    let (t, e) = (r["trained"]["mean_db"].as_f64().unwrap(), r["exported_i16"]["mean_db"].as_f64().unwrap());
    assert!((t - e).abs() < 0.05, "{t} vs {e}");

    // An existing checkpoint is not overwritten without --resume; --resume continues from step 20.
    assert!(failed(&train("30", &[])).contains("--resume"));
    let out = ok(&train("30", &["--resume"]));
    assert!(out.contains("resumed at step 20"), "{out}");
    let r = report(d);
    assert_eq!(r["steps"], 30);
    let steps: Vec<u64> = r["history"].as_array().unwrap().iter().map(|p| p["step"].as_u64().unwrap()).collect();
    assert_eq!(steps, vec![5, 10, 15, 20, 25, 30]);
    // Other settings are refused on resume.
    assert!(failed(&train("40", &["--resume", "--seed", "5"])).contains("other settings"));

    // The exported LAE drives rph holo for its own run and is refused for any other.
    ok(&rph(&["scene", "random", "--out", "mpi", "--config", "tiny.toml", "--seed", "4"], d));
    let holo = |out: &str, cfg: &str, extra: &[&str]| {
        let mut a = vec!["holo", "mpi", "--out", out, "--config", cfg, "--lae", "run/lae.rlae", "--quiet"];
        a.extend(extra);
        rph(&a, d)
    };
    ok(&holo("h_ok", "run/optics.toml", &["--frames", "2", "--seed", "1"]));
    // Without --frames and --seed the run takes the LAE's own (rph train's seed 1, its 2 frames) and says so.
    let took = rph(
        &["holo", "mpi", "--out", "h_lae_defaults", "--config", "run/optics.toml", "--lae", "run/lae.rlae", "--quiet"],
        d,
    );
    let note = String::from_utf8_lossy(&took.stderr).into_owned();
    ok(&took);
    assert!(note.contains("--frames 2 and --seed 1 from the LAE file"), "{note}");
    let manifest = std::fs::read_to_string(d.join("h_lae_defaults/holo.json")).unwrap();
    assert!(manifest.contains("\"frames\": 2"), "{manifest}");
    assert!(failed(&holo("h1", "run/optics.toml", &["--frames", "2", "--seed", "2"])).contains("seed"));
    assert!(failed(&holo("h2", "run/optics.toml", &["--frames", "1", "--seed", "1"])).contains("frames"));
    let e = failed(&holo("h5", "run/optics.toml", &["--frames", "2", "--seed", "1", "--phase-period", "8"]));
    assert!(e.contains("per-pixel") && e.contains("tile-periodic 8 x 8"), "{e}");
    std::fs::write(d.join("other.toml"), TINY.replace("near_layer_mm = 5.0", "near_layer_mm = 5.5")).unwrap();
    let e = failed(&holo("h3", "other.toml", &["--frames", "2", "--seed", "1"]));
    assert!(e.contains("other optics"), "{e}");
    std::fs::write(d.join("wide.toml"), TINY.replace("width = 32", "width = 40")).unwrap();
    ok(&rph(&["scene", "random", "--out", "mpi40", "--config", "wide.toml"], d));
    let e = failed(&rph(
        &[
            "holo",
            "mpi40",
            "--out",
            "h4",
            "--config",
            "wide.toml",
            "--lae",
            "run/lae.rlae",
            "--frames",
            "2",
            "--seed",
            "1",
        ],
        d,
    ));
    assert!(e.contains("width"), "{e}");
}

/// `rph train --period`: the encoder is one shared cell (parameters, file), its exported maps repeat the
/// cell exactly, the file is format version 3 with the period, and `rph holo --lae` takes the period from
/// the file and refuses any other.
#[test]
fn train_period_shares_one_cell_and_binds_the_period() {
    let tmp = tiny_dir();
    let d = tmp.path();
    let mut a = vec!["train", "--config", "tiny.toml", "--out", "run", "--resolution", "32x24", "--layers", "3"];
    a.extend(["--frames", "2", "--steps", "10", "--sampling", "pool", "--train-count", "1", "--val-count", "1"]);
    a.extend(["--lr", "0.05", "--validate-every", "5", "--period", "8x6"]);
    ok(&rph(&a, d));
    let r = report(d);
    // 3 layers x 2 frames x one 8 x 6 cell x (s, b), green only.
    assert_eq!(r["parameters"], 3 * 2 * 8 * 6 * 2);
    assert_eq!(r["settings"]["period"], serde_json::json!([8, 6]));
    let (t, e) = (r["trained"]["mean_db"].as_f64().unwrap(), r["exported_i16"]["mean_db"].as_f64().unwrap());
    assert!((t - e).abs() < 0.05, "{t} vs {e}");
    // The maps repeat their top-left cell exactly, and training moved them off the identity.
    let scale = rph_host::io::npy::read(&d.join("run/scale.npy")).unwrap();
    let rph_host::io::npy::NpyData::F4(v) = scale.data else { panic!("scale.npy is not f32") };
    let (w, h) = (32, 24);
    let mut moved = false;
    for plane in v.chunks_exact(w * h) {
        for y in 0..h {
            for x in 0..w {
                assert_eq!(plane[y * w + x].to_bits(), plane[(y % 6) * w + x % 8].to_bits(), "({x}, {y})");
                moved |= plane[y * w + x] != 1.0;
            }
        }
    }
    assert!(moved, "training left every scale at 1");
    let lae = std::fs::read(d.join("run/lae.rlae")).unwrap();
    assert_eq!(u16::from_le_bytes([lae[4], lae[5]]), 3);
    assert_eq!((&lae[56..60], &lae[60..64]), (&8u32.to_le_bytes()[..], &6u32.to_le_bytes()[..]));

    ok(&rph(&["scene", "random", "--out", "mpi", "--config", "tiny.toml", "--seed", "4"], d));
    let holo = |out: &str, extra: &[&str]| {
        let mut a = vec!["holo", "mpi", "--out", out, "--config", "run/optics.toml", "--lae", "run/lae.rlae"];
        a.extend(extra);
        rph(&a, d)
    };
    let took = holo("h_ok", &["--quiet"]);
    let note = String::from_utf8_lossy(&took.stderr).into_owned();
    ok(&took);
    assert!(note.contains("--phase-period 8x6"), "{note}");
    let manifest = std::fs::read_to_string(d.join("h_ok/holo.json")).unwrap();
    assert!(manifest.contains("tile-periodic 8 x 6"), "{manifest}");
    ok(&holo("h_same", &["--quiet", "--phase-period", "8x6"]));
    let e = failed(&holo("h_other", &["--quiet", "--phase-period", "16"]));
    assert!(e.contains("tile-periodic 8 x 6") && e.contains("tile-periodic 16 x 16"), "{e}");
    assert!(!d.join("h_other").exists(), "a refused run left its output");
}

#[test]
fn train_edge_map_multiplies_the_cell_and_resumes_exactly() {
    let tmp = tiny_dir();
    let d = tmp.path();
    let train = |out: &str, steps: &str, extra: &[&str]| {
        let mut a = tiny_train(out, steps);
        a.extend(["--resolution", "32x24", "--schedule-steps", "10", "--average", "0.5", "--period", "8x6"]);
        a.extend(["--edge-map", "4x3"]);
        a.extend(extra);
        rph(&a, d)
    };
    ok(&train("run", "10", &[]));
    let r = report(d);
    // 3 layers x 2 frames x (one 8 x 6 cell x (s, b) + 4 x 3 gain nodes).
    assert_eq!(r["parameters"], 3 * 2 * (8 * 6 * 2 + 4 * 3));
    assert_eq!(r["settings"]["edge_map"], serde_json::json!([4, 3]));
    let (t, e) = (r["trained"]["mean_db"].as_f64().unwrap(), r["exported_i16"]["mean_db"].as_f64().unwrap());
    assert!((t - e).abs() < 0.05, "the file scores as the trainer's parameters: {t} vs {e}");
    let lae = std::fs::read(d.join("run/lae.rlae")).unwrap();
    assert_eq!(u16::from_le_bytes([lae[4], lae[5]]), 4);
    assert_eq!((&lae[64..68], &lae[68..72]), (&4u32.to_le_bytes()[..], &3u32.to_le_bytes()[..]));
    // scale.npy (what the model saw) is the file's rows: the cell times the bilinear gain, so it is no
    // longer periodic, and the maps moved off 1.
    let f = rph_core::lae::LaeFile::parse(&lae).unwrap();
    let scale = rph_host::io::npy::read(&d.join("run/scale.npy")).unwrap();
    let rph_host::io::npy::NpyData::F4(v) = scale.data else { panic!("scale.npy is not f32") };
    let (w, h) = (32usize, 24usize);
    let (mut s, mut b) = (vec![0.0f32; w], vec![0.0f32; w]);
    let (mut periodic, mut map_moved) = (true, false);
    for l in 0..3u32 {
        for t in 0..2u32 {
            // Planes of scale.npy are [L, T, C = 3, H, W]; green is colour 1.
            let plane = &v[((l as usize * 2 + t as usize) * 3 + 1) * w * h..][..w * h];
            for y in 0..h {
                f.row((l, t, 1), y as u32, &mut s, &mut b).unwrap();
                for x in 0..w {
                    // i16 codes: within max|s - 1| / 65534 of the cell, times a gain near 1.
                    assert!(
                        (plane[y * w + x] - s[x]).abs() < 1e-4,
                        "({l}, {t}) ({x}, {y}): {} vs {}",
                        plane[y * w + x],
                        s[x]
                    );
                    periodic &= plane[y * w + x] == plane[(y % 6) * w + x % 8];
                }
            }
            map_moved |= (0..3).any(|j| (0..4).any(|i| f.gain((l, t, 1), (i, j)).unwrap() != 1.0));
        }
    }
    assert!(!periodic && map_moved, "periodic {periodic}, map moved {map_moved}");
    // Stopped at step 5 and resumed to 10: the same file, bit for bit (maps, moments and averages are in
    // the checkpoint).
    ok(&train("split", "5", &[]));
    ok(&train("split", "10", &["--resume"]));
    assert!(std::fs::read(d.join("split/lae.rlae")).unwrap() == lae, "the resumed run differs");
    // rph holo applies it with the file's period.
    ok(&rph(&["scene", "random", "--out", "mpi", "--config", "tiny.toml", "--seed", "4"], d));
    let a = ["holo", "mpi", "--out", "h", "--config", "run/optics.toml", "--lae", "run/lae.rlae", "--quiet"];
    ok(&rph(&a, d));
    // Without a period the map is refused before anything is made.
    let mut a = vec!["train", "--config", "tiny.toml", "--out", "nope", "--resolution", "32x24", "--edge-map", "4x3"];
    a.extend(["--steps", "1"]);
    let e = failed(&rph(&a, d));
    assert!(e.contains("--edge-map 4x3") && e.contains("--period"), "{e}");
    assert!(!d.join("nope").exists(), "a refused run left its output");
    let e = failed(&rph(&["train", "--config", "tiny.toml", "--out", "nope", "--period", "8", "--edge-map", "4x1"], d));
    assert!(e.contains("4x1"), "{e}");
    // Carried to a frame twice as wide and tall: the cell records unchanged, a map at the window's node
    // spacing or finer (10.33 x 11.5 px: 8 x 6 nodes over 64 x 48), bound to the larger optics, and rph holo runs it there.
    let carry = ["transfer", "--lae", "run/lae.rlae", "--config", "run/optics.toml", "--resolution", "64x48"];
    let said = ok(&rph(&[&carry[..], &["--out", "big.rlae"]].concat(), d));
    assert!(said.contains("32 x 24 -> 64 x 48") && said.contains("8 x 6 edge gain map"), "{said}");
    let big = std::fs::read(d.join("big.rlae")).unwrap();
    let g = rph_core::lae::LaeFile::parse(&big).unwrap();
    assert_eq!((g.header().width, g.header().height, g.header().gain_map), (64, 48, Some((8, 6))));
    let records = |bytes: &[u8], h: &rph_core::lae::LaeHeader| bytes[h.header_len()..h.gain_map_offset(0)].to_vec();
    assert!(records(&big, g.header()) == records(&lae, f.header()), "the cell records changed");
    let big_toml = std::fs::read_to_string(d.join("run/optics.toml")).unwrap().replace("width = 32", "width = 64");
    std::fs::write(d.join("big.toml"), big_toml.replace("height = 24", "height = 48")).unwrap();
    ok(&rph(&["scene", "random", "--out", "mpi_big", "--config", "big.toml", "--seed", "4"], d));
    let a = ["holo", "mpi_big", "--out", "h_big", "--config", "big.toml", "--lae", "big.rlae", "--quiet"];
    ok(&rph(&a, d));
    // The window's file is refused at the larger size, an existing output without --force, and a
    // configuration the LAE was not trained for (its layers 0.5 mm farther).
    let a = ["holo", "mpi_big", "--out", "h_no", "--config", "big.toml", "--lae", "run/lae.rlae", "--quiet"];
    assert!(failed(&rph(&a, d)).contains("width"));
    assert!(failed(&rph(&[&carry[..], &["--out", "big.rlae"]].concat(), d)).contains("--force"));
    std::fs::write(d.join("other.toml"), TINY.replace("near_layer_mm = 5.0", "near_layer_mm = 5.5")).unwrap();
    let a = ["transfer", "--lae", "run/lae.rlae", "--config", "other.toml", "--resolution", "64x48", "--out", "x.rlae"];
    assert!(failed(&rph(&a, d)).contains("other optics"));
    assert!(!d.join("x.rlae").exists(), "a refused transfer left its output");
}

#[test]
fn train_init_starts_from_the_file_and_refuses_what_does_not_fit() {
    let tmp = tiny_dir();
    let d = tmp.path();
    let train = |out: &str, steps: &str, extra: &[&str]| {
        let mut a = tiny_train(out, steps);
        a.extend(["--period", "8x6"]);
        a.extend(extra);
        rph(&a, d)
    };
    let at_32 = ["--resolution", "32x24", "--edge-map", "4x3"];
    ok(&train("run", "10", &at_32));
    let first = report(d);
    // Started from the run's own i16 file: before its first step it scores what the file scored when it
    // was written (read back by the reference's row decoder; here the cell and map are read apart and
    // multiplied in f64, so the two differ by f32 rounding of the product, < 1e-6 relative).
    let said = ok(&train("again", "2", &[&at_32[..], &["--init", "run/lae.rlae"]].concat()));
    assert!(said.contains("starting from run/lae.rlae") && said.contains("before the first step"), "{said}");
    let again: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("again/report.json")).unwrap()).unwrap();
    let (start, file) =
        (again["start"]["mean_db"].as_f64().unwrap(), first["exported_i16"]["mean_db"].as_f64().unwrap());
    assert!((start - file).abs() < 1e-4, "--init starts at {start} dB, the file scores {file} dB");
    assert_ne!(start, again["baseline"]["mean_db"].as_f64().unwrap(), "the start is not the identity");
    assert_eq!(again["settings"]["init"], "run/lae.rlae");
    // A run started from a file resumes without naming it again, and keeps its start.
    ok(&train("again", "4", &[&at_32[..], &["--resume"]].concat()));
    let resumed: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("again/report.json")).unwrap()).unwrap();
    assert_eq!(resumed["start"], again["start"]);
    // Red trained in its own run merges with the green one into one file carried to 64 x 48 (one
    // colour from each), which rph holo runs.
    ok(&train("red", "2", &[&at_32[..], &["--colours", "r"]].concat()));
    let merge = ["transfer", "--lae", "run/lae.rlae", "--lae", "red/lae.rlae", "--config", "run/optics.toml"];
    let said = ok(&rph(&[&merge[..], &["--resolution", "64x48", "--out", "rgb.rlae"]].concat(), d));
    assert!(said.contains("green from run/lae.rlae") && said.contains("red from red/lae.rlae"), "{said}");
    let big_toml = std::fs::read_to_string(d.join("run/optics.toml")).unwrap().replace("width = 32", "width = 64");
    std::fs::write(d.join("big.toml"), big_toml.replace("height = 24", "height = 48")).unwrap();
    ok(&rph(&["scene", "random", "--out", "mpi_big", "--config", "big.toml", "--seed", "4"], d));
    ok(&rph(&["holo", "mpi_big", "--out", "h_rgb", "--config", "big.toml", "--lae", "rgb.rlae", "--quiet"], d));
    let e =
        failed(&rph(&[&merge[..], &["--lae", "run/lae.rlae", "--resolution", "64x48", "--out", "x.rlae"]].concat(), d));
    assert!(e.contains("green is trained in both"), "{e}");
    assert!(!d.join("x.rlae").exists(), "a refused merge left its output");
    // Carried to 64 x 48 with a 6 x 5 map, it starts a run of that size and map.
    let carry = ["transfer", "--lae", "run/lae.rlae", "--config", "run/optics.toml", "--resolution", "64x48"];
    ok(&rph(&[&carry[..], &["--edge-map", "6x5", "--out", "big.rlae"]].concat(), d));
    let at_64 = ["--resolution", "64x48", "--edge-map", "6x5"];
    ok(&train("big", "1", &[&at_64[..], &["--init", "big.rlae"]].concat()));
    // Refused before anything is written: the window's file at the larger size (names rph transfer), a
    // map of other nodes, a map the run does not train, another seed, and --init with --resume.
    // A format version 1 file (no binding) of the run's size: identity planes.
    let h = rph_core::lae::LaeHeader {
        storage: rph_core::lae::Storage::I16,
        layers: 3,
        frames: 2,
        colours: 3,
        width: 32,
        height: 24,
        tile_width: 32,
        tile_height: 24,
        binding: None,
        gain_map: None,
    };
    let mut v1 = vec![0u8; rph_core::lae::write::file_len(&h).unwrap()];
    rph_core::lae::write::start(&h, &mut v1).unwrap();
    for (l, t, c) in (0..3).flat_map(|l| (0..2).flat_map(move |t| (0..3).map(move |c| (l, t, c)))) {
        rph_core::lae::write::put_tile(&h, &mut v1, (l, t, c), (0, 0), &[1.0; 32 * 24], &[0.0; 32 * 24]).unwrap();
    }
    rph_core::lae::write::finish(&h, &mut v1).unwrap();
    std::fs::write(d.join("v1.rlae"), &v1).unwrap();
    let refusals: [(&[&str], &str); 6] = [
        (&["--init", "v1.rlae", "--resolution", "32x24"], "format version 1"),
        (
            &["--init", "run/lae.rlae", "--resolution", "64x48", "--edge-map", "6x5"],
            "--resolution 64x48 --edge-map 6x5 --out FILE",
        ),
        (&["--init", "big.rlae", "--resolution", "64x48", "--edge-map", "4x3"], "--edge-map 4x3"),
        (&["--init", "big.rlae", "--resolution", "64x48"], "train with --edge-map 6x5"),
        (&["--init", "big.rlae", "--resolution", "64x48", "--edge-map", "6x5", "--seed", "2"], "seed"),
        (&["--init", "big.rlae", "--resume"], "cannot be used with"),
    ];
    for (extra, expected) in refusals {
        let e = failed(&train("nope", "1", extra));
        assert!(e.contains(expected), "{extra:?}: expected {expected:?} in\n{e}");
        assert!(!d.join("nope").exists(), "{extra:?}: a refused run left its output");
    }
}

/// Mean `psnr_linear_ls_db` of `colour` over the planes of a `metrics.json`.
fn colour_mean(metrics: &Path, colour: &str) -> f64 {
    let m: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(metrics).unwrap()).unwrap();
    let v: Vec<f64> = m["planes"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p["scores"][colour]["psnr_linear_ls_db"].as_f64().unwrap())
        .collect();
    v.iter().sum::<f64>() / v.len() as f64
}

#[test]
fn demo_shows_a_trained_lae_beside_amplitude_discard() {
    let tmp = tiny_dir();
    let d = tmp.path();
    let mut a = vec!["train", "--config", "tiny.toml", "--out", "run", "--resolution", "32x24", "--layers", "3"];
    a.extend(["--frames", "2", "--steps", "6", "--sampling", "pool", "--train-count", "1", "--val-count", "1"]);
    a.extend(["--lr", "0.05", "--validate-every", "6", "--period", "8x6", "--edge-map", "4x3", "--quiet"]);
    ok(&rph(&a, d));
    let demo = |out: &str, lae: &[&str]| {
        let mut a = vec!["demo", "--config", "run/optics.toml", "--scene", "random", "--scene-seed", "3", "--out", out];
        a.extend(["--levels", "none"]);
        a.extend(lae);
        rph(&a, d)
    };
    ok(&demo("with", &["--lae", "run/lae.rlae", "--quiet"]));
    let r: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("with/report.json")).unwrap()).unwrap();
    // Frames, seed and period came from the file; the per-colour means are those of the two simulations'
    // metrics; red and blue, untrained, score as amplitude discard.
    let command = r["command"].as_str().unwrap();
    assert!(command.contains("--lae run/lae.rlae") && command.contains("--scene-seed 3"), "{command}");
    assert_eq!((r["frames"].as_u64(), r["seed"].as_u64(), r["scene_seed"].as_u64()), (Some(2), Some(1), Some(3)));
    let per_colour = r["lae"]["per_colour"].as_array().unwrap();
    assert_eq!(per_colour.len(), 3);
    for c in per_colour {
        let name = c["colour"].as_str().unwrap();
        let (ad, lae) = (c["discard_db"].as_f64().unwrap(), c["lae_db"].as_f64().unwrap());
        assert!((ad - colour_mean(&d.join("with/sim/metrics.json"), name)).abs() < 1e-9, "{name}");
        assert!((lae - colour_mean(&d.join("with/sim_lae/metrics.json"), name)).abs() < 1e-9, "{name}");
        assert_eq!(ad == lae, name != "green", "{name}: {ad} vs {lae}");
    }
    let html = std::fs::read_to_string(d.join("with/index.html")).unwrap();
    let (lae_at, sweep_at) = (html.find("Learned amplitude encoder").unwrap(), html.find("<h2>Focal sweep").unwrap());
    assert!(lae_at < sweep_at, "the comparison comes right under the focal stack");
    // --lae none: amplitude discard alone, and the command to reproduce says so. Without --lae the
    // built-in encoder (1280 x 800) does not fit these optics: a note, and amplitude discard alone.
    ok(&demo("none", &["--lae", "none", "--quiet"]));
    let r: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("none/report.json")).unwrap()).unwrap();
    assert!(r["lae"].is_null() && r["command"].as_str().unwrap().contains("--lae none"), "{r}");
    let said = ok(&demo("default", &[]));
    assert!(said.contains("built-in encoder") && said.contains("does not fit"), "{said}");
    assert!(!d.join("default/sim_lae").exists());
    // --quiet silences that note (the encoder was not asked for).
    let out = demo("quiet", &["--quiet"]);
    assert!(out.status.success() && out.stderr.is_empty(), "{}", String::from_utf8_lossy(&out.stderr));
}
