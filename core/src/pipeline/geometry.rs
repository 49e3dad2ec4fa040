//! The pipeline's geometry and the lengths of its caller-provided buffers (the working-set formula).

use super::PipelineError;
use crate::kernel::SUPPORTED_K;
use crate::optics::{MAX_LAYERS, MAX_SIDE, Optics};

/// What a [`Geometry`] is checked and built from ([`Geometry::new`]): named, so that a call site says which
/// number is the kernel side and which the band height.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct GeometryParams {
    /// Frame width W, 1..=[`MAX_SIDE`].
    pub width: u32,
    /// Frame height H, 1..=[`MAX_SIDE`].
    pub height: u32,
    /// Layer count N, 1..=[`MAX_LAYERS`].
    pub layers: u32,
    /// Kernel side K, one of [`SUPPORTED_K`].
    pub k: u32,
    /// Output rows per band B, >= 1 (a band taller than the frame is the whole frame).
    pub band: u32,
    /// Separable steps (a row and a column pass) rather than 2-D ones.
    pub separable: bool,
    /// The source gives scale and bias rows too (an LAE).
    pub lae: bool,
}

/// Frame size, layer count, kernel side, band height and step shape of one pipeline run: checked
/// [`GeometryParams`] (the band at most the frame's height).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Geometry(GeometryParams);

/// Element counts of the caller's buffers (see the module docs for the formula).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct WorkLens {
    /// Field samples of the padded band field: `(W + K - 1) (R + K - 1)`.
    pub field: usize,
    /// Field samples of the step output: `W R`.
    pub step: usize,
    /// Field samples of the separable step's scratch: `W (R + K - 1)` (0 for a 2-D kernel).
    pub scratch: usize,
    /// f32 values of one source row: `2 W` (amplitude, alpha), `4 W` with an LAE (scale, bias).
    pub reals: usize,
}

impl WorkLens {
    /// Field samples in all: `field + step + scratch`.
    pub const fn samples(&self) -> usize {
        self.field + self.step + self.scratch
    }

    /// Working-set bytes with field samples of `sample_bytes` bytes (4 for Q4.12, 8 for f32).
    pub const fn bytes(&self, sample_bytes: usize) -> usize {
        self.samples() * sample_bytes + self.reals * 4
    }
}

impl Geometry {
    /// Checks and builds a geometry (the ranges are [`GeometryParams`]'), and that its buffer lengths fit.
    pub fn new(p: GeometryParams) -> Result<Geometry, PipelineError> {
        let check = |what, value: u32, ok: bool| if ok { Ok(()) } else { Err(PipelineError::Geometry { what, value }) };
        check("width", p.width, (1..=MAX_SIDE).contains(&p.width))?;
        check("height", p.height, (1..=MAX_SIDE).contains(&p.height))?;
        check("layers", p.layers, (1..=MAX_LAYERS).contains(&p.layers))?;
        check("kernel size", p.k, SUPPORTED_K.contains(&p.k))?;
        check("band height", p.band, p.band >= 1)?;
        let g = Geometry(GeometryParams { band: p.band.min(p.height), ..p });
        g.lens()?;
        Ok(g)
    }

    /// The geometry of an optics configuration (its frame and layer count).
    pub fn for_optics(
        optics: &Optics,
        k: u32,
        band: u32,
        separable: bool,
        lae: bool,
    ) -> Result<Geometry, PipelineError> {
        let (width, height, layers) = (optics.width(), optics.height(), optics.layer_count());
        Geometry::new(GeometryParams { width, height, layers, k, band, separable, lae })
    }

    /// Frame width W.
    pub const fn width(&self) -> u32 {
        self.0.width
    }
    /// Frame height H.
    pub const fn height(&self) -> u32 {
        self.0.height
    }
    /// Layer count N.
    pub const fn layers(&self) -> u32 {
        self.0.layers
    }
    /// Kernel side K.
    pub const fn k(&self) -> u32 {
        self.0.k
    }
    /// Output rows per band B (at most H).
    pub const fn band(&self) -> u32 {
        self.0.band
    }
    /// Whether the steps are separable.
    pub const fn separable(&self) -> bool {
        self.0.separable
    }
    /// Whether the source gives LAE rows.
    pub const fn lae(&self) -> bool {
        self.0.lae
    }
    /// Bands per frame: `ceil(H / B)`.
    pub const fn bands(&self) -> u32 {
        self.0.height.div_ceil(self.0.band)
    }
    /// Rows of halo a band recomputes on each side at layer 0: `(N - 1) (K - 1) / 2`.
    pub const fn halo_rows(&self) -> u32 {
        (self.0.layers - 1) * ((self.0.k - 1) / 2)
    }
    /// Rows of the widest band field (layer 0): `R = min(B + (N - 1)(K - 1), H)`.
    pub fn band_field_rows(&self) -> usize {
        let r = self.0.band as u64 + 2 * self.halo_rows() as u64;
        r.min(self.0.height as u64) as usize
    }

    /// The element counts of the caller's buffers.
    pub fn lens(&self) -> Result<WorkLens, PipelineError> {
        let w = self.0.width as usize;
        let km1 = self.0.k as usize - 1;
        let rows = self.band_field_rows();
        let mul = |a: usize, b: usize| a.checked_mul(b).ok_or(PipelineError::TooLarge);
        let field = mul(w.checked_add(km1).ok_or(PipelineError::TooLarge)?, rows + km1)?;
        let step = mul(w, rows)?;
        let scratch = if self.0.separable { mul(w, rows + km1)? } else { 0 };
        let reals = mul(w, if self.0.lae { 4 } else { 2 })?;
        let lens = WorkLens { field, step, scratch, reals };
        lens.samples_checked()?;
        mul(field + step + scratch, 8)?;
        Ok(lens)
    }
}

impl WorkLens {
    fn samples_checked(&self) -> Result<usize, PipelineError> {
        self.field.checked_add(self.step).and_then(|v| v.checked_add(self.scratch)).ok_or(PipelineError::TooLarge)
    }
}
