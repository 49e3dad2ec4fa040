//! Named board profiles (data, not code paths) and the placement of a hologram inside the PLM's frame.
//!
//! A [`Board`] is a name, a one-line summary and a [`PlmConfig`] (phase pixels of the whole PLM frame,
//! pitch, flip, design wavelength, one or two controllers). The driver and the emulator only ever see the
//! `PlmConfig`, so adding a board is adding a row to [`BOARDS`].
//!
//! Holograms are usually smaller than the PLM's frame (the engine's default is 1280 × 800; the DLP670S
//! board's PLM is 1358 × 800). [`Placed`] puts a sequence inside the frame at a [`Placement`] (centred by
//! default, offset configurable) and fills the border with one phase level (level 0 by default: zero
//! mirror displacement, the first entry of TI's displacement table). `no_std`, no allocation.

use crate::dlpc900::plm::{Controllers, PlmConfig};
use crate::error::ErrorKind;
use crate::slm::{FrameTiming, PhaseSequence};

/// A named board: the PLM frame it drives and how many DLPC900s drive it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Board {
    /// Name used on the command line (`rph show --board NAME`).
    pub name: &'static str,
    /// One line for `--help` and logs.
    pub summary: &'static str,
    /// Geometry and encoding of the whole PLM frame.
    pub plm: PlmConfig,
}

/// The paper's board: TI's DLP670S board (0.67-inch PLM), 1358 × 800 phase pixels (2716 × 1600 mirrors)
/// behind two DLPC900s, each taking a 1358 × 1600 half. Sources: TI e2e thread 1200221 (TI's GUI writes
/// 1358 × 1600 headers to a primary and a secondary controller on a DLP670S board), the plmctrl project
/// (1358 × 800 on the DLP670S board) and TI's PLM tools (width 1358). UNVERIFIED by us on hardware.
pub const DLP670S: Board = Board {
    name: "dlp670s",
    summary: "TI DLP670S board, 0.67-inch PLM, 1358 x 800 phase pixels (2716 x 1600 mirrors), two controllers",
    plm: PlmConfig { width: 1358, controllers: Controllers::Dual, ..PlmConfig::P67 },
};

/// The 0.67-inch PLM as TI's `ti-plm` database and Stanford's prototype describe it: 1280 × 800 phase
/// pixels (2560 × 1600 mirrors) behind one controller. rph-hal's default before the DLP670S profile.
pub const P67_1280: Board = Board {
    name: "p67-1280",
    summary: "0.67-inch PLM as in TI's ti-plm database, 1280 x 800 phase pixels (2560 x 1600 mirrors), one controller",
    plm: PlmConfig::P67,
};

/// Every known board; the first is the default.
pub const BOARDS: [Board; 2] = [DLP670S, P67_1280];

/// The default board (the paper's: [`DLP670S`]).
pub const DEFAULT_BOARD: Board = BOARDS[0];

/// The board called `name` (exact, lower case).
pub fn by_name(name: &str) -> Option<&'static Board> {
    BOARDS.iter().find(|b| b.name == name)
}

/// Where a `width × height` hologram sits in the PLM's frame, and the level of every pixel outside it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Placement {
    /// Frame column of the hologram's column 0.
    pub x0: u16,
    /// Frame row of the hologram's row 0.
    pub y0: u16,
    /// Hologram width.
    pub width: u16,
    /// Hologram height.
    pub height: u16,
    /// Phase level (0..16) of every frame pixel outside the hologram.
    pub border_level: u8,
}

/// The level of the border unless asked otherwise: 0 (zero displacement).
pub const DEFAULT_BORDER_LEVEL: u8 = 0;

impl Placement {
    /// A `width × height` hologram at (`x0`, `y0`) of a `frame_width × frame_height` frame.
    /// `InvalidArgument` when it does not fit or the border level is not a 4-bit level.
    pub fn at(
        frame: (u16, u16),
        hologram: (u16, u16),
        offset: (u16, u16),
        border_level: u8,
    ) -> Result<Self, ErrorKind> {
        let fits = |o: u16, n: u16, f: u16| o as u32 + n as u32 <= f as u32;
        if hologram.0 == 0
            || hologram.1 == 0
            || !fits(offset.0, hologram.0, frame.0)
            || !fits(offset.1, hologram.1, frame.1)
            || border_level > 15
        {
            return Err(ErrorKind::InvalidArgument);
        }
        Ok(Self { x0: offset.0, y0: offset.1, width: hologram.0, height: hologram.1, border_level })
    }

    /// The hologram centred in the frame (rounded towards the top left when the margin is odd).
    pub fn centred(frame: (u16, u16), hologram: (u16, u16), border_level: u8) -> Result<Self, ErrorKind> {
        let off = (frame.0.saturating_sub(hologram.0) / 2, frame.1.saturating_sub(hologram.1) / 2);
        Self::at(frame, hologram, off, border_level)
    }

    /// Hologram pixel of frame pixel (`x`, `y`), or `None` on the border.
    #[inline]
    pub fn inner(&self, x: u16, y: u16) -> Option<(u16, u16)> {
        let (ix, iy) = (x.checked_sub(self.x0)?, y.checked_sub(self.y0)?);
        (ix < self.width && iy < self.height).then_some((ix, iy))
    }
}

/// A sequence of holograms placed in the PLM frame: the [`PhaseSequence`] a board's driver takes.
pub struct Placed<'a, S: ?Sized> {
    /// Where the holograms sit.
    pub placement: Placement,
    /// The holograms (`placement.width × placement.height`).
    pub seq: &'a S,
}

impl<'a, S: PhaseSequence + ?Sized> Placed<'a, S> {
    /// `seq` at `placement`.
    pub fn new(seq: &'a S, placement: Placement) -> Self {
        Self { placement, seq }
    }
}

impl<S: PhaseSequence + ?Sized> PhaseSequence for Placed<'_, S> {
    fn frame_count(&self) -> usize {
        self.seq.frame_count()
    }
    fn timing(&self, frame: usize) -> FrameTiming {
        self.seq.timing(frame)
    }
    fn level(&self, frame: usize, x: u16, y: u16) -> u8 {
        match self.placement.inner(x, y) {
            Some((ix, iy)) => self.seq.level(frame, ix, iy),
            None => self.placement.border_level,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::slm::{self, Colour};

    #[test]
    fn profiles_are_data_and_the_paper_board_is_the_default() {
        assert_eq!(DEFAULT_BOARD.name, "dlp670s");
        let p = DEFAULT_BOARD.plm;
        assert_eq!((p.width, p.height, p.controllers), (1358, 800, Controllers::Dual));
        // TI's GUI writes 1358 x 1600 headers to each controller (e2e 1200221).
        assert_eq!((p.controller_width(), p.mirror_height(), p.mirror_width()), (1358, 1600, 2716));
        let q = by_name("p67-1280").unwrap().plm;
        assert_eq!((q.width, q.height, q.controllers, q.controller_width()), (1280, 800, Controllers::Single, 2560));
        assert!(by_name("DLP670S").is_none() && by_name("").is_none());
        let names: std::vec::Vec<_> = BOARDS.iter().map(|b| b.name).collect();
        assert_eq!(names, ["dlp670s", "p67-1280"]);
    }

    #[test]
    fn centred_placement_and_border() {
        let p = Placement::centred((1358, 800), (1280, 800), 0).unwrap();
        assert_eq!((p.x0, p.y0), (39, 0));
        let p = Placement::centred((9, 6), (4, 3), 7).unwrap();
        assert_eq!((p.x0, p.y0), (2, 1));
        let ramp = slm::from_fn(
            2,
            |_| FrameTiming { colour: Colour::Green, exposure_us: 5, dark_us: 0 },
            |f, x, y| 1 + ((f + x as usize + 3 * y as usize) % 15) as u8,
        );
        let s = Placed::new(&ramp, p);
        for y in 0..6 {
            for x in 0..9 {
                let want = if (2..6).contains(&x) && (1..4).contains(&y) { ramp.level(1, x - 2, y - 1) } else { 7 };
                assert_eq!(s.level(1, x, y), want, "({x}, {y})");
            }
        }
        assert_eq!(s.frame_count(), 2);
        // An explicit offset, the edges, and what does not fit.
        assert!(Placement::at((9, 6), (4, 3), (5, 3), 0).is_ok());
        assert_eq!(Placement::at((9, 6), (4, 3), (6, 0), 0), Err(ErrorKind::InvalidArgument));
        assert_eq!(Placement::at((9, 6), (4, 3), (0, 4), 0), Err(ErrorKind::InvalidArgument));
        assert_eq!(Placement::centred((1280, 800), (1358, 800), 0), Err(ErrorKind::InvalidArgument));
        assert_eq!(Placement::centred((9, 6), (4, 3), 16), Err(ErrorKind::InvalidArgument));
        assert_eq!(Placement::at((9, 6), (0, 3), (0, 0), 0), Err(ErrorKind::InvalidArgument));
        assert_eq!(Placement::at((u16::MAX, 6), (4, 3), (u16::MAX - 1, 0), 0), Err(ErrorKind::InvalidArgument));
    }
}
