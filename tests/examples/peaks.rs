//! This machine's measured peaks, the denominators of the operation floor in docs/BENCHMARKS.md:
//! - i16 x i16 -> i32 multiply-accumulates per second: a plain dot-product loop over 8 KiB (L1-resident)
//!   that the compiler vectorises (`pmaddwd` at the baseline SSE2; AVX2 via a `target_feature` copy where
//!   the CPU has it), one thread and one thread per core;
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

/// MACs per second of `REPS` dot products on each of `threads` threads.
fn macs(threads: usize, avx2: bool) -> f64 {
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
                    let d = if avx2 {
                        // SAFETY: only called when the CPU reports AVX2 (checked in main).
                        unsafe { dot_avx2(x, y) }
                    } else {
                        dot(x, y)
                    };
                    #[cfg(not(target_arch = "x86_64"))]
                    let d = dot(x, y);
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
    println!("{cores} cores, AVX2 {avx2}");
    println!("| peak | 1 thread | {cores} threads |");
    println!("|---|---|---|");
    println!(
        "| i16 MAC, baseline (SSE2) | {:.2} G/s | {:.2} G/s |",
        best(|| macs(1, false)) / 1e9,
        best(|| macs(cores, false)) / 1e9
    );
    if avx2 {
        println!(
            "| i16 MAC, AVX2 | {:.2} G/s | {:.2} G/s |",
            best(|| macs(1, true)) / 1e9,
            best(|| macs(cores, true)) / 1e9
        );
    }
    println!(
        "| memcpy 256 MiB (read + write) | {:.1} GB/s | {:.1} GB/s |",
        best(|| copy(1)) / 1e9,
        best(|| copy(cores)) / 1e9
    );
}
