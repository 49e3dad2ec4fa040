//! Edge gain maps (`rph train --edge-map CxR`): per (layer, frame) a coarse grid of gains, bilinear
//! between its nodes ([`rph_core::lae::gain_node`] places them, as the LAE reader does), multiplying the
//! tile-shared cell: `s(x, y) = g(x, y) s_cell`, `b(x, y) = g(x, y) b_cell`.
//!
//! The cell carries the speckle correction that repeats with the phases' period; the map carries what
//! depends on where a pixel lies in the frame: light spread past the SLM's aperture is lost, so the edge
//! zone comes out darker, smoothly and whatever the scene. The trainer keeps the factors and gives the
//! model their product ([`GainGrid::apply`]); [`GainGrid::backward`] turns the product's gradient into
//! the factors' (chain rule; the map's is the bilinear adjoint).

use rph_core::lae::gain_node;

use super::model::Params;

/// Where each pixel of a `w x h` frame lies between the nodes of a `columns x rows` map.
#[derive(Clone, Debug, PartialEq)]
pub struct GainGrid {
    /// Nodes per plane, (columns, rows).
    nodes: (usize, usize),
    /// Per pixel column (the frame's width of them): the node before it and the weight of the next.
    x: Vec<(usize, f64)>,
    /// Per pixel row: the same.
    y: Vec<(usize, f64)>,
}

fn axis(pixels: usize, nodes: usize) -> Vec<(usize, f64)> {
    (0..pixels)
        .map(|p| {
            let (i, rem, den) = gain_node(p as u32, pixels as u32, nodes as u32);
            (i as usize, rem as f64 / den as f64)
        })
        .collect()
}

impl GainGrid {
    /// The grid of a `w x h` frame with `(columns, rows)` nodes (each at least 2, at most the side).
    pub fn new(w: usize, h: usize, (columns, rows): (u32, u32)) -> GainGrid {
        let (columns, rows) = (columns as usize, rows as usize);
        GainGrid { nodes: (columns, rows), x: axis(w, columns), y: axis(h, rows) }
    }

    /// Nodes per plane.
    pub fn nodes(&self) -> usize {
        self.nodes.0 * self.nodes.1
    }

    /// Pixels per plane.
    fn pixels(&self) -> usize {
        self.x.len() * self.y.len()
    }

    /// Per-pixel gains of one plane (`w * h`) from its nodes (`columns * rows`, row-major).
    pub fn expand(&self, nodes: &[f64]) -> Vec<f64> {
        let c = self.nodes.0;
        let mut out = Vec::with_capacity(self.pixels());
        for &(j, ty) in &self.y {
            let row: Vec<f64> = (0..c).map(|i| nodes[j * c + i] * (1.0 - ty) + nodes[(j + 1) * c + i] * ty).collect();
            out.extend(self.x.iter().map(|&(i, tx)| row[i] * (1.0 - tx) + row[i + 1] * tx));
        }
        out
    }

    /// The adjoint of [`GainGrid::expand`]: the gradient of each node from a per-pixel gradient.
    pub fn gather(&self, pixels: &[f64]) -> Vec<f64> {
        let (c, w) = (self.nodes.0, self.x.len());
        let mut out = vec![0.0; self.nodes()];
        let mut row = vec![0.0; c];
        for (&(j, ty), line) in self.y.iter().zip(pixels.chunks_exact(w.max(1))) {
            row.fill(0.0);
            for (&(i, tx), &g) in self.x.iter().zip(line) {
                row[i] += g * (1.0 - tx);
                row[i + 1] += g * tx;
            }
            for (i, &r) in row.iter().enumerate() {
                out[j * c + i] += r * (1.0 - ty);
                out[(j + 1) * c + i] += r * ty;
            }
        }
        out
    }

    /// The per-pixel parameters the model sees: every plane of `cell` times its plane's map in `maps`.
    pub fn apply(&self, maps: &[f64], cell: &Params) -> Params {
        let n = self.pixels();
        let mut out = cell.clone();
        for (k, nodes) in maps.chunks_exact(self.nodes()).enumerate() {
            let g = self.expand(nodes);
            for (v, g) in
                out.s[k * n..(k + 1) * n].iter_mut().zip(&g).chain(out.b[k * n..(k + 1) * n].iter_mut().zip(&g))
            {
                *v *= g;
            }
        }
        out
    }

    /// Turns the gradients of the product (`gs`, `gb`, per pixel) into the cell's, in place
    /// (`g * gs`, `g * gb`), and returns the maps' (`sum over each node's pixels of its weight times
    /// gs s_cell + gb b_cell`).
    pub fn backward(&self, maps: &[f64], cell: &Params, gs: &mut [f64], gb: &mut [f64]) -> Vec<f64> {
        let n = self.pixels();
        let mut out = Vec::with_capacity(maps.len());
        for (k, nodes) in maps.chunks_exact(self.nodes()).enumerate() {
            let g = self.expand(nodes);
            let r = k * n..(k + 1) * n;
            let (s, b) = (&cell.s[r.clone()], &cell.b[r.clone()]);
            let (ps, pb) = (&mut gs[r.clone()], &mut gb[r]);
            let per_pixel: Vec<f64> = (0..n).map(|i| ps[i] * s[i] + pb[i] * b[i]).collect();
            for i in 0..n {
                (ps[i], pb[i]) = (ps[i] * g[i], pb[i] * g[i]);
            }
            out.extend(self.gather(&per_pixel));
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::SplitMix64;

    #[test]
    fn maps_interpolate_their_nodes_and_backward_is_the_chain_rule() {
        let (w, h) = (11usize, 7usize);
        let grid = GainGrid::new(w, h, (4, 3));
        let mut r = SplitMix64::new(3);
        let maps: Vec<f64> = (0..2 * grid.nodes()).map(|_| r.range(0.5, 1.5)).collect();
        // Nodes sit on pixels 0, 10/3, 20/3, 10 across and 0, 3, 6 down: the corner and the node pixels
        // (x = 0, 10; y = 0, 3, 6) take the node's value exactly, and a constant map gives a constant.
        let g = grid.expand(&maps[..12]);
        for (x, i) in [(0, 0), (10, 3)] {
            for (y, j) in [(0, 0), (3, 1), (6, 2)] {
                assert!((g[y * w + x] - maps[j * 4 + i]).abs() < 1e-12, "({x}, {y})");
            }
        }
        // Pixel (5, 0) is half-way between nodes 1 and 2 (at 10/3 and 20/3).
        assert!((g[5] - 0.5 * (maps[1] + maps[2])).abs() < 1e-12);
        assert!(grid.expand(&[2.0; 12]).iter().all(|v| (v - 2.0).abs() < 1e-12));
        // The gradient of L = sum(ws * s_eff + wb * b_eff) against central differences.
        let n = w * h;
        let cell = Params {
            s: (0..2 * n).map(|_| r.range(0.5, 1.5)).collect(),
            b: (0..2 * n).map(|_| r.range(-0.2, 0.2)).collect(),
        };
        let (ws, wb): (Vec<f64>, Vec<f64>) = (0..2 * n).map(|_| (r.range(-1.0, 1.0), r.range(-1.0, 1.0))).unzip();
        let loss = |m: &[f64], c: &Params| {
            let e = grid.apply(m, c);
            e.s.iter().zip(&ws).chain(e.b.iter().zip(&wb)).map(|(v, w)| v * w).sum::<f64>()
        };
        let (mut gs, mut gb) = (ws.clone(), wb.clone());
        let gm = grid.backward(&maps, &cell, &mut gs, &mut gb);
        let d = 1e-6;
        for k in [0usize, 5, 13, 23] {
            let (mut up, mut down) = (maps.clone(), maps.clone());
            (up[k], down[k]) = (up[k] + d, down[k] - d);
            let fd = (loss(&up, &cell) - loss(&down, &cell)) / (2.0 * d);
            assert!((fd - gm[k]).abs() < 1e-6 * fd.abs().max(1.0), "node {k}: {fd} vs {}", gm[k]);
        }
        for i in [0usize, 40, n + 17] {
            let mut up = cell.clone();
            up.s[i] += d;
            let mut down = cell.clone();
            down.s[i] -= d;
            let fd = (loss(&maps, &up) - loss(&maps, &down)) / (2.0 * d);
            assert!((fd - gs[i]).abs() < 1e-6, "s {i}: {fd} vs {}", gs[i]);
        }
    }
}
