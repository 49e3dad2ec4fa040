//! The focal-stack loss of a phase-only SLM pattern and its gradient.
//!
//! For SLM phase `phi`, `u = exp(i phi)`, and focal planes at distances `z_p` with targets `T_p` (linear
//! intensity), `I_p = |P_p u|^2` with `P_p` the band-limited ASM over `z_p` (zero-padded, cropped):
//!
//! ```text
//! L(phi) = sum_p mean((I_p - T_p)^2)
//! dL/dphi = -2 Im(u conj(w)),   w = sum_p P_p^H (g_p v_p),   v_p = P_p u,   g_p = 2 (I_p - T_p) / N
//! ```
//!
//! (`dI/dphi_k = 2 Re(conj(v) P i u_k)`, collected with `Re(i z) = -Im(z)`.) `P_p^H` is the same padded
//! ASM with the conjugate transfer function, which is the hop over `-z_p` (the band-limited `H` has
//! `H(-z) = conj(H(z))` on the same grid, padding depends on `|z|` only); the unit test checks the whole
//! gradient against central finite differences. The targets are scaled once, at construction, by the
//! mean ratio to a starting pattern's intensities (the absolute brightness of a hologram is arbitrary),
//! and held fixed, so the loss is a fixed function of `phi` and the gradient is exact for it.

use num_complex::Complex64;
use rph_core::optics::{Colour, Optics};

use super::BaselineError;
use crate::grid::{Field, Plane};
use crate::reference::asm::{AsmOptions, AsmPropagator};

/// The loss of one colour over a set of focal planes.
#[derive(Clone, Debug)]
pub struct FocalLoss {
    optics: Optics,
    colour: Colour,
    distances: Vec<f64>,
    targets: Vec<Plane>,
    asm: AsmOptions,
}

fn unit_field(phase: &Plane) -> Field {
    phase.map(|&p| Complex64::from_polar(1.0, if p.is_finite() { p } else { 0.0 }))
}

impl FocalLoss {
    /// The loss against `targets` (one per distance, metres from the SLM), each scaled by
    /// `mean(I(start)) / mean(T)` so that the starting pattern `start` matches its brightness.
    pub fn new(
        prop: &AsmPropagator,
        optics: &Optics,
        colour: Colour,
        distances: &[f64],
        targets: &[Plane],
        start: &Plane,
    ) -> Result<Self, BaselineError> {
        if distances.len() != targets.len() || targets.is_empty() {
            return Err(BaselineError::Counts { distances: distances.len(), targets: targets.len() });
        }
        let asm = AsmOptions::default();
        let u = unit_field(start);
        let mut scaled = Vec::with_capacity(targets.len());
        for (&z, t) in distances.iter().zip(targets) {
            if t.shape() != start.shape() {
                return Err(BaselineError::LossShape(t.shape(), start.shape()));
            }
            let v = prop.propagate(&u, optics, colour, z, &asm)?;
            let mean_i = v.data().iter().map(|c| c.norm_sqr()).sum::<f64>();
            let mean_t = t.data().iter().sum::<f64>();
            let s = if mean_t > 0.0 && mean_i.is_finite() { mean_i / mean_t } else { 0.0 };
            scaled.push(t.map(|&x| x * s));
        }
        Ok(FocalLoss { optics: *optics, colour, distances: distances.to_vec(), targets: scaled, asm })
    }

    /// The scaled targets (as the loss uses them).
    pub fn targets(&self) -> &[Plane] {
        &self.targets
    }

    /// The loss at `phase`.
    pub fn value(&self, prop: &AsmPropagator, phase: &Plane) -> Result<f64, BaselineError> {
        let u = unit_field(phase);
        let mut l = 0.0;
        for (&z, t) in self.distances.iter().zip(&self.targets) {
            let v = prop.propagate(&u, &self.optics, self.colour, z, &self.asm)?;
            let n = v.len() as f64;
            l += v.data().iter().zip(t.data()).map(|(v, t)| (v.norm_sqr() - t).powi(2)).sum::<f64>() / n;
        }
        Ok(l)
    }

    /// The loss and its gradient with respect to every SLM phase.
    pub fn value_and_gradient(&self, prop: &AsmPropagator, phase: &Plane) -> Result<(f64, Plane), BaselineError> {
        let u = unit_field(phase);
        let (w, h) = phase.shape();
        let mut l = 0.0;
        let mut back = Field::new(w, h, Complex64::new(0.0, 0.0));
        for (&z, t) in self.distances.iter().zip(&self.targets) {
            let mut v = prop
                .propagate(&u, &self.optics, self.colour, z, &self.asm)
                .map_err(|e| BaselineError::Hop("forward", e))?;
            let n = v.len() as f64;
            for (v, &t) in v.data_mut().iter_mut().zip(t.data()) {
                let d = v.norm_sqr() - t;
                l += d * d / n;
                *v *= 2.0 * d / n;
            }
            let adj = prop
                .propagate(&v, &self.optics, self.colour, -z, &self.asm)
                .map_err(|e| BaselineError::Hop("adjoint", e))?;
            for (b, a) in back.data_mut().iter_mut().zip(adj.data()) {
                *b += a;
            }
        }
        let grad =
            Plane::from_vec(w, h, u.data().iter().zip(back.data()).map(|(u, w)| -2.0 * (u * w.conj()).im).collect())?;
        Ok((l, grad))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::baseline::testing::random_start;

    /// The analytic gradient against central finite differences at a sample of pixels. With step
    /// `h = 1e-5` rad the truncation error of the central difference is `O(h^2 L''') ~ 1e-10` relative,
    /// and the rounding error `eps L / h ~ 1e-11 / 1e-5 = 1e-6` of the loss; gradient entries here are
    /// 1e-3..1e-2 of the loss, so the relative error bound is ~1e-5 at the smallest entry tested; 1e-4
    /// leaves a margin of ten.
    #[test]
    fn gradient_matches_central_differences() {
        let (optics, prop, mut rng, phase) = random_start(24, 16, 11);
        let targets: Vec<Plane> = (0..2).map(|_| Plane::from_fn(24, 16, |_, _| rng.next_f64())).collect();
        let z = [optics.layer(0).unwrap().distance_m, optics.layer(20).unwrap().distance_m];
        let loss = FocalLoss::new(&prop, &optics, Colour::Green, &z, &targets, &phase).unwrap();
        let (l0, grad) = loss.value_and_gradient(&prop, &phase).unwrap();
        assert!((l0 - loss.value(&prop, &phase).unwrap()).abs() <= 1e-12 * l0);
        let step = 1e-5;
        let gmax = grad.data().iter().fold(0.0f64, |m, g| m.max(g.abs()));
        for k in [0usize, 5, 37, 100, 200, 383] {
            let mut p = phase.clone();
            p.data_mut()[k] += step;
            let lp = loss.value(&prop, &p).unwrap();
            p.data_mut()[k] -= 2.0 * step;
            let lm = loss.value(&prop, &p).unwrap();
            let fd = (lp - lm) / (2.0 * step);
            let g = grad.data()[k];
            let rel = (fd - g).abs() / g.abs().max(1e-3 * gmax);
            assert!(rel <= 1e-4, "pixel {k}: analytic {g:e}, finite difference {fd:e}, rel {rel:e}");
        }
    }
}
