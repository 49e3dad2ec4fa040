//! The little-endian binary kernel format (`docs/KERNELS.md`), and a loader that validates every byte.
//!
//! ```text
//! offset size field
//!  0     4    magic "RPHK"
//!  4     2    version (u16) = 1
//!  6     1    K (u8): 3, 5, 7, 9, 11 or 13
//!  7     1    design (u8): 0 crop, 1 crop-bounded, 2 band-fit
//!  8     1    flags (u8): bit 0 separable, bit 1 renormalised; other bits 0
//!  9     3    reserved, 0
//! 12     8    gap, metres (f64)
//! 20     8    wavelength, metres (f64)
//! 28     8    pitch, metres (f64)
//! 36     8    band, fraction of Nyquist (f64)
//! 44     2    tap count n (u16): K (separable, the 1-D taps) or K * K (2-D, row by row)
//! 46     2    reserved, 0
//! 48     8n   taps as f32 pairs (re, im), tap t at offset (t mod K - r, t / K - r)
//! 48+8n  4n   the same taps in Q1.15 (i16 pairs), each round(f32 * 32768) saturated
//! 48+12n 4    CRC-32 (IEEE 802.3, reflected, as zlib) of all preceding bytes
//! ```

use num_complex::Complex64;

use super::{Design, FormatError, Kernel, KernelSpec, MAX_DISTINCT, MAX_K, MAX_R, MAX_TAP, design::idx, q15_bits};

/// The four magic bytes.
pub const MAGIC: [u8; 4] = *b"RPHK";
/// The format version this module writes and reads.
pub const VERSION: u16 = 1;
/// Header bytes before the taps.
pub const HEADER_LEN: usize = 48;
/// Largest serialised kernel (13 x 13 2-D): header, f32 and Q1.15 taps, checksum.
pub const MAX_LEN: usize = HEADER_LEN + 12 * MAX_K * MAX_K + 4;

pub use crate::crc::crc32;

/// Number of serialised taps of a kernel.
fn tap_count(k: usize, separable: bool) -> usize {
    if separable { k } else { k * k }
}

/// Serialised length of a kernel of side `k`.
pub fn encoded_len(k: usize, separable: bool) -> usize {
    HEADER_LEN + 12 * tap_count(k, separable) + 4
}

impl Kernel {
    /// Serialised length of this kernel.
    pub fn encoded_len(&self) -> usize {
        encoded_len(self.k(), self.is_separable())
    }

    /// Writes the kernel into `out`; returns the number of bytes written.
    pub fn write_bytes(&self, out: &mut [u8]) -> Result<usize, FormatError> {
        let len = self.encoded_len();
        let Some(out) = out.get_mut(..len) else {
            return Err(FormatError::BufferTooSmall { needed: len });
        };
        out.fill(0);
        let s = self.spec();
        out[0..4].copy_from_slice(&MAGIC);
        out[4..6].copy_from_slice(&VERSION.to_le_bytes());
        out[6] = s.k as u8;
        out[7] = s.design.code();
        out[8] = (s.separable as u8) | ((s.renormalise as u8) << 1);
        out[12..20].copy_from_slice(&s.gap_m.to_le_bytes());
        out[20..28].copy_from_slice(&s.wavelength_m.to_le_bytes());
        out[28..36].copy_from_slice(&s.pitch_m.to_le_bytes());
        out[36..44].copy_from_slice(&s.band.to_le_bytes());
        let k = self.k();
        let n = tap_count(k, s.separable);
        out[44..46].copy_from_slice(&(n as u16).to_le_bytes());
        let r = self.r() as i32;
        for t in 0..n {
            let v = if s.separable {
                self.tap_1d(t as i32 - r).unwrap_or_default()
            } else {
                self.tap((t % k) as i32 - r, (t / k) as i32 - r)
            };
            let f = HEADER_LEN + 8 * t;
            out[f..f + 4].copy_from_slice(&(v.re as f32).to_le_bytes());
            out[f + 4..f + 8].copy_from_slice(&(v.im as f32).to_le_bytes());
            let q = HEADER_LEN + 8 * n + 4 * t;
            out[q..q + 2].copy_from_slice(&q15_bits(v.re).to_le_bytes());
            out[q + 2..q + 4].copy_from_slice(&q15_bits(v.im).to_le_bytes());
        }
        let crc = crc32(&out[..len - 4]);
        out[len - 4..].copy_from_slice(&crc.to_le_bytes());
        Ok(len)
    }

    /// Reads a kernel written by [`Kernel::write_bytes`], validating every field. Never panics.
    pub fn from_bytes(bytes: &[u8]) -> Result<Kernel, FormatError> {
        if bytes.len() < HEADER_LEN {
            return Err(FormatError::Truncated { needed: HEADER_LEN, got: bytes.len() });
        }
        if bytes[0..4] != MAGIC {
            return Err(FormatError::BadMagic);
        }
        let u16_at = |o: usize| u16::from_le_bytes([bytes[o], bytes[o + 1]]);
        let f64_at = |o: usize| {
            let mut b = [0u8; 8];
            b.copy_from_slice(&bytes[o..o + 8]);
            f64::from_le_bytes(b)
        };
        let version = u16_at(4);
        if version != VERSION {
            return Err(FormatError::UnsupportedVersion(version));
        }
        let k = bytes[6] as usize;
        let design = Design::from_code(bytes[7]).ok_or(FormatError::BadDesign(bytes[7]))?;
        let flags = bytes[8];
        if flags & !0b11 != 0 || bytes[9..12] != [0, 0, 0] || bytes[46..48] != [0, 0] {
            return Err(FormatError::BadFlags);
        }
        let spec = KernelSpec {
            k: k as u32,
            design,
            separable: flags & 1 != 0,
            band: f64_at(36),
            renormalise: flags & 2 != 0,
            gap_m: f64_at(12),
            wavelength_m: f64_at(20),
            pitch_m: f64_at(28),
        };
        spec.validate().map_err(FormatError::BadParameter)?;
        let n = u16_at(44);
        if n as usize != tap_count(k, spec.separable) {
            return Err(FormatError::BadTapCount(n));
        }
        let n = n as usize;
        let len = encoded_len(k, spec.separable);
        if bytes.len() < len {
            return Err(FormatError::Truncated { needed: len, got: bytes.len() });
        }
        if bytes.len() > len {
            return Err(FormatError::TrailingBytes { expected: len, got: bytes.len() });
        }
        let mut stored = [0u8; 4];
        stored.copy_from_slice(&bytes[len - 4..]);
        let stored = u32::from_le_bytes(stored);
        let computed = crc32(&bytes[..len - 4]);
        if stored != computed {
            return Err(FormatError::BadChecksum { stored, computed });
        }
        // Taps: finite, bounded, Q1.15 consistent.
        let mut taps = [Complex64::new(0.0, 0.0); MAX_K * MAX_K];
        for (t, tap) in taps.iter_mut().enumerate().take(n) {
            let f = HEADER_LEN + 8 * t;
            let re = f32::from_le_bytes([bytes[f], bytes[f + 1], bytes[f + 2], bytes[f + 3]]);
            let im = f32::from_le_bytes([bytes[f + 4], bytes[f + 5], bytes[f + 6], bytes[f + 7]]);
            if !(re.is_finite() && im.is_finite() && re.abs() <= MAX_TAP && im.abs() <= MAX_TAP) {
                return Err(FormatError::BadTap(t));
            }
            let q = HEADER_LEN + 8 * n + 4 * t;
            let (qr, qi) = (u16_at(q) as i16, u16_at(q + 2) as i16);
            if qr != q15_bits(re as f64) || qi != q15_bits(im as f64) {
                return Err(FormatError::TapMismatch(t));
            }
            *tap = Complex64::new(re as f64, im as f64);
        }
        // Symmetry: every tap equals the canonical tap of its orbit (the kernels are 8-fold symmetric).
        let r = (k - 1) / 2;
        let mut distinct = [Complex64::new(0.0, 0.0); MAX_DISTINCT];
        if spec.separable {
            let mut g = [Complex64::new(0.0, 0.0); MAX_R + 1];
            for (t, tap) in taps.iter().enumerate().take(n) {
                let a = t.abs_diff(r);
                if t >= r {
                    g[a] = *tap;
                }
            }
            for (t, tap) in taps.iter().enumerate().take(n) {
                if *tap != g[t.abs_diff(r)] {
                    return Err(FormatError::BadTap(t));
                }
            }
            return Ok(Kernel::from_parts(spec, distinct, Some(g)));
        }
        for p in 0..=r {
            for q in 0..=p {
                distinct[idx(p, q)] = taps[(r + q) * k + r + p];
            }
        }
        for (t, tap) in taps.iter().enumerate().take(n) {
            let (a, b) = ((t % k).abs_diff(r), (t / k).abs_diff(r));
            if *tap != distinct[idx(a.max(b), a.min(b))] {
                return Err(FormatError::BadTap(t));
            }
        }
        Ok(Kernel::from_parts(spec, distinct, None))
    }
}
