//! `rph demo --lae`: the same scene through a trained LAE, simulated beside plain amplitude discard, and
//! the HTML section that shows target / amplitude discard / LAE side by side with their PSNR.

use std::fmt::Write;
use std::sync::Arc;

use anyhow::Result;
use indicatif::ProgressBar;
use rph_core::optics::{Colour, Optics};
use rph_core::phase::Period;
use serde_json::json;

use super::progress::Progress;
use crate::engine::{EngineOptions, core_holograms};
use crate::holo::{HoloOptions, Levels, reference_holograms_with_lae};
use crate::io::atomic::{AtomicDir, Existing};
use crate::io::lae_file::LaeData;
use crate::mpi::Mpi;
use crate::sim::{self, SimOptions, SimResult};

/// Refuses an LAE unless it fits the demo's run (size, layers, frames, seed, phase period, optics).
pub fn check(
    lae: LaeData,
    optics: &Optics,
    phases: (u32, u64, Option<Period>),
    progress: &Progress,
) -> Result<Arc<LaeData>> {
    if let Some(note) = lae.check_run(optics, &Colour::ALL, phases)? {
        progress.warn(&note);
    }
    Ok(Arc::new(lae))
}

/// Mean least-squares PSNR over planes and present colours.
fn mean_psnr(r: &SimResult) -> Option<f64> {
    let v: Vec<f64> = r.planes.iter().flat_map(|p| p.scores.iter().flatten().map(|s| s.psnr_ls.db)).collect();
    (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64)
}

fn plane_psnr(r: &SimResult, i: usize) -> f64 {
    let v: Vec<f64> = r.planes[i].scores.iter().flatten().map(|s| s.psnr_ls.db).collect();
    v.iter().sum::<f64>() / v.len().max(1) as f64
}

/// Holograms with the LAE (the demo's engine), their simulation into `dir/sim_lae`, and the HTML section
/// and report entry comparing them with `discard` (the same run without the LAE).
#[allow(clippy::too_many_arguments)]
pub fn compare(
    dir: &AtomicDir,
    mpi: &Mpi,
    optics: &Optics,
    lae: &Arc<LaeData>,
    engine: &str,
    (frames, seed, phase_period, levels): (u32, u64, Option<Period>, Levels),
    discard: &SimResult,
    bar: &ProgressBar,
) -> Result<(String, serde_json::Value)> {
    let colours = Colour::ALL.to_vec();
    let set = if engine == "reference" {
        let r = lae.to_reference()?;
        let options = HoloOptions { colours, frames, seed, phase_period, levels };
        reference_holograms_with_lae(mpi, optics, &options, Some((lae.name(), &r)), bar)?
    } else {
        let mut options = EngineOptions { phase_period, ..EngineOptions::new(colours, frames, seed, levels) };
        options.lae = Some(lae.clone());
        core_holograms(mpi, optics, &options, bar)?.0
    };
    let result = sim::simulate(&set, Some(mpi), &SimOptions::default(), bar)?;
    let source = json!({ "lae": lae.name(), "frames": frames, "seed": seed });
    sim::report::write(&dir.join("sim_lae"), &result, source, Existing::Refuse)?;
    let (a, b) = (mean_psnr(discard), mean_psnr(&result));
    let mut h = String::new();
    let _ = write!(
        h,
        "<h2>Learned amplitude encoder: target / amplitude discard / LAE</h2><p>LAE <code>{}</code>. Mean \
         focal-stack PSNR (linear intensity, least-squares scale, all planes and colours): amplitude discard \
         {:.2} dB, LAE {:.2} dB.</p>",
        lae.name(),
        a.unwrap_or(f64::NAN),
        b.unwrap_or(f64::NAN)
    );
    let n = result.planes.len();
    for i in [0, n / 2, n.saturating_sub(1)] {
        let (Some(p), true) = (result.planes.get(i), i < discard.planes.len()) else { continue };
        let l = p.layer.index;
        let _ = write!(
            h,
            "<div class=\"row\"><figure><img src=\"sim/target_{l:02}.png\"><figcaption>target, layer {l}\
             </figcaption></figure><figure><img src=\"sim/focal_{l:02}.png\"><figcaption>amplitude discard: \
             {:.2} dB</figcaption></figure><figure><img src=\"sim_lae/focal_{l:02}.png\"><figcaption>LAE: \
             {:.2} dB</figcaption></figure></div>",
            plane_psnr(discard, i),
            plane_psnr(&result, i)
        );
    }
    let per_plane: Vec<_> = (0..n.min(discard.planes.len()))
        .map(|i| json!({"layer": result.planes[i].layer.index, "discard_db": plane_psnr(discard, i), "lae_db": plane_psnr(&result, i)}))
        .collect();
    Ok((
        h,
        json!({ "file": lae.name(), "discard_mean_db": a, "lae_mean_db": b, "per_plane": per_plane, "metrics": "sim_lae/metrics.json" }),
    ))
}
