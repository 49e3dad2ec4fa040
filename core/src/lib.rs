//! # rph-core: the Instant Random Phase Holography engine
//!
//! `#![no_std]` and allocation-free, so that the same code runs as firmware on a display controller and
//! inside the host tools. A multiplane image (MPI) comes in row by row ([`MpiSource`]); out come the
//! phase-only SLM's level indices (or phases) of one colour and time-multiplexed frame. One entry point
//! runs the whole chain, [`Plan::frame`]:
//!
//! ```text
//! MPI rows -> C-RSD layer stepping + occlusion compositing (pipeline) -> front field
//!          -> long ASM hop back to the SLM (longhop, behind LongHop / Fft)  -> SLM field
//!          -> amplitude discard + the SLM's levels (quantise)              -> Output
//! ```
//!
//! Every buffer is the caller's; [`Plan::lens`] gives their lengths before the first frame. A complete
//! firmware-style frame with static buffers, a row source and a level sink (docs/DESIGN.md has the data
//! flow and the conventions, docs/ENGINE.md the working-set formula):
//!
//! ```
//! use rph_core::{
//!     BandWork, Colour, CrsdArith, FrameWork, FullFrame, FullFrameHop, Geometry, HopWork, InOrder, Kernel,
//!     KernelSpec, Layers, MpiSource, OpticsParams, Output, PhaseLevels, PhasorTable, Plan, Q12, Q12Sample, Quantiser, RandomPhase,
//!     SourceRow, TapsQ15,
//! };
//! use rph_core::longhop::Complex32;
//!
//! const W: usize = 32;
//! const H: usize = 24;
//! const N: usize = 3; // layers
//! const K: usize = 9;
//! // The working-set formula (docs/ENGINE.md) with one band of H rows: R = H.
//! const SAMPLES: usize = (W + K - 1) * (H + K - 1) + W * H + W * (H + K - 1);
//! const GRID: usize = 128 * 128; // the long hop's power-of-two grid for this frame and distance
//!
//! // Static buffers (a firmware would place them in its RAM; nothing here allocates).
//! static mut SAMPLES_BUF: [Q12Sample; SAMPLES] = [Q12Sample::new(0, 0); SAMPLES];
//! static mut REALS: [f32; 2 * W] = [0.0; 2 * W];
//! static mut FRONT: [Complex32; W * H] = [Complex32::new(0.0, 0.0); W * H];
//! static mut SLM: [Complex32; W * H] = [Complex32::new(0.0, 0.0); W * H];
//! static mut GRID_BUF: [Complex32; GRID] = [Complex32::new(0.0, 0.0); GRID];
//! static mut COLUMN: [Complex32; 128] = [Complex32::new(0.0, 0.0); 128];
//! static mut LEVELS: [u16; W * H] = [0; W * H];
//!
//! /// A row source: a disc on the middle layer, the other layers transparent.
//! struct Disc;
//!
//! impl MpiSource for Disc {
//!     fn occupied_rows(&self, _: Colour, _: u32, layer: u32) -> Option<(u32, u32)> {
//!         (layer == 1).then_some((4, 20))
//!     }
//!     fn read_row(&self, _: Colour, _: u32, _: u32, y: u32, row: SourceRow<'_>) -> Result<(), ()> {
//!         for (x, (a, alpha)) in row.amplitude.iter_mut().zip(row.alpha.iter_mut()).enumerate() {
//!             let (dx, dy) = (x as f32 - 16.0, y as f32 - 12.0);
//!             let inside = dx * dx + dy * dy < 64.0;
//!             *a = if inside { 0.8 } else { 0.0 };
//!             *alpha = if inside { 1.0 } else { 0.0 };
//!         }
//!         Ok(())
//!     }
//! }
//!
//! let optics = OpticsParams {
//!     width: W as u32,
//!     height: H as u32,
//!     layers: Some(N as u32),
//!     far_layer_m: 2.0e-3,
//!     near_layer_m: 2.5e-3,
//!     ..OpticsParams::default()
//! }
//! .validate()
//! .unwrap();
//! let colour = Colour::Green;
//! // Setup, once per configuration: the gap kernels, the long-hop plan, the levels.
//! // (The telecentric eyepiece spaces the layers evenly: one kernel serves every gap.)
//! let gap = optics.layers().nth(1).unwrap().gap_before_m;
//! let kernel = Kernel::design(&KernelSpec::recommended(gap, optics.wavelength(colour), optics.pitch())).unwrap();
//! let taps: [TapsQ15; N - 1] = [Q12::prepare(&kernel); N - 1];
//! let table = PhasorTable::new();
//! let levels = PhaseLevels::ti_plm_for(&optics, colour).unwrap();
//! let plan = Plan::<Q12> {
//!     geometry: Geometry::for_optics(&optics, K as u32, H as u32, true, false).unwrap(),
//!     layers: Layers { colour, phases: RandomPhase::new(7), table: &table, taps: &taps, merged: &[], skip: true },
//!     quantiser: Quantiser { levels: Some(&levels), fast: true, level_phases: &[] },
//! };
//! let hop_plan = FullFrame::new(&optics, colour, 0.1).unwrap();
//! let mut hop = FullFrameHop::microfft(&hop_plan).unwrap();
//! let lens = plan.lens(&hop).unwrap();
//! assert!(lens.band.samples() <= SAMPLES && lens.band.reals <= 2 * W && lens.grid <= GRID);
//!
//! // SAFETY: the only references to the buffers, taken once (a firmware's main does the same).
//! #[allow(static_mut_refs)]
//! let (samples, reals, front, slm, grid, column, out) = unsafe {
//!     (&mut SAMPLES_BUF, &mut REALS, &mut FRONT, &mut SLM, &mut GRID_BUF, &mut COLUMN, &mut LEVELS)
//! };
//! let bands = &mut [BandWork { samples, reals }];
//! let work = FrameWork { bands, front, slm, hop: HopWork::new(grid, column) };
//! let stats = plan.frame(&mut InOrder, 0, &Disc, &mut hop, work, Output::Levels(out)).unwrap();
//! assert_eq!(stats.saturated, 0);
//! assert!(out.iter().all(|&l| (l as usize) < levels.len()));
//! ```
//!
//! Conventions (shared with the other crates, docs/DESIGN.md):
//! - SI units inside (metres, radians); millimetres, micrometres and nanometres only at user interfaces.
//! - Layer 0 is the diopter-minimum (0 D, optical infinity) layer, nearest the SLM and farthest from the
//!   viewer; light travels from the SLM through layer 0, 1, ... to the last layer.
//! - Colour channels are indexed red = 0, green = 1, blue = 2 ([`optics::Colour`]).
//! - Everything that depends on the optical set-up reads one validated [`optics::Optics`] value: no stage
//!   keeps its own copy of a pitch, a wavelength or a distance.
//!
//! The modules, in the order of the data flow: [`optics`] (the set-up and the layer distances), [`kernel`]
//! (C-RSD kernel design and files), [`phase`] (the counter-based random phase), [`lae`] (learned amplitude
//! encoders), [`crsd`] (one propagation step, compositing), [`pipeline`] (the layers, band by band),
//! [`longhop`] (the ASM hop), [`quantise`] (amplitude discard, levels), [`hologram`] (all of them, one frame).
#![cfg_attr(not(any(test, feature = "std")), no_std)]
// No unsafe code except two inner loops that allow it, each with SAFETY notes: `crsd::x86` (SSE2/AVX2
// intrinsics, x86-64 hosts) and `crsd::arm_dsp` (inline assembly, bare-metal ARM). `deny`, not `forbid`, so
// that those two modules can allow it.
#![deny(unsafe_code)]
#![warn(missing_docs)]

pub mod crc;
pub mod crsd;
mod error;
pub mod hologram;
pub mod kernel;
pub mod lae;
pub mod longhop;
pub mod optics;
pub mod phase;
pub mod pipeline;
pub mod quantise;

pub use crsd::{CrsdArith, F32, Q12, Q12Sample, TapsF32, TapsQ15};
pub use error::LengthError;
pub use hologram::{
    BandWork, FrameError, FrameLens, FrameWork, FullFrameHop, InOrder, InOrderMarked, LongHop, Output, Plan, Quantiser,
    Runner, Stage,
};
pub use kernel::{Design, Kernel, KernelSpec};
pub use longhop::{Fft, Fft2, FftSize, FullFrame, HopWork};
pub use optics::{Colour, Optics, OpticsParams};
pub use phase::{Period, PhasorTable, RandomPhase};
pub use pipeline::{Geometry, Layers, MergedStep, MpiSource, PipelineStats, SourceRow, WorkLens};
pub use quantise::{PhaseLevels, QuantiseError};
