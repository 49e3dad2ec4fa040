//! Training and validation samples: `random` scenes from disjoint seed ranges (3D: the MPI and its target
//! focal stack; 2D: the scene's all-in-focus composite as one opaque layer), or a folder of PNG images
//! (2D), each turned into [`Sample`]s of every trained colour.

use std::path::Path;

use super::TrainError;
use crate::failed::Context;
use rayon::prelude::*;
use rph_core::optics::{Colour, Optics};

use super::model::{LayerInput, Sample};
use crate::grid::Plane;
use crate::io::image::{read_png, srgb_to_linear};
use crate::mpi::Mpi;
use crate::reference::target_stack::{DEFAULT_PUPIL_FRACTION, TargetStackParams, target_focal_stack_of, target_plane};
use crate::scene::SceneParams;
use crate::scene::random::random_dense;

/// One scene at every trained colour (same order as the trainer's colours).
pub type Scene = Vec<Sample>;

/// The layers of an MPI at a colour as the core reads them: amplitude `sqrt(max(c, 0))` in f32, alpha
/// clamped to [0, 1] (non-finite: 0); a layer with no coverage is `None`.
pub fn layer_inputs(mpi: &Mpi, colour: Colour) -> Vec<Option<LayerInput>> {
    mpi.layers()
        .iter()
        .map(|l| {
            let alpha: Vec<f64> =
                l.alpha.data().iter().map(|&a| if a.is_finite() { a.clamp(0.0, 1.0) as f64 } else { 0.0 }).collect();
            if alpha.iter().all(|&a| a == 0.0) {
                return None;
            }
            let amp = l.colour[colour.index()].data().iter().map(|&c| c.max(0.0).sqrt() as f64).collect();
            Some(LayerInput { amp, alpha })
        })
        .collect()
}

/// The 3D sample of one seed: the `random` scene's MPI and its target focal stack at `planes_m`.
pub fn random_scene(optics: &Optics, colours: &[Colour], seed: u64, planes_m: &[f64]) -> Result<Scene, TrainError> {
    random_scene_dense(optics, colours, seed, planes_m, 1.0)
}

/// [`random_scene`] with `density` times the shapes ([`random_dense`]); 1 is the `random` scene itself.
pub fn random_scene_dense(
    optics: &Optics,
    colours: &[Colour],
    seed: u64,
    planes_m: &[f64],
    density: f64,
) -> Result<Scene, TrainError> {
    let mpi = random_dense(&SceneParams::for_optics(seed, optics), optics, density)
        .with_context(|| format!("random scene {seed}"))?;
    let params = TargetStackParams { pupil_fraction: DEFAULT_PUPIL_FRACTION, focus_m: Some(planes_m.to_vec()) };
    let stack = target_focal_stack_of(&mpi, optics, &params, colours).with_context(|| format!("targets of {seed}"))?;
    Ok(colours
        .iter()
        .enumerate()
        .map(|(i, &c)| Sample {
            layers: layer_inputs(&mpi, c),
            targets: stack.iter().map(|p| p[i].data().to_vec()).collect(),
        })
        .collect())
}

/// A 3D sample set: [`random_scene`] of each seed.
pub fn random_scenes(
    optics: &Optics,
    colours: &[Colour],
    seeds: &[u64],
    planes_m: &[f64],
) -> Result<Vec<Scene>, TrainError> {
    seeds.par_iter().map(|&seed| random_scene(optics, colours, seed, planes_m)).collect()
}

/// One opaque image layer (linear intensity per colour) as a 2D sample: amplitude `sqrt(I)`, alpha 1,
/// target `I` at the single focal plane.
pub fn image_scene(image: &[Plane; 3], colours: &[Colour]) -> Scene {
    colours
        .iter()
        .map(|&c| {
            let lin = image[c.index()].data();
            let amp = lin.iter().map(|&v| (v.max(0.0) as f32).sqrt() as f64).collect();
            Sample {
                layers: vec![Some(LayerInput { amp, alpha: vec![1.0; lin.len()] })],
                targets: vec![lin.iter().map(|v| v.max(0.0)).collect()],
            }
        })
        .collect()
}

/// The 2D sample of one seed: the `random` scene's all-in-focus composite (no defocus blur), at the size of
/// `optics2d` (one layer), generated on the default 21-layer diopter range.
pub fn random_image(optics2d: &Optics, colours: &[Colour], seed: u64) -> Result<Scene, TrainError> {
    random_image_dense(optics2d, colours, seed, 1.0)
}

/// [`random_image`] of a scene with `density` times the shapes.
pub fn random_image_dense(optics2d: &Optics, colours: &[Colour], seed: u64, density: f64) -> Result<Scene, TrainError> {
    let mut p = *optics2d.params();
    p.layers = None;
    let optics3d = p.validate().context("the optics of the 2D sample")?;
    let mpi = random_dense(&SceneParams::for_optics(seed, &optics3d), &optics3d, density)
        .with_context(|| format!("random scene {seed}"))?;
    let focus = optics3d.layers().last().map_or(0.1, |l| l.distance_m);
    let img = target_plane(&mpi, &optics3d, focus, 0.0).with_context(|| format!("the image of random scene {seed}"))?;
    Ok(image_scene(&img, colours))
}

/// 2D samples: [`random_image`] of each seed.
pub fn random_images(optics2d: &Optics, colours: &[Colour], seeds: &[u64]) -> Result<Vec<Scene>, TrainError> {
    seeds.par_iter().map(|&seed| random_image(optics2d, colours, seed)).collect()
}

/// Box-resamples an RGBA image (sRGB) to `w x h` linear-intensity planes (alpha ignored).
fn resample(rgba: &crate::grid::Grid<[f32; 4]>, w: usize, h: usize) -> [Plane; 3] {
    let (sw, sh) = rgba.shape();
    [0, 1, 2].map(|c| {
        Plane::from_fn(w, h, |x, y| {
            let (x0, x1) = (x * sw / w, ((x + 1) * sw / w).max(x * sw / w + 1).min(sw));
            let (y0, y1) = (y * sh / h, ((y + 1) * sh / h).max(y * sh / h + 1).min(sh));
            let mut s = 0.0;
            for yy in y0..y1 {
                for xx in x0..x1 {
                    s += srgb_to_linear(rgba.data()[yy * sw + xx][c]) as f64;
                }
            }
            s / ((x1 - x0) * (y1 - y0)) as f64
        })
    })
}

/// Every `*.png` of a folder (sorted by name), resampled to the optics' frame, as 2D samples.
pub fn folder_images(dir: &Path, optics: &Optics, colours: &[Colour]) -> Result<Vec<Scene>, TrainError> {
    let mut paths: Vec<_> = std::fs::read_dir(dir)
        .with_context(|| format!("--images {}: cannot list the folder", dir.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x.eq_ignore_ascii_case("png")))
        .collect();
    paths.sort();
    super::error::refuse_unless!(
        !paths.is_empty(),
        "--images {}: no .png files found (expected at least 2)",
        dir.display()
    );
    let (w, h) = (optics.width() as usize, optics.height() as usize);
    paths
        .iter()
        .map(|p| {
            let img = read_png(p).context("--images")?;
            Ok(image_scene(&resample(&img.rgba, w, h), colours))
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grid::Grid;
    use crate::io::image::{Encoding, write_rgb8};
    use rph_core::optics::OpticsParams;

    #[test]
    fn folder_images_resample_to_linear_amplitude_and_refuse_an_empty_folder() {
        let tmp = tempfile::tempdir().unwrap();
        let optics = OpticsParams { width: 4, height: 2, ..Default::default() }.validate().unwrap();
        let e = folder_images(tmp.path(), &optics, &[Colour::Green]).unwrap_err().to_string();
        assert!(e.contains("no .png"), "{e}");
        // 8 x 4, left half linear 0.25, right half 1: box-resampled to 4 x 2 each output pixel is one half.
        let g = Grid::from_fn(8, 4, |x, _| if x < 4 { 0.25f32 } else { 1.0 });
        write_rgb8(&tmp.path().join("a.png"), [&g, &g, &g], Encoding::Linear).unwrap();
        let s = folder_images(tmp.path(), &optics, &[Colour::Green]).unwrap();
        assert_eq!(s.len(), 1);
        let t = &s[0][0].targets[0];
        // 8-bit sRGB rounding of 0.25 linear: within 0.5 / 255 in sRGB, ~2e-3 in linear.
        assert!((t[0] - 0.25).abs() < 3e-3 && (t[3] - 1.0).abs() < 1e-6, "{t:?}");
        let l = s[0][0].layers[0].as_ref().unwrap();
        assert!((l.amp[0] - t[0].sqrt()).abs() < 1e-6 && l.alpha.iter().all(|&a| a == 1.0));
    }
}
