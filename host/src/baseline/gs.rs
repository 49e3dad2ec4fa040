//! Gerchberg-Saxton for one focal plane: alternate between the SLM (keep the phase, unit amplitude) and
//! the plane (keep the phase, impose the target amplitude). The classic iterative phase retrieval; it
//! fits one plane and knows nothing of the others, which is what the bench's focal-stack scores show.

use num_complex::Complex64;
use rph_core::optics::{Colour, Optics};

use super::BaselineError;
use crate::grid::Plane;
use crate::reference::asm::{AsmOptions, AsmPropagator};

/// `iterations` rounds of Gerchberg-Saxton from `start` towards target intensity `target` at distance
/// `z` (metres from the SLM). Returns the SLM phase.
pub fn gerchberg_saxton(
    prop: &AsmPropagator,
    optics: &Optics,
    colour: Colour,
    z: f64,
    target: &Plane,
    start: &Plane,
    iterations: u32,
) -> Result<Plane, BaselineError> {
    if target.shape() != start.shape() {
        return Err(BaselineError::GsShape(target.shape(), start.shape()));
    }
    let asm = AsmOptions::default();
    let amplitude = target.map(|&t| t.max(0.0).sqrt());
    let mut u = start.map(|&p| Complex64::from_polar(1.0, p));
    for _ in 0..iterations {
        let mut v = prop.propagate(&u, optics, colour, z, &asm)?;
        for (v, &a) in v.data_mut().iter_mut().zip(amplitude.data()) {
            *v = Complex64::from_polar(a, v.arg());
        }
        u = prop.propagate(&v, optics, colour, -z, &asm)?;
        u.data_mut().iter_mut().for_each(|c| *c = Complex64::from_polar(1.0, c.arg()));
    }
    Ok(u.map(|c| c.arg()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::baseline::testing::random_start;

    /// GS is an alternating projection: the distance of the plane's amplitude to the target amplitude
    /// cannot grow from one round to the next, so ten rounds must end no worse than one.
    #[test]
    fn amplitude_error_does_not_grow() {
        let (optics, prop, _, start) = random_start(32, 24, 9);
        let target = Plane::from_fn(32, 24, |x, _| if x < 16 { 1.0 } else { 0.2 });
        let z = optics.layer(10).unwrap().distance_m;
        let err = |phase: &Plane| {
            let u = phase.map(|&p| Complex64::from_polar(1.0, p));
            let v = prop.propagate(&u, &optics, Colour::Blue, z, &AsmOptions::default()).unwrap();
            // Compare amplitudes after the best scale (GS's own brightness is set by energy, not the target).
            let (a, t): (Vec<f64>, Vec<f64>) =
                v.data().iter().zip(target.data()).map(|(v, t)| (v.norm(), t.sqrt())).unzip();
            let s = a.iter().zip(&t).map(|(a, t)| a * t).sum::<f64>() / a.iter().map(|a| a * a).sum::<f64>();
            a.iter().zip(&t).map(|(a, t)| (s * a - t).powi(2)).sum::<f64>()
        };
        let one = gerchberg_saxton(&prop, &optics, Colour::Blue, z, &target, &start, 1).unwrap();
        let ten = gerchberg_saxton(&prop, &optics, Colour::Blue, z, &target, &start, 10).unwrap();
        assert!(err(&ten) <= err(&one) * 1.0001, "{} -> {}", err(&one), err(&ten));
    }
}
