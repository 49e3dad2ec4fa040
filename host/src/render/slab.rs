//! The one slab assignment every input kind uses: which layer (or which two) a point at diopter `D`
//! goes to, and with what alpha weight.
//!
//! - **Hard** (default): layer `i` receives the diopters of its slab, whose boundaries lie halfway
//!   between neighbouring layers: `[(D_{i-1} + D_i) / 2, (D_i + D_{i+1}) / 2)`; the first slab extends
//!   to 0 D (and below), the last to infinity. Weight 1 inside.
//! - **Linear**: a point between layers `k` and `k + 1` (`D_k <= D < D_{k+1}`, `t = (D - D_k) /
//!   (D_{k+1} - D_k)`) goes to both: the nearer layer `k + 1` with alpha weight `t`, the farther layer
//!   `k` with alpha weight 1. Composited front to back the two contribute `t` and `(1 - t)` of the
//!   point's colour, which is the linear split of its light between the two focal planes, and the point
//!   still occludes as an opaque surface. (Giving the farther layer `1 - t` instead would composite to
//!   `t + (1 - t) t` of the colour: a dark band between layers.) Points below `D_0` or above the last
//!   layer go to the end layer with weight 1.

/// How points are assigned to layers.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum SlabMode {
    /// Each point to the one layer whose slab holds it.
    #[default]
    Hard,
    /// Each point split linearly in diopters between the two layers around it.
    Linear,
}

/// The layer table and the assignment rule.
#[derive(Clone, Debug, PartialEq)]
pub struct Slabs {
    diopters: Vec<f64>,
    mode: SlabMode,
}

/// A point's share of one layer.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Share {
    /// Layer index.
    pub layer: usize,
    /// Alpha weight in that layer, (0, 1].
    pub weight: f32,
}

impl Slabs {
    /// `diopters` increasing (the optics' layer table, which is validated that way), at least one.
    pub fn new(diopters: Vec<f64>, mode: SlabMode) -> Slabs {
        assert!(!diopters.is_empty(), "a slab table needs a layer");
        Slabs { diopters, mode }
    }

    /// Number of layers.
    pub fn len(&self) -> usize {
        self.diopters.len()
    }

    /// Never true (a table has a layer).
    pub fn is_empty(&self) -> bool {
        self.diopters.is_empty()
    }

    /// The assignment rule.
    pub fn mode(&self) -> SlabMode {
        self.mode
    }

    /// The layer diopters.
    pub fn diopters(&self) -> &[f64] {
        &self.diopters
    }

    /// The boundary between layers `k` and `k + 1` for hard slabs.
    fn boundary(&self, k: usize) -> f64 {
        0.5 * (self.diopters[k] + self.diopters[k + 1])
    }

    /// The diopter interval `[lo, hi)` of the points that reach layer `i` (with any weight).
    pub fn support(&self, i: usize) -> (f64, f64) {
        let n = self.diopters.len();
        match self.mode {
            SlabMode::Hard => (
                if i == 0 { f64::NEG_INFINITY } else { self.boundary(i - 1) },
                if i + 1 == n { f64::INFINITY } else { self.boundary(i) },
            ),
            SlabMode::Linear => (
                if i == 0 { f64::NEG_INFINITY } else { self.diopters[i - 1] },
                if i + 1 == n { f64::INFINITY } else { self.diopters[i + 1] },
            ),
        }
    }

    /// Alpha weight in layer `i` of a point at diopter `d` (0 outside its support).
    pub fn weight(&self, i: usize, d: f64) -> f32 {
        let (lo, hi) = self.support(i);
        if !(lo..hi).contains(&d) {
            return 0.0;
        }
        match self.mode {
            SlabMode::Hard => 1.0,
            SlabMode::Linear => {
                if i > 0 && d < self.diopters[i] {
                    // Nearer layer of the pair (i - 1, i).
                    ((d - lo) / (self.diopters[i] - lo)) as f32
                } else {
                    1.0
                }
            }
        }
    }

    /// The layers a point at diopter `d` reaches, nearer first: one share, or two for a linear split.
    pub fn shares(&self, d: f64) -> ([Share; 2], usize) {
        let n = self.diopters.len();
        // k = the last layer with D_k <= d (0 below the first layer).
        let k = self.diopters.partition_point(|&x| x <= d).saturating_sub(1);
        let none = Share { layer: 0, weight: 0.0 };
        match self.mode {
            SlabMode::Hard => {
                let layer = if k + 1 < n && d >= self.boundary(k) { k + 1 } else { k };
                ([Share { layer, weight: 1.0 }, none], 1)
            }
            SlabMode::Linear => {
                if k + 1 >= n || d < self.diopters[0] {
                    return ([Share { layer: k, weight: 1.0 }, none], 1);
                }
                let t = ((d - self.diopters[k]) / (self.diopters[k + 1] - self.diopters[k])) as f32;
                if t <= 0.0 {
                    return ([Share { layer: k, weight: 1.0 }, none], 1);
                }
                ([Share { layer: k + 1, weight: t }, Share { layer: k, weight: 1.0 }], 2)
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn table() -> Vec<f64> {
        (0..21).map(|i| i as f64 * 0.3).collect()
    }

    #[test]
    fn hard_slabs_split_halfway_between_layers() {
        let s = Slabs::new(table(), SlabMode::Hard);
        assert_eq!(s.shares(0.0).0[0].layer, 0);
        assert_eq!(s.shares(0.149).0[0].layer, 0);
        assert_eq!(s.shares(0.151).0[0].layer, 1);
        assert_eq!(s.shares(3.0).0[0].layer, 10);
        assert_eq!(s.shares(100.0).0[0].layer, 20);
        for d in [0.0, 0.1, 0.16, 2.95, 5.9, 7.0] {
            let (sh, n) = s.shares(d);
            assert_eq!(n, 1);
            // weight() agrees with shares(), and only one layer has the point.
            let hits: Vec<usize> = (0..21).filter(|&i| s.weight(i, d) > 0.0).collect();
            assert_eq!(hits, vec![sh[0].layer], "{d}");
        }
    }

    #[test]
    fn linear_split_composites_to_the_whole_point() {
        let s = Slabs::new(table(), SlabMode::Linear);
        for d in [0.0, 0.07, 0.3, 1.01, 4.49, 5.99, 6.0, 9.0] {
            let (sh, n) = s.shares(d);
            // Front to back: nearer alpha a1, then farther a2: visible 1 - (1 - a1)(1 - a2) must be 1.
            let mut t = 1.0f32;
            for share in &sh[..n] {
                assert_eq!(s.weight(share.layer, d), share.weight, "{d} layer {}", share.layer);
                t *= 1.0 - share.weight;
            }
            assert!(t.abs() < 1e-6, "{d}");
            if n == 2 {
                // The nearer layer carries t = (d - D_k) / step of the light.
                let expect = ((d - 0.3 * sh[1].layer as f64) / 0.3) as f32;
                assert!((sh[0].weight - expect).abs() < 1e-5);
            }
            let others = (0..21).filter(|&i| s.weight(i, d) > 0.0).count();
            assert_eq!(others, n, "{d}");
        }
    }
}
