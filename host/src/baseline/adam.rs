//! Adam on the SLM phase against the focal-stack loss ([`FocalLoss`]), for a fixed number of iterations:
//! the "gradient descent" baseline, the iterative way to a hologram that one-step RPH is compared with.

use anyhow::Result;

use super::loss::FocalLoss;
use crate::grid::Plane;
use crate::reference::asm::AsmPropagator;

/// Adam's settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AdamParams {
    /// Iterations (one loss-and-gradient evaluation each).
    pub iterations: u32,
    /// Step size, radians.
    pub learning_rate: f64,
    /// First-moment decay.
    pub beta1: f64,
    /// Second-moment decay.
    pub beta2: f64,
    /// Denominator guard.
    pub epsilon: f64,
}

impl AdamParams {
    /// The usual decays (0.9, 0.999, 1e-8) with a step of 0.05 rad.
    pub fn new(iterations: u32) -> Self {
        AdamParams { iterations, learning_rate: 0.05, beta1: 0.9, beta2: 0.999, epsilon: 1e-8 }
    }
}

/// Runs Adam from `start`; returns the final phase and the loss before each iteration and after the last.
pub fn adam(prop: &AsmPropagator, loss: &FocalLoss, start: &Plane, params: &AdamParams) -> Result<(Plane, Vec<f64>)> {
    let mut phase = start.clone();
    let n = phase.len();
    let (mut m, mut v) = (vec![0.0; n], vec![0.0; n]);
    let mut history = Vec::with_capacity(params.iterations as usize + 1);
    for t in 1..=params.iterations {
        let (l, g) = loss.value_and_gradient(prop, &phase)?;
        history.push(l);
        let (c1, c2) = (1.0 - params.beta1.powi(t as i32), 1.0 - params.beta2.powi(t as i32));
        for (((p, g), m), v) in phase.data_mut().iter_mut().zip(g.data()).zip(&mut m).zip(&mut v) {
            *m = params.beta1 * *m + (1.0 - params.beta1) * g;
            *v = params.beta2 * *v + (1.0 - params.beta2) * g * g;
            *p -= params.learning_rate * (*m / c1) / ((*v / c2).sqrt() + params.epsilon);
        }
    }
    history.push(loss.value(prop, &phase)?);
    Ok((phase, history))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::SplitMix64;
    use rph_core::optics::{Colour, OpticsParams};

    /// Adam must lower the loss it descends (from a random start, 20 steps): a check that the sign and
    /// the update are right, not a quality claim.
    #[test]
    fn lowers_the_loss() {
        let optics = OpticsParams { width: 32, height: 24, ..OpticsParams::default() }.validate().unwrap();
        let prop = AsmPropagator::new();
        let mut rng = SplitMix64::new(5);
        let start = Plane::from_fn(32, 24, |_, _| rng.range(0.0, std::f64::consts::TAU));
        let target = Plane::from_fn(32, 24, |x, y| if (x / 8 + y / 8) % 2 == 0 { 1.0 } else { 0.1 });
        let z = [optics.layer(10).unwrap().distance_m];
        let loss = FocalLoss::new(&prop, &optics, Colour::Red, &z, &[target], &start).unwrap();
        let (_, history) = adam(&prop, &loss, &start, &AdamParams::new(20)).unwrap();
        let (first, last) = (history[0], *history.last().unwrap());
        assert!(last < 0.7 * first, "loss {first} -> {last}");
    }
}
