//! The differentiable forward model of the core pipeline for one colour, in f64, and its reverse pass.
//!
//! Forward, per frame `t` (docs/DESIGN.md section 3, exactly the core's order and operators):
//! ```text
//! U = 0
//! for l in 0..L:  U = step_l(U) (l > 0, the core's gap kernel, zero outside the frame)
//!                 U = U (1 - a_l) + (s A_l + b) phasor(seed, c, t, l, x, y) a_l   (pixels with a_l > 0)
//! V = crop(IFFT(H_hop FFT(pad U)))      the engine's long hop grid (5-smooth) and the core's transfer table
//! p = V / |V|                           amplitude discard (p = 1 where V = 0, as `phase_of`)
//! W_j = crop(IFFT(H_j FFT(pad p)))      the viewer at focal plane j, on the same grid
//! I_j = mean_t |W_j|^2
//! ```
//! Reverse (Wirtinger: a real loss's gradient with respect to `z` is kept as `dL/dRe z + i dL/dIm z`): every
//! linear map passes the gradient through its adjoint (conjugate transfer, correlation with conjugate taps,
//! `(1 - a)` for compositing); `|W|^2` gives `2 W dL/dI`; discard gives
//! `i V / |V|^2 Im(conj(p) g_p)` (0 where `V = 0`); and `dL/ds = A Re(conj(phasor) a g_U)`, `dL/db` the same
//! without `A`. The composited field itself is never needed in reverse, so nothing per layer is stored.

use super::TrainError;
use crate::failed::Context;
use num_complex::{Complex, Complex64};
use rph_core::kernel::Kernel;
use rph_core::longhop::Transfer;
use rph_core::optics::{Colour, Optics};
use rph_core::phase::{PhasorTable, RandomPhase};

use super::fft::{PaddedFft, Real, to_grid};
use crate::reference::layered::{Taps, front_crsd, step};

/// One layer of a training scene at one colour: amplitude `sqrt(linear colour)` and alpha in [0, 1].
#[derive(Clone, Debug, PartialEq)]
pub struct LayerInput {
    /// Amplitude, `w * h`.
    pub amp: Vec<f64>,
    /// Alpha (coverage), `w * h`, clamped to [0, 1] as the core does.
    pub alpha: Vec<f64>,
}

/// A training sample at one colour: its layers (`None`: fully transparent) and the target intensity of
/// every focal plane of the model.
#[derive(Clone, Debug, PartialEq)]
pub struct Sample {
    /// Per layer.
    pub layers: Vec<Option<LayerInput>>,
    /// Per focal plane, linear intensity, `w * h`.
    pub targets: Vec<Vec<f64>>,
}

/// The scale and bias planes of one colour, `[(l * frames + t) * w * h + pixel]`.
#[derive(Clone, Debug, PartialEq)]
pub struct Params {
    /// Scale s.
    pub s: Vec<f64>,
    /// Bias b.
    pub b: Vec<f64>,
}

impl Params {
    /// The identity (s = 1, b = 0): plain amplitude discard.
    pub fn identity(layers: usize, frames: usize, pixels: usize) -> Params {
        let n = layers * frames * pixels;
        Params { s: vec![1.0; n], b: vec![0.0; n] }
    }

    /// Moves `self` a fraction `weight` of the way to `current` (one step of an exponential moving average).
    pub fn follow(&mut self, current: &Params, weight: f64) {
        follow(&mut self.s, &current.s, weight);
        follow(&mut self.b, &current.b, weight);
    }
}

/// Moves every value of `average` a fraction `weight` of the way to `current` (one step of an exponential
/// moving average; also the edge gain maps').
pub fn follow(average: &mut [f64], current: &[f64], weight: f64) {
    for (a, c) in average.iter_mut().zip(current) {
        *a += weight * (c - *a);
    }
}

/// The model of one colour: kernels, phasors, transfer tables; `T` is the float type of the FFT grids (f64
/// for the finite-difference tests, f32 for training: its rounding, ~1e-7 relative, is far below the
/// core's fixed-point error).
#[derive(Debug)]
pub struct ColourModel<T: Real> {
    /// Frame width.
    pub w: usize,
    /// Frame height.
    pub h: usize,
    /// Layers L.
    pub layers: usize,
    /// Frames T.
    pub frames: usize,
    taps: Vec<Taps>,
    adjoint_taps: Vec<Taps>,
    phasors: Vec<Vec<Complex64>>,
    fft: PaddedFft<T>,
    hop: Vec<Complex<T>>,
    /// Focal plane distances from the SLM, metres.
    pub planes_m: Vec<f64>,
    views: Vec<Vec<Complex<T>>>,
}

fn table<T: Real>(t: &Transfer) -> Vec<Complex<T>> {
    let (gw, gh) = t.grid();
    let mut v = Vec::with_capacity(gw * gh);
    for y in 0..gh {
        for x in 0..gw {
            let h = t.value(x, y);
            v.push(to_grid(Complex64::new(h.re as f64, h.im as f64)));
        }
    }
    v
}

/// The core engine's default gap kernels for a colour (`engine::gap_kernels` with `EngineOptions::new`).
pub fn default_kernels(optics: &Optics, colour: Colour) -> Result<Vec<Kernel>, TrainError> {
    let options = crate::engine::EngineOptions::new(vec![colour], 1, 0, crate::holo::Levels::Continuous);
    Ok(crate::engine::gap_kernels(optics, colour, &options).context("the gap kernels")?)
}

impl<T: Real> ColourModel<T> {
    /// The model of `colour` with `frames` frames, the random phases of `phases` (the engine's, tile-periodic
    /// with a period), the given gap kernels (index `l - 1`) and focal planes at `planes_m` (metres from the
    /// SLM).
    pub fn new(
        optics: &Optics,
        colour: Colour,
        frames: usize,
        phases: RandomPhase,
        kernels: &[Kernel],
        planes_m: &[f64],
    ) -> Result<ColourModel<T>, TrainError> {
        let (w, h) = (optics.width() as usize, optics.height() as usize);
        let layers = optics.layer_count() as usize;
        if kernels.len() + 1 != layers {
            return Err(TrainError::Mismatch(format!("{} gap kernels for {layers} layers", kernels.len())));
        }
        let hop =
            crate::engine::rustfft_long_hop(optics, colour, crate::engine::DEFAULT_TAPER).context("the long hop")?;
        let (gw, gh) = hop.grid();
        let fft = PaddedFft::new(w, h, gw, gh);
        let views = planes_m
            .iter()
            .map(|&z| {
                Transfer::new(gw, gh, optics.propagation(colour, z, 0.0))
                    .map(|t| table(&t))
                    .with_context(|| format!("viewer at {z} m"))
            })
            .collect::<Result<Vec<_>, _>>()?;
        let generator = phases;
        let ptable = PhasorTable::new();
        let mut phasors = Vec::with_capacity(layers * frames);
        for l in 0..layers {
            for t in 0..frames {
                let key = generator.plane_key(colour, t as u32, l as u32);
                let mut p = Vec::with_capacity(w * h);
                for y in 0..h {
                    for x in 0..w {
                        let (x, y) = generator.wrap(x as u32, y as u32);
                        let v = ptable.phasor(RandomPhase::index_in(key, x, y));
                        p.push(Complex64::new(v.re as f64, v.im as f64));
                    }
                }
                phasors.push(p);
            }
        }
        let taps: Vec<Taps> = kernels.iter().map(Taps::of).collect();
        Ok(ColourModel {
            w,
            h,
            layers,
            frames,
            adjoint_taps: taps.iter().map(Taps::adjoint).collect(),
            taps,
            phasors,
            hop: table(hop.transfer()),
            fft,
            planes_m: planes_m.to_vec(),
            views,
        })
    }

    /// The FFT grid of the long hop and the viewer (width, height).
    pub fn grid(&self) -> (usize, usize) {
        (self.fft.gw, self.fft.gh)
    }

    /// Pixels per frame.
    pub fn pixels(&self) -> usize {
        self.w * self.h
    }

    /// The field just after the last layer (before the long hop) of frame `t`.
    pub fn front(&self, sample: &Sample, params: &Params, t: usize) -> Vec<Complex64> {
        let n = self.pixels();
        front_crsd(&self.taps, self.w, self.h, |l, u| {
            let Some(layer) = &sample.layers[l] else { return false };
            let o = (l * self.frames + t) * n;
            let (s, b) = (&params.s[o..o + n], &params.b[o..o + n]);
            let ph = &self.phasors[l * self.frames + t];
            let mut lit = false;
            for i in 0..n {
                let a = layer.alpha[i];
                if a > 0.0 {
                    let m = s[i] * layer.amp[i] + b[i];
                    u[i] = u[i] * (1.0 - a) + ph[i] * (m * a);
                    lit = true;
                }
            }
            lit
        })
    }

    /// The SLM-plane field `V` of frame `t` (zero when nothing is lit, as the core skips the hop).
    pub fn slm_field(&self, sample: &Sample, params: &Params, t: usize) -> Vec<Complex64> {
        let u = self.front(sample, params, t);
        let mut v = vec![Complex64::new(0.0, 0.0); self.pixels()];
        if u.iter().any(|z| *z != Complex64::new(0.0, 0.0)) {
            let mut work = vec![Complex::new(T::zero(), T::zero()); self.fft.len()];
            self.fft.propagate(&u, &self.hop, &mut v, &mut work);
        }
        v
    }

    /// Forward for one frame: `V`, `p` and the viewer fields at `planes` (indices into the model's planes).
    pub fn forward_frame(&self, sample: &Sample, params: &Params, t: usize, planes: &[usize]) -> FrameState {
        let v = self.slm_field(sample, params, t);
        let p = discard(&v);
        let mut work = vec![Complex::new(T::zero(), T::zero()); self.fft.len()];
        // One FFT of the SLM field serves every plane.
        self.fft.forward(&p, &mut work);
        let mut fields = Vec::with_capacity(planes.len());
        let mut spec = vec![Complex::new(T::zero(), T::zero()); self.fft.len()];
        for &j in planes {
            spec.iter_mut().zip(&work).zip(&self.views[j]).for_each(|((s, w), h)| *s = w * h);
            let mut f = vec![Complex64::new(0.0, 0.0); self.pixels()];
            self.fft.inverse(&mut spec, &mut f);
            fields.push(f);
        }
        FrameState { v, p, fields }
    }

    /// Reverse for one frame: from `dL/dI_j` of each plane in `planes` (the mean over frames included by
    /// the caller's `1 / T`) to the gradients of this frame's s and b, added into `gs`, `gb`
    /// (`layers` planes of `w * h`, this frame's slice order `l`).
    #[allow(clippy::too_many_arguments)]
    pub fn backward_frame(
        &self,
        sample: &Sample,
        state: &FrameState,
        planes: &[usize],
        d_intensity: &[Vec<f64>],
        t: usize,
        gs: &mut [Vec<f64>],
        gb: &mut [Vec<f64>],
    ) {
        let n = self.pixels();
        let zero = Complex64::new(0.0, 0.0);
        // |W|^2 and the viewer, summed in the spectrum: one inverse FFT for all planes.
        let gzero = Complex::new(T::zero(), T::zero());
        let mut work = vec![gzero; self.fft.len()];
        let mut spec = vec![gzero; self.fft.len()];
        let mut g = vec![zero; n];
        for ((&j, field), di) in planes.iter().zip(&state.fields).zip(d_intensity) {
            for i in 0..n {
                g[i] = field[i] * (2.0 * di[i]);
            }
            self.fft.forward(&g, &mut work);
            spec.iter_mut().zip(&work).zip(&self.views[j]).for_each(|((s, w), h)| *s = *s + w * h.conj());
        }
        let mut gp = vec![zero; n];
        self.fft.inverse(&mut spec, &mut gp);
        let gv = discard_adjoint(&state.v, &state.p, &gp);
        if state.v.iter().all(|z| *z == zero) {
            return; // the core skipped the hop: V does not depend on the parameters here
        }
        let mut gu = vec![zero; n];
        self.fft.propagate_adjoint(&gv, &self.hop, &mut gu, &mut work);
        let mut next = vec![zero; n];
        let mut scratch = vec![zero; n];
        for l in (0..self.layers).rev() {
            if let Some(layer) = &sample.layers[l] {
                let ph = &self.phasors[l * self.frames + t];
                let (gsl, gbl) = (&mut gs[l], &mut gb[l]);
                for i in 0..n {
                    let a = layer.alpha[i];
                    if a > 0.0 {
                        let dm = (ph[i].conj() * gu[i]).re * a;
                        gsl[i] += dm * layer.amp[i];
                        gbl[i] += dm;
                        gu[i] *= 1.0 - a;
                    }
                }
            }
            if l > 0 {
                step(&self.adjoint_taps[l - 1], &gu, &mut next, &mut scratch, self.w, self.h);
                std::mem::swap(&mut gu, &mut next);
            }
        }
    }

    /// Mean over frames of the intensity at every plane in `planes` (no state kept): the validation path.
    pub fn focal_stack(&self, sample: &Sample, params: &Params, planes: &[usize]) -> Vec<Vec<f64>> {
        use rayon::prelude::*;
        let per_frame: Vec<Vec<Vec<f64>>> = (0..self.frames)
            .into_par_iter()
            .map(|t| {
                let st = self.forward_frame(sample, params, t, planes);
                st.fields.iter().map(|f| f.iter().map(|v| v.norm_sqr()).collect()).collect()
            })
            .collect();
        let mut out = vec![vec![0.0; self.pixels()]; planes.len()];
        for frame in &per_frame {
            for (o, f) in out.iter_mut().zip(frame) {
                o.iter_mut().zip(f).for_each(|(o, v)| *o += v / self.frames as f64);
            }
        }
        out
    }
}

/// What the reverse pass of a frame needs.
#[derive(Clone, Debug)]
pub struct FrameState {
    /// The SLM-plane field before discard.
    pub v: Vec<Complex64>,
    /// The unit phasor after discard.
    pub p: Vec<Complex64>,
    /// Viewer fields at the chosen planes.
    pub fields: Vec<Vec<Complex64>>,
}

/// Amplitude discard `V / |V|`, 1 where `V` is zero or not finite (the core's `phase_of` gives phase 0).
pub fn discard(v: &[Complex64]) -> Vec<Complex64> {
    v.iter()
        .map(|z| {
            let n = z.norm();
            if n > 0.0 && n.is_finite() { z / n } else { Complex64::new(1.0, 0.0) }
        })
        .collect()
}

/// The adjoint of [`discard`]: `i V / |V|^2 Im(conj(p) g)`; 0 where `|V|` is 0 (the phase there is fixed,
/// not a function of `V`), so never NaN.
pub fn discard_adjoint(v: &[Complex64], p: &[Complex64], g: &[Complex64]) -> Vec<Complex64> {
    v.iter()
        .zip(p)
        .zip(g)
        .map(|((v, p), g)| {
            let n2 = v.norm_sqr();
            if n2 > 0.0 && n2.is_finite() {
                let dtheta = (p.conj() * g).im;
                Complex64::new(0.0, 1.0) * v * (dtheta / n2)
            } else {
                Complex64::new(0.0, 0.0)
            }
        })
        .collect()
}
