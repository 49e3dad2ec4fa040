//! The hologram directory: `holo.toml` plus one phase pattern per (colour, frame), loaded all-or-nothing.
//!
//! ```text
//! holo/
//!   holo.toml            manifest (below), including the optics the patterns were computed for
//!   phase_red_000.png    colour red, frame 0
//!   phase_red_001.png    ...
//!   phase_green_000.png
//! ```
//!
//! `holo.toml` keys (unknown keys are errors):
//! - `version` (integer): format version, `1`.
//! - `frames` (integer, 1..=1024): time-multiplexed frames per colour.
//! - `colours` (array of `"red"`, `"green"`, `"blue"`): the colours present, each once.
//! - `encoding`: `"png8"` (8-bit grey PNG, phase = value * 2 pi / 256, see [`crate::io::image`]) or
//!   `"npy"` (2-D `.npy`, float32 or float64 radians, shape (height, width)).
//! - `description` (string, optional): what made the set.
//! - `[optics]`: the optics configuration, with the same sections and keys as an `--config` file
//!   (`docs/CONFIG.md`); the phase patterns must have its SLM resolution.

use std::path::Path;

use rph_core::optics::{Colour, Optics};
use serde::{Deserialize, Serialize};

use crate::config::ConfigFile;
use crate::grid::Plane;
use crate::io::atomic::{self, AtomicDir, Existing};
use crate::io::{image, npy};

/// The manifest's file name.
pub const MANIFEST: &str = "holo.toml";
/// The manifest format version this code reads and writes.
pub const VERSION: u32 = 1;
/// The most frames per colour accepted.
pub const MAX_FRAMES: usize = 1024;

/// How the phase patterns are stored.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum PhaseEncoding {
    /// 8-bit grey PNG, 256 levels on the circle (what an SLM pipeline consumes).
    #[default]
    Png8,
    /// `.npy` float64 radians (lossless, for Python users).
    Npy,
}

impl PhaseEncoding {
    fn extension(self) -> &'static str {
        match self {
            PhaseEncoding::Png8 => "png",
            PhaseEncoding::Npy => "npy",
        }
    }
}

/// `holo.toml`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HoloManifest {
    /// Format version, [`VERSION`].
    pub version: u32,
    /// Frames per colour.
    pub frames: usize,
    /// The colours present, by name.
    pub colours: Vec<String>,
    /// How the patterns are stored.
    pub encoding: PhaseEncoding,
    /// What made the set (free text).
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub description: String,
    /// The optics the patterns were computed for.
    pub optics: ConfigFile,
}

/// Why a hologram directory could not be loaded or saved; names the offending file.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{origin}: {problem}")]
pub struct HoloDirError {
    /// The file or directory at fault.
    pub origin: String,
    /// What is wrong.
    pub problem: String,
}

fn err<T>(origin: impl AsRef<Path>, problem: impl std::fmt::Display) -> Result<T, HoloDirError> {
    Err(HoloDirError { origin: origin.as_ref().display().to_string(), problem: problem.to_string() })
}

/// A validated set of phase patterns: for each colour present, `frames` patterns at the SLM resolution,
/// every phase finite. Only [`HoloSet::new`] and [`load_holo`] build one.
#[derive(Clone, Debug, PartialEq)]
pub struct HoloSet {
    optics: Optics,
    frames: usize,
    colours: Vec<Colour>,
    /// Colour-major: pattern of (colours[i], t) at `i * frames + t`.
    phases: Vec<Plane>,
    description: String,
}

impl HoloSet {
    /// Validates and wraps `phases[i][t]`, the pattern of `colours[i]` at frame `t` (radians).
    pub fn new(
        optics: Optics,
        colours: Vec<Colour>,
        phases: Vec<Vec<Plane>>,
        description: &str,
    ) -> Result<Self, String> {
        if colours.is_empty() || colours.len() != phases.len() {
            return Err(format!(
                "{} colours for {} pattern lists; need at least one colour",
                colours.len(),
                phases.len()
            ));
        }
        for (i, c) in colours.iter().enumerate() {
            if colours[..i].contains(c) {
                return Err(format!("colour {} listed twice", c.name()));
            }
        }
        let frames = phases[0].len();
        if frames == 0 || frames > MAX_FRAMES {
            return Err(format!("{frames} frames: expected 1..={MAX_FRAMES}"));
        }
        let shape = (optics.width() as usize, optics.height() as usize);
        for (c, list) in colours.iter().zip(&phases) {
            if list.len() != frames {
                return Err(format!(
                    "{}: {} frames, expected {frames} like {}",
                    c.name(),
                    list.len(),
                    colours[0].name()
                ));
            }
            for (t, p) in list.iter().enumerate() {
                if p.shape() != shape {
                    return Err(format!(
                        "{} frame {t}: {:?}, expected the SLM's {shape:?} (width, height)",
                        c.name(),
                        p.shape()
                    ));
                }
                if p.data().iter().any(|v| !v.is_finite()) {
                    return Err(format!("{} frame {t}: a phase is NaN or infinite", c.name()));
                }
            }
        }
        let phases = phases.into_iter().flatten().collect();
        Ok(HoloSet { optics, frames, colours, phases, description: description.to_string() })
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
    /// The frames of one colour, `None` if absent.
    pub fn phases(&self, colour: Colour) -> Option<&[Plane]> {
        let i = self.colours.iter().position(|&c| c == colour)?;
        self.phases.get(i * self.frames..(i + 1) * self.frames)
    }
}

/// The file name of a pattern: `phase_<colour>_<frame, 3 digits>.<png|npy>`.
pub fn phase_file_name(colour: Colour, frame: usize, encoding: PhaseEncoding) -> String {
    format!("phase_{}_{frame:03}.{}", colour.name(), encoding.extension())
}

/// Writes `set` as a directory at `dir`, atomically: the whole directory appears at once or not at all.
pub fn save_holo(dir: &Path, set: &HoloSet, encoding: PhaseEncoding, existing: Existing) -> Result<(), HoloDirError> {
    let manifest = HoloManifest {
        version: VERSION,
        frames: set.frames,
        colours: set.colours.iter().map(|c| c.name().to_string()).collect(),
        encoding,
        description: set.description.clone(),
        optics: ConfigFile::from_params(set.optics.params()),
    };
    let text = toml::to_string(&manifest).or_else(|e| err(dir.join(MANIFEST), e))?;
    // AtomicDir's errors already name the path.
    let whole = |e: std::io::Error| HoloDirError { origin: "hologram directory".into(), problem: e.to_string() };
    let out = AtomicDir::create(dir, existing).map_err(whole)?;
    for &c in &set.colours {
        for (t, phase) in set.phases(c).unwrap_or_default().iter().enumerate() {
            let name = phase_file_name(c, t, encoding);
            let path = out.join(&name);
            let written = match encoding {
                PhaseEncoding::Png8 => image::write_phase_png(&path, phase).map_err(|e| e.problem),
                PhaseEncoding::Npy => npy::write_plane_f64(&path, phase).map_err(|e| e.problem.to_string()),
            };
            written.or_else(|e| err(dir.join(&name), e))?;
        }
    }
    let header = "# rph hologram set: phase_<colour>_<frame>.<ext> per colour and frame\n";
    atomic::write_file(&out.join(MANIFEST), format!("{header}{text}").as_bytes())
        .or_else(|e| err(dir.join(MANIFEST), e))?;
    out.commit().map_err(whole)?;
    Ok(())
}

/// Parses and checks `holo.toml` text; returns the manifest, its validated optics and colours.
pub fn parse_manifest(text: &str, origin: &str) -> Result<(HoloManifest, Optics, Vec<Colour>), HoloDirError> {
    let m: HoloManifest = match toml::from_str(text) {
        Ok(m) => m,
        Err(e) => return err(origin, format!("not a valid hologram manifest: {e}")),
    };
    if m.version != VERSION {
        return err(origin, format!("version = {}: expected {VERSION}", m.version));
    }
    if m.frames == 0 || m.frames > MAX_FRAMES {
        return err(origin, format!("frames = {}: expected 1..={MAX_FRAMES}", m.frames));
    }
    let optics = m.optics.to_params().validate().or_else(|e| err(origin, format!("[optics] {e}")))?;
    let mut colours = Vec::new();
    for name in &m.colours {
        let Some(c) = Colour::ALL.into_iter().find(|c| c.name() == name) else {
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
    Ok((m, optics, colours))
}

/// Loads a whole hologram directory: a complete [`HoloSet`] or an error naming the file.
pub fn load_holo(dir: &Path) -> Result<HoloSet, HoloDirError> {
    let manifest_path = dir.join(MANIFEST);
    let text = std::fs::read_to_string(&manifest_path).or_else(|e| err(&manifest_path, format!("cannot read: {e}")))?;
    let (m, optics, colours) = parse_manifest(&text, &manifest_path.display().to_string())?;
    let shape = (optics.width() as usize, optics.height() as usize);
    let mut phases = Vec::with_capacity(colours.len());
    for &c in &colours {
        let mut list = Vec::with_capacity(m.frames);
        for t in 0..m.frames {
            let path = dir.join(phase_file_name(c, t, m.encoding));
            if !path.is_file() {
                return err(&path, "missing (holo.toml lists this colour and frame)");
            }
            let phase = match m.encoding {
                PhaseEncoding::Png8 => image::read_phase_png(&path).map_err(|e| e.problem),
                PhaseEncoding::Npy => read_npy_phase(&path),
            }
            .or_else(|e| err(&path, e))?;
            if phase.shape() != shape {
                return err(&path, format!("{:?} (width, height), expected the SLM's {shape:?}", phase.shape()));
            }
            list.push(phase);
        }
        phases.push(list);
    }
    HoloSet::new(optics, colours, phases, &m.description).or_else(|e| err(dir, e))
}

/// A float32/float64 phase plane from `.npy` (bytes are refused: they are levels, not radians).
fn read_npy_phase(path: &Path) -> Result<Plane, String> {
    let array = npy::read(path).map_err(|e| e.problem.to_string())?;
    match array.data.dtype() {
        npy::DType::F4 | npy::DType::F8 => array.into_plane().map_err(|e| e.to_string()),
        d => Err(format!("dtype {}: expected float32 or float64 radians", d.descr())),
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

    #[test]
    fn round_trips_in_both_encodings() {
        let o = small_optics();
        let phases = vec![vec![ramp(&o, 0.0), ramp(&o, 1.0)], vec![ramp(&o, 2.0), ramp(&o, 3.0)]];
        let set = HoloSet::new(o, vec![Colour::Green, Colour::Red], phases, "test").unwrap();
        let tmp = tempfile::tempdir().unwrap();
        for enc in [PhaseEncoding::Npy, PhaseEncoding::Png8] {
            let dir = tmp.path().join(format!("{enc:?}"));
            save_holo(&dir, &set, enc, Existing::Refuse).unwrap();
            assert!(dir.join("phase_red_001").with_extension(enc.extension()).is_file());
            let back = load_holo(&dir).unwrap();
            assert_eq!(back.frames(), 2);
            assert_eq!(back.colours(), &[Colour::Green, Colour::Red]);
            assert_eq!(back.optics(), &o);
            assert_eq!(back.description(), "test");
            let (a, b) = (&set.phases(Colour::Red).unwrap()[1], &back.phases(Colour::Red).unwrap()[1]);
            // npy is exact; png8 keeps the nearest of 256 levels: within half a level (pi / 256) on the circle.
            let tol = if enc == PhaseEncoding::Npy { 0.0 } else { std::f64::consts::PI / 256.0 + 1e-12 };
            for (x, y) in a.data().iter().zip(b.data()) {
                let d = crate::metrics::wrap_phase(x - y).abs();
                assert!(d <= tol, "{enc:?}: {x} vs {y}");
            }
        }
    }

    #[test]
    fn rejects_bad_sets_and_directories_naming_the_file() {
        let o = small_optics();
        assert!(HoloSet::new(o, vec![Colour::Red], vec![vec![]], "").is_err());
        assert!(
            HoloSet::new(o, vec![Colour::Red, Colour::Red], vec![vec![ramp(&o, 0.)], vec![ramp(&o, 0.)]], "").is_err()
        );
        let wrong = Plane::new(3, 3, 0.0);
        assert!(HoloSet::new(o, vec![Colour::Red], vec![vec![wrong]], "").unwrap_err().contains("expected the SLM"));
        let nan = Plane::new(8, 4, f64::NAN);
        assert!(HoloSet::new(o, vec![Colour::Red], vec![vec![nan]], "").unwrap_err().contains("NaN"));

        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path().join("h");
        let set = HoloSet::new(o, vec![Colour::Blue], vec![vec![ramp(&o, 0.0), ramp(&o, 0.5)]], "").unwrap();
        save_holo(&dir, &set, PhaseEncoding::Png8, Existing::Refuse).unwrap();
        assert!(save_holo(&dir, &set, PhaseEncoding::Png8, Existing::Refuse).is_err(), "refuses a full directory");
        std::fs::remove_file(dir.join("phase_blue_001.png")).unwrap();
        let e = load_holo(&dir).unwrap_err();
        assert!(e.origin.ends_with("phase_blue_001.png") && e.problem.contains("missing"), "{e}");

        let manifest = std::fs::read_to_string(dir.join(MANIFEST)).unwrap();
        for (from, to, what) in [
            ("frames = 2", "frames = 0", "frames = 0"),
            ("\"blue\"", "\"purple\"", "unknown colour"),
            ("version = 1", "version = 7", "version = 7"),
            ("pitch_um = 10.8", "pitch_um = -1.0", "slm.pitch_um = -1"),
            ("frames = 2", "frames = 2\nspeed = 3", "unknown field"),
        ] {
            assert!(manifest.contains(from), "{from} not in {manifest}");
            let e = parse_manifest(&manifest.replace(from, to), "holo.toml").unwrap_err();
            assert!(e.to_string().contains(what), "{what}: {e}");
        }
    }
}
