//! The `rph` command line: argument parsing and one module per subcommand.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{CommandFactory, FromArgMatches, Subcommand};

use crate::io::lae_file::LaeData;
use progress::Progress;
use rph_core::phase::Period;

/// Writes a line to standard error. A closed or full stderr is ignored: the exit code still tells.
macro_rules! say_err {
    ($($t:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stderr(), $($t)*);
    }};
}

/// Writes a line to standard output; a failure (a closed pipe) is an error of the command, not a panic.
macro_rules! say_out {
    ($($t:tt)*) => {{
        use std::io::Write as _;
        use anyhow::Context as _;
        writeln!(std::io::stdout(), $($t)*).context("writing to standard output")
    }};
}

/// [`say_out!`] without the newline.
macro_rules! print_out {
    ($($t:tt)*) => {{
        use std::io::Write as _;
        use anyhow::Context as _;
        write!(std::io::stdout(), $($t)*).context("writing to standard output")
    }};
}

mod bench_cmd;
mod config_cmd;
mod demo_cmd;
mod demo_lae;
mod device_cmd;
mod holo_cmd;
pub mod progress;
mod propagate_cmd;
mod render_cmd;
mod scene_cmd;
mod show_cmd;
mod sim_cmd;
pub(crate) mod slm_frames;
mod stream_cmd;
mod train_cmd;
mod transfer_cmd;
mod values;

/// rph: Instant Random Phase Holography. Turns a multiplane image (MPI) of a 3D scene into random-phase
/// holograms for a phase-only SLM, and simulates what a viewer sees.
///
/// Units at this interface: millimetres for distances, micrometres for pitch, nanometres for wavelengths.
/// The optical set-up comes from a TOML file (`--config`, see `rph config --help`) or the built-in defaults
/// (1280 x 800 at 10.8 um, 660/520/450 nm, 21 layers over 0-6 D at 95-100 mm from the SLM).
#[derive(clap::Parser, Debug)]
#[command(name = "rph", version, about, long_about, after_long_help = EXIT_CODES)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Subcommand, Debug)]
pub enum Command {
    /// Run the whole job: scene -> holograms -> what a viewer sees, with an HTML report.
    ///
    /// Builds the scene MPI (or reads --scene DIR), computes RGB random-phase holograms, simulates the
    /// focal stack at every layer, left / centre / right pupil views and a red-cyan parallax overlay, scores
    /// them against the target focal stack, and writes mpi/, holo/, sim/, index.html (open it from disk)
    /// and report.json into --out. By default it does so with plain amplitude discard and with the built-in
    /// 3D learned amplitude encoder, side by side (sim_lae/; --lae none for amplitude discard alone).
    /// --quick runs at 320 x 200 in seconds (without the encoder, which is for 1280 x 800).
    Demo(demo_cmd::DemoArgs),
    /// Measure seconds per RGB frame against error, over the engine's configurations and baselines.
    ///
    /// One run on the same inputs (a dense and a sparse scene at the optics' size; --quick: 160 x 100 and
    /// a dozen rows): K in 3..13 x kernel design (crop, crop-bounded, band fit; separable and 2-D),
    /// Q4.12 against f32, the tiled long hop against the full frame, skipping on and off, T = 1, 8, 24,
    /// and the baselines (f64 reference, Gerchberg-Saxton for one plane, Adam on the focal-stack loss).
    /// Each row is timed by up to --reps runs (the minimum is reported) and scored against the float64
    /// pipeline with an exact ASM per gap: relative L2 and RMS wrapped phase of the SLM field, focal-stack
    /// PSNR against the f64 reconstruction and against the target. Writes bench.csv, bench.svg (time
    /// against error, Pareto fronts marked), table.md, table.txt and report.json into --out.
    Bench(bench_cmd::BenchArgs),
    /// Show the resolved optics configuration: the layer table and derived figures.
    ///
    /// Reads the TOML file given with --config (every field optional; unknown keys are errors) or uses the
    /// defaults, validates it and prints each layer's index, diopter, distance from the SLM and the gap
    /// before it, then the diffraction half-angle and the long-hop padding per colour. Writes nothing.
    Config(config_cmd::ConfigArgs),
    /// Generate a test scene as an MPI directory (layer_NN.png + mpi.toml).
    ///
    /// Scenes are deterministic from --seed and laid on the optics' layers (diopters from --config or the
    /// defaults). The directory is written whole or not at all; an existing non-empty one is refused
    /// unless --force.
    Scene(scene_cmd::SceneArgs),
    /// Render 3D content into an MPI directory: glTF / GLB or OBJ meshes, 3DGS Gaussian splats (.ply),
    /// or an RGB-D image (.png + --depth).
    ///
    /// The camera is the viewer's eye as the optics define it: the SLM's pixel grid, the field of view and
    /// the per-layer focal length from the eyepiece model (docs/RENDER.md). Each layer receives the surfaces
    /// whose diopter (1 / depth in metres) falls in its slab, rendered slab by slab, so that what nearer
    /// slabs hide in the centre view is still present in its own layer (the pupil views need it for
    /// parallax); --split linear shares each point between the two nearest layers. Meshes: unlit base
    /// colour (factor x PNG texture), 16 samples per pixel of anti-aliased coverage into alpha. Splats: EWA
    /// projection, SH colour for the view direction, front-to-back per layer, 16 x 16 tiles. RGB-D: each
    /// pixel to its layer, alpha 1; it has NO hidden content (dark fringes in the pupil views; --dilate
    /// guesses some). Scene units are metres; without a camera the eye is at the origin looking along -Z,
    /// +Y up; --fit frames the scene and scales it into the diopter range. Written whole or not at all.
    Render(render_cmd::RenderArgs),
    /// Propagate a complex field by the band-limited angular spectrum method (float64 reference).
    ///
    /// Reads a 2-D .npy field, propagates it by --distance-mm on the exact FFT grid (fftfreq), with
    /// linear-convolution zero padding of the diffraction spread per side by default and evanescent
    /// waves dropped, and writes a complex128 .npy of the same shape. Negative distances propagate
    /// backwards. The output is written whole or not at all.
    Propagate(propagate_cmd::PropagateArgs),
    /// Compute random-phase holograms of an MPI directory (rph-core by default, or the float64 reference).
    ///
    /// For each colour and time-multiplexed frame: composite the MPI layers from the SLM side towards
    /// the viewer, propagating between layers, each layer's amplitude (optionally LAE-encoded) carrying a
    /// fixed random phase, occluding what lies behind it by its alpha; propagate back to the SLM; keep
    /// the phase (amplitude discard) and optionally quantise it to the SLM's levels. `--engine core`
    /// (default) runs rph-core: compact C-RSD kernels between layers in Q4.12 fixed point (or f32), the
    /// f32 long hop, work skipped where the scene is empty. `--engine reference` runs the float64 pipeline
    /// with an exact angular-spectrum hop for every gap: slow, the yardstick the core is measured against.
    /// Writes a hologram directory (holo.json + .npy + .png) and report.json (seconds per RGB frame, stages,
    /// work skipped, saturations).
    Holo(holo_cmd::HoloArgs),
    /// Simulate what a viewer sees of a hologram directory (float64).
    ///
    /// Reads holo.json and its phase patterns, and computes, per colour, the focal stack (mean over the
    /// time-multiplexed frames of |ASM(exp(i phase), z)|^2 at each layer's distance) and left / centre /
    /// right pupil views (a circular pupil in the eyepiece's back focal plane, i.e. an aperture in the
    /// angular spectrum). With --mpi it also computes the target focal stack (occlusion-aware incoherent
    /// defocus of the MPI) and scores each plane and colour: PSNR on linear intensity after the
    /// least-squares scale and after the mean-ratio scale, SSIM on sRGB, speckle contrast on the target's
    /// flat regions. Writes PNGs and metrics.json into --out, whole or not at all.
    Sim(sim_cmd::SimArgs),
    /// List the DLPC900 controllers on USB (or say clearly that there is no USB subsystem or no device).
    Device(device_cmd::DeviceArgs),
    /// Show a hologram directory on an SLM: a mock, the emulated DLPC900, or a real DLPC900 over USB.
    ///
    /// Loads the patterns of `rph holo`, encodes them for the TI phase light modulator (24 binary
    /// mirror planes per 24-bit image), uploads them with the pattern LUT (one colour per frame, with
    /// exposure and dark time), arms the lasers and starts. --record writes every USB report sent and
    /// received as a capture file (docs/HAL.md). Real hardware has not been tried yet.
    Show(show_cmd::ShowArgs),
    /// Stream holograms of a sequence of MPIs as they are computed: mock, emulated DLPC900 or video output.
    ///
    /// INPUT holds one MPI directory per frame (as rph scene / rph render write them), shown in name order.
    /// A producer thread computes frame k + 1 with the engine of rph holo (quantised to the SLM's levels and
    /// placed on the board as rph show does) while frame k is presented; a queue of 2 frames sits between
    /// them: when the presenter is behind, the oldest waiting frame is dropped (counted); when the producer
    /// is behind, the previous frame stays up (counted as a repeat). Each frame is one video frame of a
    /// DLPC900 in video-pattern mode (colours x --frames <= 24 phase frames as bit planes). At the end it
    /// prints frames produced / presented / dropped / repeated, the rates and the compute time per frame.
    /// --device emulated drives Dlpc900::start_video_pattern against the emulated controller and checks that
    /// every frame decodes back to the quantised holograms. --configure-usb (with --device video) does the
    /// same set-up on a DLPC900 over USB: never tried on hardware.
    Stream(stream_cmd::StreamArgs),
    /// Train linear amplitude encoders (LAE) for the core pipeline (see docs/TRAINING.md).
    ///
    /// Learns a per-pixel scale s and bias b of every layer's amplitude, per frame and colour, so that the
    /// time-averaged focal stack of the amplitude-discarded holograms matches the target focal stack (L1
    /// with mean colour balance, Adam). The forward model is the core pipeline in f64 (same kernels, phases,
    /// compositing, long hop), with a hand-written reverse pass. Checkpoints every --checkpoint-every
    /// steps; --resume continues. Exports lae.rlae for `rph holo --lae` / `rph demo --lae` and .npy.
    Train(train_cmd::TrainArgs),
    /// Carry a tile-periodic LAE trained in a window over to a larger frame of the same optics.
    ///
    /// With tile-periodic phases (`rph train --period`) the shared cell does not depend on the frame's
    /// size, so a window's cell serves the display as it is; its edge gain map is carried by distance to
    /// each edge: a full-frame pixel takes the window's gain at the pixel equally far from the same edge,
    /// and the frame's interior the window's middle (docs/TRAINING.md "Training in a window"). The window
    /// should be wider and taller than two long-hop spreads (rph config prints them); 512 x 512 at the
    /// default optics. Check the result with `rph demo --lae OUT`.
    Transfer(transfer_cmd::TransferArgs),
}

/// What `rph --help` says about exit codes (README.md says the same).
const EXIT_CODES: &str = "Exit codes: 0 success; 1 an error (bad input, a failed write, a refused output: one line \
on stderr naming the file or flag, the value and what was expected); 2 a command line clap could not parse.";

/// Lets every value-taking flag accept a leading minus, so that `--frames -1` is reported as a bad value
/// of `--frames` (naming the flag and its range) rather than as an unknown argument.
fn negative_values_reach_their_flag(cmd: clap::Command) -> clap::Command {
    cmd.mut_args(|a| if a.get_action().takes_values() { a.allow_negative_numbers(true) } else { a })
        .mut_subcommands(negative_values_reach_their_flag)
}

/// Parses the arguments, runs the subcommand and turns an error into a message and exit code 1.
pub fn main() -> ExitCode {
    let matches = negative_values_reach_their_flag(Cli::command()).get_matches();
    let cli = match Cli::from_arg_matches(&matches) {
        Ok(cli) => cli,
        Err(e) => e.exit(),
    };
    let result = match cli.command {
        Command::Demo(a) => demo_cmd::run(&a),
        Command::Bench(a) => bench_cmd::run(&a),
        Command::Config(a) => config_cmd::run(&a),
        Command::Scene(a) => scene_cmd::run(&a),
        Command::Render(a) => render_cmd::run(&a),
        Command::Propagate(a) => propagate_cmd::run(&a),
        Command::Holo(a) => holo_cmd::run(&a),
        Command::Sim(a) => sim_cmd::run(&a),
        Command::Device(a) => device_cmd::run(&a),
        Command::Show(a) => show_cmd::run(&a),
        Command::Stream(a) => stream_cmd::run(&a),
        Command::Train(a) => train_cmd::run(&a),
        Command::Transfer(a) => transfer_cmd::run(&a),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            say_err!("rph: error: {e:#}");
            ExitCode::FAILURE
        }
    }
}

/// The frames, phase seed and phase period of a run: the flags when given, else those an LAE file was
/// trained for (said on stderr, so that `rph holo --lae FILE` of a fresh `rph train` just works), else
/// `defaults` (and per-pixel phases).
pub(crate) fn run_phases(
    (frames, seed, period): (Option<u32>, Option<u64>, Option<Period>),
    defaults: (u32, u64),
    lae: Option<&LaeData>,
    progress: &Progress,
) -> (u32, u64, Option<Period>) {
    let lae_frames = lae.map(|l| l.header().frames).filter(|_| frames.is_none());
    let lae_seed = lae.and_then(LaeData::seed).filter(|_| seed.is_none());
    let lae_period = lae.and_then(LaeData::period).filter(|_| period.is_none());
    if let Some(l) = lae {
        let mut taken = Vec::new();
        if let Some(t) = lae_frames {
            taken.push(format!("--frames {t}"));
        }
        if let Some(s) = lae_seed {
            taken.push(format!("--seed {s}"));
        }
        if let Some(p) = lae_period {
            taken.push(format!("--phase-period {}x{}", p.x(), p.y()));
        }
        if !taken.is_empty() {
            let last = taken.pop().unwrap_or_default();
            let list = if taken.is_empty() { last } else { format!("{} and {last}", taken.join(", ")) };
            progress.warn(&format!("note: {list} from the LAE file {} (give the flags to override)", l.name()));
        }
    }
    (frames.or(lae_frames).unwrap_or(defaults.0), seed.or(lae_seed).unwrap_or(defaults.1), period.or(lae_period))
}

/// Tells the user when Q4.12 samples saturated: the count, and what to do about it.
pub(crate) fn warn_saturation(progress: &Progress, saturated: u64, remedy: &str) {
    if saturated > 0 {
        progress.warn(&format!(
            "warning: {saturated} fixed-point (Q4.12) samples saturated at +-8 and were clipped (report.json \
             \"saturated\"); the holograms are computed but less exact there: an MPI colour or alpha above 1, a \
             kernel with gain above 1 (--kernel-design crop), or an LAE that scales amplitudes far above 1 causes \
             it; rerun with {remedy} to avoid clipping"
        ));
    }
}

/// `--config FILE`, shared by the subcommands that read the optics.
#[derive(clap::Args, Debug, Clone, Default)]
pub struct ConfigOpt {
    /// Optics configuration (TOML); defaults to the built-in display when omitted.
    #[arg(long, value_name = "FILE")]
    pub config: Option<PathBuf>,
}

/// `--force`, shared by the subcommands that write an output directory or file.
#[derive(clap::Args, Debug, Clone, Default)]
pub struct OutputOpt {
    /// Replace an existing output instead of refusing to touch it.
    #[arg(long)]
    pub force: bool,
}
