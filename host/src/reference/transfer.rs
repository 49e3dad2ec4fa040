//! The band-limited angular-spectrum transfer function on the exact FFT grid.
//!
//! `H(fx, fy) = exp(i 2 pi z / lambda * sqrt(1 - (lambda fx)^2 - (lambda fy)^2))` inside the propagating
//! circle, 0 outside (evanescent waves are dropped), times
//! - the Matsushima & Shimobaba (2009) band limit `|f| <= 1 / (lambda sqrt((2 z / L)^2 + 1))` per axis, `L` the
//!   padded physical side: beyond it the sampled chirp of H aliases on the padded grid. It binds only when it
//!   falls below Nyquist `1 / (2 p)` (at 10.8 um and 100 mm with spread padding it never does);
//! - an optional raised-cosine taper over the outer fraction `taper` of the band (per axis, towards the
//!   nearer of Nyquist and the band limit, and radially towards the propagating circle), which shortens the
//!   impulse response's tails (docs/DESIGN.md section 3: 10 % removes 12 % of white-spectrum energy).
//!
//! The phase is evaluated as `(kz mod 2 pi) - kz s^2 / (1 + sqrt(1 - s^2))`, free of the cancellation in
//! `sqrt(1 - s^2) - 1`, and odd in `z`, so `H(z) H(-z) = 1` to rounding inside the band.

use num_complex::Complex64;
use rayon::prelude::*;

use super::error::{ReferenceError, check};
use super::fft::fftfreq;
use super::padding::MAX_PADDED_SIDE;
use crate::grid::Field;

// The formulas of the definition are the core's pure f64 ones (one definition for the engine's f32 hop and
// this f64 reference); the taper's cosine is std's, the grid, the FFT and the f64 output are this module's.
pub use rph_core::longhop::Propagation;
pub use rph_core::longhop::band_limit;
use rph_core::longhop::{asm_phase, edge_weight};

/// Checks the scalar inputs every transfer function needs.
pub(crate) fn check_optics(p: &Propagation) -> Result<(), ReferenceError> {
    let Propagation { pitch, wavelength, z, taper } = *p;
    check("pitch (m)", pitch, |p| p > 0.0, "finite and > 0")?;
    check("wavelength (m)", wavelength, |l| l > 0.0 && l < 2.0 * pitch, "finite, > 0 and below 2 x pitch")?;
    check("distance z (m)", z, |_| true, "finite")?;
    check("taper fraction", taper, |t| (0.0..=1.0).contains(&t), "in [0, 1]")?;
    Ok(())
}

/// Refuses grids with a side above [`MAX_PADDED_SIDE`] (they could not be allocated anyway).
pub(crate) fn check_size(width: usize, height: usize) -> Result<(), ReferenceError> {
    if width > MAX_PADDED_SIDE || height > MAX_PADDED_SIDE {
        return Err(ReferenceError::TooLarge { width, height, limit: MAX_PADDED_SIDE });
    }
    Ok(())
}

/// The band-limited ASM transfer function of propagation `p` on a `width` x `height` FFT grid of pitch
/// `p.pitch`, in FFT order (sample (x, y) belongs to `fftfreq(width)[x]`, `fftfreq(height)[y]`).
///
/// Multiplying the FFT of a field on this grid by it and transforming back propagates the field by `z`
/// (negative `z` propagates backwards). This is the kernel the core's compact kernels are compared with.
pub fn transfer_function(width: usize, height: usize, p: &Propagation) -> Result<Field, ReferenceError> {
    check_optics(p)?;
    check_size(width, height)?;
    Ok(transfer_function_on(&fftfreq(width, p.pitch), &fftfreq(height, p.pitch), p))
}

/// [`transfer_function`] on arbitrary frequency lists (FFT order); the grid's physical sides are
/// `len * pitch`. Tests use it to build the half-bin-shifted grids of published code.
pub(crate) fn transfer_function_on(fx: &[f64], fy: &[f64], p: &Propagation) -> Field {
    let (w, h) = (fx.len(), fy.len());
    let (edge_x, edge_y) = p.band_edges(w, h);
    let kz = p.wavenumber_z();
    let Propagation { wavelength, taper, .. } = *p;
    let mut data = vec![Complex64::new(0.0, 0.0); w * h];
    if w == 0 {
        return Field::new(0, h, Complex64::new(0.0, 0.0));
    }
    data.par_chunks_mut(w).enumerate().for_each(|(y, row)| {
        let wy = edge_weight(fy[y].abs(), edge_y, taper, f64::cos);
        let sy = wavelength * fy[y];
        for (x, out) in row.iter_mut().enumerate() {
            let weight = wy * edge_weight(fx[x].abs(), edge_x, taper, f64::cos);
            if weight == 0.0 {
                continue;
            }
            let sx = wavelength * fx[x];
            let s2 = sx * sx + sy * sy;
            if s2 >= 1.0 {
                continue; // evanescent
            }
            let weight = weight * edge_weight(s2.sqrt(), 1.0, taper, f64::cos);
            *out = Complex64::from_polar(weight, asm_phase(kz, s2));
        }
    });
    // Shape is w * h by construction.
    Field::from_vec(w, h, data).unwrap_or_else(|_| Field::new(w, h, Complex64::new(0.0, 0.0)))
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::TAU;

    #[test]
    fn unit_modulus_inside_band_zero_outside() {
        // 1 um pitch, 1.5 um light: lambda / 2p = 0.75, so the corners (s up to 1.06) are evanescent.
        let h =
            transfer_function(16, 16, &Propagation { pitch: 1e-6, wavelength: 1.5e-6, z: 3e-6, taper: 0.0 }).unwrap();
        let (fx, fy) = (fftfreq(16, 1e-6), fftfreq(16, 1e-6));
        for y in 0..16 {
            for x in 0..16 {
                let s2 = (1.5e-6f64).powi(2) * (fx[x].powi(2) + fy[y].powi(2));
                let m = h[(x, y)].norm();
                if s2 < 1.0 {
                    assert!((m - 1.0).abs() < 1e-15);
                } else {
                    assert_eq!(m, 0.0);
                }
            }
        }
    }

    #[test]
    fn phase_matches_the_naive_formula_and_is_odd_in_z() {
        let (p, l, z) = (10.8e-6, 520e-9, 1e-3);
        let h = transfer_function(8, 6, &Propagation { pitch: p, wavelength: l, z, taper: 0.0 }).unwrap();
        let hm = transfer_function(8, 6, &Propagation { pitch: p, wavelength: l, z: -z, taper: 0.0 }).unwrap();
        let (fx, fy) = (fftfreq(8, p), fftfreq(6, p));
        for y in 0..6 {
            for x in 0..8 {
                let naive = TAU * z / l * (1.0 - (l * fx[x]).powi(2) - (l * fy[y]).powi(2)).sqrt();
                // f64 naive phase ~1.2e4 rad carries ~2e-12 rad of rounding; the stable form agrees to that.
                assert!((h[(x, y)] - Complex64::from_polar(1.0, naive)).norm() < 1e-10);
                assert!((h[(x, y)] * hm[(x, y)] - 1.0).norm() < 1e-15);
            }
        }
    }

    #[test]
    fn band_limit_binds_only_at_long_distances() {
        // 2x-padded 1280 px at 10.8 um (L = 27.6 mm): inactive at 100 mm, binding beyond ~0.57 m
        // (the band limit 1 / (lambda sqrt((2 z / L)^2 + 1)) of the band-limited ASM).
        let l = 2560.0 * 10.8e-6;
        let nyquist = 1.0 / (2.0 * 10.8e-6);
        assert!(band_limit(520e-9, 0.1, l) > nyquist);
        assert!(band_limit(520e-9, 0.7, l) < nyquist);
        // A binding limit zeroes the outer bins: 64 px, 10 mm.
        let h =
            transfer_function(64, 1, &Propagation { pitch: 10.8e-6, wavelength: 520e-9, z: 0.01, taper: 0.0 }).unwrap();
        let limit = band_limit(520e-9, 0.01, 64.0 * 10.8e-6);
        for (x, f) in fftfreq(64, 10.8e-6).into_iter().enumerate() {
            assert_eq!(h[(x, 0)].norm() == 0.0, f.abs() > limit, "bin {x}");
        }
    }

    #[test]
    fn ten_percent_taper_removes_twelve_percent_of_white_energy() {
        // Per axis the taper keeps 0.9 + 0.1 * mean(w^2) = 0.9 + 0.1 * 3/8 = 0.9375 of a white spectrum;
        // both axes: 0.9375^2 = 0.8789, i.e. 12.1 % removed (docs/DESIGN.md section 3). The grid sampling of the
        // taper region (100 of 1000 bins per axis) makes the discrete mean exact to ~1e-5.
        let h = transfer_function(1000, 1000, &Propagation { pitch: 10.8e-6, wavelength: 520e-9, z: 0.05, taper: 0.1 })
            .unwrap();
        let kept = h.data().iter().map(|v| v.norm_sqr()).sum::<f64>() / 1e6;
        assert!((kept - 0.9375f64.powi(2)).abs() < 1e-3, "{kept}");
    }

    #[test]
    fn rejects_bad_parameters() {
        assert!(transfer_function(4, 4, &Propagation { pitch: 0.0, wavelength: 520e-9, z: 0.1, taper: 0.0 }).is_err());
        assert!(transfer_function(4, 4, &Propagation { pitch: 1e-6, wavelength: 2e-6, z: 0.1, taper: 0.0 }).is_err());
        assert!(
            transfer_function(4, 4, &Propagation { pitch: 1e-6, wavelength: 0.5e-6, z: f64::NAN, taper: 0.0 }).is_err()
        );
        assert!(transfer_function(4, 4, &Propagation { pitch: 1e-6, wavelength: 0.5e-6, z: 0.1, taper: 1.5 }).is_err());
        assert_eq!(
            transfer_function(0, 3, &Propagation { pitch: 1e-6, wavelength: 0.5e-6, z: 0.1, taper: 0.0 })
                .unwrap()
                .shape(),
            (0, 3)
        );
        assert!(
            transfer_function(1 << 20, 1, &Propagation { pitch: 1e-6, wavelength: 0.5e-6, z: 0.1, taper: 0.0 })
                .is_err()
        );
    }
}
