//! Adam (Kingma & Ba 2015) on flat f64 parameter vectors, with bias correction.

/// First and second moment estimates of one parameter vector.
#[derive(Clone, Debug, PartialEq)]
pub struct Adam {
    /// First moment.
    pub m: Vec<f64>,
    /// Second moment.
    pub v: Vec<f64>,
}

/// Adam's hyper-parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AdamConfig {
    /// Learning rate.
    pub lr: f64,
    /// First-moment decay.
    pub beta1: f64,
    /// Second-moment decay.
    pub beta2: f64,
    /// Denominator guard.
    pub eps: f64,
    /// Decoupled weight decay (AdamW) towards an anchor: after the Adam step `x -= lr decay (x - anchor)`.
    /// The LAE anchors at the identity (s = 1, b = 0), so decay pulls per-pixel freedom back to plain
    /// amplitude discard unless the data keeps asking for it.
    pub decay: f64,
}

impl Default for AdamConfig {
    fn default() -> Self {
        AdamConfig { lr: 1e-2, beta1: 0.9, beta2: 0.999, eps: 1e-8, decay: 0.0 }
    }
}

impl Adam {
    /// Zero moments for `n` parameters.
    pub fn new(n: usize) -> Adam {
        Adam { m: vec![0.0; n], v: vec![0.0; n] }
    }

    /// One update of `x` with gradient `g` at step `t` (1-based, for the bias correction), decaying towards
    /// `anchor` by `c.decay`. Non-finite gradient entries are treated as 0 so that one bad sample cannot
    /// poison the parameters.
    pub fn update(&mut self, x: &mut [f64], g: &[f64], t: u64, c: &AdamConfig, anchor: f64) {
        let shrink = c.lr * c.decay;
        let b1t = 1.0 - c.beta1.powi(t.min(i32::MAX as u64) as i32);
        let b2t = 1.0 - c.beta2.powi(t.min(i32::MAX as u64) as i32);
        for (((x, &g), m), v) in x.iter_mut().zip(g).zip(&mut self.m).zip(&mut self.v) {
            let g = if g.is_finite() { g } else { 0.0 };
            *m = c.beta1 * *m + (1.0 - c.beta1) * g;
            *v = c.beta2 * *v + (1.0 - c.beta2) * g * g;
            *x -= c.lr * (*m / b1t) / ((*v / b2t).sqrt() + c.eps);
            *x -= shrink * (*x - anchor);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn minimises_a_quadratic() {
        // f = sum (x_i - i)^2: Adam with lr 0.1 reaches the minimum to 1e-3 within 500 steps.
        let mut x = vec![0.0; 4];
        let mut a = Adam::new(4);
        let c = AdamConfig { lr: 0.1, ..AdamConfig::default() };
        for t in 1..=500 {
            let g: Vec<f64> = x.iter().enumerate().map(|(i, v)| 2.0 * (v - i as f64)).collect();
            a.update(&mut x, &g, t, &c, 0.0);
        }
        for (i, v) in x.iter().enumerate() {
            assert!((v - i as f64).abs() < 1e-3, "{i}: {v}");
        }
    }

    #[test]
    fn decay_pulls_towards_the_anchor_geometrically() {
        // Zero gradient: the Adam term is exactly 0, so x_t - anchor = (x_0 - anchor) (1 - lr decay)^t.
        let mut x = vec![3.0, -1.0];
        let mut a = Adam::new(2);
        let c = AdamConfig { lr: 0.1, decay: 0.5, ..AdamConfig::default() };
        for t in 1..=10 {
            a.update(&mut x, &[0.0, 0.0], t, &c, 1.0);
        }
        let f = 0.95f64.powi(10);
        assert!((x[0] - (1.0 + 2.0 * f)).abs() < 1e-12 && (x[1] - (1.0 - 2.0 * f)).abs() < 1e-12, "{x:?}");
    }
}
