//! Adam on the SLM phase against the focal-stack loss ([`FocalLoss`]), for a fixed number of iterations:
//! the "gradient descent" baseline, the iterative way to a hologram that one-step RPH is compared with.

use super::BaselineError;
use super::loss::FocalLoss;
use crate::grid::Plane;
use crate::reference::asm::AsmPropagator;
use crate::train::adam::{Adam, AdamConfig};

/// Adam's settings: the iteration count and the optimiser's hyper-parameters (no weight decay).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AdamParams {
    /// Iterations (one loss-and-gradient evaluation each).
    pub iterations: u32,
    /// Step size (radians), decays and denominator guard.
    pub config: AdamConfig,
}

impl AdamParams {
    /// The usual decays (0.9, 0.999, 1e-8) with a step of 0.05 rad.
    pub fn new(iterations: u32) -> Self {
        AdamParams { iterations, config: AdamConfig { lr: 0.05, ..AdamConfig::default() } }
    }
}

/// Runs Adam from `start`; returns the final phase and the loss before each iteration and after the last.
pub fn adam(
    prop: &AsmPropagator,
    loss: &FocalLoss,
    start: &Plane,
    params: &AdamParams,
) -> Result<(Plane, Vec<f64>), BaselineError> {
    let mut phase = start.clone();
    let mut state = Adam::new(phase.len());
    let mut history = Vec::with_capacity(params.iterations as usize + 1);
    for t in 1..=params.iterations {
        let (l, g) = loss.value_and_gradient(prop, &phase)?;
        history.push(l);
        state.update(phase.data_mut(), g.data(), u64::from(t), &params.config, 0.0);
    }
    history.push(loss.value(prop, &phase)?);
    Ok((phase, history))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::baseline::testing::random_start;
    use rph_core::optics::Colour;

    /// Adam must lower the loss it descends (from a random start, 20 steps): a check that the sign and
    /// the update are right, not a quality claim.
    #[test]
    fn lowers_the_loss() {
        let (optics, prop, _, start) = random_start(32, 24, 5);
        let target = Plane::from_fn(32, 24, |x, y| if (x / 8 + y / 8) % 2 == 0 { 1.0 } else { 0.1 });
        let z = [optics.layer(10).unwrap().distance_m];
        let loss = FocalLoss::new(&prop, &optics, Colour::Red, &z, &[target], &start).unwrap();
        let (_, history) = adam(&prop, &loss, &start, &AdamParams::new(20)).unwrap();
        let (first, last) = (history[0], *history.last().unwrap());
        assert!(last < 0.7 * first, "loss {first} -> {last}");
    }
}
