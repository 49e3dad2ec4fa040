//! The streaming driver (the first stage of the engine's entry point, `rph_core::Plan::front_with`, and
//! `rph_core::pipeline::run_band`) on arbitrary geometry, kernels and MPI rows, through both arithmetics.
//!
//! Checks: no panic; geometry and buffer refusals are typed; a failing or lying source gives a typed
//! error or a result, never a panic; every band height gives the whole-frame result bit for bit; skipping on
//! and off give the same output bit for bit when the source reports its occupied rows truthfully; F32 output
//! is finite for sane rows; merged steps out of range are refused, and in range keep bands bit-identical;
//! and **every saturation is counted**: when Q12 reports none, its front field is
//! within the derived rounding bound of the F32 run (an uncounted overflow would land far outside it).
#![no_main]
use std::sync::atomic::{AtomicU32, Ordering};

use arbitrary::Arbitrary;
use libfuzzer_sys::fuzz_target;
use num_complex::Complex32;
use rph_core::crsd::{CrsdArith, F32, Q12};
use rph_core::hologram::{BandWork, InOrder, Plan, Quantiser};
use rph_core::kernel::{Design, Kernel, KernelSpec};
use rph_core::optics::Colour;
use rph_core::phase::{Period, PhasorTable, RandomPhase};
use rph_core::pipeline::{
    Frame, Geometry, GeometryParams, Layers, MergedStep, MpiSource, PipelineError, SourceRow, run_band,
};
use rph_fuzz::{k_of, kernel_file};

#[derive(Arbitrary, Debug)]
struct Input {
    width: u8,
    height: u8,
    layers: u8,
    k: u8,
    band: u8,
    separable: bool,
    lae: bool,
    /// Designed band-fit kernels (gain <= 1) or arbitrary symmetric taps in [-2, 2) per gap.
    designed: bool,
    /// Rows as raw f32 bit patterns (NaN, infinities, huge) instead of mapped sane values.
    raw_values: bool,
    colour: u8,
    frame: u8,
    seed: u64,
    /// A tile period of the random phase (columns, rows; 0 in either: none), so that rows composited one
    /// period at a time meet every check below too.
    period: Option<(u8, u8)>,
    taps: Vec<(i16, i16)>,
    values: Vec<u32>,
    /// Report these rows as one layer's occupied rows, whatever the truth.
    lie: Option<(u8, u8, u8)>,
    /// The `read_row` call (counted from 0) that fails.
    fail_at: Option<u16>,
    /// Merged steps (from, to), taken modulo `layers + 2` (so some are out of range), with the taps of
    /// the gap before `to` (or the first gap).
    merged: Vec<(u8, u8)>,
}

/// An MPI from the fuzzer's values: layer l covers rows `[lo, hi)` (or nothing), alpha and amplitude per pixel.
struct Source<'a> {
    w: u32,
    h: u32,
    raw: bool,
    values: &'a [u32],
    lie: Option<(u32, u32, u32)>,
    fail_at: Option<u32>,
    calls: AtomicU32,
}

impl Source<'_> {
    fn value(&self, i: usize) -> u32 {
        if self.values.is_empty() { 0 } else { self.values[i % self.values.len()] }
    }
    /// The rows layer `layer` may cover (before per-pixel alpha), or `None`.
    fn span(&self, layer: u32) -> Option<(u32, u32)> {
        let code = self.value(layer as usize * 7919);
        if (code >> 16) % 4 == 0 {
            return None;
        }
        let lo = code % self.h;
        Some((lo, (lo + 1 + (code >> 8) % self.h).min(self.h)))
    }
    fn pixel(&self, layer: u32, y: u32, x: u32, plane: u32) -> u32 {
        self.value((((layer * self.h + y) * self.w + x) * 4 + plane) as usize)
    }
    fn alpha(&self, layer: u32, y: u32, x: u32) -> f32 {
        match self.span(layer) {
            Some((lo, hi)) if (lo..hi).contains(&y) => {
                let v = self.pixel(layer, y, x, 1);
                if self.raw {
                    f32::from_bits(v)
                } else if v & 0xFF < 96 {
                    0.0
                } else {
                    ((v & 0xFF) - 96) as f32 / 159.0
                }
            }
            _ => 0.0,
        }
    }
    /// What the pipeline treats as covered: a finite alpha above 0.
    fn truly_occupied(&self, layer: u32) -> Option<(u32, u32)> {
        let rows: Vec<u32> = (0..self.h)
            .filter(|&y| (0..self.w).any(|x| self.alpha(layer, y, x).is_finite() && self.alpha(layer, y, x) > 0.0))
            .collect();
        Some((*rows.first()?, rows.last()? + 1))
    }
}

impl MpiSource for Source<'_> {
    fn occupied_rows(&self, _: Colour, _: u32, layer: u32) -> Option<(u32, u32)> {
        match self.lie {
            Some((l, lo, hi)) if l == layer => Some((lo, hi)),
            _ => self.truly_occupied(layer),
        }
    }
    fn read_row(&self, _: Colour, _: u32, layer: u32, y: u32, mut row: SourceRow<'_>) -> Result<(), ()> {
        let n = self.calls.fetch_add(1, Ordering::Relaxed);
        if self.fail_at == Some(n) {
            return Err(());
        }
        for x in 0..self.w {
            let (a, s, b) = (self.pixel(layer, y, x, 0), self.pixel(layer, y, x, 2), self.pixel(layer, y, x, 3));
            row.alpha[x as usize] = self.alpha(layer, y, x);
            row.amplitude[x as usize] = if self.raw { f32::from_bits(a) } else { (a & 0xFFFF) as f32 / 65535.0 };
            if let Some((scale, bias)) = row.lae.as_mut().map(|(s, b)| (&mut **s, &mut **b)) {
                if self.raw {
                    scale[x as usize] = f32::from_bits(s);
                    bias[x as usize] = f32::from_bits(b);
                } else {
                    scale[x as usize] = 0.5 + (s & 0xFF) as f32 / 255.0;
                    bias[x as usize] = (b & 0xFF) as f32 / 1020.0;
                }
            }
        }
        Ok(())
    }
}

thread_local! {
    static DESIGNED: std::cell::RefCell<std::collections::HashMap<(u32, bool), Kernel>> = Default::default();
}

fn designed(k: u32, separable: bool) -> Kernel {
    DESIGNED.with(|c| {
        *c.borrow_mut().entry((k, separable)).or_insert_with(|| {
            let spec = KernelSpec {
                k,
                design: Design::BandFit,
                separable,
                ..KernelSpec::recommended(0.25e-3, 520e-9, 10.8e-6)
            };
            Kernel::design(&spec).expect("the recommended spec designs")
        })
    })
}

/// Up to six merged steps from the fuzzer's pairs, taken modulo `n + 2` (some out of range), each with the
/// taps of the gap before its `to` (clamped to the gaps there are).
fn merged_steps<T: Copy>(pairs: &[(u8, u8)], n: u32, taps: &[T]) -> Vec<MergedStep<T>> {
    pairs
        .iter()
        .take(6)
        .map(|&(a, b)| {
            let (from, to) = (a as u32 % (n + 2), b as u32 % (n + 2));
            MergedStep { from, to, taps: taps[(to.max(1) as usize - 1).min(taps.len() - 1)] }
        })
        .collect()
}

/// Runs the whole frame's front field with `band`-row bands through the engine's entry point; `Err` as the
/// pipeline gives it.
fn frame<C: CrsdArith>(
    g: &Geometry,
    f: &Frame<'_, C>,
    src: &Source<'_>,
) -> Result<(Vec<Complex32>, rph_core::pipeline::PipelineStats), PipelineError>
where
    C::Sample: Send,
    C::Taps: Sync,
{
    let lens = g.lens()?;
    let mut samples = vec![C::Sample::default(); lens.samples()];
    let mut reals = vec![0f32; lens.reals];
    let mut front = vec![Complex32::new(0.0, 0.0); (g.width() * g.height()) as usize];
    src.calls.store(0, Ordering::Relaxed);
    let plan = Plan::<C> {
        geometry: *g,
        layers: f.layers,
        quantiser: Quantiser { levels: None, fast: true, level_phases: &[] },
    };
    let bands = &mut [BandWork { samples: &mut samples, reals: &mut reals }];
    let stats = plan.front_with(&mut InOrder, f.frame, src, bands, &mut front)?;
    Ok((front, stats))
}

/// `base` with these merged steps and skipping switch, at frame `frame`.
fn frame_of<'a, C: CrsdArith>(
    base: &Layers<'a, C>,
    merged: &'a [MergedStep<C::Taps>],
    skip: bool,
    frame: u32,
) -> Frame<'a, C> {
    Frame { layers: Layers { merged, skip, ..*base }, frame }
}

fuzz_target!(|inp: Input| {
    let (w, h) = (inp.width as u32 % 24 + 1, inp.height as u32 % 20 + 1);
    let n = inp.layers as u32 % 8 + 1;
    let k = k_of(inp.k);
    let band = inp.band as u32 % (h + 2) + 1;
    let params = GeometryParams { width: w, height: h, layers: n, k, band, separable: inp.separable, lae: inp.lae };
    let Ok(g) = Geometry::new(params) else { return };
    let whole = Geometry::new(GeometryParams { band: h, ..params }).expect("same geometry, one band");
    let kernels: Vec<Kernel> = (0..n.saturating_sub(1) as usize)
        .map(|gap| {
            if inp.designed {
                designed(k, inp.separable)
            } else {
                let rotated: Vec<(i16, i16)> =
                    inp.taps.iter().cycle().skip(gap).take(inp.taps.len()).copied().collect();
                Kernel::from_bytes(&kernel_file(k, inp.separable, Design::BandFit, &rotated)).expect("well-formed file")
            }
        })
        .collect();
    let colour = Colour::ALL[inp.colour as usize % 3];
    let table = PhasorTable::new();
    let lie = inp.lie.map(|(l, lo, hi)| (l as u32 % n, lo as u32 % (h + 2), hi as u32 % (h + 2)));
    let src = Source {
        w,
        h,
        raw: inp.raw_values,
        values: &inp.values,
        lie,
        fail_at: inp.fail_at.map(u32::from),
        calls: AtomicU32::new(0),
    };
    let q_taps: Vec<_> = kernels.iter().map(Q12::prepare).collect();
    let f_taps: Vec<_> = kernels.iter().map(F32::prepare).collect();
    let period = inp.period.and_then(|(x, y)| Period::new(x as u32, y as u32));
    let phases = RandomPhase::with_period(inp.seed, period);
    let q_layers = Layers::<Q12> { colour, phases, table: &table, taps: &q_taps, skip: true, merged: &[] };
    let f_layers = Layers::<F32> { colour, phases, table: &table, taps: &f_taps, skip: true, merged: &[] };
    let frame_no = inp.frame as u32;
    let fq = |skip| frame_of(&q_layers, &[], skip, frame_no);
    let ff = |skip| frame_of(&f_layers, &[], skip, frame_no);

    // Merged steps: a typed refusal when one is out of range; otherwise a result (or a source error), bands
    // bit-identical to one band, and no merged step without skipping.
    if !q_taps.is_empty() && !inp.merged.is_empty() {
        let (qm, fm) = (merged_steps(&inp.merged, n, &q_taps), merged_steps(&inp.merged, n, &f_taps));
        let valid = qm.iter().all(|m| m.from + 2 <= m.to && m.to < n);
        let fqm = frame_of(&q_layers, &qm, true, frame_no);
        let q = frame(&g, &fqm, &src);
        if !valid {
            assert!(matches!(q, Err(PipelineError::Merged { .. })), "{q:?}");
        } else if let Ok((qf, qs)) = q {
            if lie.is_none() && inp.fail_at.is_none() {
                let (q1, q1s) = frame(&whole, &fqm, &src).expect("the one-band merged run");
                assert!(q1 == qf, "band {band} differs from the whole frame with merged steps (Q12)");
                assert_eq!(qs.merged_steps > 0, q1s.merged_steps > 0);
                let (f1, _) = frame(&whole, &frame_of(&f_layers, &fm, true, frame_no), &src).expect("F32 merged");
                if !inp.raw_values {
                    assert!(f1.iter().all(|v| v.re.is_finite() && v.im.is_finite()), "F32 merged output not finite");
                }
            }
            let off = frame(&g, &frame_of(&q_layers, &qm, false, frame_no), &src);
            if let (Ok((a, s)), Ok((b, _))) = (off, frame(&g, &fq(false), &src)) {
                assert!(a == b && s.merged_steps == 0, "merged steps taken without skipping");
            }
        } else {
            assert!(matches!(q, Err(PipelineError::Source { .. })), "{q:?}");
        }
    }

    // Typed refusals of short buffers, a wrong front length and a band past the end.
    let lens = g.lens().expect("a built geometry has lengths");
    let mut samples = vec![Default::default(); lens.samples()];
    let mut reals = vec![0f32; lens.reals];
    let mut rows = vec![Complex32::new(0.0, 0.0); (w * band.min(h)) as usize];
    if lens.samples() > 0 {
        let r = run_band::<Q12, _>(&g, &fq(true), &src, 0, &mut samples[1..], &mut reals, &mut rows);
        assert!(matches!(r, Err(PipelineError::Buffer { .. })), "{r:?}");
    }
    let r = run_band::<Q12, _>(&g, &fq(true), &src, 0, &mut samples, &mut reals[1..], &mut rows);
    assert!(matches!(r, Err(PipelineError::Buffer { .. })), "{r:?}");
    let r = run_band::<Q12, _>(&g, &fq(true), &src, g.bands(), &mut samples, &mut reals, &mut rows);
    assert!(matches!(r, Err(PipelineError::Band { .. })), "{r:?}");

    let q = frame(&g, &fq(true), &src);
    let honest = lie.is_none() && inp.fail_at.is_none();
    let Ok((qf, qs)) = q else {
        // Only the source may fail a well-formed run.
        assert!(matches!(q, Err(PipelineError::Source { .. })), "{q:?}");
        return;
    };
    if !honest {
        return;
    }
    // Bands and skipping change nothing.
    let (q1, _) = frame(&whole, &fq(true), &src).expect("the one-band run");
    assert!(q1 == qf, "band {band} differs from the whole frame (Q12)");
    let (q0, q0s) = frame(&g, &fq(false), &src).expect("the run without skipping");
    assert!(q0 == qf, "skipping changed the Q12 output");
    assert_eq!(q0s.saturated, qs.saturated);
    let (f1, _) = frame(&g, &ff(true), &src).expect("the F32 run");
    let (f0, _) = frame(&whole, &ff(false), &src).expect("the F32 one-band run without skipping");
    assert!(
        f0.iter().zip(&f1).all(|(a, b)| a.re.to_bits() == b.re.to_bits() && a.im.to_bits() == b.im.to_bits())
            || f1.iter().any(|v| !v.re.is_finite() || !v.im.is_finite()),
        "F32 bands or skipping changed the output"
    );
    if inp.raw_values {
        return;
    }
    assert!(f1.iter().all(|v| v.re.is_finite() && v.im.is_finite()), "F32 output not finite for sane rows");
    if qs.saturated > 0 || !inp.designed {
        return;
    }
    // No saturation reported: Q12 must be within the rounding bound of F32. In L2 over the frame a bounded
    // kernel (max |G| <= 1) and the compositing (1 - alpha <= 1) do not grow an error, so the error is at most
    // the sum over layers of what each adds: half an LSB (2^-13) per component per rounding (two passes and
    // one composite: 3 sqrt 2 2^-13 per sample), plus the Q1.15 tap rounding, max |dG| <= K^2 2^-16 sqrt 2,
    // times the field, whose L2 norm is at most l sqrt(W H) max amplitude (max amplitude <= 1.5: 1.5 x 1 +
    // 0.25 with the LAE's scale and bias).
    let (samples_n, nf) = ((w * h) as f64, n as f64);
    let per_layer = samples_n.sqrt() * (3.0 * 2f64.sqrt() * 2f64.powi(-13));
    let tap = (k * k) as f64 * 2f64.powi(-16) * 2f64.sqrt();
    let bound = nf * per_layer + tap * nf * nf * samples_n.sqrt() * 1.75 + 1e-9;
    let err: f64 = qf
        .iter()
        .zip(&f1)
        .map(|(a, b)| ((a.re - b.re) as f64).powi(2) + ((a.im - b.im) as f64).powi(2))
        .sum::<f64>()
        .sqrt();
    assert!(err <= bound, "unsaturated Q12 is {err} from F32 (bound {bound})");
});
