//! The hologram directory: `holo.json` plus each phase pattern as `.npy` and `.png`, loaded all-or-nothing.
//!
//! ```text
//! holo/
//!   holo.json            manifest (below), including the optics the patterns were computed for
//!   phase_red_000.npy    colour red, frame 0: float32 radians in [0, 2 pi), shape (height, width)
//!   phase_red_000.png    the same pattern as 8-bit grey, phase = value * 2 pi / 256
//!   phase_red_001.npy    ...
//! ```
//!
//! `holo.json` (unknown keys are errors):
//! - `format`: `"rph-holo"`; `version`: `1`.
//! - `frames` (1..=1024): time-multiplexed frames per colour; `colours`: the colours present, in order.
//! - `quantisation`: the SLM levels applied (`"none"`, `"plm"`, `"uniform:BITS"`), informational.
//! - `description` (optional): what made the set.
//! - `optics`: the optics configuration, with the same sections and keys as an `--config` file
//!   (`docs/CONFIG.md`); the patterns must have its SLM resolution.
//! - `patterns`: one entry per (colour, frame): `colour` (name), `colour_index` (0 red, 1 green, 2 blue),
//!   `wavelength_nm`, `frame`, `quantisation`, `npy` and/or `png` (file names in the directory). The
//!   loader reads `npy` when given (lossless), else `png`, and checks that every (colour, frame) appears
//!   exactly once and that the wavelength and colour index agree with the optics.

use std::borrow::Cow;
use std::path::Path;
use std::sync::OnceLock;

use rph_core::optics::{Colour, Optics};
use serde::{Deserialize, Serialize};

use crate::config::ConfigFile;
use crate::grid::{Grid, Plane};
use crate::io::FileError;
use crate::io::atomic::{self, AtomicDir, Existing};
use crate::io::file_error::fail as err;
use crate::io::{image, npy};

/// The manifest's file name.
pub const MANIFEST: &str = "holo.json";
/// The value of the manifest's `format` key.
pub const FORMAT: &str = "rph-holo";
/// The manifest format version this code reads and writes.
pub const VERSION: u32 = 1;
/// The most frames per colour accepted.
pub const MAX_FRAMES: usize = 1024;
/// The largest phase magnitude accepted, radians: an f32 keeps 1e-3 rad of precision up to 1e4 rad,
/// while wrapping 1e30 rad keeps none. rph writes phases in [0, 2 pi).
pub const MAX_PHASE_RAD: f64 = 1e4;
/// Largest disagreement between a pattern's `wavelength_nm` and the optics' accepted as equal, nm.
pub const WAVELENGTH_TOLERANCE_NM: f64 = 1e-6;

/// One phase pattern's entry in `holo.json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PatternEntry {
    /// Colour name: "red", "green" or "blue".
    pub colour: String,
    /// Channel index: 0 red, 1 green, 2 blue.
    pub colour_index: usize,
    /// The colour's wavelength, nanometres.
    pub wavelength_nm: f64,
    /// Time-multiplexed frame index.
    pub frame: usize,
    /// SLM levels applied to this pattern.
    pub quantisation: String,
    /// The float32-radians `.npy` file, if written.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub npy: Option<String>,
    /// The 8-bit grey `.png` file, if written.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub png: Option<String>,
}

/// `holo.json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HoloManifest {
    /// [`FORMAT`].
    pub format: String,
    /// Format version, [`VERSION`].
    pub version: u32,
    /// Frames per colour.
    pub frames: usize,
    /// The colours present, by name, in order.
    pub colours: Vec<String>,
    /// SLM levels applied to every pattern.
    pub quantisation: String,
    /// What made the set (free text).
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub description: String,
    /// The optics the patterns were computed for.
    pub optics: ConfigFile,
    /// One entry per (colour, frame).
    pub patterns: Vec<PatternEntry>,
}

/// Why a hologram directory could not be loaded or saved: a [`FileError`] naming the offending file.
pub type HoloDirError = FileError;

/// A validated set of phase patterns: for each colour present, `frames` patterns at the SLM resolution,
/// every phase finite. Only [`HoloSet::new`], [`HoloSet::from_f32`] and [`load_holo`] build one.
#[derive(Clone, Debug)]
pub struct HoloSet {
    optics: Optics,
    frames: usize,
    colours: Vec<Colour>,
    /// Colour-major: pattern of (colours[i], t) at `i * frames + t`.
    patterns: Patterns,
    description: String,
    quantisation: String,
}

/// The patterns as given: f64 planes, or f32 ones (what the core engine computes: its phases are f32
/// values, so nothing is lost, and a pattern takes 4 MB instead of 8 MB at 1280 x 800, which is what a
/// run of T frames allocates and page-faults 3T times).
#[derive(Clone, Debug)]
enum Patterns {
    F64(Vec<Plane>),
    /// The f32 patterns and their f64 view, made on the first [`HoloSet::phases`] call.
    F32(Vec<Grid<f32>>, OnceLock<Vec<Plane>>),
}

/// Why phase patterns do not make a [`HoloSet`].
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PatternError {
    /// No colour, or not one pattern list per colour.
    #[error("{colours} colours for {lists} pattern lists; need at least one colour")]
    Lists {
        /// Colours given.
        colours: usize,
        /// Pattern lists given.
        lists: usize,
    },
    /// A colour appears twice.
    #[error("colour {0} listed twice")]
    Twice(&'static str),
    /// Too few or too many frames.
    #[error("{0} frames: expected 1..={MAX_FRAMES}")]
    Frames(usize),
    /// A colour with another frame count than the first.
    #[error("{colour}: {got} frames, expected {expected} like {first}")]
    FrameCount {
        /// The colour.
        colour: &'static str,
        /// Its frames.
        got: usize,
        /// The first colour's frames.
        expected: usize,
        /// The first colour.
        first: &'static str,
    },
    /// A pattern of another size than the SLM.
    #[error("{colour} frame {frame}: {got:?}, expected the SLM's {expected:?} (width, height)")]
    Shape {
        /// The colour.
        colour: &'static str,
        /// The frame.
        frame: usize,
        /// The pattern's (width, height).
        got: (usize, usize),
        /// The SLM's.
        expected: (usize, usize),
    },
    /// A phase that is not a usable number of radians.
    #[error(
        "{colour} frame {frame}: the phase at pixel (x {x}, y {y}) is NaN, infinite or beyond +-{MAX_PHASE_RAD} rad \
         (expected radians, usually in [0, 2 pi); wrapping larger values keeps no precision)"
    )]
    Phase {
        /// The colour.
        colour: &'static str,
        /// The frame.
        frame: usize,
        /// Column.
        x: usize,
        /// Row.
        y: usize,
    },
}

/// Checks `phases[i][t]` against the colours and the SLM's shape; returns the frames per colour.
fn check_patterns<T>(
    optics: &Optics,
    colours: &[Colour],
    phases: &[Vec<Grid<T>>],
    finite: impl Fn(&T) -> bool,
) -> Result<usize, PatternError> {
    if colours.is_empty() || colours.len() != phases.len() {
        return Err(PatternError::Lists { colours: colours.len(), lists: phases.len() });
    }
    for (i, c) in colours.iter().enumerate() {
        if colours[..i].contains(c) {
            return Err(PatternError::Twice(c.name()));
        }
    }
    let frames = phases[0].len();
    if frames == 0 || frames > MAX_FRAMES {
        return Err(PatternError::Frames(frames));
    }
    let shape = (optics.width() as usize, optics.height() as usize);
    for (c, list) in colours.iter().zip(phases) {
        if list.len() != frames {
            return Err(PatternError::FrameCount {
                colour: c.name(),
                got: list.len(),
                expected: frames,
                first: colours[0].name(),
            });
        }
        for (t, p) in list.iter().enumerate() {
            if p.shape() != shape {
                return Err(PatternError::Shape { colour: c.name(), frame: t, got: p.shape(), expected: shape });
            }
            if let Some(i) = p.data().iter().position(|v| !finite(v)) {
                return Err(PatternError::Phase { colour: c.name(), frame: t, x: i % shape.0, y: i / shape.0 });
            }
        }
    }
    Ok(frames)
}

impl PartialEq for HoloSet {
    /// Same optics, colours, frames, texts and phase values (f32 patterns compare by their f64 values).
    fn eq(&self, other: &Self) -> bool {
        self.optics == other.optics
            && self.frames == other.frames
            && self.colours == other.colours
            && self.description == other.description
            && self.quantisation == other.quantisation
            && self.colours.iter().all(|&c| self.phases(c) == other.phases(c))
    }
}

impl HoloSet {
    /// Validates and wraps `phases[i][t]`, the pattern of `colours[i]` at frame `t` (radians).
    pub fn new(optics: Optics, colours: Vec<Colour>, phases: Vec<Vec<Plane>>) -> Result<Self, PatternError> {
        let frames = check_patterns(&optics, &colours, &phases, |v| v.abs() <= MAX_PHASE_RAD)?;
        let patterns = Patterns::F64(phases.into_iter().flatten().collect());
        Ok(HoloSet { optics, frames, colours, patterns, description: String::new(), quantisation: "none".into() })
    }

    /// [`HoloSet::new`] with f32 patterns, kept as f32 (the f64 view of [`HoloSet::phases`] is made when
    /// first asked for; [`save_holo`] writes without it).
    pub fn from_f32(optics: Optics, colours: Vec<Colour>, phases: Vec<Vec<Grid<f32>>>) -> Result<Self, PatternError> {
        let frames = check_patterns(&optics, &colours, &phases, |v| v.abs() as f64 <= MAX_PHASE_RAD)?;
        let patterns = Patterns::F32(phases.into_iter().flatten().collect(), OnceLock::new());
        Ok(HoloSet { optics, frames, colours, patterns, description: String::new(), quantisation: "none".into() })
    }

    /// Pattern `k` (colour-major) as f64, borrowed where an f64 copy exists.
    fn pattern(&self, k: usize) -> Option<Cow<'_, Plane>> {
        match &self.patterns {
            Patterns::F64(p) => p.get(k).map(Cow::Borrowed),
            Patterns::F32(p, view) => match view.get() {
                Some(v) => v.get(k).map(Cow::Borrowed),
                None => p.get(k).map(|g| Cow::Owned(g.map(|&v| v as f64))),
            },
        }
    }

    /// Records what made the set.
    pub fn with_description(mut self, description: &str) -> Self {
        self.description = description.to_string();
        self
    }

    /// Records the SLM levels applied (`"none"`, `"plm"`, `"uniform:BITS"`).
    pub fn with_quantisation(mut self, quantisation: &str) -> Self {
        self.quantisation = quantisation.to_string();
        self
    }

    /// The optics the patterns were computed for.
    pub fn optics(&self) -> &Optics {
        &self.optics
    }
    /// Frames per colour.
    pub fn frames(&self) -> usize {
        self.frames
    }
    /// The colours present.
    pub fn colours(&self) -> &[Colour] {
        &self.colours
    }
    /// What made the set.
    pub fn description(&self) -> &str {
        &self.description
    }
    /// The SLM levels applied.
    pub fn quantisation(&self) -> &str {
        &self.quantisation
    }
    /// The frames of one colour, `None` if absent (f32 patterns: their f64 view, made once).
    pub fn phases(&self, colour: Colour) -> Option<&[Plane]> {
        let i = self.colours.iter().position(|&c| c == colour)?;
        let all: &[Plane] = match &self.patterns {
            Patterns::F64(p) => p,
            Patterns::F32(p, view) => view.get_or_init(|| p.iter().map(|g| g.map(|&v| v as f64)).collect()),
        };
        all.get(i * self.frames..(i + 1) * self.frames)
    }
}

/// The file name of a pattern without extension: `phase_<colour>_<frame, 3 digits>`.
pub fn phase_file_stem(colour: Colour, frame: usize) -> String {
    format!("phase_{}_{frame:03}", colour.name())
}

/// Writes `set` as a directory at `dir`, atomically: the whole directory appears at once or not at all.
/// Every pattern is written twice: `.npy` (float32 radians, for analysis) and `.png` (8-bit, for SLMs).
pub fn save_holo(dir: &Path, set: &HoloSet, existing: Existing) -> Result<(), HoloDirError> {
    // AtomicDir's errors already name the path.
    let whole = |e: std::io::Error| HoloDirError { origin: "hologram directory".into(), problem: e.to_string() };
    let out = AtomicDir::create(dir, existing).map_err(whole)?;
    write_holo_into(&out, set)?;
    out.commit().map_err(whole)?;
    Ok(())
}

/// Writes `set`'s files into the uncommitted directory `out` (a caller adds its own files, such as a
/// report, before the one commit). Errors name the files at their final place.
pub fn write_holo_into(out: &AtomicDir, set: &HoloSet) -> Result<(), HoloDirError> {
    let dir = out.target();
    let mut patterns = Vec::with_capacity(set.colours.len() * set.frames);
    for (i, &c) in set.colours.iter().enumerate() {
        for t in 0..set.frames {
            let Some(phase) = set.pattern(i * set.frames + t) else { continue };
            let phase = phase.as_ref();
            let stem = phase_file_stem(c, t);
            let (npy_name, png_name) = (format!("{stem}.npy"), format!("{stem}.png"));
            let wrapped = phase.map(|&p| p.rem_euclid(std::f64::consts::TAU));
            npy::write_plane_f32(&out.join(&npy_name), &wrapped).or_else(|e| err(dir.join(&npy_name), e.problem))?;
            image::write_phase_png(&out.join(&png_name), phase).or_else(|e| err(dir.join(&png_name), e.problem))?;
            patterns.push(PatternEntry {
                colour: c.name().into(),
                colour_index: c.index(),
                wavelength_nm: set.optics.wavelength(c) * 1e9,
                frame: t,
                quantisation: set.quantisation.clone(),
                npy: Some(npy_name),
                png: Some(png_name),
            });
        }
    }
    let manifest = HoloManifest {
        format: FORMAT.into(),
        version: VERSION,
        frames: set.frames,
        colours: set.colours.iter().map(|c| c.name().to_string()).collect(),
        quantisation: set.quantisation.clone(),
        description: set.description.clone(),
        optics: ConfigFile::from_params(set.optics.params()),
        patterns,
    };
    let text = serde_json::to_string_pretty(&manifest).or_else(|e| err(dir.join(MANIFEST), e))?;
    atomic::write_file(&out.join(MANIFEST), text.as_bytes()).or_else(|e| err(dir.join(MANIFEST), e))?;
    Ok(())
}

fn colour_named(name: &str) -> Option<Colour> {
    Colour::ALL.into_iter().find(|c| c.name() == name)
}

/// A checked manifest: the parsed file, its validated optics and colours, and for each (colour, frame)
/// (colour-major) the file to read.
#[derive(Clone, Debug, PartialEq)]
pub struct CheckedManifest {
    /// The parsed file.
    pub manifest: HoloManifest,
    /// Its validated optics.
    pub optics: Optics,
    /// The colours, in order.
    pub colours: Vec<Colour>,
    /// File to read per (colour, frame), colour-major.
    pub files: Vec<String>,
}

/// Parses and checks `holo.json` text; `origin` names it in errors.
pub fn parse_manifest(text: &str, origin: &str) -> Result<CheckedManifest, HoloDirError> {
    let m: HoloManifest = match serde_json::from_str(text) {
        Ok(m) => m,
        Err(e) => return err(origin, format!("not a valid hologram manifest: {e}")),
    };
    if m.format != FORMAT || m.version != VERSION {
        return err(
            origin,
            format!("format {:?} version {}: expected {FORMAT:?} version {VERSION}", m.format, m.version),
        );
    }
    if m.frames == 0 || m.frames > MAX_FRAMES {
        return err(origin, format!("frames = {}: expected 1..={MAX_FRAMES}", m.frames));
    }
    let optics = m.optics.to_params().validate().or_else(|e| err(origin, format!("optics: {e}")))?;
    let mut colours = Vec::new();
    for name in &m.colours {
        let Some(c) = colour_named(name) else {
            return err(origin, format!("colours: unknown colour {name:?}, expected \"red\", \"green\" or \"blue\""));
        };
        if colours.contains(&c) {
            return err(origin, format!("colours: {name:?} listed twice"));
        }
        colours.push(c);
    }
    if colours.is_empty() {
        return err(origin, "colours: empty; expected at least one of \"red\", \"green\", \"blue\"");
    }
    let mut files: Vec<Option<String>> = vec![None; colours.len() * m.frames];
    for (i, p) in m.patterns.iter().enumerate() {
        let at = |what: String| HoloDirError { origin: origin.to_string(), problem: format!("patterns[{i}]: {what}") };
        let Some(c) = colour_named(&p.colour) else {
            return Err(at(format!("unknown colour {:?}", p.colour)));
        };
        let Some(ci) = colours.iter().position(|&x| x == c) else {
            return Err(at(format!("colour {:?} is not in colours", p.colour)));
        };
        if p.colour_index != c.index() {
            return Err(at(format!("colour_index {} for {:?}: expected {}", p.colour_index, p.colour, c.index())));
        }
        let lambda = optics.wavelength(c) * 1e9;
        if p.wavelength_nm.is_nan() || (p.wavelength_nm - lambda).abs() > WAVELENGTH_TOLERANCE_NM {
            return Err(at(format!("wavelength_nm {} for {:?}: the optics say {lambda}", p.wavelength_nm, p.colour)));
        }
        if p.frame >= m.frames {
            return Err(at(format!("frame {}: expected 0..{}", p.frame, m.frames)));
        }
        let file = p.npy.clone().or_else(|| p.png.clone());
        let Some(file) = file else { return Err(at("neither npy nor png given".into())) };
        if file.contains('/') || file.contains('\\') || file == ".." {
            return Err(at(format!("file {file:?}: expected a plain file name in the directory")));
        }
        let slot = &mut files[ci * m.frames + p.frame];
        if slot.is_some() {
            return Err(at(format!("{:?} frame {} listed twice", p.colour, p.frame)));
        }
        *slot = Some(file);
    }
    if let Some(missing) = files.iter().position(Option::is_none) {
        let (c, t) = (colours[missing / m.frames], missing % m.frames);
        return err(origin, format!("patterns: no entry for {} frame {t}", c.name()));
    }
    let files = files.into_iter().flatten().collect();
    Ok(CheckedManifest { manifest: m, optics, colours, files })
}

/// Loads a whole hologram directory: a complete [`HoloSet`] or an error naming the file.
pub fn load_holo(dir: &Path) -> Result<HoloSet, HoloDirError> {
    let manifest_path = dir.join(MANIFEST);
    let text =
        crate::io::read::read_text_capped(&manifest_path, crate::io::read::MAX_TEXT_BYTES, "a hologram manifest")
            .or_else(|e| err(&manifest_path, e.problem()))?;
    let checked = parse_manifest(&text, &manifest_path.display().to_string())?;
    let frames = checked.manifest.frames;
    let shape = (checked.optics.width() as usize, checked.optics.height() as usize);
    let mut phases: Vec<Vec<Plane>> = vec![Vec::with_capacity(frames); checked.colours.len()];
    for (k, file) in checked.files.iter().enumerate() {
        let path = dir.join(file);
        let phase = if file.ends_with(".npy") {
            read_npy_phase(&path).map_err(|e| e.to_string())
        } else {
            image::read_phase_png(&path).map_err(|e| e.problem)
        }
        .or_else(|e| err(&path, e))?;
        if phase.shape() != shape {
            return err(&path, format!("{:?} (width, height), expected the SLM's {shape:?}", phase.shape()));
        }
        if let Some(i) = phase.data().iter().position(|v| v.is_nan() || v.abs() > MAX_PHASE_RAD) {
            let (x, y) = (i % shape.0, i / shape.0);
            return err(
                &path,
                format!(
                    "the phase at pixel (x {x}, y {y}) is {}: expected radians within +-{MAX_PHASE_RAD} (usually \
                     [0, 2 pi); wrapping larger values keeps no precision)",
                    phase.data()[i]
                ),
            );
        }
        phases[k / frames].push(phase);
    }
    let set = HoloSet::new(checked.optics, checked.colours, phases).or_else(|e| err(dir, e))?;
    Ok(set.with_description(&checked.manifest.description).with_quantisation(&checked.manifest.quantisation))
}

/// Why a pattern file is not a phase plane (the reader adds the file's name).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
enum PhaseFileError {
    /// Not a readable `.npy` plane.
    #[error("{0}")]
    Npy(#[from] npy::Problem),
    /// Not radians.
    #[error("dtype {0}: expected float32 or float64 radians")]
    DType(String),
}

/// A float32/float64 phase plane from `.npy` (bytes are refused: they are levels, not radians).
fn read_npy_phase(path: &Path) -> Result<Plane, PhaseFileError> {
    let array = npy::read(path).map_err(|e| e.problem)?;
    match array.data.dtype() {
        npy::DType::F4 | npy::DType::F8 => Ok(array.into_plane()?),
        d => Err(PhaseFileError::DType(d.descr().to_string())),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rph_core::optics::OpticsParams;

    fn small_optics() -> Optics {
        OpticsParams { width: 8, height: 4, ..Default::default() }.validate().unwrap()
    }

    fn ramp(o: &Optics, offset: f64) -> Plane {
        Plane::from_fn(o.width() as usize, o.height() as usize, |x, y| offset + 0.1 * x as f64 + 0.7 * y as f64)
    }

    fn max_circular_error(a: &Plane, b: &Plane) -> f64 {
        a.data().iter().zip(b.data()).map(|(x, y)| crate::metrics::wrap_phase(x - y).abs()).fold(0.0, f64::max)
    }

    #[test]
    fn round_trips_through_npy_and_png() {
        let o = small_optics();
        let phases = vec![vec![ramp(&o, 0.0), ramp(&o, 1.0)], vec![ramp(&o, 2.0), ramp(&o, 3.0)]];
        let set = HoloSet::new(o, vec![Colour::Green, Colour::Red], phases).unwrap().with_description("test");
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path().join("h");
        save_holo(&dir, &set, Existing::Refuse).unwrap();
        assert!(dir.join("phase_red_001.npy").is_file() && dir.join("phase_red_001.png").is_file());
        let back = load_holo(&dir).unwrap();
        assert_eq!((back.frames(), back.colours()), (2, &[Colour::Green, Colour::Red][..]));
        assert_eq!((back.optics(), back.description(), back.quantisation()), (&o, "test", "none"));
        // npy is float32 radians: within f32 rounding of 2 pi (2.4e-7 rad) on the circle.
        let (a, b) = (&set.phases(Colour::Red).unwrap()[1], &back.phases(Colour::Red).unwrap()[1]);
        assert!(max_circular_error(a, b) < 1e-6);
        // Without the npy entries the loader falls back to the PNGs: nearest of 256 levels, half a level off.
        let text = std::fs::read_to_string(dir.join(MANIFEST)).unwrap();
        let mut m: HoloManifest = serde_json::from_str(&text).unwrap();
        m.patterns.iter_mut().for_each(|p| p.npy = None);
        std::fs::write(dir.join(MANIFEST), serde_json::to_string(&m).unwrap()).unwrap();
        let png = load_holo(&dir).unwrap();
        let b = &png.phases(Colour::Red).unwrap()[1];
        assert!(max_circular_error(a, b) <= std::f64::consts::PI / 256.0 + 1e-12);
    }

    #[test]
    fn rejects_bad_sets() {
        let o = small_optics();
        assert!(HoloSet::new(o, vec![Colour::Red], vec![vec![]]).is_err());
        assert!(HoloSet::new(o, vec![Colour::Red, Colour::Red], vec![vec![ramp(&o, 0.)], vec![ramp(&o, 0.)]]).is_err());
        let wrong = Plane::new(3, 3, 0.0);
        assert!(
            HoloSet::new(o, vec![Colour::Red], vec![vec![wrong]]).unwrap_err().to_string().contains("expected the SLM")
        );
        let nan = Plane::new(8, 4, f64::NAN);
        assert!(HoloSet::new(o, vec![Colour::Red], vec![vec![nan]]).unwrap_err().to_string().contains("NaN"));
    }

    #[test]
    fn rejects_bad_directories_naming_the_file() {
        let o = small_optics();
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path().join("h");
        let set = HoloSet::new(o, vec![Colour::Blue], vec![vec![ramp(&o, 0.0), ramp(&o, 0.5)]]).unwrap();
        save_holo(&dir, &set, Existing::Refuse).unwrap();
        assert!(save_holo(&dir, &set, Existing::Refuse).is_err(), "refuses a full directory");
        std::fs::remove_file(dir.join("phase_blue_001.npy")).unwrap();
        let e = load_holo(&dir).unwrap_err();
        assert!(e.origin.ends_with("phase_blue_001.npy"), "{e}");

        let manifest = std::fs::read_to_string(dir.join(MANIFEST)).unwrap();
        for (from, to, what) in [
            ("\"frames\": 2", "\"frames\": 0", "frames = 0"),
            ("\"frames\": 2", "\"frames\": 3", "no entry for blue frame 2"),
            ("\"colours\": [\n    \"blue\"", "\"colours\": [\n    \"purple\"", "unknown colour"),
            ("\"version\": 1", "\"version\": 7", "version 7"),
            ("\"pitch_um\": 10.8", "\"pitch_um\": -1.0", "slm.pitch_um = -1"),
            ("\"frames\": 2", "\"frames\": 2, \"speed\": 3", "unknown field"),
            ("\"colour_index\": 2", "\"colour_index\": 1", "colour_index 1"),
            ("\"wavelength_nm\": 450.0", "\"wavelength_nm\": 451.0", "wavelength_nm 451"),
            ("\"frame\": 1", "\"frame\": 0", "listed twice"),
            ("\"npy\": \"phase_blue_000.npy\"", "\"npy\": \"../x.npy\"", "plain file name"),
        ] {
            assert!(manifest.contains(from), "{from} not in {manifest}");
            let e = parse_manifest(&manifest.replacen(from, to, 1), "holo.json").unwrap_err();
            assert!(e.to_string().contains(what), "{what}: {e}");
        }
    }
}
