//! rph-core on a Cortex-M4F under QEMU (mps2-an386): designs the recommended K = 9 kernel on the target,
//! times one Q12 separable C-RSD step and a whole-tile pipeline with QEMU's instruction counter, prints
//! the results over semihosting and compares them with `golden.txt` (written by the host test
//! `tests/tests/mcu_golden.rs`). Exit status 0 on a match, 1 on a mismatch or a panic.
//!
//! Instruction counting: QEMU runs with `-icount shift=0` (one instruction = 1 ns of virtual time) and
//! SysTick ticks at 25 MHz of that time, so one tick is 40 instructions; SysTick wraps are counted in its
//! exception handler. See docs/MCU.md.
#![no_std]
#![no_main]

mod workload;

use core::fmt::{self, Write};
use core::sync::atomic::{AtomicU32, Ordering};

use cortex_m::peripheral::syst::SystClkSource;
use cortex_m_rt::{entry, exception};
use cortex_m_semihosting::{debug, hprint, hprintln};
use num_complex::Complex;
use panic_semihosting as _;
use rph_core::crsd::{CrsdArith, Q12, Q12Sample, TapsQ15, step_separable_q12_dsp};
use rph_core::kernel::Kernel;

use workload::{StepFn, T, T0, T1, Work};

/// The Cortex-M4 DSP step (`rph_core::crsd::arm_dsp`).
const DSP: StepFn = step_separable_q12_dsp;

/// Instructions per SysTick tick under `-icount shift=0` (calibrated on a 10,000-instruction loop, docs/MCU.md).
const INSN_PER_TICK: u64 = 40;
const RELOAD: u32 = 0x00FF_FFFF;
const GOLDEN: &str = include_str!("../golden.txt");

static WRAPS: AtomicU32 = AtomicU32::new(0);

#[exception]
fn SysTick() {
    WRAPS.fetch_add(1, Ordering::Relaxed);
}

/// Ticks since start (SysTick counts down).
fn ticks() -> u64 {
    loop {
        let w = WRAPS.load(Ordering::Relaxed);
        let cur = cortex_m::peripheral::SYST::get_current();
        if WRAPS.load(Ordering::Relaxed) == w {
            return w as u64 * (RELOAD as u64 + 1) + (RELOAD - cur) as u64;
        }
    }
}

fn insns<R>(f: impl FnOnce() -> R) -> (R, u64) {
    let t0 = ticks();
    let r = f();
    (r, (ticks() - t0) * INSN_PER_TICK)
}

/// A fixed-capacity text buffer.
struct Buf {
    b: [u8; 1024],
    n: usize,
}

impl Write for Buf {
    fn write_str(&mut self, s: &str) -> fmt::Result {
        let end = self.n + s.len();
        if end > self.b.len() {
            return Err(fmt::Error);
        }
        self.b[self.n..end].copy_from_slice(s.as_bytes());
        self.n = end;
        Ok(())
    }
}

static mut WORK: Work = Work::new();

/// A band of the 1280-wide frame: width and output rows of one C-RSD step.
const BAND_W: usize = 1280;
const BAND_R: usize = 16;

/// Buffers of one band-wide step (input, scratch, the generic and the DSP output): 410 KiB.
struct Band {
    input: [Q12Sample; (BAND_W + 8) * (BAND_R + 8)],
    scratch: [Q12Sample; BAND_W * (BAND_R + 8)],
    out: [Q12Sample; BAND_W * BAND_R],
    out_dsp: [Q12Sample; BAND_W * BAND_R],
}

static mut BAND: Band = Band {
    input: [Complex::new(0, 0); (BAND_W + 8) * (BAND_R + 8)],
    scratch: [Complex::new(0, 0); BAND_W * (BAND_R + 8)],
    out: [Complex::new(0, 0); BAND_W * BAND_R],
    out_dsp: [Complex::new(0, 0); BAND_W * BAND_R],
};

/// One step over a 1280 x 16 band (unit-range random field), generic and DSP: (generic, DSP) instructions
/// and whether the outputs and saturation counts agree.
fn band_step(taps: &TapsQ15, b: &mut Band) -> (u64, u64, bool) {
    workload::fill_random(&mut b.input, -4096, 4096, 7);
    let (a, gen_insn) = insns(|| Q12::step_separable(taps, &b.input, &mut b.scratch, &mut b.out, BAND_W, BAND_R));
    let (d, dsp_insn) = insns(|| DSP(taps, &b.input, &mut b.scratch, &mut b.out_dsp, BAND_W, BAND_R));
    (gen_insn, dsp_insn, a.is_ok() && a == d && b.out == b.out_dsp)
}

/// Side of the timed 2-D FFT (microfft, f32, hardware FPU): one long-hop tile.
const FFT_N: usize = 256;

/// 2-D FFT grid (512 KiB) and its column buffer.
static mut FFT_BUF: [num_complex::Complex32; FFT_N * FFT_N] = [num_complex::Complex32::new(0.0, 0.0); FFT_N * FFT_N];
static mut FFT_COL: [num_complex::Complex32; FFT_N] = [num_complex::Complex32::new(0.0, 0.0); FFT_N];

/// Instructions of one forward and one inverse 256 x 256 2-D FFT (all rows) and the largest round-trip error.
fn fft_cost(data: &mut [num_complex::Complex32], column: &mut [num_complex::Complex32]) -> (u64, u64, f32) {
    use rph_core::longhop::{Fft2, FftSize};
    let mut src = [Complex::new(0i16, 0i16); 64];
    for (i, v) in data.iter_mut().enumerate() {
        if i % 64 == 0 {
            workload::fill_random(&mut src, -4096, 4096, i as u64);
        }
        let s = src[i % 64];
        *v = num_complex::Complex32::new(s.re as f32 / 4096.0, s.im as f32 / 4096.0);
    }
    let fft = Fft2 { x: FftSize::N256, y: FftSize::N256 };
    let (_, fwd) = insns(|| fft.transform(data, 0..FFT_N, column, false));
    let (_, inv) = insns(|| fft.transform(data, 0..FFT_N, column, true));
    let mut err = 0.0f32;
    for (i, v) in data.iter().enumerate() {
        if i % 64 == 0 {
            workload::fill_random(&mut src, -4096, 4096, i as u64);
        }
        let s = src[i % 64];
        let d = (v.re - s.re as f32 / 4096.0).abs().max((v.im - s.im as f32 / 4096.0).abs());
        err = err.max(d);
    }
    (fwd, inv, err)
}

/// The whole frame's buffers except the long-hop grid and column (which are `FFT_BUF` and `FFT_COL`):
/// field samples, source-row reals, the front and SLM fields, the level indices (about 500 KiB).
struct Pipe {
    samples: [Q12Sample; workload::FSAMPLES],
    reals: [f32; 4 * workload::FW],
    front: [num_complex::Complex32; workload::FW * workload::FH],
    slm: [num_complex::Complex32; workload::FW * workload::FH],
    levels: [u16; workload::FW * workload::FH],
}

static mut PIPE: Pipe = Pipe {
    samples: [Complex::new(0, 0); workload::FSAMPLES],
    reals: [0.0; 4 * workload::FW],
    front: [num_complex::Complex32::new(0.0, 0.0); workload::FW * workload::FH],
    slm: [num_complex::Complex32::new(0.0, 0.0); workload::FW * workload::FH],
    levels: [0; workload::FW * workload::FH],
};

/// The whole frame's tile LAE file (`workload::write_lae`).
static mut LAE_FILE: [u8; workload::FLAE_LEN] = [0; workload::FLAE_LEN];

/// The whole frame (`workload::frame`, the engine's entry point) with arithmetic `C`, with or without the
/// tile LAE: instructions per stage, and the results' frame lines.
fn frame_run<C: CrsdArith<Sample = Q12Sample, Taps = TapsQ15>>(
    taps: &TapsQ15,
    table: &rph_core::phase::PhasorTable,
    p: &mut Pipe,
    (grid, column): (&mut [num_complex::Complex32], &mut [num_complex::Complex32]),
    lae: Option<rph_core::lae::LaeFile<'_>>,
) -> ([u64; 3], Option<rph_core::PipelineStats>, workload::Results) {
    let bufs = workload::FrameBufs {
        samples: &mut p.samples,
        reals: &mut p.reals,
        front: &mut p.front,
        slm: &mut p.slm,
        grid,
        column,
        levels: &mut p.levels,
    };
    // Instructions of the pipeline, the long hop and the quantiser, from the engine's stage marks.
    let (mut last, mut stages) = (0u64, [0u64; 3]);
    let mut timed = rph_core::InOrderMarked(|stage| {
        let now = ticks() * INSN_PER_TICK;
        let i = match stage {
            rph_core::Stage::Start => 3,
            rph_core::Stage::Pipeline => 0,
            rph_core::Stage::LongHop => 1,
            rph_core::Stage::Quantise => 2,
        };
        if let Some(s) = stages.get_mut(i) {
            *s = now - last;
        }
        last = now;
    });
    let st = workload::frame::<C>(&mut timed, taps, table, bufs, lae);
    let mut res = workload::Results::default();
    match lae {
        None => workload::frame_results(&st, &p.levels, &mut res),
        Some(_) => workload::lae_frame_results(&st, &p.levels, &mut res),
    }
    (stages, st.ok(), res)
}

/// Working-set bytes of the Q12 pipeline (`rph_core::pipeline::working_set_bytes`) for a 1280 x 800 frame,
/// 21 layers, K = 9 separable, band height `r`, with or without an LAE.
fn band_working_set(r: u32, lae: bool) -> usize {
    rph_core::pipeline::Geometry::new(rph_core::pipeline::GeometryParams {
        width: 1280,
        height: 800,
        layers: 21,
        k: 9,
        band: r,
        separable: true,
        lae,
    })
    .and_then(|g| rph_core::pipeline::working_set_bytes::<Q12>(&g))
    .unwrap_or(0)
}

const PAINT: u32 = 0xA5C3_5A3C;
const PAINT_BYTES: usize = 256 * 1024;

/// Fills the `PAINT_BYTES` below the current stack pointer (unused RAM: the stack grows down from the top
/// of the 4 MiB SRAM, `.bss` sits at its bottom) with a pattern.
fn paint_stack() -> usize {
    let sp = cortex_m::register::msp::read() as usize - 64;
    let lo = sp - PAINT_BYTES;
    for a in (lo..sp).step_by(4) {
        // Unused, aligned RAM between .bss and the live stack.
        unsafe { core::ptr::write_volatile(a as *mut u32, PAINT) };
    }
    sp
}

/// Bytes of painted stack that have been overwritten since `paint_stack`.
fn stack_used(sp: usize) -> usize {
    let lo = sp - PAINT_BYTES;
    let mut a = lo;
    while a < sp && unsafe { core::ptr::read_volatile(a as *const u32) } == PAINT {
        a += 4;
    }
    sp - a
}

/// The generic and the DSP step on one `(w + 8) x (h + 8)` input (the first samples of `input`):
/// `Some(saturation count)` if both give the same outputs and counts, `None` otherwise.
fn same(
    taps: &TapsQ15,
    input: &[Q12Sample],
    scratch: &mut [Q12Sample],
    o1: &mut [Q12Sample],
    o2: &mut [Q12Sample],
    (w, h): (usize, usize),
) -> Option<u32> {
    let input = &input[..(w + 8) * (h + 8)];
    let (o1, o2) = (&mut o1[..w * h], &mut o2[..w * h]);
    o2.fill(Complex::new(0x5555, 0x5555));
    let a = Q12::step_separable(taps, input, scratch, o1, w, h);
    let b = DSP(taps, input, scratch, o2, w, h);
    match (a, b) {
        (Ok(a), Ok(b)) if a == b && o1 == o2 => Some(a.saturated),
        _ => None,
    }
}

/// Generic vs DSP on the target, bit for bit: the benchmark input, the pipeline's first step, random fields
/// over the whole fast range and random full-range (saturating) fields. Returns (cases, mismatches,
/// saturated components seen).
fn check_dsp(taps: &TapsQ15, table: &rph_core::phase::PhasorTable, work: &mut Work) -> (u32, u32, u32) {
    let (mut cases, mut bad, mut sat) = (0u32, 0u32, 0u32);
    let mut tally = |r: Option<u32>| {
        cases += 1;
        match r {
            Some(s) => sat += s,
            None => bad += 1,
        }
    };
    workload::fill_bench_input(work, table);
    tally(same(taps, &work.b, &mut work.scratch, &mut work.c, &mut work.d, (T, T)));
    workload::pipeline_input(table, work);
    tally(same(taps, &work.a, &mut work.scratch, &mut work.b, &mut work.d, (T1, T1)));
    for seed in 0..4u64 {
        // The fast path's whole input range, then the full Q4.12 range (saturates: generic fallback).
        workload::fill_random(&mut work.b, -8192, 8191, 100 + seed);
        tally(same(taps, &work.b, &mut work.scratch, &mut work.c, &mut work.d, (T, T)));
        workload::fill_random(&mut work.b, -32768, 32767, 200 + seed);
        tally(same(taps, &work.b, &mut work.scratch, &mut work.c, &mut work.d, (T, T)));
    }
    // Odd pair counts (the unrolled loop's odd entry), the smallest tile, an odd width (generic fallback).
    for (w, h) in [(30, 31), (2, 1), (6, 5), (31, 8)] {
        workload::fill_random(&mut work.b, -8192, 8191, 300 + w as u64);
        tally(same(taps, &work.b, &mut work.scratch, &mut work.c, &mut work.d, (w, h)));
    }
    let _ = T0;
    workload::fill_bench_input(work, table);
    (cases, bad, sat)
}

#[entry]
fn main() -> ! {
    let mut cp = cortex_m::Peripherals::take().unwrap();
    cp.SYST.set_clock_source(SystClkSource::Core);
    cp.SYST.set_reload(RELOAD);
    cp.SYST.clear_current();
    cp.SYST.enable_interrupt();
    cp.SYST.enable_counter();
    // The only reference to WORK, taken once.
    #[allow(static_mut_refs)]
    let work: &'static mut Work = unsafe { &mut WORK };

    // CPUID part number: 0xC24 Cortex-M4, 0xC27 Cortex-M7.
    let part = (cp.CPUID.base.read() >> 4) & 0xFFF;
    let core_name = match part {
        0xC24 => "Cortex-M4F (QEMU mps2-an386)",
        0xC27 => "Cortex-M7 (QEMU mps2-an500)",
        _ => "unknown core",
    };
    hprintln!("rph-mcu: {}, CPUID part {:#x}, rph-core {}", core_name, part, env!("CARGO_PKG_VERSION"));
    let sp = paint_stack();
    let (kernel, design_insn) = insns(|| Kernel::design(&workload::spec()));
    let design_stack = stack_used(sp);
    let kernel = match kernel {
        Ok(k) => k,
        Err(e) => {
            hprintln!("kernel design failed: {}", e);
            exit(false)
        }
    };
    hprintln!(
        "kernel design (K = 9 separable band fit, f64): {} instructions, {} bytes of stack",
        design_insn,
        design_stack
    );

    let sp = paint_stack();
    let res = workload::run_all(&kernel, work);
    hprintln!("workload stack: {} bytes (plus the {} bytes of static buffers)", stack_used(sp), size_of::<Work>());

    // Timing: the benchmark step again, several times (the same input, so the same output).
    let taps = Q12::prepare(&kernel);
    hprintln!(
        "wide (i64) accumulator: 2-D {}, separable {}",
        taps.uses_wide_accumulator().0,
        taps.uses_wide_accumulator().1
    );
    const REPS: u64 = 4;
    let (_, step_insn) = insns(|| {
        for _ in 0..REPS {
            core::hint::black_box(workload::crsd_step(core::hint::black_box(&taps), work));
        }
    });
    let px = REPS * (T * T) as u64;
    hprintln!(
        "crsd separable K=9 Q12 step, {}x{} tile: {} instructions per step, {}.{:02} per output pixel-layer",
        T,
        T,
        step_insn / REPS,
        step_insn / px,
        (step_insn % px) * 100 / px
    );
    let (dsp_cases, dsp_bad, dsp_sat) = check_dsp(&taps, &rph_core::phase::PhasorTable::new(), work);
    hprintln!(
        "dsp step vs generic on the target: {} inputs, {} differ (outputs or saturation counts); {} saturated \
         components in the full-range inputs (generic fallback)",
        dsp_cases,
        dsp_bad,
        dsp_sat
    );
    let (_, dsp_insn) = insns(|| {
        for _ in 0..REPS {
            core::hint::black_box(workload::crsd_step_with(DSP, core::hint::black_box(&taps), work));
        }
    });
    hprintln!(
        "crsd separable K=9 Q12 DSP step, {}x{} tile: {} instructions per step, {}.{:02} per output pixel-layer",
        T,
        T,
        dsp_insn / REPS,
        dsp_insn / px,
        (dsp_insn % px) * 100 / px
    );
    let dsp_crc_ok =
        workload::crsd_step_with(DSP, &taps, work) == res.crsd_sat && workload::crsd_crc(work) == res.crsd_crc;
    #[allow(static_mut_refs)]
    let band: &'static mut Band = unsafe { &mut BAND };
    let (band_gen, band_dsp, band_ok) = band_step(&taps, band);
    let bpx = (BAND_W * BAND_R) as u64;
    hprintln!(
        "band step {}x{} (K=9, Q12): generic {} ({} per pixel-layer), DSP {} ({}.{:02} per pixel-layer), identical: {}",
        BAND_W,
        BAND_R,
        band_gen,
        band_gen / bpx,
        band_dsp,
        band_dsp / bpx,
        (band_dsp % bpx) * 100 / bpx,
        band_ok
    );
    for r in [1u32, 8, 16, 32, 64, 800] {
        hprintln!(
            "pipeline working set, 1280x800, 21 layers, K=9 separable, band {} rows: {} bytes ({} with LAE)",
            r,
            band_working_set(r, false),
            band_working_set(r, true)
        );
    }
    #[allow(static_mut_refs)]
    let (fft_buf, fft_col) = unsafe { (&mut FFT_BUF, &mut FFT_COL) };
    let (fwd, inv, fft_err) = fft_cost(fft_buf, fft_col);
    let fpx = (FFT_N * FFT_N) as u64;
    hprintln!(
        "2-D FFT {}x{} (microfft f32): forward {} ({} per sample), inverse {} ({} per sample), round trip max error {:e}",
        FFT_N,
        FFT_N,
        fwd,
        fwd / fpx,
        inv,
        inv / fpx,
        fft_err
    );
    // The whole frame through the engine's entry point, generic and DSP step (the grid reuses FFT_BUF).
    #[allow(static_mut_refs)]
    let (pipe, fft_buf, fft_col): (&'static mut Pipe, _, _) = unsafe { (&mut PIPE, &mut FFT_BUF, &mut FFT_COL) };
    let table = rph_core::phase::PhasorTable::new();
    let (gen_n, gen_st, gen_res) = frame_run::<Q12>(&taps, &table, pipe, (fft_buf, fft_col), None);
    let (dsp_n, dsp_st, dsp_res) = frame_run::<rph_core::crsd::Q12Dsp>(&taps, &table, pipe, (fft_buf, fft_col), None);
    let pipe_ok = gen_st.is_some() && gen_st == dsp_st && gen_res == dsp_res;
    let mut res = res;
    (res.frame_crc, res.frame_sat, res.frame_steps) = (dsp_res.frame_crc, dsp_res.frame_sat, dsp_res.frame_steps);
    // The same frame with the tile LAE (format version 4: cell and edge gain map, periodic phases): what
    // applying it costs.
    #[allow(static_mut_refs)]
    let lae_buf = unsafe { &mut LAE_FILE };
    let written = workload::frame_optics().map(|o| workload::write_lae(&o, lae_buf));
    let lae = rph_core::lae::LaeFile::parse(lae_buf).ok();
    let (lae_n, lae_st, lae_res) = frame_run::<rph_core::crsd::Q12Dsp>(&taps, &table, pipe, (fft_buf, fft_col), lae);
    (res.lae_frame_crc, res.lae_frame_sat) = (lae_res.lae_frame_crc, lae_res.lae_frame_sat);
    if let Some(st) = lae_st {
        let sd = st.step_done.max(1);
        hprintln!(
            "whole frame with the tile LAE (version 4, {} bytes, {}x{} cell, {}x{} gain map, written {:?}): \
             pipeline DSP {} instructions ({} per step pixel-layer; {:+} against no LAE, {:+.1} %); long hop {}; quantise {}",
            workload::FLAE_LEN,
            workload::FPERIOD.0,
            workload::FPERIOD.1,
            workload::FGAIN.0,
            workload::FGAIN.1,
            written.map(|w| w.is_ok()),
            lae_n[0],
            lae_n[0] / sd,
            lae_n[0] as i64 - dsp_n[0] as i64,
            100.0 * (lae_n[0] as f64 / dsp_n[0].max(1) as f64 - 1.0),
            lae_n[1],
            lae_n[2]
        );
    }
    if let Some(st) = dsp_st {
        let sd = st.step_done.max(1);
        hprintln!(
            "whole frame {}x{}, {} layers (rph_core::Plan::frame: K=9 separable Q12 one band, microfft {}x{} long hop, \
             TI PLM levels): pipeline generic {} instructions ({} per step pixel-layer), DSP {} ({}); long hop {}; \
             quantise {}; {} step and {} composite pixel-layers; saturated {}; identical: {}",
            workload::FW,
            workload::FH,
            workload::FLAYERS,
            workload::FGRID,
            workload::FGRID,
            gen_n[0],
            gen_n[0] / sd,
            dsp_n[0],
            dsp_n[0] / sd,
            dsp_n[1],
            dsp_n[2],
            st.step_done,
            st.composite_done,
            st.saturated,
            pipe_ok
        );
    }
    // For comparison: the 2-D step of the same kernel (81 taps; i64 accumulator for these taps).
    let (_, step2_insn) = insns(|| core::hint::black_box(Q12::step(&taps, &work.b, &mut work.c, T, T)));
    hprintln!(
        "crsd 2-D K=9 Q12 step, {}x{} tile: {} instructions, {} per output pixel-layer",
        T,
        T,
        step2_insn,
        step2_insn / (T * T) as u64
    );
    let table = rph_core::phase::PhasorTable::new();
    let levels = workload::plm_levels().unwrap();
    let mut r2 = res;
    let (_, pipe_insn) = insns(|| workload::pipeline(&taps, &table, &levels, work, &mut r2));
    hprintln!(
        "pipeline (phase, 2 steps 48->40->32, discard, TI PLM quantise): {} instructions, {} per output pixel",
        pipe_insn,
        pipe_insn / (T * T) as u64
    );
    // The same pipeline with the DSP step, stage by stage.
    let mut r3 = res;
    let (_, in_insn) = insns(|| workload::pipeline_input(&table, work));
    let (_, st_insn) = insns(|| workload::pipeline_steps(DSP, &taps, work, &mut r3));
    let (_, q_insn) = insns(|| workload::pipeline_quantise(&levels, work));
    workload::pipeline_results(work, &mut r3);
    hprintln!(
        "pipeline with the DSP step: input (amplitude x random phase, 48x48) {}, 2 DSP steps {}, discard + \
         quantise (32x32) {} instructions; {} per output pixel",
        in_insn,
        st_insn,
        q_insn,
        (in_insn + st_insn + q_insn) / (T * T) as u64
    );
    let (_, table_insn) = insns(|| core::hint::black_box(rph_core::phase::PhasorTable::new()));
    hprintln!("phasor table build: {} instructions", table_insn);

    let mut out = Buf { b: [0; 1024], n: 0 };
    let _ = res.write_lines(&mut out);
    let ours = core::str::from_utf8(&out.b[..out.n]).unwrap_or("");
    hprint!("{}", ours);
    let mut bad = 0u32;
    let mut checked = 0u32;
    for line in GOLDEN.lines().map(str::trim).filter(|l| !l.is_empty() && !l.starts_with('#')) {
        checked += 1;
        if !ours.lines().any(|o| o == line) {
            bad += 1;
            hprintln!("MISMATCH golden `{}`", line);
        }
    }
    if r2 != res {
        bad += 1;
        hprintln!("MISMATCH the timed pipeline rerun differs from the first run");
    }
    if r3 != res {
        bad += 1;
        hprintln!("MISMATCH the pipeline with the DSP step differs from the generic one");
    }
    if dsp_bad != 0 || !dsp_crc_ok || !band_ok || !pipe_ok {
        bad += 1;
        hprintln!("MISMATCH the DSP step differs from the generic step");
    }
    if bad == 0 && checked > 0 {
        hprintln!("MCU GOLDEN PASS ({} values)", checked);
        exit(true)
    } else {
        hprintln!("MCU GOLDEN FAIL ({} of {} values differ)", bad, checked);
        exit(false)
    }
}

/// Semihosting exit (QEMU's exit status 0 or 1); never returns.
fn exit(ok: bool) -> ! {
    debug::exit(if ok { debug::EXIT_SUCCESS } else { debug::EXIT_FAILURE });
    loop {
        cortex_m::asm::wfi();
    }
}
