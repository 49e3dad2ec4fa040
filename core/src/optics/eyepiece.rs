//! Diopter-to-distance mappings of the eyepiece models.
//!
//! Both are fixed by two anchors: the layer at `diopter_min` sits `far` metres from the SLM and the layer
//! at `diopter_max` sits `near` metres from it (nearer the viewer, farther from the SLM: `near > far`).

/// How the eyepiece maps a layer's diopter to its distance from the SLM.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum EyepieceModel {
    /// Eye at the eyepiece's back focal plane: distance is linear in diopters (Newton's form,
    /// `z = z_far + f^2 (D - D_min)`), so the gaps between uniformly spaced layers are uniform.
    #[default]
    Telecentric,
    /// Eye at the lens: a layer at distance `d` in front of a lens of focal length `f` is seen at
    /// `D = 1/d - 1/f` diopters, so `d = f / (D f + 1)` and the gaps shrink towards the viewer.
    ThinLens,
}

/// The solved mapping: `distance(D)` in metres from the SLM.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Mapping {
    /// A single plane (no diopter range): every diopter maps to `z`.
    Single { z: f64 },
    /// `z = z_far + slope (D - d_min)`, `slope = f^2`.
    Linear { z_far: f64, d_min: f64, slope: f64 },
    /// `z = lens - f / (D f + 1)`, `lens` the SLM-to-lens distance.
    ThinLens { lens: f64, focal: f64 },
}

impl Mapping {
    /// Solves the model for the anchors; `None` when no eyepiece of this model fits them.
    ///
    /// The caller guarantees finite anchors, `0 <= d_min`, and `far < near` when `d_min < d_max`.
    pub(crate) fn solve(model: EyepieceModel, d_min: f64, d_max: f64, far: f64, near: f64) -> Option<Self> {
        let dd = d_max - d_min;
        let dz = near - far;
        if dd <= 0.0 {
            return Some(Mapping::Single { z: far });
        }
        match model {
            EyepieceModel::Telecentric => Some(Mapping::Linear { z_far: far, d_min, slope: dz / dd }),
            EyepieceModel::ThinLens => {
                // f/(d_min f + 1) - f/(d_max f + 1) = dz, a quadratic a f^2 + b f + c = 0 with:
                let a = dd - dz * d_min * d_max;
                let b = -dz * (d_min + d_max);
                let c = -dz;
                if a <= 0.0 {
                    return None;
                }
                let disc = b * b - 4.0 * a * c; // > 0: a > 0 and c < 0
                let focal = (-b + libm::sqrt(disc)) / (2.0 * a);
                if !(focal.is_finite() && focal > 0.0) {
                    return None;
                }
                let lens = far + focal / (d_min * focal + 1.0);
                Some(Mapping::ThinLens { lens, focal })
            }
        }
    }

    /// Distance from the SLM of a plane at `diopter`, metres.
    pub(crate) fn distance(&self, diopter: f64) -> f64 {
        match *self {
            Mapping::Single { z } => z,
            Mapping::Linear { z_far, d_min, slope } => z_far + slope * (diopter - d_min),
            Mapping::ThinLens { lens, focal } => lens - focal / (diopter * focal + 1.0),
        }
    }

    /// The eyepiece focal length, metres (`None` for a single plane, where nothing fixes it).
    pub(crate) fn focal_length(&self) -> Option<f64> {
        match *self {
            Mapping::Single { .. } => None,
            Mapping::Linear { slope, .. } => Some(libm::sqrt(slope)),
            Mapping::ThinLens { focal, .. } => Some(focal),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn telecentric_default_focal_length_is_28_9_mm() {
        let m = Mapping::solve(EyepieceModel::Telecentric, 0.0, 6.0, 0.095, 0.100).unwrap();
        // f^2 = 5 mm / 6 D  ->  f = sqrt(0.005 / 6) m = 28.87 mm (docs/DESIGN.md section 2).
        let f = m.focal_length().unwrap();
        assert!((f - libm::sqrt(0.005 / 6.0)).abs() < 1e-15);
        assert!((m.distance(3.0) - 0.0975).abs() < 1e-15);
    }

    #[test]
    fn thin_lens_hits_both_anchors_and_obeys_the_lens_equation() {
        let m = Mapping::solve(EyepieceModel::ThinLens, 0.0, 6.0, 0.095, 0.100).unwrap();
        assert!((m.distance(0.0) - 0.095).abs() < 1e-15);
        assert!((m.distance(6.0) - 0.100).abs() < 1e-15);
        let Mapping::ThinLens { lens, focal } = m else { panic!("wrong model") };
        // Independent check: the quadratic's root for d_min = 0 is f = (0.03 + sqrt(0.0009 + 0.12)) / 12.
        let expected = (0.03 + libm::sqrt(0.0009 + 0.12)) / 12.0;
        assert!((focal - expected).abs() < 1e-15, "{focal} vs {expected}");
        // A plane at distance d from the lens is seen at 1/d - 1/f diopters.
        for d in [0.0, 1.5, 3.3, 6.0] {
            let from_lens = lens - m.distance(d);
            assert!((1.0 / from_lens - 1.0 / focal - d).abs() < 1e-9);
        }
    }

    #[test]
    fn thin_lens_with_nonzero_diopter_min_hits_anchors() {
        let m = Mapping::solve(EyepieceModel::ThinLens, 1.0, 4.0, 0.050, 0.052).unwrap();
        assert!((m.distance(1.0) - 0.050).abs() < 1e-14);
        assert!((m.distance(4.0) - 0.052).abs() < 1e-14);
    }

    #[test]
    fn thin_lens_rejects_impossible_anchors() {
        // a = dd - dz d_min d_max <= 0: 10 D..20 D cannot span 10 mm with one thin lens.
        assert!(Mapping::solve(EyepieceModel::ThinLens, 10.0, 20.0, 0.0, 0.05).is_none());
    }
}
