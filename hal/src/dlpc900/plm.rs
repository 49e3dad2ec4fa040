//! TI phase light modulator (PLM) encoding: a 4-bit phase level becomes a 4-bit electrode code
//! spread over a 2 × 2 block of binary memory cells, so one phase frame is one bit-plane at twice
//! the resolution. Tables from TI's own `ti-plm` package (`p67.json`), cross-checked against two
//! independent implementations (hal-notes §2.2).

use super::erle::Image24;
use super::planes::PLANES;
use crate::slm::{Geometry, MAX_LEVELS, PhaseLevels, PhaseSequence};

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

/// Mirror displacement of each state as a fraction of the largest (TI p67 `displacement_ratios`).
/// Devices differ: calibrate before trusting these.
pub const DISPLACEMENT_RATIOS: [f32; 16] = [
    0.0, 0.0126, 0.0259, 0.0495, 0.071, 0.0878, 0.1382, 0.2153, 0.3274, 0.361, 0.4204, 0.5046, 0.5916, 0.673, 0.8254,
    1.0,
];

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
}

impl Default for PlmConfig {
    fn default() -> Self {
        Self::P67
    }
}

impl PlmConfig {
    /// TI 0.67" PLM as in TI's database: 1280 × 800 at 10.8 µm.
    pub const P67: PlmConfig =
        PlmConfig { width: 1280, height: 800, pitch_nm: 10_800, flip_horizontal: true, design_wavelength_nm: 636.4 };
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

    /// Phase of each state at `wavelength_nm` (phase = 4π d / λ, so it scales with 1/λ).
    pub fn phase_levels(&self, wavelength_nm: u32) -> PhaseLevels {
        let scale = if wavelength_nm == 0 { 0.0 } else { self.design_wavelength_nm / wavelength_nm as f32 };
        let mut radians = [0.0f32; MAX_LEVELS];
        for (r, d) in radians.iter_mut().zip(DISPLACEMENT_RATIOS) {
            *r = d * (15.0 / 16.0) * core::f32::consts::TAU * scale;
        }
        PhaseLevels { count: 16, radians }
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

/// Up to 24 consecutive frames of a sequence as one 24-bit mirror image: frame
/// `first + b` is plane b.
pub struct PlmImage<'a, S: ?Sized> {
    /// Geometry and flip.
    pub config: PlmConfig,
    /// The frames.
    pub seq: &'a S,
    /// First frame in this image.
    pub first: usize,
    /// Frames in this image (at most 24).
    pub count: usize,
}

impl<S: PhaseSequence + ?Sized> Image24 for PlmImage<'_, S> {
    fn width(&self) -> u16 {
        self.config.mirror_width()
    }
    fn height(&self) -> u16 {
        self.config.mirror_height()
    }
    fn row(&self, my: u16, out: &mut [u32]) {
        out.fill(0);
        let y = my / 2;
        let sub = (my & 1) as usize;
        for x in 0..self.config.width {
            let (mut left, mut right) = (0u32, 0u32);
            for b in 0..self.count.min(PLANES) {
                let (l, r) = PlmConfig::cells(self.seq.level(self.first + b, x, y), sub);
                left |= (l as u32) << b;
                right |= (r as u32) << b;
            }
            if let Some(o) = out.get_mut(self.config.column(x, 0)) {
                *o = left;
            }
            if let Some(o) = out.get_mut(self.config.column(x, 1)) {
                *o = right;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::slm::{Colour, FrameTiming};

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

    struct Seq;
    impl PhaseSequence for Seq {
        fn frame_count(&self) -> usize {
            24
        }
        fn timing(&self, _: usize) -> FrameTiming {
            FrameTiming { colour: Colour::Red, exposure_us: 100, dark_us: 0 }
        }
        fn level(&self, f: usize, x: u16, y: u16) -> u8 {
            ((f * 7 + x as usize * 3 + y as usize * 5) % 16) as u8
        }
    }

    #[test]
    fn image_round_trips_through_level_at_with_and_without_flip() {
        for flip in [false, true] {
            let cfg = PlmConfig { width: 6, height: 3, flip_horizontal: flip, ..PlmConfig::P67 };
            let seq = Seq;
            let img = PlmImage { config: cfg, seq: &seq, first: 0, count: 24 };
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
    fn phase_levels_scale_with_wavelength() {
        let cfg = PlmConfig::P67;
        let at_design = cfg.phase_levels(636);
        assert!((at_design.radians[15] - 15.0 / 16.0 * core::f32::consts::TAU).abs() < 0.01);
        assert!(cfg.phase_levels(450).radians[15] > core::f32::consts::TAU);
        assert_eq!(PlmConfig::P67_1358.mirror_width(), 2716);
    }
}
