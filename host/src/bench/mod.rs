//! `rph bench`: seconds per RGB frame against error, in one run on the same inputs.
//!
//! Every row is one configuration of the engine (or a baseline), varied one factor at a time around the
//! default plus the full K x design grid ([`plan`]). Each is timed by a few repetitions (the minimum is
//! reported: the run least disturbed by the rest of the machine), and scored against the float64
//! pipeline with an exact ASM hop per gap ([`scores`]): relative L2 and RMS wrapped phase of the complex
//! SLM field before amplitude discard, and focal-stack PSNR of the simulated reconstruction against the
//! f64 pipeline's reconstruction and against the target focal stack. [`output`] writes the table, CSV
//! and JSON, [`svg`] the time-against-error plot with the Pareto fronts.

mod error;
pub mod output;
pub mod pareto;
pub mod pieces;
pub mod plan;
pub mod run;
pub mod scores;
pub mod svg;

pub use error::BenchError;
pub use plan::{Hop, Method, SceneChoice, Variant, plan};
pub use run::{BenchOptions, BenchResult, Row, run};
