//! Criterion benches of the core kernels at the display's size: one C-RSD step of a 1280 x 800 layer
//! (Q4.12 and f32, separable and 2-D, K = 9), the long hop (one 1024-point overlap-save tile and the
//! full 2048 x 2048 frame), amplitude discard and quantisation of a frame, and the whole pipeline for one
//! colour of a 320 x 200, 21-layer frame. Kept short (10 samples, 2 s each) so that `cargo bench -p
//! rph-core` finishes in a few minutes on 2 cores.

use std::hint::black_box;
use std::time::Duration;

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use num_complex::{Complex32, Complex64};
use rph_core::crsd::{CrsdArith, F32, Isa, Q12, Simd, tile_lengths};
use rph_core::kernel::{Kernel, KernelSpec};
use rph_core::longhop::{FftSize, FullFrame, HopWork, Tiled};
use rph_core::optics::{Colour, Optics, OpticsParams};
use rph_core::phase::{PhasorTable, RandomPhase};
use rph_core::pipeline::{Frame, Geometry, Layers, MpiSource, SourceRow, run};
use rph_core::quantise::{PhaseLevels, quantise_field, quantise_field_fast};

const W: usize = 1280;
const H: usize = 800;

/// A deterministic field of modulus below 1 (so Q4.12 never saturates): a hash per sample.
fn field(n: usize) -> Vec<Complex64> {
    (0..n as u64)
        .map(|i| {
            let h = i.wrapping_mul(0x9E37_79B9_7F4A_7C15).rotate_left(17).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            let a = (h >> 40) as f64 / (1u64 << 24) as f64;
            let p = (h & 0xFFFF) as f64 / 65536.0 * std::f64::consts::TAU;
            Complex64::from_polar(0.5 * a, p)
        })
        .collect()
}

fn kernel(separable: bool) -> Kernel {
    let spec = KernelSpec { separable, ..KernelSpec::recommended(0.25e-3, 520e-9, 10.8e-6) };
    Kernel::design(&spec).expect("recommended kernel")
}

fn step_bench<C: CrsdArith>(c: &mut Criterion, name: &str) {
    let mut g = c.benchmark_group("crsd_step_1280x800_k9");
    g.throughput(Throughput::Elements((W * H) as u64));
    for separable in [true, false] {
        let taps = C::prepare(&kernel(separable));
        let (ni, ns, no) = tile_lengths(9, W, H).expect("lengths");
        let input: Vec<C::Sample> = field(ni).into_iter().map(|v| C::from_c64(v).0).collect();
        let mut scratch = vec![C::Sample::default(); ns];
        let mut out = vec![C::Sample::default(); no];
        let id = BenchmarkId::new(name, if separable { "separable" } else { "2-D" });
        g.bench_function(id, |b| {
            b.iter(|| {
                if separable {
                    C::step_separable(&taps, black_box(&input), &mut scratch, &mut out, W, H).expect("step")
                } else {
                    C::step(&taps, black_box(&input), &mut out, W, H).expect("step")
                }
            })
        });
    }
    g.finish();
}

/// The Q4.12 separable step on each x86 SIMD pass the CPU has (the same bits; the default above is SSE2,
/// the host's taps carry the best level it detects).
#[cfg(target_arch = "x86_64")]
fn simd_bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("crsd_step_1280x800_k9");
    g.throughput(Throughput::Elements((W * H) as u64));
    let (ni, ns, no) = tile_lengths(9, W, H).expect("lengths");
    let input: Vec<_> = field(ni).into_iter().map(|v| Q12::from_c64(v).0).collect();
    let mut scratch = vec![Default::default(); ns];
    let mut out = vec![Default::default(); no];
    for (name, level) in [("q4.12 avx2", 1), ("q4.12 avx-512 vnni", 2)] {
        let Some(simd) = simd_level(level) else { continue };
        let taps = Q12::prepare(&kernel(true)).with_simd(simd);
        g.bench_function(BenchmarkId::new(name, "separable"), |b| {
            b.iter(|| Q12::step_separable(&taps, black_box(&input), &mut scratch, &mut out, W, H).expect("step"))
        });
    }
    g.finish();
}

#[cfg(not(target_arch = "x86_64"))]
fn simd_bench(_: &mut Criterion) {}

fn crsd(c: &mut Criterion) {
    step_bench::<Q12>(c, "q4.12");
    simd_bench(c);
    step_bench::<F32>(c, "f32");
    in_place_bench(c);
    composite_bench(c);
}

/// The token of one SIMD level for the x86 passes and the row compositing (0 SSE2, 1 AVX2, 2 AVX-512);
/// `None` where the CPU lacks it.
fn simd_level(level: u8) -> Option<Simd> {
    let isa = *[Isa::Base, Isa::Avx2, Isa::Avx512Vnni].get(level as usize)?;
    Simd::available().find(|s| s.isa() == isa)
}

/// The separable Q4.12 step of one layer as the pipeline ran it before (into a buffer, then copied into
/// the padded field) and in place (written into the field), AVX-512 where the CPU has it.
fn in_place_bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("crsd_step_1280x800_k9_into_field");
    g.throughput(Throughput::Elements((W * H) as u64));
    let simd = simd_level(2).or_else(|| simd_level(1)).unwrap_or(Simd::BASE);
    let taps = Q12::prepare(&kernel(true)).with_simd(simd);
    let (ni, ns, no) = tile_lengths(9, W, H).expect("lengths");
    let tile: Vec<_> = field(ni).into_iter().map(|v| Q12::from_c64(v).0).collect();
    let iw = W + 8;
    let mut scratch = vec![Default::default(); ns];
    let mut out = vec![Default::default(); no];
    let mut field_a = tile.clone();
    g.bench_function(BenchmarkId::new("q4.12", "buffer + copy"), |b| {
        b.iter(|| {
            let st = Q12::step_separable(&taps, black_box(&field_a), &mut scratch, &mut out, W, H).expect("step");
            for (y, src) in out.chunks_exact(W).enumerate() {
                let o = (y + 4) * iw + 4;
                field_a[o..o + W].copy_from_slice(src);
            }
            st
        })
    });
    let mut field_b = tile.clone();
    g.bench_function(BenchmarkId::new("q4.12", "in place"), |b| {
        b.iter(|| {
            Q12::step_separable_in_place(&taps, black_box(&mut field_b), &mut scratch, W, H)
                .expect("in place")
                .expect("step")
        })
    });
    g.finish();
}

/// Compositing one fully covered 1280 x 800 layer (alpha 0.75, amplitude 0.5, no LAE) into a Q4.12
/// field: the scalar loop over `Q12::blend` and the row in blocks at each SIMD level.
fn composite_bench(c: &mut Criterion) {
    use rph_core::crsd::{RowSource, composite_row_q12, composite_row_scalar};
    let mut g = c.benchmark_group("composite_1280x800_q4.12");
    g.throughput(Throughput::Elements((W * H) as u64));
    let table = PhasorTable::new();
    let key = RandomPhase::new(1).plane_key(Colour::Green, 0, 3);
    let alpha = vec![0.75f32; W];
    let amp = vec![0.5f32; W];
    let mut f: Vec<_> = field(W * H).into_iter().map(|v| Q12::from_c64(v).0).collect();
    let row = RowSource { amplitude: &amp, alpha: &alpha, lae: None };
    g.bench_function("scalar blend", |b| {
        b.iter(|| {
            (0..H)
                .map(|y| composite_row_scalar::<Q12>(&mut f[y * W..(y + 1) * W], row, key, y as u32, &table))
                .sum::<u32>()
        })
    });
    for (level, name) in [(0u8, "row sse2"), (1, "row avx2"), (2, "row avx-512")] {
        let Some(simd) = simd_level(level) else { continue };
        g.bench_function(name, |b| {
            b.iter(|| {
                (0..H)
                    .map(|y| composite_row_q12(&mut f[y * W..(y + 1) * W], row, key, y as u32, &table, simd))
                    .sum::<u32>()
            })
        });
    }
    g.finish();
}

fn optics(width: u32, height: u32) -> Optics {
    OpticsParams { width, height, ..OpticsParams::default() }.validate().expect("optics")
}

fn long_hop(c: &mut Criterion) {
    let mut g = c.benchmark_group("long_hop_green");
    let full = optics(W as u32, H as u32);
    let input: Vec<Complex32> = field(W * H).into_iter().map(|v| Complex32::new(v.re as f32, v.im as f32)).collect();
    let mut output = vec![Complex32::new(0.0, 0.0); W * H];
    let tile = FftSize::new(1024).expect("1024");
    // One tile: a frame exactly one output block across and down.
    let probe = Tiled::new(&full, Colour::Green, 0.1, 1e-3, tile).expect("tiled hop");
    let b = probe.block();
    let one = optics(b as u32, b as u32);
    let tiled = Tiled::new(&one, Colour::Green, 0.1, 1e-3, tile).expect("tiled hop");
    let tin: Vec<Complex32> = input.iter().copied().cycle().take(b * b).collect();
    let mut tout = vec![Complex32::new(0.0, 0.0); b * b];
    let (mut buf, mut col) = (vec![Complex32::new(0.0, 0.0); tiled.tile_len()], vec![Complex32::new(0.0, 0.0); 1024]);
    g.bench_function(format!("one 1024 tile ({b} x {b} block, halo {})", tiled.halo()), |bch| {
        bch.iter(|| tiled.run(black_box(&tin), &mut tout, HopWork::new(&mut buf, &mut col)).expect("hop"))
    });
    let hop = FullFrame::new(&full, Colour::Green, 0.0).expect("full hop");
    let (gw, gh) = hop.grid();
    let mut work = vec![Complex32::new(0.0, 0.0); hop.work_len()];
    let mut column = vec![Complex32::new(0.0, 0.0); hop.column_len()];
    let fft = hop.microfft().expect("power-of-two grid");
    g.bench_function(format!("full frame 1280 x 800 ({gw} x {gh})"), |bch| {
        bch.iter(|| hop.run(&fft, black_box(&input), &mut output, HopWork::new(&mut work, &mut column)).expect("hop"))
    });
    g.finish();
}

fn quantiser(c: &mut Criterion) {
    let mut g = c.benchmark_group("quantise_1280x800");
    g.throughput(Throughput::Elements((W * H) as u64));
    let input: Vec<Complex32> = field(W * H).into_iter().map(|v| Complex32::new(v.re as f32, v.im as f32)).collect();
    let mut out = vec![0u16; W * H];
    let plm = PhaseLevels::ti_plm_for(&optics(W as u32, H as u32), Colour::Green).expect("levels");
    let u8l = PhaseLevels::uniform(8).expect("levels");
    for (name, levels) in [("TI PLM 16 levels", &plm), ("uniform 256 levels", &u8l)] {
        g.bench_function(name, |b| b.iter(|| quantise_field(levels, black_box(&input), &mut out).expect("quantise")));
        // The polynomial phase (no atan2) and the reduced nearest level (no fmod): what the host engine runs.
        g.bench_function(format!("{name}, fast phase"), |b| {
            b.iter(|| quantise_field_fast(levels, black_box(&input), &mut out).expect("quantise"))
        });
    }
    g.finish();
}

/// A synthetic 21-layer MPI: each layer a band of rows (a fifth of the frame, moving down with depth)
/// fully covered, amplitude a hash of the pixel; layer 0 fully covered (a wall).
struct Bands {
    w: usize,
    h: usize,
}

impl MpiSource for Bands {
    fn occupied_rows(&self, _: Colour, _: u32, layer: u32) -> Option<(u32, u32)> {
        if layer == 0 {
            return Some((0, self.h as u32));
        }
        let lo = (layer as usize * self.h / 25) as u32;
        Some((lo, (lo + self.h as u32 / 5).min(self.h as u32)))
    }
    fn read_row(&self, c: Colour, f: u32, layer: u32, y: u32, row: SourceRow<'_>) -> Result<(), ()> {
        let inside = self.occupied_rows(c, f, layer).is_some_and(|(lo, hi)| (lo..hi).contains(&y));
        for (x, (a, al)) in row.amplitude.iter_mut().zip(row.alpha.iter_mut()).enumerate() {
            *a = ((x * 7 + y as usize * 13 + layer as usize * 3) % 17) as f32 / 17.0;
            *al = if inside { 1.0 } else { 0.0 };
        }
        let _ = self.w;
        Ok(())
    }
}

fn pipeline(c: &mut Criterion) {
    let mut g = c.benchmark_group("pipeline_frame_320x200_21_layers_green");
    let o = optics(320, 200);
    let kernels: Vec<Kernel> = o
        .layers()
        .skip(1)
        .map(|l| {
            Kernel::design(&KernelSpec::recommended(l.gap_before_m, o.wavelength(Colour::Green), o.pitch()))
                .expect("kernel")
        })
        .collect();
    let src = Bands { w: 320, h: 200 };
    let table = PhasorTable::new();
    let hop = FullFrame::new(&o, Colour::Green, 0.0).expect("hop");
    let levels = PhaseLevels::ti_plm_for(&o, Colour::Green).expect("levels");
    #[allow(clippy::too_many_arguments)]
    fn frame<C: CrsdArith>(
        g: &mut criterion::BenchmarkGroup<'_, criterion::measurement::WallTime>,
        name: &str,
        o: &Optics,
        kernels: &[Kernel],
        src: &Bands,
        table: &PhasorTable,
        hop: &FullFrame,
        levels: &PhaseLevels,
    ) {
        let taps: Vec<C::Taps> = kernels.iter().map(C::prepare).collect();
        let geo = Geometry::for_optics(o, 9, u32::MAX, true, false).expect("geometry");
        let lens = geo.lens().expect("lens");
        let mut samples = vec![C::Sample::default(); lens.samples()];
        let mut reals = vec![0.0f32; lens.reals];
        let n = 320 * 200;
        let (mut front, mut slm) = (vec![Complex32::new(0.0, 0.0); n], vec![Complex32::new(0.0, 0.0); n]);
        let mut work = vec![Complex32::new(0.0, 0.0); hop.work_len()];
        let mut column = vec![Complex32::new(0.0, 0.0); hop.column_len()];
        let fft = hop.microfft().expect("power-of-two grid");
        let mut out = vec![0u16; n];
        g.bench_function(name, |b| {
            b.iter(|| {
                let f = Frame::<C> {
                    layers: Layers {
                        colour: Colour::Green,
                        phases: RandomPhase::new(1),
                        table,
                        taps: &taps,
                        skip: true,
                        merged: &[],
                    },
                    frame: 0,
                };
                run::<C, _>(&geo, &f, src, &mut samples, &mut reals, &mut front).expect("pipeline");
                hop.run(&fft, &front, &mut slm, HopWork::new(&mut work, &mut column)).expect("hop");
                quantise_field(levels, &slm, &mut out).expect("quantise");
            })
        });
    }
    frame::<Q12>(&mut g, "q4.12 separable K9 + long hop + quantise", &o, &kernels, &src, &table, &hop, &levels);
    frame::<F32>(&mut g, "f32 separable K9 + long hop + quantise", &o, &kernels, &src, &table, &hop, &levels);
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(10).measurement_time(Duration::from_secs(2)).warm_up_time(Duration::from_millis(500));
    targets = crsd, long_hop, quantiser, pipeline
}
criterion_main!(benches);
