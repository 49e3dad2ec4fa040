//! `rph show HOLO_DIR --device mock|emulated|dlpc900`: quantise a hologram set to the SLM's phase
//! levels and load it as one sequence (colour-major: every frame of the first colour, then the next).
//!
//! * `mock`: a mock SLM and mock lasers (checks the sequence, lights nothing);
//! * `emulated`: the DLPC900 driver against the emulated controller, then checks that the frames the
//!   emulator decodes equal the quantised frames;
//! * `dlpc900`: the first DLPC900 on USB (never tried on hardware). The host drives no lasers: on the
//!   DLPC900 the LUT's LED select per frame gates them in hardware.
//! * `video`: a borderless full-screen window on `--output NAME` at the board's mirror resolution showing
//!   the packed 24-bit frames for a DLPC900 in video-pattern mode, with the frame timing reported.
//!
//! `--board NAME` picks the board profile (rph-hal's `board::BOARDS`; the default is the paper's DLP670S
//! board, 1358 x 800 phase pixels behind two controllers). The holograms are placed inside the board's
//! PLM frame, centred unless `--offset X,Y` says otherwise, and every pixel outside them is at
//! `--border-level` (0 by default: zero displacement).
//!
//! `--record FILE` writes every USB report sent and received in the rph-hal capture format
//! (docs/HAL.md: `# rph-hal capture v1`, then `<µs> W|R <128 hex digits>` or `<µs> EW|ER <error>`); it
//! refuses to replace an existing FILE unless `--force` is given.

use std::io::Write;
use std::path::PathBuf;

use super::slm_frames::{BoardArgs, MAX_TIME_US, Times, decoded_equal, quantise_with};
use super::values;
use crate::display::{WindowFrame, WindowOptions, show_frames};
use crate::io::atomic::{Existing, OutputFile};
use crate::io::holo_dir::{HoloSet, load_holo};
use anyhow::{Context, Result, anyhow, bail};
use rph_hal::board::Placed;
use rph_hal::dlpc900::Dlpc900;
use rph_hal::dlpc900::driver::{Options, UploadRecord};
use rph_hal::dlpc900::video;
use rph_hal::frames::FrameList;
use rph_hal::laser::Permille;
use rph_hal::laser::sequencer::{show, stop_show, watch};
use rph_hal::mock::{MockLasers, MockSlm};
use rph_hal::transport::Transport;
use rph_hal::transport::emulator::Emulator;
use rph_hal::transport::record::Recorder;
use rph_hal::{PhaseSequence, Slm};

/// Which SLM to show on.
#[derive(clap::ValueEnum, Debug, Clone, Copy, PartialEq, Eq)]
pub enum DeviceKind {
    /// Mock SLM and lasers.
    Mock,
    /// The emulated DLPC900.
    Emulated,
    /// A DLPC900 on USB.
    Dlpc900,
    /// A DLPC900 in video-pattern mode fed by a display output: a borderless full-screen window at the
    /// board's mirror resolution presenting the packed 24-bit frames (24 phase frames each).
    Video,
}

/// Arguments of `rph show`.
#[derive(clap::Args, Debug)]
pub struct ShowArgs {
    /// Hologram directory (as written by `rph holo`).
    pub holo_dir: PathBuf,
    /// Where to show it.
    #[arg(long, value_enum, default_value_t = DeviceKind::Mock)]
    pub device: DeviceKind,
    /// Exposure of each frame, microseconds (1..=16777215: the controller's 24-bit field).
    #[arg(long, default_value_t = 1000, value_parser = clap::value_parser!(u32).range(1..=MAX_TIME_US))]
    pub exposure_us: u32,
    /// Dark time after each frame, microseconds (0..=16777215).
    #[arg(long, default_value_t = 0, value_parser = clap::value_parser!(u32).range(0..=MAX_TIME_US))]
    pub dark_us: u32,
    /// Write every USB report sent and received to FILE (emulated and dlpc900 only); an existing FILE is
    /// only replaced with --force.
    #[arg(long, value_name = "FILE")]
    pub record: Option<PathBuf>,
    /// Replace an existing --record file.
    #[arg(long)]
    pub force: bool,
    #[command(flatten)]
    pub place: BoardArgs,
    /// Keep showing for this many seconds, reading the controller's status every 0.5 s, then stop and
    /// switch the lasers off (0: mock and emulated stop at once; a DLPC900 is left running).
    #[arg(long, value_name = "SECONDS", default_value_t = 0.0, value_parser = values::parse_hold_seconds)]
    pub hold_s: f64,
}

/// A hologram set quantised to the SLM's levels ([`quantise_with`] with the SLM's table).
fn quantise<S: Slm>(slm: &S, set: &HoloSet, args: &ShowArgs) -> Result<FrameList> {
    quantise_with(|nm| slm.phase_levels(nm), set, times(args))
}

fn times(args: &ShowArgs) -> Times {
    Times { exposure_us: args.exposure_us, dark_us: args.dark_us }
}

/// One line about the uploads of a load: how many in each form and the bytes sent.
fn upload_summary(ups: &[UploadRecord]) -> String {
    let raw = ups.iter().filter(|u| u.compression == 0).count();
    let bytes: u64 = ups.iter().map(|u| u.bytes as u64 + 48).sum();
    format!("{} image uploads ({raw} uncompressed, {} ERLE), {bytes} bytes with headers", ups.len(), ups.len() - raw)
}

fn recorder<T: Transport>(t: T, capture: Option<&OutputFile>) -> Result<Recorder<T, Box<dyn Write>>> {
    let out: Box<dyn Write> = match capture {
        Some(c) => Box::new(std::io::BufWriter::new(c.file()?)),
        None => Box::new(std::io::sink()),
    };
    Ok(Recorder::new(t, out))
}

/// Flushes the capture and renames it into place (only a complete capture ever appears at --record).
fn finish_record<T>(rec: Recorder<T, Box<dyn Write>>, capture: Option<OutputFile>) -> Result<()> {
    let (_, _, err) = rec.finish();
    let Some(capture) = capture else { return Ok(()) };
    if let Some(e) = err {
        bail!("writing the capture {}: {e}", capture.target().display());
    }
    let written = capture.commit()?;
    say_out!("capture written to {}", written.display())?;
    Ok(())
}

/// Status reads while holding (`--hold-s`, one every 0.5 s, at least one when holding at all).
fn hold_polls(args: &ShowArgs) -> usize {
    if args.hold_s > 0.0 { ((args.hold_s.min(values::MAX_HOLD_S) / 0.5).round() as usize).max(1) } else { 0 }
}

fn hold_sleep(args: &ShowArgs, polls: usize) -> impl FnMut(usize) {
    let each = std::time::Duration::try_from_secs_f64(if polls > 0 { args.hold_s / polls as f64 } else { 0.0 })
        .unwrap_or_default();
    move |_| std::thread::sleep(each)
}

/// Runs `rph show`.
pub fn run(args: &ShowArgs) -> Result<()> {
    if args.record.is_some() && matches!(args.device, DeviceKind::Mock | DeviceKind::Video) {
        bail!("--record needs --device emulated or dlpc900 (the mock and the video output send nothing over USB)");
    }
    let polls = hold_polls(args);
    // Claimed before any work: an existing capture without --force is refused at once.
    let capture =
        args.record.as_deref().map(|p| OutputFile::create(p, Existing::from_force(args.force))).transpose()?;
    let set = load_holo(&args.holo_dir)
        .map_err(|e| anyhow!("{e}"))
        .with_context(|| format!("loading {}", args.holo_dir.display()))?;
    let cfg = args.place.plm_config(set.optics())?;
    let place = args.place.placement(set.optics(), &cfg)?;
    let power = [Permille(500); 3];
    let frame = args.place.describe(&place, &cfg);
    match args.device {
        DeviceKind::Video => {
            let holo = quantise_with(|nm| cfg.phase_levels(nm), &set, times(args))?;
            let seq = Placed::new(&holo, place);
            let frames: Vec<WindowFrame> = (0..seq.frame_count().div_ceil(24))
                .map(|k| WindowFrame::pack(&video::frame(cfg, &seq, 24 * k, seq.frame_count() - 24 * k)))
                .collect();
            let per = seq.frame_count().min(24);
            let lut_us: u64 = (0..per).map(|j| seq.timing(j).exposure_us as u64 + seq.timing(j).dark_us as u64).sum();
            say_out!("{frame}")?;
            say_out!(
                "video: {} frame(s) of {} x {} carrying {} phase frames; the controller's LUT ({per} entries, {lut_us} us a \
                 pass, set with Dlpc900::start_video_pattern) must fit one frame period",
                frames.len(),
                cfg.mirror_width(),
                cfg.mirror_height(),
                seq.frame_count()
            )?;
            let hold =
                (args.hold_s > 0.0).then(|| std::time::Duration::try_from_secs_f64(args.hold_s).unwrap_or_default());
            let stats = show_frames(frames, WindowOptions { output: args.place.output.clone(), hold })
                .map_err(|e| anyhow!("video output: {e}"))?;
            say_out!("{stats}")?;
        }
        DeviceKind::Mock => {
            let mut slm = MockSlm::new(cfg.geometry());
            let holo = quantise(&slm, &set, args)?;
            let seq = Placed::new(&holo, place);
            let mut lasers = MockLasers::new();
            show(&mut slm, &mut lasers, &seq, power).map_err(|e| anyhow!("{e}"))?;
            watch(&mut slm, &mut lasers, polls, hold_sleep(args, polls)).map_err(|e| anyhow!("{e}"))?;
            stop_show(&mut slm, &mut lasers).map_err(|e| anyhow!("{e}"))?;
            say_out!("{frame}")?;
            say_out!("mock: {} frames loaded and shown; lasers off", slm.frames.len())?;
        }
        DeviceKind::Emulated => {
            let rec = recorder(Emulator::new(cfg), capture.as_ref())?;
            let scratch = vec![0u32; Dlpc900::<Emulator, Vec<u32>>::scratch_len(&cfg)];
            let mut d = Dlpc900::new(rec, scratch, cfg, Options::default()).map_err(|e| anyhow!("{e}"))?;
            let holo = quantise(&d, &set, args)?;
            let seq = Placed::new(&holo, place);
            let mut lasers = MockLasers::new();
            show(&mut d, &mut lasers, &seq, power).map_err(|e| anyhow!("{e}"))?;
            let shown = d.transport().inner().frames().ok_or_else(|| anyhow!("emulator holds no complete sequence"))?;
            let same = decoded_equal(&shown, &seq, cfg.width, cfg.height);
            let held = watch(&mut d, &mut lasers, polls, hold_sleep(args, polls));
            let stopped = stop_show(&mut d, &mut lasers);
            held.and(stopped).map_err(|e| anyhow!("{e}"))?;
            if !same {
                bail!("the emulator decoded different frames than were sent");
            }
            say_out!("{frame}")?;
            say_out!("emulated DLPC900: {} frames uploaded, decoded back identical", shown.len())?;
            say_out!("{}", upload_summary(d.uploads()))?;
            finish_record(d.release().0, capture)?;
        }
        DeviceKind::Dlpc900 => {
            let usb = rph_hal::transport::usb::UsbTransport::new().map_err(|e| anyhow!("{e}"))?;
            let rec = recorder(usb, capture.as_ref())?;
            let scratch = vec![0u32; Dlpc900::<Emulator, Vec<u32>>::scratch_len(&cfg)];
            let mut d = Dlpc900::new(rec, scratch, cfg, Options::default()).map_err(|e| anyhow!("{e}"))?;
            let holo = quantise(&d, &set, args)?;
            let seq = Placed::new(&holo, place);
            let loaded = d.load(&seq);
            let mut started = if loaded.is_ok() { d.start().map_err(|e| anyhow!("{e}")) } else { Ok(()) };
            if started.is_ok() && loaded.is_ok() && polls > 0 {
                let mut sleep = hold_sleep(args, polls);
                let held = (0..polls).try_for_each(|i| {
                    sleep(i);
                    d.status().map(|_| ()).map_err(|e| anyhow!("{e}"))
                });
                let stopped = match d.stop() {
                    Ok(()) => Ok(()),
                    Err(_) => d.stop().map_err(|e| anyhow!("{e}")),
                };
                started = held.and(stopped).map_err(|e| anyhow!("{e} (the controller was told to stop)"));
            }
            let frames = seq.frame_count();
            let summary = upload_summary(d.uploads());
            let (rec, _) = d.release();
            finish_record(rec, capture)?;
            loaded.map_err(|e| anyhow!("{e}"))?;
            started?;
            say_out!("{frame}")?;
            say_out!("{summary}")?;
            if polls > 0 {
                say_out!("DLPC900: {frames} frames shown for {} s, then stopped", args.hold_s)?;
            } else {
                say_out!(
                    "DLPC900: {frames} frames loaded and started (lasers are gated by the controller's LED outputs)"
                )?;
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grid::Plane;
    use crate::io::atomic::Existing;
    use crate::io::holo_dir::save_holo;
    use rph_core::optics::{Colour as CoreColour, OpticsParams};

    fn holo_dir(dir: &std::path::Path) {
        let optics = OpticsParams { width: 16, height: 8, ..OpticsParams::default() }.validate().unwrap();
        let colours = vec![CoreColour::Red, CoreColour::Green, CoreColour::Blue];
        let phases = (0..3)
            .map(|c| {
                (0..2).map(|t| Plane::from_fn(16, 8, |x, y| ((x + 3 * y + 5 * t + 7 * c) % 16) as f64 * 0.39)).collect()
            })
            .collect();
        let set = HoloSet::new(optics, colours, phases).unwrap().with_description("show test");
        save_holo(dir, &set, Existing::Replace).unwrap();
    }

    #[test]
    fn show_on_mock_and_emulated_with_a_capture() {
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path().join("holo");
        holo_dir(&dir);
        let mut args = ShowArgs {
            holo_dir: dir,
            device: DeviceKind::Mock,
            exposure_us: 500,
            dark_us: 10,
            record: None,
            place: BoardArgs::default(),
            force: false,
            hold_s: 0.0,
        };
        run(&args).unwrap();
        let capture = tmp.path().join("capture.txt");
        args.device = DeviceKind::Emulated;
        args.record = Some(capture.clone());
        run(&args).unwrap();
        // The capture is not replaced without --force.
        let e = run(&args).unwrap_err();
        assert!(format!("{e:#}").contains("--force"), "{e:#}");
        args.force = true;
        // The one-controller board, an explicit offset and border level; a controller override.
        args.place.board = *rph_hal::board::by_name("p67-1280").unwrap();
        args.place.offset = Some((1264, 792));
        args.place.border_level = 5;
        run(&args).unwrap();
        args.place.controllers = Some(super::super::slm_frames::ControllersArg::Dual);
        run(&args).unwrap();
        // Offsets that do not fit, and a border level that is not a level.
        args.place.offset = Some((1265, 0));
        let e = run(&args).unwrap_err().to_string();
        assert!(e.contains("do not fit at 1265,0 in board p67-1280's 1280 x 800 PLM frame"), "{e}");
        args.place.offset = None;
        args.place.border_level = 16;
        assert!(run(&args).is_err());
        args.place.border_level = 0;
        args.place.controllers = None;
        args.place.board = rph_hal::board::DEFAULT_BOARD;
        args.hold_s = 0.2;
        run(&args).unwrap();
        args.hold_s = 0.0;
        // A hold that is not a finite number of seconds in range is refused when the flags are parsed.
        for bad in ["nan", "-1", "1e7"] {
            let flag = format!("--hold-s={bad}");
            let e = <crate::cli::Cli as clap::Parser>::try_parse_from(["rph", "show", "h", &flag]).unwrap_err();
            assert!(e.to_string().contains("--hold-s"), "{e}");
        }
        let text = std::fs::read_to_string(&capture).unwrap();
        // The default board's headers: 1358 x 1600 to the primary and to the secondary.
        assert!(text.contains("53706c644e054006"), "no Spld header of 1358 x 1600 in the capture");
        assert!(text.starts_with(rph_hal::transport::record::MAGIC));
        let entries: Vec<_> = text.lines().filter_map(rph_hal::transport::record::parse_line).collect();
        assert!(entries.iter().any(|e| matches!(e, rph_hal::transport::record::Entry::Write(..))));
        assert!(entries.iter().any(|e| matches!(e, rph_hal::transport::record::Entry::Read(..))));
        // No USB here: a clean error, no panic.
        args.device = DeviceKind::Dlpc900;
        args.record = None;
        if rph_hal::transport::usb::list().map(|l| l.is_empty()).unwrap_or(true) {
            assert!(run(&args).is_err());
        }
    }
}
