//! `rph stream` end to end: three small MPIs from `rph scene`, streamed to the mock and to the emulated
//! DLPC900 in video-pattern mode (every frame decoded back and compared by the command), the counts it
//! reports, the refusals of bad input before anything is shown, and, when `Xvfb` is on the PATH, the
//! video window: the last frame on the screen must equal bit for bit the packed holograms that
//! `rph holo` computes for the last MPI.

mod common;

use common::{ok, rph};

#[path = "common/x11.rs"]
mod x11;

use std::path::Path;
use std::process::{Command, Output};
use std::time::Duration;

use rph_hal::board::{DLP670S, Placed};
use rph_host::io::holo_dir::load_holo;

/// The stderr of a run that must have failed with exit code 1 (refused input).
fn failed(out: &Output) -> String {
    let err = common::failed(out);
    assert_eq!(out.status.code(), Some(1));
    err
}

const SMALL: &str = "[slm]\nwidth = 48\nheight = 32\n[volume]\nlayers = 5\n";

/// `seq/f0 .. f2`: three pillars scenes of the small display, different seeds.
fn sequence(d: &Path) {
    std::fs::write(d.join("small.toml"), SMALL).unwrap();
    for k in 0..3 {
        let out = format!("seq/f{k}");
        ok(&rph(&["scene", "pillars", "--out", &out, "--config", "small.toml", "--seed", &k.to_string()], d));
    }
}

/// (produced, presented, dropped, repeated) from the `frames:` line.
fn counts(text: &str) -> (u64, u64, u64, u64) {
    let line = text.lines().find(|l| l.starts_with("frames: ")).unwrap_or_else(|| panic!("no frames line: {text}"));
    let n: Vec<u64> =
        line.split(|c: char| !c.is_ascii_digit()).filter(|s| !s.is_empty()).map(|s| s.parse().unwrap()).collect();
    assert_eq!(n.len(), 4, "{line}");
    (n[0], n[1], n[2], n[3])
}

/// The number before `what` in `text`.
fn number_before(text: &str, what: &str) -> u64 {
    let i = text.find(what).unwrap_or_else(|| panic!("no {what:?} in {text}"));
    text[..i].split_whitespace().last().unwrap().parse().unwrap()
}

#[test]
fn stream_to_emulated_and_mock_reports_counts_that_add_up() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    sequence(d);
    let base = ["stream", "seq", "--config", "small.toml", "--quiet"];
    let run = |extra: &[&str]| {
        let mut a = base.to_vec();
        a.extend(extra);
        ok(&rph(&a, d))
    };

    let text = run(&["--device", "emulated"]);
    let (produced, presented, dropped, _) = counts(&text);
    assert_eq!(produced, 3, "{text}");
    assert_eq!(presented + dropped, produced, "{text}");
    assert!(presented >= 1, "{text}");
    assert!(text.contains("stream: 3 frames from seq; each 3 colour(s) x 8 = 24 phase frames of 48 x 32"), "{text}");
    assert!(text.contains("each decoded back identical (24 phase frames)"), "{text}");
    assert_eq!(number_before(&text, "video frames presented"), presented, "{text}");
    assert!(text.contains("board dlp670s: 48 x 32 holograms at 655,384 of the 1358 x 800 PLM frame"), "{text}");
    assert_eq!(number_before(&text, "new frames over"), presented, "{text}");
    eprintln!("{text}");

    // One controller, two frames of green only, an offset, a border level.
    let text = run(&[
        "--device",
        "emulated",
        "--board",
        "p67-1280",
        "--frames",
        "2",
        "--colours",
        "g",
        "--offset",
        "3,5",
        "--border-level",
        "7",
    ]);
    let (produced, presented, dropped, _) = counts(&text);
    assert_eq!((produced, presented + dropped), (3, 3), "{text}");
    assert!(text.contains("each 1 colour(s) x 2 = 2 phase frames"), "{text}");
    assert!(text.contains("at 3,5 of the 1280 x 800 PLM frame (border level 7)"), "{text}");
    assert!(text.contains("each decoded back identical (2 phase frames)"), "{text}");

    let text = run(&["--device", "mock"]);
    let (produced, presented, dropped, _) = counts(&text);
    assert_eq!((produced, presented + dropped), (3, 3), "{text}");
    assert_eq!(number_before(&text, "frames loaded and shown"), presented, "{text}");
    assert!(text.contains("checked level for level); lasers off"), "{text}");
}

#[test]
fn stream_refuses_bad_input_before_showing_anything() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    sequence(d);
    let stream = |input: &str, extra: &[&str]| {
        let mut a = vec!["stream", input, "--config", "small.toml", "--quiet", "--device", "emulated"];
        a.extend(extra);
        let out = rph(&a, d);
        assert!(!String::from_utf8_lossy(&out.stdout).contains("frames: "), "something was shown");
        failed(&out)
    };
    std::fs::create_dir(d.join("empty")).unwrap();
    let e = stream("empty", &[]);
    assert!(e.contains("empty: no subdirectories") && e.contains("one MPI directory per frame"), "{e}");
    let e = stream("missing", &[]);
    assert!(e.contains("missing: cannot read it as a directory"), "{e}");

    // A subdirectory that is not an MPI.
    std::fs::create_dir_all(d.join("notmpi/a_first")).unwrap();
    std::fs::write(d.join("notmpi/a_first/readme.txt"), "hello").unwrap();
    let e = stream("notmpi", &[]);
    assert!(e.contains("a_first/mpi.toml: missing: not an MPI directory"), "{e}");

    // MPIs of different sizes: the second frame from a 64 x 32 display.
    std::fs::write(d.join("wide.toml"), "[slm]\nwidth = 64\nheight = 32\n[volume]\nlayers = 5\n").unwrap();
    ok(&rph(&["scene", "pillars", "--out", "sizes/f0", "--config", "small.toml"], d));
    ok(&rph(&["scene", "pillars", "--out", "sizes/f1", "--config", "wide.toml"], d));
    let e = stream("sizes", &[]);
    assert!(e.contains("sizes/f1: 64 x 32 layers") && e.contains("sizes/f0 (the first frame) is 48 x 32"), "{e}");

    // Made for other optics: the same size with 7 layers.
    std::fs::write(d.join("seven.toml"), "[slm]\nwidth = 48\nheight = 32\n[volume]\nlayers = 7\n").unwrap();
    ok(&rph(&["scene", "pillars", "--out", "optics/f0", "--config", "small.toml"], d));
    ok(&rph(&["scene", "pillars", "--out", "optics/f1", "--config", "seven.toml"], d));
    let e = stream("optics", &[]);
    assert!(e.contains("optics/f1: made for --config seven.toml (7 layers)"), "{e}");
    assert!(e.contains("must be made for the same optics"), "{e}");
    // All made for other optics than the run's.
    let out = rph(&["stream", "seq", "--quiet", "--device", "mock"], d);
    let e = failed(&out);
    assert!(e.contains("seq/f0: does not fit the optics of the built-in defaults"), "{e}");

    // A layer PNG that does not decode is found when its frame is computed: the stream stops there, dark,
    // with the file named (the frames before it were shown), exit 1.
    for k in 0..3 {
        let to = d.join(format!("corrupt/f{k}"));
        std::fs::create_dir_all(&to).unwrap();
        for e in std::fs::read_dir(d.join(format!("seq/f{k}"))).unwrap() {
            let e = e.unwrap();
            std::fs::copy(e.path(), to.join(e.file_name())).unwrap();
        }
    }
    std::fs::write(d.join("corrupt/f2/layer_02.png"), b"not a png").unwrap();
    let out = rph(&["stream", "corrupt", "--config", "small.toml", "--quiet", "--device", "emulated"], d);
    let e = failed(&out);
    assert!(e.contains("the stream stopped there") && e.contains("frame 2 (corrupt/f2)"), "{e}");
    assert!(e.contains("corrupt/f2/layer_02.png: not a valid PNG"), "{e}");
    assert!(!String::from_utf8_lossy(&out.stdout).contains("frames: "));

    // Flags.
    let e = stream("seq", &["--frames", "9"]);
    assert!(e.contains("--frames 9 with 3 colours is 27 phase frames") && e.contains("at most 24"), "{e}");
    let e = stream("seq", &["--exposure-us", "1000"]);
    assert!(e.contains("take 24000 us, more than one video frame (--period-us 16666)"), "{e}");
    let e = stream("seq", &["--configure-usb"]);
    assert!(e.contains("--configure-usb needs --device video"), "{e}");
    // --hold-s is checked when the flags are parsed (clap's exit code 2), naming the flag and the range.
    let out = rph(&["stream", "seq", "--hold-s", "nan"], d);
    assert_eq!(out.status.code(), Some(2));
    let e = String::from_utf8_lossy(&out.stderr);
    assert!(e.contains("--hold-s") && e.contains("0..=1000000 seconds"), "{e}");
    let e = stream("seq", &["--offset", "1340,0"]);
    assert!(e.contains("do not fit at 1340,0 in board dlp670s's 1358 x 800 PLM frame"), "{e}");
    let out = rph(&["stream", "seq", "--frames", "0"], d);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--frames"));
}

/// The last frame on the screen is the packed holograms of the last MPI, bit for bit.
#[test]
fn stream_to_the_video_window_leaves_the_last_frame_up_bit_for_bit() {
    let cfg = DLP670S.plm;
    let (w, h) = (cfg.mirror_width(), cfg.mirror_height());
    let Some((_x, display)) = x11::xvfb(w, h) else {
        eprintln!("Xvfb not found: stream video window test skipped (apt-get install -y xvfb)");
        return;
    };
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    sequence(d);
    // What the last frame must be: `rph holo` of the last MPI with the stream's engine settings,
    // quantised to the PLM's levels, centred, packed by the hal.
    ok(&rph(&["holo", "seq/f2", "--out", "holo2", "--config", "small.toml", "--frames", "8", "--quiet"], d));
    let (holo, p) = x11::quantised(cfg, &load_holo(&d.join("holo2")).unwrap(), 694);
    let want = x11::screen_of(cfg, &Placed::new(&holo, p));

    let mut cmd = Command::new(env!("CARGO_BIN_EXE_rph"));
    cmd.args(["stream", "seq", "--config", "small.toml", "--device", "video", "--hold-s", "8", "--quiet"])
        .current_dir(d);
    let (_, out) = x11::run_until_screen(&mut cmd, &display, (w, h), &want, Duration::from_secs(60))
        .unwrap_or_else(|diff| panic!("the screen never equalled the last frame ({diff} pixels differed)"));
    let text = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(out.status.success(), "rph failed: {text}{}", String::from_utf8_lossy(&out.stderr));
    let (produced, presented, dropped, _) = counts(&text);
    assert_eq!((produced, presented + dropped), (3, 3), "{text}");
    assert!(text.contains("video: every frame handed to the window"), "{text}");
    eprintln!("{text}");
}
