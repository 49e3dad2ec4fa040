//! One hologram frame, end to end: the one entry point of the engine.
//!
//! [`Plan::frame`] runs, for one colour and one time-multiplexed frame,
//!
//! ```text
//! MPI rows (MpiSource) -> layer stepping and compositing, band by band (crate::pipeline)  -> front field
//!                      -> long hop back to the SLM plane (LongHop; FullFrameHop: the core's FFT plan) -> SLM field
//!                      -> amplitude discard and the SLM's levels (crate::quantise)        -> Output (levels or phases)
//! ```
//!
//! Every buffer is the caller's ([`FrameWork`]), and [`Plan::lens`] says how long each must be before the
//! first frame, so a firmware can put them in statics. A [`Plan`] is what a colour's frames share (the
//! geometry, the prepared gap taps, the random phase generator, the quantiser); it is built once and
//! [`Plan::frame`] is called once per frame.
//!
//! The stages can run on several threads: [`Runner`] is how the frame's bands and the quantiser's rows are
//! handed out. [`InOrder`] runs them one after the other on the caller's thread; the host passes its
//! thread pool to [`Plan::frame`] instead. The output is the same bits either way: bands are
//! independent (each recomputes its halo) and the quantiser works per sample.
//!
//! **Skipping.** With [`Layers::skip`](crate::pipeline::Layers::skip) a front field that is zero everywhere is not propagated: the SLM field
//! is set to zero (its phase is then 0 everywhere, as the quantiser gives a zero sample).

use core::ops::Range;

use num_complex::Complex32;

use crate::crsd::CrsdArith;
use crate::error::LengthError;
use crate::longhop::{Fft, Fft2, FftSize, FullFrame, HopWork, LongHopError};
use crate::pipeline::{Frame, Geometry, Layers, MpiSource, PipelineError, PipelineStats, WorkLens, run_band};
use crate::quantise::{PhaseLevels, QuantiseError, phases_fast, quantise_field, quantise_field_fast};

/// Samples per quantiser task handed to [`Runner::rows`] (a few rows of a 1280-wide frame).
pub const QUANTISE_CHUNK: usize = 8192;

/// Samples per block of level indices the quantiser keeps on the stack (512 bytes).
const LEVEL_BLOCK: usize = 256;

/// The long hop from the front field (just after the last layer) back to the SLM plane.
///
/// [`FullFrameHop`] is the core's (a [`FullFrame`] plan on any [`Fft`], microfft's [`FftSize`] by
/// default); a host with more memory and threads can plug its own in (rph-host's fused rustfft hop).
pub trait LongHop {
    /// Samples of the FFT grid and of the column scratch this hop takes from [`FrameWork::hop`] (`(0, 0)`
    /// for a hop that keeps its own buffers).
    fn work_lens(&self) -> (usize, usize);

    /// Propagates `front` (W x H, row-major) into `slm` (W x H); `work.grid` and `work.column` hold at least
    /// [`LongHop::work_lens`] samples.
    fn run(&mut self, front: &[Complex32], slm: &mut [Complex32], work: HopWork<'_>) -> Result<(), LongHopError>;
}

/// The core's long hop: a [`FullFrame`] plan with a 2-D FFT (microfft's [`FftSize`] unless the caller plugs
/// another [`Fft`] in). The transfer function's table, if any, comes with the frame's [`HopWork`].
#[derive(Clone, Copy, Debug)]
pub struct FullFrameHop<'a, F: Fft = FftSize> {
    plan: &'a FullFrame,
    fft: Fft2<F>,
}

impl<'a> FullFrameHop<'a, FftSize> {
    /// The plan on microfft (its grid must have power-of-two sides, as [`FullFrame::new`] plans it).
    pub fn microfft(plan: &'a FullFrame) -> Result<Self, LongHopError> {
        Ok(FullFrameHop { plan, fft: plan.microfft()? })
    }
}

impl<'a, F: Fft> FullFrameHop<'a, F> {
    /// The plan with the caller's 2-D FFT (`fft.x` the grid width long, `fft.y` its height).
    pub fn with_fft(plan: &'a FullFrame, fft: Fft2<F>) -> Self {
        FullFrameHop { plan, fft }
    }
}

impl<F: Fft> LongHop for FullFrameHop<'_, F> {
    fn work_lens(&self) -> (usize, usize) {
        (self.plan.work_len(), self.plan.column_len())
    }

    fn run(&mut self, front: &[Complex32], slm: &mut [Complex32], work: HopWork<'_>) -> Result<(), LongHopError> {
        let (g, c) = self.work_lens();
        let HopWork { grid, column, table } = work;
        if grid.len() < g {
            return Err(LongHopError::BufferLength(LengthError::at_least("long-hop grid", g, grid.len())));
        }
        if column.len() < c {
            return Err(LongHopError::BufferLength(LengthError::at_least("long-hop column", c, column.len())));
        }
        self.plan.run(&self.fft, front, slm, HopWork { grid: &mut grid[..g], column: &mut column[..c], table })
    }
}

/// A stage of [`Plan::frame`], reported to [`Runner::mark`] when it ends ([`Stage::Start`]: when the frame
/// begins, after the buffer checks).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Stage {
    /// The frame begins.
    Start,
    /// Layer stepping and compositing into the front field.
    Pipeline,
    /// The long hop.
    LongHop,
    /// Amplitude discard and quantisation.
    Quantise,
}

/// How [`Plan::frame`] hands out its independent pieces of work: the bands of the front field and
/// the rows of the quantiser. Every piece writes only its own chunk, so any order (or several threads)
/// gives the same bits. The provided [`Runner::bands`] and [`Runner::rows`] run every piece in order on
/// the calling thread (what [`InOrder`] is); a parallel runner overrides both.
pub trait Runner {
    /// Runs `job(i, chunk_i, slot)` for every chunk of `data` (`chunk` elements each, the last one shorter)
    /// and sums the statistics; the first error wins. `slots` are the band working sets: in order, `slots[0]`
    /// serves every chunk; a parallel runner gives chunk `i` the slot `i` (so it needs one per band).
    fn bands<T, W, F>(
        &mut self,
        data: &mut [T],
        chunk: usize,
        slots: &mut [W],
        job: F,
    ) -> Result<PipelineStats, PipelineError>
    where
        T: Send,
        W: Send,
        F: Fn(usize, &mut [T], &mut W) -> Result<PipelineStats, PipelineError> + Sync,
    {
        let Some(slot) = slots.first_mut() else {
            return Err(PipelineError::Buffer(LengthError::at_least("band working sets", 1, 0)));
        };
        let mut stats = PipelineStats::default();
        for (i, c) in data.chunks_mut(chunk.max(1)).enumerate() {
            stats += job(i, c, slot)?;
        }
        Ok(stats)
    }

    /// Runs `job(offset, chunk)` for every chunk of `data` (`chunk` elements each, the last one shorter;
    /// `offset` is the chunk's first index); the first error wins.
    fn rows<T, F>(&mut self, data: &mut [T], chunk: usize, job: F) -> Result<(), QuantiseError>
    where
        T: Send,
        F: Fn(usize, &mut [T]) -> Result<(), QuantiseError> + Sync,
    {
        let chunk = chunk.max(1);
        for (i, c) in data.chunks_mut(chunk).enumerate() {
            job(i * chunk, c)?;
        }
        Ok(())
    }

    /// Called when the frame begins and when each of its stages ends (for timing; the default does nothing).
    fn mark(&mut self, stage: Stage) {
        let _ = stage;
    }
}

/// The [`Runner`] of a single thread: every piece in order, one band working set for all bands (the
/// trait's provided methods).
#[derive(Clone, Copy, Debug, Default)]
pub struct InOrder;

impl Runner for InOrder {}

/// [`InOrder`] that also reports every [`Runner::mark`] to `F` (a firmware's stage timer, for one).
#[derive(Clone, Copy, Debug, Default)]
pub struct InOrderMarked<F: FnMut(Stage)>(pub F);

impl<F: FnMut(Stage)> Runner for InOrderMarked<F> {
    fn mark(&mut self, stage: Stage) {
        (self.0)(stage)
    }
}

/// One band's working set: the field samples and the source-row reals of [`WorkLens`].
#[derive(Debug)]
pub struct BandWork<'a, S> {
    /// Field samples, at least [`WorkLens::samples`].
    pub samples: &'a mut [S],
    /// Source-row reals, at least [`WorkLens::reals`].
    pub reals: &'a mut [f32],
}

/// Every buffer of a frame, the caller's ([`Plan::lens`] gives the lengths).
#[derive(Debug)]
pub struct FrameWork<'a, S> {
    /// Band working sets: one for [`InOrder`], one per band for a parallel [`Runner`].
    pub bands: &'a mut [BandWork<'a, S>],
    /// The front field, W x H.
    pub front: &'a mut [Complex32],
    /// The SLM field, W x H.
    pub slm: &'a mut [Complex32],
    /// The long hop's FFT grid and column scratch (at least [`LongHop::work_lens`]; may be empty for a hop
    /// with its own buffers) and, optionally, its transfer function's table.
    pub hop: HopWork<'a>,
}

/// Element counts of a frame's buffers ([`Plan::lens`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FrameLens {
    /// One band working set (field samples and source-row reals).
    pub band: WorkLens,
    /// Bands per frame (the band working sets a parallel [`Runner`] needs).
    pub bands: u32,
    /// Samples of the front field and of the SLM field: W x H each; also the output's length.
    pub frame: usize,
    /// Samples of the long hop's FFT grid.
    pub grid: usize,
    /// Samples of the long hop's column scratch.
    pub column: usize,
}

impl FrameLens {
    /// The working-set bytes with one band working set and field samples of `sample_bytes` bytes (4 for
    /// Q4.12, 8 for f32): the band, the front and SLM fields, the long hop's grid and column.
    pub const fn bytes(&self, sample_bytes: usize) -> usize {
        self.band.bytes(sample_bytes) + (2 * self.frame + self.grid + self.column) * 8
    }
}

/// Where the frame goes: level indices (what the SLM is sent) or phases.
#[derive(Debug)]
pub enum Output<'a> {
    /// The index of the nearest level of every SLM pixel (needs [`Quantiser::levels`]).
    Levels(&'a mut [u16]),
    /// The phase of every SLM pixel in [0, 2 pi): with levels, the nearest level's phase; without, the
    /// continuous phase ([`crate::quantise::phase_fast`]).
    Phases(&'a mut [f32]),
}

impl Output<'_> {
    fn len(&self) -> usize {
        match self {
            Output::Levels(o) => o.len(),
            Output::Phases(o) => o.len(),
        }
    }
}

/// Amplitude discard and the SLM's levels.
#[derive(Clone, Copy, Debug)]
pub struct Quantiser<'a> {
    /// The SLM's levels; `None`: continuous phases (only [`Output::Phases`]).
    pub levels: Option<&'a PhaseLevels>,
    /// The phase by the polynomial ([`crate::quantise::phase_fast`], within 1e-6 rad of `atan2`) and the
    /// bucketed level search; `false`: `atan2` per pixel. Continuous phases always take the polynomial.
    pub fast: bool,
    /// The phase of every level, `level_phases[i] = levels.level(i)` (a table the caller built once);
    /// empty: looked up per pixel with [`PhaseLevels::level`] (the same values, slower for uniform levels).
    pub level_phases: &'a [f32],
}

impl Quantiser<'_> {
    fn quantise(&self, field: &[Complex32], out: &mut [u16]) -> Result<(), QuantiseError> {
        match self.levels {
            Some(l) if self.fast => quantise_field_fast(l, field, out),
            Some(l) => quantise_field(l, field, out),
            None => Err(QuantiseError::NoLevels),
        }
    }

    fn level_phase(&self, levels: &PhaseLevels, i: u16) -> f32 {
        match self.level_phases.get(i as usize) {
            Some(&p) => p,
            None => levels.level(i).unwrap_or(0.0),
        }
    }

    /// Level phases of `field` into `out`, a block of level indices at a time.
    fn phases(&self, field: &[Complex32], out: &mut [f32]) -> Result<(), QuantiseError> {
        let Some(levels) = self.levels else {
            return phases_fast(field, out);
        };
        if out.len() != field.len() {
            return Err(QuantiseError::BufferLength(LengthError::exact("phases", field.len(), out.len())));
        }
        let mut index = [0u16; LEVEL_BLOCK];
        for (o, f) in out.chunks_mut(LEVEL_BLOCK).zip(field.chunks(LEVEL_BLOCK)) {
            let index = &mut index[..f.len()];
            self.quantise(f, index)?;
            for (o, &i) in o.iter_mut().zip(index.iter()) {
                *o = self.level_phase(levels, i);
            }
        }
        Ok(())
    }
}

/// Why a frame was refused: a stage's error.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum FrameError {
    /// Layer stepping and compositing (geometry, band buffers, the source, a step).
    Pipeline(PipelineError),
    /// The long hop (its plan or buffers).
    LongHop(LongHopError),
    /// The quantiser (no levels for level output, buffer lengths).
    Quantise(QuantiseError),
    /// A frame buffer (front, SLM field, output) has the wrong length.
    Buffer(LengthError),
}

impl core::fmt::Display for FrameError {
    /// `stage: cause`, the stage named after what refused the frame.
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        let (stage, cause): (&str, &dyn core::fmt::Display) = match self {
            FrameError::Pipeline(e) => ("pipeline", e),
            FrameError::LongHop(e) => ("long hop", e),
            FrameError::Quantise(e) => ("quantiser", e),
            FrameError::Buffer(e) => ("frame buffer", e),
        };
        write!(f, "{stage}: {cause}")
    }
}

impl core::error::Error for FrameError {}

impl From<PipelineError> for FrameError {
    fn from(e: PipelineError) -> Self {
        FrameError::Pipeline(e)
    }
}
impl From<LongHopError> for FrameError {
    fn from(e: LongHopError) -> Self {
        FrameError::LongHop(e)
    }
}
impl From<QuantiseError> for FrameError {
    fn from(e: QuantiseError) -> Self {
        FrameError::Quantise(e)
    }
}

/// What the frames of one colour share: set up once, then [`Plan::frame`] per frame.
#[derive(Debug)]
pub struct Plan<'a, C: CrsdArith> {
    /// Frame size, layers, kernel side, band height, step shape, LAE.
    pub geometry: Geometry,
    /// The colour, its random phases, gap taps and merged steps, and the skipping switch (with `skip`
    /// the long hop of a zero front field is skipped too; the output is bit-identical either way).
    pub layers: Layers<'a, C>,
    /// Amplitude discard and levels.
    pub quantiser: Quantiser<'a>,
}

impl<C: CrsdArith> Plan<'_, C> {
    /// The lengths of every buffer a frame needs with this long hop.
    pub fn lens(&self, hop: &impl LongHop) -> Result<FrameLens, PipelineError> {
        let (grid, column) = hop.work_lens();
        let frame = (self.geometry.width() as usize)
            .checked_mul(self.geometry.height() as usize)
            .ok_or(PipelineError::TooLarge)?;
        Ok(FrameLens { band: self.geometry.lens()?, bands: self.geometry.bands(), frame, grid, column })
    }

    /// Frame `frame` into `out`, with the bands and quantiser rows handed out by `runner` ([`InOrder`]: every
    /// stage in order on this thread, where `work.bands` needs one working set). Returns the pipeline's
    /// counters.
    pub fn frame<M: MpiSource + Sync + ?Sized>(
        &self,
        runner: &mut impl Runner,
        frame: u32,
        source: &M,
        hop: &mut impl LongHop,
        work: FrameWork<'_, C::Sample>,
        out: Output<'_>,
    ) -> Result<PipelineStats, FrameError>
    where
        C::Sample: Send,
        C::Taps: Sync,
    {
        let FrameWork { bands, front, slm, hop: hop_work } = work;
        let n = self.lens(hop)?.frame;
        for (what, got) in [("SLM field", slm.len()), ("output", out.len())] {
            if got != n {
                return Err(FrameError::Buffer(LengthError::exact(what, n, got)));
            }
        }
        runner.mark(Stage::Start);
        let stats = self.front_with(runner, frame, source, bands, front)?;
        runner.mark(Stage::Pipeline);
        let zero = Complex32::new(0.0, 0.0);
        if !self.layers.skip || front.iter().any(|v| *v != zero) {
            hop.run(front, slm, hop_work)?;
        } else {
            slm.fill(zero);
        }
        runner.mark(Stage::LongHop);
        let slm = &*slm;
        match out {
            Output::Levels(o) => {
                runner.rows(o, QUANTISE_CHUNK, |at, o| self.quantiser.quantise(&slm[chunk(at, o.len())], o))
            }
            Output::Phases(o) => {
                runner.rows(o, QUANTISE_CHUNK, |at, o| self.quantiser.phases(&slm[chunk(at, o.len())], o))
            }
        }?;
        runner.mark(Stage::Quantise);
        Ok(stats)
    }

    /// The front field of frame `frame` (just after the last layer; W x H) alone, every band through
    /// `runner` (the first stage of [`Plan::frame`]).
    pub fn front_with<M: MpiSource + Sync + ?Sized>(
        &self,
        runner: &mut impl Runner,
        frame: u32,
        source: &M,
        bands: &mut [BandWork<'_, C::Sample>],
        front: &mut [Complex32],
    ) -> Result<PipelineStats, PipelineError>
    where
        C::Sample: Send,
        C::Taps: Sync,
    {
        let g = &self.geometry;
        let w = g.width() as usize;
        let n = w * g.height() as usize;
        if front.len() != n {
            return Err(PipelineError::Buffer(LengthError::exact("front field", n, front.len())));
        }
        let f = Frame { layers: self.layers, frame };
        // run_band clears what it uses of its samples and overwrites every front row.
        runner.bands(front, w * g.band() as usize, bands, |b, rows, work| {
            run_band(g, &f, source, b as u32, work.samples, work.reals, rows)
        })
    }
}

fn chunk(at: usize, len: usize) -> Range<usize> {
    at..at + len
}
