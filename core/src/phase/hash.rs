//! The counter-based hash behind [`RandomPhase`].

use crate::error::LengthError;
use core::fmt;

use crate::optics::Colour;

/// SplitMix64's increment, 2^64 / golden ratio (the one copy in the tree: rph-host's generator and the
/// firmware's test data use it too).
pub const GAMMA: u64 = 0x9E37_79B9_7F4A_7C15;

/// SplitMix64's bijective output mixer (Vigna's public-domain reference constants).
pub const fn mix64(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// Why a phase tile could not be written.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PhaseError {
    /// The output slice does not hold `width * height` samples.
    BufferLength(LengthError),
    /// The tile's last column or row would pass `u32::MAX`, or `width * height` overflows `usize`.
    OutOfRange,
}

impl fmt::Display for PhaseError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            PhaseError::BufferLength(e) => write!(f, "{e}"),
            PhaseError::OutOfRange => write!(f, "phase tile coordinates pass u32::MAX"),
        }
    }
}

/// The random phase generator of one seed: a stateless, counter-based hash.
///
/// The phase of pixel (x, y) of plane (colour, frame, layer) is the top 16 bits of
/// `mix64(plane_key + (y * 2^32 + x) * GAMMA)` (SplitMix64 evaluated at an arbitrary position of the stream
/// that starts at `plane_key`), where `plane_key = mix64(mix64(seed + GAMMA) ^ colour, frame, layer packed)`.
/// `mix64` is a bijection and distinct pixels give distinct counters, so the pixels of one plane are the
/// outputs of SplitMix64 (which passes BigCrush); distinct planes start at unrelated, hashed positions of
/// the 2^64-long stream, so two planes overlap only if their keys fall within 2^64 / 2^48 of each other.
///
/// With a [`Period`] the counter is taken modulo the period (`x mod P_x`, `y mod P_y`): each plane is one
/// random `P_x x P_y` tile repeated over the frame, the tile being the plane's top-left corner without a
/// period (so a period at least the frame's size changes nothing).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub struct RandomPhase {
    seed: u64,
    period: Option<Period>,
}

/// The repeat of a tile-periodic [`RandomPhase`]: every `x` columns and `y` rows (each at least 1).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Period {
    x: u32,
    y: u32,
}

impl Period {
    /// A period of `x` columns and `y` rows; `None` if either is 0.
    pub const fn new(x: u32, y: u32) -> Option<Period> {
        if x == 0 || y == 0 { None } else { Some(Period { x, y }) }
    }

    /// Columns.
    pub const fn x(&self) -> u32 {
        self.x
    }

    /// Rows.
    pub const fn y(&self) -> u32 {
        self.y
    }
}

impl RandomPhase {
    /// The generator of a seed.
    pub const fn new(seed: u64) -> Self {
        RandomPhase { seed, period: None }
    }

    /// The generator of a seed with an optional period: with `Some(P)`, [`RandomPhase::new`]'s phases of
    /// `(x mod P_x, y mod P_y)`; with `None`, [`RandomPhase::new`] itself.
    pub const fn with_period(seed: u64, period: Option<Period>) -> Self {
        RandomPhase { seed, period }
    }

    /// The period, if the phases repeat.
    pub const fn period(&self) -> Option<Period> {
        self.period
    }

    /// The counter coordinates of pixel (x, y): `(x mod P_x, y mod P_y)`, or (x, y) without a period. A
    /// division per call: hot loops wrap incrementally instead ([`RandomPhase::fill_tile`], and the
    /// pipeline cuts each row at the period's columns).
    pub const fn wrap(&self, x: u32, y: u32) -> (u32, u32) {
        match self.period {
            Some(p) => (x % p.x, y % p.y),
            None => (x, y),
        }
    }

    /// The seed.
    pub const fn seed(&self) -> u64 {
        self.seed
    }

    /// The hashed start of the stream of one (colour, frame, layer) plane.
    pub const fn plane_key(&self, colour: Colour, frame: u32, layer: u32) -> u64 {
        let packed = ((colour as u64) << 62) ^ ((frame as u64) << 30) ^ (layer as u64);
        mix64(mix64(self.seed.wrapping_add(GAMMA)) ^ mix64(packed.wrapping_add(GAMMA)))
    }

    /// The phase index of pixel (x, y) of a plane, from its [`RandomPhase::plane_key`]: 2^16 steps per
    /// turn, so the phase is `index * 2 pi / 65536`, uniform on [0, 2 pi).
    #[inline]
    pub const fn index_in(plane_key: u64, x: u32, y: u32) -> u16 {
        let counter = ((y as u64) << 32) | x as u64;
        (mix64(plane_key.wrapping_add(counter.wrapping_mul(GAMMA))) >> 48) as u16
    }

    /// The phase index of pixel (x, y) of (colour, frame, layer).
    pub const fn index(&self, colour: Colour, frame: u32, layer: u32, x: u32, y: u32) -> u16 {
        let (x, y) = self.wrap(x, y);
        Self::index_in(self.plane_key(colour, frame, layer), x, y)
    }

    /// Writes the phase indices of the `width` x `height` tile at (x0, y0) of a plane, row-major.
    pub fn fill_tile(
        &self,
        colour: Colour,
        frame: u32,
        layer: u32,
        (x0, y0): (u32, u32),
        (width, height): (u32, u32),
        out: &mut [u16],
    ) -> Result<(), PhaseError> {
        let expected = (width as usize).checked_mul(height as usize).ok_or(PhaseError::OutOfRange)?;
        if out.len() != expected {
            return Err(PhaseError::BufferLength(LengthError::exact("phase tile", expected, out.len())));
        }
        let end = |start: u32, len: u32| start as u64 + len as u64 > u32::MAX as u64 + 1;
        if end(x0, width) || end(y0, height) {
            return Err(PhaseError::OutOfRange);
        }
        if width == 0 {
            return Ok(());
        }
        let key = self.plane_key(colour, frame, layer);
        let Some(p) = self.period else {
            for (dy, row) in out.chunks_exact_mut(width as usize).enumerate() {
                let y = y0 + dy as u32;
                for (dx, v) in row.iter_mut().enumerate() {
                    *v = Self::index_in(key, x0 + dx as u32, y);
                }
            }
            return Ok(());
        };
        // One division per tile; the counters then wrap by comparison.
        let (wx0, mut wy) = self.wrap(x0, y0);
        for row in out.chunks_exact_mut(width as usize) {
            let mut wx = wx0;
            for v in row.iter_mut() {
                *v = Self::index_in(key, wx, wy);
                wx += 1;
                if wx == p.x {
                    wx = 0;
                }
            }
            wy += 1;
            if wy == p.y {
                wy = 0;
            }
        }
        Ok(())
    }
}
