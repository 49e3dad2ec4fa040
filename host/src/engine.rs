//! The core engine on the host: an [`Mpi`] through `rph_core::pipeline` (C-RSD compositing), the core's
//! full-frame long-hop plan and quantiser. Parallel on rayon's pool, the core single-threaded per call: colours
//! in parallel, each colour's frame cut into one band per thread (bit-identical to one band), the long hop in three fused passes spread over the pool
//! ([`hop::FusedHop`], rustfft on a 5-smooth grid), the quantiser over rows. On x86-64 the core's Q4.12
//! passes are switched to AVX-512 VNNI or AVX2 where the CPU has them (same bits).

use std::sync::Arc;
use std::time::Instant;

use indicatif::ProgressBar;
use num_complex::Complex32;
use rayon::prelude::*;
use rph_core::crsd::{CrsdArith, F32, Isa, Q12, Simd};
use rph_core::hologram::FrameError;
use rph_core::hologram::{BandWork, FrameWork, LongHop, Output, Plan, Quantiser, Runner, Stage};
use rph_core::kernel::{Design, Kernel, KernelError, KernelSpec};
use rph_core::lae::{LaeError, LaeFile};
use rph_core::longhop::{Fft2, FullFrame, HopWork, LongHopError};
use rph_core::optics::{Colour, Optics};
use rph_core::phase::{Period, PhasorTable, RandomPhase};
use rph_core::pipeline::{
    Geometry, Layers, MergedStep, MpiSource, PipelineError, PipelineStats, SourceRow, working_set_bytes,
};
use rph_core::quantise::{PhaseLevels, QuantiseError};
use serde::Serialize;

use crate::grid::{Grid, ShapeError};
use crate::holo::Levels;
use crate::io::holo_dir::{HoloSet, PatternError};
use crate::io::lae_file::{LaeData, LaeFileError};
use crate::mpi::{Mpi, OpticsMismatch};

pub mod fft;
pub mod hop;

/// The FFT of the long hop.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum LongHopFft {
    /// rustfft (f32, mixed radix, AVX where present) on the smallest 5-smooth grid, rows and columns
    /// spread over the thread pool, the passes fused ([`hop::FusedHop`]: three passes over memory).
    #[default]
    Rustfft,
    /// The same FFTs through the core's unfused [`FullFrame::run`] (zeroed grid, transposed column
    /// passes, a full transfer table): the path before the fusion, kept for comparison.
    RustfftUnfused,
    /// The core's microfft on the power-of-two grid (the firmware's FFT), single-threaded per colour.
    Microfft,
}

/// Why the core engine could not run; contexts are the message and their cause the source, as the CLI
/// prints them.
#[derive(Debug, thiserror::Error)]
pub enum EngineError {
    /// The MPI's size or layers are not the optics' (the mismatch is the source).
    #[error("the MPI does not fit the optics configuration")]
    Mpi(#[source] OpticsMismatch),
    /// No frames asked for.
    #[error("frames = 0: expected at least 1")]
    NoFrames,
    /// No colours asked for.
    #[error("no colours to compute")]
    NoColours,
    /// The LAE does not fit the run.
    #[error(transparent)]
    Lae(#[from] LaeFileError),
    /// The LAE's bytes are not a valid file.
    #[error("the LAE file {name} is not valid: {error}")]
    LaeInvalid {
        /// The file.
        name: String,
        /// What the core's parser found.
        error: LaeError,
    },
    /// A gap kernel could not be designed (the cause is the source).
    #[error("kernel for the gap before layer {layer}")]
    Kernel {
        /// The layer after the gap.
        layer: u32,
        /// Why.
        #[source]
        error: KernelError,
    },
    /// A merged step ends where there is no gap kernel.
    #[error("merged step {from} -> {to}: no gap kernel before layer {to}")]
    NoGapKernel {
        /// The first layer.
        from: u32,
        /// The last.
        to: u32,
    },
    /// A merged kernel could not be designed.
    #[error("merged kernel for layers {from} -> {to}: {error}")]
    Merged {
        /// The first layer.
        from: u32,
        /// The last.
        to: u32,
        /// Why.
        error: KernelError,
    },
    /// The core pipeline refused.
    #[error("{0}")]
    Pipeline(PipelineError),
    /// The core frame refused.
    #[error("{0}")]
    Frame(FrameError),
    /// The long hop could not be planned.
    #[error("long hop: {0}")]
    LongHop(LongHopError),
    /// No 5-smooth FFT size fits.
    #[error("long hop: no FFT size >= {0}")]
    NoFftSize(usize),
    /// The SLM levels could not be made.
    #[error("{0}")]
    Levels(QuantiseError),
    /// A phase plane of the wrong length (a bug).
    #[error("{0:?}")]
    Shape(ShapeError),
    /// A colour's run failed (the cause is the source).
    #[error("colour {colour}")]
    Colour {
        /// The colour.
        colour: &'static str,
        /// Why.
        #[source]
        error: Box<EngineError>,
    },
    /// The patterns do not make a set.
    #[error(transparent)]
    Patterns(#[from] PatternError),
}

/// The C-RSD field arithmetic.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum Arithmetic {
    /// Q4.12 field, Q1.15 taps ([`Q12`]).
    #[default]
    #[value(alias = "q12")]
    Fixed,
    /// f32 ([`F32`]).
    F32,
}

/// What [`core_holograms`] computes and how.
#[derive(Clone, Debug, PartialEq)]
pub struct EngineOptions {
    /// Colours to compute.
    pub colours: Vec<Colour>,
    /// Time-multiplexed frames per colour.
    pub frames: u32,
    /// Seed of the random phases.
    pub seed: u64,
    /// Tile-periodic random phases: one random tile of this period per plane, repeated over the frame
    /// (`None`: every pixel its own phase).
    pub phase_period: Option<Period>,
    /// SLM phase levels.
    pub levels: Levels,
    /// Kernel side K (3..=13, odd).
    pub kernel_size: u32,
    /// Kernel design.
    pub design: Design,
    /// Separable kernels (two 1-D passes).
    pub separable: bool,
    /// Field arithmetic.
    pub arithmetic: Arithmetic,
    /// Output rows per pipeline band (>= the frame height: one band, no halo recomputation).
    pub band: u32,
    /// Skip zero fields and transparent rows (bit-identical output).
    pub skip: bool,
    /// Most gaps one merged step may cross over a run of transparent layers (with `skip`); 1: no merged
    /// steps (the default: bit-identical to no skipping). Merging is an approximation whose error is in
    /// docs/ACCURACY.md ("Merged kernels"); [`merge_plan`] says where the steps go.
    pub merge_gaps: u32,
    /// Band-edge taper of the long hop, a fraction of the band ([`DEFAULT_TAPER`]; 0: hard edge, as the
    /// reference's default).
    pub taper: f64,
    /// A learned linear amplitude encoder (`s * A + b` per layer, frame, colour and pixel); `None`: identity.
    pub lae: Option<Arc<LaeData>>,
    /// The long hop's FFT.
    pub long_hop_fft: LongHopFft,
    /// With `band` covering the frame, cut each colour into one band per thread (the output is
    /// bit-identical; each band recomputes its halo, `(N - 1)(K - 1) / 2` rows per side: 1.2x the
    /// pixel-layers for two bands at 1280 x 800, which the second core more than pays for, measured idle).
    pub split_bands: bool,
    /// Use AVX2 (and, with [`EngineOptions::allow_avx512`], AVX-512) for the Q4.12 passes where the CPU has
    /// it (same bits as SSE2; off: SSE2, for comparison).
    pub allow_avx2: bool,
    /// Use AVX-512 VNNI (`vpdpwssd`) for the Q4.12 passes where the CPU has it (same bits; off: AVX2).
    pub allow_avx512: bool,
    /// Quantise with the polynomial phase ([`quantise_field_fast`], within 1e-6 rad of `atan2`); off: the
    /// core's `atan2` per pixel ([`quantise_field`]), for comparison. Continuous phases always use it.
    pub fast_phase: bool,
}

/// The long hop's default band-edge taper: 10 % raised cosine (docs/DESIGN.md section 3). With it the
/// impulse response ends, so the cropped window needs a grid of only `W + pad` per side
/// ([`FullFrame::min_grid`]): 1600 x 1125 instead of 1728 x 1250 at 520 nm, 1280 x 800, 100 mm, at 1.5e-5
/// relative L2 against the f64 hop with the same taper (the hard edge is 9e-3 off an f64 hop on
/// another padding: its result depends on the grid).
pub const DEFAULT_TAPER: f64 = 0.1;

/// ", tile-periodic P x Q" for a hologram's description (nothing for per-pixel phases, so that the
/// default description is unchanged).
pub fn period_note(period: Option<Period>) -> String {
    period.map_or(String::new(), |_| format!(", {}", phases_name(period)))
}

/// How a report names a run's phases: per-pixel, or tile-periodic with its period.
pub fn phases_name(period: Option<Period>) -> String {
    match period {
        None => "per-pixel".into(),
        Some(p) => format!("tile-periodic {} x {}", p.x(), p.y()),
    }
}

impl EngineOptions {
    /// The defaults: `KernelSpec::recommended` (separable band fit, K = 9), Q4.12, one band, skipping on.
    pub fn new(colours: Vec<Colour>, frames: u32, seed: u64, levels: Levels) -> Self {
        let r = KernelSpec::recommended(0.0, 520e-9, 10.8e-6);
        EngineOptions {
            colours,
            frames,
            seed,
            phase_period: None,
            levels,
            kernel_size: r.k,
            design: r.design,
            separable: r.separable,
            arithmetic: Arithmetic::Fixed,
            band: u32::MAX,
            skip: true,
            merge_gaps: 1,
            taper: DEFAULT_TAPER,
            lae: None,
            long_hop_fft: LongHopFft::Rustfft,
            split_bands: true,
            allow_avx2: true,
            allow_avx512: true,
            fast_phase: true,
        }
    }
}

/// Seconds per stage, summed over colours (which run in parallel, so the sum can exceed the wall time).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct StageSeconds {
    /// Designing and preparing the gap kernels.
    pub kernels: f64,
    /// C-RSD propagation and compositing (the core pipeline).
    pub crsd: f64,
    /// The long hop back to the SLM.
    pub long_hop: f64,
    /// Amplitude discard and quantisation.
    pub quantise: f64,
}

/// Work counters (pixel-layers), summed over colours and frames.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
pub struct WorkCounts {
    /// Pixel-layers propagated.
    pub step_done: u64,
    /// Pixel-layers whose step was skipped.
    pub step_skipped: u64,
    /// Pixel-layers composited.
    pub composite_done: u64,
    /// Pixel-layers whose compositing was skipped.
    pub composite_skipped: u64,
    /// Pixel-layers passed over by merged steps (inside the two skipped counts).
    pub merged_over: u64,
    /// Merged steps taken (band by band).
    pub merged_steps: u64,
}

impl std::ops::AddAssign<PipelineStats> for WorkCounts {
    /// Adds a run's work counters (its saturations go to [`EngineReport::saturated`]).
    fn add_assign(&mut self, s: PipelineStats) {
        let PipelineStats {
            step_done,
            step_skipped,
            composite_done,
            composite_skipped,
            saturated: _,
            merged_over,
            merged_steps,
        } = s;
        self.step_done += step_done;
        self.step_skipped += step_skipped;
        self.composite_done += composite_done;
        self.composite_skipped += composite_skipped;
        self.merged_over += merged_over;
        self.merged_steps += merged_steps;
    }
}

/// What a run measured.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct EngineReport {
    /// Wall seconds per RGB frame (all requested colours of one time-multiplexed frame), setup included.
    pub seconds_per_frame: f64,
    /// Wall seconds of the once-per-configuration setup (scanning the MPI, designing the kernels,
    /// planning the FFTs, the transfer tables), all colours in parallel.
    pub setup_seconds: f64,
    /// Wall seconds per RGB frame after the setup: what a display computing frame after frame pays.
    pub steady_seconds_per_frame: f64,
    /// Wall seconds in all.
    pub seconds_total: f64,
    /// Per-stage seconds.
    pub stages: StageSeconds,
    /// Work done and skipped.
    pub work: WorkCounts,
    /// Saturated samples (Q4.12; 0 in f32).
    pub saturated: u64,
    /// Colours skipped because no layer emits light in them.
    pub colours_skipped: Vec<String>,
    /// C-RSD halo rows per band side, `(N - 1)(K - 1) / 2`.
    pub crsd_halo_rows: u32,
    /// Long-hop padding per side (pixels), the largest over the colours.
    pub long_hop_pad_px: usize,
    /// Pipeline working-set bytes per colour task (the formula of `rph_core::pipeline`).
    pub working_set_bytes: usize,
    /// Long-hop buffer bytes per colour task (its grids or row and column buffers, the transfer table).
    pub long_hop_bytes: usize,
    /// The arithmetic.
    pub arithmetic: Arithmetic,
    /// Kernel side.
    pub kernel_size: u32,
    /// Kernel design name.
    pub kernel_design: String,
    /// Separable kernels.
    pub separable: bool,
    /// Band height (rows).
    pub band: u32,
    /// The LAE file applied (its name as given), if any.
    pub lae: Option<String>,
    /// The long hop's FFT.
    pub long_hop_fft: LongHopFft,
    /// The long hop's FFT grid (width, height), the largest over the colours.
    pub long_hop_grid: (usize, usize),
    /// Threads in the pool.
    pub threads: usize,
    /// Whether the Q4.12 passes ran on AVX2 (else SSE2 on x86-64, scalar elsewhere).
    pub avx2: bool,
    /// Whether the Q4.12 passes ran on AVX-512 VNNI (over AVX2).
    pub avx512: bool,
}

/// An [`Mpi`] as a core [`MpiSource`]: amplitude `sqrt(linear colour)`, alpha, per-layer occupied rows,
/// and with an LAE its scale and bias rows.
#[derive(Debug)]
pub struct MpiRows<'a> {
    mpi: &'a Mpi,
    occupied: Vec<Option<(u32, u32)>>,
    lae: Option<LaeFile<'a>>,
}

impl<'a> MpiRows<'a> {
    /// [`MpiRows::new`] with an LAE (`None`: identity). The LAE must already fit the run
    /// ([`LaeData::check`]); rows it cannot give fail the run.
    pub fn with_lae(mpi: &'a Mpi, lae: Option<&'a LaeData>) -> Result<Self, EngineError> {
        let mut rows = MpiRows::new(mpi);
        if let Some(l) = lae {
            rows.lae = Some(l.file().map_err(|error| EngineError::LaeInvalid { name: l.name().to_string(), error })?);
        }
        Ok(rows)
    }

    /// Scans the layers' alpha for their occupied rows (layers over the pool; each row tested without a
    /// branch per pixel, so that the test vectorises: it reads the whole alpha of an empty layer).
    pub fn new(mpi: &'a Mpi) -> Self {
        let occupied = mpi
            .layers()
            .par_iter()
            .map(|l| {
                let covered = |y: &usize| row_is_covered(l.alpha.row(*y));
                let first = (0..mpi.height()).find(covered)?;
                let last = (first..mpi.height()).rev().find(covered).unwrap_or(first);
                Some((first as u32, last as u32 + 1))
            })
            .collect();
        MpiRows { mpi, occupied, lae: None }
    }

    /// Whether any covered pixel of any layer has light in a colour (with an LAE, whose bias can light a
    /// black pixel: whether any pixel is covered).
    pub fn emits(&self, colour: Colour) -> bool {
        if self.lae.is_some() {
            return self.mpi.layers().iter().any(|l| l.alpha.data().iter().any(|&a| a != 0.0));
        }
        self.mpi
            .layers()
            .iter()
            .any(|l| l.alpha.data().iter().zip(l.colour[colour.index()].data()).any(|(&a, &c)| a != 0.0 && c != 0.0))
    }
}

/// Whether any alpha of a row is non-zero (`a != 0.0`: NaN counts, either zero does not), as an OR over
/// the magnitude bits.
fn row_is_covered(row: &[f32]) -> bool {
    row.iter().fold(0u32, |acc, a| acc | (a.to_bits() & 0x7fff_ffff)) != 0
}

impl MpiSource for MpiRows<'_> {
    fn occupied_rows(&self, _: Colour, _: u32, layer: u32) -> Option<(u32, u32)> {
        self.occupied.get(layer as usize).copied().flatten()
    }

    fn read_row(&self, colour: Colour, frame: u32, layer: u32, y: u32, row: SourceRow<'_>) -> Result<(), ()> {
        let l = self.mpi.layers().get(layer as usize).ok_or(())?;
        let y = y as usize;
        if y >= self.mpi.height() || row.amplitude.len() != self.mpi.width() {
            return Err(());
        }
        for (a, c) in row.amplitude.iter_mut().zip(l.colour[colour.index()].row(y)) {
            *a = c.max(0.0).sqrt();
        }
        row.alpha.copy_from_slice(l.alpha.row(y));
        match (row.lae, &self.lae) {
            (Some((scale, bias)), Some(file)) => {
                file.row((layer, frame, colour.index() as u32), y as u32, scale, bias).map_err(|_| ())
            }
            (None, None) => Ok(()),
            _ => Err(()),
        }
    }
}

/// The gap kernels of a colour (index `l - 1`: the gap before layer `l`).
pub fn gap_kernels(optics: &Optics, colour: Colour, options: &EngineOptions) -> Result<Vec<Kernel>, EngineError> {
    let specs: Vec<(u32, KernelSpec)> = optics
        .layers()
        .skip(1)
        .map(|layer| {
            let spec = KernelSpec {
                k: options.kernel_size,
                design: options.design,
                separable: options.separable,
                ..KernelSpec::recommended(layer.gap_before_m, optics.wavelength(colour), optics.pitch())
            };
            (layer.index, spec)
        })
        .collect();
    // A design is a pure function of its spec, and equal gaps are the rule (the telecentric eyepiece has
    // one gap for all 20): design each distinct spec once.
    let mut distinct: Vec<(u32, KernelSpec)> = Vec::new();
    for (index, spec) in &specs {
        if !distinct.iter().any(|(_, s)| s == spec) {
            distinct.push((*index, *spec));
        }
    }
    let designed: Vec<(KernelSpec, Kernel)> = distinct
        .into_par_iter()
        .map(|(index, spec)| {
            Kernel::design(&spec).map(|k| (spec, k)).map_err(|error| EngineError::Kernel { layer: index, error })
        })
        .collect::<Result<_, _>>()?;
    Ok(specs
        .iter()
        .map(|(_, spec)| designed.iter().find(|(s, _)| s == spec).map(|(_, k)| *k).expect("every spec was designed"))
        .collect())
}

/// Where merged steps go: every run of transparent layers after the first layer with content (what comes
/// before it is skipped anyway) up to the next layer with content or to the last layer, cut from its start
/// into steps of at most `max_gaps` gaps; a last piece of one gap keeps the gap kernel. `occupied[l]`:
/// whether layer `l` has content. Returns `(from, to)` pairs, each `to - from >= 2`.
pub fn merge_plan(occupied: &[bool], max_gaps: u32) -> Vec<(u32, u32)> {
    let n = occupied.len();
    let mut plan = Vec::new();
    let Some(first) = occupied.iter().position(|&o| o) else {
        return plan;
    };
    if max_gaps < 2 {
        return plan;
    }
    let mut from = first;
    while from + 1 < n {
        // The run ends at the next layer with content, or at the last layer.
        let end = (from + 1..n).find(|&l| occupied[l]).unwrap_or(n - 1);
        let mut a = from;
        while end - a >= 2 {
            let b = (a + max_gaps as usize).min(end);
            plan.push((a as u32, b as u32));
            a = b;
        }
        from = end;
    }
    plan
}

/// A colour's prepared taps: one set per gap and the merged steps of the scene ([`merge_plan`]).
pub struct GapTaps<C: CrsdArith> {
    /// Index `l - 1`: the gap before layer `l`.
    pub gaps: Vec<C::Taps>,
    /// Merged steps (empty unless [`EngineOptions::merge_gaps`] >= 2 and the scene has empty runs).
    pub merged: Vec<MergedStep<C::Taps>>,
}

impl<C: CrsdArith> GapTaps<C> {
    /// Prepares the gap kernels and designs and prepares the merged kernels of `plan` (each distinct gap
    /// sum designed once: equal gaps are the rule); the taps run with the instruction set `simd`.
    pub fn new(
        optics: &Optics,
        colour: Colour,
        kernels: &[Kernel],
        plan: &[(u32, u32)],
        simd: Simd,
    ) -> Result<Self, EngineError>
    where
        C::Taps: Send,
    {
        let prepare = |k: &Kernel| C::with_simd(C::prepare(k), simd);
        let gaps = kernels.par_iter().map(prepare).collect();
        let mut designed: Vec<(u64, Kernel)> = Vec::new();
        let mut merged = Vec::with_capacity(plan.len());
        for &(from, to) in plan {
            let spec = *kernels.get(to as usize - 1).ok_or(EngineError::NoGapKernel { from, to })?.spec();
            let gap: f64 = (from + 1..=to).filter_map(|i| optics.layer(i)).map(|l| l.gap_before_m).sum();
            let kernel =
                match designed.iter().find(|(g, _)| *g == gap.to_bits()) {
                    Some((_, k)) => *k,
                    None => {
                        let k = Kernel::merged(optics, colour, from, to, &spec)
                            .map_err(|error| EngineError::Merged { from, to, error })?;
                        designed.push((gap.to_bits(), k));
                        k
                    }
                };
            merged.push(MergedStep { from, to, taps: prepare(&kernel) });
        }
        Ok(GapTaps { gaps, merged })
    }
}

impl<C: CrsdArith> GapTaps<C>
where
    C::Taps: Send,
{
    /// [`GapTaps::new`] with the merged steps `options` asks for on this scene (none without skipping or
    /// with `merge_gaps` < 2).
    fn for_scene(
        source: &impl MpiSource,
        optics: &Optics,
        colour: Colour,
        kernels: &[Kernel],
        options: &EngineOptions,
    ) -> Result<Self, EngineError> {
        let plan = if options.skip {
            let occupied: Vec<bool> =
                (0..optics.layer_count()).map(|l| source.occupied_rows(colour, 0, l).is_some()).collect();
            merge_plan(&occupied, options.merge_gaps)
        } else {
            Vec::new()
        };
        GapTaps::new(optics, colour, kernels, &plan, detect_simd(options.allow_avx2, options.allow_avx512))
    }
}

/// The front field (just after the last layer) of one colour and frame with the given kernels.
pub fn front_field<C: CrsdArith>(
    mpi: &Mpi,
    optics: &Optics,
    colour: Colour,
    frame: u32,
    kernels: &[Kernel],
    options: &EngineOptions,
) -> Result<(Vec<Complex32>, PipelineStats), EngineError>
where
    C::Taps: Sync + Send,
    C::Sample: Send,
{
    if let Some(lae) = &options.lae {
        lae.check(optics, &[colour], frame + 1)?;
    }
    let table = PhasorTable::new();
    let source = MpiRows::with_lae(mpi, options.lae.as_deref())?;
    let taps = GapTaps::<C>::for_scene(&source, optics, colour, kernels, options)?;
    front_with::<C>(&source, optics, colour, frame, &taps, &table, options)
}

fn geometry(optics: &Optics, options: &EngineOptions) -> Result<Geometry, EngineError> {
    Geometry::for_optics(
        optics,
        options.kernel_size,
        band_rows(optics, options),
        options.separable,
        options.lae.is_some(),
    )
    .map_err(EngineError::Pipeline)
}

/// The band height the host runs: the requested one, or with [`EngineOptions::split_bands`] and a band
/// covering the frame, one band per thread.
fn band_rows(optics: &Optics, options: &EngineOptions) -> u32 {
    let h = optics.height();
    if options.split_bands && options.band >= h {
        h.div_ceil(rayon::current_num_threads().max(1) as u32).max(1)
    } else {
        options.band
    }
}

/// Per-band working sets, kept across frames (allocated and page-faulted once, not per frame).
struct BandBuffers<C: CrsdArith> {
    bands: Vec<(Vec<C::Sample>, Vec<f32>)>,
}

impl<C: CrsdArith> BandBuffers<C> {
    fn new() -> Self {
        BandBuffers { bands: Vec::new() }
    }

    /// One working set per band of `g` (what [`Pool`] hands out), as the core's [`BandWork`]s.
    fn for_geometry(&mut self, g: &Geometry) -> Result<Vec<BandWork<'_, C::Sample>>, EngineError> {
        let lens = g.lens().map_err(EngineError::Pipeline)?;
        self.bands
            .resize_with(g.bands() as usize, || (vec![C::Sample::default(); lens.samples()], vec![0.0f32; lens.reals]));
        Ok(self.bands.iter_mut().map(|(samples, reals)| BandWork { samples, reals }).collect())
    }
}

/// The core's [`Runner`] on rayon's pool: one band per task, quantiser chunks over the pool; the stage
/// seconds it measures between [`Runner::mark`]s.
struct Pool {
    last: Instant,
    stages: StageSeconds,
}

impl Pool {
    fn new() -> Self {
        Pool { last: Instant::now(), stages: StageSeconds::default() }
    }
}

impl Runner for Pool {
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
        let chunk = chunk.max(1);
        let need = data.len().div_ceil(chunk);
        if slots.len() < need {
            return Err(PipelineError::Buffer(rph_core::LengthError::at_least("band working sets", need, slots.len())));
        }
        data.par_chunks_mut(chunk)
            .zip(slots.par_iter_mut())
            .enumerate()
            .map(|(i, (rows, slot))| job(i, rows, slot))
            .try_reduce(PipelineStats::default, |mut a, b| {
                a += b;
                Ok(a)
            })
    }

    fn rows<T, F>(&mut self, data: &mut [T], chunk: usize, job: F) -> Result<(), QuantiseError>
    where
        T: Send,
        F: Fn(usize, &mut [T]) -> Result<(), QuantiseError> + Sync,
    {
        let chunk = chunk.max(1);
        data.par_chunks_mut(chunk).enumerate().try_for_each(|(i, c)| job(i * chunk, c))
    }

    fn mark(&mut self, stage: Stage) {
        let now = Instant::now();
        let dt = (now - self.last).as_secs_f64();
        self.last = now;
        match stage {
            Stage::Start => {}
            Stage::Pipeline => self.stages.crsd += dt,
            Stage::LongHop => self.stages.long_hop += dt,
            Stage::Quantise => self.stages.quantise += dt,
        }
    }
}

/// The core's plan of a colour's frames with the host's options.
fn plan<'a, C: CrsdArith>(
    g: Geometry,
    colour: Colour,
    taps: &'a GapTaps<C>,
    table: &'a PhasorTable,
    options: &EngineOptions,
    quantiser: Quantiser<'a>,
) -> Plan<'a, C> {
    Plan {
        geometry: g,
        layers: Layers {
            colour,
            phases: RandomPhase::with_period(options.seed, options.phase_period),
            table,
            taps: &taps.gaps,
            merged: &taps.merged,
            skip: options.skip,
        },
        quantiser,
    }
}

#[allow(clippy::too_many_arguments)]
fn front_with<C: CrsdArith>(
    source: &MpiRows<'_>,
    optics: &Optics,
    colour: Colour,
    frame: u32,
    taps: &GapTaps<C>,
    table: &PhasorTable,
    options: &EngineOptions,
) -> Result<(Vec<Complex32>, PipelineStats), EngineError>
where
    C::Taps: Sync,
    C::Sample: Send,
{
    let g = geometry(optics, options)?;
    let quantiser = Quantiser { levels: None, fast: options.fast_phase, level_phases: &[] };
    let plan = plan::<C>(g, colour, taps, table, options, quantiser);
    let mut front = vec![Complex32::new(0.0, 0.0); optics.width() as usize * optics.height() as usize];
    let mut bufs = BandBuffers::<C>::new();
    let mut bands = bufs.for_geometry(&g)?;
    let stats =
        plan.front_with(&mut Pool::new(), frame, source, &mut bands, &mut front).map_err(EngineError::Pipeline)?;
    Ok((front, stats))
}

struct ColourRun {
    phases: Vec<Grid<f32>>,
    stages: StageSeconds,
    stats: PipelineStats,
    pad: usize,
    hop_bytes: usize,
    grid: (usize, usize),
    skipped: bool,
}

/// A colour's long hop: the plan and either the fused rustfft passes ([`hop::FusedHop`], the default) or
/// microfft with a transfer table (evaluated once, reused per frame).
struct Hop {
    plan: FullFrame,
    fused: Option<hop::FusedHop>,
    table: Vec<Complex32>,
    work: Vec<Complex32>,
    column: Vec<Complex32>,
    unfused: Option<Fft2<fft::RustFft>>,
}

/// The long hop `rph holo` runs by default (`LongHopFft::Rustfft`): the core's full-frame hop on the smallest
/// 5-smooth grid that holds the frame and its padding. The LAE training model uses the same plan, so that
/// it computes what the engine computes.
pub fn rustfft_long_hop(optics: &Optics, colour: Colour, taper: f64) -> Result<FullFrame, EngineError> {
    let e = EngineError::LongHop;
    let z = -optics.long_hop_distance();
    let (mw, mh) = FullFrame::min_grid(optics, colour, z, taper).map_err(e)?;
    let side = |n| fft::smooth_5(n).ok_or(EngineError::NoFftSize(n));
    FullFrame::with_grid(optics, colour, z, taper, (side(mw)?, side(mh)?)).map_err(e)
}

impl Hop {
    fn new(optics: &Optics, colour: Colour, options: &EngineOptions) -> Result<Hop, EngineError> {
        let e = EngineError::LongHop;
        let z = -optics.long_hop_distance();
        let (w, h) = (optics.width() as usize, optics.height() as usize);
        let zero = Complex32::new(0.0, 0.0);
        match options.long_hop_fft {
            LongHopFft::Microfft => {
                let plan = FullFrame::with_distance(optics, colour, z, options.taper).map_err(e)?;
                let mut table = vec![zero; plan.work_len()];
                plan.transfer().fill(&mut table).map_err(e)?;
                let (work, column) = (vec![zero; plan.work_len()], vec![zero; plan.column_len()]);
                Ok(Hop { table, work, column, plan, fused: None, unfused: None })
            }
            LongHopFft::RustfftUnfused => {
                let plan = rustfft_long_hop(optics, colour, options.taper)?;
                let mut table = vec![zero; plan.work_len()];
                plan.transfer().fill(&mut table).map_err(e)?;
                let mut planner = rustfft::FftPlanner::new();
                let (gw, gh) = plan.grid();
                let ffts = Fft2 { x: fft::RustFft::new(&mut planner, gw), y: fft::RustFft::new(&mut planner, gh) };
                let (work, column) = (vec![zero; plan.work_len()], vec![zero; plan.column_len()]);
                Ok(Hop { table, work, column, plan, fused: None, unfused: Some(ffts) })
            }
            LongHopFft::Rustfft => {
                let plan = rustfft_long_hop(optics, colour, options.taper)?;
                let fused = hop::FusedHop::new(&plan, w, h).map_err(e)?;
                let none = Vec::new;
                Ok(Hop { plan, fused: Some(fused), table: none(), work: none(), column: none(), unfused: None })
            }
        }
    }

    fn bytes(&self) -> usize {
        let transposed = if self.unfused.is_some() { self.work.len() } else { 0 };
        let own =
            (self.work.len() + transposed + self.table.len() + self.column.len()) * std::mem::size_of::<Complex32>();
        own + self.fused.as_ref().map_or(0, hop::FusedHop::bytes)
    }
}

/// The host's hop keeps its own buffers (the fused passes' rows and columns, or the grid, column and
/// transfer table of the unfused and microfft paths), so it takes nothing from the frame's work.
impl LongHop for Hop {
    fn work_lens(&self) -> (usize, usize) {
        (0, 0)
    }

    fn run(&mut self, front: &[Complex32], slm: &mut [Complex32], _: HopWork<'_>) -> Result<(), LongHopError> {
        let work = HopWork::new(&mut self.work, &mut self.column).with_table(Some(&self.table));
        match (&mut self.fused, &self.unfused) {
            (Some(f), _) => f.run(front, slm),
            (None, Some(fft)) => self.plan.run(fft, front, slm, work),
            (None, None) => self.plan.run(&self.plan.microfft()?, front, slm, work),
        }
    }
}

/// What a colour needs before its first frame (kernels, FFT plans, transfer table, levels): the setup,
/// done once per optics configuration and timed apart from the frames.
struct Prepared<C: CrsdArith> {
    colour: Colour,
    taps: GapTaps<C>,
    table: PhasorTable,
    hop: Option<Hop>,
    levels: Option<PhaseLevels>,
    out: ColourRun,
}

fn prepare_colour<C: CrsdArith>(
    source: &MpiRows<'_>,
    optics: &Optics,
    colour: Colour,
    options: &EngineOptions,
) -> Result<Prepared<C>, EngineError>
where
    C::Taps: Sync + Send,
{
    let mut out = ColourRun {
        phases: Vec::new(),
        stages: StageSeconds::default(),
        stats: PipelineStats::default(),
        pad: 0,
        hop_bytes: 0,
        grid: (0, 0),
        skipped: false,
    };
    let table = PhasorTable::new();
    if options.skip && !source.emits(colour) {
        out.skipped = true;
        let taps = GapTaps { gaps: Vec::new(), merged: Vec::new() };
        return Ok(Prepared { colour, taps, table, hop: None, levels: None, out });
    }
    let t = Instant::now();
    let kernels = gap_kernels(optics, colour, options)?;
    let taps = GapTaps::<C>::for_scene(source, optics, colour, &kernels, options)?;
    out.stages.kernels = t.elapsed().as_secs_f64();
    let t = Instant::now();
    let hop = Hop::new(optics, colour, options)?;
    out.stages.long_hop += t.elapsed().as_secs_f64();
    out.pad = hop.plan.pad();
    out.grid = hop.plan.grid();
    out.hop_bytes = hop.bytes();
    let levels = match options.levels {
        Levels::Continuous => None,
        Levels::Uniform(bits) => Some(PhaseLevels::uniform(bits).map_err(EngineError::Levels)?),
        Levels::TiPlm => Some(PhaseLevels::ti_plm_for(optics, colour).map_err(EngineError::Levels)?),
    };
    Ok(Prepared { colour, taps, table, hop: Some(hop), levels, out })
}

fn run_colour<C: CrsdArith>(
    source: &MpiRows<'_>,
    optics: &Optics,
    p: Prepared<C>,
    options: &EngineOptions,
    progress: &ProgressBar,
) -> Result<ColourRun, EngineError>
where
    C::Taps: Sync + Send,
    C::Sample: Send,
{
    let (w, h) = (optics.width() as usize, optics.height() as usize);
    let Prepared { colour, taps, table, hop, levels, mut out } = p;
    let Some(mut hop) = hop else {
        out.phases = vec![Grid::new(w, h, 0.0f32); options.frames as usize];
        progress.inc(options.frames as u64);
        return Ok(out);
    };
    let level_phase: Vec<f32> = match &levels {
        Some(l) => (0..l.len()).map(|i| l.level(i as u16).unwrap_or(0.0)).collect(),
        None => Vec::new(),
    };
    let quantiser = Quantiser { levels: levels.as_ref(), fast: options.fast_phase, level_phases: &level_phase };
    let g = geometry(optics, options)?;
    let plan = plan::<C>(g, colour, &taps, &table, options, quantiser);
    let zero = Complex32::new(0.0, 0.0);
    let (mut front, mut slm) = (vec![zero; w * h], vec![zero; w * h]);
    let mut bufs = BandBuffers::<C>::new();
    let mut pool = Pool::new();
    for frame in 0..options.frames {
        pool.last = Instant::now();
        let mut phases = vec![0.0f32; w * h];
        let work = FrameWork {
            bands: &mut bufs.for_geometry(&g)?,
            front: &mut front,
            slm: &mut slm,
            hop: HopWork::new(&mut [], &mut []),
        };
        let stats = plan
            .frame(&mut pool, frame, source, &mut hop, work, Output::Phases(&mut phases))
            .map_err(EngineError::Frame)?;
        out.stats += stats;
        out.phases.push(Grid::from_vec(w, h, phases).map_err(EngineError::Shape)?);
        progress.inc(1);
    }
    let s = &mut out.stages;
    s.crsd += pool.stages.crsd;
    s.long_hop += pool.stages.long_hop;
    s.quantise += pool.stages.quantise;
    Ok(out)
}

/// Setup of every colour in parallel, then their frames in parallel; returns the runs and the setup's
/// wall seconds.
fn run_all<C: CrsdArith>(
    source: &MpiRows<'_>,
    optics: &Optics,
    options: &EngineOptions,
    progress: &ProgressBar,
    start: Instant,
) -> (Vec<Result<ColourRun, EngineError>>, f64)
where
    C::Taps: Sync + Send,
    C::Sample: Send,
{
    let prepared: Vec<Result<Prepared<C>, EngineError>> =
        options.colours.par_iter().map(|&c| prepare_colour::<C>(source, optics, c, options)).collect();
    let setup = start.elapsed().as_secs_f64();
    let runs = prepared
        .into_par_iter()
        .map(|p| p.and_then(|p| run_colour::<C>(source, optics, p, options, progress)))
        .collect();
    (runs, setup)
}

/// The instruction set of the core's Q4.12 passes and row compositing, detected once: AVX-512 VNNI or
/// AVX2 when allowed and the CPU has them, else the baseline (SSE2 on x86-64; the same bits every way).
/// The prepared taps carry it ([`GapTaps::new`]); nothing global is switched.
pub fn detect_simd(allow_avx2: bool, allow_avx512: bool) -> Simd {
    let max = match (allow_avx2, allow_avx512) {
        (false, _) => Isa::Base,
        (true, false) => Isa::Avx2,
        (true, true) => Isa::Avx512Vnni,
    };
    Simd::detect_up_to(max)
}

/// Runs the core engine for every (colour, frame): colours in parallel, frames in order. Returns the
/// hologram set and what it measured.
pub fn core_holograms(
    mpi: &Mpi,
    optics: &Optics,
    options: &EngineOptions,
    progress: &ProgressBar,
) -> Result<(HoloSet, EngineReport), EngineError> {
    crate::mpi::check_against_optics(mpi, optics).map_err(EngineError::Mpi)?;
    if options.frames < 1 {
        return Err(EngineError::NoFrames);
    }
    if options.colours.is_empty() {
        return Err(EngineError::NoColours);
    }
    if let Some(lae) = &options.lae {
        lae.check(optics, &options.colours, options.frames)?;
    }
    let g = geometry(optics, options)?;
    let simd = detect_simd(options.allow_avx2, options.allow_avx512);
    let (avx2, avx512) = (simd.isa() == Isa::Avx2 || simd.isa() == Isa::Avx512Vnni, simd.isa() == Isa::Avx512Vnni);
    progress.set_length(options.colours.len() as u64 * options.frames as u64);
    let start = Instant::now();
    let source = MpiRows::with_lae(mpi, options.lae.as_deref())?;
    let (runs, setup) = match options.arithmetic {
        Arithmetic::Fixed => run_all::<Q12>(&source, optics, options, progress, start),
        Arithmetic::F32 => run_all::<F32>(&source, optics, options, progress, start),
    };
    let total = start.elapsed().as_secs_f64();
    let mut report = EngineReport {
        seconds_per_frame: total / options.frames as f64,
        setup_seconds: setup,
        steady_seconds_per_frame: (total - setup) / options.frames as f64,
        seconds_total: total,
        crsd_halo_rows: g.halo_rows(),
        working_set_bytes: match options.arithmetic {
            Arithmetic::Fixed => working_set_bytes::<Q12>(&g),
            Arithmetic::F32 => working_set_bytes::<F32>(&g),
        }
        .map_err(EngineError::Pipeline)?,
        arithmetic: options.arithmetic,
        kernel_size: options.kernel_size,
        kernel_design: options.design.name().to_string(),
        separable: options.separable,
        band: g.band(),
        lae: options.lae.as_ref().map(|l| l.name().to_string()),
        long_hop_fft: options.long_hop_fft,
        threads: rayon::current_num_threads(),
        avx2,
        avx512,
        ..EngineReport::default()
    };
    let mut all = Vec::with_capacity(runs.len());
    for (run, &c) in runs.into_iter().zip(&options.colours) {
        let run = run.map_err(|error| EngineError::Colour { colour: c.name(), error: Box::new(error) })?;
        let s = &mut report.stages;
        s.kernels += run.stages.kernels;
        s.crsd += run.stages.crsd;
        s.long_hop += run.stages.long_hop;
        s.quantise += run.stages.quantise;
        report.work += run.stats;
        report.saturated += run.stats.saturated;
        report.long_hop_pad_px = report.long_hop_pad_px.max(run.pad);
        report.long_hop_bytes = report.long_hop_bytes.max(run.hop_bytes);
        report.long_hop_grid = report.long_hop_grid.max(run.grid);
        if run.skipped {
            report.colours_skipped.push(c.name().to_string());
        }
        all.push(run.phases);
    }
    let mut description = format!(
        "core engine: C-RSD K = {} {}{}, {:?} arithmetic, band {} rows, core counter-based phases{}, seed {}, {} frames",
        options.kernel_size,
        options.design.name(),
        if options.separable { " separable" } else { " 2-D" },
        options.arithmetic,
        g.band(),
        period_note(options.phase_period),
        options.seed,
        options.frames
    );
    if let Some(lae) = &options.lae {
        description += &format!(", LAE {}", lae.name());
    }
    if options.skip && options.merge_gaps >= 2 {
        description += &format!(", merged steps of up to {} gaps over empty layers", options.merge_gaps);
    }
    let set = HoloSet::from_f32(*optics, options.colours.clone(), all)?;
    Ok((set.with_description(&description).with_quantisation(&options.levels.to_string()), report))
}

#[cfg(test)]
mod lae_tests;
#[cfg(test)]
mod merge_tests;
