//! Painting on MPI layers: antialiased shapes (signed distance -> fractional coverage), textures,
//! and straight-alpha "over" compositing inside one layer.
//!
//! Coverage of a pixel by a shape is `clamp(0.5 - d, 0, 1)` with `d` the signed distance (pixels) from
//! the pixel centre to the shape's edge (negative inside): a one-pixel linear ramp across every edge,
//! which is what gives the layers fractional alpha at edges.

use crate::grid::Grid;
use crate::mpi::MpiLayer;

/// A point or vector in pixel coordinates (x right, y down; pixel (i, j) has its centre at (i+0.5, j+0.5)).
pub type P = [f64; 2];

/// A shape described by its signed distance, pixels (negative inside).
#[derive(Clone, Debug, PartialEq)]
pub enum Shape {
    /// Disc: centre, radius.
    Disc(P, f64),
    /// Axis-aligned rectangle: min corner, max corner.
    Rect(P, P),
    /// Rectangle with rounded corners: min corner, max corner, corner radius.
    RoundRect(P, P, f64),
    /// Convex polygon, vertices in either winding.
    Polygon(Vec<P>),
}

impl Shape {
    /// Signed distance from `p` to the edge (an under-estimate outside convex polygons' corners).
    pub fn distance(&self, p: P) -> f64 {
        match self {
            Shape::Disc(c, r) => (p[0] - c[0]).hypot(p[1] - c[1]) - r,
            Shape::Rect(a, b) => Shape::RoundRect(*a, *b, 0.0).distance(p),
            Shape::RoundRect(a, b, r) => {
                let c = [(a[0] + b[0]) / 2.0, (a[1] + b[1]) / 2.0];
                let r = r.min((b[0] - a[0]).abs() / 2.0).min((b[1] - a[1]).abs() / 2.0).max(0.0);
                let q = [
                    (p[0] - c[0]).abs() - (b[0] - a[0]).abs() / 2.0 + r,
                    (p[1] - c[1]).abs() - (b[1] - a[1]).abs() / 2.0 + r,
                ];
                q[0].max(0.0).hypot(q[1].max(0.0)) + q[0].max(q[1]).min(0.0) - r
            }
            Shape::Polygon(v) => {
                let n = v.len();
                if n < 3 {
                    return f64::INFINITY;
                }
                // Winding sign from the signed area, so both orders work.
                let area: f64 = (0..n).map(|i| v[i][0] * v[(i + 1) % n][1] - v[(i + 1) % n][0] * v[i][1]).sum();
                let s = if area >= 0.0 { 1.0 } else { -1.0 };
                let mut d = f64::NEG_INFINITY;
                for i in 0..n {
                    let (a, b) = (v[i], v[(i + 1) % n]);
                    let (ex, ey) = (b[0] - a[0], b[1] - a[1]);
                    let len = ex.hypot(ey);
                    if len > 0.0 {
                        // Outward normal for positive (y-down clockwise on screen) area.
                        d = d.max(s * (ex * (p[1] - a[1]) - ey * (p[0] - a[0])) / -len);
                    }
                }
                d
            }
        }
    }

    /// `[x0, y0, x1, y1]` containing every pixel the shape touches.
    pub fn bounds(&self) -> [f64; 4] {
        let (lo, hi) = match self {
            Shape::Disc(c, r) => ([c[0] - r, c[1] - r], [c[0] + r, c[1] + r]),
            Shape::Rect(a, b) | Shape::RoundRect(a, b, _) => {
                ([a[0].min(b[0]), a[1].min(b[1])], [a[0].max(b[0]), a[1].max(b[1])])
            }
            Shape::Polygon(v) => v.iter().fold(([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]), |(lo, hi), p| {
                ([lo[0].min(p[0]), lo[1].min(p[1])], [hi[0].max(p[0]), hi[1].max(p[1])])
            }),
        };
        [lo[0] - 1.0, lo[1] - 1.0, hi[0] + 1.0, hi[1] + 1.0]
    }

    /// Antialiased coverage of the pixel centred at `p`, in [0, 1].
    pub fn coverage(&self, p: P) -> f32 {
        let c = 0.5 - self.distance(p);
        if c.is_nan() { 0.0 } else { c.clamp(0.0, 1.0) as f32 }
    }
}

/// A linear-intensity colour.
pub type Rgb = [f32; 3];

/// Layer contents being painted: straight colour and alpha.
#[derive(Clone, Debug)]
pub struct Canvas {
    width: usize,
    height: usize,
    colour: [Vec<f32>; 3],
    alpha: Vec<f32>,
}

impl Canvas {
    /// A transparent canvas.
    pub fn new(width: usize, height: usize) -> Self {
        let z = vec![0.0f32; width * height];
        Canvas { width, height, colour: [z.clone(), z.clone(), z.clone()], alpha: z }
    }

    /// Paints `coverage(p)` of `colour(p)` over the canvas (straight-alpha "over").
    pub fn paint(&mut self, coverage: impl Fn(P) -> f32, colour: impl Fn(P) -> Rgb) {
        self.paint_in([0.0, 0.0, f64::INFINITY, f64::INFINITY], coverage, colour);
    }

    /// [`Canvas::paint`] restricted to the pixels whose centres lie in `[x0, y0, x1, y1]`.
    pub fn paint_in(&mut self, bounds: [f64; 4], coverage: impl Fn(P) -> f32, colour: impl Fn(P) -> Rgb) {
        let span = |lo: f64, hi: f64, n: usize| {
            let a = if lo.is_nan() { 0.0 } else { lo.floor().clamp(0.0, n as f64) } as usize;
            let b = if hi.is_nan() { 0.0 } else { hi.ceil().clamp(0.0, n as f64) } as usize;
            a..b.max(a)
        };
        for y in span(bounds[1], bounds[3], self.height) {
            for x in span(bounds[0], bounds[2], self.width) {
                let p = [x as f64 + 0.5, y as f64 + 0.5];
                let a = coverage(p).clamp(0.0, 1.0);
                if a <= 0.0 {
                    continue;
                }
                let i = y * self.width + x;
                let c = colour(p);
                let below = self.alpha[i] * (1.0 - a);
                let out = a + below;
                for (plane, ck) in self.colour.iter_mut().zip(c) {
                    plane[i] = ((ck.clamp(0.0, 1.0) * a + plane[i] * below) / out).clamp(0.0, 1.0);
                }
                self.alpha[i] = out.clamp(0.0, 1.0);
            }
        }
    }

    /// Paints a shape with a colour function.
    pub fn shape(&mut self, shape: &Shape, colour: impl Fn(P) -> Rgb) {
        self.paint_in(shape.bounds(), |p| shape.coverage(p), colour);
    }

    /// The layer.
    pub fn into_layer(self) -> MpiLayer {
        let (w, h) = (self.width, self.height);
        let grid = |v: Vec<f32>| Grid::from_vec(w, h, v).unwrap_or_else(|_| Grid::new(w, h, 0.0));
        let [r, g, b] = self.colour;
        MpiLayer { colour: [grid(r), grid(g), grid(b)], alpha: grid(self.alpha) }
    }
}

/// Textures: functions of position returning a factor in [0, 1] that modulates a colour.
pub mod texture {
    use super::P;

    /// Stripes of `period` pixels across direction `angle` (radians), soft-edged (raised cosine).
    pub fn stripes(p: P, period: f64, angle: f64, phase: f64) -> f32 {
        let t = p[0] * angle.cos() + p[1] * angle.sin();
        (0.5 + 0.5 * (std::f64::consts::TAU * t / period.max(1.0) + phase).cos()) as f32
    }

    /// A checkerboard of `cell`-pixel squares, 1 and `low`.
    pub fn checker(p: P, cell: f64, low: f32) -> f32 {
        let c = cell.max(1.0);
        if ((p[0] / c).floor() + (p[1] / c).floor()).rem_euclid(2.0) < 1.0 { 1.0 } else { low }
    }

    /// Smooth value noise in [0, 1] with features of `scale` pixels, from `seed`.
    pub fn noise(p: P, scale: f64, seed: u64) -> f32 {
        let (x, y) = (p[0] / scale.max(1.0), p[1] / scale.max(1.0));
        let (x0, y0) = (x.floor(), y.floor());
        let (fx, fy) = (x - x0, y - y0);
        let s = |t: f64| t * t * (3.0 - 2.0 * t);
        let h = |i: f64, j: f64| lattice(i as i64, j as i64, seed);
        let (sx, sy) = (s(fx), s(fy));
        let top = h(x0, y0) * (1.0 - sx) + h(x0 + 1.0, y0) * sx;
        let bottom = h(x0, y0 + 1.0) * (1.0 - sx) + h(x0 + 1.0, y0 + 1.0) * sx;
        (top * (1.0 - sy) + bottom * sy) as f32
    }

    /// A hash of a lattice point to [0, 1).
    fn lattice(i: i64, j: i64, seed: u64) -> f64 {
        let mut z =
            seed ^ (i as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ (j as u64).wrapping_mul(0xC2B2_AE3D_27D4_EB4F);
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// Multiplies a colour by a texture factor mixed as `lo + (1 - lo) * t`.
pub fn shade(c: Rgb, t: f32, lo: f32) -> Rgb {
    let f = lo + (1.0 - lo) * t;
    [c[0] * f, c[1] * f, c[2] * f]
}

/// A saturated colour of hue `h` in turns ([0, 1)), linear intensity (HSV with S = V = 1, then squared
/// to keep hues distinct after the sRGB curve).
pub fn hue(h: f64) -> Rgb {
    let h6 = h.rem_euclid(1.0) * 6.0;
    let x = 1.0 - ((h6 % 2.0) - 1.0).abs();
    let (r, g, b) = match h6 as u32 {
        0 => (1.0, x, 0.0),
        1 => (x, 1.0, 0.0),
        2 => (0.0, 1.0, x),
        3 => (0.0, x, 1.0),
        4 => (x, 0.0, 1.0),
        _ => (1.0, 0.0, x),
    };
    [(r * r) as f32, (g * g) as f32, (b * b) as f32]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn coverage_ramps_across_edges() {
        let d = Shape::Disc([10.0, 10.0], 4.0);
        assert_eq!(d.coverage([10.0, 10.0]), 1.0);
        assert_eq!(d.coverage([14.0, 10.0]), 0.5);
        assert_eq!(d.coverage([20.0, 10.0]), 0.0);
        let r = Shape::Rect([2.0, 2.0], [6.0, 4.0]);
        assert_eq!((r.coverage([4.0, 3.0]), r.coverage([6.25, 3.0])), (1.0, 0.25));
        for v in [vec![[0.0, 0.0], [8.0, 0.0], [0.0, 8.0]], vec![[0.0, 0.0], [0.0, 8.0], [8.0, 0.0]]] {
            let t = Shape::Polygon(v);
            assert_eq!(t.coverage([2.0, 2.0]), 1.0);
            assert_eq!(t.coverage([2.0, -0.25]), 0.25);
            assert_eq!(t.coverage([7.0, 7.0]), 0.0);
        }
        assert_eq!(Shape::Polygon(vec![[0.0, 0.0]]).coverage([0.0, 0.0]), 0.0);
        let rr = Shape::RoundRect([0.0, 0.0], [10.0, 10.0], 3.0);
        assert_eq!(rr.coverage([5.0, 5.0]), 1.0);
        assert!(rr.coverage([0.3, 0.3]) < 0.1);
    }

    #[test]
    fn over_compositing_keeps_straight_alpha() {
        let mut c = Canvas::new(1, 1);
        c.paint(|_| 0.5, |_| [1.0, 0.0, 0.0]);
        c.paint(|_| 0.5, |_| [0.0, 0.0, 1.0]);
        let l = c.into_layer();
        assert_eq!(l.alpha[(0, 0)], 0.75);
        // Straight colour: (0.5 * blue + 0.25 * red) / 0.75.
        assert!((l.colour[0][(0, 0)] - 1.0 / 3.0).abs() < 1e-6);
        assert!((l.colour[2][(0, 0)] - 2.0 / 3.0).abs() < 1e-6);
    }

    #[test]
    fn textures_stay_in_unit_range() {
        for i in 0..500 {
            let p = [i as f64 * 0.37 - 20.0, i as f64 * 1.3];
            for t in [texture::stripes(p, 5.0, 0.3, 1.0), texture::checker(p, 4.0, 0.2), texture::noise(p, 7.0, 3)] {
                assert!((0.0..=1.0).contains(&t), "{t}");
            }
        }
        let h: Vec<Rgb> = (0..9).map(|i| hue(i as f64 / 9.0)).collect();
        for i in 0..9 {
            for j in 0..i {
                assert_ne!(h[i], h[j]);
            }
        }
    }
}
