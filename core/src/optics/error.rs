//! Validation errors that name the field, the value and what was expected.

use core::fmt;

use super::Colour;

/// A parameter of [`super::OpticsParams`], named as the user writes it in the TOML configuration.
///
/// Values inside the crate are SI; [`Field::unit_scale`] converts them to the unit in the field's name,
/// so an error message reads in the user's units (`slm.pitch_um = 0`), not in metres.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Field {
    /// `slm.width`: phase pixels per row.
    Width,
    /// `slm.height`: phase pixel rows.
    Height,
    /// `slm.pitch_um`: pixel pitch.
    Pitch,
    /// `light.wavelengths_nm[c]`: the laser wavelength of one colour.
    Wavelength(Colour),
    /// `volume.diopter_min`: the diopter of layer 0.
    DiopterMin,
    /// `volume.diopter_max`: the diopter of the last layer.
    DiopterMax,
    /// `volume.max_diopter_step`: the largest allowed spacing between layers.
    MaxDiopterStep,
    /// `volume.layers`: the layer count.
    Layers,
    /// `volume.far_layer_mm`: SLM-to-layer-0 distance.
    FarLayerDistance,
    /// `volume.near_layer_mm`: SLM-to-last-layer distance.
    NearLayerDistance,
}

impl Field {
    /// The field's path in the TOML configuration file.
    pub fn name(self) -> &'static str {
        match self {
            Field::Width => "slm.width",
            Field::Height => "slm.height",
            Field::Pitch => "slm.pitch_um",
            Field::Wavelength(Colour::Red) => "light.wavelengths_nm[0] (red)",
            Field::Wavelength(Colour::Green) => "light.wavelengths_nm[1] (green)",
            Field::Wavelength(Colour::Blue) => "light.wavelengths_nm[2] (blue)",
            Field::DiopterMin => "volume.diopter_min",
            Field::DiopterMax => "volume.diopter_max",
            Field::MaxDiopterStep => "volume.max_diopter_step",
            Field::Layers => "volume.layers",
            Field::FarLayerDistance => "volume.far_layer_mm",
            Field::NearLayerDistance => "volume.near_layer_mm",
        }
    }

    /// Factor from the SI value to the unit in [`Field::name`].
    pub fn unit_scale(self) -> f64 {
        match self {
            Field::Pitch => 1e6,
            Field::Wavelength(_) => 1e9,
            Field::FarLayerDistance | Field::NearLayerDistance => 1e3,
            _ => 1.0,
        }
    }
}

/// What a valid value looks like. Limits are SI, like the values.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Expected {
    /// A finite number (not NaN or infinite).
    Finite,
    /// Strictly greater than the limit.
    Above(f64),
    /// Greater than or equal to the limit.
    AtLeast(f64),
    /// Strictly less than the limit.
    Below(f64),
    /// Less than or equal to the limit.
    AtMost(f64),
}

/// Why an [`super::OpticsParams`] was rejected: the field, its value (SI) and what was expected.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ConfigError {
    /// The offending parameter.
    pub field: Field,
    /// Its value, SI units (counts as they are).
    pub value: f64,
    /// The bound it broke.
    pub expected: Expected,
    /// Why the bound exists, in a few words.
    pub reason: &'static str,
}

/// A number as a person reads it: plain in the usual range, in exponent form when very large or small
/// (so that `1e300` is not printed as three hundred digits).
struct Readable(f64);

impl fmt::Display for Readable {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let v = self.0;
        let a = libm::fabs(v);
        if v.is_finite() && a != 0.0 && !(1e-4..1e9).contains(&a) { write!(f, "{v:e}") } else { write!(f, "{v}") }
    }
}

impl fmt::Display for ConfigError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let s = self.field.unit_scale();
        write!(f, "{} = {}: expected ", self.field.name(), Readable(self.value * s))?;
        match self.expected {
            Expected::Finite => write!(f, "a finite number")?,
            Expected::Above(l) => write!(f, "> {}", Readable(l * s))?,
            Expected::AtLeast(l) => write!(f, ">= {}", Readable(l * s))?,
            Expected::Below(l) => write!(f, "< {}", Readable(l * s))?,
            Expected::AtMost(l) => write!(f, "<= {}", Readable(l * s))?,
        }
        write!(f, " ({})", self.reason)
    }
}

impl core::error::Error for ConfigError {}
