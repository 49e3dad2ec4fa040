//! The LAE file layout (versions 1 to 4): constants, the header and its geometry. See
//! `docs/LAE_FORMAT.md`. Version 2 adds a 16-byte binding (phase seed and optics fingerprint) after the
//! 40 bytes of version 1, so that a run can refuse an LAE trained for other phases or other optics.
//! Version 3 adds the phase period to the binding: its records then hold one period cell, repeated over
//! the frame (a tile-periodic encoder for tile-periodic phases). Version 4 adds an edge gain map per
//! plane after the records ([`super::gain_node`]): a coarse bilinear gain on the cell's `s` and `b`.

use super::LaeError;
use crate::phase::Period;

/// The first four bytes.
pub const MAGIC: [u8; 4] = *b"RLAE";
/// The newest format version, written for a phase period with an edge gain map (it reads 1 to 4).
pub const VERSION: u16 = 4;
/// Header bytes of version 1 (no binding).
pub const HEADER_LEN: usize = 40;
/// Header bytes of version 2 (version 1's plus the binding).
pub const HEADER_LEN_V2: usize = 56;
/// Header bytes of version 3 (version 2's plus the phase period).
pub const HEADER_LEN_V3: usize = 64;
/// Header bytes of version 4 (version 3's plus the gain map's node counts).
pub const HEADER_LEN_V4: usize = 72;
/// The largest gain a map may store: with [`super::MAX_STEP`] and i16 codes, `s` and `b` stay below
/// 3.3e13, finite in f32 (a trained map is near 1; a few at the corners reach 2-3).
pub const MAX_GAIN: f32 = 1.0e3;
/// The longest frame side a gain map may span (2^24 px): the reader's per-pixel interpolation weights are
/// then exact in f32 and its counters fit u32.
pub const MAX_MAP_SIDE: u32 = 1 << 24;

/// What an LAE was trained for besides its dimensions: the random-phase seed and a fingerprint of the
/// optics ([`optics_fingerprint`]) (version 2), and the period of tile-periodic phases (version 3).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct LaeBinding {
    /// Seed of the counter-based random phases.
    pub seed: u64,
    /// [`optics_fingerprint`] of the optics it was trained with.
    pub optics: u64,
    /// The phases' period ([`crate::RandomPhase::with_period`]); `None`: per-pixel phases. With a period
    /// the records hold one `P_x x P_y` cell, and pixel (x, y) takes the cell's (x mod P_x, y mod P_y).
    pub period: Option<Period>,
}

/// FNV-1a (64-bit) of every optics parameter (frame, pitch, wavelengths, diopter range and step, layer
/// count, eyepiece model, distances): equal for equal configurations, different for any changed field with
/// probability 1 - 2^-64. Lengths are hashed rounded to 1 pm and diopters to 1e-9 D, so that a
/// configuration written to TOML in mm / um / nm and read back (a last-bit change) keeps its fingerprint.
pub fn optics_fingerprint(optics: &crate::optics::Optics) -> u64 {
    let p = optics.params();
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    let mut eat = |v: u64| {
        for b in v.to_le_bytes() {
            h ^= b as u64;
            h = h.wrapping_mul(0x0000_0100_0000_01b3);
        }
    };
    eat(p.width as u64);
    eat(p.height as u64);
    let metres = |v: f64| libm::round(v * 1e12) as i64 as u64;
    let diopters = |v: f64| libm::round(v * 1e9) as i64 as u64;
    eat(metres(p.pitch_m));
    for w in p.wavelengths_m {
        eat(metres(w));
    }
    eat(diopters(p.diopter_min));
    eat(diopters(p.diopter_max));
    eat(diopters(p.max_diopter_step));
    eat(optics.layer_count() as u64);
    eat(match p.eyepiece {
        crate::optics::EyepieceModel::Telecentric => 1,
        crate::optics::EyepieceModel::ThinLens => 2,
    });
    eat(metres(p.far_layer_m));
    eat(metres(p.near_layer_m));
    h
}
/// Trailer bytes (the CRC-32).
pub const TRAILER_LEN: usize = 4;
/// Bytes of a tile record before its codes: the f32 scale step and the f32 bias step.
pub const TILE_PREFIX_LEN: usize = 8;

/// How scale and bias codes are stored.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Storage {
    /// i8 codes (storage byte 1): per-tile error <= max|s - 1| / 254 (and max|b| / 254).
    I8,
    /// i16 codes (storage byte 2): per-tile error <= max|s - 1| / 65534 (and max|b| / 65534).
    I16,
}

impl Storage {
    /// The storage byte.
    pub const fn code(self) -> u8 {
        match self {
            Storage::I8 => 1,
            Storage::I16 => 2,
        }
    }
    /// Bytes per code.
    pub const fn bytes(self) -> usize {
        match self {
            Storage::I8 => 1,
            Storage::I16 => 2,
        }
    }
    /// The largest code magnitude used when encoding.
    pub const fn max_code(self) -> i32 {
        match self {
            Storage::I8 => 127,
            Storage::I16 => 32767,
        }
    }
    fn from_code(c: u8) -> Result<Storage, LaeError> {
        match c {
            1 => Ok(Storage::I8),
            2 => Ok(Storage::I16),
            other => Err(LaeError::Storage(other)),
        }
    }
}

/// The dimensions of an LAE file.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct LaeHeader {
    /// Code storage.
    pub storage: Storage,
    /// Layers L.
    pub layers: u32,
    /// Time-multiplexed frames T.
    pub frames: u32,
    /// Colours C (1..=3, channel order red, green, blue).
    pub colours: u32,
    /// Frame width W, pixels.
    pub width: u32,
    /// Frame height H, pixels.
    pub height: u32,
    /// Tile width, pixels (edge tiles are stored full size, padded with zeros).
    pub tile_width: u32,
    /// Tile height, pixels.
    pub tile_height: u32,
    /// The binding (versions 2 to 4); `None`: a version 1 file.
    pub binding: Option<LaeBinding>,
    /// The edge gain map's nodes (columns, rows), each 2 up to the frame's side (version 4, which
    /// needs a phase period); `None`: no map (gain 1).
    pub gain_map: Option<(u32, u32)>,
}

fn u32_at(b: &[u8], at: usize) -> u32 {
    let mut v = [0u8; 4];
    if let Some(s) = b.get(at..at + 4) {
        v.copy_from_slice(s);
    }
    u32::from_le_bytes(v)
}

impl LaeHeader {
    /// Header bytes: [`HEADER_LEN`] (version 1), [`HEADER_LEN_V2`] (with a binding),
    /// [`HEADER_LEN_V3`] (with a period) or [`HEADER_LEN_V4`] (with a gain map).
    pub fn header_len(&self) -> usize {
        match self.version() {
            1 => HEADER_LEN,
            2 => HEADER_LEN_V2,
            3 => HEADER_LEN_V3,
            _ => HEADER_LEN_V4,
        }
    }
    /// The file version: 1 without a binding, 2 with one, 3 with a phase period, 4 with a gain map.
    pub fn version(&self) -> u16 {
        match (self.binding, self.gain_map) {
            (_, Some(_)) => 4,
            (None, None) => 1,
            (Some(LaeBinding { period: None, .. }), None) => 2,
            (Some(_), None) => 3,
        }
    }
    /// The index of plane (layer, frame, colour) in file order, the order of the records and of the
    /// gain maps.
    pub fn plane_index(&self, layer: u32, frame: u32, colour: u32) -> Result<usize, LaeError> {
        if layer >= self.layers || frame >= self.frames || colour >= self.colours {
            return Err(LaeError::OutOfRange);
        }
        Ok((layer as usize * self.frames as usize + frame as usize) * self.colours as usize + colour as usize)
    }
    /// Gain-map values per plane (`columns * rows`; 0 without a map).
    pub fn gain_map_len(&self) -> usize {
        self.gain_map.map_or(0, |(c, r)| c as usize * r as usize)
    }
    /// Byte offset of plane `index`'s gain map (after every tile record); only meaningful for a header
    /// that passed [`LaeHeader::geometry`].
    pub fn gain_map_offset(&self, index: usize) -> usize {
        let planes = self.layers as usize * self.frames as usize * self.colours as usize;
        let records = planes * self.tiles_across() as usize * self.tiles_down() as usize;
        self.header_len() + records * self.tile_record_len() + index * self.gain_map_len() * 4
    }
    /// The phase period, if any.
    pub fn period(&self) -> Option<Period> {
        self.binding.and_then(|b| b.period)
    }
    /// The area the records cover, (width, height): the frame, or with a period one period cell.
    pub fn cell(&self) -> (u32, u32) {
        self.period().map_or((self.width, self.height), |p| (p.x(), p.y()))
    }
    /// Tiles across the cell.
    pub fn tiles_across(&self) -> u32 {
        self.cell().0.div_ceil(self.tile_width.max(1))
    }
    /// Tiles down the cell.
    pub fn tiles_down(&self) -> u32 {
        self.cell().1.div_ceil(self.tile_height.max(1))
    }
    /// The in-cell part of tile (tx, ty) as (x0, y0, width, height): edge tiles are cut at the cell (the
    /// frame without a period); a tile outside it is empty (width or height 0), never a panic.
    pub fn tile_rect(&self, tx: u32, ty: u32) -> (u32, u32, u32, u32) {
        let (cw, ch) = self.cell();
        let (x0, y0) = (tx.saturating_mul(self.tile_width), ty.saturating_mul(self.tile_height));
        let w = self.tile_width.min(cw.saturating_sub(x0));
        (x0, y0, w, self.tile_height.min(ch.saturating_sub(y0)))
    }
    /// Every tile record in file order as ((layer, frame, colour), (tx, ty)), the order of
    /// [`LaeHeader::tile_index`]: what a writer that fills the whole file walks.
    pub fn records(&self) -> impl Iterator<Item = ((u32, u32, u32), (u32, u32))> + use<> {
        let (across, down, colours, frames) = (self.tiles_across(), self.tiles_down(), self.colours, self.frames);
        let total = [across, down, colours, frames, self.layers].iter().map(|&n| u64::from(n)).product::<u64>();
        (0..total).map(move |i| {
            let (tx, i) = ((i % u64::from(across)) as u32, i / u64::from(across));
            let (ty, i) = ((i % u64::from(down)) as u32, i / u64::from(down));
            let (c, i) = ((i % u64::from(colours)) as u32, i / u64::from(colours));
            let (t, l) = ((i % u64::from(frames)) as u32, (i / u64::from(frames)) as u32);
            ((l, t, c), (tx, ty))
        })
    }
    /// Samples per tile (tile width x tile height).
    pub fn tile_samples(&self) -> usize {
        self.tile_width as usize * self.tile_height as usize
    }
    /// Bytes of one tile record: the two steps plus two code planes.
    pub fn tile_record_len(&self) -> usize {
        TILE_PREFIX_LEN + 2 * self.tile_samples() * self.storage.bytes()
    }

    /// Checks the fields and returns (tile record count, total file length), all sizes checked against
    /// overflow.
    pub fn geometry(&self) -> Result<(usize, usize), LaeError> {
        for (v, what) in [
            (self.layers, "layers must be >= 1"),
            (self.frames, "frames must be >= 1"),
            (self.width, "width must be >= 1"),
            (self.height, "height must be >= 1"),
            (self.tile_width, "tile width must be >= 1"),
            (self.tile_height, "tile height must be >= 1"),
        ] {
            if v == 0 {
                return Err(LaeError::Header(what));
            }
        }
        if !(1..=3).contains(&self.colours) {
            return Err(LaeError::Header("colours must be 1..=3"));
        }
        if let Some(p) = self.period()
            && (p.x() > self.width || p.y() > self.height)
        {
            return Err(LaeError::Header("the phase period must fit in the frame"));
        }
        if let Some((columns, rows)) = self.gain_map {
            if self.period().is_none() {
                return Err(LaeError::Header("a gain map needs a phase period (version 4)"));
            }
            if !(2..=self.width).contains(&columns) || !(2..=self.height).contains(&rows) {
                return Err(LaeError::Header("the gain map needs 2 up to the frame's side of nodes on each axis"));
            }
            if self.width > MAX_MAP_SIDE || self.height > MAX_MAP_SIDE {
                return Err(LaeError::Header("a gain map spans at most 2^24 px per side"));
            }
        }
        let (cw, ch) = self.cell();
        if self.tile_width > cw || self.tile_height > ch {
            return Err(LaeError::Header("a tile must fit in the frame (the period cell of version 3)"));
        }
        let too_big = LaeError::Header("the file size passes usize");
        let record = (self.tile_width as u64)
            .checked_mul(self.tile_height as u64)
            .and_then(|s| s.checked_mul(2 * self.storage.bytes() as u64))
            .and_then(|s| s.checked_add(TILE_PREFIX_LEN as u64))
            .ok_or(too_big)?;
        let tiles = (self.layers as u64)
            .checked_mul(self.frames as u64)
            .and_then(|v| v.checked_mul(self.colours as u64))
            .and_then(|v| v.checked_mul(self.tiles_across() as u64))
            .and_then(|v| v.checked_mul(self.tiles_down() as u64))
            .ok_or(too_big)?;
        let maps = (self.layers as u64 * self.frames as u64 * self.colours as u64)
            .checked_mul(self.gain_map_len() as u64 * 4)
            .ok_or(too_big)?;
        let total = tiles
            .checked_mul(record)
            .and_then(|v| v.checked_add(maps))
            .and_then(|v| v.checked_add((self.header_len() + TRAILER_LEN) as u64))
            .filter(|&v| v <= usize::MAX as u64)
            .ok_or(too_big)?;
        Ok((tiles as usize, total as usize))
    }

    /// The record index of a tile, in file order (layer, frame, colour, tile row, tile column).
    pub fn tile_index(&self, layer: u32, frame: u32, colour: u32, tx: u32, ty: u32) -> Result<usize, LaeError> {
        let plane = self.plane_index(layer, frame, colour)?;
        if tx >= self.tiles_across() || ty >= self.tiles_down() {
            return Err(LaeError::OutOfRange);
        }
        Ok((plane * self.tiles_down() as usize + ty as usize) * self.tiles_across() as usize + tx as usize)
    }

    /// Writes the header bytes (the first [`LaeHeader::header_len`] of the array are used).
    pub fn encode(&self) -> [u8; HEADER_LEN_V4] {
        let mut h = [0u8; HEADER_LEN_V4];
        h[0..4].copy_from_slice(&MAGIC);
        h[4..6].copy_from_slice(&self.version().to_le_bytes());
        if let Some(b) = self.binding {
            h[40..48].copy_from_slice(&b.seed.to_le_bytes());
            h[48..56].copy_from_slice(&b.optics.to_le_bytes());
            if let Some(p) = b.period {
                h[56..60].copy_from_slice(&p.x().to_le_bytes());
                h[60..64].copy_from_slice(&p.y().to_le_bytes());
            }
        }
        if let Some((columns, rows)) = self.gain_map {
            h[64..68].copy_from_slice(&columns.to_le_bytes());
            h[68..72].copy_from_slice(&rows.to_le_bytes());
        }
        h[6] = self.storage.code();
        for (i, v) in
            [self.layers, self.frames, self.colours, self.width, self.height, self.tile_width, self.tile_height]
                .into_iter()
                .enumerate()
        {
            h[8 + 4 * i..12 + 4 * i].copy_from_slice(&v.to_le_bytes());
        }
        h
    }

    /// Reads and checks a header (not the rest of the file).
    pub fn decode(bytes: &[u8]) -> Result<LaeHeader, LaeError> {
        if bytes.len() < HEADER_LEN {
            return Err(LaeError::Truncated { got: bytes.len(), expected: HEADER_LEN });
        }
        if bytes[0..4] != MAGIC {
            return Err(LaeError::Magic);
        }
        let version = u16::from_le_bytes([bytes[4], bytes[5]]);
        let binding = match version {
            1 => None,
            2..=4 => {
                let need = [HEADER_LEN_V2, HEADER_LEN_V3, HEADER_LEN_V4][version as usize - 2];
                if bytes.len() < need {
                    return Err(LaeError::Truncated { got: bytes.len(), expected: need });
                }
                let u64_at = |at: usize| {
                    let mut v = [0u8; 8];
                    v.copy_from_slice(&bytes[at..at + 8]);
                    u64::from_le_bytes(v)
                };
                let period = match version {
                    2 => None,
                    _ => Some(
                        Period::new(u32_at(bytes, 56), u32_at(bytes, 60))
                            .ok_or(LaeError::Header("the phase period must be >= 1 on both axes"))?,
                    ),
                };
                Some(LaeBinding { seed: u64_at(40), optics: u64_at(48), period })
            }
            _ => return Err(LaeError::Version(version)),
        };
        let storage = Storage::from_code(bytes[6])?;
        if bytes[7] != 0 || u32_at(bytes, 36) != 0 {
            return Err(LaeError::Header("reserved bytes must be zero"));
        }
        let header = LaeHeader {
            storage,
            layers: u32_at(bytes, 8),
            frames: u32_at(bytes, 12),
            colours: u32_at(bytes, 16),
            width: u32_at(bytes, 20),
            height: u32_at(bytes, 24),
            tile_width: u32_at(bytes, 28),
            tile_height: u32_at(bytes, 32),
            binding,
            gain_map: (version == 4).then(|| (u32_at(bytes, 64), u32_at(bytes, 68))),
        };
        header.geometry()?;
        Ok(header)
    }
}
