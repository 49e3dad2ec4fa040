//! 3D Gaussian splatting into the MPI: EWA projection, SH colour, slab assignment, and front-to-back
//! blending per layer, tile by tile (16 x 16 pixels) as 3DGS rasterisers do.
//!
//! For a Gaussian with centre `m`, scales `s` and rotation `R`: `Sigma = R S S^T R^T` (world), `Sigma_c
//! = W Sigma W^T` (camera, `W` the world-to-camera rotation), and on layer `i` (focal length `F_i`)
//! `Sigma' = J Sigma_c J^T + 0.3 I` px^2 with the Jacobian of `u = c_x + F x / z`, `v = c_y - F y / z`
//! (`z = -z_c` the depth): `J = [[F/z, 0, F x/z^2], [0, -F/z, -F y/z^2]]`. The pixel weight is `alpha_k
//! = min(0.99, o exp(-r^2 / 2))`, `r^2 = d^T Sigma'^-1 d`, cut at `r <= 3` and at `alpha_k < 1/255`.
//! Colour: `0.5 + sum SH_lm(dir) c_lm` for the view direction from the eye (degree <= 3), clamped at 0,
//! and taken as sRGB-encoded (3DGS trains on sRGB images), decoded to linear light for the MPI.
//!
//! Each Gaussian goes to the layer of its centre's diopter ([`Slabs::shares`]), or with the linear split
//! to the two around it, the nearer taking the share `t`. Within a 16 x 16 tile the Gaussians are
//! sorted by depth and each pixel blends them front to back, `T *= 1 - alpha_k`, stopping at `T < 1e-4`,
//! twice at once: (1) the centre view, whose contribution `T alpha_k c_k` goes to the Gaussian's layer
//! (shared `t : 1 - t` when split), giving each layer its visible share `g`; (2) each layer on its own
//! (a split Gaussian puts `t a` into the nearer layer and `(a - t a) / (1 - t a)` into the farther,
//! which composite to `a`), for what nearer layers hide. A layer's alpha is `g / P`, `P` the light the
//! nearer layers pass, so the composite of the layers is the unsliced render exactly; where nothing of a
//! layer is visible it keeps its own blend (hidden content for the pupil views).

use indicatif::ProgressBar;
use rayon::prelude::*;

use super::camera::{Camera, normalise, sub};
use super::ply::Splats;
use super::raster::{LayerPlanes, NEAR_M};
use super::slab::Slabs;
use crate::io::image::srgb_to_linear;

/// Tile edge, pixels.
pub const TILE: usize = 16;
/// The low-pass added to the projected covariance's diagonal, px^2.
pub const LOW_PASS: f64 = 0.3;
/// Mahalanobis cut radius squared (3 sigma).
pub const CUT_R2: f32 = 9.0;

/// The degree-0 SH constant, 1 / (2 sqrt(pi)).
pub const SH_C0: f32 = 0.282_094_8;
const C1: f32 = 0.488_602_52;
const C2: [f32; 5] = [1.092_548_4, -1.092_548_4, 0.315_391_57, -1.092_548_4, 0.546_274_2];
const C3: [f32; 7] = [-0.590_043_6, 2.890_611_4, -0.457_045_8, 0.373_176_33, -0.457_045_8, 1.445_305_7, -0.590_043_6];

/// Evaluates real spherical harmonics (3DGS's basis and sign convention) up to `degree` for unit
/// direction `d` and coefficients `sh` (coefficient-major RGB).
pub fn sh_colour(sh: &[[f32; 3]], degree: usize, d: [f32; 3]) -> [f32; 3] {
    let [x, y, z] = d;
    let mut basis = [0.0f32; 16];
    basis[0] = SH_C0;
    if degree >= 1 {
        basis[1] = -C1 * y;
        basis[2] = C1 * z;
        basis[3] = -C1 * x;
    }
    if degree >= 2 {
        let (xx, yy, zz, xy, yz, xz) = (x * x, y * y, z * z, x * y, y * z, x * z);
        basis[4] = C2[0] * xy;
        basis[5] = C2[1] * yz;
        basis[6] = C2[2] * (2.0 * zz - xx - yy);
        basis[7] = C2[3] * xz;
        basis[8] = C2[4] * (xx - yy);
        if degree >= 3 {
            basis[9] = C3[0] * y * (3.0 * xx - yy);
            basis[10] = C3[1] * xy * z;
            basis[11] = C3[2] * y * (4.0 * zz - xx - yy);
            basis[12] = C3[3] * z * (2.0 * zz - 3.0 * xx - 3.0 * yy);
            basis[13] = C3[4] * x * (4.0 * zz - xx - yy);
            basis[14] = C3[5] * z * (xx - yy);
            basis[15] = C3[6] * x * (xx - 3.0 * yy);
        }
    }
    let mut c = [0.5f32; 3];
    for (b, coef) in basis.iter().zip(sh) {
        for ch in 0..3 {
            c[ch] += b * coef[ch];
        }
    }
    c.map(|v| v.max(0.0))
}

/// A Gaussian projected for the camera (tangent-plane units: multiply by `F_i`).
#[derive(Clone, Copy, Debug)]
struct Projected {
    /// Centre in tangent-plane coordinates.
    t: [f64; 2],
    /// `J' Sigma_c J'^T` for `F = 1` (xx, xy, yy).
    cov: [f64; 3],
    depth: f32,
    colour: [f32; 3],
}

/// The projected 2-D covariance (xx, xy, yy) in px^2 of a Gaussian on a layer of focal length `f`
/// (including the low-pass), and its centre in pixels: exposed for tests.
pub fn project_one(s: &Splats, i: usize, camera: &Camera, layer: usize) -> Option<([f64; 2], [f64; 3])> {
    let p = project(s, i, camera)?;
    let f = camera.focal_px[layer];
    Some((
        [camera.cx + f * p.t[0], camera.cy + f * p.t[1]],
        [f * f * p.cov[0] + LOW_PASS, f * f * p.cov[1], f * f * p.cov[2] + LOW_PASS],
    ))
}

fn project(s: &Splats, i: usize, camera: &Camera) -> Option<Projected> {
    let m = s.position[i].map(f64::from);
    let c = camera.pose.to_camera(m);
    let z = -c[2];
    if z < NEAR_M {
        return None;
    }
    let [w, x, y, zq] = s.rotation[i].map(f64::from);
    let r = [
        [1.0 - 2.0 * (y * y + zq * zq), 2.0 * (x * y - w * zq), 2.0 * (x * zq + w * y)],
        [2.0 * (x * y + w * zq), 1.0 - 2.0 * (x * x + zq * zq), 2.0 * (y * zq - w * x)],
        [2.0 * (x * zq - w * y), 2.0 * (y * zq + w * x), 1.0 - 2.0 * (x * x + y * y)],
    ];
    let sc = s.scale[i].map(f64::from);
    // M = W R S: Sigma_c = M M^T.
    let wr = &camera.pose.rot;
    let mut mm = [[0.0f64; 3]; 3];
    for a in 0..3 {
        for b in 0..3 {
            mm[a][b] = (0..3).map(|k| wr[a][k] * r[k][b]).sum::<f64>() * sc[b];
        }
    }
    // J for F = 1.
    let j = [[1.0 / z, 0.0, c[0] / (z * z)], [0.0, -1.0 / z, -c[1] / (z * z)]];
    // T = J M (2 x 3); Sigma' = T T^T.
    let mut t = [[0.0f64; 3]; 2];
    for a in 0..2 {
        for b in 0..3 {
            t[a][b] = (0..3).map(|k| j[a][k] * mm[k][b]).sum();
        }
    }
    let dotr = |a: &[f64; 3], b: &[f64; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    let cov = [dotr(&t[0], &t[0]), dotr(&t[0], &t[1]), dotr(&t[1], &t[1])];
    let dir = normalise(sub(m, camera.pose.eye))?;
    let k = s.coefficients();
    let sh = sh_colour(&s.sh[i * k..(i + 1) * k], s.degree, dir.map(|v| v as f32));
    let colour = sh.map(|v| srgb_to_linear(v.min(1.0)));
    if !cov.iter().all(|v| v.is_finite()) {
        return None;
    }
    Some(Projected { t: [c[0] / z, -c[1] / z], cov, depth: z as f32, colour })
}

/// One projected Gaussian with its layer shares, ready to blend.
#[derive(Clone, Copy, Debug)]
struct Entry {
    mean: [f32; 2],
    /// Inverse covariance (a, b, c): `r^2 = a dx^2 + 2 b dx dy + c dy^2`.
    conic: [f32; 3],
    /// Half extent of the 3-sigma box, px.
    extent: [f32; 2],
    opacity: f32,
    colour: [f32; 3],
    depth: f32,
    /// The nearer (or only) layer and the farther layer of a linear split.
    layers: [u16; 2],
    /// The nearer layer's share `t` (1 when the Gaussian is in one layer).
    split: f32,
}

fn entries(s: &Splats, camera: &Camera, slabs: &Slabs) -> Vec<Entry> {
    // Thin-lens layers differ in focal length: a Gaussian is projected with its nearer layer's.
    (0..s.len())
        .into_par_iter()
        .filter_map(|i| {
            let p = project(s, i, camera)?;
            let (shares, n) = slabs.shares(1.0 / p.depth as f64);
            let (layers, split) = if n == 1 {
                ([shares[0].layer as u16; 2], 1.0)
            } else {
                ([shares[0].layer as u16, shares[1].layer as u16], shares[0].weight)
            };
            let f = camera.focal_px[shares[0].layer];
            let (a, b, c) = (f * f * p.cov[0] + LOW_PASS, f * f * p.cov[1], f * f * p.cov[2] + LOW_PASS);
            let det = a * c - b * b;
            if det.is_nan() || det <= 0.0 || s.opacity[i] < 1.0 / 255.0 {
                return None;
            }
            let r = (CUT_R2 as f64).sqrt();
            Some(Entry {
                mean: [(camera.cx + f * p.t[0]) as f32, (camera.cy + f * p.t[1]) as f32],
                conic: [(c / det) as f32, (-b / det) as f32, (a / det) as f32],
                extent: [(r * a.sqrt()) as f32, (r * c.sqrt()) as f32],
                opacity: s.opacity[i],
                colour: p.colour,
                depth: p.depth,
                layers,
                split,
            })
        })
        .collect()
}

/// Renders Gaussians through `camera` into one [`LayerPlanes`] per slab. `progress` advances per tile row.
pub fn render_splats(s: &Splats, camera: &Camera, slabs: &Slabs, progress: &ProgressBar) -> Vec<LayerPlanes> {
    assert_eq!(camera.focal_px.len(), slabs.len(), "camera and slab table must have the same layers");
    let (w, h, n) = (camera.width, camera.height, slabs.len());
    let items = entries(s, camera, slabs);
    let tiles_x = w.div_ceil(TILE);
    let tiles_y = h.div_ceil(TILE);
    // Bin: (tile, entry) pairs, counting sort by tile.
    let rect = |e: &Entry| -> Option<[usize; 4]> {
        let (x0, x1) = (e.mean[0] - e.extent[0], e.mean[0] + e.extent[0]);
        let (y0, y1) = (e.mean[1] - e.extent[1], e.mean[1] + e.extent[1]);
        if !(x1 >= 0.0 && y1 >= 0.0 && x0 < w as f32 && y0 < h as f32) {
            return None;
        }
        let tx = |x: f32| ((x.max(0.0) as usize) / TILE).min(tiles_x - 1);
        let ty = |y: f32| ((y.max(0.0) as usize) / TILE).min(tiles_y - 1);
        Some([tx(x0), tx(x1), ty(y0), ty(y1)])
    };
    let rects: Vec<Option<[usize; 4]>> = items.par_iter().map(rect).collect();
    let (start, mut list) = super::raster::bin_by_tile(&rects, tiles_x, tiles_y);
    // Sort each tile's entries front to back by depth.
    {
        let mut rest: &mut [u32] = &mut list;
        let mut chunks = Vec::with_capacity(tiles_x * tiles_y);
        for k in 0..tiles_x * tiles_y {
            let (a, b) = rest.split_at_mut(start[k + 1] - start[k]);
            chunks.push(a);
            rest = b;
        }
        chunks.into_par_iter().for_each(|c| c.sort_unstable_by_key(|&i| items[i as usize].depth.to_bits()));
    }
    let mut layers: Vec<LayerPlanes> = (0..n).map(|_| LayerPlanes::transparent(w * h)).collect();
    let per_band = LayerPlanes::split_bands(&mut layers, TILE * w, tiles_y);
    progress.set_length(tiles_y as u64);
    per_band.into_par_iter().enumerate().for_each(|(ty, mut out)| {
        let mut acc = Accumulators::new(n);
        for tx in 0..tiles_x {
            let k = ty * tiles_x + tx;
            blend_tile(&items, &list[start[k]..start[k + 1]], &mut acc, &mut out, tx * TILE, ty * TILE, w, h);
        }
        progress.inc(1);
    });
    layers
}

const PX: usize = TILE * TILE;

/// Per-tile, per-layer accumulators: the visible (centre-view) share `g` and colour of each layer, and
/// each layer blended on its own (transmittance and colour) for what the nearer layers hide.
struct Accumulators {
    vis: Vec<[f32; 4]>,
    own: Vec<[f32; 4]>,
    touched: Vec<bool>,
}

impl Accumulators {
    fn new(n: usize) -> Self {
        Accumulators { vis: vec![[0.0; 4]; n * PX], own: vec![[1.0, 0.0, 0.0, 0.0]; n * PX], touched: vec![false; n] }
    }
}

#[allow(clippy::too_many_arguments)]
fn blend_tile(
    items: &[Entry],
    list: &[u32],
    acc: &mut Accumulators,
    out: &mut [[&mut [f32]; 4]],
    ox: usize,
    oy: usize,
    w: usize,
    h: usize,
) {
    if list.is_empty() {
        return;
    }
    let (tw, th) = (TILE.min(w - ox), TILE.min(h - oy));
    let mut trans = [1.0f32; PX];
    for &idx in list {
        let e = &items[idx as usize];
        let x0 = ((e.mean[0] - e.extent[0]).floor() as i64 - ox as i64).clamp(0, tw as i64) as usize;
        let x1 = ((e.mean[0] + e.extent[0]).ceil() as i64 - ox as i64 + 1).clamp(0, tw as i64) as usize;
        let y0 = ((e.mean[1] - e.extent[1]).floor() as i64 - oy as i64).clamp(0, th as i64) as usize;
        let y1 = ((e.mean[1] + e.extent[1]).ceil() as i64 - oy as i64 + 1).clamp(0, th as i64) as usize;
        let split = e.layers[0] != e.layers[1];
        for l in e.layers {
            acc.touched[l as usize] = true;
        }
        let (l0, l1) = (e.layers[0] as usize * PX, e.layers[1] as usize * PX);
        for py in y0..y1 {
            let dy = (oy + py) as f32 + 0.5 - e.mean[1];
            for px in x0..x1 {
                let i = py * TILE + px;
                let dx = (ox + px) as f32 + 0.5 - e.mean[0];
                let r2 = e.conic[0] * dx * dx + 2.0 * e.conic[1] * dx * dy + e.conic[2] * dy * dy;
                if r2 > CUT_R2 {
                    continue;
                }
                let a = (e.opacity * (-0.5 * r2).exp()).min(0.99);
                if a < 1.0 / 255.0 {
                    continue;
                }
                // The centre view: front to back over all layers, each contribution shared t : 1 - t.
                let t = trans[i];
                if t >= 1e-4 {
                    let wv = t * a;
                    let parts = if split { [(l0, e.split), (l1, 1.0 - e.split)] } else { [(l0, 1.0), (l1, 0.0)] };
                    for (l, share) in parts {
                        let v = &mut acc.vis[l + i];
                        v[0] += share * wv;
                        for c in 0..3 {
                            v[c + 1] += share * wv * e.colour[c];
                        }
                    }
                    trans[i] = t * (1.0 - a);
                }
                // Each layer on its own: t a into the nearer layer, (a - t a) / (1 - t a) into the farther.
                let own = if split {
                    let near = a * e.split;
                    [(l0, near), (l1, (a - near) / (1.0 - near))]
                } else {
                    [(l0, a), (l1, 0.0)]
                };
                for (l, al) in own {
                    let o = &mut acc.own[l + i];
                    if al <= 0.0 || o[0] < 1e-4 {
                        continue;
                    }
                    for c in 0..3 {
                        o[c + 1] += o[0] * al * e.colour[c];
                    }
                    o[0] *= 1.0 - al;
                }
            }
        }
    }
    resolve(acc, out, ox, tw, th, w);
}

/// Per pixel, nearest layer first: alpha `g / P` where `P = 1 - sum of the nearer layers' g` is the
/// light the nearer layers let through, so the composite equals the unsliced render; where the nearer
/// layers hide the pixel (`P < 1e-4`, or nothing of the layer is visible), the layer's own blend.
fn resolve(acc: &mut Accumulators, out: &mut [[&mut [f32]; 4]], ox: usize, tw: usize, th: usize, w: usize) {
    let n = acc.touched.len();
    for py in 0..th {
        for px in 0..tw {
            let i = py * TILE + px;
            let mut p = 1.0f32;
            for l in (0..n).rev() {
                if !acc.touched[l] {
                    continue;
                }
                let v = acc.vis[l * PX + i];
                let o = acc.own[l * PX + i];
                let own_alpha = 1.0 - o[0];
                if v[0] <= 0.0 && own_alpha <= 0.0 {
                    continue;
                }
                let (alpha, colour) = if p >= 1e-4 && v[0] > 0.0 {
                    ((v[0] / p).min(1.0), [v[1] / v[0], v[2] / v[0], v[3] / v[0]])
                } else if own_alpha > 0.0 {
                    (own_alpha, [o[1] / own_alpha, o[2] / own_alpha, o[3] / own_alpha])
                } else {
                    continue;
                };
                p = (p - v[0]).max(0.0);
                let q = py * w + ox + px;
                let layer = &mut out[l];
                layer[0][q] = alpha;
                for c in 0..3 {
                    layer[c + 1][q] = colour[c].clamp(0.0, 1.0);
                }
            }
        }
    }
    for l in 0..n {
        if acc.touched[l] {
            acc.vis[l * PX..(l + 1) * PX].fill([0.0; 4]);
            acc.own[l * PX..(l + 1) * PX].fill([1.0, 0.0, 0.0, 0.0]);
            acc.touched[l] = false;
        }
    }
}
