//! The centre view of an MPI (what a pinhole eye at the camera sees, ignoring defocus), and PSNR.

use crate::mpi::Mpi;

use super::raster::LayerPlanes;

/// Front-to-back over compositing of straight-colour layers onto black: layer 0 (farthest) first,
/// `C = a c + (1 - a) C`. Returns linear RGB planes.
pub fn composite_planes(layers: &[LayerPlanes]) -> [Vec<f32>; 3] {
    let len = layers.first().map_or(0, |l| l.alpha.len());
    let mut out = [vec![0.0f32; len], vec![0.0f32; len], vec![0.0f32; len]];
    for l in layers {
        for (c, plane) in out.iter_mut().enumerate() {
            for ((o, &a), &v) in plane.iter_mut().zip(&l.alpha).zip(&l.colour[c]) {
                *o = a * v + (1.0 - a) * *o;
            }
        }
    }
    out
}

/// [`composite_planes`] of an [`Mpi`].
pub fn composite_mpi(mpi: &Mpi) -> [Vec<f32>; 3] {
    let len = mpi.width() * mpi.height();
    let mut out = [vec![0.0f32; len], vec![0.0f32; len], vec![0.0f32; len]];
    for l in mpi.layers() {
        for (c, plane) in out.iter_mut().enumerate() {
            for ((o, &a), &v) in plane.iter_mut().zip(l.alpha.data()).zip(l.colour[c].data()) {
                *o = a * v + (1.0 - a) * *o;
            }
        }
    }
    out
}

/// A single plane premultiplied onto black: `a c`.
pub fn over_black(layer: &LayerPlanes) -> [Vec<f32>; 3] {
    layer.colour.clone().map(|mut p| {
        for (v, &a) in p.iter_mut().zip(&layer.alpha) {
            *v *= a;
        }
        p
    })
}

/// PSNR in dB of `a` against `b` over all three planes, peak 1 (linear intensity).
pub fn psnr(a: &[Vec<f32>; 3], b: &[Vec<f32>; 3]) -> f64 {
    let mut se = 0.0f64;
    let mut n = 0usize;
    for c in 0..3 {
        for (x, y) in a[c].iter().zip(&b[c]) {
            se += ((x - y) as f64).powi(2);
            n += 1;
        }
    }
    let mse = se / n.max(1) as f64;
    if mse == 0.0 { f64::INFINITY } else { -10.0 * mse.log10() }
}
