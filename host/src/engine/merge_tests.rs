//! Merged steps in the host engine: where they go, and how far they move the front field.

use rph_core::crsd::F32;
use rph_core::optics::Colour;

use super::*;
use crate::mpi::{Mpi, MpiLayer};

#[test]
fn plan_cuts_each_empty_run_from_its_start() {
    let occ = |s: &str| s.chars().map(|c| c == '#').collect::<Vec<_>>();
    // Nothing before the first content; 2 -> 6 as 3 gaps merged and 1 kept; 6 -> 8; 8 -> 12 (the last
    // layer) as 3 merged and 1 kept.
    assert_eq!(merge_plan(&occ("..#...#.#...."), 3), vec![(2, 5), (6, 8), (8, 11)]);
    assert_eq!(merge_plan(&occ("#...#"), 2), vec![(0, 2), (2, 4)]);
    assert_eq!(merge_plan(&occ("#...#"), 4), vec![(0, 4)]);
    assert_eq!(merge_plan(&occ("##.##"), 4), vec![(1, 3)]);
    assert!(merge_plan(&occ("#####"), 4).is_empty());
    assert!(merge_plan(&occ("#...#"), 1).is_empty());
    assert!(merge_plan(&occ("....."), 4).is_empty());
    assert!(merge_plan(&occ("....#"), 4).is_empty());
    assert_eq!(merge_plan(&occ("#"), 4), vec![]);
    // Every piece stays inside a run: the layers strictly between from and to are empty.
    let o = occ("#..#.....#...#......");
    for (from, to) in merge_plan(&o, 3) {
        assert!(to - from >= 2 && to - from <= 3 && (to as usize) < o.len());
        assert!((from + 1..to).all(|l| !o[l as usize]), "{from} -> {to}");
    }
}

/// `sup |a(u) - b(u)|` over the whole sampled band (fractions of Nyquist on a 201 x 201 grid).
fn sup_difference(
    a: impl Fn(f64, f64) -> num_complex::Complex64,
    b: impl Fn(f64, f64) -> num_complex::Complex64,
) -> f64 {
    let n = 201;
    let u = |i: usize| 2.0 * i as f64 / (n - 1) as f64 - 1.0;
    (0..n * n).map(|i| (a(u(i % n), u(i / n)) - b(u(i % n), u(i / n))).norm()).fold(0.0, f64::max)
}

#[test]
fn merged_front_stays_within_the_kernel_difference_bound() {
    // A sparse scene: content on layers 2 and 9 of 21, nothing after; merged steps of up to 3 gaps.
    // Bound: every step and compositing is non-expanding (|G| <= 1 for the gain-bounded kernels, |1 - a|
    // <= 1), so the front moves by at most sum over merged steps of sup|M - G^m| times the norm of the
    // field entering it, and that norm is at most the sum of the norms of what was composited before:
    // ||E_2|| before 9, ||E_2|| + ||E_9|| after. f32 arithmetic: rounding is far below the bound.
    let optics = crate::config::optics_from_str("[slm]\nwidth = 96\nheight = 64\n", "test").expect("optics");
    let (w, h, n) = (96usize, 64usize, optics.layer_count() as usize);
    let diopters: Vec<f64> = optics.layers().map(|l| l.diopter).collect();
    let mut layers: Vec<MpiLayer> = (0..n).map(|_| MpiLayer::transparent(w, h)).collect();
    let mut emitted = [0.0f64; 2];
    for (i, &l) in [2usize, 9].iter().enumerate() {
        let layer = &mut layers[l];
        for y in 16 + 8 * i..44 + 4 * i {
            for x in 20 + 10 * i..70 {
                let a = 0.4 + 0.3 * (((x * 7 + y * 3 + l) % 11) as f32 / 11.0);
                layer.alpha.row_mut(y)[x] = 1.0;
                for c in 0..3 {
                    layer.colour[c].row_mut(y)[x] = a * a;
                }
                emitted[i] += (a * a) as f64;
            }
        }
    }
    let mpi = Mpi::new(diopters, layers).expect("mpi");
    let colour = Colour::Green;
    // One band, so that each merged step is counted once.
    let base = EngineOptions {
        arithmetic: Arithmetic::F32,
        split_bands: false,
        ..EngineOptions::new(vec![colour], 1, 7, Levels::Continuous)
    };
    let kernels = gap_kernels(&optics, colour, &base).expect("kernels");
    let (chained, sc) = front_field::<F32>(&mpi, &optics, colour, 0, &kernels, &base).expect("chained");
    let merged_options = EngineOptions { merge_gaps: 3, ..base.clone() };
    let (merged, sm) = front_field::<F32>(&mpi, &optics, colour, 0, &kernels, &merged_options).expect("merged");
    // 2 -> 9 is 3 + 3 + 1 gaps (two merged steps); 9 -> 20 is 3 + 3 + 3 + 2 (four).
    assert_eq!((sc.merged_steps, sm.merged_steps), (0, 6), "{sm:?}");
    let plan = merge_plan(&(0..n).map(|l| l == 2 || l == 9).collect::<Vec<_>>(), 3);
    assert_eq!(plan, vec![(2, 5), (5, 8), (9, 12), (12, 15), (15, 18), (18, 20)]);
    let mut bound = 0.0;
    for &(from, to) in &plan {
        let m = (to - from) as i32;
        let spec = *kernels[to as usize - 1].spec();
        let mk = Kernel::merged(&optics, colour, from, to, &spec).expect("merged kernel");
        let gap = kernels[to as usize - 1];
        let d = sup_difference(|x, y| mk.response(x, y), |x, y| gap.response(x, y).powi(m));
        let entering = if from < 9 { emitted[0].sqrt() } else { emitted[0].sqrt() + emitted[1].sqrt() };
        bound += d * entering;
    }
    let diff: f64 = merged.iter().zip(&chained).map(|(a, b)| (a - b).norm_sqr() as f64).sum::<f64>().sqrt();
    let norm: f64 = chained.iter().map(|v| v.norm_sqr() as f64).sum::<f64>().sqrt();
    assert!(diff > 0.0, "the merged steps changed nothing");
    assert!(diff <= bound, "front moved {diff:.3e}, bound {bound:.3e} (front norm {norm:.3e})");
    println!("front moved {:.3e} relative, bound {:.3e} relative", diff / norm, bound / norm);
}
