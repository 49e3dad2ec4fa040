//! Runs the plan: the inputs once (scenes, targets, f64 reference), then each row: time it, take its
//! SLM field and focal stack, score them.

use std::collections::HashMap;
use std::time::Instant;

use indicatif::ProgressBar;
use rayon::prelude::*;
use rph_core::optics::{Colour, Optics, OpticsParams};
use serde::Serialize;

use super::BenchError;
use super::pieces;
use super::plan::{Hop, Method, SceneChoice, Variant};
use super::scores::{self, FieldError};
use crate::baseline::{self, AdamParams, FocalLoss};
use crate::engine::{EngineOptions, core_holograms};
use crate::failed::Context;
use crate::grid::{Field, Plane};
use crate::holo::Levels;
use crate::mpi::Mpi;
use crate::reference::asm::AsmPropagator;
use crate::reference::composite::{CompositeOptions, composite};
use crate::reference::phases::CorePhases;
use crate::reference::quantise::amplitude_discard;
use crate::reference::target_stack::{DEFAULT_PUPIL_FRACTION, target_plane};
use crate::rng::SplitMix64;
use crate::scene::{SceneParams, pillars, sparse};

/// How a run is set up.
#[derive(Clone, Debug, PartialEq)]
pub struct BenchOptions {
    /// Frame size (the optics' other parameters are the defaults or the config's).
    pub width: u32,
    /// Frame height.
    pub height: u32,
    /// Seed of the scenes and the random phases.
    pub seed: u64,
    /// Most timed repetitions per row.
    pub reps: u32,
    /// No further repetition once a row's timed runs add up to this many seconds.
    pub rep_budget_s: f64,
    /// The rows.
    pub plan: Vec<Variant>,
}

/// One measured row.
#[derive(Clone, Debug, Serialize)]
pub struct Row {
    /// Row number (as in the plot).
    pub id: usize,
    /// The configuration.
    pub variant: Variant,
    /// Its short label.
    pub label: String,
    /// Seconds per RGB frame: the minimum over the timed repetitions.
    pub seconds_per_rgb_frame: Option<f64>,
    /// Timed repetitions.
    pub reps: u32,
    /// Relative L2 of the SLM field (frame 0) against the f64 pipeline's.
    pub rel_l2_field: Option<f64>,
    /// RMS wrapped phase difference of the SLM field, radians.
    pub phase_rms_rad: Option<f64>,
    /// Focal-stack PSNR against the f64 pipeline's reconstruction, dB.
    pub psnr_vs_f64_db: Option<f64>,
    /// Focal-stack PSNR against the target focal stack, dB.
    pub psnr_vs_target_db: Option<f64>,
    /// Saturated samples (Q4.12).
    pub saturated: Option<u64>,
    /// Fraction of C-RSD pixel-layer steps skipped.
    pub steps_skipped: Option<f64>,
    /// On the Pareto front of time against field error.
    pub pareto_field: bool,
    /// On the Pareto front of time against PSNR to the target.
    pub pareto_target: bool,
    /// Anything the numbers need said.
    pub note: String,
}

/// What a run measured.
#[derive(Clone, Debug, Serialize)]
pub struct BenchResult {
    /// Frame width.
    pub width: u32,
    /// Frame height.
    pub height: u32,
    /// Layers.
    pub layers: u32,
    /// The focal planes scored (layer indices).
    pub planes: Vec<u32>,
    /// Seed.
    pub seed: u64,
    /// The rows.
    pub rows: Vec<Row>,
    /// Wall seconds of the whole run.
    pub seconds_total: f64,
}

/// The f64 pipeline's output for one scene.
struct Reference {
    /// Continuous SLM phases per colour and frame.
    phases: [Vec<Plane>; 3],
    /// SLM fields of frame 0 per colour.
    fields: Vec<Field>,
    seconds_per_frame: f64,
    /// Reconstructions by frame count.
    recon: HashMap<u32, Vec<[Plane; 3]>>,
}

struct Scene {
    mpi: Mpi,
    targets: Vec<[Plane; 3]>,
    reference: Reference,
}

struct Ctx<'a> {
    optics: Optics,
    distances: Vec<f64>,
    prop: AsmPropagator,
    options: &'a BenchOptions,
    scenes: HashMap<SceneChoice, Scene>,
    /// The default engine row's phases (Adam starts from them) and seconds.
    default_start: Option<([Vec<Plane>; 3], f64)>,
}

fn first_frames(phases: &[Vec<Plane>; 3], t: u32) -> [Vec<Plane>; 3] {
    phases.clone().map(|v| v.into_iter().take(t as usize).collect())
}

/// Calls `f` up to `reps` times (stopping once the runs add up to `budget` seconds); returns each run's
/// seconds and the last result.
fn timed<T>(reps: u32, budget: f64, mut f: impl FnMut() -> Result<T, BenchError>) -> Result<(Vec<f64>, T), BenchError> {
    let mut times = Vec::new();
    loop {
        let t = Instant::now();
        let out = f()?;
        times.push(t.elapsed().as_secs_f64());
        if times.len() as u32 >= reps.max(1) || times.iter().sum::<f64>() >= budget {
            return Ok((times, out));
        }
    }
}

fn min(v: &[f64]) -> f64 {
    v.iter().copied().fold(f64::INFINITY, f64::min)
}

fn reference(
    prop: &AsmPropagator,
    mpi: &Mpi,
    optics: &Optics,
    seed: u64,
    frames: u32,
) -> Result<Reference, BenchError> {
    let phase_source = CorePhases::new(seed);
    let start = Instant::now();
    let mut phases: [Vec<Plane>; 3] = Default::default();
    let mut fields = Vec::new();
    for c in Colour::ALL {
        for t in 0..frames {
            let v = composite(prop, mpi, optics, c, t, &phase_source, None, &CompositeOptions::default())
                .with_context(|| format!("f64 reference, {} frame {t}", c.name()))?;
            phases[c.index()].push(amplitude_discard(&v));
            if t == 0 {
                fields.push(v);
            }
        }
    }
    let seconds_per_frame = start.elapsed().as_secs_f64() / frames as f64;
    Ok(Reference { phases, fields, seconds_per_frame, recon: HashMap::new() })
}

impl Ctx<'_> {
    fn scene(&self, s: SceneChoice) -> Result<&Scene, BenchError> {
        self.scenes.get(&s).ok_or_else(|| BenchError::Plan(format!("scene {} not prepared", s.name())))
    }

    /// The reference reconstruction of a scene with `t` frames (computed once).
    fn reference_recon(&mut self, s: SceneChoice, t: u32) -> Result<Vec<[Plane; 3]>, BenchError> {
        if let Some(r) = self.scene(s)?.reference.recon.get(&t) {
            return Ok(r.clone());
        }
        let phases = first_frames(&self.scene(s)?.reference.phases, t);
        let r = scores::reconstruct(&self.prop, &self.optics, &phases, &self.distances)?;
        if let Some(sc) = self.scenes.get_mut(&s) {
            sc.reference.recon.insert(t, r.clone());
        }
        Ok(r)
    }

    fn engine_options(&self, v: &Variant, frames: u32) -> EngineOptions {
        let mut o = EngineOptions::new(Colour::ALL.to_vec(), frames, self.options.seed, Levels::Continuous);
        o.kernel_size = v.kernel_size;
        o.design = v.design;
        o.separable = v.separable;
        o.arithmetic = v.arithmetic;
        o.skip = v.skip;
        o.merge_gaps = v.merge_gaps;
        o
    }

    fn score(&mut self, row: &mut Row, phases: &[Vec<Plane>; 3], field: Option<FieldError>) -> Result<(), BenchError> {
        let v = &row.variant;
        let recon = scores::reconstruct(&self.prop, &self.optics, phases, &self.distances)?;
        let reference = self.reference_recon(v.scene, v.frames)?;
        if v.method != Method::Reference {
            row.psnr_vs_f64_db = scores::stack_psnr(&recon, &reference, false)?;
        }
        row.psnr_vs_target_db = scores::stack_psnr(&recon, &self.scene(v.scene)?.targets, true)?;
        if let Some(f) = field {
            row.rel_l2_field = Some(f.rel_l2);
            row.phase_rms_rad = Some(f.phase_rms_rad);
        }
        Ok(())
    }

    fn engine_row(&mut self, row: &mut Row) -> Result<(), BenchError> {
        let v = row.variant.clone();
        let o = self.engine_options(&v, v.frames);
        let (reps, budget) = (self.options.reps, self.options.rep_budget_s);
        let scene = self.scene(v.scene)?;
        let (phases, field0) = match v.hop {
            Hop::Full => {
                let hidden = ProgressBar::hidden();
                let (times, (set, report)) =
                    timed(reps, budget, || Ok(core_holograms(&scene.mpi, &self.optics, &o, &hidden)?))?;
                row.seconds_per_rgb_frame = Some(min(&times) / v.frames as f64);
                row.reps = times.len() as u32;
                row.saturated = Some(report.saturated);
                let w = report.work;
                let all = (w.step_done + w.step_skipped).max(1);
                row.steps_skipped = Some(w.step_skipped as f64 / all as f64);
                let phases = Colour::ALL.map(|c| set.phases(c).map(<[Plane]>::to_vec).unwrap_or_default());
                let one = pieces::frames(&scene.mpi, &self.optics, &self.engine_options(&v, 1), Hop::Full)?;
                // The rebuilt frame must be the engine's frame: same phases to f32 rounding of `phase_of`.
                let worst = one
                    .iter()
                    .zip(&phases)
                    .flat_map(|(a, b)| a.phases[0].data().iter().zip(b[0].data()))
                    .map(|(a, b)| crate::metrics::wrap_phase(a - b).abs())
                    .fold(0.0f64, f64::max);
                if worst > 1e-3 {
                    row.note = format!("field rebuilt from engine pieces differs from the engine by {worst:.2e} rad");
                }
                (phases, one.into_iter().map(|c| c.field0).collect::<Vec<_>>())
            }
            Hop::Tiled(_) => {
                let (times, out) = timed(reps, budget, || pieces::frames(&scene.mpi, &self.optics, &o, v.hop))?;
                row.seconds_per_rgb_frame = Some(min(&times) / v.frames as f64);
                row.reps = times.len() as u32;
                row.note = "timed as engine pieces (front_field + tiled hop), not core_holograms".into();
                let mut phases: [Vec<Plane>; 3] = Default::default();
                let mut fields = Vec::new();
                for (c, out) in Colour::ALL.iter().zip(out) {
                    phases[c.index()] = out.phases;
                    fields.push(out.field0);
                }
                (phases, fields)
            }
        };
        let fe = scores::field_error(&field0, &self.scene(v.scene)?.reference.fields)?;
        self.score(row, &phases, Some(fe))?;
        if v.group == "default" {
            self.default_start = Some((first_frames(&phases, 1), row.seconds_per_rgb_frame.unwrap_or(0.0)));
        }
        Ok(())
    }

    fn baseline_row(&mut self, row: &mut Row) -> Result<(), BenchError> {
        let v = row.variant.clone();
        let scene = self.scene(v.scene)?;
        let (w, h) = (self.optics.width() as usize, self.optics.height() as usize);
        let mid = self.distances.len() / 2;
        let start = Instant::now();
        let mut phases: [Vec<Plane>; 3] = Default::default();
        let mut extra = 0.0;
        match v.method {
            Method::Reference => {
                row.seconds_per_rgb_frame = Some(scene.reference.seconds_per_frame);
                row.reps = 1;
                row.note = "the yardstick: its own field and reconstruction are the references".into();
                phases = first_frames(&scene.reference.phases, v.frames);
            }
            Method::GerchbergSaxton { iterations } => {
                let mut rng = SplitMix64::new(self.options.seed ^ 0x6753);
                let start_phase = Plane::from_fn(w, h, |_, _| rng.range(0.0, std::f64::consts::TAU));
                let out: Vec<Result<Plane, baseline::BaselineError>> = Colour::ALL
                    .par_iter()
                    .map(|&c| {
                        let t = &scene.targets[mid][c.index()];
                        let z = self.distances[mid];
                        baseline::gerchberg_saxton(&self.prop, &self.optics, c, z, t, &start_phase, iterations)
                    })
                    .collect();
                for (c, p) in Colour::ALL.iter().zip(out) {
                    phases[c.index()] = vec![p?];
                }
                row.note = format!("{iterations} rounds towards the middle plane's target, random start");
            }
            Method::Adam { iterations } => {
                let (start_phases, t0) = self
                    .default_start
                    .clone()
                    .ok_or_else(|| BenchError::Plan("Adam starts from the default row, which has not run".into()))?;
                extra = t0;
                let out: Vec<Result<Plane, baseline::BaselineError>> = Colour::ALL
                    .par_iter()
                    .map(|&c| {
                        let targets: Vec<Plane> = scene.targets.iter().map(|t| t[c.index()].clone()).collect();
                        let s = &start_phases[c.index()][0];
                        let loss = FocalLoss::new(&self.prop, &self.optics, c, &self.distances, &targets, s)?;
                        Ok(baseline::adam(&self.prop, &loss, s, &AdamParams::new(iterations))?.0)
                    })
                    .collect();
                for (c, p) in Colour::ALL.iter().zip(out) {
                    phases[c.index()] = vec![p?];
                }
                row.note = format!(
                    "{iterations} steps of 0.05 rad on the loss over the scored planes, from the default row's \
                     pattern (its time included)"
                );
            }
            Method::Engine => return Err(BenchError::Plan("an engine row is not a baseline".into())),
        }
        if v.method != Method::Reference {
            row.seconds_per_rgb_frame = Some(start.elapsed().as_secs_f64() + extra);
            row.reps = 1;
        }
        self.score(row, &phases, None)
    }
}

fn scene_mpi(s: SceneChoice, seed: u64, optics: &Optics) -> Result<Mpi, BenchError> {
    let p = SceneParams::for_optics(seed, optics);
    Ok(match s {
        SceneChoice::Dense => pillars::pillars(&p, optics).context("the dense scene")?,
        SceneChoice::Sparse => sparse::sparse(&p, optics).context("the sparse scene")?,
    })
}

/// Runs every row of `options.plan` on `base` optics resized to the options' frame; `progress` advances
/// once per scene prepared and once per row, and `log` gets one line per finished step (for a log file,
/// where a progress bar does not show).
pub fn run(
    base: &Optics,
    options: &BenchOptions,
    progress: &ProgressBar,
    log: &dyn Fn(&str),
) -> Result<BenchResult, BenchError> {
    let started = Instant::now();
    let optics = OpticsParams { width: options.width, height: options.height, ..*base.params() }
        .validate()
        .context("the optics at the bench size")?;
    let n = optics.layer_count();
    let planes = vec![0, n / 2, n - 1];
    let distances = planes.iter().map(|&i| optics.layer(i).map(|l| l.distance_m)).collect::<Option<Vec<_>>>();
    let distances = distances.ok_or_else(|| BenchError::Plan("optics without layers".into()))?;
    let mut wanted: Vec<(SceneChoice, u32)> = Vec::new();
    for v in &options.plan {
        match wanted.iter_mut().find(|(s, _)| *s == v.scene) {
            Some(w) => w.1 = w.1.max(v.frames),
            None => wanted.push((v.scene, v.frames)),
        }
    }
    progress.set_length((wanted.len() + options.plan.len()) as u64);
    let mut ctx =
        Ctx { optics, distances, prop: AsmPropagator::new(), options, scenes: HashMap::new(), default_start: None };
    for (s, frames) in wanted {
        progress.set_message(format!("f64 reference, {} x{frames}", s.name()));
        let mpi = scene_mpi(s, options.seed, &optics)?;
        let targets = ctx
            .distances
            .iter()
            .map(|&z| target_plane(&mpi, &optics, z, DEFAULT_PUPIL_FRACTION))
            .collect::<Result<Vec<_>, _>>()
            .context("the target focal stack")?;
        let reference = reference(&ctx.prop, &mpi, &optics, options.seed, frames)?;
        log(&format!(
            "f64 reference, {} scene, {frames} frame(s): {:.2} s per RGB frame",
            s.name(),
            reference.seconds_per_frame
        ));
        ctx.scenes.insert(s, Scene { mpi, targets, reference });
        progress.inc(1);
    }
    let mut rows = Vec::with_capacity(options.plan.len());
    for (id, v) in options.plan.iter().enumerate() {
        progress.set_message(v.label());
        let mut row = Row {
            id: id + 1,
            variant: v.clone(),
            label: v.label(),
            seconds_per_rgb_frame: None,
            reps: 0,
            rel_l2_field: None,
            phase_rms_rad: None,
            psnr_vs_f64_db: None,
            psnr_vs_target_db: None,
            saturated: None,
            steps_skipped: None,
            pareto_field: false,
            pareto_target: false,
            note: String::new(),
        };
        let r = if v.method == Method::Engine { ctx.engine_row(&mut row) } else { ctx.baseline_row(&mut row) };
        if let Err(e) = r {
            row.note = format!("failed: {e:#}");
        }
        log(&format!(
            "#{} {}: {} s/frame, rel L2 {}, PSNR vs target {} dB {}",
            row.id,
            row.label,
            row.seconds_per_rgb_frame.map_or("-".into(), |v| format!("{v:.3}")),
            row.rel_l2_field.map_or("-".into(), |v| format!("{v:.4}")),
            row.psnr_vs_target_db.map_or("-".into(), |v| format!("{v:.2}")),
            row.note
        ));
        rows.push(row);
        progress.inc(1);
    }
    super::pareto::mark(&mut rows);
    Ok(BenchResult {
        width: optics.width(),
        height: optics.height(),
        layers: n,
        planes,
        seed: options.seed,
        rows,
        seconds_total: started.elapsed().as_secs_f64(),
    })
}
