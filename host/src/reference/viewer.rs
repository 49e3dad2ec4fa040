//! What a viewer sees (docs/DESIGN.md section 6): focal stacks and pupil-restricted views of SLM phase frames.
//!
//! The SLM shows phase-only frames `exp(i slm_t)`, time-multiplexed, so the eye integrates intensities:
//! `I(z) = mean_t |ASM(exp(i slm_t), z)|^2`. With the eye at the eyepiece's back focal plane (telecentric),
//! a point `(x_p, y_p)` of the eye's pupil receives the plane wave of spatial frequency `(x_p, y_p) /
//! (lambda f)`, so the pupil is a circular aperture in the angular spectrum (centre `(x_p, y_p) / (lambda
//! f)`, radius `r_p / (lambda f)`); since propagation is a multiplication in that same spectrum, it applies
//! at the SLM plane or at any propagated plane alike.
//!
//! Coordinates: x grows with the column index; "left" is negative x. No image inversion through the
//! eyepiece is modelled: views are shown in the SLM's frame.
//!
//! The whole sampled band spans `lambda f / (2 p)` of pupil in each direction (0.88 / 0.70 / 0.60 mm at
//! 660 / 520 / 450 nm, f = 28.9 mm, 10.8 um): an eye pupil of 2-4 mm takes in all of it and sees no
//! parallax at all. The default views therefore use small pupils inside the band (radius
//! [`DEFAULT_PUPIL_RADIUS_M`] = 0.25 mm at offsets of +-[`DEFAULT_PUPIL_OFFSET_M`] = 0.3 mm): left and right
//! do not overlap and stay inside the band for all three colours (0.55 mm < 0.60 mm).

use num_complex::Complex64;
use rph_core::optics::{Colour, Optics};

use super::asm::{AsmOptions, AsmPropagator, SpectralAperture};
use super::error::{ReferenceError, check, check_shape};
use crate::grid::{Field, Plane};

/// Default pupil radius of [`pupil_views`], metres (0.25 mm).
pub const DEFAULT_PUPIL_RADIUS_M: f64 = 0.25e-3;
/// Default horizontal offset of the left and right pupils, metres (0.3 mm).
pub const DEFAULT_PUPIL_OFFSET_M: f64 = 0.3e-3;

/// A circular eye pupil in the eyepiece's back focal plane, metres.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pupil {
    /// Centre, x (positive: right).
    pub centre_x_m: f64,
    /// Centre, y (positive: down the rows).
    pub centre_y_m: f64,
    /// Radius.
    pub radius_m: f64,
}

impl Pupil {
    /// The aperture this pupil cuts from the angular spectrum at `wavelength` behind an eyepiece of focal
    /// length `focal_m`: centre and radius divided by `lambda f`.
    pub fn aperture(&self, wavelength: f64, focal_m: f64) -> SpectralAperture {
        let s = 1.0 / (wavelength * focal_m);
        SpectralAperture { centre_fx: self.centre_x_m * s, centre_fy: self.centre_y_m * s, radius: self.radius_m * s }
    }
}

/// Left, centre and right pupil views of one plane.
#[derive(Clone, Debug, PartialEq)]
pub struct PupilViews {
    /// Pupil at x = -offset.
    pub left: Plane,
    /// Pupil at the centre.
    pub centre: Plane,
    /// Pupil at x = +offset.
    pub right: Plane,
}

/// Checks that there is at least one frame and that all frames share one shape.
fn check_frames(slm: &[Plane]) -> Result<(usize, usize), ReferenceError> {
    let first = slm.first().ok_or(ReferenceError::Count { what: "SLM frames", got: 0, expected: 1 })?;
    for (t, p) in slm.iter().enumerate() {
        check_shape(|| format!("SLM frame {t}"), p.shape(), first.shape())?;
    }
    Ok(first.shape())
}

/// Mean over frames of |ASM(exp(i slm_t), z)|^2 (through `options.aperture`, if any).
fn mean_intensity(
    prop: &AsmPropagator,
    slm: &[Plane],
    optics: &Optics,
    colour: Colour,
    z: f64,
    options: &AsmOptions,
) -> Result<Plane, ReferenceError> {
    let (w, h) = check_frames(slm)?;
    let mut sum = Plane::new(w, h, 0.0);
    for frame in slm {
        let u = frame.map(|&p| if p.is_finite() { Complex64::from_polar(1.0, p) } else { Complex64::new(1.0, 0.0) });
        let v: Field = prop.propagate(&u, optics, colour, z, options)?;
        for (s, v) in sum.data_mut().iter_mut().zip(v.data()) {
            *s += v.norm_sqr();
        }
    }
    let n = slm.len() as f64;
    Ok(sum.map(|&s| s / n))
}

/// The focal stack of time-multiplexed SLM phase frames at one colour: one intensity plane per distance
/// (metres from the SLM; `None`: every layer's distance of `optics`), `mean_t |ASM(exp(i slm_t), z)|^2`.
/// A non-finite SLM phase is shown as phase 0.
pub fn focal_stack(
    prop: &AsmPropagator,
    slm: &[Plane],
    optics: &Optics,
    colour: Colour,
    distances: Option<&[f64]>,
    options: &AsmOptions,
) -> Result<Vec<Plane>, ReferenceError> {
    let layer_distances: Vec<f64> = optics.layers().map(|l| l.distance_m).collect();
    let distances = distances.unwrap_or(&layer_distances);
    distances.iter().map(|&z| mean_intensity(prop, slm, optics, colour, z, options)).collect()
}

/// The intensity seen at distance `z` through one pupil (needs the eyepiece focal length of `optics`).
pub fn pupil_view(
    prop: &AsmPropagator,
    slm: &[Plane],
    optics: &Optics,
    colour: Colour,
    z: f64,
    pupil: &Pupil,
    options: &AsmOptions,
) -> Result<Plane, ReferenceError> {
    let focal = optics.focal_length().ok_or(ReferenceError::NoFocalLength)?;
    check("pupil radius (m)", pupil.radius_m, |r| r >= 0.0, "finite and >= 0")?;
    let aperture = Some(pupil.aperture(optics.wavelength(colour), focal));
    mean_intensity(prop, slm, optics, colour, z, &AsmOptions { aperture, ..*options })
}

/// Left, centre and right views at distance `z` through pupils of radius `radius_m` centred at
/// (-`offset_m`, 0), (0, 0) and (+`offset_m`, 0); see the module docs for the defaults
/// [`DEFAULT_PUPIL_RADIUS_M`] and [`DEFAULT_PUPIL_OFFSET_M`].
#[allow(clippy::too_many_arguments)]
pub fn pupil_views(
    prop: &AsmPropagator,
    slm: &[Plane],
    optics: &Optics,
    colour: Colour,
    z: f64,
    radius_m: f64,
    offset_m: f64,
    options: &AsmOptions,
) -> Result<PupilViews, ReferenceError> {
    check("pupil offset (m)", offset_m, |_| true, "finite")?;
    let view = |x: f64| {
        let pupil = Pupil { centre_x_m: x, centre_y_m: 0.0, radius_m };
        pupil_view(prop, slm, optics, colour, z, &pupil, options)
    };
    Ok(PupilViews { left: view(-offset_m)?, centre: view(0.0)?, right: view(offset_m)? })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::reference::asm::AsmOptions;
    use crate::reference::fft::fftfreq;
    use crate::reference::test_util::random_plane;
    use rph_core::optics::OpticsParams;
    use std::f64::consts::TAU;

    fn optics() -> Optics {
        OpticsParams { width: 64, height: 32, ..Default::default() }.validate().unwrap()
    }

    #[test]
    fn focal_stack_at_the_slm_is_unit_intensity_and_elsewhere_the_frame_mean() {
        let o = optics();
        let prop = AsmPropagator::new();
        let frames: Vec<Plane> = (0..2).map(|t| random_plane(64, 32, t).map(|&p| p * TAU)).collect();
        let opts = AsmOptions::default();
        let z = 0.25e-3;
        let stack = focal_stack(&prop, &frames[..1], &o, Colour::Green, Some(&[0.0, z]), &opts).unwrap();
        // A phase-only field has |exp(i phi)|^2 = 1 exactly in its own plane.
        assert!(stack[0].data().iter().all(|&i| (i - 1.0).abs() < 1e-15));
        // Elsewhere: |ASM(field, z)|^2 of the one frame, and the mean over two frames.
        let field = |t: usize| frames[t].map(|&p| Complex64::from_polar(1.0, p));
        let single = prop.propagate(&field(0), &o, Colour::Green, z, &opts).unwrap().map(|v| v.norm_sqr());
        assert_eq!(stack[1], single);
        let two = focal_stack(&prop, &frames, &o, Colour::Green, Some(&[z]), &opts).unwrap();
        let other = prop.propagate(&field(1), &o, Colour::Green, z, &opts).unwrap().map(|v| v.norm_sqr());
        for i in 0..64 * 32 {
            let expected = (single.data()[i] + other.data()[i]) / 2.0;
            assert!((two[0].data()[i] - expected).abs() < 1e-14);
        }
        // Default planes: one per layer.
        assert_eq!(focal_stack(&prop, &frames[..1], &o, Colour::Red, None, &opts).unwrap().len(), 21);
    }

    #[test]
    fn a_wave_tilted_left_is_dark_in_the_right_pupil() {
        // A periodic tilt on an exact bin (-14 bins of 1 / (64 p) = -20.25 c/mm) has one spectral line:
        // at 520 nm, f = 28.87 mm it lands at x_p = lambda f fx = -0.304 mm, inside the left pupil (centre
        // -0.3 mm, radius 0.25 mm), outside the centre and right ones. Those see rounding noise only
        // (~eps^2 per sample); threshold 1e-20 of the left view's intensity. Planes at 0 and 1 mm: periodic
        // on this 0.69 mm window, the band limit (1 / (lambda sqrt((2z/L)^2 + 1)) = 0.66 / lambda z... ) would
        // cut the 20 c/mm line beyond ~65 mm.
        let o = optics();
        let prop = AsmPropagator::new();
        let fx = fftfreq(64, o.pitch())[64 - 14];
        let slm = vec![Plane::from_fn(64, 32, |x, _| (TAU * fx * x as f64 * o.pitch()).rem_euclid(TAU))];
        let opts = AsmOptions::periodic();
        for z in [0.0, 1e-3] {
            let v =
                pupil_views(&prop, &slm, &o, Colour::Green, z, DEFAULT_PUPIL_RADIUS_M, DEFAULT_PUPIL_OFFSET_M, &opts)
                    .unwrap();
            let mean = |p: &Plane| p.data().iter().sum::<f64>() / p.len() as f64;
            assert!((mean(&v.left) - 1.0).abs() < 1e-12, "left carries all the light: {}", mean(&v.left));
            assert!(mean(&v.right) < 1e-20, "right: {}", mean(&v.right));
            assert!(mean(&v.centre) < 1e-20, "centre: {}", mean(&v.centre));
        }
    }

    #[test]
    fn default_pupils_fit_inside_every_colour_band() {
        let o = Optics::default();
        let f = o.focal_length().unwrap();
        for c in Colour::ALL {
            let half_band = o.wavelength(c) * f / (2.0 * o.pitch());
            assert!(DEFAULT_PUPIL_OFFSET_M + DEFAULT_PUPIL_RADIUS_M < half_band, "{c:?}: {half_band}");
        }
        const { assert!(DEFAULT_PUPIL_OFFSET_M > DEFAULT_PUPIL_RADIUS_M, "left and right views are disjoint") };
    }

    #[test]
    fn bad_input_is_an_error() {
        let o = optics();
        let prop = AsmPropagator::new();
        let opts = AsmOptions::default();
        assert!(focal_stack(&prop, &[], &o, Colour::Red, None, &opts).is_err());
        let mixed = vec![Plane::new(4, 4, 0.0), Plane::new(4, 5, 0.0)];
        assert!(matches!(focal_stack(&prop, &mixed, &o, Colour::Red, None, &opts), Err(ReferenceError::Shape { .. })));
        let single = OpticsParams { layers: Some(1), diopter_max: 0.0, near_layer_m: 0.095, ..Default::default() }
            .validate()
            .unwrap();
        let frame = vec![Plane::new(4, 4, 0.0)];
        let r = pupil_views(&prop, &frame, &single, Colour::Red, 0.0, 1e-4, 1e-4, &opts);
        assert!(matches!(r, Err(ReferenceError::NoFocalLength)));
        let bad = Pupil { centre_x_m: 0.0, centre_y_m: 0.0, radius_m: -1.0 };
        assert!(pupil_view(&prop, &frame, &o, Colour::Red, 0.0, &bad, &opts).is_err());
    }
}
