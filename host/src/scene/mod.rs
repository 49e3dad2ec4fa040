//! Deterministic test scenes, generated as MPIs from a seed.
//!
//! Every generator is a pure function of [`SceneParams`] and the [`Optics`] (whose layers give the
//! diopters), using its own PRNG ([`crate::rng::SplitMix64`]), so a seed names the same scene forever.
//! Sizes are relative to the MPI size, so a scene at reduced resolution looks the same.
//!
//! - [`pillars`]: 3 x 3 pillars at nine depths before a textured wall: occlusion and parallax.
//! - [`planes`]: a few textured, partially covering planes, one per chosen layer.
//! - [`random`]: random textured shapes on random layers: the training distribution.
//! - [`chart`]: bar groups and Siemens stars at far, mid and near layers: resolution and defocus.

pub mod chart;
pub mod paint;
pub mod pillars;
pub mod planes;
pub mod random;
pub mod sparse;

use std::fmt;
use std::str::FromStr;

use rph_core::optics::Optics;

use crate::mpi::{Mpi, MpiError, MpiLayer};
use crate::unknown::UnknownName;
use paint::Canvas;

/// What a generator is asked for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SceneParams {
    /// The seed: same seed, same scene.
    pub seed: u64,
    /// MPI width, pixels.
    pub width: usize,
    /// MPI height, pixels.
    pub height: usize,
}

impl SceneParams {
    /// `seed` at the optics' SLM resolution (the default size).
    pub fn for_optics(seed: u64, optics: &Optics) -> Self {
        SceneParams { seed, width: optics.width() as usize, height: optics.height() as usize }
    }
}

/// The scene generators by name.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum SceneKind {
    /// [`pillars::pillars`].
    Pillars,
    /// [`planes::planes`].
    Planes,
    /// [`random::random`].
    Random,
    /// [`chart::chart`].
    Chart,
}

impl SceneKind {
    /// Every kind, in the order help texts list them.
    pub const ALL: [SceneKind; 4] = [SceneKind::Pillars, SceneKind::Planes, SceneKind::Random, SceneKind::Chart];

    /// The name used on the command line.
    pub fn name(self) -> &'static str {
        match self {
            SceneKind::Pillars => "pillars",
            SceneKind::Planes => "planes",
            SceneKind::Random => "random",
            SceneKind::Chart => "chart",
        }
    }

    /// All names, for "expected one of" messages.
    pub fn names() -> [&'static str; 4] {
        SceneKind::ALL.map(SceneKind::name)
    }

    /// One line saying what the scene is for.
    pub fn description(self) -> &'static str {
        match self {
            SceneKind::Pillars => "3 x 3 coloured pillars at nine depths before a textured wall (occlusion, parallax)",
            SceneKind::Planes => "textured planes (stripes, checker, noise, rings) each on its own layer",
            SceneKind::Random => "random textured discs, rectangles and polygons on random layers (training data)",
            SceneKind::Chart => "bar groups and Siemens stars at far, mid and near layers (resolution, defocus)",
        }
    }

    /// Generates the scene.
    pub fn generate(self, params: &SceneParams, optics: &Optics) -> Result<Mpi, MpiError> {
        match self {
            SceneKind::Pillars => pillars::pillars(params, optics),
            SceneKind::Planes => planes::planes(params, optics),
            SceneKind::Random => random::random(params, optics),
            SceneKind::Chart => chart::chart(params, optics),
        }
    }
}

impl fmt::Display for SceneKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for SceneKind {
    type Err = UnknownName;
    fn from_str(s: &str) -> Result<Self, UnknownName> {
        let expected = "one of pillars, planes, random, chart";
        SceneKind::ALL.into_iter().find(|k| k.name() == s).ok_or_else(|| UnknownName::new(s, expected))
    }
}

/// The layer diopters of the optics, layer 0 first.
fn diopters(optics: &Optics) -> Vec<f64> {
    optics.layers().map(|l| l.diopter).collect()
}

/// One canvas slot per optics layer; untouched slots become transparent layers.
struct Layers {
    width: usize,
    height: usize,
    slots: Vec<Option<Canvas>>,
}

impl Layers {
    fn new(p: &SceneParams, optics: &Optics) -> Self {
        Layers { width: p.width, height: p.height, slots: (0..optics.layer_count()).map(|_| None).collect() }
    }

    fn count(&self) -> usize {
        self.slots.len()
    }

    /// The canvas of layer `i` (clamped to the last layer).
    fn at(&mut self, i: usize) -> &mut Canvas {
        let i = i.min(self.slots.len().saturating_sub(1));
        let (w, h) = (self.width, self.height);
        self.slots[i].get_or_insert_with(|| Canvas::new(w, h))
    }

    fn into_mpi(self, optics: &Optics) -> Result<Mpi, MpiError> {
        let (w, h) = (self.width, self.height);
        let layers = self.slots.into_iter().map(|c| c.map_or_else(|| MpiLayer::transparent(w, h), Canvas::into_layer));
        Mpi::new(diopters(optics), layers.collect())
    }
}

/// `count` layer indices spread evenly over `first..n` (repeating when there are fewer layers).
fn spread(first: usize, n: usize, count: usize) -> Vec<usize> {
    let first = first.min(n.saturating_sub(1));
    let span = n.saturating_sub(1) - first;
    (0..count)
        .map(|k| if count > 1 { first + (k * span + (count - 1) / 2) / (count - 1) } else { first + span / 2 })
        .collect()
}

#[cfg(test)]
mod tests;
