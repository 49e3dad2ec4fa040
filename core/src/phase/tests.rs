use crate::error::LengthError;
use core::f64::consts::TAU;

use super::*;
use crate::optics::Colour;

const N: u32 = 256;

fn plane(g: &RandomPhase, c: Colour, t: u32, l: u32) -> [[u16; N as usize]; N as usize] {
    let mut out = [[0u16; N as usize]; N as usize];
    for (y, row) in out.iter_mut().enumerate() {
        for (x, v) in row.iter_mut().enumerate() {
            *v = g.index(c, t, l, x as u32, y as u32);
        }
    }
    out
}

#[test]
fn a_tile_is_bit_identical_to_the_region_of_the_whole_frame() {
    let g = RandomPhase::new(0xDEAD_BEEF);
    let whole = plane(&g, Colour::Green, 3, 7);
    let mut tile = [0u16; 37 * 19];
    g.fill_tile(Colour::Green, 3, 7, (101, 200), (37, 19), &mut tile).unwrap();
    for y in 0..19 {
        for x in 0..37 {
            assert_eq!(tile[y * 37 + x], whole[200 + y][101 + x]);
        }
    }
    // Far from the origin too (pixel coordinates are full u32).
    let mut far = [0u16; 4];
    g.fill_tile(Colour::Red, 0, 0, (u32::MAX - 1, 5), (2, 2), &mut far).unwrap();
    assert_eq!(far[3], g.index(Colour::Red, 0, 0, u32::MAX, 6));
}

#[test]
fn fill_tile_rejects_bad_buffers_without_panicking() {
    let g = RandomPhase::new(1);
    let mut buf = [0u16; 6];
    let mut two = [0u16; 2];
    assert_eq!(
        g.fill_tile(Colour::Blue, 0, 0, (0, 0), (2, 2), &mut buf),
        Err(PhaseError::BufferLength(LengthError::exact("phase tile", 4, 6)))
    );
    assert_eq!(g.fill_tile(Colour::Blue, 0, 0, (u32::MAX, 0), (2, 1), &mut two), Err(PhaseError::OutOfRange));
    assert_eq!(g.fill_tile(Colour::Blue, 0, 0, (0, 0), (0, 5), &mut []), Ok(()));
}

#[test]
fn uniform_by_chi_square() {
    // 65536 samples in 256 bins (256 expected per bin): chi-square with 255 degrees of freedom
    // has its 0.999 quantile at 330.5 (Wilson-Hilferty), so a uniform generator fails this 1 time in 1000
    // per plane; the planes are fixed, so the test is deterministic.
    let g = RandomPhase::new(42);
    for (c, t, l) in [(Colour::Red, 0, 0), (Colour::Green, 5, 20), (Colour::Blue, 1, 1)] {
        let p = plane(&g, c, t, l);
        let mut bins = [0u32; 256];
        for row in p.iter() {
            for &v in row.iter() {
                bins[(v >> 8) as usize] += 1;
            }
        }
        let expected = (N * N) as f64 / 256.0;
        let chi2: f64 = bins.iter().map(|&o| (o as f64 - expected) * (o as f64 - expected) / expected).sum();
        assert!(chi2 < 330.5, "chi2 {chi2} for {c:?} {t} {l}");
    }
}

/// |mean of exp(i (phi_a - phi_b))| over the pairs: 0 for independent uniform phases, 1 for equal ones.
/// For n independent pairs it is Rayleigh-distributed with scale 1 / sqrt(2 n); P(> 5 / sqrt(2 n)) =
/// exp(-12.5) = 4e-6.
fn coherence(pairs: impl Iterator<Item = (u16, u16)>) -> f64 {
    let (mut re, mut im, mut n) = (0.0, 0.0, 0.0);
    for (a, b) in pairs {
        let d = (a.wrapping_sub(b)) as f64 * TAU / 65536.0;
        re += libm::cos(d);
        im += libm::sin(d);
        n += 1.0;
    }
    libm::sqrt(re * re + im * im) / n
}

#[test]
fn decorrelated_across_pixels_layers_frames_colours_and_seeds() {
    let g = RandomPhase::new(7);
    let a = plane(&g, Colour::Green, 2, 4);
    let n = (N * N) as f64;
    let bound = 5.0 / libm::sqrt(2.0 * n); // 0.0138
    let horizontal = coherence(
        (0..N as usize).flat_map(|y| (1..N as usize).map(move |x| (y, x))).map(|(y, x)| (a[y][x], a[y][x - 1])),
    );
    let vertical = coherence(
        (1..N as usize).flat_map(|y| (0..N as usize).map(move |x| (y, x))).map(|(y, x)| (a[y][x], a[y - 1][x])),
    );
    assert!(horizontal < bound && vertical < bound, "{horizontal} {vertical}");
    for other in [
        plane(&g, Colour::Green, 2, 5),
        plane(&g, Colour::Green, 3, 4),
        plane(&g, Colour::Red, 2, 4),
        plane(&g, Colour::Blue, 2, 4),
        plane(&RandomPhase::new(8), Colour::Green, 2, 4),
    ] {
        let c = coherence(a.iter().flatten().copied().zip(other.iter().flatten().copied()));
        assert!(c < bound, "{c}");
    }
    // The mean phasor itself is near 0 (no DC in the random phase).
    let dc = coherence(a.iter().flatten().map(|&v| (v, 0)));
    assert!(dc < bound, "{dc}");
}

#[test]
fn phasor_table_resolution() {
    let t = PhasorTable::new();
    let mut worst = 0.0f64;
    for i in 0..=u16::MAX {
        let p = t.phasor(i);
        let exact = i as f64 * TAU / 65536.0;
        let got = libm::atan2(p.im as f64, p.re as f64);
        let mut d = (got - exact).rem_euclid(TAU);
        if d > TAU / 2.0 {
            d = TAU - d;
        }
        worst = worst.max(d);
        assert!((p.norm() - 1.0).abs() < 1e-6);
        let [re, im] = t.phasor_q15(i);
        assert!((re as f64 / 32768.0 - p.re as f64).abs() <= 1.0 / 32768.0);
        assert!((im as f64 / 32768.0 - p.im as f64).abs() <= 1.0 / 32768.0);
    }
    // Half a table step, 2 pi / 2048 = 3.07e-3 rad, plus f32 rounding.
    assert!(worst <= TAU / 2048.0 + 1e-6, "{worst}");
    assert!(worst > TAU / 2048.0 - 1e-4);
    assert_eq!(table_entry(u16::MAX), 0, "the top of the circle rounds to entry 0");
    assert_eq!(t.phasor_q15(0), [32767, 0], "+1 saturates in Q1.15");
    assert!((index_to_radians(16384) as f64 - TAU / 4.0).abs() < 1e-6);
}

#[test]
fn a_period_repeats_the_top_left_tile_and_one_as_large_as_the_frame_changes_nothing() {
    let free = RandomPhase::new(0xC0FFEE);
    let whole = plane(&free, Colour::Blue, 2, 5);
    // At least the frame's size: the same phases.
    for (px, py) in [(N, N), (1000, 300), (u32::MAX, u32::MAX)] {
        let g = RandomPhase::with_period(0xC0FFEE, Period::new(px, py));
        assert_eq!(plane(&g, Colour::Blue, 2, 5), whole, "{px}x{py}");
    }
    // A rectangular period: the phase of (x, y) is the free phase of (x mod 24, y mod 10).
    let g = RandomPhase::with_period(0xC0FFEE, Period::new(24, 10));
    let tiled = plane(&g, Colour::Blue, 2, 5);
    for y in 0..N as usize {
        for x in 0..N as usize {
            assert_eq!(tiled[y][x], whole[y % 10][x % 24], "({x}, {y})");
        }
    }
    assert_eq!(g.period().map(|p| (p.x(), p.y())), Some((24, 10)));
    assert_eq!(free.period(), None);
    assert_eq!(Period::new(0, 4), None);
    assert_eq!(Period::new(4, 0), None);
}

#[test]
fn a_periodic_tile_wraps_like_the_pixels_at_any_offset() {
    for (px, py) in [(1, 1), (7, 3), (64, 64), (37, 19)] {
        let g = RandomPhase::with_period(99, Period::new(px, py));
        for (x0, y0) in [(0, 0), (5, 2), (101, 200), (u32::MAX - 40, u32::MAX - 20)] {
            let mut tile = [0u16; 41 * 21];
            g.fill_tile(Colour::Red, 1, 3, (x0, y0), (41, 21), &mut tile).unwrap();
            for y in 0..21u32 {
                for x in 0..41u32 {
                    let want = g.index(Colour::Red, 1, 3, x0 + x, y0 + y);
                    assert_eq!(tile[(y * 41 + x) as usize], want, "period {px}x{py} at ({x0}, {y0}) + ({x}, {y})");
                }
            }
        }
    }
}
