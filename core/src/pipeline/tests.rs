use crate::error::LengthError;
use std::vec;
use std::vec::Vec;

use num_complex::Complex32;

use super::*;
use crate::crsd::{CrsdArith, F32, Q12};
use crate::kernel::{Kernel, KernelSpec};
use crate::optics::Colour;
use crate::phase::{PhasorTable, RandomPhase};

/// A synthetic MPI: per layer, amplitude and alpha planes (W x H).
struct Planes {
    w: usize,
    h: usize,
    amp: Vec<Vec<f32>>,
    alpha: Vec<Vec<f32>>,
}

impl Planes {
    /// Layers `occupied` hold a disc of radius 5 at a layer-dependent centre; the others are empty.
    fn new(w: usize, h: usize, n: usize, occupied: &[usize]) -> Planes {
        Planes::with_centres(w, h, n, occupied, |l| ((3 + 5 * l) % w, (2 + 3 * l) % h))
    }

    /// The same with the disc of layer `l` centred at `centre(l)`.
    fn with_centres(
        w: usize,
        h: usize,
        n: usize,
        occupied: &[usize],
        centre: impl Fn(usize) -> (usize, usize),
    ) -> Planes {
        let mut amp = vec![vec![0.0; w * h]; n];
        let mut alpha = vec![vec![0.0; w * h]; n];
        for &l in occupied {
            let (cx, cy) = centre(l);
            for y in 0..h {
                for x in 0..w {
                    let d2 = (x as i64 - cx as i64).pow(2) + (y as i64 - cy as i64).pow(2);
                    if d2 <= 25 {
                        amp[l][y * w + x] = 0.3 + 0.05 * ((x + y) % 7) as f32;
                        alpha[l][y * w + x] = if d2 == 25 { 0.5 } else { 1.0 };
                    }
                }
            }
        }
        Planes { w, h, amp, alpha }
    }
}

impl MpiSource for Planes {
    fn occupied_rows(&self, _: Colour, _: u32, layer: u32) -> Option<(u32, u32)> {
        let a = self.alpha.get(layer as usize)?;
        let rows: Vec<usize> =
            (0..self.h).filter(|&y| a[y * self.w..(y + 1) * self.w].iter().any(|&v| v != 0.0)).collect();
        Some((*rows.first()? as u32, *rows.last()? as u32 + 1))
    }
    fn read_row(&self, _: Colour, _: u32, layer: u32, y: u32, row: SourceRow<'_>) -> Result<(), ()> {
        let (l, y) = (layer as usize, y as usize);
        let range = y * self.w..(y + 1) * self.w;
        row.amplitude.copy_from_slice(self.amp.get(l).ok_or(())?.get(range.clone()).ok_or(())?);
        row.alpha.copy_from_slice(&self.alpha[l][range]);
        Ok(())
    }
}

/// Separable taps: a 2-D geometry runs them as a 2-D convolution of the same kernel.
fn taps<C: CrsdArith>(n: usize) -> Vec<C::Taps> {
    let spec = KernelSpec { k: 5, ..KernelSpec::recommended(0.25e-3, 520e-9, 10.8e-6) };
    let kernel = Kernel::design(&spec).unwrap();
    (1..n).map(|_| C::prepare(&kernel)).collect()
}

/// A separable geometry without LAE rows (what most of these tests run).
fn separable_geometry(width: u32, height: u32, layers: u32, k: u32, band: u32) -> Geometry {
    Geometry::new(GeometryParams { width, height, layers, k, band, separable: true, lae: false }).unwrap()
}

/// Red layers of seed 1, skipping, with these taps and merged steps (the refusal tests' frame).
fn red_layers<'a, C: CrsdArith>(
    table: &'a PhasorTable,
    taps: &'a [C::Taps],
    merged: &'a [MergedStep<C::Taps>],
) -> Layers<'a, C> {
    Layers { colour: Colour::Red, phases: RandomPhase::new(1), table, taps, skip: true, merged }
}

fn front<C: CrsdArith>(g: &Geometry, src: &Planes, skip: bool, slack: usize) -> (Vec<Complex32>, PipelineStats) {
    let table = PhasorTable::new();
    let t = taps::<C>(g.layers() as usize);
    let f = Frame::<C> {
        layers: Layers {
            colour: Colour::Green,
            phases: RandomPhase::new(3),
            table: &table,
            taps: &t,
            skip,
            merged: &[],
        },
        frame: 0,
    };
    let lens = g.lens().unwrap();
    let mut samples = vec![C::Sample::default(); lens.samples() + slack];
    let mut reals = vec![0.0f32; lens.reals];
    let mut out = vec![Complex32::new(0.0, 0.0); src.w * src.h];
    let stats = run::<C, _>(g, &f, src, &mut samples, &mut reals, &mut out).unwrap();
    (out, stats)
}

#[test]
fn bands_skipping_and_arithmetic_agree() {
    let (w, h, n) = (24usize, 20usize, 6u32);
    let src = Planes::new(w, h, n as usize, &[2, 3, 5]);
    let full = separable_geometry(w as u32, h as u32, n, 5, 64);
    let (a, sa) = front::<Q12>(&full, &src, false, 0);
    assert!(a.iter().any(|v| v.norm() > 0.1));
    for band in [1, 3, 7, 20] {
        let g = separable_geometry(w as u32, h as u32, n, 5, band);
        for skip in [false, true] {
            let (b, s) = front::<Q12>(&g, &src, skip, 0);
            assert_eq!(a, b, "band {band} skip {skip}");
            if skip {
                assert!(s.step_skipped > 0 && s.composite_skipped > 0, "{s:?}");
            }
        }
    }
    assert_eq!(sa.step_skipped + sa.composite_skipped, 0);
    // f32 and Q4.12 agree to the fixed-point error.
    let (f, _) = front::<F32>(&full, &src, true, 0);
    let num: f32 = a.iter().zip(&f).map(|(x, y)| (x - y).norm_sqr()).sum();
    let den: f32 = f.iter().map(|y| y.norm_sqr()).sum();
    assert!((num / den).sqrt() < 3e-3, "{}", (num / den).sqrt());
    // The 2-D step of the same kernel gives the separable step's field to f32 rounding.
    let g2 = Geometry::new(GeometryParams {
        width: w as u32,
        height: h as u32,
        layers: n,
        k: 5,
        band: 4,
        separable: false,
        lae: false,
    })
    .unwrap();
    let (f2, _) = front::<F32>(&g2, &src, true, 0);
    let num: f32 = f2.iter().zip(&f).map(|(x, y)| (x - y).norm_sqr()).sum();
    assert!((num / den).sqrt() < 1e-5);
}

#[test]
fn empty_scene_costs_nothing() {
    let src = Planes::new(16, 12, 4, &[]);
    let g = separable_geometry(16, 12, 4, 5, 5);
    let (out, s) = front::<Q12>(&g, &src, true, 0);
    assert!(out.iter().all(|v| *v == Complex32::new(0.0, 0.0)));
    assert_eq!(s.step_done + s.composite_done, 0);
}

#[test]
fn exact_working_set_and_short_buffers() {
    let g = separable_geometry(16, 12, 4, 5, 5);
    let lens = g.lens().unwrap();
    // R = min(5 + 3 * 4, 12) = 12
    assert_eq!(lens, WorkLens { field: 20 * 16, step: 16 * 12, scratch: 16 * 16, reals: 32 });
    assert_eq!(working_set_bytes::<Q12>(&g).unwrap(), (320 + 192 + 256) * 4 + 32 * 4);
    let src = Planes::new(16, 12, 4, &[1]);
    let table = PhasorTable::new();
    let t = taps::<Q12>(4);
    let f = Frame { layers: red_layers::<Q12>(&table, &t, &[]), frame: 1 };
    let mut out = vec![Complex32::new(0.0, 0.0); 16 * 12];
    let mut s = vec![Default::default(); lens.samples() - 1];
    let mut r = vec![0.0; lens.reals];
    let e = run::<Q12, _>(&g, &f, &src, &mut s, &mut r, &mut out);
    assert_eq!(
        e,
        Err(PipelineError::Buffer(LengthError::at_least("field samples", lens.samples(), lens.samples() - 1)))
    );
    let mut s = vec![Default::default(); lens.samples()];
    let mut r1 = vec![0.0; lens.reals - 1];
    assert!(matches!(run::<Q12, _>(&g, &f, &src, &mut s, &mut r1, &mut out), Err(PipelineError::Buffer { .. })));
    assert!(run::<Q12, _>(&g, &f, &src, &mut s, &mut r, &mut out).is_ok());
    assert!(matches!(run::<Q12, _>(&g, &f, &src, &mut s, &mut r, &mut out[1..]), Err(PipelineError::Buffer { .. })));
    assert!(matches!(
        run_band::<Q12, _>(&g, &f, &src, 3, &mut s, &mut r, &mut out),
        Err(PipelineError::Band { band: 3, bands: 3 })
    ));
    let f2 = Frame { layers: Layers { taps: &t[1..], ..f.layers }, ..f };
    assert!(matches!(run::<Q12, _>(&g, &f2, &src, &mut s, &mut r, &mut out), Err(PipelineError::Kernels { .. })));
    // A geometry whose K differs from the taps is a typed step error, not a panic.
    let g7 = separable_geometry(16, 12, 4, 7, 5);
    let l7 = g7.lens().unwrap();
    let mut s7 = vec![Default::default(); l7.samples()];
    let f = Frame { layers: Layers { taps: &t, ..f.layers }, ..f };
    assert!(matches!(run::<Q12, _>(&g7, &f, &src, &mut s7, &mut r, &mut out), Err(PipelineError::Step(_))));
}

#[test]
fn bad_geometry_is_an_error() {
    let ok = GeometryParams { width: 4, height: 4, layers: 2, k: 5, band: 1, separable: true, lae: false };
    assert!(Geometry::new(ok).is_ok());
    for (what, value, bad) in [
        ("width", 0, GeometryParams { width: 0, ..ok }),
        ("kernel size", 4, GeometryParams { k: 4, ..ok }),
        ("layers", 0, GeometryParams { layers: 0, ..ok }),
        ("band height", 0, GeometryParams { band: 0, ..ok }),
    ] {
        assert_eq!(Geometry::new(bad), Err(PipelineError::Geometry { what, value }));
    }
    assert_eq!(separable_geometry(4, 4, 2, 5, 9).band(), 4);
}

/// A K = 9 separable kernel whose 1-D taps are `g[0..=r]` (zero beyond).
fn kernel_9(g: &[num_complex::Complex64]) -> Kernel {
    use crate::kernel::MAX_R;
    let mut taps = [num_complex::Complex64::new(0.0, 0.0); MAX_R + 1];
    taps[..g.len()].copy_from_slice(g);
    let spec = KernelSpec { k: 9, ..KernelSpec::recommended(0.25e-3, 520e-9, 10.8e-6) };
    Kernel::from_parts(spec, [num_complex::Complex64::new(0.0, 0.0); crate::kernel::MAX_DISTINCT], Some(taps))
}

#[test]
fn merged_steps_equal_chained_steps_when_their_kernel_is_the_product() {
    // Gap kernel: the designed K = 5 taps inside a K = 9 kernel (outer taps zero). Merged kernel over two
    // gaps: its exact square, the 1-D self-convolution (radius 4, still separable and symmetric), so the
    // merged step computes the same linear map as two gap steps and only f32 rounding differs.
    use num_complex::Complex64;
    let k5 = Kernel::design(&KernelSpec { k: 5, ..KernelSpec::recommended(0.25e-3, 520e-9, 10.8e-6) }).unwrap();
    let g: Vec<Complex64> = (0..=2).map(|d| k5.tap_1d(d).unwrap()).collect();
    let g1 = |d: i32| if d.unsigned_abs() <= 2 { g[d.unsigned_abs() as usize] } else { Complex64::new(0.0, 0.0) };
    let g2: Vec<Complex64> = (0..=4).map(|d| (-2..=2).map(|j| g1(j) * g1(d - j)).sum()).collect();
    let (gap, two) = (kernel_9(&g), kernel_9(&g2));
    // Content on layers 1, 5 and 6: runs of empty layers 2-4 (1 -> 5: four gaps) and 7-8 (6 -> 8: two).
    // The discs (radius 5) sit near the centre and the field spreads 2 px per gap, so it stays 5 + 7 x 2
    // + 3 = 22 px from the centre, inside the 60 x 52 frame: the chained steps, which drop what leaves
    // the frame after every step, and the merged ones, which do not, see the same field.
    let (w, h, n) = (60usize, 52usize, 9u32);
    let src = Planes::with_centres(w, h, n as usize, &[1, 5, 6], |l| (27 + l / 2, 24 + l / 3));
    let taps: Vec<_> = (1..n).map(|_| F32::prepare(&gap)).collect();
    let merged: Vec<MergedStep<_>> = [(1, 3), (3, 5), (6, 8)]
        .into_iter()
        .map(|(from, to)| MergedStep { from, to, taps: F32::prepare(&two) })
        .collect();
    let table = PhasorTable::new();
    let run_with = |band: u32, merged: &[MergedStep<_>], skip: bool| {
        let g = separable_geometry(w as u32, h as u32, n, 9, band);
        let f = Frame::<F32> {
            layers: Layers {
                colour: Colour::Blue,
                phases: RandomPhase::new(5),
                table: &table,
                taps: &taps,
                skip,
                merged,
            },
            frame: 2,
        };
        let lens = g.lens().unwrap();
        let (mut s, mut r) = (vec![Default::default(); lens.samples()], vec![0.0f32; lens.reals]);
        let mut out = vec![Complex32::new(0.0, 0.0); w * h];
        let stats = run::<F32, _>(&g, &f, &src, &mut s, &mut r, &mut out).unwrap();
        (out, stats)
    };
    let (chained, sc) = run_with(64, &[], true);
    let den: f32 = chained.iter().map(|v| v.norm_sqr()).sum();
    assert!(den > 1.0, "{den}");
    assert_eq!(sc.merged_steps, 0);
    // Merging is off without skipping (and then bit-identical to no merged steps).
    assert_eq!(run_with(64, &merged, false).0, run_with(64, &[], false).0);
    let (whole, _) = run_with(64, &merged, true);
    for band in [64, 5, 2] {
        let (m, s) = run_with(band, &merged, true);
        // Bands compute the same rows from the same rows: bit-identical to one band, merged or not.
        assert_eq!(m, whole, "band {band}");
        let num: f32 = m.iter().zip(&chained).map(|(a, b)| (a - b).norm_sqr()).sum();
        assert!((num / den).sqrt() < 1e-6, "band {band}: {}", (num / den).sqrt());
        let bands = h.div_ceil(band.min(h as u32) as usize) as u64;
        assert_eq!(s.merged_steps, 3 * bands, "band {band}: {s:?}");
        // Passed over per band: layers 2, 4 and 7 over their target rows (the whole frame at one band).
        if band == 64 {
            assert_eq!(s.merged_over, 3 * (w * h) as u64);
            // Every pixel-layer is either stepped or skipped, and the merged run steps fewer.
            assert_eq!(s.step_done + s.step_skipped, sc.step_done + sc.step_skipped);
            assert!(s.step_done < sc.step_done, "{s:?} vs {sc:?}");
        }
    }
    // A merged step is not taken where a layer it would pass over has content (layer 5 of 4 -> 6).
    let (m, s) = run_with(64, &[MergedStep { from: 4, to: 6, taps: F32::prepare(&two) }], true);
    assert_eq!((m, s.merged_steps), (chained, 0));
}

#[test]
fn merged_steps_outside_the_layers_are_refused() {
    let src = Planes::new(16, 12, 4, &[0]);
    let g = separable_geometry(16, 12, 4, 5, 12);
    let t = taps::<Q12>(4);
    let table = PhasorTable::new();
    let lens = g.lens().unwrap();
    let (mut s, mut r) = (vec![Default::default(); lens.samples()], vec![0.0f32; lens.reals]);
    let mut out = vec![Complex32::new(0.0, 0.0); 16 * 12];
    for (from, to) in [(0, 1), (1, 4), (2, 2), (3, 1), (u32::MAX, 3)] {
        let merged = [MergedStep { from, to, taps: t[0] }];
        let f = Frame { layers: red_layers::<Q12>(&table, &t, &merged), frame: 0 };
        assert_eq!(
            run::<Q12, _>(&g, &f, &src, &mut s, &mut r, &mut out),
            Err(PipelineError::Merged { from, to, layers: 4 }),
            "{from} -> {to}"
        );
    }
}

/// Q4.12 with the trait's defaults for the row compositing (the scalar loop over `Q12::blend`) and the
/// in-place step (none: the step into a buffer and the copy): the pipeline as it was before both.
struct Q12Reference;

crate::crsd::q12_variant!(Q12Reference, step_separable: Q12::step_separable, blend: Q12::blend_q12);

#[test]
fn row_compositing_and_in_place_steps_equal_the_scalar_pipeline() {
    // The whole pipeline with the Q4.12 row compositing and the in-place separable step against the same
    // pipeline through the scalar loop and the step buffer: equal front fields bit for bit and equal
    // counters (saturations included), over bands shorter and longer than a strip, skipping on and off,
    // a scene wider than several compositing blocks with alphas outside [0, 1], NaN and infinite alphas
    // and amplitudes large enough to saturate.
    let (w, h, n) = (150usize, 70usize, 6u32);
    let mut src = Planes::with_centres(w, h, n as usize, &[0, 2, 3, 5], |l| ((20 + 23 * l) % w, (9 + 11 * l) % h));
    for (i, (a, v)) in src.alpha[3].iter_mut().zip(src.amp[3].iter_mut()).enumerate() {
        match i % 11 {
            0 => *a = f32::NAN,
            1 => *a = -0.5,
            2 => *a = 1.7,
            3 => *a = f32::INFINITY,
            4 => *v = 9.0,
            5 => {
                *a = 0.8;
                *v = 20.0;
            }
            _ => {}
        }
    }
    let mut saturated = 0;
    for band in [7u32, 40, 70] {
        let g = separable_geometry(w as u32, h as u32, n, 5, band);
        for skip in [false, true] {
            let (a, sa) = front::<Q12>(&g, &src, skip, 0);
            let (b, sb) = front::<Q12Reference>(&g, &src, skip, 0);
            assert!(a == b, "band {band} skip {skip}: front fields differ");
            assert_eq!(sa, sb, "band {band} skip {skip}");
            saturated += sa.saturated;
        }
    }
    assert!(saturated > 0, "the scene must saturate");
}
