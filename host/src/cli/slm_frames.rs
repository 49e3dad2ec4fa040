//! What `rph show` and `rph stream` share on the way from holograms to SLM frames: the board and
//! placement flags, quantisation to the SLM's phase levels, the placement in the board's PLM frame and
//! the check that what an emulated controller decoded is what was sent. One place for each.

use anyhow::{Context, Result, anyhow, bail};
use rph_core::optics::{Colour as CoreColour, Optics};
use rph_hal::board::{self, Board, Placement};
use rph_hal::dlpc900::plm::{Controllers, PlmConfig};
use rph_hal::frames::FrameList;
use rph_hal::transport::emulator::ShownFrame;
use rph_hal::{Colour, FrameTiming, PhaseSequence};

use crate::io::holo_dir::HoloSet;

/// The largest exposure or dark time, microseconds: the DLPC900's pattern LUT holds 24-bit times.
pub const MAX_TIME_US: i64 = (1 << 24) - 1;

/// `--board`, `--controllers`, `--offset`, `--border-level`, `--output`: which board, where the holograms
/// sit in its PLM frame, and which monitor shows them under `--device video`.
#[derive(clap::Args, Debug, Clone)]
pub struct BoardArgs {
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
}

impl Default for BoardArgs {
    fn default() -> Self {
        BoardArgs { board: board::DEFAULT_BOARD, controllers: None, offset: None, border_level: 0, output: None }
    }
}

/// `--controllers`.
#[derive(clap::ValueEnum, Debug, Clone, Copy, PartialEq, Eq)]
pub enum ControllersArg {
    /// One DLPC900 takes the whole image.
    Single,
    /// Two DLPC900s, left and right halves.
    Dual,
}

pub(crate) fn parse_board(s: &str) -> std::result::Result<Board, String> {
    board::by_name(s).copied().ok_or_else(|| {
        let names: Vec<_> = board::BOARDS.iter().map(|b| b.name).collect();
        format!("unknown board {s:?}; known boards: {}", names.join(", "))
    })
}

pub(crate) fn parse_offset(s: &str) -> std::result::Result<(u16, u16), String> {
    let (x, y) = s.split_once(',').ok_or_else(|| format!("expected X,Y (phase pixels), got {s:?}"))?;
    let n = |v: &str| v.trim().parse::<u16>().map_err(|e| format!("{v:?} in --offset: {e}"));
    Ok((n(x)?, n(y)?))
}

impl BoardArgs {
    /// The board's PLM configuration, with `--controllers` if given; the optics' pixel pitch must be the
    /// board's.
    pub fn plm_config(&self, optics: &Optics) -> Result<PlmConfig> {
        let mut cfg = self.board.plm;
        if let Some(c) = self.controllers {
            cfg.controllers = match c {
                ControllersArg::Single => Controllers::Single,
                ControllersArg::Dual => Controllers::Dual,
            };
        }
        let pitch_nm = optics.pitch() * 1e9;
        if (pitch_nm - cfg.pitch_nm as f64).abs() > 0.5 {
            bail!(
                "the holograms were computed for a {pitch_nm:.1} nm pixel pitch; board {} has {} nm",
                self.board.name,
                cfg.pitch_nm
            );
        }
        Ok(cfg)
    }

    /// Where holograms of `optics`' size sit in the board's PLM frame (`--offset`, else centred) and the
    /// border level.
    pub fn placement(&self, optics: &Optics, cfg: &PlmConfig) -> Result<Placement> {
        let (w, h) = (
            u16::try_from(optics.width()).context("hologram width")?,
            u16::try_from(optics.height()).context("hologram height")?,
        );
        let frame = (cfg.width, cfg.height);
        let placed = match self.offset {
            Some(off) => Placement::at(frame, (w, h), off, self.border_level),
            None => Placement::centred(frame, (w, h), self.border_level),
        };
        placed.map_err(|_| {
            let at = self.offset.map_or("centred".to_string(), |(x, y)| format!("at {x},{y}"));
            anyhow!(
                "the {w} x {h} holograms do not fit {at} in board {}'s {} x {} PLM frame (or --border-level {} is not \
                 0..=15)",
                self.board.name,
                cfg.width,
                cfg.height,
                self.border_level
            )
        })
    }

    /// One line saying where the holograms sit.
    pub fn describe(&self, place: &Placement, cfg: &PlmConfig) -> String {
        format!(
            "board {}: {} x {} holograms at {},{} of the {} x {} PLM frame (border level {})",
            self.board.name, place.width, place.height, place.x0, place.y0, cfg.width, cfg.height, place.border_level
        )
    }
}

/// The hal's colour of a core colour.
pub fn hal_colour(c: CoreColour) -> Colour {
    match c {
        CoreColour::Red => Colour::Red,
        CoreColour::Green => Colour::Green,
        CoreColour::Blue => Colour::Blue,
    }
}

/// Exposure and dark time of every frame, microseconds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Times {
    /// Exposure.
    pub exposure_us: u32,
    /// Dark time after it.
    pub dark_us: u32,
}

/// A hologram set quantised to the SLM's levels (those of each wavelength given by `levels_at`),
/// colour-major (every frame of the first colour, then the next), at the holograms' own size (placed in
/// the PLM frame by [`BoardArgs::placement`]).
pub fn quantise_with(
    levels_at: impl Fn(u32) -> std::result::Result<rph_hal::PhaseLevels, rph_hal::ErrorKind>,
    set: &HoloSet,
    times: Times,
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
            let timing = FrameTiming { colour: hal_colour(c), exposure_us: times.exposure_us, dark_us: times.dark_us };
            q.push(timing, out).map_err(|e| anyhow!("frame of {w} x {h} levels: {e}"))?;
        }
    }
    Ok(q)
}

/// Whether the frames the emulator decoded are `seq` (frame size `w x h`), level for level and timing for
/// timing.
pub fn decoded_equal<Q: PhaseSequence + ?Sized>(shown: &[ShownFrame], seq: &Q, w: u16, h: u16) -> bool {
    shown.len() == seq.frame_count()
        && shown.iter().enumerate().all(|(j, s)| {
            s.timing == seq.timing(j)
                && s.levels.len() == w as usize * h as usize
                && (0..h).all(|y| (0..w).all(|x| s.levels[y as usize * w as usize + x as usize] == seq.level(j, x, y)))
        })
}

#[cfg(test)]
mod tests {
    use super::*;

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
}
