//! The one optics configuration every stage reads.
//!
//! [`OpticsParams`] is plain, unvalidated data (what a file or a caller supplies). [`OpticsParams::validate`]
//! is the only way to get an [`Optics`], so a stage that holds an `Optics` holds a set-up in which light
//! propagates, the layers are ordered and every buffer size fits. All derived quantities (layer diopters,
//! distances, gaps, diffraction angles, padding) are methods of `Optics`, computed from the same fields.

mod error;
mod eyepiece;

pub use error::{ConfigError, Expected, Field};
pub use eyepiece::EyepieceModel;
use eyepiece::Mapping;

use crate::longhop::Propagation;

/// A laser colour. The index order (red, green, blue) is the channel order everywhere.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Colour {
    /// Channel 0 (660 nm by default).
    Red,
    /// Channel 1 (520 nm by default).
    Green,
    /// Channel 2 (450 nm by default).
    Blue,
}

impl Colour {
    /// All colours in channel order.
    pub const ALL: [Colour; 3] = [Colour::Red, Colour::Green, Colour::Blue];

    /// The channel index: red 0, green 1, blue 2.
    pub fn index(self) -> usize {
        self as usize
    }

    /// The colour of a channel index, `None` past 2.
    pub fn from_index(i: usize) -> Option<Colour> {
        Colour::ALL.get(i).copied()
    }

    /// Lower-case name, for file names and tables.
    pub fn name(self) -> &'static str {
        match self {
            Colour::Red => "red",
            Colour::Green => "green",
            Colour::Blue => "blue",
        }
    }
}

/// The largest SLM side accepted, pixels (keeps every index and FFT size in range on 32-bit targets).
pub const MAX_SIDE: u32 = 32_768;
/// The largest layer count accepted.
pub const MAX_LAYERS: u32 = 1024;
/// The largest pixel pitch accepted, metres (1 mm): larger values are unit mistakes.
pub const MAX_PITCH_M: f64 = 1e-3;
/// The farthest a layer may lie from the SLM, metres (10 m): farther values are unit mistakes.
pub const MAX_DISTANCE_M: f64 = 10.0;
/// Slack when deriving the layer count from a step, so that a range that is a whole number of steps
/// (6 D / 0.3 D = 20.000000000000004 in f64) does not gain a layer.
const STEP_COUNT_SLACK: f64 = 1e-9;

/// Unvalidated optics parameters, SI units. [`Default`] is the paper's display (docs/DESIGN.md section 2).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OpticsParams {
    /// Phase pixels per row.
    pub width: u32,
    /// Phase pixel rows.
    pub height: u32,
    /// SLM pixel pitch, metres.
    pub pitch_m: f64,
    /// Laser wavelengths in channel order (red, green, blue), metres.
    pub wavelengths_m: [f64; 3],
    /// Diopter of layer 0 (0 = optical infinity).
    pub diopter_min: f64,
    /// Diopter of the last layer, nearest the viewer.
    pub diopter_max: f64,
    /// Largest allowed layer spacing, diopters (the eye's depth of field); fixes the layer count
    /// `N = ceil(range / step) + 1` unless `layers` is given.
    pub max_diopter_step: f64,
    /// Explicit layer count; overrides the count derived from `max_diopter_step`.
    pub layers: Option<u32>,
    /// How diopters map to distances.
    pub eyepiece: EyepieceModel,
    /// Distance from the SLM to layer 0 (the `diopter_min` layer), metres.
    pub far_layer_m: f64,
    /// Distance from the SLM to the last (`diopter_max`) layer, metres.
    pub near_layer_m: f64,
}

impl Default for OpticsParams {
    fn default() -> Self {
        OpticsParams {
            width: 1280,
            height: 800,
            pitch_m: 10.8e-6,
            wavelengths_m: [660e-9, 520e-9, 450e-9],
            diopter_min: 0.0,
            diopter_max: 6.0,
            max_diopter_step: 0.31,
            layers: None,
            eyepiece: EyepieceModel::Telecentric,
            far_layer_m: 0.095,
            near_layer_m: 0.100,
        }
    }
}

fn err(field: Field, value: f64, expected: Expected, reason: &'static str) -> ConfigError {
    ConfigError { field, value, expected, reason }
}

fn finite(field: Field, value: f64) -> Result<f64, ConfigError> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(err(field, value, Expected::Finite, "NaN and infinity have no meaning here"))
    }
}

impl OpticsParams {
    /// Checks every field and derives the layer table; never panics.
    pub fn validate(&self) -> Result<Optics, ConfigError> {
        for (field, side) in [(Field::Width, self.width), (Field::Height, self.height)] {
            if side == 0 {
                return Err(err(field, 0.0, Expected::AtLeast(1.0), "an SLM has at least one pixel"));
            }
            if side > MAX_SIDE {
                return Err(err(
                    field,
                    side as f64,
                    Expected::AtMost(MAX_SIDE as f64),
                    "keeps sizes in range on 32-bit targets",
                ));
            }
        }
        let pitch = finite(Field::Pitch, self.pitch_m)?;
        if pitch <= 0.0 {
            return Err(err(Field::Pitch, pitch, Expected::Above(0.0), "pixels have a positive size"));
        }
        if pitch > MAX_PITCH_M {
            return Err(err(
                Field::Pitch,
                pitch,
                Expected::AtMost(MAX_PITCH_M),
                "no SLM has pixels over a millimetre: the unit is micrometres",
            ));
        }
        for colour in Colour::ALL {
            let field = Field::Wavelength(colour);
            let lambda = finite(field, self.wavelengths_m[colour.index()])?;
            if lambda <= 0.0 {
                return Err(err(field, lambda, Expected::Above(0.0), "light has a positive wavelength"));
            }
            if lambda >= 2.0 * pitch {
                return Err(err(
                    field,
                    lambda,
                    Expected::Below(2.0 * pitch),
                    "at 2 x pitch or more no diffracted order propagates",
                ));
            }
        }
        let d_min = finite(Field::DiopterMin, self.diopter_min)?;
        if d_min < 0.0 {
            return Err(err(
                Field::DiopterMin,
                d_min,
                Expected::AtLeast(0.0),
                "negative diopters lie beyond optical infinity",
            ));
        }
        let d_max = finite(Field::DiopterMax, self.diopter_max)?;
        if d_max < d_min {
            return Err(err(
                Field::DiopterMax,
                d_max,
                Expected::AtLeast(d_min),
                "layers run from diopter_min to diopter_max",
            ));
        }
        let range = d_max - d_min;
        let layers = match self.layers {
            Some(n) => n,
            None => {
                let step = finite(Field::MaxDiopterStep, self.max_diopter_step)?;
                if step <= 0.0 {
                    return Err(err(
                        Field::MaxDiopterStep,
                        step,
                        Expected::Above(0.0),
                        "layers need a positive spacing",
                    ));
                }
                let gaps = libm::ceil(range / step - STEP_COUNT_SLACK).max(0.0);
                if gaps + 1.0 > MAX_LAYERS as f64 {
                    return Err(err(
                        Field::MaxDiopterStep,
                        step,
                        Expected::AtLeast(range / (MAX_LAYERS - 1) as f64),
                        "the derived layer count must stay within MAX_LAYERS",
                    ));
                }
                gaps as u32 + 1
            }
        };
        if layers == 0 {
            return Err(err(Field::Layers, 0.0, Expected::AtLeast(1.0), "an MPI has at least one layer"));
        }
        if layers > MAX_LAYERS {
            return Err(err(Field::Layers, layers as f64, Expected::AtMost(MAX_LAYERS as f64), "bounded working set"));
        }
        if layers == 1 && range > 0.0 {
            return Err(err(
                Field::Layers,
                1.0,
                Expected::AtLeast(2.0),
                "one layer cannot span diopter_min..diopter_max; set them equal",
            ));
        }
        if layers > 1 && range == 0.0 {
            return Err(err(
                Field::DiopterMax,
                d_max,
                Expected::Above(d_min),
                "several layers need distinct, increasing diopters",
            ));
        }
        let volume = self.width as u64 * self.height as u64 * layers as u64 * 3;
        if volume > u32::MAX as u64 {
            let limit = u32::MAX as u64 / (self.width as u64 * self.height as u64 * 3);
            return Err(err(
                Field::Layers,
                layers as f64,
                Expected::AtMost(limit as f64),
                "width x height x layers x 3 colours must index in 32 bits",
            ));
        }
        let far = finite(Field::FarLayerDistance, self.far_layer_m)?;
        if far < 0.0 {
            return Err(err(Field::FarLayerDistance, far, Expected::AtLeast(0.0), "layers lie in front of the SLM"));
        }
        let near = finite(Field::NearLayerDistance, self.near_layer_m)?;
        for (field, z) in [(Field::FarLayerDistance, far), (Field::NearLayerDistance, near)] {
            if z > MAX_DISTANCE_M {
                return Err(err(
                    field,
                    z,
                    Expected::AtMost(MAX_DISTANCE_M),
                    "a near-eye display's layers lie within metres of the SLM: the unit is millimetres",
                ));
            }
        }
        if range > 0.0 && near <= far {
            return Err(err(
                Field::NearLayerDistance,
                near,
                Expected::Above(far),
                "higher diopters sit farther from the SLM (nearer the viewer)",
            ));
        }
        if range == 0.0 && near != far {
            return Err(err(
                Field::NearLayerDistance,
                near,
                Expected::AtMost(far),
                "a single plane has one distance; set near_layer_mm = far_layer_mm",
            ));
        }
        let mapping = Mapping::solve(self.eyepiece, d_min, d_max, far, near).ok_or(err(
            Field::NearLayerDistance,
            near,
            Expected::Below(far + range / (d_min * d_max).max(f64::MIN_POSITIVE)),
            "no thin-lens eyepiece puts these diopters at these distances",
        ))?;
        let optics = Optics { params: OpticsParams { layers: Some(layers), ..*self }, layers, mapping };
        // The long hop pads each side by the diffraction spread; that grid must index in 32 bits too.
        for colour in Colour::ALL {
            let pad = optics.long_hop_padding_px(colour);
            let w = self.width as f64 + 2.0 * pad as f64;
            let h = self.height as f64 + 2.0 * pad as f64;
            if w * h > u32::MAX as f64 {
                // (W + 2 pad)(H + 2 pad) <= 2^32 - 1 solved for pad; pad = z tan(theta) / pitch then gives
                // the steepest diffraction angle, and sin(theta) = lambda / (2 pitch) the longest wavelength,
                // that fit at this distance (distances are bounded above, so the wavelength is at fault).
                let (sw, sh) = (self.width as f64, self.height as f64);
                let disc = (sw + sh) * (sw + sh) - 4.0 * (sw * sh - u32::MAX as f64);
                let pad_max = ((libm::sqrt(disc.max(0.0)) - (sw + sh)) / 4.0).max(0.0);
                let tan_max = pad_max * pitch / near.max(f64::MIN_POSITIVE);
                let lambda_max = 2.0 * pitch * tan_max / libm::sqrt(1.0 + tan_max * tan_max);
                return Err(err(
                    Field::Wavelength(colour),
                    optics.wavelength(colour),
                    Expected::Below(lambda_max),
                    "the long hop's padded grid (the diffraction spread per side over near_layer_mm) must index in 32 bits",
                ));
            }
        }
        Ok(optics)
    }
}

/// One MPI layer's place in the volume.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Layer {
    /// Layer index, 0 = diopter_min (nearest the SLM).
    pub index: u32,
    /// The layer's diopter.
    pub diopter: f64,
    /// Distance from the SLM, metres.
    pub distance_m: f64,
    /// Distance from the previous layer, metres; 0 for layer 0 (the field before it is zero, so nothing
    /// propagates into it).
    pub gap_before_m: f64,
}

/// A validated optics configuration. Only [`OpticsParams::validate`] builds one.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Optics {
    params: OpticsParams,
    layers: u32,
    mapping: Mapping,
}

impl Default for Optics {
    /// The paper's display: the validated [`OpticsParams::default`].
    fn default() -> Self {
        match OpticsParams::default().validate() {
            Ok(o) => o,
            // The defaults are tested to validate; this arm only keeps the function panic-free.
            Err(_) => Optics { params: OpticsParams::default(), layers: 1, mapping: Mapping::Single { z: 0.095 } },
        }
    }
}

impl Optics {
    /// The parameters this was validated from, with `layers` resolved.
    pub fn params(&self) -> &OpticsParams {
        &self.params
    }
    /// Phase pixels per row.
    pub fn width(&self) -> u32 {
        self.params.width
    }
    /// Phase pixel rows.
    pub fn height(&self) -> u32 {
        self.params.height
    }
    /// SLM pixel pitch, metres.
    pub fn pitch(&self) -> f64 {
        self.params.pitch_m
    }
    /// Wavelength of a colour, metres.
    pub fn wavelength(&self, colour: Colour) -> f64 {
        self.params.wavelengths_m[colour.index()]
    }
    /// A propagation over `z` metres (negative: backwards) at a colour's wavelength on this pitch, with a
    /// band-edge `taper` (what [`crate::longhop::Transfer`] and the f64 reference define H from).
    pub fn propagation(&self, colour: Colour, z: f64, taper: f64) -> Propagation {
        Propagation { pitch: self.pitch(), wavelength: self.wavelength(colour), z, taper }
    }
    /// The eyepiece model.
    pub fn eyepiece(&self) -> EyepieceModel {
        self.params.eyepiece
    }
    /// The eyepiece focal length implied by the anchors, metres; `None` for a single plane.
    pub fn focal_length(&self) -> Option<f64> {
        self.mapping.focal_length()
    }
    /// Number of MPI layers N.
    pub fn layer_count(&self) -> u32 {
        self.layers
    }
    /// Diopter spacing between layers (0 for a single layer).
    pub fn diopter_step(&self) -> f64 {
        if self.layers > 1 {
            (self.params.diopter_max - self.params.diopter_min) / (self.layers - 1) as f64
        } else {
            0.0
        }
    }
    /// Distance from the SLM of a plane at `diopter`, metres (any diopter, not only layers').
    pub fn distance_of_diopter(&self, diopter: f64) -> f64 {
        self.mapping.distance(diopter)
    }

    /// Layer `index`, or `None` past the last layer.
    pub fn layer(&self, index: u32) -> Option<Layer> {
        if index >= self.layers {
            return None;
        }
        let diopter_of = |i: u32| {
            if i + 1 == self.layers {
                self.params.diopter_max
            } else {
                // One rounding, so that 3 x 0.3 D is 0.9 D and not 0.8999999999999999 D.
                let p = &self.params;
                p.diopter_min + (p.diopter_max - p.diopter_min) * i as f64 / (self.layers - 1) as f64
            }
        };
        let diopter = diopter_of(index);
        let distance_m = self.mapping.distance(diopter);
        let gap_before_m = if index == 0 { 0.0 } else { distance_m - self.mapping.distance(diopter_of(index - 1)) };
        Some(Layer { index, diopter, distance_m, gap_before_m })
    }

    /// All layers, from layer 0 (nearest the SLM) to the last.
    pub fn layers(&self) -> impl Iterator<Item = Layer> + '_ {
        (0..self.layers).filter_map(|i| self.layer(i))
    }

    /// Distance from the SLM to the last layer, metres: the long hop back to the SLM.
    pub fn long_hop_distance(&self) -> f64 {
        self.layer(self.layers - 1).map_or(self.params.far_layer_m, |l| l.distance_m)
    }

    /// Largest diffraction half-angle of the SLM at a colour, `asin(lambda / 2 pitch)`, radians.
    pub fn diffraction_half_angle(&self, colour: Colour) -> f64 {
        libm::asin(self.wavelength(colour) / (2.0 * self.pitch()))
    }

    /// Lateral spread of the diffraction cone over `distance_m`, pixels: `|z| tan(theta) / pitch`.
    pub fn spread_px(&self, colour: Colour, distance_m: f64) -> f64 {
        libm::fabs(distance_m) * libm::tan(self.diffraction_half_angle(colour)) / self.pitch()
    }

    /// Zero padding per side for a linear (non-wrapping) long hop of a colour, pixels: the diffraction
    /// spread over [`Optics::long_hop_distance`], rounded up (docs/DESIGN.md section 3).
    pub fn long_hop_padding_px(&self, colour: Colour) -> u32 {
        let px = libm::ceil(self.spread_px(colour, self.long_hop_distance()));
        if px < u32::MAX as f64 { px as u32 } else { u32::MAX }
    }
}

#[cfg(test)]
mod tests;
