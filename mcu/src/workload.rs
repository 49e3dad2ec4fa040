//! The computation that the firmware runs on the Cortex-M4F and the host test (`tests/tests/mcu_golden.rs`)
//! runs on the host, from the same source, so that their results can be compared bit for bit.
//!
//! (a) C-RSD: one Q12 separable step of the recommended K = 9 band-fit kernel (0.25 mm, 520 nm, 10.8 um) on a
//!     32 x 32 tile of unit random phasors.
//! (b) Whole tile: target amplitude x counter-based random phase (Q1.15 phasor table) -> two C-RSD steps
//!     (48 x 48 -> 40 x 40 -> 32 x 32) -> amplitude discard -> nearest of the TI PLM's 16 levels.
//!
//! (c) Whole frame through the engine's one entry point (`rph_core::Plan::frame`): a dense synthetic
//!     160 x 100, 21-layer MPI -> C-RSD stepping and compositing -> the core's microfft long hop -> the TI
//!     PLM's levels, with the caller's buffers ([`FrameBufs`]; statics on the target, the heap on the host).
//!
//! Only `rph-core` and `num-complex`; no allocation (every buffer is in [`Work`] or [`FrameBufs`]).

use core::fmt::{self, Write};

use num_complex::{Complex, Complex32};
use rph_core::crc::{Crc32, crc32};
use rph_core::crsd::{CrsdArith, CrsdError, Q12, Q12Sample, StepStats, TapsQ15};
use rph_core::hologram::{BandWork, FrameError, FrameWork, FullFrameHop, Output, Plan, Quantiser, Runner};
use rph_core::kernel::{Kernel, KernelSpec, format::MAX_LEN};
use rph_core::lae::write as lae_write;
use rph_core::lae::{HEADER_LEN_V4, LaeBinding, LaeError, LaeFile, LaeHeader, Storage, optics_fingerprint};
use rph_core::longhop::{FullFrame, HopWork};
use rph_core::optics::{Colour, Optics, OpticsParams};
use rph_core::phase::{Period, PhasorTable, RandomPhase};
use rph_core::pipeline::{Geometry, Layers, MpiSource, PipelineStats, SourceRow};
use rph_core::quantise::{PhaseLevels, TI_PLM_DESIGN_WAVELENGTH_M, quantise_field};

/// Gap of one C-RSD step, metres.
pub const GAP_M: f64 = 0.25e-3;
/// Green.
pub const WAVELENGTH_M: f64 = 520e-9;
/// SLM pitch, metres.
pub const PITCH_M: f64 = 10.8e-6;
/// Kernel side.
pub const K: usize = 9;
/// Halo per side of one step.
pub const HALO: usize = (K - 1) / 2;
/// Output tile side.
pub const T: usize = 32;
/// Input side of the two-step pipeline: 48.
pub const T0: usize = T + 4 * HALO;
/// Middle side: 40.
pub const T1: usize = T + 2 * HALO;
/// Seed of the random phase.
pub const SEED: u64 = 0x5EED_0001;
/// Frame coordinates of the pipeline tile's first input pixel.
pub const ORIGIN: (u32, u32) = (96, 64);

/// The kernel spec both sides design.
pub fn spec() -> KernelSpec {
    KernelSpec::recommended(GAP_M, WAVELENGTH_M, PITCH_M)
}

/// Every buffer of the workload (about 60 KiB).
pub struct Work {
    /// Pipeline input, T0 x T0.
    pub a: [Q12Sample; T0 * T0],
    /// After step 1 (T1 x T1); also the C-RSD benchmark input (its first T1 x T1 samples).
    pub b: [Q12Sample; T1 * T1],
    /// Output, T x T.
    pub c: [Q12Sample; T * T],
    /// A second output (up to T1 x T1), to compare two implementations of a step.
    pub d: [Q12Sample; T1 * T1],
    /// Separable scratch: at least T1 x T0.
    pub scratch: [Q12Sample; T1 * T0],
    /// The output as f32.
    pub f: [Complex32; T * T],
    /// Level indices.
    pub levels: [u16; T * T],
    /// Phase indices of the largest tile.
    pub phase: [u16; T0 * T0],
    /// Byte view for checksums.
    pub bytes: [u8; 4 * T * T],
}

impl Work {
    /// Zeroed buffers.
    pub const fn new() -> Self {
        let z = Complex::new(0i16, 0i16);
        Work {
            a: [z; T0 * T0],
            b: [z; T1 * T1],
            c: [z; T * T],
            d: [z; T1 * T1],
            scratch: [z; T1 * T0],
            f: [Complex32::new(0.0, 0.0); T * T],
            levels: [0; T * T],
            phase: [0; T0 * T0],
            bytes: [0; 4 * T * T],
        }
    }
}

impl Default for Work {
    fn default() -> Self {
        Work::new()
    }
}

/// What both sides print and compare.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct Results {
    /// CRC-32 of the kernel's binary file (f32 and Q1.15 taps): the designs agree bit for bit.
    pub kernel_crc: u32,
    /// CRC-32 of the C-RSD benchmark output (i16 re, im, little-endian).
    pub crsd_crc: u32,
    /// Saturated components of the benchmark step.
    pub crsd_sat: u32,
    /// CRC-32 of the pipeline's C-RSD output.
    pub pipe_crc: u32,
    /// Saturated components of the two pipeline steps.
    pub pipe_sat: u32,
    /// CRC-32 of the level indices (one byte each).
    pub levels_crc: u32,
    /// Centre sample of the pipeline output (Q4.12 bits).
    pub centre: (i16, i16),
    /// The first eight level indices.
    pub levels_head: [u16; 8],
    /// CRC-32 of the whole frame's level indices (one byte each), [`frame`].
    pub frame_crc: u32,
    /// Saturated samples of the whole frame.
    pub frame_sat: u64,
    /// Pixel-layers the whole frame stepped.
    pub frame_steps: u64,
    /// CRC-32 of the whole frame's level indices with the tile LAE ([`write_lae`]).
    pub lae_frame_crc: u32,
    /// Saturated samples of that frame.
    pub lae_frame_sat: u64,
}

impl Results {
    /// `name value` lines, the golden-file format.
    pub fn write_lines(&self, w: &mut impl Write) -> fmt::Result {
        writeln!(w, "kernel_crc {}", self.kernel_crc)?;
        writeln!(w, "crsd_crc {}", self.crsd_crc)?;
        writeln!(w, "crsd_sat {}", self.crsd_sat)?;
        writeln!(w, "pipe_crc {}", self.pipe_crc)?;
        writeln!(w, "pipe_sat {}", self.pipe_sat)?;
        writeln!(w, "levels_crc {}", self.levels_crc)?;
        writeln!(w, "centre_re {}", self.centre.0)?;
        writeln!(w, "centre_im {}", self.centre.1)?;
        for (i, l) in self.levels_head.iter().enumerate() {
            writeln!(w, "level_{i} {l}")?;
        }
        writeln!(w, "frame_crc {}", self.frame_crc)?;
        writeln!(w, "frame_sat {}", self.frame_sat)?;
        writeln!(w, "frame_steps {}", self.frame_steps)?;
        writeln!(w, "lae_frame_crc {}", self.lae_frame_crc)?;
        writeln!(w, "lae_frame_sat {}", self.lae_frame_sat)?;
        Ok(())
    }
}

/// CRC-32 of the binary file of a kernel.
pub fn kernel_crc(kernel: &Kernel) -> u32 {
    let mut b = [0u8; MAX_LEN];
    match kernel.write_bytes(&mut b) {
        Ok(n) => crc32(&b[..n]),
        Err(_) => 0,
    }
}

fn samples_crc(s: &[Q12Sample], bytes: &mut [u8]) -> u32 {
    for (v, o) in s.iter().zip(bytes.chunks_exact_mut(4)) {
        o[..2].copy_from_slice(&v.re.to_le_bytes());
        o[2..].copy_from_slice(&v.im.to_le_bytes());
    }
    crc32(&bytes[..4 * s.len()])
}

/// Q1.15 phasor times a Q4.12 amplitude, rounded: a Q4.12 sample.
fn mul_q15(amp: i32, p: [i16; 2]) -> Q12Sample {
    let r = |c: i16| ((amp * c as i32 + (1 << 14)) >> 15) as i16;
    Complex::new(r(p[0]), r(p[1]))
}

/// Fills the C-RSD benchmark input (T1 x T1 unit phasors in Q4.12, layer 1) into `work.b`.
pub fn fill_bench_input(work: &mut Work, table: &PhasorTable) {
    let rp = RandomPhase::new(SEED);
    let ph = &mut work.phase[..T1 * T1];
    // The tile is in range and the buffer has its length: this cannot fail.
    let _ = rp.fill_tile(Colour::Green, 0, 1, (0, 0), (T1 as u32, T1 as u32), ph);
    for (s, &i) in work.b.iter_mut().zip(ph.iter()) {
        *s = mul_q15(4096, table.phasor_q15(i));
    }
}

/// The C-RSD benchmark step: `work.b` (T1 x T1) -> `work.c` (T x T). `#[inline(never)]` so that it can be
/// timed and found in the disassembly.
#[inline(never)]
pub fn crsd_step(taps: &TapsQ15, work: &mut Work) -> u32 {
    crsd_step_with(GENERIC, taps, work)
}

/// The benchmark step with a given implementation (saturation count; `u32::MAX` on an error).
#[inline(never)]
pub fn crsd_step_with(step: StepFn, taps: &TapsQ15, work: &mut Work) -> u32 {
    match step(taps, &work.b, &mut work.scratch, &mut work.c, T, T) {
        Ok(s) => s.saturated,
        Err(_) => u32::MAX,
    }
}

/// CRC-32 of the benchmark output `work.c`.
pub fn crsd_crc(work: &mut Work) -> u32 {
    samples_crc(&work.c, &mut work.bytes)
}

/// A separable Q12 step with the contract of `Q12::step_separable` (the generic step, or the firmware's DSP one).
pub type StepFn =
    fn(&TapsQ15, &[Q12Sample], &mut [Q12Sample], &mut [Q12Sample], usize, usize) -> Result<StepStats, CrsdError>;

/// The generic step as a [`StepFn`].
pub const GENERIC: StepFn = <Q12 as CrsdArith>::step_separable;

/// The whole-tile pipeline with the generic step; results into `res` (pipe_*, levels_*, centre).
pub fn pipeline(taps: &TapsQ15, table: &PhasorTable, levels: &PhaseLevels, work: &mut Work, res: &mut Results) {
    pipeline_input(table, work);
    pipeline_steps(GENERIC, taps, work, res);
    pipeline_quantise(levels, work);
    pipeline_results(work, res);
}

/// Pipeline stage 1: target amplitude x random phase -> `work.a` (T0 x T0, Q4.12).
pub fn pipeline_input(table: &PhasorTable, work: &mut Work) {
    let rp = RandomPhase::new(SEED);
    let _ = rp.fill_tile(Colour::Green, 0, 7, ORIGIN, (T0 as u32, T0 as u32), &mut work.phase);
    for (i, (s, &p)) in work.a.iter_mut().zip(work.phase.iter()).enumerate() {
        let (x, y) = (i % T0, i / T0);
        // Target amplitude 1/8 .. 1 in eighths, a diagonal pattern.
        let amp = 512 * (1 + ((3 * x + 5 * y) & 7) as i32);
        *s = mul_q15(amp, table.phasor_q15(p));
    }
}

/// Pipeline stage 2: two separable C-RSD steps `work.a` -> `work.b` -> `work.c`; saturation into `res`.
pub fn pipeline_steps(step: StepFn, taps: &TapsQ15, work: &mut Work, res: &mut Results) {
    let mut sat = 0;
    match step(taps, &work.a, &mut work.scratch, &mut work.b, T1, T1) {
        Ok(s) => sat += s.saturated,
        Err(_) => sat = u32::MAX,
    }
    match step(taps, &work.b, &mut work.scratch, &mut work.c, T, T) {
        Ok(s) => sat = sat.saturating_add(s.saturated),
        Err(_) => sat = u32::MAX,
    }
    res.pipe_sat = sat;
}

/// Pipeline stage 3: amplitude discard and the nearest TI PLM level, `work.c` -> `work.levels`.
pub fn pipeline_quantise(levels: &PhaseLevels, work: &mut Work) {
    for (f, s) in work.f.iter_mut().zip(work.c.iter()) {
        *f = Complex32::new(s.re as f32 / 4096.0, s.im as f32 / 4096.0);
    }
    let _ = quantise_field(levels, &work.f, &mut work.levels);
}

/// The pipeline's checksums and samples into `res`.
pub fn pipeline_results(work: &mut Work, res: &mut Results) {
    res.pipe_crc = samples_crc(&work.c, &mut work.bytes);
    for (b, &l) in work.bytes.iter_mut().zip(work.levels.iter()) {
        *b = l as u8;
    }
    res.levels_crc = crc32(&work.bytes[..T * T]);
    let c = work.c[(T / 2) * T + T / 2];
    res.centre = (c.re, c.im);
    res.levels_head.copy_from_slice(&work.levels[..8]);
}

/// Components uniform in `[lo, hi]` from a splitmix64 stream (test inputs for comparing two steps).
pub fn fill_random(s: &mut [Q12Sample], lo: i32, hi: i32, seed: u64) {
    let mut z = seed;
    let mut next = || {
        z = z.wrapping_add(rph_core::phase::GAMMA);
        (lo + (rph_core::phase::mix64(z) % (hi - lo + 1) as u64) as i32) as i16
    };
    for v in s.iter_mut() {
        *v = Complex::new(next(), next());
    }
}

/// The TI PLM levels at the workload's wavelength.
pub fn plm_levels() -> Option<PhaseLevels> {
    PhaseLevels::ti_plm(WAVELENGTH_M, TI_PLM_DESIGN_WAVELENGTH_M).ok()
}

/// Everything after the kernel: benchmark step once, then the pipeline.
pub fn run_all(kernel: &Kernel, work: &mut Work) -> Results {
    let mut res = Results { kernel_crc: kernel_crc(kernel), ..Results::default() };
    let taps = Q12::prepare(kernel);
    let table = PhasorTable::new();
    fill_bench_input(work, &table);
    res.crsd_sat = crsd_step(&taps, work);
    res.crsd_crc = crsd_crc(work);
    if let Some(levels) = plm_levels() {
        pipeline(&taps, &table, &levels, work, &mut res);
    }
    res
}

/// Frame width of the whole-frame run.
pub const FW: usize = 160;
/// Frame height.
pub const FH: usize = 100;
/// Layers (the default 0..6 D at 0.3 D).
pub const FLAYERS: usize = 21;
/// Field samples of its one band (`Geometry::lens().samples()`: (FW + 8)(FH + 8) + FW FH + FW (FH + 8)).
pub const FSAMPLES: usize = (FW + 8) * (FH + 8) + FW * FH + FW * (FH + 8);
/// Side of its long hop's power-of-two grid.
pub const FGRID: usize = 256;

/// The whole frame's optics: 160 x 100, 21 layers 0.25 mm apart (the kernel of [`spec`] serves every gap),
/// layer 0 at 1 mm and the last at 6 mm from the SLM (a long hop short enough for a 256 x 256 grid).
pub fn frame_optics() -> Option<Optics> {
    OpticsParams {
        width: FW as u32,
        height: FH as u32,
        far_layer_m: 1.0e-3,
        near_layer_m: 6.0e-3,
        ..OpticsParams::default()
    }
    .validate()
    .ok()
}

/// A dense synthetic MPI: every layer covers every row, amplitude 1/2..1 and alpha 0..1 in patterns; with
/// an LAE file, its scale and bias rows too (`LaeFile::row`: the firmware's LAE path).
pub struct Synthetic<'a>(pub Option<LaeFile<'a>>);

impl MpiSource for Synthetic<'_> {
    fn occupied_rows(&self, _: Colour, _: u32, _: u32) -> Option<(u32, u32)> {
        Some((0, FH as u32))
    }
    fn read_row(&self, colour: Colour, frame: u32, layer: u32, y: u32, row: SourceRow<'_>) -> Result<(), ()> {
        for (x, (a, al)) in row.amplitude.iter_mut().zip(row.alpha.iter_mut()).enumerate() {
            let x = x as u32;
            *a = 0.5 + ((3 * x + y + layer) % 8) as f32 / 16.0;
            *al = ((x + 2 * y + layer) % 4) as f32 / 3.0;
        }
        match (row.lae, &self.0) {
            (Some((scale, bias)), Some(file)) => {
                file.row((layer, frame, colour.index() as u32), y, scale, bias).map_err(|_| ())
            }
            (None, None) => Ok(()),
            _ => Err(()),
        }
    }
}

/// The period of the whole frame's tile LAE and of its phases: 32 x 20, a fifth of the frame each way.
pub const FPERIOD: (u32, u32) = (32, 20);
/// The nodes of its edge gain maps: 5 x 4 over the 160 x 100 frame.
pub const FGAIN: (u32, u32) = (5, 4);
/// Bytes of that LAE file: version 4, 21 layers x 1 frame x 2 colours (red, green), one 32 x 20 i8 tile and
/// one 5 x 4 f32 gain map each.
pub const FLAE_LEN: usize = HEADER_LEN_V4 + FLAYERS * 2 * (8 + 2 * 32 * 20 + 4 * 5 * 4) + 4;

/// The whole frame's tile LAE header: one period cell and one edge gain map per layer, bound to [`SEED`],
/// the frame optics and [`FPERIOD`].
pub fn lae_header(optics: &Optics) -> LaeHeader {
    let period = Period::new(FPERIOD.0, FPERIOD.1);
    LaeHeader {
        storage: Storage::I8,
        layers: FLAYERS as u32,
        frames: 1,
        colours: 2,
        width: FW as u32,
        height: FH as u32,
        tile_width: FPERIOD.0,
        tile_height: FPERIOD.1,
        binding: Some(LaeBinding { seed: SEED, optics: optics_fingerprint(optics), period }),
        gain_map: Some(FGAIN),
    }
}

/// Writes the whole frame's tile LAE into `buf` ([`FLAE_LEN`] bytes): per layer and colour, scale 0.75..1
/// and bias 0..0.05 in patterns over the cell, and gains 1 inside rising to 1.3 at the frame's edges.
/// Returns the file length.
pub fn write_lae(optics: &Optics, buf: &mut [u8]) -> Result<usize, LaeError> {
    let h = lae_header(optics);
    lae_write::start(&h, buf)?;
    const N: usize = (FPERIOD.0 * FPERIOD.1) as usize;
    let (mut scale, mut bias) = ([0.0f32; N], [0.0f32; N]);
    for ((l, t, c), tile) in h.records() {
        for (i, (s, b)) in scale.iter_mut().zip(bias.iter_mut()).enumerate() {
            let (x, y) = (i as u32 % FPERIOD.0, i as u32 / FPERIOD.0);
            *s = 0.75 + ((5 * x + 3 * y + l + c) % 9) as f32 / 32.0;
            *b = ((x + 7 * y + 2 * l) % 6) as f32 / 100.0;
        }
        lae_write::put_tile(&h, buf, (l, t, c), tile, &scale, &bias)?;
        if tile == (0, 0) {
            const G: usize = (FGAIN.0 * FGAIN.1) as usize;
            let mut gains = [0.0f32; G];
            for (k, g) in gains.iter_mut().enumerate() {
                let (i, j) = (k as u32 % FGAIN.0, k as u32 / FGAIN.0);
                let edge = u32::from(i == 0 || i == FGAIN.0 - 1) + u32::from(j == 0 || j == FGAIN.1 - 1);
                *g = 1.0 + 0.15 * edge as f32 + 0.01 * ((l + c) % 3) as f32;
            }
            lae_write::put_gain(&h, buf, (l, t, c), &gains)?;
        }
    }
    lae_write::finish(&h, buf)
}

/// The whole frame's buffers (about 1 MiB): one band working set, the front and SLM fields, the long hop's
/// grid and column, the level indices.
pub struct FrameBufs<'a> {
    /// Field samples, [`FSAMPLES`].
    pub samples: &'a mut [Q12Sample],
    /// Source-row reals, 4 FW (2 FW without an LAE).
    pub reals: &'a mut [f32],
    /// Front field, FW x FH.
    pub front: &'a mut [Complex32],
    /// SLM field, FW x FH.
    pub slm: &'a mut [Complex32],
    /// Long-hop grid, FGRID x FGRID.
    pub grid: &'a mut [Complex32],
    /// Long-hop column, FGRID.
    pub column: &'a mut [Complex32],
    /// Level indices, FW x FH.
    pub levels: &'a mut [u16],
}

/// Frame 0 of green through `rph_core::Plan::frame` with arithmetic `C` (`Q12`, or the firmware's
/// `Q12Dsp`), the taps `taps` for every gap, the TI PLM's levels, no skipping; level indices into
/// `bufs.levels`. With `lae` (a file of [`write_lae`]) the source gives its rows and the phases take its
/// period.
pub fn frame<C: CrsdArith<Sample = Q12Sample, Taps = TapsQ15>>(
    runner: &mut impl Runner,
    taps: &TapsQ15,
    table: &PhasorTable,
    bufs: FrameBufs<'_>,
    lae: Option<LaeFile<'_>>,
) -> Result<PipelineStats, FrameError> {
    let optics = frame_optics().ok_or(FrameError::Buffer(rph_core::LengthError::exact("optics", 0, 0)))?;
    let colour = Colour::Green;
    let levels = PhaseLevels::ti_plm_for(&optics, colour)?;
    let gaps = [*taps; FLAYERS - 1];
    let phases = RandomPhase::with_period(SEED, lae.and_then(|l| l.header().period()));
    let plan = Plan::<C> {
        geometry: Geometry::for_optics(&optics, K as u32, FH as u32, true, lae.is_some())?,
        layers: Layers { colour, phases, table, taps: &gaps, merged: &[], skip: false },
        quantiser: Quantiser { levels: Some(&levels), fast: true, level_phases: &[] },
    };
    let hop_plan = FullFrame::new(&optics, colour, 0.1)?;
    let mut hop = FullFrameHop::microfft(&hop_plan)?;
    let FrameBufs { samples, reals, front, slm, grid, column, levels: out } = bufs;
    let work = FrameWork { bands: &mut [BandWork { samples, reals }], front, slm, hop: HopWork::new(grid, column) };
    plan.frame(runner, 0, &Synthetic(lae), &mut hop, work, Output::Levels(out))
}

/// [`frame`]'s checksum and counters into `res` (without an LAE).
pub fn frame_results(stats: &Result<PipelineStats, FrameError>, levels: &[u16], res: &mut Results) {
    (res.frame_crc, res.frame_sat, res.frame_steps) = frame_lines(stats, levels);
}

/// [`frame`]'s checksum and saturations with the tile LAE into `res`.
pub fn lae_frame_results(stats: &Result<PipelineStats, FrameError>, levels: &[u16], res: &mut Results) {
    (res.lae_frame_crc, res.lae_frame_sat, _) = frame_lines(stats, levels);
}

/// The CRC-32 of the level indices (one byte each), the saturated samples and the stepped pixel-layers.
fn frame_lines(stats: &Result<PipelineStats, FrameError>, levels: &[u16]) -> (u32, u64, u64) {
    let mut crc = Crc32::new();
    for &l in levels {
        crc = crc.update(&[l as u8]);
    }
    match stats {
        Ok(s) => (crc.finish(), s.saturated, s.step_done),
        Err(_) => (crc.finish(), u64::MAX, 0),
    }
}
