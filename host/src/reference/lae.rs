//! Linear amplitude encoders (LAE): the per-pixel scale and bias applied to each layer's amplitude.
//!
//! `E = (s * A + b) * exp(i phi)` with `s`, `b` of shape [L, T, C, H, W] (docs/DESIGN.md section 3). Identity
//! (s = 1, b = 0) is plain amplitude discard; compositing takes `Option<&Lae>` and `None` means identity,
//! so the common case stores nothing.

use rph_core::optics::Colour;

use super::error::{ReferenceError, check_shape};
use crate::grid::Plane;

/// Scale and bias planes for every (layer, frame, colour).
#[derive(Clone, Debug, PartialEq)]
pub struct Lae {
    layers: usize,
    frames: usize,
    width: usize,
    height: usize,
    scale: Vec<Plane>,
    bias: Vec<Plane>,
}

impl Lae {
    /// Wraps planes indexed `(layer * frames + frame) * 3 + colour`; all must share one shape and be finite.
    pub fn new(layers: usize, frames: usize, scale: Vec<Plane>, bias: Vec<Plane>) -> Result<Self, ReferenceError> {
        let n = layers.checked_mul(frames).and_then(|v| v.checked_mul(3)).ok_or(ReferenceError::Parameter {
            name: "LAE layers x frames",
            value: layers as f64 * frames as f64,
            reason: "too many planes",
        })?;
        for (what, v) in [("LAE scale planes", &scale), ("LAE bias planes", &bias)] {
            if v.len() != n {
                return Err(ReferenceError::Count { what, got: v.len(), expected: n });
            }
        }
        let shape = scale.first().map_or((0, 0), |p| p.shape());
        for (name, planes) in [("scale", &scale), ("bias", &bias)] {
            for (i, p) in planes.iter().enumerate() {
                let (l, t, c) = (i / (3 * frames), (i / 3) % frames, i % 3);
                let what = || format!("LAE {name} (layer {l}, frame {t}, colour {c})");
                check_shape(what, p.shape(), shape)?;
                if let Some(&v) = p.data().iter().find(|v| !v.is_finite()) {
                    return Err(ReferenceError::Parameter { name: "LAE sample", value: v, reason: "must be finite" });
                }
            }
        }
        Ok(Lae { layers, frames, width: shape.0, height: shape.1, scale, bias })
    }

    /// The identity encoder (s = 1, b = 0) stored explicitly, e.g. as a training start.
    pub fn identity(layers: usize, frames: usize, width: usize, height: usize) -> Self {
        let n = layers * frames * 3;
        Lae {
            layers,
            frames,
            width,
            height,
            scale: vec![Plane::new(width, height, 1.0); n],
            bias: vec![Plane::new(width, height, 0.0); n],
        }
    }

    /// Layer count L.
    pub fn layers(&self) -> usize {
        self.layers
    }
    /// Frame count T.
    pub fn frames(&self) -> usize {
        self.frames
    }
    /// Plane shape (width, height).
    pub fn shape(&self) -> (usize, usize) {
        (self.width, self.height)
    }

    /// (scale, bias) of a layer, frame and colour; `None` past the stored layers or frames.
    pub fn get(&self, layer: usize, frame: usize, colour: Colour) -> Option<(&Plane, &Plane)> {
        if layer >= self.layers || frame >= self.frames {
            return None;
        }
        let i = (layer * self.frames + frame) * 3 + colour.index();
        Some((self.scale.get(i)?, self.bias.get(i)?))
    }

    /// (scale, bias) planes, mutable (for training).
    pub fn get_mut(&mut self, layer: usize, frame: usize, colour: Colour) -> Option<(&mut Plane, &mut Plane)> {
        if layer >= self.layers || frame >= self.frames {
            return None;
        }
        let i = (layer * self.frames + frame) * 3 + colour.index();
        Some((self.scale.get_mut(i)?, self.bias.get_mut(i)?))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn validates_counts_shapes_and_values() {
        let p = |v: f64| Plane::new(4, 3, v);
        assert!(Lae::new(2, 1, vec![p(1.0); 6], vec![p(0.0); 6]).is_ok());
        assert!(matches!(Lae::new(2, 1, vec![p(1.0); 5], vec![p(0.0); 6]), Err(ReferenceError::Count { .. })));
        let mut odd = vec![p(1.0); 6];
        odd[4] = Plane::new(3, 3, 1.0);
        let e = Lae::new(2, 1, odd, vec![p(0.0); 6]).unwrap_err();
        assert!(e.to_string().contains("layer 1, frame 0, colour 1"), "{e}");
        let mut nan = vec![p(0.0); 6];
        nan[0] = p(f64::NAN);
        assert!(Lae::new(2, 1, vec![p(1.0); 6], nan).is_err());
        let id = Lae::identity(2, 3, 4, 3);
        assert_eq!(id.get(1, 2, Colour::Blue).map(|(s, _)| s[(0, 0)]), Some(1.0));
        assert!(id.get(2, 0, Colour::Red).is_none());
        assert!(id.get(0, 3, Colour::Red).is_none());
    }
}
