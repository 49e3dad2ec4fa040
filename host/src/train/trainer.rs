//! The training loop: samples, Adam steps over one sample and a random subset of focal planes per step,
//! validation at every plane of held-out samples, checkpoints, resume, export.

use std::path::{Path, PathBuf};
use std::time::Instant;

use crate::budget::{self, Estimate};
use indicatif::ProgressBar;
use rph_core::lae::{LaeBinding, Storage, optics_fingerprint};
use rph_core::optics::{Colour, Optics};
use rph_core::phase::{Period, RandomPhase};
use serde::{Deserialize, Serialize};

use super::TrainError;
use super::adam::{Adam, AdamConfig};
use super::checkpoint::{self, ColourState, GainState, LogPoint, Meta};
use super::data::{self, Scene};
use super::error::refuse_unless;
use super::export::{self, Shape};
use super::gain::GainGrid;
use super::maps::{self, ErrorSplit, Tile};
use super::model::{ColourModel, Params, default_kernels};
use super::periodic;
use super::regions::Regions;
use super::schedule::{Decay, Schedule};
use super::step::evaluate;
use crate::failed::Context;
use crate::metrics::periodicity::harmonic_excess_db;
use crate::metrics::psnr::psnr_least_squares;
use crate::rng::SplitMix64;

/// 2D (one opaque layer, one focal plane) or 3D (the optics' layers and one focal plane per layer).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum Mode {
    /// One layer, one focal plane.
    #[value(name = "2d", alias = "2D")]
    TwoD,
    /// Every layer of the optics.
    #[value(name = "3d", alias = "3D")]
    ThreeD,
}

/// Where training samples come from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum Sampling {
    /// A new `random` scene every step (seed `first + (step - 1) mod count`): no scene is seen twice within
    /// `count` steps, so the per-pixel parameters cannot fit one scene's speckle.
    Fresh,
    /// The `count` scenes prepared once and drawn at random (a `--images` folder is always a pool).
    #[default]
    Pool,
}

fn one() -> f64 {
    1.0
}

/// The most time-multiplexed frames trained jointly (the frames' encoders are trained together).
pub const MAX_TRAIN_FRAMES: u32 = 1024;

/// Everything that defines a run (stored in checkpoints; a resume must match it except `steps`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Settings {
    /// 2D or 3D.
    pub mode: Mode,
    /// Frame width.
    pub width: u32,
    /// Frame height.
    pub height: u32,
    /// Layers (1 in 2D).
    pub layers: u32,
    /// Time-multiplexed frames T.
    pub frames: u32,
    /// Seed of the random phases (the LAE only works with these phases).
    pub seed: u64,
    /// Trained colours (channel indices).
    pub colours: Vec<usize>,
    /// Adam learning rate.
    pub lr: f64,
    /// Focal planes sampled per step (3D; all in 2D).
    pub planes_per_step: usize,
    /// First training scene seed and count.
    pub train_seeds: (u64, u64),
    /// First validation scene seed and count (disjoint from training).
    pub val_seeds: (u64, u64),
    /// Folder of user images (2D), instead of `random` scenes for training.
    pub images: Option<PathBuf>,
    /// Steps between checkpoints.
    pub checkpoint_every: u64,
    /// Steps between validations.
    pub validate_every: u64,
    /// Fresh scenes per step or a fixed pool.
    #[serde(default)]
    pub sampling: Sampling,
    /// Linear warm-up steps of the learning rate.
    #[serde(default)]
    pub warmup: u64,
    /// Decay of the learning rate after the warm-up.
    #[serde(default)]
    pub decay: Decay,
    /// The step at which the cosine reaches its floor (the planned length; a resume keeps the checkpoint's).
    #[serde(default)]
    pub schedule_steps: u64,
    /// The cosine's floor as a fraction of `lr`.
    #[serde(default)]
    pub lr_final: f64,
    /// The bias's learning rate as a multiple of `lr`.
    #[serde(default = "one")]
    pub lr_bias_scale: f64,
    /// Decoupled weight decay towards the identity (s = 1, b = 0), per unit learning rate.
    #[serde(default)]
    pub weight_decay: f64,
    /// Decay of the exponential moving average of the parameters (0: off). Validation and export use the
    /// average: it smooths the step-to-step jitter that one scene's gradient gives Adam's steps.
    #[serde(default)]
    pub average: f64,
    /// Shape-count multiplier of fresh training scenes (validation scenes are always the plain `random`).
    #[serde(default = "one")]
    pub train_density: f64,
    /// Tile-periodic phases and a tile-shared encoder (`periodic`): the period (columns, rows); `None`:
    /// per-pixel phases and parameters.
    #[serde(default)]
    pub period: Option<(u32, u32)>,
    /// Edge gain maps (`super::gain`) on the tile-shared cell: nodes (columns, rows) per (layer, frame);
    /// `None`: none (gain 1). Needs a period.
    #[serde(default)]
    pub edge_map: Option<(u32, u32)>,
    /// The LAE file the run started from (`--init`, `super::init`) instead of the identity; `None`: the
    /// identity.
    #[serde(default)]
    pub init: Option<PathBuf>,
}

impl Settings {
    /// The phases' period, if any.
    pub fn phase_period(&self) -> Option<Period> {
        self.period.and_then(|(x, y)| Period::new(x, y))
    }

    /// The trained colours.
    pub fn colour_list(&self) -> Vec<Colour> {
        self.colours.iter().filter_map(|&c| Colour::from_index(c)).collect()
    }

    /// Refuses settings that cannot run (the message names the flag).
    pub fn check(&self) -> Result<(), TrainError> {
        refuse_unless!(
            (1..=MAX_TRAIN_FRAMES).contains(&self.frames),
            "--frames {}: expected 1..={MAX_TRAIN_FRAMES}",
            self.frames
        );
        refuse_unless!(
            (1..=rph_core::optics::MAX_LAYERS).contains(&self.layers),
            "--layers {}: expected 1..={}",
            self.layers,
            rph_core::optics::MAX_LAYERS
        );
        for (flag, side) in [("width", self.width), ("height", self.height)] {
            refuse_unless!(
                (1..=rph_core::optics::MAX_SIDE).contains(&side),
                "--resolution {}x{}: {flag} {side}, expected 1..={}",
                self.width,
                self.height,
                rph_core::optics::MAX_SIDE
            );
        }
        if let Some((px, py)) = self.period {
            refuse_unless!(
                (1..=self.width).contains(&px) && (1..=self.height).contains(&py),
                "--period {px}x{py}: expected 1..={} columns and 1..={} rows (the --resolution)",
                self.width,
                self.height
            );
        }
        if let Some((c, r)) = self.edge_map {
            refuse_unless!(
                self.period.is_some(),
                "--edge-map {c}x{r}: expected --period too (the map multiplies the tile-shared cell)"
            );
            refuse_unless!(
                (2..=self.width).contains(&c) && (2..=self.height).contains(&r),
                "--edge-map {c}x{r}: expected 2..={} columns and 2..={} rows of nodes (the --resolution)",
                self.width,
                self.height
            );
        }
        refuse_unless!(!self.colours.is_empty() && self.colours.iter().all(|&c| c < 3), "--colours: expected r, g, b");
        refuse_unless!(self.lr > 0.0 && self.lr.is_finite(), "--lr {}: expected a positive number", self.lr);
        refuse_unless!(self.planes_per_step >= 1, "--planes-per-step 0: expected at least 1");
        refuse_unless!(
            self.lr_final.is_finite() && self.average.is_finite() && self.weight_decay.is_finite(),
            "--lr-final, --average and --weight-decay: expected finite numbers"
        );
        // Parameters, Adam's two moments, their gradients and an average (8 bytes each, s and b), and
        // the forward model's saved fields (complex f64) per pixel, layer, frame and colour; with an edge
        // map also the product the model sees (s and b).
        let per_sample = 2 * 8 * 5 + 32 + if self.edge_map.is_some() { 2 * 8 } else { 0 };
        let (l, t, c) = (self.layers as u64, self.frames as u64, self.colours.len() as u64);
        let need = Estimate::of(per_sample, &[l, t, c, self.width as u64, self.height as u64]);
        budget::check(need, "training these encoders", "--resolution, --layers, --frames or --colours")?;
        let (a, n) = self.train_seeds;
        let (b, m) = self.val_seeds;
        refuse_unless!(n >= 1 && m >= 1, "expected at least one training and one validation scene");
        if a < b.saturating_add(m) && b < a.saturating_add(n) {
            return Err(TrainError::Setting(format!(
                "training seeds {a}..{} and validation seeds {b}..{} overlap",
                a + n,
                b + m
            )));
        }
        refuse_unless!(self.checkpoint_every >= 1 && self.validate_every >= 1, "intervals must be >= 1 step");
        refuse_unless!(
            (0.0..=1.0).contains(&self.lr_final),
            "--lr-final {}: expected a fraction of --lr in [0, 1]",
            self.lr_final
        );
        refuse_unless!(
            self.lr_bias_scale > 0.0 && self.lr_bias_scale.is_finite(),
            "--lr-bias-scale {}: expected a positive number",
            self.lr_bias_scale
        );
        refuse_unless!(
            (0.0..1.0).contains(&self.average),
            "--average {}: expected a decay in [0, 1) (0 = off, 0.99 = about the last 100 steps)",
            self.average
        );
        refuse_unless!(
            self.train_density.is_finite() && (0.05..=64.0).contains(&self.train_density),
            "--train-density {}: expected a shape-count multiplier in [0.05, 64]",
            self.train_density
        );
        refuse_unless!(
            self.weight_decay >= 0.0 && self.weight_decay * self.lr < 1.0,
            "--weight-decay {}: expected >= 0 with weight-decay x lr < 1 (otherwise one step overshoots the identity)",
            self.weight_decay
        );
        Ok(())
    }

    /// The learning-rate schedule.
    pub fn schedule(&self) -> Schedule {
        Schedule {
            peak: self.lr,
            warmup: self.warmup,
            decay: self.decay,
            total: self.schedule_steps,
            final_fraction: self.lr_final,
        }
    }
}

/// The optics a run trains for: `base` at the run's resolution and layer count (2D: one layer at the
/// base's nearest layer distance).
pub fn run_optics(base: &Optics, s: &Settings) -> Result<Optics, TrainError> {
    let mut p = *base.params();
    p.width = s.width;
    p.height = s.height;
    match s.mode {
        Mode::TwoD => {
            p.layers = Some(1);
            p.far_layer_m = p.near_layer_m;
            p.diopter_min = p.diopter_max;
        }
        Mode::ThreeD => p.layers = Some(s.layers),
    }
    p.validate().map_err(|e| {
        // Size and layer count come from this command's flags, the rest from the --config file.
        let flag = match e.field {
            rph_core::optics::Field::Width | rph_core::optics::Field::Height => Some("--resolution"),
            rph_core::optics::Field::Layers => Some("--layers"),
            _ => None,
        };
        match flag {
            Some(flag) => TrainError::Setting(e.to_string().replacen(e.field.name(), flag, 1)),
            None => TrainError::Setting(format!(
                "the optics configuration at {}x{}, {} layers: {e}",
                s.width, s.height, s.layers
            )),
        }
    })
}

/// Per-plane validation PSNR (dB, linear intensity, least-squares scale, peak 1), averaged over samples and
/// colours; and the same over the frame's interior and its edge zone alone ([`super::regions`]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Validation {
    /// Mean over planes.
    pub mean_db: f64,
    /// Per plane.
    pub per_plane_db: Vec<f64>,
    /// Mean over planes of the PSNR over the interior (its own least-squares scale); `None` when the
    /// frame has no interior (every pixel within the long hop's spread of an edge).
    #[serde(default)]
    pub interior_db: Option<f64>,
    /// The same over the edge zone.
    #[serde(default)]
    pub edge_db: Option<f64>,
}

/// A prepared run.
pub struct Trainer {
    /// The settings.
    pub settings: Settings,
    /// The optics of the run.
    pub optics: Optics,
    models: Vec<ColourModel<f32>>,
    train: Vec<Scene>,
    val: Vec<Scene>,
    /// Parameters and Adam state per colour.
    pub states: Vec<ColourState>,
    /// Steps done.
    pub step: u64,
    /// History.
    pub history: Vec<LogPoint>,
    /// Validation of plain amplitude discard (computed once, kept in checkpoints).
    pub baseline: Option<Validation>,
    /// Validation of the parameters a run started from with `--init` (computed once, kept in checkpoints).
    pub start: Option<Validation>,
    /// Where pixels lie between the edge gain maps' nodes (`--edge-map`).
    gain_grid: Option<GainGrid>,
}

impl Trainer {
    /// Builds the models and samples; starts from the identity.
    pub fn new(base: &Optics, settings: Settings) -> Result<Trainer, TrainError> {
        settings.check()?;
        let optics = run_optics(base, &settings)?;
        let colours = settings.colour_list();
        let planes_m: Vec<f64> = optics.layers().map(|l| l.distance_m).collect();
        let phases = RandomPhase::with_period(settings.seed, settings.phase_period());
        let models = colours
            .iter()
            .map(|&c| {
                let k = default_kernels(&optics, c)?;
                ColourModel::new(&optics, c, settings.frames as usize, phases, &k, &planes_m)
            })
            .collect::<Result<Vec<_>, TrainError>>()?;
        let seeds = |(a, n): (u64, u64)| (a..a + n).collect::<Vec<u64>>();
        let pool = settings.sampling == Sampling::Pool;
        let train_seeds = if pool { seeds(settings.train_seeds) } else { Vec::new() };
        let (train, val) = match settings.mode {
            Mode::ThreeD => (
                data::random_scenes(&optics, &colours, &train_seeds, &planes_m)?,
                data::random_scenes(&optics, &colours, &seeds(settings.val_seeds), &planes_m)?,
            ),
            Mode::TwoD => {
                let val = data::random_images(&optics, &colours, &seeds(settings.val_seeds))?;
                let train = match &settings.images {
                    Some(dir) => data::folder_images(dir, &optics, &colours)?,
                    None => data::random_images(&optics, &colours, &train_seeds)?,
                };
                (train, val)
            }
        };
        let n = models.first().map_or(0, |m| m.layers * m.frames * m.pixels());
        let gain_grid =
            settings.edge_map.map(|nodes| GainGrid::new(settings.width as usize, settings.height as usize, nodes));
        let averaged = settings.average > 0.0;
        let states = models
            .iter()
            .map(|m| ColourState {
                params: Params::identity(m.layers, m.frames, m.pixels()),
                adam_s: Adam::new(n),
                adam_b: Adam::new(n),
                average: averaged.then(|| Params::identity(m.layers, m.frames, m.pixels())),
                gain: gain_grid.as_ref().map(|g| {
                    let k = m.layers * m.frames * g.nodes();
                    GainState { maps: vec![1.0; k], adam: Adam::new(k), average: averaged.then(|| vec![1.0; k]) }
                }),
            })
            .collect();
        Ok(Trainer {
            settings,
            optics,
            models,
            train,
            val,
            states,
            step: 0,
            history: Vec::new(),
            baseline: None,
            start: None,
            gain_grid,
        })
    }

    /// The parameter shape.
    pub fn shape(&self) -> Shape {
        Shape {
            layers: self.optics.layer_count() as usize,
            frames: self.settings.frames as usize,
            w: self.settings.width as usize,
            h: self.settings.height as usize,
        }
    }

    /// The FFT grid of each trained colour's model.
    pub fn grids(&self) -> Vec<(usize, usize)> {
        self.models.iter().map(|m| m.grid()).collect()
    }

    /// Parameters per colour (s and b).
    pub fn parameter_count(&self) -> usize {
        let all: usize = self.states.iter().map(|s| s.params.s.len() + s.params.b.len()).sum();
        let maps: usize = self.states.iter().filter_map(|s| s.gain.as_ref()).map(|g| g.maps.len()).sum();
        // Tied copies are one parameter: a cell of P_x P_y per frame's W H.
        maps + match self.settings.phase_period() {
            Some(p) => {
                all / (self.settings.width as usize * self.settings.height as usize) * p.x() as usize * p.y() as usize
            }
            None => all,
        }
    }

    /// The fresh training scene of the coming step (`None` with a pool).
    fn fresh_sample(&self) -> Result<Option<Scene>, TrainError> {
        if !self.train.is_empty() {
            return Ok(None);
        }
        let (first, count) = self.settings.train_seeds;
        let seed = first + self.step % count.max(1);
        let colours = self.settings.colour_list();
        let scene = match self.settings.mode {
            Mode::ThreeD => {
                let planes = &self.models[0].planes_m;
                data::random_scene_dense(&self.optics, &colours, seed, planes, self.settings.train_density)?
            }
            Mode::TwoD => data::random_image_dense(&self.optics, &colours, seed, self.settings.train_density)?,
        };
        Ok(Some(scene))
    }

    /// One Adam step on one training sample (fresh, or drawn from the pool) and a random plane subset;
    /// returns the loss.
    pub fn step_once(&mut self) -> Result<f64, TrainError> {
        let mut rng = SplitMix64::new(self.settings.seed ^ crate::rng::mix64(self.step.wrapping_add(1)));
        let fresh = self.fresh_sample()?;
        let sample = match &fresh {
            Some(scene) => scene,
            None => &self.train[rng.below(self.train.len())],
        };
        let planes_all = self.models[0].planes_m.len();
        let k = self.settings.planes_per_step.min(planes_all);
        let mut planes: Vec<usize> = (0..planes_all).collect();
        for i in 0..k {
            let j = i + rng.below(planes_all - i);
            planes.swap(i, j);
        }
        planes.truncate(k);
        planes.sort_unstable();
        self.step += 1;
        let lr = self.settings.schedule().rate(self.step);
        let cfg_s = AdamConfig { lr, decay: self.settings.weight_decay, ..AdamConfig::default() };
        let cfg_b = AdamConfig { lr: lr * self.settings.lr_bias_scale, ..cfg_s };
        let mut loss = 0.0;
        for (ci, model) in self.models.iter().enumerate() {
            let st = &mut self.states[ci];
            let (mut e, gain_grad) = match (&self.gain_grid, &st.gain) {
                (Some(grid), Some(g)) => {
                    let mut e = evaluate(model, &sample[ci], &grid.apply(&g.maps, &st.params), &planes);
                    let grad = grid.backward(&g.maps, &st.params, &mut e.gs, &mut e.gb);
                    (e, Some(grad))
                }
                _ => (evaluate(model, &sample[ci], &st.params, &planes), None),
            };
            if let (Some(g), Some(grad)) = (st.gain.as_mut(), gain_grad) {
                g.adam.update(&mut g.maps, &grad, self.step, &cfg_s, 1.0);
                if let Some(avg) = g.average.as_mut() {
                    super::model::follow(avg, &g.maps, average_weight(self.settings.average, self.step));
                }
            }
            if let Some(p) = self.settings.phase_period() {
                let (w, h) = (self.settings.width as usize, self.settings.height as usize);
                periodic::tie(&mut e.gs, w, h, p);
                periodic::tie(&mut e.gb, w, h, p);
            }
            st.adam_s.update(&mut st.params.s, &e.gs, self.step, &cfg_s, 1.0);
            st.adam_b.update(&mut st.params.b, &e.gb, self.step, &cfg_b, 0.0);
            if let Some(avg) = st.average.as_mut() {
                avg.follow(&st.params, average_weight(self.settings.average, self.step));
            }
            loss += e.loss / self.models.len() as f64;
        }
        Ok(loss)
    }

    /// Validation PSNR of `params` (one per colour) at every plane.
    pub fn validate(&self, params: &[Params]) -> Result<Validation, TrainError> {
        let planes: Vec<usize> = (0..self.models[0].planes_m.len()).collect();
        let (w, h) = (self.settings.width as usize, self.settings.height as usize);
        let regions: Vec<Regions> = self
            .settings
            .colour_list()
            .iter()
            .map(|&c| Regions::new(w, h, self.optics.long_hop_padding_px(c) as usize))
            .collect();
        let mut sum = vec![0.0; planes.len()];
        let (mut count, mut region_sum, mut region_n) = (0.0, [0.0; 2], [0.0; 2]);
        for scene in &self.val {
            for (ci, model) in self.models.iter().enumerate() {
                let stack = model.focal_stack(&scene[ci], &params[ci], &planes);
                for (j, i) in stack.into_iter().enumerate() {
                    for (k, db) in regions[ci].psnr(&i, &scene[ci].targets[j])?.into_iter().enumerate() {
                        if let Some(db) = db {
                            (region_sum[k], region_n[k]) = (region_sum[k] + db, region_n[k] + 1.0);
                        }
                    }
                    let recon = maps::plane(w, h, i)?;
                    let target = maps::plane(w, h, scene[ci].targets[j].clone())?;
                    let p = psnr_least_squares(&recon, &target, 1.0).context("validation PSNR")?;
                    sum[j] += p.db.min(100.0);
                }
                count += 1.0;
            }
        }
        let per_plane_db: Vec<f64> = sum.iter().map(|s| s / count).collect();
        let mean = |k: usize| (region_n[k] > 0.0).then(|| region_sum[k] / region_n[k]);
        Ok(Validation {
            mean_db: per_plane_db.iter().sum::<f64>() / per_plane_db.len() as f64,
            per_plane_db,
            interior_db: mean(0),
            edge_db: mean(1),
        })
    }

    /// The mean smooth / fine error split (`maps::split_error`) over validation scenes, planes and colours.
    pub fn error_split(&self, params: &[Params]) -> ErrorSplit {
        let planes: Vec<usize> = (0..self.models[0].planes_m.len()).collect();
        let (w, h) = (self.settings.width as usize, self.settings.height as usize);
        let (mut t, mut sm, mut f, mut n) = (0.0, 0.0, 0.0, 0.0);
        for scene in &self.val {
            for (ci, model) in self.models.iter().enumerate() {
                for (j, i) in model.focal_stack(&scene[ci], &params[ci], &planes).iter().enumerate() {
                    let e = maps::split_error(i, &scene[ci].targets[j], w, h);
                    (t, sm, f, n) = (t + e.total_db, sm + e.smooth_db, f + e.fine_db, n + 1.0);
                }
            }
        }
        ErrorSplit { total_db: t / n, smooth_db: sm / n, fine_db: f / n }
    }

    /// With a phase period: the mean over validation scenes, planes and colours of the harmonic excess of
    /// the error (`metrics::periodicity::harmonic_excess_db`: its power at the period's harmonics over
    /// the power half-way between them, 0 dB when nothing repeats), after the least-squares scale, at
    /// T = the run's frames; `None` without a period or with fewer than two periods across the frame.
    pub fn harmonic_excess(&self, params: &[Params]) -> Result<Option<f64>, TrainError> {
        let (w, h) = (self.settings.width as usize, self.settings.height as usize);
        let Some(p) = self.settings.phase_period() else { return Ok(None) };
        let (px, py) = (p.x() as usize, p.y() as usize);
        if w / px < 2 || h / py < 2 {
            return Ok(None);
        }
        let planes: Vec<usize> = (0..self.models[0].planes_m.len()).collect();
        let (mut sum, mut n) = (0.0, 0.0f64);
        for scene in &self.val {
            for (ci, model) in self.models.iter().enumerate() {
                for (j, i) in model.focal_stack(&scene[ci], &params[ci], &planes).iter().enumerate() {
                    let e = maps::plane(w, h, maps::scaled_error(i, &scene[ci].targets[j]))?;
                    sum += harmonic_excess_db(&e, (px, py)).context("the harmonic excess")?;
                    n += 1.0;
                }
            }
        }
        Ok(Some(sum / n.max(1.0)))
    }

    /// Mean PSNR (dB) over validation scenes, planes and colours of each target blurred by the SLM
    /// aperture's intensity PSF (`maps::incoherent_blur`): the level that averaging random-phase frames
    /// approaches without discard error, a resolution limit of the frame size.
    pub fn incoherent_limit(&self) -> Result<f64, TrainError> {
        let (w, h) = (self.settings.width as usize, self.settings.height as usize);
        let colours = self.settings.colour_list();
        let (mut sum, mut n) = (0.0, 0.0f64);
        for scene in &self.val {
            for (ci, &c) in colours.iter().enumerate() {
                let lambda = self.optics.wavelength(c);
                for (j, &z) in self.models[ci].planes_m.iter().enumerate() {
                    let kx = maps::aperture_psf(w, self.optics.pitch(), lambda, z, 24);
                    let ky = maps::aperture_psf(h, self.optics.pitch(), lambda, z, 24);
                    let t = &scene[ci].targets[j];
                    let blurred = maps::plane(w, h, maps::incoherent_blur(t, w, h, &kx, &ky))?;
                    let p = psnr_least_squares(&blurred, &maps::plane(w, h, t.clone())?, 1.0)
                        .context("the incoherent limit's PSNR")?;
                    (sum, n) = (sum + p.db.min(100.0), n + 1.0);
                }
            }
        }
        Ok(sum / n.max(1.0))
    }

    /// `maps.png` in `dir`: for the first validation scene, first trained colour and nearest focal plane,
    /// row 1 target, amplitude discard, LAE (each after its least-squares scale, same grey range) and
    /// row 2 |error| of both (same range), `s` and `b` of the nearest layer, frame 0.
    pub fn write_maps(&self, params: &[Params], dir: &Path) -> Result<(), TrainError> {
        let (w, h) = (self.settings.width as usize, self.settings.height as usize);
        let (Some(scene), Some(model)) = (self.val.first(), self.models.first()) else { return Ok(()) };
        let j = model.planes_m.len() - 1;
        let target = &scene[0].targets[j];
        let recon = |p: &Params| -> Vec<f64> {
            let i = model.focal_stack(&scene[0], p, &[j]).remove(0);
            let e = maps::scaled_error(&i, target);
            e.iter().zip(target).map(|(e, t)| e + t).collect()
        };
        let (base, lae) = (recon(&self.identity()[0]), recon(&params[0]));
        let err = |r: &[f64]| -> Vec<f64> { r.iter().zip(target).map(|(a, b)| (a - b).abs()).collect() };
        let (eb, el) = (err(&base), err(&lae));
        let (_, hi) = maps::robust_range(target);
        let (_, ehi) = maps::robust_range(&eb);
        let l = model.layers - 1;
        let o = (l * model.frames) * w * h;
        let (sv, bv) = (&params[0].s[o..o + w * h], &params[0].b[o..o + w * h]);
        let (slo, shi) = maps::robust_range(sv);
        let (blo, bhi) = maps::robust_range(bv);
        let tiles = [
            Tile { values: target, lo: 0.0, hi },
            Tile { values: &base, lo: 0.0, hi },
            Tile { values: &lae, lo: 0.0, hi },
            Tile { values: &eb, lo: 0.0, hi: ehi },
            Tile { values: &el, lo: 0.0, hi: ehi },
            Tile { values: sv, lo: slo, hi: shi },
            Tile { values: bv, lo: blo, hi: bhi },
        ];
        maps::write_sheet(&dir.join("maps.png"), &tiles, w, h, 3)?;
        let note = format!(
            "maps.png: scene {} plane {j}, colour {}; row 1 target, amplitude discard, LAE (grey 0..{hi:.4}); \
             row 2 |error| AD, |error| LAE (0..{ehi:.4}), s of layer {l} frame 0 ({slo:.3}..{shi:.3}); \
             row 3 b of layer {l} frame 0 ({blo:.3}..{bhi:.3})\n",
            self.settings.val_seeds.0, self.settings.colours[0]
        );
        crate::io::atomic::write_file(&dir.join("maps.txt"), note.as_bytes()).context("writing maps.txt")?;
        Ok(())
    }

    /// The per-pixel parameters per colour that validation uses (the cell times the edge gain map when
    /// trained): the moving average when kept, otherwise the current ones.
    pub fn params(&self) -> Vec<Params> {
        let (cells, maps) = self.factors();
        match (&self.gain_grid, maps) {
            (Some(grid), Some(maps)) => cells.iter().zip(&maps).map(|(c, m)| grid.apply(m, c)).collect(),
            _ => cells,
        }
    }

    /// What the export writes: per colour the tied full-frame cell parameters and, with `--edge-map`,
    /// the gain maps (each the moving average when kept).
    pub fn factors(&self) -> (Vec<Params>, Option<Vec<Vec<f64>>>) {
        let cells = self.states.iter().map(|s| s.average.as_ref().unwrap_or(&s.params).clone()).collect();
        let maps = self.gain_grid.as_ref().map(|_| {
            self.states
                .iter()
                .filter_map(|s| s.gain.as_ref())
                .map(|g| g.average.as_ref().unwrap_or(&g.maps).clone())
                .collect()
        });
        (cells, maps)
    }

    /// Identity parameters (plain amplitude discard with the same phases).
    pub fn identity(&self) -> Vec<Params> {
        self.models.iter().map(|m| Params::identity(m.layers, m.frames, m.pixels())).collect()
    }

    fn meta(&self) -> Result<Meta, TrainError> {
        Ok(Meta {
            settings: serde_json::to_value(&self.settings).context("encoding the settings")?,
            step: self.step,
            history: self.history.clone(),
            len: self.states.first().map_or(0, |s| s.params.s.len()),
            colours: self.states.len(),
            baseline: self.baseline.clone(),
            start: self.start.clone(),
            averaged: self.states.iter().all(|s| s.average.is_some()) && !self.states.is_empty(),
            gain_len: self.states.first().and_then(|s| s.gain.as_ref()).map_or(0, |g| g.maps.len()),
        })
    }

    /// Saves a checkpoint.
    pub fn save(&self, path: &Path) -> Result<(), TrainError> {
        checkpoint::save(path, &self.meta()?, &self.states)
    }

    /// Continues from a checkpoint of the same settings (the step count may differ).
    pub fn resume(&mut self, path: &Path) -> Result<(), TrainError> {
        let (meta, states) = checkpoint::load(path)?;
        let mut theirs: Settings =
            serde_json::from_value(meta.settings.clone()).context("the checkpoint's settings")?;
        theirs.checkpoint_every = self.settings.checkpoint_every;
        theirs.validate_every = self.settings.validate_every;
        // A resumed run continues from the checkpoint, whatever file its first part started from.
        self.settings.init.clone_from(&theirs.init);
        // The schedule's length is the original plan's: a resume that extends or cuts the run keeps it.
        self.settings.schedule_steps = theirs.schedule_steps;
        if theirs != self.settings {
            let json = |s: &Settings| serde_json::to_string(s).unwrap_or_else(|e| format!("({e})"));
            return Err(TrainError::Mismatch(format!(
                "--resume: the checkpoint {} was made with other settings:\n  checkpoint: {}\n  this run:   {}",
                path.display(),
                json(&theirs),
                json(&self.settings)
            )));
        }
        let n = self.states.first().map_or(0, |s| s.params.s.len());
        let gn = self.states.first().and_then(|s| s.gain.as_ref()).map_or(0, |g| g.maps.len());
        if meta.len != n || meta.gain_len != gn || states.len() != self.states.len() {
            return Err(TrainError::Mismatch(format!(
                "--resume: the checkpoint {} holds {} colours of {} values, this run {} of {n}",
                path.display(),
                states.len(),
                meta.len,
                self.states.len()
            )));
        }
        self.states = states;
        self.step = meta.step;
        self.history = meta.history;
        self.baseline = meta.baseline;
        self.start = meta.start;
        Ok(())
    }
}

/// The weight of the newest parameters in the moving average after `step` steps: `1 - decay`, but no less
/// than `1 / step`, so that early on the average is the plain mean of the steps so far (not pulled towards
/// the identity it started from) and later a window of about `1 / (1 - decay)` steps.
pub fn average_weight(decay: f64, step: u64) -> f64 {
    (1.0 - decay).max(1.0 / step.max(1) as f64)
}

/// What `rph train` reports at the end (report.json).
#[derive(Clone, Debug, Serialize)]
pub struct Report {
    /// The settings.
    pub settings: Settings,
    /// Steps done.
    pub steps: u64,
    /// Wall seconds of this invocation's training steps.
    pub train_seconds: f64,
    /// Iterations per second of this invocation.
    pub it_per_s: f64,
    /// Trained parameters (s and b over the trained colours).
    pub parameters: usize,
    /// Amplitude discard with the same phases.
    pub baseline: Validation,
    /// With `--init`: the parameters the run started from, before its first step.
    pub start: Option<Validation>,
    /// The trained f64 parameters.
    pub trained: Validation,
    /// Read back from the exported i16 file.
    pub exported_i16: Validation,
    /// Read back from the exported i8 file.
    pub exported_i8: Validation,
    /// Bytes of the exported files.
    pub bytes_i16: usize,
    /// Bytes of the i8 file.
    pub bytes_i8: usize,
    /// Bytes as f32 (s and b).
    pub bytes_f32: usize,
    /// Loss and validation history.
    pub history: Vec<LogPoint>,
    /// The error split of amplitude discard (smooth: contrast / vignetting; fine: speckle).
    pub split_baseline: ErrorSplit,
    /// The error split with the trained LAE.
    pub split_trained: ErrorSplit,
    /// Validation PSNR of the targets blurred by the SLM aperture (`Trainer::incoherent_limit`).
    pub incoherent_limit_db: f64,
    /// With a period: the harmonic excess of the validation error (`Trainer::harmonic_excess`) with
    /// amplitude discard and with the trained LAE (does the tile print into the image?).
    pub harmonic_excess_db: Option<Excess>,
}

/// The harmonic excess (dB) of amplitude discard and of the trained LAE, both with the run's phases.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct Excess {
    /// Amplitude discard.
    pub baseline: f64,
    /// The trained LAE.
    pub trained: f64,
}

/// Runs `steps` total steps (counting those already done), validating, checkpointing into `out` and
/// exporting at the end.
pub fn train(trainer: &mut Trainer, steps: u64, out: &Path, bar: &ProgressBar) -> Result<Report, TrainError> {
    let ckpt = out.join("checkpoint.bin");
    let baseline = match &trainer.baseline {
        Some(b) => b.clone(),
        None => trainer.validate(&trainer.identity())?,
    };
    trainer.baseline = Some(baseline.clone());
    if trainer.settings.init.is_some() && trainer.start.is_none() {
        // Where a fine-tune starts: the carried file's score at this size, before any step.
        trainer.start = Some(trainer.validate(&trainer.params())?);
    }
    bar.set_length(steps);
    bar.set_position(trainer.step.min(steps));
    let start = Instant::now();
    let first = trainer.step;
    let (mut acc, mut acc_n, mut mark, mut mark_step) = (0.0, 0u64, Instant::now(), trainer.step);
    let mut last_val = trainer.history.iter().rev().find_map(|p| p.val_psnr);
    while trainer.step < steps {
        acc += trainer.step_once()?;
        acc_n += 1;
        bar.inc(1);
        let s = trainer.step;
        let val_now = s.is_multiple_of(trainer.settings.validate_every) || s == steps;
        if val_now || s.is_multiple_of(trainer.settings.checkpoint_every) {
            let ips = (s - mark_step) as f64 / mark.elapsed().as_secs_f64().max(1e-9);
            let val = if val_now { Some(trainer.validate(&trainer.params())?.mean_db) } else { None };
            last_val = val.or(last_val);
            trainer.history.push(LogPoint { step: s, loss: acc / acc_n.max(1) as f64, val_psnr: val, it_per_s: ips });
            bar.set_message(format!(
                "loss {:.4} val {:.2} dB (base {:.2}) {:.2} it/s",
                acc / acc_n.max(1) as f64,
                last_val.unwrap_or(f64::NAN),
                baseline.mean_db,
                ips
            ));
            (acc, acc_n, mark, mark_step) = (0.0, 0, Instant::now(), s);
        }
        if s.is_multiple_of(trainer.settings.checkpoint_every) || s == steps {
            trainer.save(&ckpt)?;
        }
    }
    let train_seconds = start.elapsed().as_secs_f64();
    let done = trainer.step - first;
    let shape = trainer.shape();
    let colours = trainer.settings.colour_list();
    let params = trainer.params();
    let trained = trainer.validate(&params)?;
    let (cells, maps) = trainer.factors();
    let gains = trainer.settings.edge_map.zip(maps.as_deref()).map(|(nodes, maps)| export::Gains { nodes, maps });
    let mut exported = Vec::new();
    for (storage, name) in [(Storage::I16, "lae.rlae"), (Storage::I8, "lae_i8.rlae")] {
        let (seed, optics, period) =
            (trainer.settings.seed, optics_fingerprint(&trainer.optics), trainer.settings.phase_period());
        let binding = LaeBinding { seed, optics, period };
        let bytes = export::lae_bytes(shape, &colours, &cells, storage, Some(binding), gains)?;
        crate::io::atomic::write_file(&out.join(name), &bytes).with_context(|| format!("writing {name}"))?;
        let data = crate::io::lae_file::LaeData::from_bytes(name, bytes.clone()).context("reading the LAE back")?;
        let back = export::params_from_lae(&data, &colours)?;
        exported.push((trainer.validate(&back)?, bytes.len()));
    }
    export::write_npy(out, shape, &colours, &params)?;
    let toml = crate::config::ConfigFile::from_params(trainer.optics.params()).to_toml();
    crate::io::atomic::write_file(&out.join("optics.toml"), toml.as_bytes()).context("writing optics.toml")?;
    let harmonic_excess_db = match (trainer.harmonic_excess(&trainer.identity())?, trainer.harmonic_excess(&params)?) {
        (Some(baseline), Some(trained)) => Some(Excess { baseline, trained }),
        _ => None,
    };
    let split_baseline = trainer.error_split(&trainer.identity());
    let split_trained = trainer.error_split(&params);
    trainer.write_maps(&params, out)?;
    let [(e16, b16), (e8, b8)]: [(Validation, usize); 2] =
        exported.try_into().map_err(|_| TrainError::Mismatch("expected the i16 and the i8 export".into()))?;
    let parameters = trainer.parameter_count();
    Ok(Report {
        settings: trainer.settings.clone(),
        steps: trainer.step,
        train_seconds,
        it_per_s: done as f64 / train_seconds.max(1e-9),
        parameters,
        baseline,
        start: trainer.start.clone(),
        trained,
        exported_i16: e16,
        exported_i8: e8,
        bytes_i16: b16,
        bytes_i8: b8,
        bytes_f32: parameters * 4,
        history: trainer.history.clone(),
        split_baseline,
        split_trained,
        incoherent_limit_db: trainer.incoherent_limit()?,
        harmonic_excess_db,
    })
}
