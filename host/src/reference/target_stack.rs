//! The target focal stack: what a perfect display of the MPI would show at each focus (docs/DESIGN.md section 6).
//!
//! Occlusion-aware incoherent defocus: with focus at distance `z_f` from the SLM, layer `k` (at `z_k`) is
//! blurred by a disc of radius `|z_k - z_f| tan(asin(lambda / 2p)) / p` pixels (the diffraction cone of the
//! SLM, as TMNH's `create_diffraction_cone_propagator`) times a pupil fraction, per colour with that
//! colour's wavelength. Layers are composited front to back (the last layer is nearest the viewer) with
//! premultiplied colour and alpha, both blurred by the same disc:
//!
//! ```text
//! out += (1 - acc) * blur(alpha_k c_k);   acc += (1 - acc) * blur(alpha_k)
//! ```
//!
//! The output is linear intensity. It is not normalised: since `c <= 1` and the blur weights are positive,
//! `blur(alpha c) <= blur(alpha)`, so `out <= acc <= 1` by construction (clamped to [0, 1] only against
//! rounding); where the layers do not cover the view (`acc < 1`) the remainder is black.
//!
//! The disc is area-weighted (each tap is the exact area of the pixel square inside the disc), so the blur
//! changes continuously with the radius: below 0.5 px the disc lies inside the centre pixel and the blur is
//! exactly the identity, as it is at 0. Edges are replicate-padded, as in TMNH. Cost: a disc is a union of
//! horizontal runs, so each kernel row is one prefix-sum difference for its full-coverage run plus a few
//! antialiased edge taps, `O(r)` per pixel; empty layers and rows outside a layer's alpha footprint are
//! skipped, kernels are built once per distinct radius, and planes and rows run in parallel (rayon).

use crate::grid::{Grid, Plane};
use crate::mpi::{Mpi, MpiLayer};
use rayon::prelude::*;
use rph_core::optics::{Colour, Optics};
use std::collections::HashMap;

/// The default pupil fraction: the full diffraction cone.
pub const DEFAULT_PUPIL_FRACTION: f64 = 1.0;

/// Largest blur radius accepted, pixels (far beyond any display geometry; bounds kernel memory).
pub const MAX_RADIUS_PX: f64 = 8192.0;

/// Radii are rounded to this many pixels before kernels are built and cached, so that equal gaps that
/// differ in their last bits share one kernel.
const RADIUS_QUANTUM_PX: f64 = 1e-9;

/// Why a target stack could not be computed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TargetStackError {
    /// The MPI and the optics disagree on the layer count.
    #[error("the MPI has {mpi} layers, the optics {optics}")]
    LayerCount {
        /// Layers in the MPI.
        mpi: usize,
        /// Layers in the optics.
        optics: u32,
    },
    /// The MPI and the optics disagree on the image shape (the blur radius is in SLM pixels).
    #[error("the MPI is {mpi:?}, the optics {optics:?} pixels (width, height)")]
    Shape {
        /// MPI shape.
        mpi: (usize, usize),
        /// SLM shape.
        optics: (usize, usize),
    },
    /// The pupil fraction is negative or not finite.
    #[error("pupil fraction {0} must be finite and non-negative")]
    PupilFraction(f64),
    /// A focus distance is not finite.
    #[error("focus distance {index} is {value} m, must be finite")]
    Focus {
        /// Index in the focus list.
        index: usize,
        /// The distance.
        value: f64,
    },
    /// A blur radius is not finite, negative or above [`MAX_RADIUS_PX`].
    #[error("blur radius {0} px must be finite and in [0, {MAX_RADIUS_PX}]")]
    Radius(f64),
}

/// Options of the target stack.
#[derive(Clone, Debug, PartialEq)]
pub struct TargetStackParams {
    /// Scales every blur radius: the fraction of the diffraction cone the eye's pupil admits
    /// ([`DEFAULT_PUPIL_FRACTION`] = 1). Any finite value >= 0; 0 gives the unblurred composite.
    pub pupil_fraction: f64,
    /// Focus distances from the SLM, metres; `None` focuses at each layer's own distance in turn.
    pub focus_m: Option<Vec<f64>>,
}

impl Default for TargetStackParams {
    fn default() -> Self {
        TargetStackParams { pupil_fraction: DEFAULT_PUPIL_FRACTION, focus_m: None }
    }
}

/// A target focal stack.
#[derive(Clone, Debug, PartialEq)]
pub struct TargetStack {
    /// Focus distance of each plane from the SLM, metres.
    pub focus_m: Vec<f64>,
    /// Per plane, per colour (red, green, blue): linear intensity in [0, 1].
    pub planes: Vec<[Plane; 3]>,
}

/// One kernel row: a run of full-coverage taps `dx in -run..=run` (none when `run < 0`) plus edge taps.
#[derive(Clone, Debug, PartialEq)]
struct KernelRow {
    dy: isize,
    run: isize,
    run_weight: f64,
    taps: Vec<(isize, f64)>,
}

/// An area-weighted disc kernel, normalised to sum 1.
#[derive(Clone, Debug, PartialEq)]
pub struct DiscKernel {
    radius_px: f64,
    half: usize,
    rows: Vec<KernelRow>,
}

/// Area of the disc of radius `r` (centred at 0) inside `[0, a] x [0, b]`, for `a, b >= 0`.
fn quadrant_area(r: f64, a: f64, b: f64) -> f64 {
    let r2 = r * r;
    // Antiderivative of sqrt(r^2 - x^2) on [0, r].
    let g = |x: f64| 0.5 * (x * (r2 - x * x).max(0.0).sqrt() + r2 * (x / r).clamp(-1.0, 1.0).asin());
    let xc = (r2 - b * b).max(0.0).sqrt();
    let m1 = a.min(xc);
    let m2 = a.min(r);
    b * m1 + (g(m2) - g(m1)).max(0.0)
}

/// Signed quadrant area, so that a rectangle's area is the usual four-corner difference.
fn signed_area(r: f64, a: f64, b: f64) -> f64 {
    a.signum() * b.signum() * quadrant_area(r, a.abs(), b.abs())
}

/// Area of the disc of radius `r` inside the pixel square centred at `(dx, dy)`.
fn pixel_coverage(r: f64, dx: isize, dy: isize) -> f64 {
    let (x0, x1) = (dx as f64 - 0.5, dx as f64 + 0.5);
    let (y0, y1) = (dy as f64 - 0.5, dy as f64 + 0.5);
    let s = signed_area(r, x1, y1) - signed_area(r, x0, y1) - signed_area(r, x1, y0) + signed_area(r, x0, y0);
    s.clamp(0.0, 1.0)
}

impl DiscKernel {
    /// The area-weighted disc of `radius_px` pixels. Fails unless `0 <= radius_px <= MAX_RADIUS_PX`.
    pub fn new(radius_px: f64) -> Result<Self, TargetStackError> {
        if !(radius_px.is_finite() && (0.0..=MAX_RADIUS_PX).contains(&radius_px)) {
            return Err(TargetStackError::Radius(radius_px));
        }
        if radius_px == 0.0 {
            let rows = vec![KernelRow { dy: 0, run: -1, run_weight: 0.0, taps: vec![(0, 1.0)] }];
            return Ok(DiscKernel { radius_px, half: 0, rows });
        }
        let r = radius_px;
        // Pixels with any coverage: |d| - 0.5 < r.
        let half = ((r + 0.5).ceil() as isize - 1).max(0);
        let mut rows = Vec::with_capacity(2 * half as usize + 1);
        let mut total = 0.0;
        for dy in -half..=half {
            let y_near = (dy.abs() as f64 - 0.5).max(0.0);
            let y_far = dy.abs() as f64 + 0.5;
            // Full coverage iff the far corner is inside: (|dx| + 0.5)^2 + y_far^2 <= r^2.
            let mut run = if r >= y_far { ((r * r - y_far * y_far).sqrt() - 0.5).floor() as isize } else { -1 };
            // Guard the floor against rounding: the far corner must really be inside.
            while run >= 0 && (run as f64 + 0.5).powi(2) + y_far * y_far > r * r {
                run -= 1;
            }
            let reach = ((r * r - y_near * y_near).max(0.0).sqrt() + 0.5).ceil() as isize - 1;
            let mut taps = Vec::new();
            for dx in (run + 1)..=reach.max(run) {
                for sdx in if dx == 0 { vec![0] } else { vec![-dx, dx] } {
                    let c = pixel_coverage(r, sdx, dy);
                    if c > 0.0 {
                        taps.push((sdx, c));
                        total += c;
                    }
                }
            }
            total += (2 * run + 1).max(0) as f64;
            rows.push(KernelRow { dy, run, run_weight: 1.0, taps });
        }
        for row in &mut rows {
            row.run_weight /= total;
            for t in &mut row.taps {
                t.1 /= total;
            }
            // Runs of one to three taps are cheaper, and exact, as taps (a prefix-sum difference rounds).
            if (0..=1).contains(&row.run) {
                row.taps.extend((-row.run..=row.run).map(|dx| (dx, row.run_weight)));
                row.run = -1;
            }
        }
        rows.retain(|row| row.run >= 0 || !row.taps.is_empty());
        let half = rows.iter().map(|row| row.dy.unsigned_abs()).max().unwrap_or(0);
        Ok(DiscKernel { radius_px, half, rows })
    }

    /// The radius the kernel was built for, pixels.
    pub fn radius_px(&self) -> f64 {
        self.radius_px
    }

    /// Largest `|dx|` or `|dy|` with a non-zero weight.
    pub fn half_width(&self) -> usize {
        self.half
    }

    /// True when the kernel is the identity (radius below 0.5 px).
    pub fn is_identity(&self) -> bool {
        self.half == 0
    }

    /// The weights as a dense `(2 h + 1)^2` grid, centre at `(h, h)` (for inspection and tests).
    pub fn weights(&self) -> Plane {
        let h = self.half as isize;
        let side = 2 * self.half + 1;
        let mut g = Grid::new(side, side, 0.0);
        for row in &self.rows {
            let y = (row.dy + h) as usize;
            for dx in -row.run..=row.run {
                g[((dx + h) as usize, y)] = row.run_weight;
            }
            for &(dx, w) in &row.taps {
                g[((dx + h) as usize, y)] = w;
            }
        }
        g
    }
}

/// A source row padded by `pad` replicated samples each side, and its prefix sums.
struct PaddedRow {
    samples: Vec<f64>,
    prefix: Vec<f64>,
}

impl PaddedRow {
    fn new(row: impl Iterator<Item = f64> + Clone, width: usize, pad: usize) -> Self {
        let mut samples = Vec::with_capacity(width + 2 * pad);
        let first = row.clone().next().unwrap_or(0.0);
        let last = row.clone().last().unwrap_or(0.0);
        samples.extend(std::iter::repeat_n(first, pad));
        samples.extend(row);
        samples.extend(std::iter::repeat_n(last, pad));
        let mut prefix = Vec::with_capacity(samples.len() + 1);
        let mut acc = 0.0;
        prefix.push(0.0);
        for &s in &samples {
            acc += s;
            prefix.push(acc);
        }
        PaddedRow { samples, prefix }
    }

    /// `out[i] += sum_dx w(dx) src[x0 + i + dx]` for one kernel row.
    fn accumulate(&self, out: &mut [f64], x0: usize, pad: usize, row: &KernelRow) {
        let base = x0 + pad;
        let n = out.len();
        if row.run >= 0 {
            let run = row.run as usize;
            let hi = &self.prefix[base + run + 1..base + run + 1 + n];
            let lo = &self.prefix[base - run..base - run + n];
            for ((o, h), l) in out.iter_mut().zip(hi).zip(lo) {
                *o += row.run_weight * (h - l);
            }
        }
        for &(dx, w) in &row.taps {
            let start = (base as isize + dx) as usize;
            for (o, s) in out.iter_mut().zip(&self.samples[start..start + n]) {
                *o += w * s;
            }
        }
    }
}

/// `plane` blurred by `kernel`, replicate-padded at the edges (any domain; linear intensity for the
/// target stack). The sum is preserved wherever the disc stays inside the image.
pub fn blur_disc(plane: &Plane, kernel: &DiscKernel) -> Plane {
    let (w, h) = plane.shape();
    if plane.is_empty() || kernel.is_identity() {
        return plane.clone();
    }
    let pad = kernel.half;
    let rows: Vec<PaddedRow> =
        (0..h).into_par_iter().map(|y| PaddedRow::new(plane.row(y).iter().copied(), w, pad)).collect();
    let mut out = Grid::new(w, h, 0.0);
    out.data_mut().par_chunks_mut(w).enumerate().for_each(|(y, o)| {
        for krow in &kernel.rows {
            let s = (y as isize + krow.dy).clamp(0, h as isize - 1) as usize;
            rows[s].accumulate(o, 0, pad, krow);
        }
    });
    out
}

/// The blur radius of a layer `dz` metres from the focus, pixels: the diffraction-cone spread
/// [`Optics::spread_px`] times the pupil fraction.
pub fn defocus_radius_px(optics: &Optics, colour: Colour, dz_m: f64, pupil_fraction: f64) -> f64 {
    optics.spread_px(colour, dz_m) * pupil_fraction
}

fn quantise_radius(r: f64) -> f64 {
    (r / RADIUS_QUANTUM_PX).round() * RADIUS_QUANTUM_PX
}

/// The part of a layer with non-zero alpha: rows `y0..=y1`, columns `x0..=x1`.
#[derive(Clone, Copy, Debug)]
struct Footprint {
    x0: usize,
    x1: usize,
    y0: usize,
    y1: usize,
}

fn footprint(layer: &MpiLayer) -> Option<Footprint> {
    let a = &layer.alpha;
    let mut fp: Option<Footprint> = None;
    for y in 0..a.height() {
        let row = a.row(y);
        if let (Some(x0), Some(x1)) = (row.iter().position(|&v| v != 0.0), row.iter().rposition(|&v| v != 0.0)) {
            fp = Some(match fp {
                None => Footprint { x0, x1, y0: y, y1: y },
                Some(f) => Footprint { x0: f.x0.min(x0), x1: f.x1.max(x1), y0: f.y0, y1: y },
            });
        }
    }
    fp
}

/// What is shared by all planes: validated inputs, layer footprints and the kernel cache.
struct Prepared<'a> {
    mpi: &'a Mpi,
    distances: Vec<f64>,
    footprints: Vec<Option<Footprint>>,
    kernels: HashMap<u64, DiscKernel>,
    pupil: f64,
    optics: &'a Optics,
}

impl<'a> Prepared<'a> {
    fn new(mpi: &'a Mpi, optics: &'a Optics, focus: &[f64], pupil: f64) -> Result<Self, TargetStackError> {
        if mpi.layer_count() != optics.layer_count() as usize {
            return Err(TargetStackError::LayerCount { mpi: mpi.layer_count(), optics: optics.layer_count() });
        }
        let slm = (optics.width() as usize, optics.height() as usize);
        if (mpi.width(), mpi.height()) != slm {
            return Err(TargetStackError::Shape { mpi: (mpi.width(), mpi.height()), optics: slm });
        }
        if !(pupil.is_finite() && pupil >= 0.0) {
            return Err(TargetStackError::PupilFraction(pupil));
        }
        if let Some((index, &value)) = focus.iter().enumerate().find(|(_, f)| !f.is_finite()) {
            return Err(TargetStackError::Focus { index, value });
        }
        let distances: Vec<f64> = optics.layers().map(|l| l.distance_m).collect();
        let footprints: Vec<Option<Footprint>> = mpi.layers().iter().map(footprint).collect();
        let mut kernels = HashMap::new();
        for &f in focus {
            for (&z, fp) in distances.iter().zip(&footprints) {
                if fp.is_none() {
                    continue;
                }
                for colour in Colour::ALL {
                    let r = quantise_radius(defocus_radius_px(optics, colour, z - f, pupil));
                    if let std::collections::hash_map::Entry::Vacant(e) = kernels.entry(r.to_bits()) {
                        e.insert(DiscKernel::new(r)?);
                    }
                }
            }
        }
        Ok(Prepared { mpi, distances, footprints, kernels, pupil, optics })
    }

    /// One colour of the plane focused at `focus`.
    fn colour_plane(&self, focus: f64, colour: Colour) -> Plane {
        let (w, h) = (self.mpi.width(), self.mpi.height());
        let mut out = Grid::new(w, h, 0.0);
        let mut acc = Grid::new(w, h, 0.0);
        let c = colour.index();
        for k in (0..self.mpi.layer_count()).rev() {
            let Some(fp) = self.footprints[k] else { continue };
            let layer = self.mpi.layer(k);
            let r = quantise_radius(defocus_radius_px(self.optics, colour, self.distances[k] - focus, self.pupil));
            let Some(kernel) = self.kernels.get(&r.to_bits()) else { continue };
            composite_layer(&mut out, &mut acc, layer, c, kernel, fp);
        }
        for v in out.data_mut() {
            *v = v.clamp(0.0, 1.0);
        }
        out
    }
}

/// Composites one layer, blurred by `kernel`, behind what `acc` already covers.
fn composite_layer(out: &mut Plane, acc: &mut Plane, layer: &MpiLayer, c: usize, kernel: &DiscKernel, fp: Footprint) {
    let (w, h) = out.shape();
    let pad = kernel.half;
    let (alpha, colour) = (&layer.alpha, &layer.colour[c]);
    // Output columns and rows the layer can reach.
    let (x0, x1) = (fp.x0.saturating_sub(pad), (fp.x1 + pad).min(w - 1));
    let (oy0, oy1) = (fp.y0.saturating_sub(pad), (fp.y1 + pad).min(h - 1));
    let span = x1 - x0 + 1;
    // Premultiplied colour and alpha of the source rows inside the footprint.
    let src: Vec<(PaddedRow, PaddedRow)> = (fp.y0..=fp.y1)
        .into_par_iter()
        .map(|y| {
            let (a, col) = (alpha.row(y), colour.row(y));
            let pre = a.iter().zip(col).map(|(&a, &v)| a as f64 * v as f64);
            (PaddedRow::new(pre, w, pad), PaddedRow::new(a.iter().map(|&a| a as f64), w, pad))
        })
        .collect();
    out.data_mut()
        .par_chunks_mut(w)
        .zip(acc.data_mut().par_chunks_mut(w))
        .enumerate()
        .skip(oy0)
        .take(oy1 - oy0 + 1)
        .for_each(|(y, (o, a))| {
            let (o, a) = (&mut o[x0..=x1], &mut a[x0..=x1]);
            if a.iter().all(|&v| v >= 1.0) {
                return;
            }
            let mut cb = vec![0.0; span];
            let mut ab = vec![0.0; span];
            for krow in &kernel.rows {
                let s = (y as isize + krow.dy).clamp(0, h as isize - 1) as usize;
                if s < fp.y0 || s > fp.y1 {
                    continue;
                }
                let (p, q) = &src[s - fp.y0];
                p.accumulate(&mut cb, x0, pad, krow);
                q.accumulate(&mut ab, x0, pad, krow);
            }
            for (((o, a), cb), ab) in o.iter_mut().zip(a.iter_mut()).zip(&cb).zip(&ab) {
                let t = 1.0 - *a;
                *o += t * cb;
                *a += t * ab;
            }
        });
}

/// The target image (red, green, blue linear intensity in [0, 1]) with focus `focus_m` metres from the
/// SLM, for streaming one plane at a time. `mpi` must match `optics` in layer count and shape.
pub fn target_plane(
    mpi: &Mpi,
    optics: &Optics,
    focus_m: f64,
    pupil_fraction: f64,
) -> Result<[Plane; 3], TargetStackError> {
    let prep = Prepared::new(mpi, optics, &[focus_m], pupil_fraction)?;
    Ok(Colour::ALL.map(|c| prep.colour_plane(focus_m, c)))
}

impl TargetStackParams {
    /// The focus distances of the stack: `focus_m`, or by default each layer's own distance.
    fn focus_distances(&self, optics: &Optics) -> Vec<f64> {
        match &self.focus_m {
            Some(f) => f.clone(),
            None => optics.layers().map(|l| l.distance_m).collect(),
        }
    }
}

/// The whole target focal stack: one [`target_plane`] per focus distance (by default each layer's own
/// distance), computed in parallel with kernels shared between planes.
pub fn target_focal_stack(
    mpi: &Mpi,
    optics: &Optics,
    params: &TargetStackParams,
) -> Result<TargetStack, TargetStackError> {
    let focus_m = params.focus_distances(optics);
    let prep = Prepared::new(mpi, optics, &focus_m, params.pupil_fraction)?;
    let planes = focus_m.par_iter().map(|&f| Colour::ALL.map(|c| prep.colour_plane(f, c))).collect();
    Ok(TargetStack { focus_m, planes })
}

/// The focal stack of `colours` only, plane by plane (`result[plane][i]` is `colours[i]`): the same planes as
/// [`target_focal_stack`] without the work for colours nobody reads (training one colour needs a third).
pub fn target_focal_stack_of(
    mpi: &Mpi,
    optics: &Optics,
    params: &TargetStackParams,
    colours: &[Colour],
) -> Result<Vec<Vec<Plane>>, TargetStackError> {
    let focus_m = params.focus_distances(optics);
    let prep = Prepared::new(mpi, optics, &focus_m, params.pupil_fraction)?;
    Ok(focus_m.par_iter().map(|&f| colours.iter().map(|&c| prep.colour_plane(f, c)).collect()).collect())
}

#[cfg(test)]
mod tests {
    use super::*;
    use rph_core::optics::OpticsParams;
    use std::f64::consts::PI;

    fn layer(
        w: usize,
        h: usize,
        colour: impl Fn(usize, usize, usize) -> f32,
        alpha: impl Fn(usize, usize) -> f32,
    ) -> MpiLayer {
        MpiLayer {
            colour: [0, 1, 2].map(|c| Grid::from_fn(w, h, |x, y| colour(c, x, y))),
            alpha: Grid::from_fn(w, h, alpha),
        }
    }

    /// A deterministic pseudo-random value in [0, 1) per (seed, x, y).
    fn hash01(seed: usize, x: usize, y: usize) -> f32 {
        let mut z = (seed as u64) << 40 ^ (x as u64) << 20 ^ y as u64;
        z = (z ^ (z >> 31)).wrapping_mul(0x9E37_79B9_7F4A_7C15);
        z = (z ^ (z >> 29)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        ((z >> 40) as f32) / (1u64 << 24) as f32
    }

    /// 40 x 32 pixels, 3 layers at 95, 97.5 and 100 mm (red spread 7.1 px per 2.5 mm).
    fn optics(layers: u32) -> Optics {
        let p = OpticsParams { width: 40, height: 32, layers: Some(layers), ..OpticsParams::default() };
        let p = if layers == 1 { OpticsParams { diopter_max: 0.0, near_layer_m: p.far_layer_m, ..p } } else { p };
        p.validate().unwrap()
    }

    fn mpi(layers: Vec<MpiLayer>) -> Mpi {
        let n = layers.len();
        Mpi::new((0..n).map(|i| i as f64 * 6.0 / (n.max(2) - 1) as f64).collect(), layers).unwrap()
    }

    fn point(side: usize) -> Plane {
        Grid::from_fn(side, side, |x, y| if x == side / 2 && y == side / 2 { 1.0 } else { 0.0 })
    }

    /// Dense convolution with replicate padding: the independent check of the run/prefix-sum blur.
    fn brute_blur(p: &Plane, k: &DiscKernel) -> Plane {
        let wts = k.weights();
        let h = k.half_width() as isize;
        let (w, hh) = (p.width() as isize, p.height() as isize);
        Grid::from_fn(p.width(), p.height(), |x, y| {
            let mut s = 0.0;
            for dy in -h..=h {
                for dx in -h..=h {
                    let sx = (x as isize + dx).clamp(0, w - 1) as usize;
                    let sy = (y as isize + dy).clamp(0, hh - 1) as usize;
                    s += wts[((dx + h) as usize, (dy + h) as usize)] * p[(sx, sy)];
                }
            }
            s
        })
    }

    #[test]
    fn one_colour_stack_is_that_colour_of_the_full_stack() {
        let o = optics(3);
        let m = mpi((0..3)
            .map(|l| {
                layer(40, 32, |c, x, y| hash01(10 * l + c, x, y), |x, y| if (x + y + l) % 3 == 0 { 1.0 } else { 0.4 })
            })
            .collect());
        let p = TargetStackParams { pupil_fraction: DEFAULT_PUPIL_FRACTION, focus_m: None };
        let full = target_focal_stack(&m, &o, &p).unwrap();
        let some = target_focal_stack_of(&m, &o, &p, &[Colour::Blue, Colour::Red]).unwrap();
        assert_eq!(some.len(), full.planes.len());
        for (a, b) in some.iter().zip(&full.planes) {
            assert_eq!(a[0], b[Colour::Blue.index()]);
            assert_eq!(a[1], b[Colour::Red.index()]);
        }
    }

    #[test]
    fn radius_zero_and_below_half_a_pixel_are_the_identity() {
        let p = Grid::from_fn(9, 7, |x, y| hash01(1, x, y) as f64);
        for r in [0.0, 0.3, 0.4999] {
            let k = DiscKernel::new(r).unwrap();
            assert!(k.is_identity() && k.weights().data() == [1.0], "r = {r}");
            assert_eq!(blur_disc(&p, &k), p);
        }
        assert!(!DiscKernel::new(0.51).unwrap().is_identity());
    }

    #[test]
    fn coverage_matches_supersampling() {
        // Each tap times pi r^2 is the pixel's covered area; 400 x 400 sub-samples per pixel bound the
        // sampling error to about a perimeter / 400 < 0.005 of a pixel.
        for r in [0.8, 2.7, 5.5] {
            let k = DiscKernel::new(r).unwrap();
            let wts = k.weights();
            assert!((wts.data().iter().sum::<f64>() - 1.0).abs() < 1e-12);
            let h = k.half_width() as isize;
            let n = 400;
            for dy in -h..=h {
                for dx in -h..=h {
                    let mut inside = 0usize;
                    for j in 0..n {
                        for i in 0..n {
                            let x = dx as f64 - 0.5 + (i as f64 + 0.5) / n as f64;
                            let y = dy as f64 - 0.5 + (j as f64 + 0.5) / n as f64;
                            inside += usize::from(x * x + y * y <= r * r);
                        }
                    }
                    let area = wts[((dx + h) as usize, (dy + h) as usize)] * PI * r * r;
                    let want = inside as f64 / (n * n) as f64;
                    assert!((area - want).abs() < 5e-3, "r {r} ({dx}, {dy}): {area} against {want}");
                }
            }
        }
    }

    #[test]
    fn a_point_becomes_a_disc_of_area_pi_r_squared() {
        for r in [1.0, 3.3, 6.3] {
            let b = blur_disc(&point(41), &DiscKernel::new(r).unwrap());
            assert!((b.data().iter().sum::<f64>() - 1.0).abs() < 1e-12);
            // The centre pixel is fully covered, so its weight is 1 / (exact disc area).
            let peak = b[(20, 20)];
            assert!((peak * PI * r * r - 1.0).abs() < 1e-12, "r {r}: peak {peak}");
            // Full-weight pixels are those entirely inside: their count is pi r^2 minus the rim.
            let support = b.data().iter().filter(|&&v| v > 0.0).count() as f64;
            let (lo, hi) = (PI * (r - 0.71).powi(2), PI * (r + 0.71).powi(2));
            assert!(support > lo && support < hi, "r {r}: {support} pixels, expected in ({lo}, {hi})");
        }
    }

    #[test]
    fn blur_matches_dense_convolution_and_preserves_the_interior_sum() {
        let p = Grid::from_fn(23, 19, |x, y| hash01(2, x, y) as f64);
        for r in [0.7, 1.2, 2.5, 4.6, 12.0] {
            let k = DiscKernel::new(r).unwrap();
            let (a, b) = (blur_disc(&p, &k), brute_blur(&p, &k));
            let err = a.data().iter().zip(b.data()).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max);
            assert!(err < 1e-13, "r {r}: {err}");
        }
        // Content 8 px away from every edge, blur radius 4.6 (half width 5): the sum is preserved.
        let q = Grid::from_fn(40, 36, |x, y| {
            if (8..32).contains(&x) && (8..28).contains(&y) { hash01(3, x, y) as f64 } else { 0.0 }
        });
        let b = blur_disc(&q, &DiscKernel::new(4.6).unwrap());
        let (s0, s1) = (q.data().iter().sum::<f64>(), b.data().iter().sum::<f64>());
        assert!((s1 - s0).abs() < 1e-12 * s0, "{s0} against {s1}");
    }

    #[test]
    fn more_defocus_lowers_the_peak() {
        let mut last = f64::INFINITY;
        for r in [0.0, 0.6, 0.9, 1.3, 2.0, 3.1, 4.8, 7.5] {
            let peak = blur_disc(&point(33), &DiscKernel::new(r).unwrap()).data().iter().copied().fold(0.0, f64::max);
            assert!(peak < last, "r {r}: {peak} not below {last}");
            last = peak;
        }
    }

    #[test]
    fn in_focus_single_layer_is_colour_times_alpha() {
        let o = optics(1);
        let l = layer(40, 32, hash01, |x, y| hash01(9, x, y));
        let m = mpi(vec![l.clone()]);
        let z = o.layer(0).unwrap().distance_m;
        let got = target_plane(&m, &o, z, 1.0).unwrap();
        for (c, g) in got.iter().enumerate() {
            let want = Grid::from_fn(40, 32, |x, y| l.colour[c][(x, y)] as f64 * l.alpha[(x, y)] as f64);
            assert_eq!(*g, want, "colour {c}");
        }
    }

    #[test]
    fn defocused_single_layer_is_its_blurred_premultiplied_colour() {
        let o = optics(3);
        let t = MpiLayer::transparent(40, 32);
        let l =
            layer(40, 32, |c, x, y| hash01(c + 3, x, y), |x, y| if x > 5 && y < 20 { hash01(8, x, y) } else { 0.0 });
        let m = mpi(vec![l.clone(), t.clone(), t]);
        let focus = o.layer(2).unwrap().distance_m;
        let got = target_plane(&m, &o, focus, 0.7).unwrap();
        for colour in Colour::ALL {
            let c = colour.index();
            let r = defocus_radius_px(&o, colour, o.layer(0).unwrap().distance_m - focus, 0.7);
            let pre = Grid::from_fn(40, 32, |x, y| l.colour[c][(x, y)] as f64 * l.alpha[(x, y)] as f64);
            let want = blur_disc(&pre, &DiscKernel::new(quantise_radius(r)).unwrap());
            let err = got[c].data().iter().zip(want.data()).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
            assert!(err < 1e-12, "{colour:?}: {err}");
        }
    }

    #[test]
    fn an_opaque_in_focus_front_layer_hides_everything_behind() {
        let o = optics(3);
        let back = |s| layer(40, 32, move |c, x, y| hash01(s + c, x, y), move |x, y| hash01(s + 7, x, y));
        let front = layer(40, 32, |c, x, y| hash01(20 + c, x, y), |_, _| 1.0);
        let m = mpi(vec![back(0), back(10), front.clone()]);
        let got = target_plane(&m, &o, o.layer(2).unwrap().distance_m, 1.0).unwrap();
        for (g, f) in got.iter().zip(&front.colour) {
            assert_eq!(*g, f.map(|&v| v as f64));
        }
    }

    #[test]
    fn transparent_layers_change_nothing() {
        let o = optics(3);
        let a = layer(40, 32, hash01, |x, y| hash01(5, x, y));
        let b = layer(40, 32, |c, x, y| hash01(c + 30, x, y), |_, y| if y > 10 { 1.0 } else { 0.0 });
        // Colour under zero alpha is invisible.
        let ghost = layer(40, 32, |_, _, _| 1.0, |_, _| 0.0);
        let with_ghost = target_focal_stack(&mpi(vec![a.clone(), ghost, b.clone()]), &o, &TargetStackParams::default());
        let plain =
            target_focal_stack(&mpi(vec![a, MpiLayer::transparent(40, 32), b]), &o, &TargetStackParams::default());
        assert_eq!(with_ghost.unwrap(), plain.unwrap());
    }

    #[test]
    fn uniform_layers_composite_as_hand_computed() {
        // Back: opaque, colour 0.4; front: alpha 0.5, colour 1 (green 0). Uniform layers are blur-invariant
        // under replicate padding, so every plane is 0.5 + 0.5 * 0.4 = 0.7 (green: 0 + 0.5 * 0.4 = 0.2).
        let o = optics(3);
        let back = layer(40, 32, |_, _, _| 0.4, |_, _| 1.0);
        let front = layer(40, 32, |c, _, _| if c == 1 { 0.0 } else { 1.0 }, |_, _| 0.5);
        let s = target_focal_stack(
            &mpi(vec![back, MpiLayer::transparent(40, 32), front]),
            &o,
            &TargetStackParams::default(),
        )
        .unwrap();
        assert_eq!(s.planes.len(), 3);
        let want_focus: Vec<f64> = o.layers().map(|l| l.distance_m).collect();
        assert_eq!(s.focus_m, want_focus);
        let (lit, dark) = (0.5 + 0.5 * 0.4f32 as f64, 0.5 * 0.4f32 as f64);
        for plane in &s.planes {
            for (c, want) in [lit, dark, lit].into_iter().enumerate() {
                assert!(plane[c].data().iter().all(|v| (v - want).abs() < 1e-12), "colour {c}");
            }
        }
    }

    #[test]
    fn stack_peaks_fall_with_distance_from_focus() {
        let o = optics(1);
        let l =
            layer(40, 32, |_, _, _| 1.0, |x, y| if (19..21).contains(&x) && (15..17).contains(&y) { 1.0 } else { 0.0 });
        let z = o.layer(0).unwrap().distance_m;
        let focus: Vec<f64> = (0..6).map(|i| z + i as f64 * 0.4e-3).collect();
        let s =
            target_focal_stack(&mpi(vec![l]), &o, &TargetStackParams { focus_m: Some(focus), ..Default::default() })
                .unwrap();
        for c in 0..3 {
            let peaks: Vec<f64> = s.planes.iter().map(|p| p[c].data().iter().copied().fold(0.0, f64::max)).collect();
            assert_eq!(peaks[0], 1.0);
            assert!(peaks.windows(2).all(|w| w[1] < w[0]), "colour {c}: {peaks:?}");
        }
        // Red (longest wavelength) spreads the most.
        let last = &s.planes[5];
        let max = |c: usize| last[c].data().iter().copied().fold(0.0, f64::max);
        assert!(max(0) < max(1) && max(1) < max(2));
    }

    #[test]
    fn rejects_mismatched_inputs() {
        let o = optics(3);
        let m = mpi(vec![MpiLayer::transparent(40, 32); 3]);
        assert!(matches!(
            target_plane(&mpi(vec![MpiLayer::transparent(40, 32); 2]), &o, 0.1, 1.0),
            Err(TargetStackError::LayerCount { mpi: 2, optics: 3 })
        ));
        assert!(matches!(
            target_plane(&mpi(vec![MpiLayer::transparent(8, 32); 3]), &o, 0.1, 1.0),
            Err(TargetStackError::Shape { .. })
        ));
        assert!(matches!(target_plane(&m, &o, 0.1, f64::NAN), Err(TargetStackError::PupilFraction(_))));
        assert!(matches!(target_plane(&m, &o, 0.1, -1.0), Err(TargetStackError::PupilFraction(_))));
        let bad = TargetStackParams { focus_m: Some(vec![0.1, f64::INFINITY]), ..Default::default() };
        assert!(matches!(target_focal_stack(&m, &o, &bad), Err(TargetStackError::Focus { index: 1, .. })));
        for r in [-1.0, f64::NAN, MAX_RADIUS_PX * 2.0] {
            assert!(matches!(DiscKernel::new(r), Err(TargetStackError::Radius(_))));
        }
        // An empty MPI is black, not NaN.
        let s = target_plane(&m, &o, 0.1, 1.0).unwrap();
        assert!(s.iter().all(|p| p.data().iter().all(|&v| v == 0.0)));
    }
}
