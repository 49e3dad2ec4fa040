//! This machine's measured peaks, the denominators of the operation floor in docs/BENCHMARKS_HISTORY.md:
//! - i16 x i16 -> i32 multiply-accumulates per second: a plain dot-product loop over 8 KiB (L1-resident)
//!   that the compiler vectorises (`pmaddwd` at the baseline SSE2; AVX2 via a `target_feature` copy where
//!   the CPU has it), one thread and one thread per core; and with AVX-512 VNNI, `vpdpwssd` (32 MACs
//!   per instruction) over four independent accumulators (its latency hidden), written with intrinsics;
//! - memory copy bandwidth: `copy_from_slice` of 256 MiB (bytes read + bytes written per second), one
//!   thread and one per core on disjoint halves.
//!
//! `cargo run --release -p rph-tests --example peaks` (best of 5 runs each; the machine is shared).

use std::hint::black_box;
use std::time::Instant;

const N: usize = 4096; // i16 values per vector: 8 KiB each, both in L1
const REPS: usize = 20_000;

fn dot(a: &[i16], b: &[i16]) -> i32 {
    a.iter().zip(b).fold(0i32, |s, (&x, &y)| s.wrapping_add(x as i32 * y as i32))
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn dot_avx2(a: &[i16], b: &[i16]) -> i32 {
    a.iter().zip(b).fold(0i32, |s, (&x, &y)| s.wrapping_add(x as i32 * y as i32))
}

/// The dot product with `vpdpwssd`, four accumulators of sixteen i32 lanes (N is a multiple of 128).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx512bw,avx512vnni")]
fn dot_vnni(a: &[i16], b: &[i16]) -> i32 {
    use std::arch::x86_64::*;
    assert!(a.len() == b.len() && a.len().is_multiple_of(128));
    let mut acc = [_mm512_setzero_si512(); 4];
    for (x, y) in a.chunks_exact(128).zip(b.chunks_exact(128)) {
        for (j, acc) in acc.iter_mut().enumerate() {
            // SAFETY: each load reads 32 i16 inside the 128-sample chunk.
            let (u, v) = unsafe {
                (
                    _mm512_loadu_si512(x[32 * j..].as_ptr() as *const __m512i),
                    _mm512_loadu_si512(y[32 * j..].as_ptr() as *const __m512i),
                )
            };
            *acc = _mm512_dpwssd_epi32(*acc, u, v);
        }
    }
    let s = _mm512_add_epi32(_mm512_add_epi32(acc[0], acc[1]), _mm512_add_epi32(acc[2], acc[3]));
    _mm512_reduce_add_epi32(s)
}

/// Which dot product.
#[derive(Clone, Copy, PartialEq)]
enum Isa {
    Baseline,
    Avx2,
    Vnni,
}

/// MACs per second of `REPS` dot products on each of `threads` threads.
fn macs(threads: usize, isa: Isa) -> f64 {
    let a: Vec<i16> = (0..N).map(|i| (i * 7 % 1000) as i16 - 500).collect();
    let b: Vec<i16> = (0..N).map(|i| (i * 13 % 1000) as i16 - 500).collect();
    let t = Instant::now();
    std::thread::scope(|s| {
        for _ in 0..threads {
            s.spawn(|| {
                let mut acc = 0i32;
                for _ in 0..REPS {
                    let (x, y) = (black_box(&a[..]), black_box(&b[..]));
                    #[cfg(target_arch = "x86_64")]
                    let d = match isa {
                        // SAFETY: only called when the CPU reports the features (checked in main).
                        Isa::Avx2 => unsafe { dot_avx2(x, y) },
                        // SAFETY: as above.
                        Isa::Vnni => unsafe { dot_vnni(x, y) },
                        Isa::Baseline => dot(x, y),
                    };
                    #[cfg(not(target_arch = "x86_64"))]
                    let d = {
                        let _ = isa;
                        dot(x, y)
                    };
                    acc = acc.wrapping_add(d);
                }
                black_box(acc);
            });
        }
    });
    (threads * N * REPS) as f64 / t.elapsed().as_secs_f64()
}

/// Bytes moved (read + written) per second copying 256 MiB, split over `threads`.
fn copy(threads: usize) -> f64 {
    let n = 256 << 20;
    let src = vec![1u8; n];
    let mut dst = vec![0u8; n];
    dst.copy_from_slice(&src); // fault the pages in before timing
    let t = Instant::now();
    std::thread::scope(|s| {
        for (d, c) in dst.chunks_mut(n / threads).zip(src.chunks(n / threads)) {
            s.spawn(move || d.copy_from_slice(black_box(c)));
        }
    });
    black_box(&dst);
    2.0 * n as f64 / t.elapsed().as_secs_f64()
}

fn best(f: impl Fn() -> f64) -> f64 {
    (0..5).map(|_| f()).fold(0.0, f64::max)
}

fn main() {
    let cores = std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1);
    #[cfg(target_arch = "x86_64")]
    let avx2 = std::is_x86_feature_detected!("avx2");
    #[cfg(not(target_arch = "x86_64"))]
    let avx2 = false;
    #[cfg(target_arch = "x86_64")]
    let vnni = std::is_x86_feature_detected!("avx512f")
        && std::is_x86_feature_detected!("avx512bw")
        && std::is_x86_feature_detected!("avx512vnni");
    #[cfg(not(target_arch = "x86_64"))]
    let vnni = false;
    println!("{cores} cores, AVX2 {avx2}, AVX-512 VNNI {vnni}");
    println!("| peak | 1 thread | {cores} threads |");
    println!("|---|---|---|");
    println!(
        "| i16 MAC, baseline (SSE2) | {:.2} G/s | {:.2} G/s |",
        best(|| macs(1, Isa::Baseline)) / 1e9,
        best(|| macs(cores, Isa::Baseline)) / 1e9
    );
    if avx2 {
        println!(
            "| i16 MAC, AVX2 | {:.2} G/s | {:.2} G/s |",
            best(|| macs(1, Isa::Avx2)) / 1e9,
            best(|| macs(cores, Isa::Avx2)) / 1e9
        );
    }
    if vnni {
        println!(
            "| i16 MAC, AVX-512 VNNI (vpdpwssd) | {:.2} G/s | {:.2} G/s |",
            best(|| macs(1, Isa::Vnni)) / 1e9,
            best(|| macs(cores, Isa::Vnni)) / 1e9
        );
    }
    println!(
        "| memcpy 256 MiB (read + write) | {:.1} GB/s | {:.1} GB/s |",
        best(|| copy(1)) / 1e9,
        best(|| copy(cores)) / 1e9
    );
}
