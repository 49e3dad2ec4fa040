//! `rph demo --lae`: the same scene through a trained LAE, simulated beside plain amplitude discard, and
//! the HTML section that shows target / amplitude discard / LAE side by side with their PSNR. Without
//! `--lae` the demo uses the built-in 3D encoder ([`crate::builtin`]) wherever it fits the run.

use std::fmt::Write;
use std::path::PathBuf;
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

/// What `--lae` asks for; without the flag, the built-in encoder where it fits.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum LaeChoice {
    /// This file; refused unless it fits the run.
    File(PathBuf),
    /// `none`: amplitude discard alone.
    None,
}

/// Parses `--lae`: `none`, or a path.
pub fn parse_choice(s: &str) -> Result<LaeChoice, String> {
    match s {
        "" => Err("expected an LAE file (rph train's lae.rlae) or none".into()),
        "none" => Ok(LaeChoice::None),
        path => Ok(LaeChoice::File(PathBuf::from(path))),
    }
}

/// A run's phases: (frames, seed, phase period).
pub type Phases = (u32, u64, Option<Period>);

/// The demo's phases without an LAE: 2 frames, seed 0, free phases.
pub const DEFAULT_PHASES: (u32, u64) = (2, 0);

/// The LAE of the demo's run (if any) and the run's (frames, seed, phase period). A file given with
/// `--lae` must fit (its frames, seed and period fill in the flags not given); without the flag the
/// built-in encoder is used where it fits the optics and the `--frames` / `--seed` given, and otherwise
/// the demo says why not and runs amplitude discard alone with the defaults.
pub fn choose(
    choice: Option<&LaeChoice>,
    optics: &Optics,
    (frames, seed): (Option<u32>, Option<u64>),
    progress: &Progress,
) -> Result<(Option<Arc<LaeData>>, Phases)> {
    let lae = match choice {
        Some(LaeChoice::File(path)) => LaeData::load(path)?,
        Some(LaeChoice::None) => {
            return Ok((None, super::run_phases((frames, seed, None), DEFAULT_PHASES, None, progress)));
        }
        None => crate::builtin::demo_lae()?,
    };
    if choice.is_some() {
        let phases = super::run_phases((frames, seed, None), DEFAULT_PHASES, Some(&lae), progress);
        return Ok((Some(check(lae, optics, phases, progress)?), phases));
    }
    let h = *lae.header();
    let phases = (frames.unwrap_or(h.frames), seed.or(lae.seed()).unwrap_or(DEFAULT_PHASES.1), lae.period());
    match lae.check_run(optics, &Colour::ALL, phases) {
        Ok(_) => {
            let p = phases.2.map_or(String::new(), |p| format!(", phase period {} x {}", p.x(), p.y()));
            progress.note(&format!(
                "LAE: the built-in 3D encoder ({}), {} frames, seed {}{p}; --lae none for amplitude discard alone",
                crate::builtin::DEMO_LAE_SOURCE,
                phases.0,
                phases.1
            ));
            Ok((Some(Arc::new(lae)), phases))
        }
        Err(why) => {
            // A note, not a warning: the encoder was not asked for (--quiet silences it).
            progress.note(&format!(
                "LAE: none, amplitude discard alone (the built-in encoder, for {} x {}, {} frames, seed {} and the \
                 default optics, does not fit this run: {why}; --lae FILE for an encoder of your own)",
                h.width,
                h.height,
                h.frames,
                lae.seed().unwrap_or_default()
            ));
            Ok((None, super::run_phases((frames, seed, None), DEFAULT_PHASES, None, progress)))
        }
    }
}

/// Refuses an LAE unless it fits the demo's run (size, layers, frames, seed, phase period, optics).
pub fn check(lae: LaeData, optics: &Optics, phases: Phases, progress: &Progress) -> Result<Arc<LaeData>> {
    if let Some(note) = lae.check_run(optics, &Colour::ALL, phases)? {
        progress.warn(&note);
    }
    Ok(Arc::new(lae))
}

/// Mean least-squares PSNR over planes and present colours.
fn mean_psnr(r: &SimResult) -> Option<f64> {
    mean(r.planes.iter().flat_map(|p| p.scores.iter().flatten().map(|s| s.psnr_ls.db)))
}

/// Mean least-squares PSNR over planes of each colour (`None` where the colour is absent).
fn colour_psnr(r: &SimResult) -> [Option<f64>; 3] {
    std::array::from_fn(|c| mean(r.planes.iter().filter_map(|p| p.scores.get(c)?.as_ref().map(|s| s.psnr_ls.db))))
}

/// The mean of some values, `None` for none.
fn mean(values: impl Iterator<Item = f64>) -> Option<f64> {
    let (sum, n) = values.fold((0.0, 0usize), |(s, n), v| (s + v, n + 1));
    (n > 0).then(|| sum / n as f64)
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
         {:.2} dB, LAE {:.2} dB; per colour (an encoder trained for one colour leaves the others as \
         amplitude discard):</p><table><tr><th>colour</th><th>amplitude discard dB</th><th>LAE dB</th>\
         <th>gain dB</th></tr>",
        lae.name(),
        a.unwrap_or(f64::NAN),
        b.unwrap_or(f64::NAN)
    );
    let (ca, cb) = (colour_psnr(discard), colour_psnr(&result));
    let mut per_colour = Vec::new();
    for (c, colour) in Colour::ALL.iter().enumerate() {
        let (Some(x), Some(y)) = (ca[c], cb[c]) else { continue };
        let _ = write!(h, "<tr><td>{}</td><td>{x:.2}</td><td>{y:.2}</td><td>{:+.2}</td></tr>", colour.name(), y - x);
        per_colour.push(json!({ "colour": colour.name(), "discard_db": x, "lae_db": y }));
    }
    h.push_str("</table>");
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
        json!({ "file": lae.name(), "discard_mean_db": a, "lae_mean_db": b, "per_colour": per_colour, "per_plane": per_plane, "metrics": "sim_lae/metrics.json" }),
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use rph_core::optics::OpticsParams;

    fn pick(
        choice: Option<&LaeChoice>,
        optics: &Optics,
        flags: (Option<u32>, Option<u64>),
    ) -> (bool, (u32, u64, Option<Period>)) {
        let (lae, phases) = choose(choice, optics, flags, &Progress::new(true)).unwrap();
        (lae.is_some(), phases)
    }

    /// The built-in encoder where it fits (the default optics, its own frames and seed), amplitude
    /// discard with the defaults where it does not, and `none` always amplitude discard.
    #[test]
    fn the_built_in_encoder_is_used_where_it_fits() {
        let optics = crate::config::load_optics(None).unwrap();
        let built_in = (8, 1, Period::new(64, 64));
        assert_eq!(pick(None, &optics, (None, None)), (true, built_in));
        assert_eq!(pick(None, &optics, (Some(8), Some(1))), (true, built_in));
        assert_eq!(pick(None, &optics, (Some(2), None)), (false, (2, 0, None)));
        assert_eq!(pick(None, &optics, (None, Some(7))), (false, (2, 7, None)));
        let quick = OpticsParams { width: 320, height: 200, ..*optics.params() }.validate().unwrap();
        assert_eq!(pick(None, &quick, (None, None)), (false, (2, 0, None)));
        assert_eq!(pick(Some(&LaeChoice::None), &optics, (None, None)), (false, (2, 0, None)));
        assert_eq!(pick(Some(&LaeChoice::None), &optics, (Some(3), Some(4))), (false, (3, 4, None)));
        // A file asked for must exist and fit.
        let missing = LaeChoice::File(PathBuf::from("no/such/lae.rlae"));
        assert!(choose(Some(&missing), &optics, (None, None), &Progress::new(true)).is_err());
        assert_eq!(parse_choice("none"), Ok(LaeChoice::None));
        assert_eq!(parse_choice("a.rlae"), Ok(LaeChoice::File(PathBuf::from("a.rlae"))));
        assert!(parse_choice("").is_err());
    }
}
