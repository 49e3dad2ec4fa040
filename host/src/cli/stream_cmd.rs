//! `rph stream INPUT --device video|emulated|mock`: holograms of a sequence of MPIs, presented as they
//! are computed (docs/HAL.md, "Streaming").
//!
//! INPUT holds one MPI directory per frame (sorted by name). A producer thread runs the engine of
//! `rph holo` (`engine::core_holograms`) on frame k + 1 and quantises and places it as `rph show` does
//! (`slm_frames`) while frame k is presented; the queue between them ([`crate::stream::FrameQueue`]) holds
//! at most [`QUEUE_DEPTH`] frames and drops the oldest when full. Every frame is one video frame of a
//! DLPC900 in video-pattern mode: its colours x `--frames` phase frames (at most 24) as bit planes.

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::{Duration, Instant};

use anyhow::{Context, Result, anyhow, bail};
use rph_core::optics::Optics;
use rph_hal::board::Placed;
use rph_hal::dlpc900::Dlpc900;
use rph_hal::dlpc900::driver::Options;
use rph_hal::dlpc900::video;
use rph_hal::frames::FrameList;
use rph_hal::laser::Permille;
use rph_hal::laser::sequencer::{show, stop_show};
use rph_hal::mock::{MockLasers, MockSlm};
use rph_hal::transport::emulator::{Emulator, VideoSource};
use rph_hal::{ErrorKind, FrameTiming, PhaseLevels, PhaseSequence, Slm};

use super::ConfigOpt;
use super::progress::Progress;
use super::slm_frames::{BoardArgs, MAX_TIME_US, Times, quantise_with};
use super::values::{self, ColourSet, parse_colours};
use crate::budget::{self, Estimate};
use crate::display::{Next, WindowFrame, WindowOptions, show_source};
use crate::engine::{Arithmetic, EngineOptions, core_holograms};
use crate::holo::Levels;
use crate::io::mpi_dir;
use crate::stream::{
    EmulatedFrame, FrameQueue, PresentCounts, QUEUE_DEPTH, QueueCounts, StreamFault, Take, present_emulated,
    present_paced, rate, video_pattern_session,
};

/// The most frames (MPI directories) one stream takes.
const MAX_STREAM_FRAMES: usize = 100_000;

/// Phase frames one video frame carries (24 bit planes).
const PLANES: u32 = 24;

const EXAMPLE: &str = "Example (three frames of a small display, emulated controller):
  printf '[slm]\\nwidth = 48\\nheight = 32\\n[volume]\\nlayers = 5\\n' > small.toml
  for k in 0 1 2; do rph scene pillars --seed $k --config small.toml --out seq/frame_$k; done
  rph stream seq --config small.toml --device emulated --frames 8
prints where the holograms sit on the board, then
  frames: produced 3, presented 3, dropped 0, repeated R
and the rates and timings. --device video shows them in a full-screen window on --output NAME (the
output must run at the board's mirror resolution, 2716 x 1600 for dlp670s).";

/// Where to stream to.
#[derive(clap::ValueEnum, Debug, Clone, Copy, PartialEq, Eq)]
pub enum StreamDevice {
    /// Mock SLM and lasers: every frame loaded and started as `rph show --device mock` does.
    Mock,
    /// The emulated DLPC900 in video-pattern mode: each frame on its video port, decoded back and compared.
    Emulated,
    /// A borderless full-screen window at the board's mirror resolution (a DLPC900's video input).
    Video,
}

/// Arguments of `rph stream`.
#[derive(clap::Args, Debug)]
#[command(after_long_help = EXAMPLE)]
pub struct StreamArgs {
    /// A directory of MPI directories (as `rph scene` or `rph render` write them), one per frame, shown in
    /// the order of their names; all of one size and made for the same optics (--config).
    pub input: PathBuf,
    /// Where to present the frames.
    #[arg(long, value_enum, default_value_t = StreamDevice::Mock)]
    pub device: StreamDevice,
    /// Time-multiplexed holograms per colour of each frame; colours x frames must fit one video frame (24).
    #[arg(long, default_value_t = 8, value_parser = clap::value_parser!(u32).range(1..=PLANES as i64))]
    pub frames: u32,
    /// Seed of the random phases (the same for every frame, as `rph holo --seed`).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Colours to compute: any of r, g, b.
    #[arg(long, default_value = "rgb", value_parser = parse_colours)]
    pub colours: ColourSet,
    /// C-RSD field arithmetic of the engine: fixed (Q4.12) or f32.
    #[arg(long, default_value = "fixed", value_enum)]
    pub arithmetic: Arithmetic,
    /// Exposure of each phase frame, microseconds (1..=16777215; 694 fits 24 in a 60 Hz frame).
    #[arg(long, default_value_t = 694, value_parser = clap::value_parser!(u32).range(1..=MAX_TIME_US))]
    pub exposure_us: u32,
    /// Dark time after each phase frame, microseconds (0..=16777215).
    #[arg(long, default_value_t = 0, value_parser = clap::value_parser!(u32).range(0..=MAX_TIME_US))]
    pub dark_us: u32,
    /// Video frame period, microseconds (16666: 60 Hz): the pace of the mock and emulated presenter and the
    /// emulated video source; the LUT's exposures and dark times must fit it.
    #[arg(long, default_value_t = 16_666, value_parser = clap::value_parser!(u32).range(1..=1_000_000))]
    pub period_us: u32,
    #[command(flatten)]
    pub place: BoardArgs,
    /// `--device video`: keep the last frame up this many seconds after the stream ends.
    #[arg(long, value_name = "SECONDS", default_value_t = 0.0, value_parser = values::parse_hold_seconds)]
    pub hold_s: f64,
    /// `--device video`: first put the DLPC900 on USB in video-pattern mode (Dlpc900::start_video_pattern,
    /// the LUT of one frame), and stop it at the end. NEVER TRIED ON HARDWARE.
    #[arg(long)]
    pub configure_usb: bool,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
    #[command(flatten)]
    pub config: ConfigOpt,
}

/// The MPI directories of `input`, sorted by name, each checked (manifest only) to be an MPI of one
/// size, made for the same optics, that fits `optics`; refused before anything is computed or shown.
fn sequence_dirs(input: &Path, optics: &Optics, config: Option<&Path>) -> Result<Vec<PathBuf>> {
    let entries = std::fs::read_dir(input).with_context(|| {
        format!("{}: cannot read it as a directory (expected a directory of MPI directories)", input.display())
    })?;
    let mut dirs = Vec::new();
    for e in entries {
        let e = e.with_context(|| format!("{}: reading the directory", input.display()))?;
        if e.path().is_dir() {
            dirs.push(e.path());
            if dirs.len() > MAX_STREAM_FRAMES {
                bail!("{}: more than {MAX_STREAM_FRAMES} subdirectories; a stream takes at most that", input.display());
            }
        }
    }
    dirs.sort();
    if dirs.is_empty() {
        bail!(
            "{}: no subdirectories: expected one MPI directory per frame (as rph scene or rph render write them), \
             shown in name order",
            input.display()
        );
    }
    let mut first: Option<mpi_dir::Manifest> = None;
    for d in &dirs {
        let m = mpi_dir::read_manifest(d).map_err(|e| anyhow!("{e}"))?;
        if let Some(f) = &first {
            let f_dir = dirs[0].display();
            if (m.width, m.height) != (f.width, f.height) {
                bail!(
                    "{}: {} x {} layers, but {f_dir} (the first frame) is {} x {}: every MPI of a stream must have \
                     one size",
                    d.display(),
                    m.width,
                    m.height,
                    f.width,
                    f.height
                );
            }
            if m.made_for != f.made_for || m.diopters != f.diopters {
                let made = |m: &mpi_dir::Manifest| m.made_for.clone().unwrap_or_else(|| "unrecorded optics".into());
                bail!(
                    "{}: made for {} ({} layers), but {f_dir} (the first frame) for {} ({} layers): every MPI of a \
                     stream must be made for the same optics",
                    d.display(),
                    made(&m),
                    m.diopters.len(),
                    made(f),
                    f.diopters.len()
                );
            }
        }
        mpi_dir::check_manifest_for(d, &m, optics, config).map_err(|e| anyhow!("{e}"))?;
        first.get_or_insert(m);
    }
    Ok(dirs)
}

/// What the producer did.
#[derive(Clone, Debug, Default)]
struct Produced {
    /// Seconds per frame: loading the MPI, the engine and the quantisation.
    seconds: Vec<f64>,
    /// Seconds per frame: placing and packing the video frame.
    pack_seconds: Vec<f64>,
    /// From the start to the last frame handed over.
    elapsed: Duration,
}

/// Runs the producer (on its own thread: `compute` then `pack` for each directory, pushed to the queue)
/// and `present` (on this thread) together; returns what `present` returned, the producer's timing and
/// the queue's counts. A producer error is returned after `present` has ended; when `present` ends first
/// the queue is closed and the producer stops after its frame.
fn pipeline<F: Send, R>(
    dirs: &[PathBuf],
    progress: &Progress,
    compute: impl Fn(&Path) -> Result<FrameList> + Sync,
    pack: impl Fn(usize, FrameList) -> F + Sync,
    present: impl FnOnce(&FrameQueue<F>) -> R,
) -> Result<(R, Produced, QueueCounts)> {
    let queue = FrameQueue::new(QUEUE_DEPTH);
    let bar = progress.bar(dirs.len() as u64, "frames computed");
    let (r, produced) = std::thread::scope(|s| {
        let producer = s.spawn(|| {
            let start = Instant::now();
            let mut p = Produced::default();
            let run = (|| {
                for (k, d) in dirs.iter().enumerate() {
                    if queue.is_closed() {
                        break;
                    }
                    let t0 = Instant::now();
                    let holo = compute(d).with_context(|| format!("frame {k} ({})", d.display()))?;
                    let t1 = Instant::now();
                    let frame = pack(k, holo);
                    p.seconds.push((t1 - t0).as_secs_f64());
                    p.pack_seconds.push(t1.elapsed().as_secs_f64());
                    if !queue.push(frame) {
                        break;
                    }
                    p.elapsed = start.elapsed();
                    bar.inc(1);
                }
                Ok(())
            })();
            queue.finish();
            run.map(|()| p)
        });
        let r = present(&queue);
        queue.close();
        let produced = producer.join().unwrap_or_else(|_| Err(anyhow!("the producer thread panicked")));
        (r, produced)
    });
    bar.finish_and_clear();
    let produced =
        produced.context("the stream stopped there (the frames before it were presented; the output was stopped)")?;
    Ok((r, produced, queue.counts()))
}

/// Runs `rph stream`.
pub fn run(args: &StreamArgs) -> Result<()> {
    if args.configure_usb && args.device != StreamDevice::Video {
        bail!("--configure-usb needs --device video (it sets up the DLPC900 that the video output feeds)");
    }
    let colours = &args.colours.0;
    let per_frame = colours.len() as u32 * args.frames;
    if per_frame > PLANES {
        bail!(
            "--frames {} with {} colours is {per_frame} phase frames; one video frame carries at most {PLANES} \
             (reduce --frames or --colours)",
            args.frames,
            colours.len()
        );
    }
    let lut_us = video::sequence_us((0..per_frame).map(|_| FrameTiming {
        colour: rph_hal::Colour::Red,
        exposure_us: args.exposure_us,
        dark_us: args.dark_us,
    }));
    if lut_us > args.period_us as u64 {
        bail!(
            "{per_frame} phase frames of --exposure-us {} + --dark-us {} take {lut_us} us, more than one video frame \
             (--period-us {}): reduce the exposure or --frames, or lengthen the period",
            args.exposure_us,
            args.dark_us,
            args.period_us
        );
    }
    let config = args.config.config.as_deref();
    let optics = crate::config::load_optics(config)?;
    let cfg = args.place.plm_config(&optics)?;
    let place = args.place.placement(&optics, &cfg)?;
    let dirs = sequence_dirs(&args.input, &optics, config)?;
    let (w, h, n) = (optics.width() as u64, optics.height() as u64, optics.layer_count() as u64);
    let (mw, mh) = (cfg.mirror_width() as u64, cfg.mirror_height() as u64);
    // In flight at once: the frame being computed (its MPI, f32 patterns and their f64 view), the queue,
    // the frame being presented (levels and the packed frame) and, emulated, its decoded copy.
    let frames_held = QUEUE_DEPTH as u64 + 2;
    let need = Estimate::of(16, &[n, w, h])
        .plus(Estimate::of(12, &[per_frame as u64, w, h]))
        .plus(Estimate::of(frames_held, &[per_frame as u64, w, h]))
        .plus(Estimate::of(4 * frames_held, &[mw, mh]))
        .plus(Estimate::of(8 + per_frame as u64, &[cfg.width as u64, cfg.height as u64]));
    budget::check(need, "this stream's frames in flight", "--frames, --colours or the optics' size")?;

    let progress = Progress::new(args.quiet);
    let engine = EngineOptions {
        arithmetic: args.arithmetic,
        ..EngineOptions::new(colours.clone(), args.frames, args.seed, Levels::Continuous)
    };
    let times = Times { exposure_us: args.exposure_us, dark_us: args.dark_us };
    let mock_levels = MockSlm::new(cfg.geometry());
    let levels_at = |nm: u32| -> std::result::Result<PhaseLevels, ErrorKind> {
        match args.device {
            StreamDevice::Mock => mock_levels.phase_levels(nm),
            _ => cfg.phase_levels(nm),
        }
    };
    let compute = |d: &Path| -> Result<FrameList> {
        let mpi = mpi_dir::load_mpi_for(d, &optics, config)?;
        let (set, report) = core_holograms(&mpi, &optics, &engine, &indicatif::ProgressBar::hidden())?;
        super::warn_saturation(&progress, report.saturated, "--arithmetic f32");
        quantise_with(levels_at, &set, times)
    };
    let timings: Vec<FrameTiming> = colours
        .iter()
        .flat_map(|&c| (0..args.frames).map(move |_| c))
        .map(|c| FrameTiming {
            colour: super::slm_frames::hal_colour(c),
            exposure_us: args.exposure_us,
            dark_us: args.dark_us,
        })
        .collect();
    let period = Duration::from_micros(args.period_us as u64);
    let power = [Permille(500); 3];
    say_out!("{}", args.place.describe(&place, &cfg))?;
    say_out!(
        "stream: {} frames from {}; each {} colour(s) x {} = {per_frame} phase frames of {w} x {h} in one {mw} x {mh} \
         video frame (LUT {lut_us} us of a {} us period); queue depth {QUEUE_DEPTH}",
        dirs.len(),
        args.input.display(),
        colours.len(),
        args.frames,
        args.period_us
    )?;

    let (presented, produced, counts, note) = match args.device {
        StreamDevice::Mock => {
            let mut slm = MockSlm::new(cfg.geometry());
            let mut lasers = MockLasers::new();
            let pack = |k: usize, holo: FrameList| (k, holo);
            let (r, produced, counts) = pipeline(&dirs, &progress, compute, pack, |q| {
                let r = present_paced(q, period, |(k, holo): (usize, FrameList)| {
                    let seq = Placed::new(&holo, place);
                    show(&mut slm, &mut lasers, &seq, power).map_err(|e| anyhow!("frame {k}: {e}"))?;
                    if !mock_holds(&slm, &seq) {
                        bail!("frame {k}: the mock SLM holds different frames than were sent");
                    }
                    Ok(())
                });
                let stopped = stop_show(&mut slm, &mut lasers).map_err(|e| anyhow!("stopping: {e}"));
                r.and_then(|c| stopped.map(|()| c))
            })?;
            let c = r?;
            let note = format!(
                "mock: {} frames loaded and shown ({per_frame} phase frames each, checked level for level); lasers off",
                c.presented
            );
            (c, produced, counts, note)
        }
        StreamDevice::Emulated => {
            let mut emu = Emulator::new(cfg);
            emu.set_video_source(Some(VideoSource {
                width: cfg.mirror_width(),
                height: cfg.mirror_height(),
                period_us: args.period_us,
            }));
            let scratch = vec![0u32; Dlpc900::<Emulator, Vec<u32>>::scratch_len(&cfg)];
            let mut d = Dlpc900::new(emu, scratch, cfg, Options::default()).map_err(|e| anyhow!("{e}"))?;
            let mut lasers = MockLasers::new();
            let pack = |k: usize, holo: FrameList| EmulatedFrame::pack(k, holo, cfg, place);
            let (r, produced, counts) = pipeline(&dirs, &progress, compute, pack, |q| {
                video_pattern_session(&mut d, &mut lasers, &timings, args.period_us, power, |d| {
                    present_paced(q, period, |f: EmulatedFrame| present_emulated(d, place, &f))
                })
            })?;
            let c = r.map_err(|e| anyhow!("emulated DLPC900: {e}"))?;
            if !lasers.all_dark() || d.transport().is_running() {
                bail!("emulated DLPC900: the stream ended with the controller running or a laser on");
            }
            let note = format!(
                "emulated DLPC900 in video-pattern mode: {} video frames presented, each decoded back identical \
                 ({per_frame} phase frames); video pattern stopped, lasers off",
                d.transport().video_frames()
            );
            (c, produced, counts, note)
        }
        StreamDevice::Video => {
            let pack = |_: usize, holo: FrameList| {
                let seq = Placed::new(&holo, place);
                WindowFrame::pack(&video::frame(cfg, &seq, 0, seq.frame_count()))
            };
            // Checked at parse time; a value built in code that is no duration holds nothing.
            let hold = Duration::try_from_secs_f64(args.hold_s).unwrap_or_default();
            let opts = WindowOptions { output: args.place.output.clone(), hold: None };
            let size = (cfg.mirror_width() as u32, cfg.mirror_height() as u32);
            let window = |q: &FrameQueue<WindowFrame>| window_stream(q, size, opts.clone(), hold);
            let (r, produced, counts) = if args.configure_usb {
                let usb = rph_hal::transport::usb::UsbTransport::new().map_err(|e| anyhow!("DLPC900 on USB: {e}"))?;
                let scratch = vec![0u32; Dlpc900::<Emulator, Vec<u32>>::scratch_len(&cfg)];
                let mut d = Dlpc900::new(usb, scratch, cfg, Options::default()).map_err(|e| anyhow!("{e}"))?;
                let mut lasers = MockLasers::new();
                pipeline(&dirs, &progress, compute, pack, |q| {
                    video_pattern_session(&mut d, &mut lasers, &timings, args.period_us, power, |_| {
                        window(q).map_err(|e| StreamFault::new("video output", ErrorKind::Other, e))
                    })
                    .map_err(|e| anyhow!("DLPC900 on USB: {e}"))
                })?
            } else {
                pipeline(&dirs, &progress, compute, pack, |q| window(q))?
            };
            let (c, stats, ended) = r?;
            say_out!("{stats}")?;
            let note = if ended {
                format!("video: every frame handed to the window ({} new)", c.presented)
            } else {
                format!("video: the window was closed before the stream ended ({} new frames shown)", c.presented)
            };
            (c, produced, counts, note)
        }
    };
    report(&presented, &produced, counts)?;
    say_out!("{note}")?;
    Ok(())
}

/// Whether the mock SLM holds `seq` level for level.
fn mock_holds<S: PhaseSequence>(slm: &MockSlm, seq: &S) -> bool {
    let w = slm.geometry().width;
    slm.frames.len() == seq.frame_count()
        && slm.frames.iter().enumerate().all(|(j, f)| {
            slm.timings[j] == seq.timing(j)
                && f.iter()
                    .enumerate()
                    .all(|(i, &l)| l == seq.level(j, (i % w as usize) as u16, (i / w as usize) as u16))
        })
}

/// The window as the presenter: each redraw takes the oldest waiting frame, or presents the previous one
/// again (a repeat); after the stream ends the last frame stays up for `hold`. Returns the counts, the
/// window's timing and whether the stream ended (false: the window was closed first).
fn window_stream(
    queue: &FrameQueue<WindowFrame>,
    size: (u32, u32),
    opts: WindowOptions,
    hold: Duration,
) -> Result<(PresentCounts, crate::display::FrameStats, bool)> {
    let mut c = PresentCounts::default();
    let mut first: Option<Instant> = None;
    let mut end_at: Option<Instant> = None;
    let source = || {
        let t = if c.presented == 0 { queue.wait_take(Duration::from_millis(5)) } else { queue.try_take() };
        match t {
            Take::Frame(f) => {
                let now = Instant::now();
                c.elapsed = now - *first.get_or_insert(now);
                c.presented += 1;
                Next::Frame(Arc::new(f))
            }
            Take::Empty if c.presented == 0 => Next::Wait,
            Take::Empty => {
                c.repeats += 1;
                Next::Same
            }
            Take::Ended if c.presented == 0 => Next::End,
            Take::Ended => {
                let end = *end_at.get_or_insert_with(|| Instant::now() + hold);
                if Instant::now() < end { Next::Same } else { Next::End }
            }
        }
    };
    let stats = show_source(size, source, opts).map_err(|e| anyhow!("video output: {e}"))?;
    Ok((c, stats, end_at.is_some()))
}

/// The counts and rates at the end of a stream.
fn report(c: &PresentCounts, p: &Produced, q: QueueCounts) -> Result<()> {
    say_out!(
        "frames: produced {}, presented {}, dropped {}, repeated {}",
        q.produced,
        c.presented,
        q.dropped,
        c.repeats
    )?;
    let stats = |s: &[f64]| {
        let (min, max) = s.iter().fold((f64::INFINITY, 0.0f64), |(a, b), &v| (a.min(v), b.max(v)));
        let mean = if s.is_empty() { 0.0 } else { s.iter().sum::<f64>() / s.len() as f64 };
        format!("min {:.3} s, mean {mean:.3} s, max {max:.3} s", if s.is_empty() { 0.0 } else { min })
    };
    let secs = p.elapsed.as_secs_f64();
    say_out!(
        "produced {} frames in {secs:.3} s ({:.2} per second); per frame: MPI + engine + quantise {}; pack {}",
        q.produced,
        if secs > 0.0 { q.produced as f64 / secs } else { 0.0 },
        stats(&p.seconds),
        stats(&p.pack_seconds)
    )?;
    say_out!(
        "presented {} new frames over {:.3} s ({:.2} per second)",
        c.presented,
        c.elapsed.as_secs_f64(),
        rate(c.presented, c.elapsed)
    )?;
    Ok(())
}
