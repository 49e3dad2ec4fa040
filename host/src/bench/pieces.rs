//! The engine's frame rebuilt from its public pieces (`engine::front_field`, the core's long hops,
//! `phase_of`), for what `core_holograms` does not hand out: the complex SLM field before amplitude
//! discard, and the tiled long hop. Same kernels, phases and arithmetic as the engine, colours in
//! parallel as it runs them.

use num_complex::Complex32;
use rayon::prelude::*;
use rph_core::crsd::{CrsdArith, F32, Q12};
use rph_core::longhop::{Fft2, FftSize, FullFrame, HopWork, Tiled};
use rph_core::optics::{Colour, Optics};
use rph_core::quantise::phase_of;

use super::BenchError;
use super::plan::{Hop, TILE_TAPER, TILE_TOLERANCE};
use crate::engine::fft::RustFft;
use crate::engine::{Arithmetic, EngineOptions, MpiRows, front_field, gap_kernels, rustfft_long_hop};
use crate::failed::Context;
use crate::grid::Plane;
use crate::mpi::Mpi;

/// One colour's output: continuous phases per frame and the SLM field of frame 0.
#[derive(Clone, Debug)]
pub struct ColourOut {
    /// SLM phase per frame (radians, continuous).
    pub phases: Vec<Plane>,
    /// The complex SLM field of frame 0, before amplitude discard.
    pub field0: Vec<Complex32>,
}

enum HopRun {
    /// The engine's default full-frame hop: its 5-smooth grid on rustfft (`engine::rustfft_long_hop`).
    Full(FullFrame, Fft2<RustFft>, Vec<Complex32>, Vec<Complex32>),
    Tiled(Tiled, Vec<Complex32>, Vec<Complex32>),
}

impl HopRun {
    fn new(optics: &Optics, colour: Colour, hop: Hop, taper: f64) -> Result<HopRun, BenchError> {
        let zero = Complex32::new(0.0, 0.0);
        Ok(match hop {
            Hop::Full => {
                let h = rustfft_long_hop(optics, colour, taper).context("the long hop")?;
                let mut planner = rustfft::FftPlanner::new();
                let ffts =
                    Fft2 { x: RustFft::new(&mut planner, h.grid().0), y: RustFft::new(&mut planner, h.grid().1) };
                HopRun::Full(h, ffts, vec![zero; h.work_len()], vec![zero; h.column_len()])
            }
            Hop::Tiled(t) => {
                let size = FftSize::new(t).with_context(|| format!("tile {t}"))?;
                let h = Tiled::new(optics, colour, TILE_TAPER, TILE_TOLERANCE, size)
                    .with_context(|| format!("tiled long hop, tile {t}"))?;
                HopRun::Tiled(h, vec![zero; h.tile_len()], vec![zero; h.tile()])
            }
        })
    }

    fn run(&mut self, front: &[Complex32], slm: &mut [Complex32]) -> Result<(), BenchError> {
        match self {
            HopRun::Full(h, fft, work, column) => h.run(fft, front, slm, HopWork::new(work, column)),
            HopRun::Tiled(h, buf, column) => h.run(front, slm, HopWork::new(buf, column)),
        }
        .context("long hop")?;
        Ok(())
    }
}

fn colour_run<C: CrsdArith>(
    mpi: &Mpi,
    optics: &Optics,
    colour: Colour,
    o: &EngineOptions,
    hop: Hop,
) -> Result<ColourOut, BenchError>
where
    C::Taps: Sync + Send,
    C::Sample: Send,
{
    let (w, h) = (optics.width() as usize, optics.height() as usize);
    let zero = Complex32::new(0.0, 0.0);
    if o.skip && !MpiRows::new(mpi).emits(colour) {
        return Ok(ColourOut { phases: vec![Plane::new(w, h, 0.0); o.frames as usize], field0: vec![zero; w * h] });
    }
    let kernels = gap_kernels(optics, colour, o)?;
    let mut hop = HopRun::new(optics, colour, hop, o.taper)?;
    let mut slm = vec![zero; w * h];
    let mut out = ColourOut { phases: Vec::with_capacity(o.frames as usize), field0: Vec::new() };
    for frame in 0..o.frames {
        let (front, _) = front_field::<C>(mpi, optics, colour, frame, &kernels, o)?;
        hop.run(&front, &mut slm)?;
        let p: Vec<f64> = slm.iter().map(|&v| phase_of(v) as f64).collect();
        out.phases.push(Plane::from_vec(w, h, p).context("a phase plane")?);
        if frame == 0 {
            out.field0 = slm.clone();
        }
    }
    Ok(out)
}

/// Every colour of `o.colours` (in parallel), `o.frames` frames, with the given long hop.
pub fn frames(mpi: &Mpi, optics: &Optics, o: &EngineOptions, hop: Hop) -> Result<Vec<ColourOut>, BenchError> {
    o.colours
        .par_iter()
        .map(|&c| match o.arithmetic {
            Arithmetic::Fixed => colour_run::<Q12>(mpi, optics, c, o, hop),
            Arithmetic::F32 => colour_run::<F32>(mpi, optics, c, o, hop),
        })
        .collect()
}
