//! The core engine on the host: an [`Mpi`] through `rph_core::pipeline` (C-RSD compositing), the core's
//! full-frame long hop and quantiser, one colour per rayon task (the core is single-threaded per call).

use std::sync::Arc;
use std::time::Instant;

use anyhow::{Context, Result};
use indicatif::ProgressBar;
use num_complex::Complex32;
use rayon::prelude::*;
use rph_core::crsd::{CrsdArith, F32, Q12};
use rph_core::kernel::{Design, Kernel, KernelSpec};
use rph_core::lae::LaeFile;
use rph_core::longhop::FullFrame;
use rph_core::optics::{Colour, Optics};
use rph_core::phase::{PhasorTable, RandomPhase};
use rph_core::pipeline::{Frame, Geometry, MpiSource, PipelineStats, SourceRow, run, working_set_bytes};
use rph_core::quantise::{PhaseLevels, phase_of};
use serde::Serialize;

use crate::grid::Plane;
use crate::holo::Levels;
use crate::io::holo_dir::HoloSet;
use crate::io::lae_file::LaeData;
use crate::mpi::Mpi;

/// The C-RSD field arithmetic.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Arithmetic {
    /// Q4.12 field, Q1.15 taps ([`Q12`]).
    #[default]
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
    /// Band-edge taper of the long hop (0: hard edge, as the reference's default).
    pub taper: f64,
    /// A learned linear amplitude encoder (`s * A + b` per layer, frame, colour and pixel); `None`: identity.
    pub lae: Option<Arc<LaeData>>,
}

impl EngineOptions {
    /// The defaults: `KernelSpec::recommended` (separable band fit, K = 9), Q4.12, one band, skipping on.
    pub fn new(colours: Vec<Colour>, frames: u32, seed: u64, levels: Levels) -> Self {
        let r = KernelSpec::recommended(0.0, 520e-9, 10.8e-6);
        EngineOptions {
            colours,
            frames,
            seed,
            levels,
            kernel_size: r.k,
            design: r.design,
            separable: r.separable,
            arithmetic: Arithmetic::Fixed,
            band: u32::MAX,
            skip: true,
            taper: 0.0,
            lae: None,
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
}

/// What a run measured.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct EngineReport {
    /// Wall seconds per RGB frame (all requested colours of one time-multiplexed frame).
    pub seconds_per_frame: f64,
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
    /// Long-hop buffer bytes per colour task (FFT grid and column).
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
    pub fn with_lae(mpi: &'a Mpi, lae: Option<&'a LaeData>) -> Result<Self> {
        let mut rows = MpiRows::new(mpi);
        if let Some(l) = lae {
            rows.lae = Some(l.file().map_err(|e| anyhow::anyhow!("the LAE file {} is not valid: {e}", l.name()))?);
        }
        Ok(rows)
    }

    /// Scans the layers' alpha for their occupied rows.
    pub fn new(mpi: &'a Mpi) -> Self {
        let occupied = mpi
            .layers()
            .iter()
            .map(|l| {
                let mut rows = (0..mpi.height()).filter(|&y| l.alpha.row(y).iter().any(|&a| a != 0.0));
                let first = rows.next()?;
                let last = rows.next_back().unwrap_or(first);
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
                LaeData::row(file, (layer, frame, colour.index() as u32), y as u32, scale, bias).map_err(|_| ())
            }
            (None, None) => Ok(()),
            _ => Err(()),
        }
    }
}

/// The gap kernels of a colour (index `l - 1`: the gap before layer `l`).
pub fn gap_kernels(optics: &Optics, colour: Colour, options: &EngineOptions) -> Result<Vec<Kernel>> {
    optics
        .layers()
        .skip(1)
        .map(|layer| {
            let spec = KernelSpec {
                k: options.kernel_size,
                design: options.design,
                separable: options.separable,
                ..KernelSpec::recommended(layer.gap_before_m, optics.wavelength(colour), optics.pitch())
            };
            Kernel::design(&spec).with_context(|| format!("kernel for the gap before layer {}", layer.index))
        })
        .collect()
}

/// The front field (just after the last layer) of one colour and frame with the given kernels.
pub fn front_field<C: CrsdArith>(
    mpi: &Mpi,
    optics: &Optics,
    colour: Colour,
    frame: u32,
    kernels: &[Kernel],
    options: &EngineOptions,
) -> Result<(Vec<Complex32>, PipelineStats)> {
    let taps: Vec<C::Taps> = kernels.iter().map(C::prepare).collect();
    if let Some(lae) = &options.lae {
        lae.check(optics, &[colour], frame + 1)?;
    }
    let table = PhasorTable::new();
    let source = MpiRows::with_lae(mpi, options.lae.as_deref())?;
    front_with::<C>(&source, optics, colour, frame, &taps, &table, options)
}

fn geometry(optics: &Optics, options: &EngineOptions) -> Result<Geometry> {
    Geometry::for_optics(optics, options.kernel_size, options.band, options.separable, options.lae.is_some())
        .map_err(|e| anyhow::anyhow!("{e}"))
}

fn front_with<C: CrsdArith>(
    source: &MpiRows<'_>,
    optics: &Optics,
    colour: Colour,
    frame: u32,
    taps: &[C::Taps],
    table: &PhasorTable,
    options: &EngineOptions,
) -> Result<(Vec<Complex32>, PipelineStats)> {
    let g = geometry(optics, options)?;
    let lens = g.lens().map_err(|e| anyhow::anyhow!("{e}"))?;
    let mut samples = vec![C::Sample::default(); lens.samples()];
    let mut reals = vec![0.0f32; lens.reals];
    let mut front = vec![Complex32::new(0.0, 0.0); optics.width() as usize * optics.height() as usize];
    let f = Frame::<C> { colour, frame, phases: RandomPhase::new(options.seed), table, taps, skip: options.skip };
    let stats =
        run::<C, _>(&g, &f, source, &mut samples, &mut reals, &mut front).map_err(|e| anyhow::anyhow!("{e}"))?;
    Ok((front, stats))
}

struct ColourRun {
    phases: Vec<Plane>,
    stages: StageSeconds,
    stats: PipelineStats,
    pad: usize,
    hop_bytes: usize,
    skipped: bool,
}

fn run_colour<C: CrsdArith>(
    source: &MpiRows<'_>,
    optics: &Optics,
    colour: Colour,
    options: &EngineOptions,
    progress: &ProgressBar,
) -> Result<ColourRun> {
    let (w, h) = (optics.width() as usize, optics.height() as usize);
    let mut out = ColourRun {
        phases: Vec::new(),
        stages: StageSeconds::default(),
        stats: PipelineStats::default(),
        pad: 0,
        hop_bytes: 0,
        skipped: false,
    };
    if options.skip && !source.emits(colour) {
        out.skipped = true;
        out.phases = vec![Plane::new(w, h, 0.0); options.frames as usize];
        progress.inc(options.frames as u64);
        return Ok(out);
    }
    let t = Instant::now();
    let kernels = gap_kernels(optics, colour, options)?;
    let taps: Vec<C::Taps> = kernels.iter().map(C::prepare).collect();
    let table = PhasorTable::new();
    out.stages.kernels = t.elapsed().as_secs_f64();
    let hop = FullFrame::new(optics, colour, options.taper).map_err(|e| anyhow::anyhow!("long hop: {e}"))?;
    out.pad = hop.pad();
    out.hop_bytes = (hop.work_len() + hop.column_len()) * std::mem::size_of::<Complex32>();
    let mut work = vec![Complex32::new(0.0, 0.0); hop.work_len()];
    let mut column = vec![Complex32::new(0.0, 0.0); hop.column_len()];
    let mut slm = vec![Complex32::new(0.0, 0.0); w * h];
    let levels = match options.levels {
        Levels::Continuous => None,
        Levels::Uniform(bits) => Some(PhaseLevels::uniform(bits).map_err(|e| anyhow::anyhow!("{e}"))?),
        Levels::TiPlm => Some(PhaseLevels::ti_plm_for(optics, colour).map_err(|e| anyhow::anyhow!("{e}"))?),
    };
    for frame in 0..options.frames {
        let t = Instant::now();
        let (front, stats) = front_with::<C>(source, optics, colour, frame, &taps, &table, options)?;
        out.stats.add(&stats);
        out.stages.crsd += t.elapsed().as_secs_f64();
        let t = Instant::now();
        let lit = front.iter().any(|v| *v != Complex32::new(0.0, 0.0));
        if lit || !options.skip {
            hop.run(&front, &mut slm, &mut work, &mut column, None).map_err(|e| anyhow::anyhow!("long hop: {e}"))?;
        } else {
            slm.iter_mut().for_each(|v| *v = Complex32::new(0.0, 0.0));
        }
        out.stages.long_hop += t.elapsed().as_secs_f64();
        let t = Instant::now();
        let phases: Vec<f64> = slm
            .iter()
            .map(|&v| {
                let p = phase_of(v);
                match &levels {
                    Some(l) => l.level(l.nearest(p)).unwrap_or(0.0) as f64,
                    None => p as f64,
                }
            })
            .collect();
        out.phases.push(Plane::from_vec(w, h, phases).map_err(|e| anyhow::anyhow!("{e:?}"))?);
        out.stages.quantise += t.elapsed().as_secs_f64();
        progress.inc(1);
    }
    Ok(out)
}

/// Runs the core engine for every (colour, frame): colours in parallel, frames in order. Returns the
/// hologram set and what it measured.
pub fn core_holograms(
    mpi: &Mpi,
    optics: &Optics,
    options: &EngineOptions,
    progress: &ProgressBar,
) -> Result<(HoloSet, EngineReport)> {
    crate::mpi::check_against_optics(mpi, optics).context("the MPI does not fit the optics configuration")?;
    anyhow::ensure!(options.frames >= 1, "frames = 0: expected at least 1");
    anyhow::ensure!(!options.colours.is_empty(), "no colours to compute");
    if let Some(lae) = &options.lae {
        lae.check(optics, &options.colours, options.frames)?;
    }
    let g = geometry(optics, options)?;
    progress.set_length(options.colours.len() as u64 * options.frames as u64);
    let start = Instant::now();
    let source = MpiRows::with_lae(mpi, options.lae.as_deref())?;
    let runs: Vec<Result<ColourRun>> = options
        .colours
        .par_iter()
        .map(|&c| match options.arithmetic {
            Arithmetic::Fixed => run_colour::<Q12>(&source, optics, c, options, progress),
            Arithmetic::F32 => run_colour::<F32>(&source, optics, c, options, progress),
        })
        .collect();
    let total = start.elapsed().as_secs_f64();
    let mut report = EngineReport {
        seconds_per_frame: total / options.frames as f64,
        seconds_total: total,
        crsd_halo_rows: g.halo_rows(),
        working_set_bytes: match options.arithmetic {
            Arithmetic::Fixed => working_set_bytes::<Q12>(&g),
            Arithmetic::F32 => working_set_bytes::<F32>(&g),
        }
        .map_err(|e| anyhow::anyhow!("{e}"))?,
        arithmetic: options.arithmetic,
        kernel_size: options.kernel_size,
        kernel_design: options.design.name().to_string(),
        separable: options.separable,
        band: g.band(),
        lae: options.lae.as_ref().map(|l| l.name().to_string()),
        ..EngineReport::default()
    };
    let mut all = Vec::with_capacity(runs.len());
    for (run, &c) in runs.into_iter().zip(&options.colours) {
        let run = run.with_context(|| format!("colour {}", c.name()))?;
        let s = &mut report.stages;
        s.kernels += run.stages.kernels;
        s.crsd += run.stages.crsd;
        s.long_hop += run.stages.long_hop;
        s.quantise += run.stages.quantise;
        let wk = &mut report.work;
        wk.step_done += run.stats.step_done;
        wk.step_skipped += run.stats.step_skipped;
        wk.composite_done += run.stats.composite_done;
        wk.composite_skipped += run.stats.composite_skipped;
        report.saturated += run.stats.saturated;
        report.long_hop_pad_px = report.long_hop_pad_px.max(run.pad);
        report.long_hop_bytes = report.long_hop_bytes.max(run.hop_bytes);
        if run.skipped {
            report.colours_skipped.push(c.name().to_string());
        }
        all.push(run.phases);
    }
    let mut description = format!(
        "core engine: C-RSD K = {} {}{}, {:?} arithmetic, band {} rows, core counter-based phases, seed {}, {} frames",
        options.kernel_size,
        options.design.name(),
        if options.separable { " separable" } else { " 2-D" },
        options.arithmetic,
        g.band(),
        options.seed,
        options.frames
    );
    if let Some(lae) = &options.lae {
        description += &format!(", LAE {}", lae.name());
    }
    let set = HoloSet::new(*optics, options.colours.clone(), all).map_err(anyhow::Error::msg)?;
    Ok((set.with_description(&description).with_quantisation(&options.levels.to_string()), report))
}

#[cfg(test)]
mod lae_tests;
