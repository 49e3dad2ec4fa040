//! `rph show HOLO_DIR --device mock|emulated|dlpc900`: quantise a hologram set to the SLM's phase
//! levels and load it as one sequence (colour-major: every frame of the first colour, then the next).
//!
//! * `mock`: a mock SLM and mock lasers (checks the sequence, lights nothing);
//! * `emulated`: the DLPC900 driver against the emulated controller, then checks that the frames the
//!   emulator decodes equal the quantised frames;
//! * `dlpc900`: the first DLPC900 on USB (never tried on hardware). The host drives no lasers: on the
//!   DLPC900 the LUT's LED select per frame gates them in hardware.
//!
//! `--record FILE` writes every USB report sent and received in the rph-hal capture format
//! (docs/HAL.md: `# rph-hal capture v1`, then `<µs> W|R <128 hex digits>` or `<µs> EW|ER <error>`).

use std::io::Write;
use std::path::PathBuf;

use crate::io::atomic::{Existing, OutputFile};
use crate::io::holo_dir::{HoloSet, load_holo};
use anyhow::{Context, Result, anyhow, bail};
use rph_core::optics::Colour as CoreColour;
use rph_hal::dlpc900::Dlpc900;
use rph_hal::dlpc900::driver::Options;
use rph_hal::dlpc900::plm::{Controllers, PlmConfig};
use rph_hal::frames::FrameList;
use rph_hal::laser::Permille;
use rph_hal::laser::sequencer::{show, stop_show};
use rph_hal::mock::{MockLasers, MockSlm};
use rph_hal::transport::Transport;
use rph_hal::transport::emulator::Emulator;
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
    /// DLPC900s behind the DMD: single, or dual (each image split into a left half for the primary
    /// controller and a right half for the secondary). Not yet checked on a PLM board: single is TI's
    /// EVM layout as we read it (docs/HAL.md).
    #[arg(long, value_enum, default_value_t = ControllersArg::Single)]
    pub controllers: ControllersArg,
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

/// A hologram set quantised to the SLM's levels, colour-major (every frame of the first colour, then the next).
fn quantise<S: Slm>(slm: &S, set: &HoloSet, args: &ShowArgs) -> Result<FrameList> {
    let g = slm.geometry();
    let o = set.optics();
    if (o.width(), o.height()) != (g.width as u32, g.height as u32) {
        bail!("the holograms are {} x {}, the SLM is {} x {}", o.width(), o.height(), g.width, g.height);
    }
    let mut q = FrameList::new(g.width, g.height);
    for &c in set.colours() {
        let nm = (o.wavelength(c) * 1e9).round() as u32;
        let levels =
            slm.phase_levels(nm).map_err(|e| anyhow!("the SLM has no phase levels at {nm} nm ({c:?}): {e}"))?;
        if levels.len() > 256 {
            bail!("the SLM reports {} phase levels at {nm} nm; a sequence carries at most 256", levels.len());
        }
        for plane in set.phases(c).unwrap_or(&[]) {
            let mut out = Vec::with_capacity(g.width as usize * g.height as usize);
            for y in 0..g.height as usize {
                for x in 0..g.width as usize {
                    out.push(levels.nearest(plane[(x, y)] as f32) as u8);
                }
            }
            let timing = FrameTiming { colour: hal_colour(c), exposure_us: args.exposure_us, dark_us: args.dark_us };
            q.push(timing, out).map_err(|e| anyhow!("frame of {} x {} levels: {e}", g.width, g.height))?;
        }
    }
    Ok(q)
}

/// The PLM geometry comes from the set's optics, the controller count from `--controllers`.
fn plm_config(set: &HoloSet, args: &ShowArgs) -> Result<PlmConfig> {
    let o = set.optics();
    let width = u16::try_from(o.width()).context("SLM width")?;
    let height = u16::try_from(o.height()).context("SLM height")?;
    let controllers = match args.controllers {
        ControllersArg::Single => Controllers::Single,
        ControllersArg::Dual => Controllers::Dual,
    };
    Ok(PlmConfig { width, height, pitch_nm: (o.pitch() * 1e9).round() as u32, controllers, ..PlmConfig::P67 })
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

/// Runs `rph show`.
pub fn run(args: &ShowArgs) -> Result<()> {
    if args.record.is_some() && args.device == DeviceKind::Mock {
        bail!("--record needs --device emulated or dlpc900 (the mock has no USB)");
    }
    // Claimed before any work: an existing capture without --force is refused at once.
    let capture =
        args.record.as_deref().map(|p| OutputFile::create(p, Existing::from_force(args.force))).transpose()?;
    let set = load_holo(&args.holo_dir)
        .map_err(|e| anyhow!("{e}"))
        .with_context(|| format!("loading {}", args.holo_dir.display()))?;
    let cfg = plm_config(&set, args)?;
    let power = [Permille(500); 3];
    match args.device {
        DeviceKind::Mock => {
            let mut slm = MockSlm::new(cfg.geometry());
            let seq = quantise(&slm, &set, args)?;
            let mut lasers = MockLasers::new();
            show(&mut slm, &mut lasers, &seq, power).map_err(|e| anyhow!("{e:?}"))?;
            stop_show(&mut slm, &mut lasers).map_err(|e| anyhow!("{e:?}"))?;
            say_out!("mock: {} frames loaded and shown; lasers off", slm.frames.len())?;
        }
        DeviceKind::Emulated => {
            let rec = recorder(Emulator::new(cfg), capture.as_ref())?;
            let scratch = vec![0u32; Dlpc900::<Emulator, Vec<u32>>::scratch_len(&cfg)];
            let mut d = Dlpc900::new(rec, scratch, cfg, Options::default()).map_err(|e| anyhow!("{e}"))?;
            let seq = quantise(&d, &set, args)?;
            let mut lasers = MockLasers::new();
            show(&mut d, &mut lasers, &seq, power).map_err(|e| anyhow!("{e:?}"))?;
            let shown = d.transport().inner().frames().ok_or_else(|| anyhow!("emulator holds no complete sequence"))?;
            let same = shown.len() == seq.frame_count()
                && shown
                    .iter()
                    .enumerate()
                    .all(|(j, s)| seq.levels(j) == Some(&s.levels[..]) && s.timing == seq.timing(j));
            stop_show(&mut d, &mut lasers).map_err(|e| anyhow!("{e:?}"))?;
            if !same {
                bail!("the emulator decoded different frames than were sent");
            }
            say_out!("emulated DLPC900: {} frames uploaded, decoded back identical", shown.len())?;
            finish_record(d.release().0, capture)?;
        }
        DeviceKind::Dlpc900 => {
            let usb = rph_hal::transport::usb::UsbTransport::new().map_err(|e| anyhow!("{e}"))?;
            let rec = recorder(usb, capture.as_ref())?;
            let scratch = vec![0u32; 2 * cfg.mirror_width() as usize];
            let mut d = Dlpc900::new(rec, scratch, cfg, Options::default()).map_err(|e| anyhow!("{e}"))?;
            let seq = quantise(&d, &set, args)?;
            let loaded = d.load(&seq);
            let started = if loaded.is_ok() { d.start().map_err(|e| anyhow!("{e}")) } else { Ok(()) };
            let frames = seq.frame_count();
            let (rec, _) = d.release();
            finish_record(rec, capture)?;
            loaded.map_err(|e| anyhow!("{e}"))?;
            started?;
            say_out!("DLPC900: {frames} frames loaded and started (lasers are gated by the controller's LED outputs)")?;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grid::Plane;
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
            force: false,
            controllers: ControllersArg::Single,
        };
        run(&args).unwrap();
        let capture = tmp.path().join("capture.txt");
        args.device = DeviceKind::Emulated;
        args.record = Some(capture.clone());
        run(&args).unwrap();
        // A dual-controller board: both halves uploaded, decoded back identical.
        args.controllers = ControllersArg::Dual;
        let e = run(&args).unwrap_err();
        assert!(format!("{e:#}").contains("--force"), "{e:#}");
        args.force = true;
        run(&args).unwrap();
        args.controllers = ControllersArg::Single;
        run(&args).unwrap();
        let text = std::fs::read_to_string(&capture).unwrap();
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
