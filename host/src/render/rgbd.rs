//! RGB-D: a colour image and a depth map, taken from the eye's position with the view's orientation,
//! into the MPI.
//!
//! Depth is the distance along the optical axis (z-depth): a 16-bit grey PNG in millimetres (0 = no
//! data) or a 2-D `.npy` (float32 / float64) in metres (0, negative or non-finite = no data). The
//! colour image is sRGB (decoded to linear). Intrinsics are pinhole `fx fy cx cy` in the colour image's
//! pixels, from flags or, by default, the display's field of view (`fx = fy = F_0 w_img / w_slm`, the
//! principal point at the image centre).
//!
//! Each MPI pixel on layer `i` looks up the RGB-D pixel its viewing direction falls on (nearest
//! neighbour: both cameras share the eye, so this is an exact inverse mapping with no holes) and takes
//! it, with alpha = its slab weight ([`Slabs::weight`]), when its depth belongs to layer `i`.
//!
//! **Limitation: an RGB-D image has no hidden content.** Behind every foreground pixel the layers are
//! empty, so a pupil off the centre sees dark fringes beside depth edges (the artefact the paper
//! contrasts against). `dilate` fills a documented guess: at a depth edge (a 4-neighbour 5 % or more
//! farther) the farther side's colour and depth are copied up to `dilate` pixels in under the nearer
//! side, into the farther layer: invisible in the centre view, background colour instead of black in
//! the pupil views.

use std::path::Path;

use super::RenderError;
use super::camera::Camera;
use super::raster::LayerPlanes;
use super::slab::Slabs;
use crate::io::image::{PngColour, read_png, srgb_to_linear};
use crate::io::npy;

/// Relative depth step that counts as an edge for the dilation.
pub const EDGE_STEP: f32 = 0.05;

/// A colour image with its depth.
#[derive(Clone, Debug, PartialEq)]
pub struct Rgbd {
    /// Pixels per row.
    pub width: usize,
    /// Rows.
    pub height: usize,
    /// Linear RGB, row-major.
    pub colour: Vec<[f32; 3]>,
    /// Depth in metres; 0 = no data.
    pub depth: Vec<f32>,
}

/// Pinhole intrinsics in the colour image's pixels.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Intrinsics {
    /// Focal lengths, pixels.
    pub fx: f64,
    /// Vertical focal length, pixels.
    pub fy: f64,
    /// Principal point, pixels (pixel centres at `i + 1/2`).
    pub cx: f64,
    /// Principal point row.
    pub cy: f64,
}

impl Intrinsics {
    /// The display's field of view for an image of `width` x `height`.
    pub fn from_camera(camera: &Camera, width: usize, height: usize) -> Intrinsics {
        let f = camera.focal_px[0] * width as f64 / camera.width as f64;
        Intrinsics { fx: f, fy: f, cx: width as f64 / 2.0, cy: height as f64 / 2.0 }
    }
}

/// Reads the colour PNG and the depth map (`.png` 16-bit mm or `.npy` metres).
pub fn load(colour: &Path, depth: &Path) -> Result<Rgbd, RenderError> {
    let png =
        read_png(colour).map_err(|e| RenderError::input(colour, format!("expected a colour PNG: {}", e.problem)))?;
    let (w, h) = png.rgba.shape();
    let colour_px = png.rgba.data().iter().map(|p| [p[0], p[1], p[2]].map(srgb_to_linear)).collect();
    let is_npy = depth.extension().is_some_and(|e| e.eq_ignore_ascii_case("npy"));
    let (dw, dh, d): (usize, usize, Vec<f32>) = if is_npy {
        let plane = npy::read(depth)
            .and_then(|a| a.into_plane().map_err(|p| npy::NpyError { origin: depth.display().to_string(), problem: p }))
            .map_err(|e| {
                RenderError::input(depth, format!("expected a 2-D float .npy depth map in metres: {}", e.problem))
            })?;
        let (dw, dh) = plane.shape();
        (dw, dh, plane.data().iter().map(|&v| if v.is_finite() && v > 0.0 { v as f32 } else { 0.0 }).collect())
    } else {
        let png =
            read_png(depth).map_err(|e| RenderError::input(depth, format!("expected a depth PNG: {}", e.problem)))?;
        if png.bit_depth != 16 || png.colour != PngColour::Grey {
            return Err(RenderError::input(
                depth,
                format!(
                    "{}-bit {} PNG: expected a 16-bit grey PNG of depth in millimetres (0 = no data)",
                    png.bit_depth,
                    png.colour.name()
                ),
            ));
        }
        let (dw, dh) = png.rgba.shape();
        (dw, dh, png.rgba.data().iter().map(|p| (p[0] * 65535.0).round() * 1e-3).collect())
    };
    if (dw, dh) != (w, h) {
        return Err(RenderError::input(depth, format!("{dw} x {dh}: expected the colour image's size, {w} x {h}")));
    }
    Ok(Rgbd { width: w, height: h, colour: colour_px, depth: d })
}

/// Background samples behind depth edges: `dilate` passes of copying the farther 4-neighbour's
/// (colour, depth) into pixels that are at least [`EDGE_STEP`] nearer.
fn background(img: &Rgbd, dilate: usize) -> Vec<Option<([f32; 3], f32)>> {
    let (w, h) = (img.width, img.height);
    let mut bg: Vec<Option<([f32; 3], f32)>> = vec![None; w * h];
    for _ in 0..dilate {
        let prev = bg.clone();
        for y in 0..h {
            for x in 0..w {
                let i = y * w + x;
                let d = img.depth[i];
                if d <= 0.0 || prev[i].is_some() {
                    continue;
                }
                let mut best: Option<([f32; 3], f32)> = None;
                let neighbours =
                    [(x > 0, i.wrapping_sub(1)), (x + 1 < w, i + 1), (y > 0, i.wrapping_sub(w)), (y + 1 < h, i + w)];
                for (ok, j) in neighbours {
                    if !ok {
                        continue;
                    }
                    let cand = prev[j].or((img.depth[j] > 0.0).then(|| (img.colour[j], img.depth[j])));
                    if let Some((c, dj)) = cand
                        && dj > d * (1.0 + EDGE_STEP)
                        && best.is_none_or(|b| dj > b.1)
                    {
                        best = Some((c, dj));
                    }
                }
                bg[i] = best;
            }
        }
    }
    bg
}

/// Renders an RGB-D image into one [`LayerPlanes`] per slab.
pub fn render_rgbd(img: &Rgbd, intr: Intrinsics, camera: &Camera, slabs: &Slabs, dilate: usize) -> Vec<LayerPlanes> {
    use rayon::prelude::*;
    let (w, h) = (camera.width, camera.height);
    let bg = background(img, dilate);
    (0..slabs.len())
        .into_par_iter()
        .map(|layer| {
            let mut out = LayerPlanes::transparent(w * h);
            let f = camera.focal_px[layer];
            for v in 0..h {
                let ty = (v as f64 + 0.5 - camera.cy) / f;
                let sy = (intr.cy + intr.fy * ty).floor();
                if !(0.0..img.height as f64).contains(&sy) {
                    continue;
                }
                for u in 0..w {
                    let tx = (u as f64 + 0.5 - camera.cx) / f;
                    let sx = (intr.cx + intr.fx * tx).floor();
                    if !(0.0..img.width as f64).contains(&sx) {
                        continue;
                    }
                    let s = sy as usize * img.width + sx as usize;
                    let own = (img.depth[s] > 0.0).then(|| (img.colour[s], img.depth[s]));
                    // The pixel's own sample first; the dilated background where the own is not here.
                    for sample in [own, bg[s]].into_iter().flatten() {
                        let wgt = slabs.weight(layer, 1.0 / sample.1 as f64);
                        if wgt > 0.0 {
                            let o = v * w + u;
                            out.alpha[o] = wgt;
                            for c in 0..3 {
                                out.colour[c][o] = sample.0[c].clamp(0.0, 1.0);
                            }
                            break;
                        }
                    }
                }
            }
            out
        })
        .collect()
}
