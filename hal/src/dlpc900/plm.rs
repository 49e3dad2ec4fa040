//! TI phase light modulator (PLM) encoding: a 4-bit phase level becomes a 4-bit electrode code
//! spread over a 2 × 2 block of binary memory cells, so one phase frame is one bit-plane at twice
//! the resolution. Tables from TI's own `ti-plm` package (`p67.json`), cross-checked against two
//! independent implementations (docs/HAL.md).

use super::erle::Image24;
use super::planes::PLANES;
use crate::error::ErrorKind;
use crate::slm::{Geometry, PhaseLevels, PhaseSequence};

/// State (phase level, ascending phase) → electrode code (TI p67 `memory_lut`).
pub const MEMORY_LUT: [u8; 16] = [3, 2, 1, 7, 0, 6, 5, 4, 11, 10, 9, 8, 15, 14, 13, 12];

/// Electrode code → state (the inverse of [`MEMORY_LUT`]).
pub const STATE_OF_CODE: [u8; 16] = {
    let mut inv = [0u8; 16];
    let mut s = 0;
    while s < 16 {
        inv[MEMORY_LUT[s] as usize] = s as u8;
        s += 1;
    }
    inv
};

/// Which code bit sits in each cell of the 2 × 2 block, `[row][column]` before the flip
/// (TI p67 `electrode_layout [[1, 3], [0, 2]]`).
pub const ELECTRODE_LAYOUT: [[u8; 2]; 2] = [[1, 3], [0, 2]];

/// Mirror displacement of each state as a fraction of the largest (TI p67 `displacement_ratios`): the
/// core's table, so the engine and the device agree. Devices differ: calibrate before trusting these.
pub use rph_core::quantise::TI_PLM_FRACTIONS as DISPLACEMENT_RATIOS;

/// How many DLPC900s drive the DMD behind the PLM. A dual-controller board splits every image into a left
/// half (primary controller, 0x1A2A/0x1A2B) and a right half (secondary, 0x1A2C/0x1A2D), each with its own
/// header (width = half the mirror width) and compressed on its own (TI's guide, 0x1A2B; docs/HAL.md).
/// Which one a PLM board is has not been checked on hardware: single is the default.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Controllers {
    /// One controller takes the whole image.
    #[default]
    Single,
    /// Two controllers, left and right halves.
    Dual,
}

impl Controllers {
    /// Number of controllers (1 or 2).
    pub fn count(self) -> u16 {
        match self {
            Controllers::Single => 1,
            Controllers::Dual => 2,
        }
    }
}

/// PLM geometry and encoding options.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlmConfig {
    /// Phase pixels per row (1280 in TI's database; 1358 on some EVMs).
    pub width: u16,
    /// Rows (800).
    pub height: u16,
    /// Pixel pitch, nm (10 800).
    pub pitch_nm: u32,
    /// Mirror the memory bitmap left-right (TI p67 `data_flip (0, 1)`).
    pub flip_horizontal: bool,
    /// Wavelength at which the top level is 15/16 of a wave. UNVERIFIED: TI does not publish it;
    /// 636.4 nm is the only public hint (Stanford's scaling).
    pub design_wavelength_nm: f32,
    /// One controller or two (left and right halves).
    pub controllers: Controllers,
}

impl Default for PlmConfig {
    fn default() -> Self {
        Self::P67
    }
}

impl PlmConfig {
    /// TI 0.67" PLM as in TI's database: 1280 × 800 at 10.8 µm.
    pub const P67: PlmConfig = PlmConfig {
        width: 1280,
        height: 800,
        pitch_nm: 10_800,
        flip_horizontal: true,
        design_wavelength_nm: 636.4,
        controllers: Controllers::Single,
    };
    /// The 1358-wide array reported by two PLM labs.
    pub const P67_1358: PlmConfig = PlmConfig { width: 1358, ..Self::P67 };

    /// Memory cells per row (2 × width).
    pub fn mirror_width(&self) -> u16 {
        self.width.saturating_mul(2)
    }
    /// Memory rows (2 × height).
    pub fn mirror_height(&self) -> u16 {
        self.height.saturating_mul(2)
    }
    /// Geometry in phase pixels.
    pub fn geometry(&self) -> Geometry {
        Geometry { width: self.width, height: self.height, pitch_nm: self.pitch_nm }
    }

    /// Memory columns each controller takes (the whole row, or half of it on a dual board).
    pub fn controller_width(&self) -> u16 {
        self.mirror_width() / self.controllers.count()
    }

    /// Phase of each state at `wavelength_nm`: [`PhaseLevels::ti_plm`] (phase = 4π d / λ, so it scales
    /// with 1/λ) with this configuration's design wavelength. `InvalidArgument` for 0 nm or a design
    /// wavelength that is not a positive number.
    pub fn phase_levels(&self, wavelength_nm: u32) -> Result<PhaseLevels, ErrorKind> {
        if wavelength_nm == 0 {
            return Err(ErrorKind::InvalidArgument);
        }
        PhaseLevels::ti_plm(wavelength_nm as f64 * 1e-9, self.design_wavelength_nm as f64 * 1e-9)
            .map_err(|_| ErrorKind::InvalidArgument)
    }

    /// Memory column of cell `cell` (0 or 1) of phase column `x`, after the flip.
    #[inline]
    fn column(&self, x: u16, cell: u16) -> usize {
        let c = 2 * x as usize + cell as usize;
        if self.flip_horizontal { self.mirror_width() as usize - 1 - c } else { c }
    }

    /// The two cells of memory row `sub` (0 top, 1 bottom) for `level`: (left, right) bits.
    #[inline]
    pub fn cells(level: u8, sub: usize) -> (bool, bool) {
        let code = MEMORY_LUT[(level & 0x0F) as usize];
        let [l, r] = ELECTRODE_LAYOUT[sub & 1];
        ((code >> l) & 1 != 0, (code >> r) & 1 != 0)
    }

    /// Read back the level at phase pixel (`x`, `y`) from plane `plane` of a mirror image
    /// (row-major, mirror_width × mirror_height words). `None` when out of range.
    pub fn level_at(&self, pixels: &[u32], plane: usize, x: u16, y: u16) -> Option<u8> {
        if x >= self.width || y >= self.height || plane >= PLANES {
            return None;
        }
        let mw = self.mirror_width() as usize;
        let mut code = 0u8;
        for (sub, layout) in ELECTRODE_LAYOUT.iter().enumerate() {
            let row = (2 * y as usize + sub) * mw;
            for (cell, &bit) in layout.iter().enumerate() {
                let w = *pixels.get(row + self.column(x, cell as u16))?;
                code |= (((w >> plane) & 1) as u8) << bit;
            }
        }
        Some(STATE_OF_CODE[code as usize])
    }
}

/// Up to 24 consecutive frames of a sequence as one 24-bit mirror image (frame `first + b` is plane b), or
/// the part of it one controller takes: mirror columns `column0 .. column0 + columns`.
pub struct PlmImage<'a, S: ?Sized> {
    /// Geometry and flip.
    pub config: PlmConfig,
    /// The frames.
    pub seq: &'a S,
    /// First frame in this image.
    pub first: usize,
    /// Frames in this image (at most 24).
    pub count: usize,
    /// First mirror column of this part (0 for the whole image or the left half).
    pub column0: u16,
    /// Mirror columns in this part (`mirror_width` for the whole image).
    pub columns: u16,
}

impl<'a, S: ?Sized> PlmImage<'a, S> {
    /// The whole image.
    pub fn whole(config: PlmConfig, seq: &'a S, first: usize, count: usize) -> Self {
        PlmImage { config, seq, first, count, column0: 0, columns: config.mirror_width() }
    }

    /// The part controller `controller` takes (0 primary = left, 1 secondary = right) under
    /// `config.controllers`; the whole image on a single-controller board.
    pub fn for_controller(config: PlmConfig, seq: &'a S, first: usize, count: usize, controller: u16) -> Self {
        let columns = config.controller_width();
        PlmImage { config, seq, first, count, column0: controller.saturating_mul(columns), columns }
    }
}

impl<S: PhaseSequence + ?Sized> Image24 for PlmImage<'_, S> {
    fn width(&self) -> u16 {
        self.columns
    }
    fn height(&self) -> u16 {
        self.config.mirror_height()
    }
    fn row(&self, my: u16, out: &mut [u32]) {
        out.fill(0);
        let y = my / 2;
        let sub = (my & 1) as usize;
        let (c0, c1) = (self.column0 as usize, self.column0 as usize + self.columns as usize);
        for x in 0..self.config.width {
            let (lc, rc) = (self.config.column(x, 0), self.config.column(x, 1));
            if !(c0..c1).contains(&lc) && !(c0..c1).contains(&rc) {
                continue;
            }
            let (mut left, mut right) = (0u32, 0u32);
            for b in 0..self.count.min(PLANES) {
                let (l, r) = PlmConfig::cells(self.seq.level(self.first + b, x, y), sub);
                left |= (l as u32) << b;
                right |= (r as u32) << b;
            }
            for (c, w) in [(lc, left), (rc, right)] {
                if let Some(o) = c.checked_sub(c0).filter(|_| c < c1).and_then(|i| out.get_mut(i)) {
                    *o = w;
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::slm::{self, Colour, FrameTiming};

    #[test]
    fn lut_is_a_permutation_and_matches_stanford_inverse() {
        // Stanford's `idx_order` (code → state) is the inverse table.
        assert_eq!(STATE_OF_CODE, [4, 2, 1, 0, 7, 6, 5, 3, 11, 10, 9, 8, 15, 14, 13, 12]);
    }

    #[test]
    fn level_to_block_layout() {
        // State 0 → code 3 = bits 0 and 1: top-left (bit 1) and bottom-left (bit 0) set.
        assert_eq!(PlmConfig::cells(0, 0), (true, false));
        assert_eq!(PlmConfig::cells(0, 1), (true, false));
        // State 12 → code 15: all four.
        assert_eq!(PlmConfig::cells(12, 0), (true, true));
        // State 4 → code 0: none.
        assert_eq!(PlmConfig::cells(4, 1), (false, false));
        // State 8 → code 11 = bits 0, 1, 3: top both, bottom-left only.
        assert_eq!(PlmConfig::cells(8, 0), (true, true));
        assert_eq!(PlmConfig::cells(8, 1), (true, false));
    }

    /// 24 red frames of 16 levels.
    fn seq() -> impl PhaseSequence {
        slm::from_fn(
            24,
            |_| FrameTiming { colour: Colour::Red, exposure_us: 100, dark_us: 0 },
            |f, x, y| ((f * 7 + x as usize * 3 + y as usize * 5) % 16) as u8,
        )
    }

    #[test]
    fn image_round_trips_through_level_at_with_and_without_flip() {
        for flip in [false, true] {
            let cfg = PlmConfig { width: 6, height: 3, flip_horizontal: flip, ..PlmConfig::P67 };
            let seq = seq();
            let img = PlmImage::whole(cfg, &seq, 0, 24);
            let mw = cfg.mirror_width() as usize;
            let mut px = std::vec![0u32; mw * cfg.mirror_height() as usize];
            for my in 0..cfg.mirror_height() {
                img.row(my, &mut px[my as usize * mw..(my as usize + 1) * mw]);
            }
            for f in 0..24 {
                for y in 0..3 {
                    for x in 0..6 {
                        assert_eq!(cfg.level_at(&px, f, x, y), Some(seq.level(f, x, y)));
                    }
                }
            }
            // With the flip, phase column 0 lands at the right edge.
            let unflipped = PlmConfig { flip_horizontal: false, ..cfg };
            if flip {
                assert_eq!(cfg.column(0, 0), mw - 1);
            } else {
                assert_eq!(unflipped.column(0, 0), 0);
            }
            assert_eq!(cfg.level_at(&px, 0, 6, 0), None);
        }
    }

    #[test]
    fn controller_halves_side_by_side_are_the_whole_image() {
        for (width, flip) in [(6u16, false), (6, true), (7, true), (1, false)] {
            let cfg =
                PlmConfig { width, height: 2, flip_horizontal: flip, controllers: Controllers::Dual, ..PlmConfig::P67 };
            let seq = seq();
            let whole = PlmImage::whole(cfg, &seq, 0, 24);
            let (left, right) =
                (PlmImage::for_controller(cfg, &seq, 0, 24, 0), PlmImage::for_controller(cfg, &seq, 0, 24, 1));
            let (mw, half) = (cfg.mirror_width() as usize, cfg.controller_width() as usize);
            assert_eq!((half * 2, left.width() as usize, right.width() as usize), (mw, half, half));
            for my in 0..cfg.mirror_height() {
                let mut full = std::vec![0u32; mw];
                let mut parts = std::vec![0u32; mw];
                whole.row(my, &mut full);
                left.row(my, &mut parts[..half]);
                right.row(my, &mut parts[half..]);
                assert_eq!(parts, full, "width {width}, flip {flip}, row {my}");
            }
        }
        // A single-controller board: controller 0 takes everything.
        let seq = seq();
        let single = PlmImage::for_controller(PlmConfig::P67, &seq, 0, 24, 0);
        assert_eq!((single.column0, single.columns), (0, 2560));
    }

    #[test]
    fn phase_levels_scale_with_wavelength() {
        let cfg = PlmConfig::P67;
        // 636 nm against the 636.4 nm design: the top level is 15/16 of a wave, scaled by 636.4 / 636.
        let top = |nm| cfg.phase_levels(nm).unwrap().level(15).unwrap();
        let expected = 15.0 / 16.0 * core::f64::consts::TAU * 636.4 / 636.0;
        assert!((top(636) as f64 - expected).abs() < 1e-5);
        assert!(top(450) > core::f32::consts::TAU);
        assert_eq!(cfg.phase_levels(0), Err(ErrorKind::InvalidArgument));
        assert_eq!(PlmConfig::P67_1358.mirror_width(), 2716);
    }
}
