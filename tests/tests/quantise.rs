//! The core's f32 quantiser against the host's f64 `PhaseLevels`: the same level for every phase of a dense
//! sweep, except within 1e-6 rad of a decision boundary. There the f32 phase (half an ulp, <= 2.4e-7 rad
//! below 2 pi) and the f32-rounded boundary (<= 4.8e-7 rad below 4 pi) may tip the decision, and ties are
//! broken differently (host: lower index; core: upper level). Both sides get the same phase value (the f32
//! phase widened to f64), so the comparison tests the decision, not the rounding of the input.

use std::f64::consts::TAU;

use rph_core::optics::{Colour, Optics};
use rph_core::quantise as core_q;
use rph_host::grid::Field;
use rph_host::reference::quantise as host_q;

/// Distance on the circle.
fn circ(a: f64, b: f64) -> f64 {
    let d = (a - b).rem_euclid(TAU);
    d.min(TAU - d)
}

/// Sweeps `n` phases over [-2 pi, 4 pi) and returns (compared, skipped near a boundary).
fn compare(host: &host_q::PhaseLevels, core: &core_q::PhaseLevels, n: usize) -> (usize, usize) {
    let levels = host.levels();
    let (mut compared, mut skipped) = (0, 0);
    for k in 0..n {
        let p32 = (-TAU + 3.0 * TAU * k as f64 / n as f64) as f32;
        let p = p32 as f64;
        let h = host.nearest(p) as usize;
        // Distance to the nearest decision boundary = half the gap between the best and the runner-up level
        // (levels equal mod 2 pi count as one).
        let best = circ(p, levels[h]);
        let runner_up = levels.iter().map(|&l| circ(p, l)).filter(|&d| d > best + 1e-12).fold(f64::INFINITY, f64::min);
        if (runner_up - best) / 2.0 < 1e-6 {
            skipped += 1;
            continue;
        }
        let c = core.nearest(p32) as usize;
        assert!(
            c == h || circ(levels[c], levels[h]) < 1e-12,
            "phase {p}: core level {c}, host level {h} ({} levels)",
            levels.len()
        );
        compared += 1;
    }
    (compared, skipped)
}

#[test]
fn uniform_levels_match_the_host() {
    for bits in [1, 2, 4, 8, 12] {
        let host = host_q::PhaseLevels::uniform(bits).unwrap();
        let core = core_q::PhaseLevels::uniform(bits).unwrap();
        let (compared, skipped) = compare(&host, &core, 100_000);
        // 2^bits boundaries x 3 turns, each excluding a 2e-6 rad window of a 6.3e-5 rad sweep step: at most
        // a few percent of the points even at 12 bits.
        assert!(skipped * 10 < compared, "bits {bits}: skipped {skipped} of {compared}");
    }
}

#[test]
fn ti_plm_levels_match_the_host_for_every_colour() {
    let optics = Optics::default();
    for colour in Colour::ALL {
        let host = host_q::PhaseLevels::ti_plm_for(&optics, colour).unwrap();
        let core = core_q::PhaseLevels::ti_plm_for(&optics, colour).unwrap();
        let (compared, skipped) = compare(&host, &core, 300_000);
        assert!(skipped < 100, "{colour:?}: skipped {skipped} of {compared}");
    }
    // Another design wavelength, as a calibrated device would give.
    let host = host_q::PhaseLevels::ti_plm(520e-9, 610e-9).unwrap();
    let core = core_q::PhaseLevels::ti_plm(520e-9, 610e-9).unwrap();
    compare(&host, &core, 200_000);
}

#[test]
fn amplitude_discard_matches_the_host() {
    // The host's phase_of works on a Field's element type; build one-sample fields to reach it.
    let mut one = Field::new(1, 1, Default::default());
    let mut s = 99u64;
    for _ in 0..100_000 {
        s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        let re = ((s >> 40) as f32 / (1u64 << 24) as f32) * 2.0 - 1.0;
        let im = (((s >> 16) & 0xFF_FFFF) as f32 / (1u64 << 24) as f32) * 2.0 - 1.0;
        let c = core_q::phase_of(core_q::Complex32::new(re, im)) as f64;
        one.data_mut()[0].re = re as f64;
        one.data_mut()[0].im = im as f64;
        let h = host_q::phase_of(one.data()[0]);
        // atan2f is within ~2 ulp of the exact phase (< 1e-6 rad below 2 pi).
        assert!(circ(c, h) < 1e-6, "{re} {im}: {c} vs {h}");
    }
    assert_eq!(core_q::phase_of(core_q::Complex32::new(0.0, -0.0)), 0.0);
}
