//! Tile-periodic encoders (`rph train --period`): one `P_x x P_y` cell of `s` and `b` per (layer, frame),
//! shared by every copy of the cell over the frame, for tile-periodic random phases.
//!
//! The model reads its parameters per pixel, so the trainer keeps full-frame parameters and *ties* them:
//! every copy of a cell pixel is given the sum of all copies' gradients ([`tie`]). Copies that start equal
//! (the identity) then stay equal, bit for bit, under Adam, weight decay and the running average, since each
//! is the same arithmetic on the same numbers: the same as one shared parameter updated with the summed
//! gradient. The LAE file stores the cell alone (format version 3), `W H / (P_x P_y)` times fewer values.

use rph_core::phase::Period;

/// Replaces every value of each `w x h` plane of `g` (planes back to back) by the sum over its copies
/// `(x mod P_x, y mod P_y)`: the gradient of the shared cell, given to each copy. The sums run in one fixed
/// order (row-major over the frame), so that tied copies receive identical values.
pub fn tie(g: &mut [f64], w: usize, h: usize, period: Period) {
    let (px, py) = (period.x() as usize, period.y() as usize);
    let mut cell = vec![0.0; px * py];
    for plane in g.chunks_exact_mut((w * h).max(1)) {
        cell.fill(0.0);
        for (y, row) in plane.chunks_exact(w.max(1)).enumerate() {
            let c = &mut cell[(y % py) * px..(y % py + 1) * px];
            for (x, v) in row.iter().enumerate() {
                c[x % px] += v;
            }
        }
        for (y, row) in plane.chunks_exact_mut(w.max(1)).enumerate() {
            let c = &cell[(y % py) * px..(y % py + 1) * px];
            for (x, v) in row.iter_mut().enumerate() {
                *v = c[x % px];
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::SplitMix64;

    /// Whether every plane of `v` repeats its top-left cell exactly (what [`tie`] keeps true).
    fn is_periodic(v: &[f64], w: usize, h: usize, period: Period) -> bool {
        let (px, py) = (period.x() as usize, period.y() as usize);
        v.chunks_exact((w * h).max(1)).all(|plane| {
            (0..h).all(|y| (0..w).all(|x| plane[y * w + x].to_bits() == plane[(y % py) * w + x % px].to_bits()))
        })
    }

    #[test]
    fn tied_gradients_are_the_cell_sums_on_every_copy() {
        let (w, h) = (7usize, 5usize);
        let p = Period::new(3, 2).unwrap();
        let mut r = SplitMix64::new(4);
        let g: Vec<f64> = (0..2 * w * h).map(|_| r.range(-1.0, 1.0)).collect();
        let mut t = g.clone();
        tie(&mut t, w, h, p);
        assert!(is_periodic(&t, w, h, p));
        assert!(!is_periodic(&g, w, h, p));
        // Cell pixel (1, 0) of plane 1: columns 1 and 4 of rows 0, 2 and 4 (x = 7 is past the frame).
        let want: f64 =
            [(1, 0), (4, 0), (1, 2), (4, 2), (1, 4), (4, 4)].iter().map(|&(x, y)| g[w * h + y * w + x]).sum();
        for (x, y) in [(1, 0), (4, 2), (1, 4)] {
            assert!((t[w * h + y * w + x] - want).abs() < 1e-12, "({x}, {y}): {} vs {want}", t[w * h + y * w + x]);
        }
        let period_as_frame = Period::new(w as u32, h as u32).unwrap();
        let mut same = g.clone();
        tie(&mut same, w, h, period_as_frame);
        assert_eq!(same, g, "a period of the frame's size ties nothing");
    }
}
