//! The training loss of docs/DESIGN.md section 7: per focal plane `L_j = mean_i |k I_i - f_i|` with the mean colour
//! balance `k = mean(f) / mean(I)`, averaged over the planes; and its exact gradient
//! `dL_j/dI_m = (k / N) (r_m - sum_i r_i I_i / (N mean(I)))`, `r = sign(k I - f)`.

/// Loss of one plane and `dL/dI` (already divided by `planes`, the count being averaged over).
pub fn plane_loss(intensity: &[f64], target: &[f64], planes: usize) -> (f64, Vec<f64>) {
    let n = intensity.len() as f64;
    let mi = intensity.iter().sum::<f64>() / n;
    let mf = target.iter().sum::<f64>() / n;
    if !(mi > 0.0 && mi.is_finite()) {
        // A dark reconstruction: k is undefined; the loss is the target's mean and nothing can be learned
        // through the balance here.
        return (mf / planes as f64, vec![0.0; intensity.len()]);
    }
    let k = mf / mi;
    let mut loss = 0.0;
    let mut ri = 0.0;
    let r: Vec<f64> = intensity
        .iter()
        .zip(target)
        .map(|(&i, &f)| {
            let d = k * i - f;
            loss += d.abs();
            let s = if d > 0.0 {
                1.0
            } else if d < 0.0 {
                -1.0
            } else {
                0.0
            };
            ri += s * i;
            s
        })
        .collect();
    let c = ri / (n * mi);
    let scale = k / (n * planes as f64);
    (loss / (n * planes as f64), r.iter().map(|r| scale * (r - c)).collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gradient_matches_central_differences() {
        let mut rng = crate::rng::SplitMix64::new(5);
        let i: Vec<f64> = (0..40).map(|_| 0.1 + rng.next_f64()).collect();
        let f: Vec<f64> = (0..40).map(|_| rng.next_f64()).collect();
        let (_, g) = plane_loss(&i, &f, 3);
        for m in [0, 7, 39] {
            let h = 1e-7;
            let mut a = i.clone();
            a[m] += h;
            let mut b = i.clone();
            b[m] -= h;
            let fd = (plane_loss(&a, &f, 3).0 - plane_loss(&b, &f, 3).0) / (2.0 * h);
            assert!((fd - g[m]).abs() <= 1e-6 * g[m].abs().max(1e-3), "{m}: {fd} vs {}", g[m]);
        }
        // Perfect reconstruction up to scale: zero loss.
        let (l, _) = plane_loss(&f.iter().map(|v| 3.0 * v).collect::<Vec<_>>(), &f, 1);
        assert!(l < 1e-15);
        // Dark: finite, no NaN.
        let (l, g) = plane_loss(&[0.0; 4], &[0.5; 4], 1);
        assert!(l.is_finite() && g.iter().all(|v| *v == 0.0));
    }
}
