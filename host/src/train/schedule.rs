//! The learning-rate schedule: linear warm-up (Adam's first steps see few gradients, so their moment
//! estimates are noisy), then constant or cosine decay to a fraction of the peak (one noisy sample per step
//! keeps per-pixel parameters jittering at a constant rate; decaying the rate averages that noise out).

use serde::{Deserialize, Serialize};

/// How the rate evolves after the warm-up.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum Decay {
    /// The peak rate until the end.
    Constant,
    /// Half a cosine from the peak to `final_fraction * peak` at `total` steps.
    #[default]
    Cosine,
}

/// A learning-rate schedule over `total` steps.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Schedule {
    /// Peak rate.
    pub peak: f64,
    /// Steps of linear warm-up from `peak / warmup` to `peak`.
    pub warmup: u64,
    /// After the warm-up.
    pub decay: Decay,
    /// The step at which the cosine reaches its floor (the run's planned length).
    pub total: u64,
    /// The floor as a fraction of the peak.
    pub final_fraction: f64,
}

impl Schedule {
    /// The rate of step `t` (1-based); past `total` it stays at the floor.
    pub fn rate(&self, t: u64) -> f64 {
        if self.warmup > 0 && t <= self.warmup {
            return self.peak * t as f64 / self.warmup as f64;
        }
        match self.decay {
            Decay::Constant => self.peak,
            Decay::Cosine => {
                let span = self.total.saturating_sub(self.warmup).max(1) as f64;
                let p = (t.saturating_sub(self.warmup) as f64 / span).min(1.0);
                let f = self.final_fraction;
                self.peak * (f + (1.0 - f) * 0.5 * (1.0 + (std::f64::consts::PI * p).cos()))
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn warm_up_then_cosine_to_the_floor() {
        let s = Schedule { peak: 0.1, warmup: 10, decay: Decay::Cosine, total: 110, final_fraction: 0.1 };
        let close = |a: f64, b: f64| (a - b).abs() < 1e-15;
        assert!(close(s.rate(1), 0.01) && close(s.rate(5), 0.05) && close(s.rate(10), 0.1));
        // Half-way through the cosine: the mean of peak and floor; at and after the end: the floor.
        assert!(close(s.rate(60), 0.1 * (0.1 + 0.9 * 0.5)), "{}", s.rate(60));
        assert!(close(s.rate(110), 0.01) && close(s.rate(500), 0.01));
        let c = Schedule { decay: Decay::Constant, ..s };
        assert!(close(c.rate(11), 0.1) && close(c.rate(1000), 0.1));
        let none = Schedule { warmup: 0, ..c };
        assert!(close(none.rate(1), 0.1));
    }
}
