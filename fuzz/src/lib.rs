//! Helpers shared by the fuzz targets: builders of well-formed core inputs from arbitrary values, so that
//! the numeric targets reach the arithmetic instead of stopping at a format check.

use rph_core::crc::crc32;
use rph_core::kernel::{self, Design, Kernel, MAX_K, MAX_R, q15_bits};

/// A kernel side from any byte: one of `kernel::SUPPORTED_K`.
pub fn k_of(sel: u8) -> u32 {
    kernel::SUPPORTED_K[sel as usize % kernel::SUPPORTED_K.len()]
}

/// A tap component in [-2, 2) (the loader's `MAX_TAP`) from i16 bits.
pub fn tap_of(bits: i16) -> f32 {
    bits as f32 / 16384.0
}

/// The bytes of a valid kernel file with arbitrary (symmetric) taps, built by hand from the documented
/// format (`docs/KERNELS.md`), so that `Kernel::from_bytes` must accept it. `taps` supplies the distinct
/// values (cycled; zeros if empty).
pub fn kernel_file(k: u32, separable: bool, design: Design, taps: &[(i16, i16)]) -> Vec<u8> {
    let k = k as usize;
    let r = (k - 1) / 2;
    let pick = |n: usize| taps.get(n % taps.len().max(1)).copied().unwrap_or((0, 0));
    // Distinct values: g[a] (separable) or d[p][q], p >= q.
    let mut d = [[(0.0f32, 0.0f32); MAX_R + 1]; MAX_R + 1];
    let mut n = 0;
    for p in 0..=r {
        for q in 0..=p {
            let (a, b) = pick(n);
            d[p][q] = (tap_of(a), tap_of(b));
            n += 1;
        }
    }
    let count = if separable { k } else { k * k };
    let len = kernel::format::encoded_len(k, separable);
    let mut out = vec![0u8; len];
    out[0..4].copy_from_slice(&kernel::format::MAGIC);
    out[4..6].copy_from_slice(&kernel::format::VERSION.to_le_bytes());
    out[6] = k as u8;
    out[7] = design.code();
    out[8] = separable as u8;
    out[12..20].copy_from_slice(&0.25e-3f64.to_le_bytes());
    out[20..28].copy_from_slice(&520e-9f64.to_le_bytes());
    out[28..36].copy_from_slice(&10.8e-6f64.to_le_bytes());
    out[36..44].copy_from_slice(&0.8f64.to_le_bytes());
    out[44..46].copy_from_slice(&(count as u16).to_le_bytes());
    for t in 0..count {
        let (re, im) = if separable {
            d[t.abs_diff(r)][0]
        } else {
            let (a, b) = ((t % k).abs_diff(r), (t / k).abs_diff(r));
            d[a.max(b)][a.min(b)]
        };
        let f = kernel::format::HEADER_LEN + 8 * t;
        out[f..f + 4].copy_from_slice(&re.to_le_bytes());
        out[f + 4..f + 8].copy_from_slice(&im.to_le_bytes());
        let q = kernel::format::HEADER_LEN + 8 * count + 4 * t;
        out[q..q + 2].copy_from_slice(&q15_bits(re as f64).to_le_bytes());
        out[q + 2..q + 4].copy_from_slice(&q15_bits(im as f64).to_le_bytes());
    }
    fix_crc(&mut out);
    out
}

/// Rewrites the last four bytes as the CRC-32 of the others (both core formats end that way).
pub fn fix_crc(bytes: &mut [u8]) {
    if bytes.len() >= 4 {
        let body = bytes.len() - 4;
        let crc = crc32(&bytes[..body]);
        bytes[body..].copy_from_slice(&crc.to_le_bytes());
    }
}

/// The flipped Q1.15 taps a step applies, recomputed from the kernel's public taps:
/// 2-D `t2[j][i] = q15(tap(r - i, r - j))`, separable `t1[j] = q15(tap_1d(r - j))`.
pub fn flipped_q15(kernel: &Kernel) -> ([[(i16, i16); MAX_K]; MAX_K], [(i16, i16); MAX_K]) {
    let k = kernel.k();
    let r = (k / 2) as i32;
    let mut t2 = [[(0i16, 0i16); MAX_K]; MAX_K];
    let mut t1 = [(0i16, 0i16); MAX_K];
    for j in 0..k {
        for i in 0..k {
            let v = kernel.tap(r - i as i32, r - j as i32);
            t2[j][i] = (q15_bits(v.re), q15_bits(v.im));
        }
        if let Some(v) = kernel.tap_1d(r - j as i32) {
            t1[j] = (q15_bits(v.re), q15_bits(v.im));
        }
    }
    (t2, t1)
}
