//! The MPI directory: `mpi.toml` plus one RGBA PNG per layer, loaded all-or-nothing.
//!
//! ```text
//! scene/
//!   mpi.toml       manifest (below)
//!   layer_00.png   layer 0: the lowest diopter (0 D = optical infinity, nearest the SLM)
//!   layer_01.png
//!   ...            layer_NN.png, two digits at least (layer_100.png past 99), one per diopter
//! ```
//!
//! Each layer PNG is RGBA (grey + alpha is accepted too and read as R = G = B), 8 or 16 bits, all
//! layers the same depth and the size given in the manifest. Colour is straight (not premultiplied);
//! alpha is coverage. A PNG without an alpha channel (RGB, grey, palette) is refused: coverage decides
//! occlusion, and silently treating a layer as opaque would hide every layer behind it.
//!
//! `mpi.toml` keys (all required except `colour_encoding`; unknown keys are errors):
//! - `version` (integer): format version, `1`.
//! - `width`, `height` (integers, 1..=32768): the size of every layer PNG, pixels.
//! - `diopters` (array of floats): one per layer, layer 0 first, finite, >= 0, strictly increasing.
//! - `bit_depth` (integer, 8 or 16): the bit depth of every layer PNG.
//! - `colour_encoding` (`"srgb"`, default, or `"linear"`): how the PNG colour samples encode linear
//!   intensity; `"linear"` is for data that is already linear (no transfer function is applied).
//!   Alpha is always linear coverage.
//!
//! Other files in the directory are ignored, except names `layer_*.png` that are not part of the
//! layer sequence: those are errors (a stray layer is more likely a mistake than a note).

use std::collections::BTreeSet;
use std::path::Path;

use rayon::prelude::*;
use rph_core::optics::{MAX_LAYERS, MAX_SIDE};
use serde::{Deserialize, Serialize};

use crate::grid::Grid;
use crate::io::FileError;
use crate::io::atomic::{self, AtomicDir, Existing};
use crate::io::file_error::fail as err;
use crate::io::image::{self, Depth, PngColour, PngLimits, linear_to_srgb, srgb_to_linear};
use crate::io::read::{MAX_TEXT_BYTES, read_capped, read_text_capped};
use crate::mpi::{Mpi, MpiLayer, check_layout_against_optics};
use rph_core::optics::Optics;

/// The manifest's file name.
pub const MANIFEST: &str = "mpi.toml";
/// The manifest format version this code reads and writes.
pub const VERSION: u32 = 1;

/// How colour samples in the layer PNGs relate to linear intensity.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ColourEncoding {
    /// sRGB transfer function (IEC 61966-2-1), as image tools write.
    #[default]
    Srgb,
    /// Samples are linear intensity already.
    Linear,
}

/// The parsed `mpi.toml`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Manifest {
    /// Format version ([`VERSION`]).
    pub version: u32,
    /// Layer width, pixels.
    pub width: u32,
    /// Layer height, pixels.
    pub height: u32,
    /// Bits per sample of every layer PNG: 8 or 16.
    pub bit_depth: u8,
    /// Colour transfer function of the PNGs.
    #[serde(default)]
    pub colour_encoding: ColourEncoding,
    /// Diopter of each layer, layer 0 first.
    pub diopters: Vec<f64>,
    /// The optics the layers were laid on, as the command that wrote them was told (`--config FILE`
    /// or the built-in defaults): informational, for the message when the MPI meets other optics.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub made_for: Option<String>,
}

/// Why an MPI directory could not be loaded or saved: a [`FileError`] naming the offending file.
pub type MpiDirError = FileError;

/// The file name of layer `index`: `layer_00.png`, ..., `layer_99.png`, `layer_100.png`.
pub fn layer_file_name(index: usize) -> String {
    format!("layer_{index:02}.png")
}

/// A manifest value serde accepts and the format does not (the reader adds the file's name).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ManifestError {
    /// Another format version.
    #[error("version = {0}: this rph reads version {VERSION}")]
    Version(u32),
    /// A side of 0 or past [`MAX_SIDE`].
    #[error("{key} = {value}: expected 1..={MAX_SIDE}")]
    Side {
        /// `width` or `height`.
        key: &'static str,
        /// The value.
        value: u32,
    },
    /// A bit depth other than 8 or 16.
    #[error("bit_depth = {0}: expected 8 or 16")]
    BitDepth(u8),
    /// No layers or too many.
    #[error("diopters has {0} entries: expected 1..={MAX_LAYERS}")]
    Layers(usize),
    /// A negative or non-finite diopter value.
    #[error("diopters[{index}] = {value}: expected a finite value >= 0")]
    Diopter {
        /// The layer.
        index: usize,
        /// The value.
        value: f64,
    },
    /// Diopters not strictly increasing.
    #[error("diopters[{index}] = {value}: must be greater than diopters[{}] = {previous} (layer 0 is the lowest diopter)", index - 1)]
    Order {
        /// The layer.
        index: usize,
        /// Its value.
        value: f64,
        /// The layer before's value.
        previous: f64,
    },
}

impl Manifest {
    /// Checks the values serde cannot: version, sizes, bit depth, diopter order.
    pub fn validate(&self) -> Result<(), ManifestError> {
        if self.version != VERSION {
            return Err(ManifestError::Version(self.version));
        }
        for (key, value) in [("width", self.width), ("height", self.height)] {
            if value == 0 || value > MAX_SIDE {
                return Err(ManifestError::Side { key, value });
            }
        }
        if self.bit_depth != 8 && self.bit_depth != 16 {
            return Err(ManifestError::BitDepth(self.bit_depth));
        }
        let n = self.diopters.len();
        if n == 0 || n > MAX_LAYERS as usize {
            return Err(ManifestError::Layers(n));
        }
        for (index, &value) in self.diopters.iter().enumerate() {
            if !value.is_finite() || value < 0.0 {
                return Err(ManifestError::Diopter { index, value });
            }
            if index > 0 && value <= self.diopters[index - 1] {
                return Err(ManifestError::Order { index, value, previous: self.diopters[index - 1] });
            }
        }
        Ok(())
    }

    /// The manifest as TOML text, with a comment line saying what it is.
    pub fn to_toml(&self) -> String {
        let body = toml::to_string(self).unwrap_or_default();
        format!("# rph MPI directory: layer_NN.png per diopter, layer 00 = lowest diopter\n{body}")
    }
}

/// Parses and validates `mpi.toml` text; `origin` names it in errors. Never panics.
pub fn parse_manifest(text: &str, origin: &str) -> Result<Manifest, MpiDirError> {
    let m: Manifest = match toml::from_str(text) {
        Ok(m) => m,
        Err(e) => return err(origin, format!("not a valid MPI manifest: {e}")),
    };
    m.validate().or_else(|p| err(origin, p))?;
    Ok(m)
}

/// 65536-entry decoding table: 16-bit code -> linear intensity.
fn srgb_table() -> Vec<f32> {
    (0..=65535u32).map(|c| srgb_to_linear(c as f32 / 65535.0)).collect()
}

/// Reads and validates `dir/mpi.toml`.
pub fn read_manifest(dir: &Path) -> Result<Manifest, MpiDirError> {
    let manifest_path = dir.join(MANIFEST);
    if !manifest_path.exists() && dir.is_dir() {
        return err(&manifest_path, "missing: not an MPI directory");
    }
    if !dir.exists() {
        return err(dir, "no such directory: expected an MPI directory (mpi.toml + layer_NN.png)");
    }
    let text = read_text_capped(&manifest_path, MAX_TEXT_BYTES, "an MPI manifest")
        .map_err(|e| MpiDirError { origin: manifest_path.display().to_string(), problem: e.problem() })?;
    parse_manifest(&text, &manifest_path.display().to_string())
}

/// Loads an MPI directory for a run with `optics` (`config` as the user gave it, for messages): the
/// manifest is checked against the optics before any layer is decoded, so a mismatched or oversized MPI
/// costs nothing, and every layer PNG is decoded within the optics' size.
pub fn load_mpi_for(dir: &Path, optics: &Optics, config: Option<&Path>) -> Result<Mpi, MpiDirError> {
    let m = read_manifest(dir)?;
    check_manifest_for(dir, &m, optics, config)?;
    load_layers(dir, m)
}

/// Checks the manifest `m` of `dir` against `optics` (`config` as the user gave it, for messages): an
/// error naming `dir`, what does not fit, and the configuration the MPI was made for when it differs.
pub fn check_manifest_for(dir: &Path, m: &Manifest, optics: &Optics, config: Option<&Path>) -> Result<(), MpiDirError> {
    if let Err(mismatch) = check_layout_against_optics((m.width as usize, m.height as usize), &m.diopters, optics) {
        let ours = crate::config::describe(config);
        let hint = match &m.made_for {
            Some(made) if *made != ours => format!("; the MPI was made for {made}: pass the same configuration"),
            Some(_) => String::new(),
            None => "; pass the --config the MPI was made with".to_string(),
        };
        return err(dir, format!("does not fit the optics of {ours}: {mismatch}{hint}"));
    }
    Ok(())
}

/// Loads and validates a whole MPI directory: a complete [`Mpi`] or an error naming the file. Layers
/// are decoded within the manifest's size (at most [`MAX_SIDE`] a side); a run with known optics uses
/// [`load_mpi_for`], which bounds them by the optics first.
pub fn load_mpi(dir: &Path) -> Result<Mpi, MpiDirError> {
    let m = read_manifest(dir)?;
    load_layers(dir, m)
}

/// The most bytes of a layer PNG of `w x h` pixels: the raw RGBA16 samples with a filter byte per row,
/// zlib's stored-block overhead (5 bytes per 65535: under 1/8192, bounded here by 1/64), and 16 MiB of
/// chunks beyond the image (text, ICC profiles).
fn max_layer_png_bytes(w: u32, h: u32) -> u64 {
    let raw = (w as u64 * 8 + 1) * h as u64;
    raw + raw / 64 + (16 << 20)
}

fn load_layers(dir: &Path, m: Manifest) -> Result<Mpi, MpiDirError> {
    let n = m.diopters.len();

    // The layer files present must be exactly layer_00.png .. layer_{n-1}.png.
    let entries = std::fs::read_dir(dir).or_else(|e| err(dir, format!("cannot list: {e}")))?;
    let mut found = BTreeSet::new();
    for entry in entries {
        let entry = entry.or_else(|e| err(dir, format!("cannot list: {e}")))?;
        let name = entry.file_name().to_string_lossy().into_owned();
        if name.starts_with("layer_") && name.ends_with(".png") {
            found.insert(name);
        }
    }
    let expected: Vec<String> = (0..n).map(layer_file_name).collect();
    if let Some(missing) = expected.iter().find(|e| !found.contains(*e)) {
        return err(dir.join(missing), format!("missing: {MANIFEST} lists {n} diopters"));
    }
    let wanted: BTreeSet<&String> = expected.iter().collect();
    if let Some(extra) = found.iter().find(|f| !wanted.contains(f)) {
        return err(dir.join(extra), format!("unexpected layer file: {MANIFEST} lists {n} diopters"));
    }

    let (w, h) = (m.width as usize, m.height as usize);
    let limits = PngLimits { max_side: m.width.max(m.height), max_pixels: m.width as u64 * m.height as u64 };
    let table = (m.colour_encoding == ColourEncoding::Srgb).then(srgb_table);
    let max_bytes = max_layer_png_bytes(m.width, m.height);
    let layers: Result<Vec<MpiLayer>, MpiDirError> = expected
        .par_iter()
        .map(|name| {
            let path = dir.join(name);
            let bytes = read_capped(&path, max_bytes, "a layer PNG of this MPI's size")
                .map_err(|e| MpiDirError { origin: dir.join(name).display().to_string(), problem: e.problem() })?;
            let img = image::decode_png_with(&bytes, &path.display().to_string(), limits)
                .or_else(|e| err(&path, e.problem))?;
            if img.rgba.shape() != (w, h) {
                let (gw, gh) = img.rgba.shape();
                return err(&path, format!("is {gw} x {gh}, {MANIFEST} says {w} x {h}"));
            }
            if img.bit_depth != m.bit_depth {
                return err(&path, format!("is {}-bit, {MANIFEST} says bit_depth = {}", img.bit_depth, m.bit_depth));
            }
            if !img.colour.has_alpha() {
                return err(
                    &path,
                    format!(
                        "is {} without an alpha channel; MPI layers need alpha (coverage): save as RGBA",
                        img.colour.name()
                    ),
                );
            }
            debug_assert!(matches!(img.colour, PngColour::Rgba | PngColour::GreyAlpha));
            let decode = |v: f32| match &table {
                Some(t) => t.get((v * 65535.0).round() as usize).copied().unwrap_or(1.0),
                None => v,
            };
            let plane = |c: usize| -> Grid<f32> { img.rgba.map(|p| if c == 3 { p[3] } else { decode(p[c]) }) };
            Ok(MpiLayer { colour: [plane(0), plane(1), plane(2)], alpha: plane(3) })
        })
        .collect();
    Mpi::new(m.diopters, layers?).or_else(|e| err(dir, e))
}

/// How [`save_mpi`] writes.
#[derive(Clone, Debug, PartialEq, Eq, Default)]
pub struct SaveOptions {
    /// Bits per PNG sample (default 16).
    pub depth: Depth,
    /// Colour transfer function of the files (default sRGB).
    pub encoding: ColourEncoding,
    /// What to do with an existing, non-empty target directory (default: refuse).
    pub existing: Existing,
    /// The optics the MPI was laid on, recorded as `made_for` ([`crate::config::describe`]).
    pub made_for: Option<String>,
}

/// Encodes one layer as RGBA PNG bytes.
pub fn encode_layer(layer: &MpiLayer, options: &SaveOptions) -> Result<Vec<u8>, String> {
    let (w, h) = layer.alpha.shape();
    let enc = |v: f32| match options.encoding {
        ColourEncoding::Srgb => linear_to_srgb(v),
        ColourEncoding::Linear => v,
    };
    let mut s = Vec::with_capacity(w * h * 4);
    for i in 0..w * h {
        let [r, g, b] = &layer.colour;
        s.extend([enc(r.data()[i]), enc(g.data()[i]), enc(b.data()[i]), layer.alpha.data()[i]]);
    }
    image::encode_png(w, h, 4, options.depth, &s)
}

/// The validated manifest that describes `mpi` written with `options`; `dir` names it in the error.
fn manifest_of(dir: &Path, mpi: &Mpi, options: &SaveOptions) -> Result<Manifest, MpiDirError> {
    let manifest = Manifest {
        version: VERSION,
        width: u32::try_from(mpi.width()).unwrap_or(u32::MAX),
        height: u32::try_from(mpi.height()).unwrap_or(u32::MAX),
        bit_depth: options.depth.bits(),
        colour_encoding: options.encoding,
        diopters: mpi.diopters().to_vec(),
        made_for: options.made_for.clone(),
    };
    manifest.validate().or_else(|p| err(dir, format!("cannot be saved: {p}")))?;
    Ok(manifest)
}

/// Writes `mpi` as a directory at `dir`, atomically: the whole directory appears at once or not at all.
pub fn save_mpi(dir: &Path, mpi: &Mpi, options: &SaveOptions) -> Result<(), MpiDirError> {
    // Refused before the directory is claimed.
    manifest_of(dir, mpi, options)?;
    // AtomicDir's errors already name the path.
    let whole = |e: std::io::Error| MpiDirError { origin: "MPI directory".into(), problem: e.to_string() };
    let out = AtomicDir::create(dir, options.existing).map_err(whole)?;
    write_mpi_into(&out, mpi, options)?;
    out.commit().map_err(whole)?;
    Ok(())
}

/// Writes `mpi`'s files into the uncommitted directory `out` (claimed by the caller before its work).
pub fn write_mpi_into(out: &AtomicDir, mpi: &Mpi, options: &SaveOptions) -> Result<(), MpiDirError> {
    let dir = out.target();
    let manifest = manifest_of(dir, mpi, options)?;
    mpi.layers().par_iter().enumerate().try_for_each(|(i, layer)| {
        let path = out.join(&layer_file_name(i));
        let bytes = encode_layer(layer, options).or_else(|e| err(dir.join(layer_file_name(i)), e))?;
        atomic::write_file(&path, &bytes).or_else(|e| err(dir.join(layer_file_name(i)), e))
    })?;
    atomic::write_file(&out.join(MANIFEST), manifest.to_toml().as_bytes()).or_else(|e| err(dir.join(MANIFEST), e))?;
    Ok(())
}

pub use crate::mpi::{DIOPTER_TOLERANCE, OpticsMismatch, check_against_optics};

#[cfg(test)]
mod tests;
