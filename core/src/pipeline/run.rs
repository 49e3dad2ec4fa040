//! The overlapped-band pipeline: C-RSD steps and occlusion compositing over one band, then the front rows.

use crate::error::LengthError;
use num_complex::Complex32;

use super::{Geometry, MpiSource, PipelineError, SourceRow};
use crate::crsd::{CrsdArith, RowSource};
use crate::optics::Colour;
use crate::phase::{PhasorTable, RandomPhase};

/// What the frames of one colour composite with: the phases, the gap kernels and the skipping switch.
#[derive(Debug)]
pub struct Layers<'a, C: CrsdArith> {
    /// The colour.
    pub colour: Colour,
    /// The random phase generator.
    pub phases: RandomPhase,
    /// The unit phasor table.
    pub table: &'a PhasorTable,
    /// Prepared taps of the gap before layer `l` at index `l - 1` (`layers - 1` of them).
    pub taps: &'a [C::Taps],
    /// Skip work on zero fields and transparent rows (the output is bit-identical either way).
    pub skip: bool,
    /// Merged steps across runs of transparent layers, used only with `skip` (empty: none, and the output
    /// is bit-identical to `skip` off). Where several start at the same layer, the first whose layers in
    /// between are all transparent for this colour and frame is taken.
    pub merged: &'a [MergedStep<C::Taps>],
}

// By hand: a derive would ask `C: Copy` of the arithmetic marker, which the fields do not hold.
impl<C: CrsdArith> Clone for Layers<'_, C> {
    fn clone(&self) -> Self {
        *self
    }
}
impl<C: CrsdArith> Copy for Layers<'_, C> {}

/// One (colour, frame) run: the colour's [`Layers`] and the time-multiplexed frame index (which picks
/// the random phases).
#[derive(Debug)]
pub struct Frame<'a, C: CrsdArith> {
    /// What the colour's frames share.
    pub layers: Layers<'a, C>,
    /// The time-multiplexed frame index.
    pub frame: u32,
}

impl<C: CrsdArith> Clone for Frame<'_, C> {
    fn clone(&self) -> Self {
        *self
    }
}
impl<C: CrsdArith> Copy for Frame<'_, C> {}

/// One C-RSD step across a run of transparent layers: from the field just after layer `from` straight to
/// layer `to` (`from + 2 <= to <= layers - 1`), with taps designed for the sum of the gaps in between
/// ([`crate::kernel::Kernel::merged`], gain-constrained), instead of `to - from` steps with the gap
/// kernels. It is an approximation (the merged kernel is not the product of the gap kernels): its error
/// against chaining and against exact ASM is in docs/ACCURACY.md ("Merged kernels").
#[derive(Clone, Copy, Debug)]
pub struct MergedStep<T> {
    /// The layer the step starts after.
    pub from: u32,
    /// The layer the step lands on (composited as usual).
    pub to: u32,
    /// Prepared taps of the merged kernel (same K and shape as the gap kernels).
    pub taps: T,
}

/// Work counters of a run (pixel-layers, band halos included) and saturations.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct PipelineStats {
    /// Pixel-layers propagated by a C-RSD step.
    pub step_done: u64,
    /// Pixel-layers whose step was skipped (their input rows were zero).
    pub step_skipped: u64,
    /// Pixel-layers composited with a source row.
    pub composite_done: u64,
    /// Pixel-layers whose compositing was skipped (the layer is transparent there).
    pub composite_skipped: u64,
    /// Saturated samples: step components ([`crate::crsd::StepStats`]) plus composited samples.
    pub saturated: u64,
    /// Pixel-layers a merged step passed over (also counted in `step_skipped` and `composite_skipped`).
    pub merged_over: u64,
    /// Merged steps taken (each also counted in `step_done` with its rows).
    pub merged_steps: u64,
}

impl core::ops::AddAssign for PipelineStats {
    /// Adds another run's counters.
    fn add_assign(&mut self, o: PipelineStats) {
        self.step_done += o.step_done;
        self.step_skipped += o.step_skipped;
        self.composite_done += o.composite_done;
        self.composite_skipped += o.composite_skipped;
        self.saturated += o.saturated;
        self.merged_over += o.merged_over;
        self.merged_steps += o.merged_steps;
    }
}

/// A row range `[lo, hi)`; empty when `hi <= lo`.
type Rows = (usize, usize);

fn len(r: Rows) -> usize {
    r.1.saturating_sub(r.0)
}

fn intersect(a: Rows, b: Rows) -> Rows {
    (a.0.max(b.0), a.1.min(b.1))
}

fn hull(a: Rows, b: Rows) -> Rows {
    match (len(a) > 0, len(b) > 0) {
        (true, true) => (a.0.min(b.0), a.1.max(b.1)),
        (true, false) => a,
        _ => b,
    }
}

/// The working-set bytes of a geometry with `C`'s samples ([`super::WorkLens::bytes`]).
pub fn working_set_bytes<C: CrsdArith>(g: &Geometry) -> Result<usize, PipelineError> {
    Ok(g.lens()?.bytes(core::mem::size_of::<C::Sample>()))
}

/// Runs every band of a frame into `front` (`W x H`, row-major): the field just after the last layer.
pub fn run<C: CrsdArith, M: MpiSource + ?Sized>(
    g: &Geometry,
    f: &Frame<'_, C>,
    source: &M,
    samples: &mut [C::Sample],
    reals: &mut [f32],
    front: &mut [Complex32],
) -> Result<PipelineStats, PipelineError> {
    let w = g.width() as usize;
    let expected = w * g.height() as usize;
    if front.len() != expected {
        return Err(PipelineError::Buffer(LengthError::exact("front field", expected, front.len())));
    }
    let mut stats = PipelineStats::default();
    for (b, rows) in front.chunks_mut(w * g.band() as usize).enumerate() {
        stats += run_band(g, f, source, b as u32, samples, reals, rows)?;
    }
    Ok(stats)
}

/// Runs band `band` (output rows `[band B, min((band + 1) B, H))`) into `front_rows` (exactly W times
/// that many rows). `samples` and `reals` hold at least [`Geometry::lens`]'s counts.
#[allow(clippy::too_many_arguments)]
pub fn run_band<C: CrsdArith, M: MpiSource + ?Sized>(
    g: &Geometry,
    f: &Frame<'_, C>,
    source: &M,
    band: u32,
    samples: &mut [C::Sample],
    reals: &mut [f32],
    front_rows: &mut [Complex32],
) -> Result<PipelineStats, PipelineError> {
    let (f, frame) = (&f.layers, f.frame);
    let bands = g.bands();
    if band >= bands {
        return Err(PipelineError::Band { band, bands });
    }
    let n = g.layers() as usize;
    if f.taps.len() != n - 1 {
        return Err(PipelineError::Kernels { expected: n - 1, got: f.taps.len() });
    }
    if let Some(m) = f.merged.iter().find(|m| m.from.saturating_add(2) > m.to || m.to as usize >= n) {
        return Err(PipelineError::Merged { from: m.from, to: m.to, layers: n as u32 });
    }
    let lens = g.lens()?;
    if samples.len() < lens.samples() {
        return Err(PipelineError::Buffer(LengthError::at_least("field samples", lens.samples(), samples.len())));
    }
    if reals.len() < lens.reals {
        return Err(PipelineError::Buffer(LengthError::at_least("source row reals", lens.reals, reals.len())));
    }
    let (w, h, k) = (g.width() as usize, g.height() as usize, g.k() as usize);
    let r = k / 2;
    let y0 = band as usize * g.band() as usize;
    let y1 = (y0 + g.band() as usize).min(h);
    if front_rows.len() != w * (y1 - y0) {
        return Err(PipelineError::Buffer(LengthError::exact("front rows", w * (y1 - y0), front_rows.len())));
    }
    let (field, rest) = samples.split_at_mut(lens.field);
    let (stepbuf, rest) = rest.split_at_mut(lens.step);
    let scratch = &mut rest[..lens.scratch];
    let (amp, rest) = reals.split_at_mut(w);
    let (alpha, rest) = rest.split_at_mut(w);
    let (mut scale, mut bias) = if g.lae() {
        let (s, rest) = rest.split_at_mut(w);
        (Some(s), Some(&mut rest[..w]))
    } else {
        (None, None)
    };

    // Layer l is computed over rows `target(l)`; its step reads `r` rows more on each side.
    let target = |l: usize| -> Rows {
        let m = (n - 1 - l) * r;
        (y0.saturating_sub(m), (y1 + m).min(h))
    };
    let t0 = target(0);
    let pw = w + 2 * r;
    // Field row of absolute row y: y + r - t0.0 (r zero rows above the first row, zero columns beside).
    let frow = |y: usize| y + r - t0.0;
    let used = (len(t0) + 2 * r) * pw;
    field[..used].iter_mut().for_each(|v| *v = C::Sample::default());

    // The instruction set the taps were prepared with also runs the compositing.
    let simd = f.taps.first().map_or(crate::crsd::Simd::BASE, C::simd);
    let mut stats = PipelineStats::default();
    let mut lit: Rows = (0, 0);
    // A merged step in flight: the layer it lands on and its taps.
    let mut jump: Option<(usize, &C::Taps)> = None;
    for l in 0..n {
        let t = target(l);
        let wide = |rows: usize| (rows * w) as u64;
        if let Some((to, _)) = jump
            && l < to
        {
            // Passed over: transparent, and the field stays that of layer `from` until `to`.
            stats.step_skipped += wide(len(t));
            stats.composite_skipped += wide(len(t));
            stats.merged_over += wide(len(t));
            continue;
        }
        // The gap's taps, or those of the merged step landing here (layer 0 has no step).
        let taps = match jump.take() {
            Some((_, taps)) => {
                stats.merged_steps += 1;
                Some(taps)
            }
            None => l.checked_sub(1).and_then(|i| f.taps.get(i)),
        };
        // 1. Propagate the rows that can be non-zero.
        let stepped: Rows = if let Some(taps) = taps {
            let s = if !f.skip {
                t
            } else if len(lit) == 0 {
                (0, 0)
            } else {
                intersect((lit.0.saturating_sub(r), lit.1 + r), t)
            };
            let hs = len(s);
            if hs > 0 {
                let tile = (s.0 - t0.0) * pw..(s.1 + 2 * r - t0.0) * pw;
                // The separable step writes into the field itself where the arithmetic can (output row y
                // lands on field row frow(s.0 + y), column r: the tile's row y + r), else into the step
                // buffer, copied over.
                let in_place = if g.separable() {
                    C::step_separable_in_place(taps, &mut field[tile.clone()], &mut scratch[..w * (hs + k - 1)], w, hs)
                } else {
                    None
                };
                let st = match in_place {
                    Some(st) => st?,
                    None => {
                        let input = &field[tile];
                        let out = &mut stepbuf[..w * hs];
                        let st = if g.separable() {
                            C::step_separable(taps, input, &mut scratch[..w * (hs + k - 1)], out, w, hs)?
                        } else {
                            C::step(taps, input, out, w, hs)?
                        };
                        for (i, src) in out.chunks_exact(w).enumerate() {
                            let o = frow(s.0 + i) * pw + r;
                            field[o..o + w].copy_from_slice(src);
                        }
                        st
                    }
                };
                stats.saturated += st.saturated as u64;
            }
            stats.step_done += wide(hs);
            stats.step_skipped += wide(len(t) - hs);
            s
        } else {
            (0, 0)
        };
        // 2. Composite the rows the layer covers.
        let c = if f.skip {
            match source.occupied_rows(f.colour, frame, l as u32) {
                Some((lo, hi)) => intersect((lo as usize, hi as usize), t),
                None => (0, 0),
            }
        } else {
            t
        };
        let key = f.phases.plane_key(f.colour, frame, l as u32);
        for y in c.0..c.1.max(c.0) {
            let row = SourceRow {
                amplitude: &mut *amp,
                alpha: &mut *alpha,
                lae: match (scale.as_deref_mut(), bias.as_deref_mut()) {
                    (Some(s), Some(b)) => Some((s, b)),
                    _ => None,
                },
            };
            source
                .read_row(f.colour, frame, l as u32, y as u32, row)
                .map_err(|()| PipelineError::Source { layer: l as u32, row: y as u32 })?;
            let o = frow(y) * pw + r;
            let row = RowSource {
                amplitude: amp,
                alpha,
                lae: match (scale.as_deref(), bias.as_deref()) {
                    (Some(s), Some(b)) => Some((s, b)),
                    _ => None,
                },
            };
            // A tile-periodic phase restarts its counter every `piece` columns and `P_y` rows: the row goes
            // in pieces of one period (one piece, the whole row, without a period).
            let (piece, y_counter) = match f.phases.period() {
                Some(p) => ((p.x() as usize).clamp(1, w.max(1)), y as u32 % p.y()),
                None => (w.max(1), y as u32),
            };
            for x0 in (0..w).step_by(piece) {
                let x1 = (x0 + piece).min(w);
                let out = &mut field[o + x0..o + x1];
                stats.saturated += C::composite_row(out, row.cut(x0, x1), key, y_counter, f.table, simd) as u64;
            }
        }
        stats.composite_done += wide(len(c));
        stats.composite_skipped += wide(len(t) - len(c));
        lit = if f.skip { hull(stepped, c) } else { t };
        // 3. Take a merged step from here if the layers it passes over are transparent.
        if f.skip {
            let clear = |from: usize, to: usize| {
                (from + 1..to).all(|j| source.occupied_rows(f.colour, frame, j as u32).is_none())
            };
            jump = f
                .merged
                .iter()
                .find(|m| m.from as usize == l && clear(l, m.to as usize))
                .map(|m| (m.to as usize, &m.taps));
        }
    }
    for (i, dst) in front_rows.chunks_exact_mut(w).enumerate() {
        let o = frow(y0 + i) * pw + r;
        for (d, s) in dst.iter_mut().zip(&field[o..o + w]) {
            let v = C::to_c64(*s);
            *d = Complex32::new(v.re as f32, v.im as f32);
        }
    }
    Ok(stats)
}
