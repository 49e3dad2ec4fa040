//! The instruction set the Q4.12 passes and the Q4.12 row compositing run on, chosen once, as a value.
//!
//! A [`Simd`] token says which wide instructions the CPU has. It is made once (on a host with `std`:
//! [`Simd::detect`]; without: [`Simd::BASE`], or [`Simd::assume`] after the caller's own check) and
//! carried by the prepared taps ([`super::TapsQ15::with_simd`]); every step and every compositing call
//! reads it from there. There is no global switch: two runs with different tokens side by side (tests
//! pinning an instruction set, for one) do not see each other's. Every instruction set gives the same bits.

/// An instruction-set level of the Q4.12 passes (only x86-64 has levels above [`Isa::Base`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Isa {
    /// The target's baseline: SSE2 on x86-64 (part of every x86-64 CPU), the scalar (or, on bare-metal
    /// ARM with `Q12Dsp`, the DSP) loops elsewhere.
    #[default]
    Base,
    /// AVX2 (x86-64): eight samples per instruction instead of four.
    Avx2,
    /// AVX-512F, BW, DQ, VL and VNNI (x86-64): `vpdpwssd`, sixteen samples per instruction.
    Avx512Vnni,
}

/// A checked instruction-set level: the value that selects the wide passes.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct Simd {
    isa: Isa,
}

impl Simd {
    /// The baseline every CPU of the target has.
    pub const BASE: Simd = Simd { isa: Isa::Base };

    /// The level this token selects.
    pub const fn isa(self) -> Isa {
        self.isa
    }

    /// A token for `isa` without checking the CPU.
    ///
    /// # Safety
    /// The CPU must have every feature `isa` names (see [`Isa`]); otherwise steps with this token
    /// execute illegal instructions.
    #[allow(unsafe_code)] // the promise is the caller's; nothing unsafe happens here
    pub const unsafe fn assume(isa: Isa) -> Simd {
        Simd { isa }
    }

    /// The best level this CPU has, asked of the operating system once per call (`std` only).
    #[cfg(any(test, feature = "std"))]
    pub fn detect() -> Simd {
        Simd::detect_up_to(Isa::Avx512Vnni)
    }

    /// The best level this CPU has, at most `max` (for comparisons: `Isa::Base` gives SSE2 on x86-64).
    #[cfg(any(test, feature = "std"))]
    pub fn detect_up_to(max: Isa) -> Simd {
        #[cfg(rph_x86_simd)]
        {
            let avx2 = std::is_x86_feature_detected!("avx2");
            let avx512 = avx2
                && std::is_x86_feature_detected!("avx512f")
                && std::is_x86_feature_detected!("avx512bw")
                && std::is_x86_feature_detected!("avx512dq")
                && std::is_x86_feature_detected!("avx512vl")
                && std::is_x86_feature_detected!("avx512vnni");
            let best = if avx512 {
                Isa::Avx512Vnni
            } else if avx2 {
                Isa::Avx2
            } else {
                Isa::Base
            };
            Simd { isa: best.min(max) }
        }
        #[cfg(not(rph_x86_simd))]
        {
            let _ = max;
            Simd::BASE
        }
    }

    /// Every level this CPU has, lowest first (`std` only): what a test compares bit for bit.
    #[cfg(any(test, feature = "std"))]
    pub fn available() -> impl Iterator<Item = Simd> {
        let best = Simd::detect().isa;
        [Isa::Base, Isa::Avx2, Isa::Avx512Vnni].into_iter().filter(move |&i| i <= best).map(|isa| Simd { isa })
    }
}
