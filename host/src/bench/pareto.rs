//! Pareto fronts: a row is on a front when no other row is at least as fast and at least as good, and
//! strictly better in one of the two.

use super::plan::SceneChoice;
use super::run::Row;

/// The indices of `points` (time, error; both lower is better) on the front.
pub fn front(points: &[(usize, f64, f64)]) -> Vec<usize> {
    points
        .iter()
        .filter(|&&(_, t, e)| !points.iter().any(|&(_, t2, e2)| t2 <= t && e2 <= e && (t2 < t || e2 < e)))
        .map(|&(i, _, _)| i)
        .collect()
}

/// Whether a row competes on the fronts: the dense scene at T = 1, where every configuration and
/// baseline does the same job (the sparse scene and more frames are other jobs, shown but not ranked).
pub fn ranked(r: &Row) -> bool {
    r.variant.scene == SceneChoice::Dense && r.variant.frames == 1
}

/// Marks both fronts among the [`ranked`] rows: time against field rel L2, and time against focal-stack
/// PSNR to the target.
pub fn mark(rows: &mut [Row]) {
    let field: Vec<_> = rows
        .iter()
        .enumerate()
        .filter(|(_, r)| ranked(r))
        .filter_map(|(i, r)| Some((i, r.seconds_per_rgb_frame?, r.rel_l2_field?)))
        .filter(|p| p.1.is_finite() && p.2.is_finite())
        .collect();
    let target: Vec<_> = rows
        .iter()
        .enumerate()
        .filter(|(_, r)| ranked(r))
        .filter_map(|(i, r)| Some((i, r.seconds_per_rgb_frame?, -r.psnr_vs_target_db?)))
        .filter(|p| p.1.is_finite() && p.2.is_finite())
        .collect();
    for i in front(&field) {
        rows[i].pareto_field = true;
    }
    for i in front(&target) {
        rows[i].pareto_target = true;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dominated_points_are_off_the_front() {
        // (1, 5) and (3, 1) trade off; (2, 6) is beaten by (1, 5); (3, 2) by (3, 1); (4, 1) by (3, 1).
        let p = [(0, 1.0, 5.0), (1, 2.0, 6.0), (2, 3.0, 1.0), (3, 3.0, 2.0), (4, 4.0, 1.0)];
        assert_eq!(front(&p), vec![0, 2]);
    }
}
