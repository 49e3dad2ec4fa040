//! Exact layered compositing of an MPI into the complex field at the SLM (docs/DESIGN.md section 3).
//!
//! The ground truth that the core's C-RSD fast path approximates: every gap is a full band-limited ASM
//! step, every layer is composited over the propagated field with its alpha, then one long ASM hop takes
//! the front field back to the SLM plane.
//!
//! ```text
//! U = 0
//! for l in 0..N:                          # from the SLM side towards the viewer
//!     U = ASM(U, gap_before(l))           # skipped while U is all zero
//!     E = (s A + b) exp(i phi_l)          # A = sqrt(linear colour); s = 1, b = 0 without an LAE
//!     U = U (1 - alpha_l) + E alpha_l
//! V = ASM(U, -z_last)
//! ```
//!
//! Layers whose alpha is zero everywhere only propagate (their colour is ignored, exactly as the formula
//! gives), and their phases are never generated.

use num_complex::Complex64;
use rph_core::optics::{Colour, Optics};

use super::asm::{AsmOptions, AsmPropagator};
use super::error::{ReferenceError, check_shape};
use super::lae::Lae;
use super::layered::run_layers;
use super::phases::PhaseSource;
use crate::grid::Field;
use crate::mpi::Mpi;

/// Propagation options of the two kinds of hop.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct CompositeOptions {
    /// The short hops between layers.
    pub gap: AsmOptions,
    /// The long hop from the last layer back to the SLM.
    pub long_hop: AsmOptions,
}

impl CompositeOptions {
    /// Both hops periodic (no padding): exact composition of hops, for tests.
    pub fn periodic() -> Self {
        CompositeOptions { gap: AsmOptions::periodic(), long_hop: AsmOptions::periodic() }
    }
}

/// Checks that an MPI, an optional LAE and a frame fit the optics configuration.
fn check_inputs(mpi: &Mpi, optics: &Optics, frame: u32, lae: Option<&Lae>) -> Result<(), ReferenceError> {
    crate::mpi::check_against_optics(mpi, optics)?;
    let n = optics.layer_count() as usize;
    let shape = (optics.width() as usize, optics.height() as usize);
    if let Some(lae) = lae {
        if lae.layers() != n {
            return Err(ReferenceError::Count { what: "LAE layers", got: lae.layers(), expected: n });
        }
        if frame as usize >= lae.frames() {
            return Err(ReferenceError::Count {
                what: "frame index (LAE frames)",
                got: frame as usize,
                expected: lae.frames(),
            });
        }
        check_shape(|| "LAE planes".into(), lae.shape(), shape)?;
    }
    Ok(())
}

/// The complex field at the SLM for one colour and frame: the MPI composited front to back with the phases
/// of `phases` and the encoder `lae` (`None` = identity), then propagated back to the SLM.
#[allow(clippy::too_many_arguments)]
pub fn composite(
    prop: &AsmPropagator,
    mpi: &Mpi,
    optics: &Optics,
    colour: Colour,
    frame: u32,
    phases: &dyn PhaseSource,
    lae: Option<&Lae>,
    options: &CompositeOptions,
) -> Result<Field, ReferenceError> {
    check_inputs(mpi, optics, frame, lae)?;
    let (w, h) = (mpi.width(), mpi.height());
    let c = colour.index();
    let mut u = Field::new(w, h, Complex64::new(0.0, 0.0));
    let gaps: Vec<f64> = optics.layers().map(|layer| layer.gap_before_m).collect();
    let gap = |l: usize, u: &mut Field| -> Result<(), ReferenceError> {
        if gaps[l] != 0.0 {
            *u = prop.propagate(u, optics, colour, gaps[l], &options.gap)?;
        }
        Ok(())
    };
    let lit = run_layers(gaps.len(), &mut u, gap, |l, u| {
        let src = mpi.layer(l);
        if src.is_empty() {
            return Ok(false);
        }
        let phi = phases.phase(colour, frame, l as u32, w, h);
        check_shape(|| format!("phase plane of layer {l}"), phi.shape(), (w, h))?;
        if let Some(&v) = phi.data().iter().find(|v| !v.is_finite()) {
            return Err(ReferenceError::Parameter { name: "random phase", value: v, reason: "must be finite" });
        }
        let sb = lae.and_then(|lae| lae.get(l, frame as usize, colour));
        let colour_plane = src.colour[c].data();
        let alpha = src.alpha.data();
        for (i, v) in u.data_mut().iter_mut().enumerate() {
            let a = f64::from(alpha[i]);
            let amp = f64::from(colour_plane[i]).sqrt();
            let amp = match sb {
                Some((s, b)) => s.data()[i] * amp + b.data()[i],
                None => amp,
            };
            let e = Complex64::from_polar(amp, phi.data()[i]);
            *v = *v * (1.0 - a) + e * a;
        }
        Ok(u.data().iter().any(|v| *v != Complex64::new(0.0, 0.0)))
    })?;
    if !lit {
        return Ok(u);
    }
    prop.propagate(&u, optics, colour, -optics.long_hop_distance(), &options.long_hop)
}

/// [`composite`] for all three colours of a frame, in channel order.
#[allow(clippy::too_many_arguments)]
pub fn composite_colours(
    prop: &AsmPropagator,
    mpi: &Mpi,
    optics: &Optics,
    frame: u32,
    phases: &dyn PhaseSource,
    lae: Option<&Lae>,
    options: &CompositeOptions,
) -> Result<[Field; 3], ReferenceError> {
    let [r, g, b] = Colour::ALL.map(|c| composite(prop, mpi, optics, c, frame, phases, lae, options));
    Ok([r?, g?, b?])
}

#[cfg(test)]
mod tests;
