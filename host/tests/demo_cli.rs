//! `rph demo --quick` end to end: every picture the report promises exists, the report names what the
//! issue asks for, and the focal sweep is an animation of every plane.

use std::process::Command;

#[test]
fn demo_quick_writes_a_complete_report_and_a_focal_sweep() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("demo");
    let run = Command::new(env!("CARGO_BIN_EXE_rph"))
        .args(["demo", "--quick", "--quiet", "--frames", "1", "--out"])
        .arg(&out)
        .output()
        .expect("run rph");
    assert!(run.status.success(), "rph demo failed:\n{}", String::from_utf8_lossy(&run.stderr));
    assert!(run.stderr.is_empty(), "--quiet printed: {}", String::from_utf8_lossy(&run.stderr));
    let html = std::fs::read_to_string(out.join("index.html")).unwrap();
    // Every local picture the page shows is there.
    for src in html.split("src=\"").skip(1).map(|s| &s[..s.find('"').unwrap()]) {
        assert!(out.join(src).is_file(), "index.html shows {src}, which is missing");
    }
    for needle in [
        "PSNR",
        "SSIM",
        "speckle",
        "Time per stage",
        "step_skipped",
        "saturated",
        "working_set_bytes",
        "Optics",
        "rph demo --out",
        "focal_sweep.png",
        "parallax_red_cyan.png",
        "view_left.png",
        "view_right.png",
    ] {
        assert!(html.contains(needle), "index.html lacks {needle}");
    }
    assert!(!html.contains("http://") && !html.contains("https://"), "the report must open without a network");
    // The sweep: an APNG with one frame per layer (21), looping.
    let bytes = std::fs::read(out.join("focal_sweep.png")).unwrap();
    let reader = png::Decoder::new(std::io::Cursor::new(&bytes)).read_info().unwrap();
    let actl = reader.info().animation_control().copied().expect("an animated PNG");
    assert_eq!((actl.num_frames, actl.num_plays), (21, 0));
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("report.json")).unwrap()).unwrap();
    assert_eq!(report["focal_sweep"], "focal_sweep.png");
    assert!(report["engine_report"]["working_set_bytes"].as_u64().unwrap_or(0) > 0);
}
