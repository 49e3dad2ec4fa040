//! Writes a [`SimResult`] as pictures and `metrics.json`, all in one atomic output directory.
//!
//! Pictures are sRGB PNGs of linear intensity scaled for display: with a target, each colour by its
//! least-squares scale over all planes (so brightness compares across planes and with the target);
//! without, by the 99.5th percentile of that colour over all planes. Absent colours are black.

use std::path::{Path, PathBuf};

use rph_core::optics::Colour;
use serde_json::{Value, json};

use super::{ColourScore, SimResult};

use crate::grid::{Grid, Plane};
use crate::io::atomic::{self, AtomicDir, Existing};
use crate::io::image::{self, Encoding, ImageError};

/// Why a simulation's report could not be written.
#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    /// A picture could not be written.
    #[error(transparent)]
    Image(#[from] ImageError),
    /// The output directory could not be claimed or committed.
    #[error(transparent)]
    Io(#[from] std::io::Error),
    /// `metrics.json` could not be written (the cause is the source).
    #[error("metrics.json")]
    Metrics(#[source] std::io::Error),
    /// The report could not be serialised.
    #[error(transparent)]
    Json(#[from] serde_json::Error),
}

/// Rec. 709 luminance weights of linear red, green, blue (for the red-cyan overlay).
const LUMA: [f64; 3] = [0.2126, 0.7152, 0.0722];

/// The 99.5th percentile of the samples (0 for none), from every 7th sample: a display scale, not a statistic.
fn high_percentile<'a>(planes: impl Iterator<Item = &'a Plane>) -> f64 {
    let mut v: Vec<f64> = planes.flat_map(|p| p.data().iter().step_by(7).copied()).filter(|x| x.is_finite()).collect();
    if v.is_empty() {
        return 0.0;
    }
    let k = ((v.len() - 1) as f64 * 0.995) as usize;
    *v.select_nth_unstable_by(k, f64::total_cmp).1
}

fn inverse_or_one(x: f64) -> f64 {
    if x > 0.0 && x.is_finite() { 1.0 / x } else { 1.0 }
}

/// Display scale per colour for the focal planes.
fn display_scales(result: &SimResult) -> [f64; 3] {
    Colour::ALL.map(|c| {
        let i = c.index();
        let (mut rt, mut rr) = (0.0, 0.0);
        for p in &result.planes {
            if let (Some(r), Some(t)) = (&p.recon[i], &p.target) {
                for (a, b) in r.data().iter().zip(t[i].data()) {
                    rt += a * b;
                    rr += a * a;
                }
            }
        }
        if rr > 0.0 && rt > 0.0 {
            rt / rr
        } else {
            inverse_or_one(high_percentile(result.planes.iter().filter_map(|p| p.recon[i].as_ref())))
        }
    })
}

/// An RGB picture from per-colour planes (absent: black), each multiplied by its scale.
fn write_rgb(
    path: &Path,
    planes: [Option<&Plane>; 3],
    scales: [f64; 3],
    shape: (usize, usize),
) -> Result<(), ReportError> {
    let grids = Colour::ALL.map(|c| match planes[c.index()] {
        Some(p) => p.map(|&v| (v * scales[c.index()]) as f32),
        None => Grid::new(shape.0, shape.1, 0.0f32),
    });
    image::write_rgb8(path, [&grids[0], &grids[1], &grids[2]], Encoding::Linear)?;
    Ok(())
}

fn score_json(s: &ColourScore) -> Value {
    json!({
        "psnr_linear_ls_db": s.psnr_ls.db,
        "ls_scale": s.psnr_ls.scale,
        "psnr_linear_mean_ratio_db": s.psnr_mean_ratio.db,
        "mean_ratio_scale": s.psnr_mean_ratio.scale,
        "ssim_srgb": s.ssim_srgb,
        "speckle_contrast": s.speckle.map(|k| k.contrast),
        "speckle_flat_pixels": s.speckle.map(|k| k.pixels),
    })
}

/// Writes the pictures and `metrics.json` into `out` (whole or not at all); `source` describes the input
/// for the JSON. Returns the directory written.
pub fn write(out: &Path, result: &SimResult, source: Value, existing: Existing) -> Result<PathBuf, ReportError> {
    let dir = AtomicDir::create(out, existing)?;
    write_into(&dir, result, source)?;
    Ok(dir.commit()?)
}

/// Writes the pictures and `metrics.json` into the uncommitted directory `dir` (claimed by the caller
/// before the simulation, so that a refusal comes first).
pub fn write_into(dir: &AtomicDir, result: &SimResult, source: Value) -> Result<(), ReportError> {
    let shape = result.planes.iter().flat_map(|p| p.recon.iter().flatten()).map(|p| p.shape()).next().unwrap_or((1, 1));
    let scales = display_scales(result);
    let mut planes_json = Vec::new();
    for p in &result.planes {
        let name = format!("focal_{:02}.png", p.layer.index);
        write_rgb(&dir.join(&name), [0, 1, 2].map(|i| p.recon[i].as_ref()), scales, shape)?;
        let mut entry = json!({
            "layer": p.layer.index,
            "diopter": p.layer.diopter,
            "distance_mm": p.layer.distance_m * 1e3,
            "picture": name,
        });
        if let Some(t) = &p.target {
            let tname = format!("target_{:02}.png", p.layer.index);
            write_rgb(&dir.join(&tname), [0, 1, 2].map(|i| Some(&t[i])), [1.0; 3], shape)?;
            entry["target_picture"] = json!(tname);
            let mut scores = serde_json::Map::new();
            for c in Colour::ALL {
                if let Some(s) = &p.scores[c.index()] {
                    scores.insert(c.name().into(), score_json(s));
                } else if p.recon[c.index()].is_some() && crate::sim::is_empty_target(&t[c.index()]) {
                    scores
                        .insert(c.name().into(), json!("empty target: the MPI emits no light here, nothing to score"));
                }
            }
            entry["scores"] = Value::Object(scores);
        }
        planes_json.push(entry);
    }
    let view_names = match &result.views_skipped {
        Some(why) => json!({ "skipped": why }),
        None => write_views(dir, result, shape)?,
    };
    let report = json!({
        "source": source,
        "intensity": "linear; pictures are sRGB-encoded after a per-colour display scale",
        "display_scale": { "red": scales[0], "green": scales[1], "blue": scales[2] },
        "planes": planes_json,
        "views": view_names,
        "seconds": result.seconds.iter().map(|(k, v)| json!({ "stage": k, "seconds": v })).collect::<Vec<_>>(),
    });
    let text = serde_json::to_string_pretty(&report)?;
    atomic::write_file(&dir.join("metrics.json"), text.as_bytes()).map_err(ReportError::Metrics)?;
    Ok(())
}

/// The three pupil views and their red-cyan overlay; returns the JSON describing them.
fn write_views(dir: &AtomicDir, result: &SimResult, shape: (usize, usize)) -> Result<Value, ReportError> {
    // One scale per colour for all three views (from the centre view), so they compare.
    let scales =
        Colour::ALL.map(|c| inverse_or_one(high_percentile(result.views[c.index()].iter().map(|v| &v.centre))));
    let pick = |which: fn(&viewer::PupilViews) -> &Plane| [0, 1, 2].map(|i| result.views[i].as_ref().map(which));
    use crate::reference::viewer;
    write_rgb(&dir.join("view_left.png"), pick(|v| &v.left), scales, shape)?;
    write_rgb(&dir.join("view_centre.png"), pick(|v| &v.centre), scales, shape)?;
    write_rgb(&dir.join("view_right.png"), pick(|v| &v.right), scales, shape)?;
    let luminance = |which: fn(&viewer::PupilViews) -> &Plane| {
        let mut l = Grid::new(shape.0, shape.1, 0.0f32);
        for c in Colour::ALL {
            if let Some(v) = &result.views[c.index()] {
                for (o, &x) in l.data_mut().iter_mut().zip(which(v).data()) {
                    *o += (LUMA[c.index()] * x * scales[c.index()]) as f32;
                }
            }
        }
        l
    };
    let (left, right) = (luminance(|v| &v.left), luminance(|v| &v.right));
    image::write_rgb8(&dir.join("parallax_red_cyan.png"), [&left, &right, &right], Encoding::Linear)?;
    Ok(json!({
        "focus_layer": result.view_layer.index,
        "focus_diopter": result.view_layer.diopter,
        "left": "view_left.png",
        "centre": "view_centre.png",
        "right": "view_right.png",
        "red_cyan_overlay": "parallax_red_cyan.png (left view in red, right view in cyan)",
    }))
}
