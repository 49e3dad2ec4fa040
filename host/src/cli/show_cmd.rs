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

use crate::display::{WindowFrame, WindowOptions, show_frames};
use crate::io::atomic::{Existing, OutputFile};
use crate::io::holo_dir::{HoloSet, load_holo};
use anyhow::{Context, Result, anyhow, bail};
use rph_core::optics::Colour as CoreColour;
use rph_hal::board::{self, Board, Placed, Placement};
use rph_hal::dlpc900::Dlpc900;
use rph_hal::dlpc900::driver::{Options, UploadRecord};
use rph_hal::dlpc900::plm::{Controllers, PlmConfig};
use rph_hal::dlpc900::video;
use rph_hal::frames::FrameList;
use rph_hal::laser::Permille;
use rph_hal::laser::sequencer::{show, stop_show, watch};
use rph_hal::mock::{MockLasers, MockSlm};
use rph_hal::transport::Transport;
use rph_hal::transport::emulator::{Emulator, ShownFrame};
use rph_hal::transport::record::Recorder;
use rph_hal::{Colour, FrameTiming, PhaseSequence, Slm};

/// The largest exposure or dark time, microseconds: the DLPC900's pattern LUT holds 24-bit times.
const MAX_TIME_US: i64 = (1 << 24) - 1;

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
    /// Board profile: the PLM frame and its controllers (dlp670s: TI DLP670S board, 1358 x 800 phase
    /// pixels, two controllers; p67-1280: 1280 x 800, one controller). Facts unverified on hardware are
    /// listed in docs/HAL.md.
    #[arg(long, value_name = "NAME", default_value = board::DEFAULT_BOARD.name, value_parser = parse_board)]
    pub board: Board,
    /// Override the board's controller count: single, or dual (each image split into a left half for the
    /// primary controller and a right half for the secondary).
    #[arg(long, value_enum)]
    pub controllers: Option<ControllersArg>,
    /// Where the holograms' top-left pixel sits in the PLM frame, in phase pixels (default: centred).
    #[arg(long, value_name = "X,Y", value_parser = parse_offset)]
    pub offset: Option<(u16, u16)>,
    /// Phase level (0..=15) of the PLM pixels outside the holograms.
    #[arg(long, default_value_t = board::DEFAULT_BORDER_LEVEL)]
    pub border_level: u8,
    /// Display output (monitor name) for `--device video`; the primary output when absent.
    #[arg(long, value_name = "NAME")]
    pub output: Option<String>,
    /// Keep showing for this many seconds, reading the controller's status every 0.5 s, then stop and
    /// switch the lasers off (0: mock and emulated stop at once; a DLPC900 is left running).
    #[arg(long, value_name = "SECONDS", default_value_t = 0.0)]
    pub hold_s: f64,
}

fn parse_board(s: &str) -> std::result::Result<Board, String> {
    board::by_name(s).copied().ok_or_else(|| {
        let names: Vec<_> = board::BOARDS.iter().map(|b| b.name).collect();
        format!("unknown board {s:?}; known boards: {}", names.join(", "))
    })
}

fn parse_offset(s: &str) -> std::result::Result<(u16, u16), String> {
    let (x, y) = s.split_once(',').ok_or_else(|| format!("expected X,Y (phase pixels), got {s:?}"))?;
    let n = |v: &str| v.trim().parse::<u16>().map_err(|e| format!("{v:?} in --offset: {e}"));
    Ok((n(x)?, n(y)?))
}

/// `--controllers`.
#[derive(clap::ValueEnum, Debug, Clone, Copy, PartialEq, Eq)]
pub enum ControllersArg {
    /// One DLPC900 takes the whole image.
    Single,
    /// Two DLPC900s, left and right halves.
    Dual,
}

fn hal_colour(c: CoreColour) -> Colour {
    match c {
        CoreColour::Red => Colour::Red,
        CoreColour::Green => Colour::Green,
        CoreColour::Blue => Colour::Blue,
    }
}

/// A hologram set quantised to the SLM's levels, colour-major (every frame of the first colour, then the next),
/// at the holograms' own size (placed in the PLM frame by [`placement`]).
fn quantise<S: Slm>(slm: &S, set: &HoloSet, args: &ShowArgs) -> Result<FrameList> {
    quantise_with(|nm| slm.phase_levels(nm), set, args)
}

/// [`quantise`] with the phase levels of each wavelength given by `levels_at`.
fn quantise_with(
    levels_at: impl Fn(u32) -> std::result::Result<rph_hal::PhaseLevels, rph_hal::ErrorKind>,
    set: &HoloSet,
    args: &ShowArgs,
) -> Result<FrameList> {
    let o = set.optics();
    let (w, h) = (o.width() as usize, o.height() as usize);
    let mut q = FrameList::new(w as u16, h as u16);
    for &c in set.colours() {
        let nm = (o.wavelength(c) * 1e9).round() as u32;
        let levels = levels_at(nm).map_err(|e| anyhow!("the SLM has no phase levels at {nm} nm ({c:?}): {e}"))?;
        if levels.len() > 256 {
            bail!("the SLM reports {} phase levels at {nm} nm; a sequence carries at most 256", levels.len());
        }
        for plane in set.phases(c).unwrap_or(&[]) {
            let mut out = Vec::with_capacity(w * h);
            for y in 0..h {
                for x in 0..w {
                    out.push(levels.nearest(plane[(x, y)] as f32) as u8);
                }
            }
            let timing = FrameTiming { colour: hal_colour(c), exposure_us: args.exposure_us, dark_us: args.dark_us };
            q.push(timing, out).map_err(|e| anyhow!("frame of {w} x {h} levels: {e}"))?;
        }
    }
    Ok(q)
}

/// The board's PLM configuration, with `--controllers` if given; the holograms' pixel pitch must be the board's.
fn plm_config(set: &HoloSet, args: &ShowArgs) -> Result<PlmConfig> {
    let mut cfg = args.board.plm;
    if let Some(c) = args.controllers {
        cfg.controllers = match c {
            ControllersArg::Single => Controllers::Single,
            ControllersArg::Dual => Controllers::Dual,
        };
    }
    let pitch_nm = set.optics().pitch() * 1e9;
    if (pitch_nm - cfg.pitch_nm as f64).abs() > 0.5 {
        bail!(
            "the holograms were computed for a {pitch_nm:.1} nm pixel pitch; board {} has {} nm",
            args.board.name,
            cfg.pitch_nm
        );
    }
    Ok(cfg)
}

/// Where the holograms sit in the board's PLM frame (`--offset`, else centred) and the border level.
fn placement(set: &HoloSet, cfg: &PlmConfig, args: &ShowArgs) -> Result<Placement> {
    let o = set.optics();
    let (w, h) =
        (u16::try_from(o.width()).context("hologram width")?, u16::try_from(o.height()).context("hologram height")?);
    let frame = (cfg.width, cfg.height);
    let placed = match args.offset {
        Some(off) => Placement::at(frame, (w, h), off, args.border_level),
        None => Placement::centred(frame, (w, h), args.border_level),
    };
    placed.map_err(|_| {
        let at = args.offset.map_or("centred".to_string(), |(x, y)| format!("at {x},{y}"));
        anyhow!(
            "the {w} x {h} holograms do not fit {at} in board {}'s {} x {} PLM frame (or --border-level {} is not 0..=15)",
            args.board.name,
            cfg.width,
            cfg.height,
            args.border_level
        )
    })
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

/// Whether the frames the emulator decoded are `seq` (frame size `w x h`), level for level and timing for timing.
fn decoded_equal<Q: PhaseSequence>(shown: &[ShownFrame], seq: &Q, w: u16, h: u16) -> bool {
    shown.len() == seq.frame_count()
        && shown.iter().enumerate().all(|(j, s)| {
            s.timing == seq.timing(j)
                && s.levels.len() == w as usize * h as usize
                && (0..h).all(|y| (0..w).all(|x| s.levels[y as usize * w as usize + x as usize] == seq.level(j, x, y)))
        })
}

/// Status reads while holding (`--hold-s`, one every 0.5 s, at least one when holding at all).
fn hold_polls(args: &ShowArgs) -> Result<usize> {
    if !args.hold_s.is_finite() || args.hold_s < 0.0 || args.hold_s > 1e6 {
        bail!("--hold-s must be 0..=1000000 seconds, got {}", args.hold_s);
    }
    Ok(if args.hold_s > 0.0 { ((args.hold_s / 0.5).round() as usize).max(1) } else { 0 })
}

fn hold_sleep(args: &ShowArgs, polls: usize) -> impl FnMut(usize) {
    let each = std::time::Duration::from_secs_f64(if polls > 0 { args.hold_s / polls as f64 } else { 0.0 });
    move |_| std::thread::sleep(each)
}

/// Runs `rph show`.
pub fn run(args: &ShowArgs) -> Result<()> {
    if args.record.is_some() && matches!(args.device, DeviceKind::Mock | DeviceKind::Video) {
        bail!("--record needs --device emulated or dlpc900 (the mock and the video output send nothing over USB)");
    }
    let polls = hold_polls(args)?;
    // Claimed before any work: an existing capture without --force is refused at once.
    let capture =
        args.record.as_deref().map(|p| OutputFile::create(p, Existing::from_force(args.force))).transpose()?;
    let set = load_holo(&args.holo_dir)
        .map_err(|e| anyhow!("{e}"))
        .with_context(|| format!("loading {}", args.holo_dir.display()))?;
    let cfg = plm_config(&set, args)?;
    let place = placement(&set, &cfg, args)?;
    let power = [Permille(500); 3];
    let frame = format!(
        "board {}: {} x {} holograms at {},{} of the {} x {} PLM frame (border level {})",
        args.board.name, place.width, place.height, place.x0, place.y0, cfg.width, cfg.height, place.border_level
    );
    match args.device {
        DeviceKind::Video => {
            let holo = quantise_with(|nm| cfg.phase_levels(nm), &set, args)?;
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
            let hold = (args.hold_s > 0.0).then(|| std::time::Duration::from_secs_f64(args.hold_s));
            let stats = show_frames(frames, WindowOptions { output: args.output.clone(), hold })
                .map_err(|e| anyhow!("video output: {e}"))?;
            say_out!(
                "video output {}: {} presents in {:.3} s ({:.2} per second); interval min {:.3} ms, mean {:.3} ms, max {:.3} ms",
                stats.output,
                stats.presented,
                stats.elapsed.as_secs_f64(),
                stats.fps(),
                stats.min_interval.as_secs_f64() * 1e3,
                stats.mean_interval.as_secs_f64() * 1e3,
                stats.max_interval.as_secs_f64() * 1e3
            )?;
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
    use rph_core::optics::OpticsParams;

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
    fn board_and_offset_arguments() {
        assert_eq!(parse_board("dlp670s").unwrap().plm.width, 1358);
        assert_eq!(parse_board("p67-1280").unwrap().plm.width, 1280);
        let e = parse_board("dlp9000").unwrap_err();
        assert_eq!(e, "unknown board \"dlp9000\"; known boards: dlp670s, p67-1280");
        assert_eq!(parse_offset("39,0"), Ok((39, 0)));
        assert_eq!(parse_offset(" 1 , 2 "), Ok((1, 2)));
        assert!(parse_offset("39").unwrap_err().contains("expected X,Y"));
        assert!(parse_offset("-1,0").is_err());
        assert!(parse_offset("70000,0").is_err());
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
            board: board::DEFAULT_BOARD,
            controllers: None,
            offset: None,
            border_level: 0,
            force: false,
            output: None,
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
        args.board = *board::by_name("p67-1280").unwrap();
        args.offset = Some((1264, 792));
        args.border_level = 5;
        run(&args).unwrap();
        args.controllers = Some(ControllersArg::Dual);
        run(&args).unwrap();
        // Offsets that do not fit, and a border level that is not a level.
        args.offset = Some((1265, 0));
        let e = run(&args).unwrap_err().to_string();
        assert!(e.contains("do not fit at 1265,0 in board p67-1280's 1280 x 800 PLM frame"), "{e}");
        args.offset = None;
        args.border_level = 16;
        assert!(run(&args).is_err());
        args.border_level = 0;
        args.controllers = None;
        args.board = board::DEFAULT_BOARD;
        args.hold_s = 0.2;
        run(&args).unwrap();
        args.hold_s = f64::NAN;
        assert!(run(&args).unwrap_err().to_string().contains("--hold-s"));
        args.hold_s = 0.0;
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
