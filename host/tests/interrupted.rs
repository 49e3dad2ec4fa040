//! Runs killed with SIGKILL at several points, including right after the output directory appears:
//! the output is then either absent or complete (every file its manifest lists, the report included),
//! and the next run removes the hidden temporaries the killed one could not.

use std::fs;
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// 640 x 400, 21 layers: a run long enough (a second or so) to be killed in the middle.
const MEDIUM: &str = "[slm]\nwidth = 640\nheight = 400\n";

fn spawn(args: &[&str], dir: &Path) -> Child {
    Command::new(env!("CARGO_BIN_EXE_rph"))
        .args(args)
        .current_dir(dir)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .expect("start rph")
}

fn run_ok(args: &[&str], dir: &Path) {
    let out = Command::new(env!("CARGO_BIN_EXE_rph")).args(args).current_dir(dir).output().unwrap();
    assert!(out.status.success(), "{args:?}: {}", String::from_utf8_lossy(&out.stderr));
}

/// Where to kill a run: after a fixed delay, or as soon as `target` exists (right after the rename).
#[derive(Clone, Copy, Debug)]
enum When {
    After(Duration),
    OnAppearance,
}

/// Starts `args`, kills it with SIGKILL at `when` (or lets it finish if it ends first) and waits.
fn kill_at(args: &[&str], dir: &Path, target: &Path, when: When) {
    let mut child = spawn(args, dir);
    let start = Instant::now();
    loop {
        if child.try_wait().unwrap().is_some() {
            return; // finished before the kill point
        }
        let due = match when {
            When::After(d) => start.elapsed() >= d,
            When::OnAppearance => target.exists(),
        };
        if due || start.elapsed() > Duration::from_secs(120) {
            child.kill().unwrap(); // SIGKILL on Unix
            child.wait().unwrap();
            return;
        }
        if let When::After(_) = when {
            std::thread::sleep(Duration::from_millis(1));
        }
    }
}

fn hidden_beside(target: &Path) -> Vec<String> {
    let name = target.file_name().unwrap().to_string_lossy().into_owned();
    fs::read_dir(target.parent().unwrap())
        .unwrap()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with(&format!(".{name}.")))
        .collect()
}

/// A hologram directory is complete: holo.json parses, every pattern file it lists exists with the
/// size of a 640 x 400 float32 `.npy`, and report.json parses.
fn holo_complete(h: &Path) -> Result<(), String> {
    let manifest: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(h.join("holo.json")).map_err(|e| format!("holo.json: {e}"))?)
            .map_err(|e| format!("holo.json: {e}"))?;
    for p in manifest["patterns"].as_array().ok_or("no patterns")? {
        let npy = h.join(p["npy"].as_str().ok_or("no npy")?);
        let len = fs::metadata(&npy).map_err(|e| format!("{}: {e}", npy.display()))?.len();
        if len != 128 + 640 * 400 * 4 {
            return Err(format!("{}: {len} bytes", npy.display()));
        }
        fs::metadata(h.join(p["png"].as_str().ok_or("no png")?)).map_err(|e| format!("png: {e}"))?;
    }
    let report = fs::read_to_string(h.join("report.json")).map_err(|e| format!("report.json: {e}"))?;
    serde_json::from_str::<serde_json::Value>(&report).map_err(|e| format!("report.json: {e}"))?;
    Ok(())
}

fn mpi_complete(m: &Path) -> Result<(), String> {
    let text = fs::read_to_string(m.join("mpi.toml")).map_err(|e| format!("mpi.toml: {e}"))?;
    let n =
        text.lines().find(|l| l.starts_with("diopters")).map(|l| l.matches(',').count() + 1).ok_or("no diopters")?;
    for i in 0..n {
        let p = m.join(format!("layer_{i:02}.png"));
        let b = fs::read(&p).map_err(|e| format!("{}: {e}", p.display()))?;
        // A PNG ends with its IEND chunk: a half-written one does not.
        if !b.ends_with(&[0x49, 0x45, 0x4e, 0x44, 0xae, 0x42, 0x60, 0x82]) {
            return Err(format!("{}: no IEND", p.display()));
        }
    }
    Ok(())
}

fn sim_complete(s: &Path) -> Result<(), String> {
    let text = fs::read_to_string(s.join("metrics.json")).map_err(|e| format!("metrics.json: {e}"))?;
    let v: serde_json::Value = serde_json::from_str(&text).map_err(|e| format!("metrics.json: {e}"))?;
    for p in v["planes"].as_array().ok_or("no planes")? {
        fs::metadata(s.join(p["picture"].as_str().ok_or("no picture")?)).map_err(|e| format!("picture: {e}"))?;
    }
    fs::metadata(s.join("parallax_red_cyan.png")).map_err(|e| format!("overlay: {e}"))?;
    Ok(())
}

/// Kills `args` at each point; after each, the target is absent or complete; then a finished run (with
/// --force where the target exists) leaves no temporaries beside it.
fn check_command(dir: &Path, args: &[&str], target: &str, complete: fn(&Path) -> Result<(), String>) {
    let target = dir.join(target);
    let points = [
        When::After(Duration::from_millis(5)),
        When::After(Duration::from_millis(60)),
        When::After(Duration::from_millis(250)),
        When::After(Duration::from_millis(700)),
        When::OnAppearance,
        When::OnAppearance,
    ];
    for when in points {
        if target.exists() {
            fs::remove_dir_all(&target).unwrap();
        }
        kill_at(args, dir, &target, when);
        if target.exists() {
            complete(&target).unwrap_or_else(|e| panic!("{args:?} killed at {when:?}: incomplete output: {e}"));
        }
    }
    let mut again: Vec<&str> = args.to_vec();
    again.push("--force");
    run_ok(&again, dir);
    complete(&target).unwrap();
    assert!(hidden_beside(&target).is_empty(), "{args:?}: temporaries left: {:?}", hidden_beside(&target));
}

#[test]
fn killed_scene_holo_and_sim_leave_nothing_half_written() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    fs::write(d.join("medium.toml"), MEDIUM).unwrap();
    check_command(d, &["scene", "pillars", "--config", "medium.toml", "--out", "mpi"], "mpi", mpi_complete);
    let holo = ["holo", "mpi", "--config", "medium.toml", "--out", "h", "--frames", "2", "--quiet"];
    check_command(d, &holo, "h", holo_complete);
    let sim = ["sim", "h", "--out", "s", "--mpi", "mpi", "--planes", "0,20", "--quiet"];
    check_command(d, &sim, "s", sim_complete);
}

#[test]
fn killed_training_can_always_be_resumed_or_restarted() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let base = ["train", "--out", "t", "--resolution", "64x40", "--layers", "3", "--frames", "1", "--steps", "40"];
    let tail = ["--checkpoint-every", "5", "--validate-every", "20", "--val-count", "2", "--quiet"];
    let args: Vec<&str> = base.iter().chain(&tail).copied().collect();
    for ms in [5u64, 80, 300, 900] {
        let _ = fs::remove_dir_all(d.join("t"));
        kill_at(&args, d, &d.join("t/report.json"), When::After(Duration::from_millis(ms)));
        // Whatever the kill left, the run can go on: from its checkpoint if one was written, else anew.
        let mut again = args.clone();
        if d.join("t/checkpoint.bin").exists() {
            again.push("--resume");
        }
        run_ok(&again, d);
        let report: serde_json::Value =
            serde_json::from_str(&fs::read_to_string(d.join("t/report.json")).unwrap()).unwrap();
        assert_eq!(report["steps"], 40, "killed at {ms} ms");
        let hidden: Vec<String> = fs::read_dir(d.join("t"))
            .unwrap()
            .flatten()
            .map(|e| e.file_name().to_string_lossy().into_owned())
            .filter(|n| n.starts_with('.'))
            .collect();
        assert!(hidden.is_empty(), "killed at {ms} ms: temporaries left: {hidden:?}");
    }
}
