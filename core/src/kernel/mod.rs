//! C-RSD kernels: compact K x K complex kernels that approximate one band-limited ASM step.
//!
//! The transfer function of a gap `z` is `H = exp(i 2 pi z / lambda sqrt(1 - (lambda fx)^2 - (lambda fy)^2))`
//! (zero outside the propagating circle), on the exact FFT frequencies of the pixel grid; the carrier
//! `exp(i 2 pi z / lambda)` is kept (reduced mod 2 pi in f64), so a kernel's response is compared with H
//! itself. The phase is evaluated as `(kz mod 2 pi) - kz s^2 / (1 + sqrt(1 - s^2))` (no cancellation). The
//! Matsushima band limit is not applied: for gaps up to [`MAX_GAP_M`] on a pixel grid it lies far above
//! Nyquist (docs/DESIGN.md section 3).
//!
//! Designs ([`Design`], docs/DESIGN.md section 3, docs/KERNELS.md):
//! - [`Design::Crop`]: the centre K x K of the impulse response (the full-band least-squares kernel). Its
//!   gain exceeds 1 (1.03-1.06 at K = 5): it grows the field when chained.
//! - [`Design::CropBounded`]: full-band least squares with max |G| <= 1.
//! - [`Design::BandFit`]: least squares over the inner `band` of Nyquist (square |ux|, |uy| <= band f_N,
//!   default 0.8), max |G| <= 1. The accurate design.
//!
//! Each in 2-D (8-fold symmetric K x K) or separable (`g (x) g`, a 1-D K-tap `g` fitted to the 1-D transfer
//! function `exp(i kz (sqrt(1 - (lambda fx)^2) - 1))`, the carrier split as `exp(i kz / 2)` into each `g`).
//! The separable form drops the non-paraxial cross term of the square root, at most ~5e-4 rad per
//! 0.25 mm step at these pitches. The gain bound is enforced by iteratively reweighted least squares and
//! then, exactly, by a final scaling to max |G| = 1 on a dense grid ([`design::CHECK_GRID_2D`] points per
//! axis, or [`design::CHECK_GRID_1D`] for the separable `g`; there max |G| = max |g|^2). An optional scalar
//! renormalisation then sets the mean in-band |G|^2 to 1 (max |G| may then exceed 1 by a few 1e-3).
//!
//! Design runs once at start-up in f64 with fixed-size arrays (no allocation); [`KernelReport`] states
//! the energy kept, the max gain before and after quantising the taps to Q1.15, and the DC phase error.
//! [`format`] serialises kernels (documented in `docs/KERNELS.md`).

pub mod design;
mod error;
pub mod format;
#[cfg(test)]
mod tests;

use num_complex::Complex64;

pub use error::{FormatError, KernelError};

use crate::optics::{Colour, Optics};
use design::Propagation;

/// Kernel sizes that can be designed.
pub const SUPPORTED_K: [u32; 6] = [3, 5, 7, 9, 11, 13];
/// Largest kernel side.
pub const MAX_K: usize = 13;
/// Largest kernel half-width (K - 1) / 2.
pub const MAX_R: usize = (MAX_K - 1) / 2;
/// Distinct taps of an 8-fold symmetric kernel of side [`MAX_K`]: (r + 1)(r + 2) / 2.
pub const MAX_DISTINCT: usize = (MAX_R + 1) * (MAX_R + 2) / 2;
/// Longest gap a compact kernel is designed for, metres (a 13-tap kernel cannot follow a longer hop).
pub const MAX_GAP_M: f64 = 0.02;
/// Default passband of [`Design::BandFit`], as a fraction of Nyquist.
pub const DEFAULT_BAND: f64 = 0.8;
/// Largest |re| or |im| of a tap that a loaded kernel may have.
pub const MAX_TAP: f32 = 2.0;

/// How a kernel is fitted to the transfer function.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Design {
    /// Plain crop of the impulse response (unbounded gain).
    Crop,
    /// Full-band least squares constrained to max |G| <= 1.
    CropBounded,
    /// Least squares over the inner band, constrained to max |G| <= 1.
    BandFit,
}

impl Design {
    /// All designs.
    pub const ALL: [Design; 3] = [Design::Crop, Design::CropBounded, Design::BandFit];

    /// The code stored in the binary format.
    pub fn code(self) -> u8 {
        match self {
            Design::Crop => 0,
            Design::CropBounded => 1,
            Design::BandFit => 2,
        }
    }

    /// The design of a binary-format code.
    pub fn from_code(code: u8) -> Option<Design> {
        Design::ALL.into_iter().find(|d| d.code() == code)
    }

    /// Whether the design guarantees max |G| <= 1 (before renormalisation and quantisation).
    pub fn is_bounded(self) -> bool {
        !matches!(self, Design::Crop)
    }

    /// Short name for tables.
    pub fn name(self) -> &'static str {
        match self {
            Design::Crop => "crop",
            Design::CropBounded => "crop-bounded",
            Design::BandFit => "band-fit",
        }
    }
}

/// Everything a kernel is designed from.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct KernelSpec {
    /// Kernel side K, one of [`SUPPORTED_K`].
    pub k: u32,
    /// Fitting method.
    pub design: Design,
    /// Separable (`g (x) g`, two 1-D passes) or full 2-D.
    pub separable: bool,
    /// Band of interest as a fraction of Nyquist, in (0, 1]: the passband of [`Design::BandFit`], and the
    /// band of the renormalisation and of the reported in-band energy for every design.
    pub band: f64,
    /// Scale the kernel so that the mean in-band |G|^2 is 1.
    pub renormalise: bool,
    /// Propagation distance, metres, in [0, [`MAX_GAP_M`]].
    pub gap_m: f64,
    /// Wavelength, metres.
    pub wavelength_m: f64,
    /// Pixel pitch, metres.
    pub pitch_m: f64,
}

impl KernelSpec {
    /// The recommended kernel for one gap: separable band fit, K = 9, band 0.8, not renormalised. Chosen from
    /// `rph bench` (docs/ACCURACY.md, "The default"): averaged over T frames its focal stack is the closest to
    /// the exact pipeline's against the target, and its taps fit the i32 SIMD accumulator.
    pub fn recommended(gap_m: f64, wavelength_m: f64, pitch_m: f64) -> Self {
        KernelSpec {
            k: 9,
            design: Design::BandFit,
            separable: true,
            band: DEFAULT_BAND,
            renormalise: false,
            gap_m,
            wavelength_m,
            pitch_m,
        }
    }

    /// Checks every field; the same checks guard the binary loader.
    pub fn validate(&self) -> Result<(), KernelError> {
        if !SUPPORTED_K.contains(&self.k) {
            return Err(KernelError::UnsupportedSize(self.k));
        }
        if !(self.pitch_m.is_finite() && self.pitch_m > 0.0) {
            return Err(KernelError::BadPitch(self.pitch_m));
        }
        let l = self.wavelength_m;
        if !(l.is_finite() && l > 0.0 && l < 2.0 * self.pitch_m) {
            return Err(KernelError::BadWavelength(l));
        }
        if !(self.gap_m.is_finite() && self.gap_m >= 0.0 && self.gap_m <= MAX_GAP_M) {
            return Err(KernelError::BadGap(self.gap_m));
        }
        if !(self.band.is_finite() && self.band > 0.0 && self.band <= 1.0) {
            return Err(KernelError::BadBand(self.band));
        }
        Ok(())
    }
}

/// Quality figures of a kernel, all on the dense check grid.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct KernelReport {
    /// Mean |G|^2 over the band (energy kept per step for a white in-band spectrum; exact ASM: 1).
    pub energy_kept_band: f64,
    /// Mean |G|^2 over the whole Nyquist square (= sum of |tap|^2).
    pub energy_kept_full: f64,
    /// max |G| with the f64 taps.
    pub max_gain: f64,
    /// max |G| with the taps rounded to Q1.15 (what the fixed-point path applies).
    pub max_gain_q15: f64,
    /// arg(G(0) / H(0)), radians.
    pub dc_phase_error: f64,
    /// max |G - H| / |H| over the band.
    pub band_max_error: f64,
}

/// A designed (or loaded) kernel: 8-fold symmetric, stored as its distinct taps.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Kernel {
    spec: KernelSpec,
    /// Distinct 2-D taps `c[idx(p, q)]`, p >= q (for a separable kernel: g[p] g[q]).
    distinct: [Complex64; MAX_DISTINCT],
    /// Separable kernels: the 1-D taps g[0..=r] (carrier half included).
    g: [Complex64; MAX_R + 1],
}

/// Rounds a tap component to Q1.15 bits (nearest, saturating), through f32 as the file stores it.
pub fn q15_bits(v: f64) -> i16 {
    let x = libm::round((v as f32) as f64 * 32768.0);
    if x.is_nan() {
        0
    } else if x >= 32767.0 {
        32767
    } else if x <= -32768.0 {
        -32768
    } else {
        x as i16
    }
}

/// A Q1.15-quantised complex value back in f64.
fn q15_round(v: Complex64) -> Complex64 {
    Complex64::new(q15_bits(v.re) as f64 / 32768.0, q15_bits(v.im) as f64 / 32768.0)
}

impl Kernel {
    /// Designs a kernel. Never panics; invalid specs give a [`KernelError`].
    pub fn design(spec: &KernelSpec) -> Result<Kernel, KernelError> {
        spec.validate()?;
        let r = ((spec.k - 1) / 2) as usize;
        let prop = Propagation::new(spec.gap_m, spec.wavelength_m, spec.pitch_m);
        let zero = Complex64::new(0.0, 0.0);
        let mut kernel = Kernel { spec: *spec, distinct: [zero; MAX_DISTINCT], g: [zero; MAX_R + 1] };
        if spec.separable {
            let mut g = match spec.design {
                Design::Crop => design::crop1(&prop, r),
                Design::CropBounded => design::fit1(&prop, r, 1.0).ok_or(KernelError::Singular)?,
                Design::BandFit => design::fit1(&prop, r, spec.band).ok_or(KernelError::Singular)?,
            };
            if spec.design.is_bounded() {
                let (max, _, _) = design::stats1(&g, r, spec.band);
                if max > 1.0 {
                    g.iter_mut().for_each(|v| *v /= max);
                }
            }
            if spec.renormalise {
                let (_, eb, _) = design::stats1(&g, r, spec.band);
                if eb > 0.0 {
                    let s = 1.0 / libm::sqrt(eb);
                    g.iter_mut().for_each(|v| *v *= s);
                }
            }
            let half = Complex64::from_polar(1.0, 0.5 * prop.kz_mod);
            g.iter_mut().for_each(|v| *v *= half);
            kernel.set_separable(g);
        } else {
            let mut c = match spec.design {
                Design::Crop => design::crop2(&prop, r),
                Design::CropBounded => design::fit2(&prop, r, 1.0).ok_or(KernelError::Singular)?,
                Design::BandFit => design::fit2(&prop, r, spec.band).ok_or(KernelError::Singular)?,
            };
            if spec.design.is_bounded() {
                let s = design::stats2(&c, r, &prop, spec.band);
                if s.max_gain > 1.0 {
                    c.iter_mut().for_each(|v| *v /= s.max_gain);
                }
            }
            if spec.renormalise {
                let s = design::stats2(&c, r, &prop, spec.band);
                if s.band_energy > 0.0 {
                    let f = 1.0 / libm::sqrt(s.band_energy);
                    c.iter_mut().for_each(|v| *v *= f);
                }
            }
            kernel.distinct = c;
        }
        if spec.design.is_bounded() && !spec.renormalise {
            kernel.bound_after_quantisation();
        }
        Ok(kernel)
    }

    /// Shrinks a bounded kernel until max |G| <= 1 also holds with its taps rounded to Q1.15.
    fn bound_after_quantisation(&mut self) {
        for _ in 0..32 {
            let q = self.report().max_gain_q15;
            if q <= 1.0 {
                return;
            }
            let s = (1.0 - 2e-5) / q;
            if self.spec.separable {
                let mut g = self.g;
                let f = libm::sqrt(s);
                g.iter_mut().for_each(|v| *v *= f);
                self.set_separable(g);
            } else {
                self.distinct.iter_mut().for_each(|v| *v *= s);
            }
        }
    }

    /// A kernel for the gaps from layer `from` to layer `to` of `optics` (the sum of the `gap_before_m` of
    /// layers `from + 1 ..= to`): one step across empty layers. The design must be gain-constrained.
    /// `spec`'s gap, wavelength and pitch are replaced by those of `optics` and `colour`.
    pub fn merged(
        optics: &Optics,
        colour: Colour,
        from: u32,
        to: u32,
        spec: &KernelSpec,
    ) -> Result<Kernel, KernelError> {
        if !spec.design.is_bounded() {
            return Err(KernelError::UnboundedMerge);
        }
        if to <= from || to >= optics.layer_count() {
            return Err(KernelError::BadLayerRange { from, to });
        }
        let gap: f64 = (from + 1..=to).filter_map(|i| optics.layer(i)).map(|l| l.gap_before_m).sum();
        let spec = KernelSpec { gap_m: gap, wavelength_m: optics.wavelength(colour), pitch_m: optics.pitch(), ..*spec };
        Kernel::design(&spec)
    }

    /// Builds a kernel from separable 1-D taps `g[0..=r]` (the loader's path).
    fn set_separable(&mut self, g: [Complex64; MAX_R + 1]) {
        let r = self.r();
        self.g = g;
        for p in 0..=r {
            for q in 0..=p {
                self.distinct[design::idx(p, q)] = g[p] * g[q];
            }
        }
    }

    /// Assembles a kernel from a validated spec and taps (used by [`format`]).
    pub(crate) fn from_parts(
        spec: KernelSpec,
        distinct: [Complex64; MAX_DISTINCT],
        g: Option<[Complex64; MAX_R + 1]>,
    ) -> Kernel {
        let zero = Complex64::new(0.0, 0.0);
        let mut k = Kernel { spec, distinct, g: [zero; MAX_R + 1] };
        if let Some(g) = g {
            k.set_separable(g);
        }
        k
    }

    /// What the kernel was designed from.
    pub fn spec(&self) -> &KernelSpec {
        &self.spec
    }

    /// Kernel side K.
    pub fn k(&self) -> usize {
        self.spec.k as usize
    }

    /// Half-width (K - 1) / 2.
    pub fn r(&self) -> usize {
        (self.k().saturating_sub(1)) / 2
    }

    /// Whether the kernel is `g (x) g`.
    pub fn is_separable(&self) -> bool {
        self.spec.separable
    }

    /// The tap at offset (dx, dy) from the centre, each in -r..=r (zero outside).
    pub fn tap(&self, dx: i32, dy: i32) -> Complex64 {
        let (a, b) = (dx.unsigned_abs() as usize, dy.unsigned_abs() as usize);
        if a > self.r() || b > self.r() {
            return Complex64::new(0.0, 0.0);
        }
        self.distinct[design::idx(a.max(b), a.min(b))]
    }

    /// The 1-D tap at offset `d` in -r..=r of a separable kernel (`None` for a 2-D kernel).
    pub fn tap_1d(&self, d: i32) -> Option<Complex64> {
        if !self.spec.separable {
            return None;
        }
        let a = d.unsigned_abs() as usize;
        Some(if a > self.r() { Complex64::new(0.0, 0.0) } else { self.g[a] })
    }

    /// The kernel's frequency response at `(fx, fy)` given as fractions of Nyquist (u = f / f_N):
    /// `G = sum taps(n) exp(-i pi (ux nx + uy ny))`.
    pub fn response(&self, ux: f64, uy: f64) -> Complex64 {
        design::response2(&self.distinct, self.r(), ux, uy)
    }

    /// The same kernel with every tap rounded to Q1.15 (for a separable kernel: the 1-D taps, as the
    /// separable fixed-point path applies them).
    pub fn quantised(&self) -> Kernel {
        let mut k = *self;
        if self.spec.separable {
            let mut g = self.g;
            g.iter_mut().for_each(|v| *v = q15_round(*v));
            k.set_separable(g);
        } else {
            k.distinct.iter_mut().for_each(|v| *v = q15_round(*v));
        }
        k
    }

    /// Energy kept, max gain (f64 and Q1.15 taps), DC phase error and in-band error, on the check grid.
    pub fn report(&self) -> KernelReport {
        let prop = Propagation::new(self.spec.gap_m, self.spec.wavelength_m, self.spec.pitch_m);
        let r = self.r();
        let q = self.quantised();
        let (s, max_q) = if self.spec.separable {
            let (m, _, _) = design::stats1(&self.g, r, self.spec.band);
            let (mq, _, _) = design::stats1(&q.g, r, self.spec.band);
            let mut s = design::stats2(&self.distinct, r, &prop, self.spec.band);
            s.max_gain = m * m;
            (s, mq * mq)
        } else {
            let s = design::stats2(&self.distinct, r, &prop, self.spec.band);
            (s, design::stats2(&q.distinct, r, &prop, self.spec.band).max_gain)
        };
        let g0 = self.response(0.0, 0.0);
        let h0 = prop.h2(0.0, 0.0);
        let d = g0 * h0.conj();
        KernelReport {
            energy_kept_band: s.band_energy,
            energy_kept_full: s.full_energy,
            max_gain: s.max_gain,
            max_gain_q15: max_q,
            dc_phase_error: libm::atan2(d.im, d.re),
            band_max_error: s.band_max_error,
        }
    }
}
