//! The bench's errors: the SLM field against the f64 pipeline's (relative L2, RMS wrapped phase), and the
//! simulated focal stack against the f64 pipeline's reconstruction and against the target stack.

use num_complex::{Complex32, Complex64};
use rph_core::optics::{Colour, Optics};

use crate::grid::{Field, Plane, ShapeError};
use crate::metrics::{self, MetricError, PhaseErrorOptions};
use crate::reference::ReferenceError;
use crate::reference::asm::{AsmOptions, AsmPropagator};
use crate::reference::viewer;

/// Why a score could not be computed.
#[derive(Debug, thiserror::Error)]
pub enum ScoreError {
    /// Not one engine field per reference field.
    #[error("{engine} engine fields for {reference} reference")]
    Fields {
        /// Engine fields.
        engine: usize,
        /// Reference fields.
        reference: usize,
    },
    /// An engine field of another length than its reference.
    #[error(transparent)]
    Shape(#[from] ShapeError),
    /// A metric refused its inputs.
    #[error(transparent)]
    Metric(#[from] MetricError),
    /// The reference viewer refused.
    #[error(transparent)]
    Reference(#[from] ReferenceError),
}

/// Field errors pooled over the colours.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FieldError {
    /// `sqrt(sum_c ||a_c - b_c||^2 / sum_c ||b_c||^2)`.
    pub rel_l2: f64,
    /// `sqrt(mean_c rms_c^2)` of the per-pixel wrapped `arg(a conj(b))`, uniform weights, no offset removed
    /// (engine and reference use the same random phases, so there is no offset to remove).
    pub phase_rms_rad: f64,
}

/// The engine's f32 SLM fields (one per colour) against the reference's.
pub fn field_error(engine: &[Vec<Complex32>], reference: &[Field]) -> Result<FieldError, ScoreError> {
    if engine.len() != reference.len() {
        return Err(ScoreError::Fields { engine: engine.len(), reference: reference.len() });
    }
    let (mut d2, mut r2, mut p2) = (0.0, 0.0, 0.0);
    for (e, r) in engine.iter().zip(reference) {
        let (w, h) = r.shape();
        let a = Field::from_vec(w, h, e.iter().map(|v| Complex64::new(v.re as f64, v.im as f64)).collect())?;
        let rel = metrics::relative_l2(&a, r)?;
        let e2: f64 = r.data().iter().map(|v| v.norm_sqr()).sum();
        d2 += if rel.is_finite() { rel * rel * e2 } else { a.data().iter().map(|v| v.norm_sqr()).sum() };
        r2 += e2;
        p2 += metrics::field_phase_error(&a, r, &PhaseErrorOptions::default())?.rms_rad.powi(2);
    }
    let n = engine.len().max(1) as f64;
    let rel_l2 = if r2 > 0.0 {
        (d2 / r2).sqrt()
    } else if d2 > 0.0 {
        f64::INFINITY
    } else {
        0.0
    };
    Ok(FieldError { rel_l2, phase_rms_rad: (p2 / n).sqrt() })
}

/// The focal planes (mean intensity over the frames) of each colour's phase frames at `distances`:
/// `out[plane][colour]`.
pub fn reconstruct(
    prop: &AsmPropagator,
    optics: &Optics,
    phases: &[Vec<Plane>; 3],
    distances: &[f64],
) -> Result<Vec<[Plane; 3]>, ScoreError> {
    let stack =
        |c: Colour| viewer::focal_stack(prop, &phases[c.index()], optics, c, Some(distances), &AsmOptions::default());
    let (r, g, b) = (stack(Colour::Red)?, stack(Colour::Green)?, stack(Colour::Blue)?);
    Ok(r.into_iter().zip(g).zip(b).map(|((r, g), b)| [r, g, b]).collect())
}

/// Mean PSNR (dB) over planes and colours of `recon` against `reference`, each plane after the
/// least-squares scale, peak = the reference plane's maximum (each plane normalised to its own
/// peak, as a [0, 1] image). Planes whose reference is zero (a colour the scene does not emit) are left
/// out; `None` if none is left.
pub fn stack_psnr(recon: &[[Plane; 3]], reference: &[[Plane; 3]], peak_one: bool) -> Result<Option<f64>, ScoreError> {
    let mut sum = 0.0;
    let mut n = 0usize;
    for (r, t) in recon.iter().zip(reference) {
        for c in 0..3 {
            let peak = if peak_one { 1.0 } else { t[c].data().iter().fold(0.0f64, |m, &v| m.max(v)) };
            if peak.is_nan() || peak <= 0.0 || t[c].data().iter().all(|&v| v == 0.0) {
                continue;
            }
            let p = metrics::psnr_least_squares(&r[c], &t[c], peak)?;
            // An exact match (infinite PSNR) is capped at 200 dB so that means stay finite.
            sum += p.db.min(200.0);
            n += 1;
        }
    }
    Ok(if n > 0 { Some(sum / n as f64) } else { None })
}
