//! Where the MPI rows come from.

use crate::optics::Colour;

/// One source row handed to [`MpiSource::read_row`]: every slice is W long.
#[derive(Debug)]
pub struct SourceRow<'a> {
    /// Amplitude `A = sqrt(linear intensity)` of the colour.
    pub amplitude: &'a mut [f32],
    /// Coverage alpha in [0, 1].
    pub alpha: &'a mut [f32],
    /// The LAE's scale and bias rows, when the geometry has an LAE.
    pub lae: Option<(&'a mut [f32], &'a mut [f32])>,
}

/// A multiplane image, row by row: the pipeline pulls only the rows it needs.
pub trait MpiSource {
    /// The rows `[lo, hi)` outside which layer `layer`'s alpha is zero for this colour and frame (`None`:
    /// transparent everywhere). Conservative answers (a wider range) are correct, only slower; a narrower
    /// one drops content.
    fn occupied_rows(&self, colour: Colour, frame: u32, layer: u32) -> Option<(u32, u32)>;

    /// Fills row `y` of layer `layer` (colour, frame). `Err(())` aborts the run with
    /// [`super::PipelineError::Source`].
    #[allow(clippy::result_unit_err)]
    fn read_row(&self, colour: Colour, frame: u32, layer: u32, y: u32, row: SourceRow<'_>) -> Result<(), ()>;
}
