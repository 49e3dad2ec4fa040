//! The band-limited ASM transfer function on an FFT grid, evaluated in f64 and stored as f32.

use crate::error::LengthError;
use core::f64::consts::{PI, TAU};

use num_complex::Complex32;

use super::LongHopError;

// The pure f64 pieces of the definition below are public so that the host's f64 reference evaluates the
// very same formulas (it differs in its FFT, its f64 output and its own cosine, not in the definition).

/// Raised-cosine weight of a frequency magnitude `f` for a band edge `edge` and taper fraction `taper`:
/// 1 up to `(1 - taper) edge`, falling to 0 at `edge`, 0 beyond. `cos` is the caller's cosine (libm's in
/// the engine, std's in the host's reference), so each keeps its own rounding of the one formula.
#[inline(always)]
pub fn edge_weight(f: f64, edge: f64, taper: f64, cos: impl Fn(f64) -> f64) -> f64 {
    if f > edge {
        0.0
    } else if taper <= 0.0 || f <= (1.0 - taper) * edge {
        1.0
    } else {
        let u = (f - (1.0 - taper) * edge) / (taper * edge);
        0.5 * (1.0 + cos(PI * u))
    }
}

/// Matsushima & Shimobaba's band limit for a grid of physical side `length`:
/// `1 / (lambda sqrt((2 z / L)^2 + 1))`, cycles per metre.
pub fn band_limit(wavelength: f64, z: f64, length: f64) -> f64 {
    let r = 2.0 * z / length;
    1.0 / (wavelength * libm::sqrt(r * r + 1.0))
}

/// One angular-spectrum propagation: the sample pitch and the wavelength (metres; from a validated
/// [`crate::optics::Optics`]), the distance `z` (metres, negative: backwards) and the raised-cosine
/// band-edge taper, a fraction of the band in [0, 1] (0: hard edge). What [`Transfer`] and the host's f64
/// reference take to define H.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Propagation {
    /// Sample pitch, metres.
    pub pitch: f64,
    /// Wavelength, metres.
    pub wavelength: f64,
    /// Distance, metres (negative: backwards).
    pub z: f64,
    /// Band-edge taper fraction in [0, 1].
    pub taper: f64,
}

impl Propagation {
    /// The band edges (x, y) of a `width` x `height` grid, cycles per metre: per axis the nearer of Nyquist
    /// and the [`band_limit`] of that side.
    pub fn band_edges(&self, width: usize, height: usize) -> (f64, f64) {
        let nyquist = 1.0 / (2.0 * self.pitch);
        let edge = |n: usize| nyquist.min(band_limit(self.wavelength, self.z, n as f64 * self.pitch));
        (edge(width), edge(height))
    }

    /// `kz = 2 pi z / lambda` and `kz mod 2 pi`, the two constants of [`asm_phase`].
    pub fn wavenumber_z(&self) -> (f64, f64) {
        let kz = TAU * self.z / self.wavelength;
        (kz, kz % TAU)
    }
}

/// The phase of H at `s2 = (lambda fx)^2 + (lambda fy)^2 < 1`: `(kz mod 2 pi) - kz s^2 / (1 + sqrt(1 - s^2))`,
/// equal to `kz sqrt(1 - s^2)` modulo 2 pi but free of the cancellation of `sqrt(1 - s^2) - 1`.
#[inline(always)]
pub fn asm_phase((kz, kz_mod): (f64, f64), s2: f64) -> f64 {
    kz_mod - kz * s2 / (1.0 + libm::sqrt(1.0 - s2))
}

/// `H(fx, fy) = exp(i 2 pi z / lambda * sqrt(1 - (lambda fx)^2 - (lambda fy)^2))` on a `width` x `height`
/// FFT grid (FFT order, numpy's `fftfreq`), 0 outside the propagating circle, times the Matsushima band
/// limit of the grid (per axis) and a raised-cosine taper over the outer `taper` of the band (per axis
/// towards the nearer of Nyquist and the band limit, and radially towards the circle). This is the host's
/// `transfer_function` definition.
///
/// The phase is `(kz mod 2 pi) - kz s^2 / (1 + sqrt(1 - s^2))`, all in f64 (free of the cancellation of
/// `sqrt(1 - s^2) - 1`: the naive f32 form is 0.15 rad off at 100 mm), then rounded to f32 once.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Transfer {
    width: usize,
    height: usize,
    p: Propagation,
    edge_x: f64,
    edge_y: f64,
    /// `kz = 2 pi z / lambda` and `kz mod 2 pi`, evaluated once instead of per bin.
    kz: f64,
    kz_mod: f64,
}

impl Transfer {
    /// The transfer function of a `width` x `height` grid for the propagation `p`; an error for a distance
    /// that is not finite or a taper outside [0, 1].
    pub fn new(width: usize, height: usize, p: Propagation) -> Result<Transfer, LongHopError> {
        if !p.z.is_finite() {
            return Err(LongHopError::Distance(p.z));
        }
        if !(0.0..=1.0).contains(&p.taper) {
            return Err(LongHopError::Taper(p.taper));
        }
        let (edge_x, edge_y) = p.band_edges(width, height);
        let (kz, kz_mod) = p.wavenumber_z();
        Ok(Transfer { width, height, p, edge_x, edge_y, kz, kz_mod })
    }

    /// Grid (width, height).
    pub fn grid(&self) -> (usize, usize) {
        (self.width, self.height)
    }

    /// True when the Matsushima band limit cuts below Nyquist on this grid (the chirp of H would alias).
    pub fn band_limit_binds(&self) -> bool {
        let nyquist = 1.0 / (2.0 * self.p.pitch);
        self.edge_x < nyquist || self.edge_y < nyquist
    }

    fn freq(k: usize, n: usize, pitch: f64) -> f64 {
        let k = if k < n.div_ceil(2) { k as f64 } else { k as f64 - n as f64 };
        k / (n as f64 * pitch)
    }

    /// H at FFT bin (x, y); 0 outside the grid.
    pub fn value(&self, x: usize, y: usize) -> Complex32 {
        match self.weight_phase(x, y) {
            Some((weight, phase)) => {
                let (s, c) = libm::sincos(phase);
                Complex32::new((weight * c) as f32, (weight * s) as f32)
            }
            None => Complex32::new(0.0, 0.0),
        }
    }

    /// H at FFT bin (x, y) as (weight, phase), f64: `H = weight exp(i phase)`; `None` where H is 0 (outside
    /// the grid, the band or the propagating circle). [`Transfer::value`] is this through `sincos`; a host
    /// with a faster `sincos` evaluates the same definition through it.
    pub fn weight_phase(&self, x: usize, y: usize) -> Option<(f64, f64)> {
        if x >= self.width || y >= self.height {
            return None;
        }
        let fx = Self::freq(x, self.width, self.p.pitch);
        let fy = Self::freq(y, self.height, self.p.pitch);
        let weight = edge_weight(libm::fabs(fx), self.edge_x, self.p.taper, libm::cos)
            * edge_weight(libm::fabs(fy), self.edge_y, self.p.taper, libm::cos);
        if weight == 0.0 {
            return None;
        }
        let (sx, sy) = (self.p.wavelength * fx, self.p.wavelength * fy);
        let s2 = sx * sx + sy * sy;
        if s2 >= 1.0 {
            return None; // evanescent
        }
        let weight = weight * edge_weight(libm::sqrt(s2), 1.0, self.p.taper, libm::cos);
        Some((weight, asm_phase((self.kz, self.kz_mod), s2)))
    }

    /// Writes H for the whole grid, row-major, into `out` (`width * height` samples): a table to reuse
    /// across tiles or frames instead of re-evaluating.
    pub fn fill(&self, out: &mut [Complex32]) -> Result<(), LongHopError> {
        let n = self.width * self.height;
        if out.len() != n {
            return Err(LongHopError::BufferLength(LengthError::exact("transfer table", n, out.len())));
        }
        if n == 0 {
            return Ok(());
        }
        // H depends on |fx|, |fy| only, and bin k and n - k have frequencies of exactly opposite sign (the
        // integer k - n is exact in f64), so one quadrant is evaluated and mirrored: the same bits as
        // `value` everywhere, a quarter of the sqrt/sincos calls.
        let (w, h) = (self.width, self.height);
        for y in 0..=h / 2 {
            let row = &mut out[y * w..(y + 1) * w];
            for (x, v) in row.iter_mut().enumerate().take(w / 2 + 1) {
                *v = self.value(x, y);
            }
            for x in w / 2 + 1..w {
                row[x] = row[w - x];
            }
        }
        for y in h / 2 + 1..h {
            let (top, rest) = out.split_at_mut(y * w);
            rest[..w].copy_from_slice(&top[(h - y) * w..(h - y + 1) * w]);
        }
        Ok(())
    }

    /// Multiplies a spectrum (row-major, this grid) by H: from `table` when given (a [`Transfer::fill`]
    /// output of this grid), else evaluated on the fly.
    pub fn apply(&self, spectrum: &mut [Complex32], table: Option<&[Complex32]>) -> Result<(), LongHopError> {
        let n = self.width * self.height;
        if spectrum.len() != n {
            return Err(LongHopError::BufferLength(LengthError::exact("spectrum", n, spectrum.len())));
        }
        match table {
            Some(t) if t.len() != n => {
                Err(LongHopError::BufferLength(LengthError::exact("transfer table", n, t.len())))
            }
            Some(t) => {
                for (v, h) in spectrum.iter_mut().zip(t) {
                    *v *= *h;
                }
                Ok(())
            }
            None => {
                for (y, row) in spectrum.chunks_exact_mut(self.width.max(1)).enumerate() {
                    for (x, v) in row.iter_mut().enumerate() {
                        *v *= self.value(x, y);
                    }
                }
                Ok(())
            }
        }
    }
}
