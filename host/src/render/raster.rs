//! The CPU triangle rasteriser: slab by slab, tile by tile, 16 samples per pixel, threaded over tile
//! rows with rayon.
//!
//! Each triangle is clipped against a near plane ([`NEAR_M`] in front of the eye), projected, and
//! binned to the 32 x 32 pixel tiles its bounding box touches. A tile then walks the layers from the
//! nearest to the farthest. For layer `i` it z-buffers (on the diopter, which is affine in screen space)
//! the parts of its triangles whose diopter lies in the layer's support ([`Slabs::support`]: the clip
//! to the slab is exact, per sample), on a 4 x 4 grid of samples per pixel, shading once per pixel and
//! triangle (texture coordinates perspective-correct: `uv D` and `D` are interpolated linearly in
//! screen space). So a surface hidden behind nearer slabs is still drawn in its own layer.
//!
//! **Alpha.** With `w_s` the sample's weight in the layer (0 where the layer has nothing, the slab
//! weight where it has a surface) and `T_s` the sample's transmittance through the nearer layers
//! (`prod (1 - w_s)` over them), the pixel's alpha is `a = mean(w_s T_s) / mean(T_s)`, and its colour
//! the `w_s T_s`-weighted mean. Then the front-to-back composite of the layers equals, pixel by pixel,
//! the 16-sample z-buffer render of the whole scene, also at the anti-aliased edges where a surface
//! crosses a slab boundary (plain coverage alphas would composite two half-covered pixels of one
//! surface to 3/4 of its colour: a dark line at every slab boundary). Where a pixel is fully hidden by
//! nearer layers (`mean(T_s) < 1e-4`) the alpha is the plain coverage `mean(w_s)`: hidden content keeps
//! its true coverage, which is what the pupil views need. With nothing in front, both are the coverage.

use indicatif::ProgressBar;
use rayon::prelude::*;

use super::camera::{Camera, Vec3, cross, dot, sub};
use super::mesh::{Material, TriMesh};
use super::slab::{SlabMode, Slabs};

/// Tile edge, pixels.
pub const TILE: usize = 32;
/// Samples per pixel edge (4 x 4 = 16 per pixel).
const SS: usize = 4;
const SPP: usize = SS * SS;
/// The near clipping plane, metres in front of the eye (1000 D: far beyond any layer).
pub const NEAR_M: f64 = 1e-3;
/// Mean transmittance below which a pixel counts as hidden by the layers in front.
const HIDDEN: f32 = 1e-4;

/// One rendered layer: alpha coverage and straight linear colour, row-major at the camera's size.
#[derive(Clone, Debug, PartialEq)]
pub struct LayerPlanes {
    /// Coverage in [0, 1].
    pub alpha: Vec<f32>,
    /// Straight linear red, green, blue in [0, 1].
    pub colour: [Vec<f32>; 3],
}

impl LayerPlanes {
    /// A transparent layer of `len` pixels.
    pub fn transparent(len: usize) -> Self {
        LayerPlanes { alpha: vec![0.0; len], colour: [vec![0.0; len], vec![0.0; len], vec![0.0; len]] }
    }

    /// Splits every layer into `bands` horizontal bands of `band_len` pixels, grouped by band: band `k`
    /// gets `[alpha, r, g, b]` of each layer in order, so that the bands can be filled in parallel.
    pub fn split_bands(layers: &mut [LayerPlanes], band_len: usize, bands: usize) -> Vec<Vec<[&mut [f32]; 4]>> {
        let mut per_band: Vec<Vec<[&mut [f32]; 4]>> = (0..bands).map(|_| Vec::with_capacity(layers.len())).collect();
        for layer in layers.iter_mut() {
            let [r, g, b] = &mut layer.colour;
            let chunks = layer
                .alpha
                .chunks_mut(band_len)
                .zip(r.chunks_mut(band_len))
                .zip(g.chunks_mut(band_len))
                .zip(b.chunks_mut(band_len));
            for (slot, (((a, r), g), b)) in per_band.iter_mut().zip(chunks) {
                slot.push([a, r, g, b]);
            }
        }
        per_band
    }
}

/// A projected triangle: tangent-plane coordinates (`x / z_eye`, `-y / z_eye`), diopters, `uv * D`.
#[derive(Clone, Copy, Debug)]
struct Tri {
    t: [[f32; 2]; 3],
    d: [f32; 3],
    uvd: [[f32; 2]; 3],
    dlo: f32,
    dhi: f32,
    material: u32,
}

/// A clipped vertex: camera position and texture coordinates.
#[derive(Clone, Copy)]
struct CVert {
    p: Vec3,
    uv: [f32; 2],
}

fn lerp_vert(a: CVert, b: CVert, s: f64) -> CVert {
    let p = [a.p[0] + (b.p[0] - a.p[0]) * s, a.p[1] + (b.p[1] - a.p[1]) * s, a.p[2] + (b.p[2] - a.p[2]) * s];
    let sf = s as f32;
    CVert { p, uv: [a.uv[0] + (b.uv[0] - a.uv[0]) * sf, a.uv[1] + (b.uv[1] - a.uv[1]) * sf] }
}

/// Clips a camera-space triangle to `depth >= NEAR_M` and projects it: up to two triangles.
fn clip_project(v: [CVert; 3], material: u32) -> [Option<Tri>; 2] {
    let depth = |c: &CVert| -c.p[2];
    let mut poly: [Option<CVert>; 4] = [None; 4];
    let mut n = 0;
    for i in 0..3 {
        let (a, b) = (v[i], v[(i + 1) % 3]);
        let (da, db) = (depth(&a) - NEAR_M, depth(&b) - NEAR_M);
        if da >= 0.0 {
            poly[n] = Some(a);
            n += 1;
        }
        if (da >= 0.0) != (db >= 0.0) {
            poly[n] = Some(lerp_vert(a, b, da / (da - db)));
            n += 1;
        }
    }
    let project = |c: CVert| {
        let z = -c.p[2];
        let d = 1.0 / z;
        (
            [(c.p[0] / z) as f32, (-c.p[1] / z) as f32],
            d as f32,
            [(c.uv[0] as f64 * d) as f32, (c.uv[1] as f64 * d) as f32],
        )
    };
    let mut out = [None, None];
    if n < 3 {
        return out;
    }
    let mut verts = [([0.0f32; 2], 0.0f32, [0.0f32; 2]); 4];
    for (v, c) in verts.iter_mut().zip(poly[..n].iter().flatten()) {
        *v = project(*c);
    }
    for (k, slot) in out.iter_mut().enumerate().take(n - 2) {
        let idx = [0, k + 1, k + 2];
        let tri = Tri {
            t: idx.map(|i| verts[i].0),
            d: idx.map(|i| verts[i].1),
            uvd: idx.map(|i| verts[i].2),
            dlo: idx.iter().map(|&i| verts[i].1).fold(f32::INFINITY, f32::min),
            dhi: idx.iter().map(|&i| verts[i].1).fold(f32::NEG_INFINITY, f32::max),
            material,
        };
        if tri.t.iter().flatten().chain(&tri.d).all(|v| v.is_finite()) {
            *slot = Some(tri);
        }
    }
    out
}

/// Camera-space culling, clipping and projection of every triangle (threaded).
fn prepare(mesh: &TriMesh, camera: &Camera) -> Vec<Tri> {
    let cam: Vec<Vec3> = mesh.positions.par_iter().map(|&p| camera.pose.to_camera(p)).collect();
    mesh.triangles
        .par_iter()
        .zip(mesh.tri_material.par_iter())
        .flat_map_iter(|(t, &m)| {
            let p = t.map(|i| cam[i as usize]);
            let culled = !mesh.materials[m as usize].double_sided && {
                // Counter-clockwise (front) faces have their normal towards the eye at the origin.
                let n = cross(sub(p[1], p[0]), sub(p[2], p[0]));
                dot(n, p[0]) >= 0.0
            };
            let out = if culled {
                [None, None]
            } else {
                let v = [0, 1, 2].map(|k| CVert { p: p[k], uv: mesh.uvs[t[k] as usize] });
                clip_project(v, m)
            };
            out.into_iter().flatten()
        })
        .collect()
}

/// Triangle indices per tile, in compressed rows: tile `k` holds `items[start[k]..start[k + 1]]`.
struct Bins {
    tiles_x: usize,
    start: Vec<usize>,
    items: Vec<u32>,
}

fn bin(tris: &[Tri], camera: &Camera) -> Bins {
    let tiles_x = camera.width.div_ceil(TILE);
    let tiles_y = camera.height.div_ceil(TILE);
    let (fmin, fmax) = (camera.min_focal(), camera.max_focal());
    let rect = |t: &Tri| -> Option<[usize; 4]> {
        let (mut x0, mut x1, mut y0, mut y1) = (f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY, f64::NEG_INFINITY);
        for v in &t.t {
            for f in [fmin, fmax] {
                let (x, y) = (camera.cx + f * v[0] as f64, camera.cy + f * v[1] as f64);
                x0 = x0.min(x);
                x1 = x1.max(x);
                y0 = y0.min(y);
                y1 = y1.max(y);
            }
        }
        let (w, h) = (camera.width as f64, camera.height as f64);
        if x1 < 0.0 || y1 < 0.0 || x0 >= w || y0 >= h {
            return None;
        }
        let tx = |x: f64| ((x.max(0.0) as usize) / TILE).min(tiles_x - 1);
        let ty = |y: f64| ((y.max(0.0) as usize) / TILE).min(tiles_y - 1);
        Some([tx(x0), tx(x1), ty(y0), ty(y1)])
    };
    let rects: Vec<Option<[usize; 4]>> = tris.par_iter().map(rect).collect();
    let (count, items) = bin_by_tile(&rects, tiles_x, tiles_y);
    Bins { tiles_x, start: count, items }
}

/// Counting sort of items into the tiles their rectangles `[x0, x1, y0, y1]` (inclusive tile indices)
/// cover: `start[k]..start[k + 1]` indexes tile `k`'s items (in item order) in the returned list. Shared
/// by the triangle and the splat rasterisers.
pub(crate) fn bin_by_tile(rects: &[Option<[usize; 4]>], tiles_x: usize, tiles_y: usize) -> (Vec<usize>, Vec<u32>) {
    let mut start = vec![0usize; tiles_x * tiles_y + 1];
    for r in rects.iter().flatten() {
        for ty in r[2]..=r[3] {
            for tx in r[0]..=r[1] {
                start[ty * tiles_x + tx + 1] += 1;
            }
        }
    }
    for k in 1..start.len() {
        start[k] += start[k - 1];
    }
    let mut fill = start.clone();
    let mut items = vec![0u32; start[tiles_x * tiles_y]];
    for (i, r) in rects.iter().enumerate() {
        if let Some(r) = r {
            for ty in r[2]..=r[3] {
                for tx in r[0]..=r[1] {
                    let k = ty * tiles_x + tx;
                    items[fill[k]] = i as u32;
                    fill[k] += 1;
                }
            }
        }
    }
    (start, items)
}

/// Per-tile sample buffers, reused across layers and tiles.
struct TileBuf {
    depth: Vec<f32>,
    wgt: Vec<f32>,
    col: Vec<[f32; 3]>,
    trans: Vec<f32>,
}

impl TileBuf {
    /// Depth -inf and weight 0 everywhere; [`reset`] restores that after each layer, over what it touched.
    fn new() -> Self {
        let n = TILE * TILE * SPP;
        TileBuf { depth: vec![f32::NEG_INFINITY; n], wgt: vec![0.0; n], col: vec![[0.0; 3]; n], trans: vec![0.0; n] }
    }

    fn reset(&mut self, r: &Rect) {
        for py in r.y0..r.y1 {
            let (a, b) = ((py * TILE + r.x0) * SPP, (py * TILE + r.x1) * SPP);
            self.depth[a..b].fill(f32::NEG_INFINITY);
            self.wgt[a..b].fill(0.0);
        }
    }
}

/// A pixel rectangle inside a tile, `[x0, x1) x [y0, y1)`.
#[derive(Clone, Copy, Debug)]
struct Rect {
    x0: usize,
    x1: usize,
    y0: usize,
    y1: usize,
}

impl Rect {
    const EMPTY: Rect = Rect { x0: TILE, x1: 0, y0: TILE, y1: 0 };
    fn is_empty(&self) -> bool {
        self.x0 >= self.x1 || self.y0 >= self.y1
    }
    fn union(&mut self, o: &Rect) {
        if !o.is_empty() {
            self.x0 = self.x0.min(o.x0);
            self.x1 = self.x1.max(o.x1);
            self.y0 = self.y0.min(o.y0);
            self.y1 = self.y1.max(o.y1);
        }
    }
}

/// Sample offsets inside a pixel: the centres of a 4 x 4 grid.
fn sample_offsets() -> [[f32; 2]; SPP] {
    let mut o = [[0.0; 2]; SPP];
    for (s, slot) in o.iter_mut().enumerate() {
        *slot = [((s % SS) as f32 + 0.5) / SS as f32, ((s / SS) as f32 + 0.5) / SS as f32];
    }
    o
}

struct Ctx<'a> {
    tris: &'a [Tri],
    materials: &'a [Material],
    mesh: &'a TriMesh,
    camera: &'a Camera,
    slabs: &'a Slabs,
    offsets: [[f32; 2]; SPP],
}

impl Ctx<'_> {
    fn shade(&self, tri: &Tri, l: [f64; 3]) -> [f32; 3] {
        let m = &self.materials[tri.material as usize];
        let Some(tex) = m.texture else { return m.colour };
        let l = l.map(|v| v.max(0.0));
        let sum = l[0] + l[1] + l[2];
        let l = if sum > 0.0 { l.map(|v| v / sum) } else { [1.0 / 3.0; 3] };
        let d: f64 = (0..3).map(|k| l[k] * tri.d[k] as f64).sum();
        let u: f64 = (0..3).map(|k| l[k] * tri.uvd[k][0] as f64).sum::<f64>() / d;
        let v: f64 = (0..3).map(|k| l[k] * tri.uvd[k][1] as f64).sum::<f64>() / d;
        let t = self.mesh.textures[tex].sample(u as f32, v as f32);
        [m.colour[0] * t[0], m.colour[1] * t[1], m.colour[2] * t[2]]
    }

    #[allow(clippy::too_many_arguments)]
    /// Z-buffers `tri`'s part in layer `layer`'s support into the tile at pixel `(ox, oy)`; returns the
    /// pixels it may have written.
    fn raster(&self, buf: &mut TileBuf, tri: &Tri, layer: usize, ox: usize, oy: usize, tw: usize, th: usize) -> Rect {
        let f = self.camera.focal_px[layer];
        let s: [[f64; 2]; 3] =
            tri.t.map(|t| [self.camera.cx + f * t[0] as f64 - ox as f64, self.camera.cy + f * t[1] as f64 - oy as f64]);
        let area = (s[1][0] - s[0][0]) * (s[2][1] - s[0][1]) - (s[1][1] - s[0][1]) * (s[2][0] - s[0][0]);
        if area.abs() < 1e-12 || !area.is_finite() {
            return Rect::EMPTY;
        }
        // lambda_k(p) = (A_k x + B_k y + C_k), the barycentric weight of vertex k.
        let mut abc = [[0.0f64; 3]; 3];
        for k in 0..3 {
            let (a, b) = (s[(k + 1) % 3], s[(k + 2) % 3]);
            // edge(a, b, p) = (b - a) x (p - a)
            abc[k] =
                [-(b[1] - a[1]) / area, (b[0] - a[0]) / area, ((b[1] - a[1]) * a[0] - (b[0] - a[0]) * a[1]) / area];
        }
        let xmin = s.iter().map(|v| v[0]).fold(f64::INFINITY, f64::min).floor().max(0.0);
        let xmax = s.iter().map(|v| v[0]).fold(f64::NEG_INFINITY, f64::max).ceil().min(tw as f64);
        let ymin = s.iter().map(|v| v[1]).fold(f64::INFINITY, f64::min).floor().max(0.0);
        let ymax = s.iter().map(|v| v[1]).fold(f64::NEG_INFINITY, f64::max).ceil().min(th as f64);
        if xmin >= xmax || ymin >= ymax {
            return Rect::EMPTY;
        }
        let (lo, hi) = self.slabs.support(layer);
        let (lo32, hi32) = (lo as f32, hi as f32);
        let dl = self.camera.diopters[layer] as f32;
        let linear_near = self.slabs.mode() == SlabMode::Linear && layer > 0;
        let dd = tri.d;
        // Diopter coefficients and the per-sample offsets of lambda and D.
        let dabc: [f64; 3] = [0, 1, 2].map(|j| (0..3).map(|k| abc[k][j] * dd[k] as f64).sum());
        let mut off = [[0.0f32; 4]; SPP];
        for (sidx, o) in self.offsets.iter().enumerate() {
            for k in 0..3 {
                off[sidx][k] = (abc[k][0] * o[0] as f64 + abc[k][1] * o[1] as f64) as f32;
            }
            off[sidx][3] = (dabc[0] * o[0] as f64 + dabc[1] * o[1] as f64) as f32;
        }
        let mut touched = Rect::EMPTY;
        for py in ymin as usize..ymax as usize {
            // The pixels of this row where the slab clip can pass: D = A x + B y + C is affine, so
            // {x : some y in [py, py + 1] has lo <= D < hi} is an interval; widen it by a pixel.
            let (b0, b1) = (dabc[1] * py as f64, dabc[1] * (py + 1) as f64);
            let (bmin, bmax) = (b0.min(b1), b0.max(b1));
            let (mut xl, mut xr) = (xmin, xmax);
            let a = dabc[0];
            if a.abs() > 1e-12 {
                // A x + C + bmax >= lo and A x + C + bmin < hi.
                let p = (lo - dabc[2] - bmax) / a;
                let q = (hi - dabc[2] - bmin) / a;
                let (from, to) = if a > 0.0 { (p, q) } else { (q, p) };
                if from.is_finite() || from == f64::INFINITY {
                    xl = xl.max(from.floor() - 1.0);
                }
                if to.is_finite() || to == f64::NEG_INFINITY {
                    xr = xr.min(to.ceil() + 1.0);
                }
            } else if dabc[2] + bmax < lo || dabc[2] + bmin >= hi {
                continue;
            }
            if xl >= xr {
                continue;
            }
            touched.union(&Rect { x0: xl as usize, x1: xr as usize, y0: py, y1: py + 1 });
            for px in xl as usize..xr as usize {
                let (x, y) = (px as f64, py as f64);
                let base: [f32; 4] = [
                    (abc[0][0] * x + abc[0][1] * y + abc[0][2]) as f32,
                    (abc[1][0] * x + abc[1][1] * y + abc[1][2]) as f32,
                    (abc[2][0] * x + abc[2][1] * y + abc[2][2]) as f32,
                    (dabc[0] * x + dabc[1] * y + dabc[2]) as f32,
                ];
                let pix = (py * TILE + px) * SPP;
                let mut colour: Option<[f32; 3]> = None;
                for (sidx, o) in off.iter().enumerate() {
                    let l0 = base[0] + o[0];
                    let l1 = base[1] + o[1];
                    let l2 = base[2] + o[2];
                    if l0 < 0.0 || l1 < 0.0 || l2 < 0.0 {
                        continue;
                    }
                    let d = base[3] + o[3];
                    let i = pix + sidx;
                    if !(lo32..hi32).contains(&d) || d <= buf.depth[i] {
                        continue;
                    }
                    buf.depth[i] = d;
                    buf.wgt[i] = if linear_near && d < dl { (d - lo32) / (dl - lo32) } else { 1.0 };
                    let c = *colour.get_or_insert_with(|| {
                        let (cx, cy) = (x + 0.5, y + 0.5);
                        self.shade(tri, [0, 1, 2].map(|k| abc[k][0] * cx + abc[k][1] * cy + abc[k][2]))
                    });
                    buf.col[i] = c;
                }
            }
        }
        touched
    }
}

/// Renders `mesh` through `camera` into one [`LayerPlanes`] per slab of `slabs` (which must have the
/// camera's layers). `progress` advances once per tile row.
pub fn render_mesh(mesh: &TriMesh, camera: &Camera, slabs: &Slabs, progress: &ProgressBar) -> Vec<LayerPlanes> {
    assert_eq!(camera.focal_px.len(), slabs.len(), "camera and slab table must have the same layers");
    let (w, h, n) = (camera.width, camera.height, slabs.len());
    let tris = prepare(mesh, camera);
    let bins = bin(&tris, camera);
    let ctx = Ctx { tris: &tris, materials: &mesh.materials, mesh, camera, slabs, offsets: sample_offsets() };
    let mut layers: Vec<LayerPlanes> = (0..n).map(|_| LayerPlanes::transparent(w * h)).collect();
    let bands = h.div_ceil(TILE);
    let per_band = LayerPlanes::split_bands(&mut layers, TILE * w, bands);
    progress.set_length(bands as u64);
    per_band.into_par_iter().enumerate().for_each(|(by, mut out)| {
        let mut buf = TileBuf::new();
        for bx in 0..bins.tiles_x {
            render_tile(&ctx, &bins, &mut buf, &mut out, bx, by);
        }
        progress.inc(1);
    });
    layers
}

fn render_tile(ctx: &Ctx, bins: &Bins, buf: &mut TileBuf, out: &mut [[&mut [f32]; 4]], bx: usize, by: usize) {
    let k = by * bins.tiles_x + bx;
    let list = &bins.items[bins.start[k]..bins.start[k + 1]];
    if list.is_empty() {
        return;
    }
    let (w, h) = (ctx.camera.width, ctx.camera.height);
    let (ox, oy) = (bx * TILE, by * TILE);
    let (tw, th) = (TILE.min(w - ox), TILE.min(h - oy));
    buf.trans.fill(1.0);
    for layer in (0..ctx.slabs.len()).rev() {
        let (lo, hi) = ctx.slabs.support(layer);
        let mut dirty = Rect::EMPTY;
        for &ti in list {
            let tri = &ctx.tris[ti as usize];
            if (tri.dhi as f64) < lo || (tri.dlo as f64) >= hi {
                continue;
            }
            dirty.union(&ctx.raster(buf, tri, layer, ox, oy, tw, th));
        }
        if !dirty.is_empty() {
            resolve(buf, &mut out[layer], ox, &dirty, w);
            buf.reset(&dirty);
        }
    }
}

/// Turns the tile's samples of one layer into pixels (see the module's note on alpha) and updates the
/// samples' transmittance.
fn resolve(buf: &mut TileBuf, out: &mut [&mut [f32]; 4], ox: usize, r: &Rect, w: usize) {
    for py in r.y0..r.y1 {
        for px in r.x0..r.x1 {
            let pix = (py * TILE + px) * SPP;
            let (mut f, mut g, mut t) = (0.0f32, 0.0f32, 0.0f32);
            let (mut cv, mut ca) = ([0.0f32; 3], [0.0f32; 3]);
            for i in pix..pix + SPP {
                let (wt, tr) = (buf.wgt[i], buf.trans[i]);
                t += tr;
                if wt > 0.0 {
                    f += wt;
                    g += wt * tr;
                    for c in 0..3 {
                        cv[c] += wt * tr * buf.col[i][c];
                        ca[c] += wt * buf.col[i][c];
                    }
                    buf.trans[i] = tr * (1.0 - wt);
                }
            }
            if f <= 0.0 {
                continue;
            }
            let (alpha, colour) = if t > HIDDEN * SPP as f32 {
                let c = if g > 0.0 { cv.map(|v| v / g) } else { ca.map(|v| v / f) };
                ((g / t).min(1.0), c)
            } else {
                (f / SPP as f32, ca.map(|v| v / f))
            };
            let o = py * w + ox + px;
            out[0][o] = alpha;
            for c in 0..3 {
                out[c + 1][o] = colour[c].clamp(0.0, 1.0);
            }
        }
    }
}
