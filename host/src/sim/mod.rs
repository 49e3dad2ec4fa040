//! What a viewer sees of a hologram set, in float64: focal stacks and pupil views, scored against the
//! target focal stack of the MPI the holograms were made from (docs/DESIGN.md section 6).
//!
//! [`simulate`] computes; [`report`] writes pictures and `metrics.json`. Intensities are linear
//! throughout; PSNR is taken on linear intensity after the closed-form least-squares scale (and, for the
//! paper's loss, the mean-ratio scale), SSIM on sRGB after that scale, speckle contrast on linear
//! intensity over the target's flat regions.

pub mod report;
pub mod sweep;

use std::time::Instant;

use indicatif::ProgressBar;
use rph_core::optics::{Colour, Layer};

use crate::grid::Plane;
use crate::io::holo_dir::HoloSet;
use crate::metrics::{self, FlatRegion, MetricError, Psnr, SpeckleContrast, SsimParams};
use crate::mpi::{Mpi, OpticsMismatch};
use crate::reference::ReferenceError;
use crate::reference::asm::{AsmOptions, AsmPropagator};
use crate::reference::target_stack::{DEFAULT_PUPIL_FRACTION, TargetStackError, target_plane};
use crate::reference::viewer::{self, DEFAULT_PUPIL_OFFSET_M, DEFAULT_PUPIL_RADIUS_M, PupilViews};

/// What to simulate.
#[derive(Clone, Debug, PartialEq)]
pub struct SimOptions {
    /// Layer indices to focus at (each layer's distance); empty = every layer.
    pub planes: Vec<u32>,
    /// Layer whose distance the pupil views focus at; `None` = the middle layer.
    pub view_layer: Option<u32>,
    /// Pupil radius for the views, metres.
    pub pupil_radius_m: f64,
    /// Horizontal offset of the left and right pupils, metres.
    pub pupil_offset_m: f64,
    /// Propagation options of every viewer hop.
    pub asm: AsmOptions,
}

impl Default for SimOptions {
    fn default() -> Self {
        SimOptions {
            planes: Vec::new(),
            view_layer: None,
            pupil_radius_m: DEFAULT_PUPIL_RADIUS_M,
            pupil_offset_m: DEFAULT_PUPIL_OFFSET_M,
            asm: AsmOptions::default(),
        }
    }
}

/// Scores of one colour at one focal plane against the target.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ColourScore {
    /// PSNR of linear intensity after the least-squares scale.
    pub psnr_ls: Psnr,
    /// PSNR of linear intensity after the mean-ratio scale.
    pub psnr_mean_ratio: Psnr,
    /// SSIM of the sRGB-encoded images (least-squares-scaled reconstruction), data range 1; `None`
    /// below the 11 x 11 window.
    pub ssim_srgb: Option<f64>,
    /// Speckle contrast over the target's flat regions; `None` when the target has none.
    pub speckle: Option<SpeckleContrast>,
}

/// One focal plane.
#[derive(Clone, Debug, PartialEq)]
pub struct PlaneSim {
    /// The layer focused at.
    pub layer: Layer,
    /// Simulated intensity per colour (`None` for colours absent from the set).
    pub recon: [Option<Plane>; 3],
    /// Target intensity per colour, when an MPI was given.
    pub target: Option<[Plane; 3]>,
    /// Scores per colour, when an MPI was given and the colour is present.
    pub scores: [Option<ColourScore>; 3],
}

/// Everything [`simulate`] computed.
#[derive(Clone, Debug)]
pub struct SimResult {
    /// The focal planes, in the order asked for.
    pub planes: Vec<PlaneSim>,
    /// The layer the pupil views focus at.
    pub view_layer: Layer,
    /// Left, centre and right views per colour (`None` for absent colours, or all when skipped).
    pub views: [Option<PupilViews>; 3],
    /// Why the pupil views were not computed (a single-plane set-up has no eyepiece focal length).
    pub views_skipped: Option<String>,
    /// Wall-clock seconds per stage: (name, seconds).
    pub seconds: Vec<(&'static str, f64)>,
}

/// Why a simulation could not run.
#[derive(Debug, thiserror::Error)]
pub enum SimError {
    /// A layer index past the optics' layers.
    #[error("layer {index}: the optics have layers 0..{last}")]
    Layer {
        /// The index asked for.
        index: u32,
        /// The last layer.
        last: u32,
    },
    /// The MPI's size or layers are not the holograms' optics (the mismatch is the source).
    #[error("the MPI does not fit the holograms' optics")]
    Mpi(#[source] OpticsMismatch),
    /// A focal plane could not be simulated (the cause is the source).
    #[error("focal plane at layer {layer} ({colour})")]
    FocalPlane {
        /// The layer.
        layer: u32,
        /// The colour.
        colour: &'static str,
        /// Why.
        #[source]
        error: ReferenceError,
    },
    /// The pupil views could not be simulated (the cause is the source).
    #[error("pupil views ({colour})")]
    Views {
        /// The colour.
        colour: &'static str,
        /// Why.
        #[source]
        error: ReferenceError,
    },
    /// The target plane could not be made.
    #[error(transparent)]
    Target(#[from] TargetStackError),
    /// A score could not be computed.
    #[error(transparent)]
    Metric(#[from] MetricError),
}

fn layer_of(set: &HoloSet, index: u32) -> Result<Layer, SimError> {
    let n = set.optics().layer_count();
    set.optics().layer(index).ok_or(SimError::Layer { index, last: n - 1 })
}

/// Simulates the focal stack and pupil views of `set`, and scores them against `mpi`'s target stack.
/// `progress` advances once per (plane, colour) and per view colour.
pub fn simulate(
    set: &HoloSet,
    mpi: Option<&Mpi>,
    options: &SimOptions,
    progress: &ProgressBar,
) -> Result<SimResult, SimError> {
    let optics = set.optics();
    if let Some(mpi) = mpi {
        crate::mpi::check_against_optics(mpi, optics).map_err(SimError::Mpi)?;
    }
    let indices: Vec<u32> =
        if options.planes.is_empty() { (0..optics.layer_count()).collect() } else { options.planes.clone() };
    let layers = indices.iter().map(|&i| layer_of(set, i)).collect::<Result<Vec<_>, _>>()?;
    let view_layer = layer_of(set, options.view_layer.unwrap_or(optics.layer_count() / 2))?;
    progress.set_length((layers.len() * set.colours().len() + set.colours().len()) as u64);

    let prop = AsmPropagator::new();
    let mut seconds = Vec::new();
    let (mut t_recon, mut t_target) = (0.0, 0.0);
    let mut planes = Vec::with_capacity(layers.len());
    for layer in layers {
        let start = Instant::now();
        let mut recon: [Option<Plane>; 3] = [None, None, None];
        for &c in set.colours() {
            let frames = set.phases(c).unwrap_or_default();
            let stack = viewer::focal_stack(&prop, frames, optics, c, Some(&[layer.distance_m]), &options.asm)
                .map_err(|error| SimError::FocalPlane { layer: layer.index, colour: c.name(), error })?;
            recon[c.index()] = stack.into_iter().next();
            progress.inc(1);
        }
        t_recon += start.elapsed().as_secs_f64();
        let start = Instant::now();
        let target = match mpi {
            Some(mpi) => Some(target_plane(mpi, optics, layer.distance_m, DEFAULT_PUPIL_FRACTION)?),
            None => None,
        };
        let scores = match &target {
            Some(t) => score_plane(&recon, t)?,
            None => [None, None, None],
        };
        t_target += start.elapsed().as_secs_f64();
        planes.push(PlaneSim { layer, recon, target, scores });
    }
    seconds.push(("focal stack", t_recon));
    if mpi.is_some() {
        seconds.push(("target stack and scores", t_target));
    }

    let start = Instant::now();
    let mut views: [Option<PupilViews>; 3] = [None, None, None];
    let views_skipped = optics.focal_length().is_none().then(|| {
        "pupil views skipped: a single-plane (2D) configuration has no eyepiece focal length, so no pupil \
         position is defined; the plane is scored without them"
            .to_string()
    });
    let view_colours = if views_skipped.is_some() { &[][..] } else { set.colours() };
    for &c in view_colours {
        let frames = set.phases(c).unwrap_or_default();
        let v = viewer::pupil_views(
            &prop,
            frames,
            optics,
            c,
            view_layer.distance_m,
            options.pupil_radius_m,
            options.pupil_offset_m,
            &options.asm,
        )
        .map_err(|error| SimError::Views { colour: c.name(), error })?;
        views[c.index()] = Some(v);
        progress.inc(1);
    }
    seconds.push(("pupil views", start.elapsed().as_secs_f64()));
    Ok(SimResult { planes, view_layer, views, views_skipped, seconds })
}

/// Whether a target plane holds no light at all (an all-transparent or black MPI in this colour): a
/// score against it would be meaningless (SSIM 1, PSNR undefined).
pub fn is_empty_target(t: &Plane) -> bool {
    t.data().iter().all(|&v| v == 0.0)
}

/// Scores each present colour of one plane against its target; colours whose target is empty get none.
fn score_plane(recon: &[Option<Plane>; 3], target: &[Plane; 3]) -> Result<[Option<ColourScore>; 3], MetricError> {
    let mut out = [None, None, None];
    for c in Colour::ALL {
        let (Some(r), t) = (&recon[c.index()], &target[c.index()]) else { continue };
        if is_empty_target(t) {
            continue; // nothing to score against: the report says "empty target"
        }
        let psnr_ls = metrics::psnr_least_squares(r, t, metrics::DEFAULT_PEAK)?;
        let psnr_mean_ratio = metrics::psnr_mean_ratio(r, t, metrics::DEFAULT_PEAK)?;
        let scaled = r.map(|&v| v * psnr_ls.scale);
        let ssim_srgb = if r.width() >= 11 && r.height() >= 11 {
            let enc = |p: &Plane| p.map(|&v| crate::srgb::encode(v));
            Some(metrics::ssim(&enc(&scaled), &enc(t), &SsimParams::new(1.0))?)
        } else {
            None
        };
        let speckle = metrics::speckle_contrast(r, t, &FlatRegion::default()).ok();
        out[c.index()] = Some(ColourScore { psnr_ls, psnr_mean_ratio, ssim_srgb, speckle });
    }
    Ok(out)
}
