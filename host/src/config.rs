//! The optics configuration file (TOML), in user units, mapped onto [`rph_core::optics::OpticsParams`].
//!
//! Every field is optional and defaults to the paper's display; unknown keys are rejected so that a typo
//! (`pitch_mm`) cannot silently leave a default in place. See `docs/CONFIG.md` for the full reference.

use std::path::Path;

use rph_core::optics::{ConfigError as OpticsError, EyepieceModel, Optics, OpticsParams};

use crate::io::read::ReadError;
use serde::{Deserialize, Serialize};

/// The whole file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ConfigFile {
    /// The spatial light modulator.
    pub slm: SlmSection,
    /// The lasers.
    pub light: LightSection,
    /// The MPI volume and the eyepiece.
    pub volume: VolumeSection,
}

/// `[slm]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SlmSection {
    /// Phase pixels per row.
    pub width: u32,
    /// Phase pixel rows.
    pub height: u32,
    /// Pixel pitch, micrometres.
    pub pitch_um: f64,
}

/// `[light]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LightSection {
    /// Wavelengths of red, green and blue, nanometres: exactly three values.
    #[serde(deserialize_with = "three_wavelengths")]
    pub wavelengths_nm: [f64; 3],
}

/// Reads `wavelengths_nm` as a list of exactly three numbers (red, green, blue), naming the count given
/// otherwise: a fourth value must not be dropped silently.
fn three_wavelengths<'de, D: serde::Deserializer<'de>>(d: D) -> Result<[f64; 3], D::Error> {
    let v = Vec::<f64>::deserialize(d)?;
    <[f64; 3]>::try_from(v.as_slice()).map_err(|_| {
        serde::de::Error::custom(format!(
            "{} values given, expected exactly 3 (red, green, blue, in nanometres)",
            v.len()
        ))
    })
}

/// `[volume]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct VolumeSection {
    /// Diopter of layer 0 (0 = optical infinity).
    pub diopter_min: f64,
    /// Diopter of the last layer.
    pub diopter_max: f64,
    /// Largest layer spacing, diopters; fixes the layer count unless `layers` is set.
    pub max_diopter_step: f64,
    /// Explicit layer count (overrides `max_diopter_step`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub layers: Option<u32>,
    /// `"telecentric"` (eye at the back focal plane, uniform gaps) or `"thin-lens"` (eye at the lens).
    pub eyepiece: EyepieceName,
    /// Distance from the SLM to layer 0 (diopter_min), millimetres.
    pub far_layer_mm: f64,
    /// Distance from the SLM to the last layer (diopter_max), millimetres.
    pub near_layer_mm: f64,
}

/// The eyepiece model as written in the file.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum EyepieceName {
    /// [`EyepieceModel::Telecentric`].
    Telecentric,
    /// [`EyepieceModel::ThinLens`].
    ThinLens,
}

impl Default for ConfigFile {
    fn default() -> Self {
        ConfigFile::from_params(&OpticsParams::default())
    }
}
impl Default for SlmSection {
    fn default() -> Self {
        ConfigFile::default().slm
    }
}
impl Default for LightSection {
    fn default() -> Self {
        ConfigFile::default().light
    }
}
impl Default for VolumeSection {
    fn default() -> Self {
        ConfigFile::default().volume
    }
}

impl ConfigFile {
    /// The file that describes `p` (SI -> user units).
    pub fn from_params(p: &OpticsParams) -> Self {
        ConfigFile {
            slm: SlmSection { width: p.width, height: p.height, pitch_um: p.pitch_m * 1e6 },
            light: LightSection { wavelengths_nm: p.wavelengths_m.map(|l| l * 1e9) },
            volume: VolumeSection {
                diopter_min: p.diopter_min,
                diopter_max: p.diopter_max,
                max_diopter_step: p.max_diopter_step,
                layers: p.layers,
                eyepiece: match p.eyepiece {
                    EyepieceModel::Telecentric => EyepieceName::Telecentric,
                    EyepieceModel::ThinLens => EyepieceName::ThinLens,
                },
                far_layer_mm: p.far_layer_m * 1e3,
                near_layer_mm: p.near_layer_m * 1e3,
            },
        }
    }

    /// The unvalidated parameters (user units -> SI; dividing, so that 10.8 um is exactly `10.8e-6`).
    pub fn to_params(&self) -> OpticsParams {
        OpticsParams {
            width: self.slm.width,
            height: self.slm.height,
            pitch_m: self.slm.pitch_um / 1e6,
            wavelengths_m: self.light.wavelengths_nm.map(|l| l / 1e9),
            diopter_min: self.volume.diopter_min,
            diopter_max: self.volume.diopter_max,
            max_diopter_step: self.volume.max_diopter_step,
            layers: self.volume.layers,
            eyepiece: match self.volume.eyepiece {
                EyepieceName::Telecentric => EyepieceModel::Telecentric,
                EyepieceName::ThinLens => EyepieceModel::ThinLens,
            },
            far_layer_m: self.volume.far_layer_mm / 1e3,
            near_layer_m: self.volume.near_layer_mm / 1e3,
        }
    }

    /// Parses TOML text; `origin` names the source in errors.
    pub fn parse(text: &str, origin: &str) -> Result<Self, ConfigError> {
        toml::from_str(text).map_err(|error| ConfigError::Toml { origin: origin.to_string(), error })
    }

    /// The file as TOML text.
    pub fn to_toml(&self) -> String {
        toml::to_string(self).unwrap_or_default()
    }
}

/// Why an optics configuration was refused; every message names its origin.
#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    /// The file could not be read.
    #[error(transparent)]
    Read(#[from] ReadError),
    /// Not TOML of the configuration's shape (the parser's message is the source).
    #[error("{origin}: not a valid rph optics configuration")]
    Toml {
        /// The file or other source.
        origin: String,
        /// What the TOML parser found.
        #[source]
        error: toml::de::Error,
    },
    /// A value out of its range.
    #[error("{origin}: {error}")]
    Optics {
        /// The file, or "built-in defaults".
        origin: String,
        /// The field, the value and the bound.
        error: OpticsError,
    },
}

/// Parses and validates configuration text; errors name `origin`, the field, the value and the bound.
pub fn optics_from_str(text: &str, origin: &str) -> Result<Optics, ConfigError> {
    let file = ConfigFile::parse(text, origin)?;
    file.to_params().validate().map_err(|error| ConfigError::Optics { origin: origin.to_string(), error })
}

/// How messages name the optics a command runs with: the `--config` file as given, or the defaults.
pub fn describe(path: Option<&Path>) -> String {
    match path {
        Some(p) => format!("--config {}", p.display()),
        None => "the built-in defaults (no --config)".to_string(),
    }
}

/// Loads the optics from `path`, or the defaults when `path` is `None`.
pub fn load_optics(path: Option<&Path>) -> Result<Optics, ConfigError> {
    match path {
        None => OpticsParams::default()
            .validate()
            .map_err(|error| ConfigError::Optics { origin: "built-in defaults".into(), error }),
        Some(p) => {
            let text =
                crate::io::read::read_text_capped(p, crate::io::read::MAX_TEXT_BYTES, "an optics configuration")?;
            optics_from_str(&text, &p.display().to_string())
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn empty_file_is_the_default_display() {
        let o = optics_from_str("", "empty").unwrap();
        assert_eq!(o, Optics::default());
        assert_eq!(o.layer_count(), 21);
    }

    #[test]
    fn partial_sections_keep_other_defaults_and_convert_units() {
        let o = optics_from_str("[slm]\npitch_um = 8.0\n[volume]\neyepiece = \"thin-lens\"\n", "t").unwrap();
        assert_eq!(o.pitch(), 8.0e-6);
        assert_eq!(o.width(), 1280);
        assert_eq!(o.eyepiece(), EyepieceModel::ThinLens);
        assert!((o.long_hop_distance() - 0.1).abs() < 1e-15);
    }

    #[test]
    fn unknown_keys_are_rejected_with_their_name() {
        // The chain as the CLI prints it (anyhow's alternate form: the message, then the TOML parser's).
        let e = anyhow::Error::from(optics_from_str("[slm]\npitch_mm = 0.0108\n", "cfg.toml").unwrap_err());
        let msg = format!("{e:#}");
        assert!(msg.contains("cfg.toml") && msg.contains("pitch_mm"), "{msg}");
        assert!(optics_from_str("[lens]\nf = 1\n", "x").is_err());
    }

    #[test]
    fn validation_errors_name_file_field_value_and_bound() {
        let e = optics_from_str("[slm]\npitch_um = 0\n", "cfg.toml").unwrap_err();
        assert_eq!(e.to_string(), "cfg.toml: slm.pitch_um = 0: expected > 0 (pixels have a positive size)");
    }

    #[test]
    fn wavelengths_must_be_exactly_three() {
        for list in ["[600.0, 500.0, 400.0, 300.0]", "[600.0, 500.0]", "[]"] {
            let e = optics_from_str(&format!("[light]\nwavelengths_nm = {list}\n"), "cfg.toml").unwrap_err();
            let msg = format!("{:#}", anyhow::Error::from(e));
            assert!(msg.contains("cfg.toml") && msg.contains("expected exactly 3"), "{msg}");
        }
        let o = optics_from_str("[light]\nwavelengths_nm = [640.0, 530.0, 460.0]\n", "c").unwrap();
        assert_eq!(o.params().wavelengths_m, [640e-9, 530e-9, 460e-9]);
    }

    #[test]
    fn round_trips_through_toml() {
        let p = OpticsParams { layers: Some(11), eyepiece: EyepieceModel::ThinLens, ..Default::default() };
        let text = ConfigFile::from_params(&p).to_toml();
        let back = ConfigFile::parse(&text, "rt").unwrap().to_params();
        assert_eq!(back.layers, Some(11));
        assert_eq!(back.eyepiece, EyepieceModel::ThinLens);
        assert!((back.pitch_m - p.pitch_m).abs() < 1e-18);
    }
}
