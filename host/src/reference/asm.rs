//! Band-limited angular spectrum propagation with linear-convolution padding and cached kernels.
//!
//! `propagate(u, z)` = crop(IFFT(H * FFT(pad(u)))) with the transfer function `H` of [`super::transfer`] on
//! the exact FFT grid of the padded field. The padded transform skips work that cannot matter: the forward
//! row FFTs run only on the rows that hold the field (the others are zero), and the inverse row FFTs only on
//! the rows that are cropped out. Transfer functions are cached per (padded size, pitch, wavelength,
//! distance, taper) up to a byte budget, oldest first out, so a focal stack or a pipeline with many
//! distances reuses them without holding gigabytes.

use std::collections::{HashMap, VecDeque};
use std::sync::{Arc, Mutex};

use num_complex::Complex64;
use rayon::prelude::*;
use rph_core::optics::{Colour, Optics};
use rustfft::FftDirection;

use super::error::ReferenceError;
use super::fft::{Fft2, fftfreq};
use super::padding::{PaddedGrid, Padding, spread_px};
use super::transfer::{Propagation, check_optics, check_size, transfer_function_on};
use crate::grid::Field;

/// Default byte budget of the transfer-function cache: 1 GiB (about 24 full-frame 660 nm kernels).
pub const DEFAULT_CACHE_BYTES: usize = 1 << 30;

/// How a propagation pads and shapes its band.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AsmOptions {
    /// Zero padding per side (default: the diffraction spread over the distance).
    pub padding: Padding,
    /// Raised-cosine band-edge taper, as a fraction of the band in [0, 1] (default 0: hard edge).
    pub taper: f64,
    /// An aperture in the angular spectrum (a pupil; default none).
    pub aperture: Option<SpectralAperture>,
}

impl Default for AsmOptions {
    fn default() -> Self {
        AsmOptions { padding: Padding::Spread, taper: 0.0, aperture: None }
    }
}

impl AsmOptions {
    /// Periodic propagation on the field's own grid (no padding), hard band edge.
    pub fn periodic() -> Self {
        AsmOptions { padding: Padding::Periodic, ..AsmOptions::default() }
    }
}

/// A circular aperture in the angular spectrum, cycles per metre: the eye's pupil seen through a
/// telecentric eyepiece (docs/DESIGN.md section 6). Frequencies with `(fx - centre_fx)^2 + (fy - centre_fy)^2 <=
/// radius^2` pass, the rest are blocked.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SpectralAperture {
    /// Centre, x frequency (cycles/m).
    pub centre_fx: f64,
    /// Centre, y frequency (cycles/m).
    pub centre_fy: f64,
    /// Radius (cycles/m).
    pub radius: f64,
}

impl SpectralAperture {
    /// True when the frequency (fx, fy) passes.
    pub fn passes(&self, fx: f64, fy: f64) -> bool {
        (fx - self.centre_fx).powi(2) + (fy - self.centre_fy).powi(2) <= self.radius * self.radius
    }
}

/// A cached transfer function: its grid and the bits of its pitch, wavelength, distance and taper.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
struct Key {
    width: usize,
    height: usize,
    propagation: [u64; 4],
}

#[derive(Default)]
struct Cache {
    map: HashMap<Key, Arc<Field>>,
    order: VecDeque<Key>,
    bytes: usize,
}

/// Propagates fields by the band-limited ASM; owns the FFT planner and the transfer-function cache.
/// Share one per process: it is `Sync`, and every method takes `&self`.
pub struct AsmPropagator {
    fft: Fft2,
    cache: Mutex<Cache>,
    cache_limit: usize,
}

impl Default for AsmPropagator {
    fn default() -> Self {
        AsmPropagator::new()
    }
}

impl std::fmt::Debug for AsmPropagator {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("AsmPropagator")
            .field("cached", &self.cached_transfer_functions())
            .field("cache_limit", &self.cache_limit)
            .finish()
    }
}

impl AsmPropagator {
    /// A propagator with an empty cache of [`DEFAULT_CACHE_BYTES`].
    pub fn new() -> Self {
        AsmPropagator::with_cache_limit(DEFAULT_CACHE_BYTES)
    }

    /// A propagator whose cache holds at most `bytes` of transfer functions (0 disables caching).
    pub fn with_cache_limit(bytes: usize) -> Self {
        AsmPropagator { fft: Fft2::new(), cache: Mutex::new(Cache::default()), cache_limit: bytes }
    }

    /// The FFT it uses (shared planner).
    pub fn fft(&self) -> &Fft2 {
        &self.fft
    }

    /// Number of transfer functions in the cache.
    pub fn cached_transfer_functions(&self) -> usize {
        self.lock().map.len()
    }

    /// Empties the cache.
    pub fn clear_cache(&self) {
        *self.lock() = Cache::default();
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, Cache> {
        // A poisoned cache only lost an insertion; its contents are still consistent.
        self.cache.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// The transfer function of a `width` x `height` FFT grid (FFT order, see
    /// [`super::transfer::transfer_function`]), from the cache when it is there.
    pub fn transfer(&self, width: usize, height: usize, p: &Propagation) -> Result<Arc<Field>, ReferenceError> {
        check_optics(p)?;
        check_size(width, height)?;
        let propagation = [p.pitch, p.wavelength, p.z, p.taper].map(f64::to_bits);
        let key = Key { width, height, propagation };
        if let Some(h) = self.lock().map.get(&key) {
            return Ok(Arc::clone(h));
        }
        // Built outside the lock: two threads may build the same kernel once each, which is harmless.
        let h = Arc::new(transfer_function_on(&fftfreq(width, p.pitch), &fftfreq(height, p.pitch), p));
        let bytes = width * height * std::mem::size_of::<Complex64>();
        if bytes <= self.cache_limit {
            let mut cache = self.lock();
            if !cache.map.contains_key(&key) {
                while cache.bytes + bytes > self.cache_limit {
                    let Some(old) = cache.order.pop_front() else { break };
                    if let Some(v) = cache.map.remove(&old) {
                        cache.bytes -= v.len() * std::mem::size_of::<Complex64>();
                    }
                }
                cache.map.insert(key, Arc::clone(&h));
                cache.order.push_back(key);
                cache.bytes += bytes;
            }
        }
        Ok(h)
    }

    /// Propagates `field` by `z` metres (negative: backwards) at a colour of `optics`; the output has the
    /// input's shape. [`Padding::Spread`] pads by `optics.spread_px(colour, z)`.
    pub fn propagate(
        &self,
        field: &Field,
        optics: &Optics,
        colour: Colour,
        z: f64,
        options: &AsmOptions,
    ) -> Result<Field, ReferenceError> {
        let spread = if z.is_finite() { optics.spread_px(colour, z) } else { 0.0 };
        self.run(field, &optics.propagation(colour, z, options.taper), spread, options)
    }

    /// Propagation from a raw pitch and wavelength (metres), for tests and the `rph propagate` command.
    /// [`Padding::Spread`] pads by [`spread_px`]`(pitch, wavelength, z)`.
    pub fn propagate_raw(
        &self,
        field: &Field,
        pitch: f64,
        wavelength: f64,
        z: f64,
        options: &AsmOptions,
    ) -> Result<Field, ReferenceError> {
        let p = Propagation { pitch, wavelength, z, taper: options.taper };
        check_optics(&p)?;
        self.run(field, &p, spread_px(pitch, wavelength, z), options)
    }

    fn run(&self, field: &Field, p: &Propagation, spread: f64, options: &AsmOptions) -> Result<Field, ReferenceError> {
        check_optics(p)?;
        let aperture = options.aperture.as_ref();
        if let Some(a) = aperture {
            for (name, v) in [("aperture centre fx", a.centre_fx), ("aperture centre fy", a.centre_fy)] {
                super::error::check(name, v, |_| true, "finite")?;
            }
            super::error::check("aperture radius", a.radius, |r| r >= 0.0, "finite and >= 0")?;
        }
        if field.is_empty() || (p.z == 0.0 && aperture.is_none()) {
            // Nothing to propagate, or zero distance: the identity (no evanescent decay over 0 m).
            return Ok(field.clone());
        }
        let pad = options.padding.per_side(spread)?;
        let periodic = options.padding == Padding::Periodic;
        let (w, h) = field.shape();
        let grid = PaddedGrid::new(w, h, pad, periodic)?;
        let kernel = self.transfer(grid.width, grid.height, p)?;
        self.apply(field, &grid, &kernel, p.pitch, aperture)
    }

    /// crop(IFFT(kernel * aperture * FFT(pad(field)))) on `grid`; `kernel` is `grid.width` x `grid.height`.
    pub(crate) fn apply(
        &self,
        field: &Field,
        grid: &PaddedGrid,
        kernel: &Field,
        pitch: f64,
        aperture: Option<&SpectralAperture>,
    ) -> Result<Field, ReferenceError> {
        let (w, h) = field.shape();
        let (pw, ph) = (grid.width, grid.height);
        super::error::check_shape(|| "transfer function".into(), kernel.shape(), (pw, ph))?;
        if grid.left + w > pw || grid.top + h > ph {
            return Err(ReferenceError::Shape { what: "padded grid".into(), got: (pw, ph), expected: (w, h) });
        }
        let mut buf = vec![Complex64::new(0.0, 0.0); pw * ph];
        for y in 0..h {
            let dst = (grid.top + y) * pw + grid.left;
            buf[dst..dst + w].copy_from_slice(field.row(y));
        }
        let field_rows = grid.top * pw..(grid.top + h) * pw;
        self.fft.rows(&mut buf[field_rows.clone()], pw, FftDirection::Forward);
        self.fft.columns(&mut buf, pw, ph, FftDirection::Forward);

        let scale = 1.0 / (pw * ph) as f64;
        let (fx, fy) = match aperture {
            Some(_) => (fftfreq(pw, pitch), fftfreq(ph, pitch)),
            None => (Vec::new(), Vec::new()),
        };
        buf.par_chunks_mut(pw).zip(kernel.data().par_chunks(pw)).enumerate().for_each(|(y, (row, hrow))| {
            for (x, (v, k)) in row.iter_mut().zip(hrow).enumerate() {
                let pass = aperture.is_none_or(|a| a.passes(fx[x], fy[y]));
                *v = if pass { *v * *k * scale } else { Complex64::new(0.0, 0.0) };
            }
        });

        self.fft.columns(&mut buf, pw, ph, FftDirection::Inverse);
        self.fft.rows(&mut buf[field_rows], pw, FftDirection::Inverse);
        let mut out = Vec::with_capacity(w * h);
        for y in 0..h {
            let src = (grid.top + y) * pw + grid.left;
            out.extend_from_slice(&buf[src..src + w]);
        }
        Ok(Field::from_vec(w, h, out)?)
    }
}

#[cfg(test)]
mod tests;
