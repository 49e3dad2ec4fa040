//! Hologram generation drivers: MPI in, a [`HoloSet`] of SLM phase patterns out.
//!
//! [`reference_holograms`] runs the exact float64 pipeline (an ASM hop for every gap, docs/DESIGN.md section 3)
//! with host random phases: slow, but the ground truth the core engine's fast path is measured against.

use std::str::FromStr;

use indicatif::ProgressBar;
use rph_core::optics::{Colour, Optics};
use rph_core::phase::{Period, RandomPhase};

use crate::io::holo_dir::{HoloSet, PatternError};
use crate::mpi::{Mpi, OpticsMismatch};
use crate::reference::ReferenceError;
use crate::reference::asm::AsmPropagator;
use crate::reference::composite::{CompositeOptions, composite};
use crate::reference::lae::Lae;
use crate::reference::phases::CorePhases;
use crate::reference::quantise::{PhaseLevels, amplitude_discard};
use crate::unknown::UnknownName;

/// The SLM's phase levels applied after amplitude discard.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Levels {
    /// Continuous phase (the files' own precision: 256 levels in png8, exact in npy).
    #[default]
    Continuous,
    /// `2^bits` uniform levels.
    Uniform(u32),
    /// The TI phase light modulator's 16 non-uniform levels, scaled per colour.
    TiPlm,
}

impl std::fmt::Display for Levels {
    /// The same spelling [`Levels::from_str`] reads: `none`, `plm`, `uniform:BITS`.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Levels::Continuous => write!(f, "none"),
            Levels::Uniform(bits) => write!(f, "uniform:{bits}"),
            Levels::TiPlm => write!(f, "plm"),
        }
    }
}

impl FromStr for Levels {
    type Err = UnknownName;
    fn from_str(s: &str) -> Result<Self, UnknownName> {
        match s {
            "none" | "continuous" => Ok(Levels::Continuous),
            "plm" | "ti-plm" => Ok(Levels::TiPlm),
            _ => s
                .strip_prefix("uniform:")
                .and_then(|b| b.parse::<u32>().ok())
                .filter(|b| (1..=16).contains(b))
                .map(Levels::Uniform)
                .ok_or_else(|| UnknownName::new(s, "none, plm or uniform:BITS with BITS in 1..=16")),
        }
    }
}

/// What [`reference_holograms`] computes.
#[derive(Clone, Debug, PartialEq)]
pub struct HoloOptions {
    /// Colours to compute.
    pub colours: Vec<Colour>,
    /// Time-multiplexed frames per colour.
    pub frames: u32,
    /// Seed of the random phases.
    pub seed: u64,
    /// Tile-periodic random phases (`EngineOptions::phase_period`).
    pub phase_period: Option<Period>,
    /// SLM phase levels.
    pub levels: Levels,
}

/// Why the reference pipeline could not make a hologram set.
#[derive(Debug, thiserror::Error)]
pub enum HoloError {
    /// The MPI's size or layers are not the optics' (the mismatch is the source).
    #[error("the MPI does not fit the optics configuration")]
    Mpi(#[source] OpticsMismatch),
    /// No frames asked for.
    #[error("frames = 0: expected at least 1")]
    NoFrames,
    /// The SLM levels could not be made.
    #[error(transparent)]
    Levels(ReferenceError),
    /// The pipeline refused one pattern (colour and frame; the cause is the source).
    #[error("{colour} frame {frame}")]
    Frame {
        /// The colour.
        colour: &'static str,
        /// The frame.
        frame: u32,
        /// What the reference refused.
        #[source]
        error: ReferenceError,
    },
    /// The patterns do not make a set.
    #[error(transparent)]
    Patterns(#[from] PatternError),
}

/// Runs the exact float64 pipeline for every (colour, frame); `progress` advances once per pattern.
pub fn reference_holograms(
    mpi: &Mpi,
    optics: &Optics,
    options: &HoloOptions,
    progress: &ProgressBar,
) -> Result<HoloSet, HoloError> {
    reference_holograms_with_lae(mpi, optics, options, None, progress)
}

/// [`reference_holograms`] with an LAE (`None`: identity); its name goes into the set's description.
pub fn reference_holograms_with_lae(
    mpi: &Mpi,
    optics: &Optics,
    options: &HoloOptions,
    lae: Option<(&str, &Lae)>,
    progress: &ProgressBar,
) -> Result<HoloSet, HoloError> {
    crate::mpi::check_against_optics(mpi, optics).map_err(HoloError::Mpi)?;
    if options.frames < 1 {
        return Err(HoloError::NoFrames);
    }
    progress.set_length(options.colours.len() as u64 * options.frames as u64);
    let prop = AsmPropagator::new();
    let phases = CorePhases::of(RandomPhase::with_period(options.seed, options.phase_period));
    let mut all = Vec::with_capacity(options.colours.len());
    for &c in &options.colours {
        let levels = match options.levels {
            Levels::Continuous => None,
            Levels::Uniform(bits) => Some(PhaseLevels::uniform(bits).map_err(HoloError::Levels)?),
            Levels::TiPlm => Some(PhaseLevels::ti_plm_for(optics, c).map_err(HoloError::Levels)?),
        };
        let mut frames = Vec::with_capacity(options.frames as usize);
        for t in 0..options.frames {
            let v = composite(&prop, mpi, optics, c, t, &phases, lae.map(|l| l.1), &CompositeOptions::default())
                .map_err(|error| HoloError::Frame { colour: c.name(), frame: t, error })?;
            let phase = amplitude_discard(&v);
            frames.push(match &levels {
                Some(l) => l.quantise(&phase).phases,
                None => phase,
            });
            progress.inc(1);
        }
        all.push(frames);
    }
    let mut description = format!(
        "float64 reference pipeline (exact ASM per gap), core counter-based phases{}, seed {}, {} frames",
        crate::engine::period_note(options.phase_period),
        options.seed,
        options.frames
    );
    if let Some((name, _)) = lae {
        description += &format!(", LAE {name}");
    }
    let set = HoloSet::new(*optics, options.colours.clone(), all)?;
    Ok(set.with_description(&description).with_quantisation(&options.levels.to_string()))
}
