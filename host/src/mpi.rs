//! The in-memory multiplane image (MPI): what scenes produce, files hold and the optics consume.

use rph_core::optics::Optics;

use crate::grid::Grid;

/// One MPI layer: straight (not premultiplied) linear-light colour and alpha coverage, all in [0, 1].
///
/// Colour is *linear intensity* (files are sRGB-encoded; the loader decodes). The optics use the
/// amplitude `sqrt(colour)`; the layer's transmittance is `1 - alpha`.
#[derive(Clone, Debug, PartialEq)]
pub struct MpiLayer {
    /// Linear intensity per colour channel (red, green, blue).
    pub colour: [Grid<f32>; 3],
    /// Coverage: 0 = transparent, 1 = opaque.
    pub alpha: Grid<f32>,
}

impl MpiLayer {
    /// A fully transparent black layer.
    pub fn transparent(width: usize, height: usize) -> Self {
        let z = Grid::new(width, height, 0.0f32);
        MpiLayer { colour: [z.clone(), z.clone(), z.clone()], alpha: z }
    }

    /// True when the layer covers nothing (alpha is zero everywhere): it only propagates light.
    pub fn is_empty(&self) -> bool {
        self.alpha.data().iter().all(|&a| a == 0.0)
    }
}

/// Why an [`Mpi`] could not be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MpiError {
    /// No layers at all.
    #[error("an MPI needs at least one layer")]
    NoLayers,
    /// Diopter list and layer list differ in length.
    #[error("{diopters} diopters for {layers} layers")]
    CountMismatch {
        /// Diopters given.
        diopters: usize,
        /// Layers given.
        layers: usize,
    },
    /// A diopter is not finite or not strictly above the previous one.
    #[error("layer {index}: diopter {value} must be finite and greater than the previous layer's")]
    DiopterOrder {
        /// Layer index.
        index: usize,
        /// Its diopter.
        value: f64,
    },
    /// A plane's shape differs from the MPI's.
    #[error("layer {index}: {plane} is {got:?}, expected {expected:?} (width, height)")]
    Shape {
        /// Layer index.
        index: usize,
        /// Which plane ("red", "green", "blue", "alpha").
        plane: &'static str,
        /// Its shape.
        got: (usize, usize),
        /// The MPI's shape.
        expected: (usize, usize),
    },
    /// A sample is NaN or outside [0, 1].
    #[error("layer {index}: {plane} has a sample {value} outside [0, 1]")]
    Range {
        /// Layer index.
        index: usize,
        /// Which plane.
        plane: &'static str,
        /// The offending value.
        value: f32,
    },
}

/// A validated multiplane image: layers ordered by increasing diopter (layer 0 = far, nearest the SLM),
/// all planes the same shape, all samples in [0, 1]. Only [`Mpi::new`] builds one.
#[derive(Clone, Debug, PartialEq)]
pub struct Mpi {
    width: usize,
    height: usize,
    diopters: Vec<f64>,
    layers: Vec<MpiLayer>,
}

impl Mpi {
    /// Validates and wraps layers; the shape is taken from layer 0's alpha.
    pub fn new(diopters: Vec<f64>, layers: Vec<MpiLayer>) -> Result<Self, MpiError> {
        let first = layers.first().ok_or(MpiError::NoLayers)?;
        if diopters.len() != layers.len() {
            return Err(MpiError::CountMismatch { diopters: diopters.len(), layers: layers.len() });
        }
        let expected = first.alpha.shape();
        for (index, (&d, layer)) in diopters.iter().zip(&layers).enumerate() {
            if !d.is_finite() || (index > 0 && d <= diopters[index - 1]) {
                return Err(MpiError::DiopterOrder { index, value: d });
            }
            let planes = [("red", &layer.colour[0]), ("green", &layer.colour[1]), ("blue", &layer.colour[2])];
            for (plane, g) in planes.into_iter().chain([("alpha", &layer.alpha)]) {
                if g.shape() != expected {
                    return Err(MpiError::Shape { index, plane, got: g.shape(), expected });
                }
                if let Some(&value) = g.data().iter().find(|v| !(0.0..=1.0).contains(*v)) {
                    return Err(MpiError::Range { index, plane, value });
                }
            }
        }
        Ok(Mpi { width: expected.0, height: expected.1, diopters, layers })
    }

    /// Samples per row.
    pub fn width(&self) -> usize {
        self.width
    }
    /// Rows.
    pub fn height(&self) -> usize {
        self.height
    }
    /// Number of layers.
    pub fn layer_count(&self) -> usize {
        self.layers.len()
    }
    /// Diopter of each layer, increasing.
    pub fn diopters(&self) -> &[f64] {
        &self.diopters
    }
    /// The layers, layer 0 first.
    pub fn layers(&self) -> &[MpiLayer] {
        &self.layers
    }
    /// Layer `i`.
    pub fn layer(&self, i: usize) -> &MpiLayer {
        &self.layers[i]
    }
}

/// How an MPI disagrees with the optics it is to be shown on.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum OpticsMismatch {
    /// Different layer counts.
    #[error("the MPI has {mpi} layers, the optics {optics}")]
    LayerCount {
        /// Layers in the MPI.
        mpi: usize,
        /// Layers in the optics.
        optics: usize,
    },
    /// A layer's diopter differs by more than [`DIOPTER_TOLERANCE`].
    #[error("layer {index} is at {mpi} D in the MPI but {optics} D in the optics")]
    Diopter {
        /// Layer index.
        index: usize,
        /// The MPI's diopter.
        mpi: f64,
        /// The optics' diopter.
        optics: f64,
    },
    /// Different resolutions.
    #[error("the MPI is {}x{}, the SLM {}x{} (width x height)", mpi.0, mpi.1, optics.0, optics.1)]
    Resolution {
        /// The MPI's (width, height).
        mpi: (usize, usize),
        /// The SLM's (width, height).
        optics: (usize, usize),
    },
}

/// Largest diopter difference accepted as "the same layer".
pub const DIOPTER_TOLERANCE: f64 = 1e-9;

/// Checks that `mpi` has the optics' layers (count and diopters within [`DIOPTER_TOLERANCE`]) and resolution.
pub fn check_against_optics(mpi: &Mpi, optics: &Optics) -> Result<(), OpticsMismatch> {
    check_layout_against_optics((mpi.width(), mpi.height()), mpi.diopters(), optics)
}

/// [`check_against_optics`] on the layout alone (size and diopters), as an MPI manifest states it: lets
/// a reader refuse an MPI before decoding any layer.
pub fn check_layout_against_optics(
    size: (usize, usize),
    diopters: &[f64],
    optics: &Optics,
) -> Result<(), OpticsMismatch> {
    let n = optics.layer_count() as usize;
    if diopters.len() != n {
        return Err(OpticsMismatch::LayerCount { mpi: diopters.len(), optics: n });
    }
    for (layer, &d) in optics.layers().zip(diopters) {
        if (layer.diopter - d).abs() > DIOPTER_TOLERANCE || d.is_nan() {
            return Err(OpticsMismatch::Diopter { index: layer.index as usize, mpi: d, optics: layer.diopter });
        }
    }
    let slm = (optics.width() as usize, optics.height() as usize);
    if size != slm {
        return Err(OpticsMismatch::Resolution { mpi: size, optics: slm });
    }
    Ok(())
}
