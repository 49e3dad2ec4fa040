//! A learned linear amplitude encoder (LAE) file (`docs/LAE_FORMAT.md`), read whole and validated once.
//!
//! [`LaeData`] owns the bytes and a name (the path as given) for messages; [`LaeData::file`] borrows them as
//! a zero-copy [`LaeFile`]. [`LaeData::check`] refuses an LAE that does not fit a run, naming the file, the
//! field and both values; [`LaeData::to_reference`] converts it to the f64 reference's [`Lae`].

use std::path::Path;

use rph_core::lae::{HEADER_LEN_V4, LaeError, LaeFile, LaeHeader, optics_fingerprint};
use rph_core::optics::{Colour, Optics};
use rph_core::phase::Period;

use crate::engine::phases_name;

use crate::grid::Plane;
use crate::io::read::ReadError;
use crate::reference::ReferenceError;
use crate::reference::lae::Lae;

/// The most bytes of an LAE file read (8 GiB: a 1280 x 800 x 21-layer, 24-frame, 3-colour i16 file is
/// 6.2 GB).
pub const MAX_FILE_BYTES: u64 = 8 << 30;

/// Why an LAE file was refused; every message names the file.
#[derive(Debug, thiserror::Error)]
pub enum LaeFileError {
    /// The file could not be read whole.
    #[error(transparent)]
    Read(#[from] ReadError),
    /// The bytes are not a valid LAE file.
    #[error("the LAE file {name} is not valid: {error}")]
    Invalid {
        /// The file.
        name: String,
        /// What the core's parser found.
        error: LaeError,
    },
    /// A tile could not be read.
    #[error("the LAE file {name}: {error}")]
    Tile {
        /// The file.
        name: String,
        /// What the core's reader found.
        error: LaeError,
    },
    /// The planes do not make a reference [`Lae`].
    #[error("the LAE file {name}: {error}")]
    Reference {
        /// The file.
        name: String,
        /// What the reference refused.
        error: ReferenceError,
    },
    /// Another layer count than the optics'.
    #[error("the LAE file {name} has layers = {got} but the optics have {optics} layers")]
    Layers {
        /// The file.
        name: String,
        /// The file's.
        got: u32,
        /// The optics'.
        optics: u32,
    },
    /// Fewer frames than the run asks for.
    #[error("the LAE file {name} has frames = {got} but {requested} frames were requested")]
    Frames {
        /// The file.
        name: String,
        /// The file's.
        got: u32,
        /// The run's.
        requested: u32,
    },
    /// A colour past the file's channels.
    #[error(
        "the LAE file {name} has colours = {got} (channel order red, green, blue) but colour {colour} needs {needs}"
    )]
    Colours {
        /// The file.
        name: String,
        /// The file's channels.
        got: u32,
        /// The colour asked for.
        colour: &'static str,
        /// The channels it needs.
        needs: usize,
    },
    /// Another frame width or height than the optics'.
    #[error("the LAE file {name} has {side} = {got} but the optics frame {side} is {optics}")]
    Side {
        /// The file.
        name: String,
        /// `width` or `height`.
        side: &'static str,
        /// The file's.
        got: u32,
        /// The optics'.
        optics: u32,
    },
    /// Trained over another number of frames than the run's.
    #[error(
        "the LAE file {name} was trained jointly over {trained} frames but this run has --frames {frames}: \
         the frames' encoders only work together"
    )]
    JointFrames {
        /// The file.
        name: String,
        /// The file's frames.
        trained: u32,
        /// The run's.
        frames: u32,
    },
    /// Trained for another phase seed.
    #[error(
        "the LAE file {name} was trained for phase seed {trained} but this run uses --seed {seed}: \
         an LAE only corrects the phases it was trained with"
    )]
    Seed {
        /// The file.
        name: String,
        /// The file's seed.
        trained: u64,
        /// The run's.
        seed: u64,
    },
    /// Trained for other phases: per-pixel against tile-periodic, or another period.
    #[error(
        "the LAE file {name} was trained for {trained} phases but this run uses {run} phases: an LAE only \
         corrects the phases it was trained with (give --phase-period as the file's, or leave it out)"
    )]
    Period {
        /// The file.
        name: String,
        /// The file's phases ("per-pixel" or "tile-periodic P x Q").
        trained: String,
        /// The run's.
        run: String,
    },
    /// Trained for other optics.
    #[error(
        "the LAE file {name} was trained for other optics (fingerprint {trained:016x}, this run's \
         configuration gives {ours:016x}): use the optics.toml written next to it by rph train"
    )]
    Optics {
        /// The file.
        name: String,
        /// The file's fingerprint.
        trained: u64,
        /// The run's.
        ours: u64,
    },
}

/// The bytes of a validated LAE file and the name it is reported under.
#[derive(Clone, Debug, PartialEq)]
pub struct LaeData {
    name: String,
    header: LaeHeader,
    bytes: Vec<u8>,
}

impl LaeData {
    /// Reads and validates the file at `path`.
    ///
    /// The header is read and checked first; the file must then be exactly the length it gives, at most
    /// [`MAX_FILE_BYTES`], before its body is read.
    pub fn load(path: &Path) -> Result<LaeData, LaeFileError> {
        let total = |prefix: &[u8]| {
            LaeHeader::decode(prefix)
                .and_then(|h| h.geometry())
                .map(|(_, total)| total as u64)
                .map_err(|e| format!("not a valid LAE file: {e}"))
        };
        let bytes = crate::io::read::read_sized(path, HEADER_LEN_V4, MAX_FILE_BYTES, "an LAE file", total)?;
        LaeData::from_bytes(&path.display().to_string(), bytes)
    }

    /// The phase seed a version 2 to 4 file was trained for.
    pub fn seed(&self) -> Option<u64> {
        self.header.binding.map(|b| b.seed)
    }

    /// The phase period a version 3 or 4 file was trained for.
    pub fn period(&self) -> Option<Period> {
        self.header.period()
    }

    /// Validates `bytes` as an LAE file reported as `name`.
    pub fn from_bytes(name: &str, bytes: Vec<u8>) -> Result<LaeData, LaeFileError> {
        let header = match LaeFile::parse(&bytes) {
            Ok(f) => *f.header(),
            Err(error) => return Err(LaeFileError::Invalid { name: name.to_string(), error }),
        };
        Ok(LaeData { name: name.to_string(), header, bytes })
    }

    /// The name (the path as given).
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The file's bytes, as read.
    pub fn bytes(&self) -> &[u8] {
        &self.bytes
    }

    /// The header.
    pub fn header(&self) -> &LaeHeader {
        &self.header
    }

    /// The validated file, borrowed.
    pub fn file(&self) -> Result<LaeFile<'_>, LaeError> {
        LaeFile::parse(&self.bytes)
    }

    /// Refuses an LAE whose layers, frames, colours or frame size do not fit the run.
    pub fn check(&self, optics: &Optics, colours: &[Colour], frames: u32) -> Result<(), LaeFileError> {
        let h = &self.header;
        let name = self.name.clone();
        if h.layers != optics.layer_count() {
            return Err(LaeFileError::Layers { name, got: h.layers, optics: optics.layer_count() });
        }
        if h.frames < frames {
            return Err(LaeFileError::Frames { name, got: h.frames, requested: frames });
        }
        if let Some(c) = colours.iter().find(|c| c.index() as u32 >= h.colours) {
            return Err(LaeFileError::Colours { name, got: h.colours, colour: c.name(), needs: c.index() + 1 });
        }
        for (side, got, optics) in [("width", h.width, optics.width()), ("height", h.height, optics.height())] {
            if got != optics {
                return Err(LaeFileError::Side { name, side, got, optics });
            }
        }
        Ok(())
    }

    /// [`LaeData::check`] plus, for a version 2 to 4 file, its binding: the phase seed, the phase period
    /// (none, or that of version 3 or 4) and the optics fingerprint must be the run's (an LAE only corrects the phases
    /// and optics it was trained for). Returns a note for a version 1 file, whose seed, phases and optics
    /// cannot be checked.
    pub fn check_run(
        &self,
        optics: &Optics,
        colours: &[Colour],
        (frames, seed, period): (u32, u64, Option<Period>),
    ) -> Result<Option<String>, LaeFileError> {
        self.check(optics, colours, frames)?;
        let name = self.name.clone();
        let Some(b) = self.header.binding else {
            if period.is_some() {
                let run = phases_name(period);
                return Err(LaeFileError::Period { name, trained: phases_name(None), run });
            }
            return Ok(Some(format!(
                "note: the LAE file {name} is format version 1 (no seed or optics binding): seed and optics not checked"
            )));
        };
        if b.period != period {
            return Err(LaeFileError::Period { name, trained: phases_name(b.period), run: phases_name(period) });
        }
        if self.header.frames != frames {
            return Err(LaeFileError::JointFrames { name, trained: self.header.frames, frames });
        }
        if b.seed != seed {
            return Err(LaeFileError::Seed { name, trained: b.seed, seed });
        }
        let ours = optics_fingerprint(optics);
        if b.optics != ours {
            return Err(LaeFileError::Optics { name, trained: b.optics, ours });
        }
        Ok(None)
    }

    /// The f64 reference's [`Lae`]: every (layer, frame) of the file, colours past the file's identity.
    pub fn to_reference(&self) -> Result<Lae, LaeFileError> {
        let file = self.file().map_err(|error| LaeFileError::Invalid { name: self.name.clone(), error })?;
        let h = self.header;
        let (w, hh) = (h.width as usize, h.height as usize);
        let (mut scales, mut biases) = (Vec::new(), Vec::new());
        let mut s_row = vec![0.0f32; w];
        let mut b_row = vec![0.0f32; w];
        for l in 0..h.layers {
            for t in 0..h.frames {
                for c in 0..3u32 {
                    let mut s = Plane::new(w, hh, 1.0);
                    let mut b = Plane::new(w, hh, 0.0);
                    if c < h.colours {
                        for y in 0..h.height {
                            file.row((l, t, c), y, &mut s_row, &mut b_row)
                                .map_err(|error| LaeFileError::Tile { name: self.name.clone(), error })?;
                            for (d, &v) in s.row_mut(y as usize).iter_mut().zip(&s_row) {
                                *d = v as f64;
                            }
                            for (d, &v) in b.row_mut(y as usize).iter_mut().zip(&b_row) {
                                *d = v as f64;
                            }
                        }
                    }
                    scales.push(s);
                    biases.push(b);
                }
            }
        }
        Lae::new(h.layers as usize, h.frames as usize, scales, biases)
            .map_err(|error| LaeFileError::Reference { name: self.name.clone(), error })
    }
}
