//! Starting a run from an LAE file instead of the identity (`rph train --init`): what a run at a larger
//! window needs to fine-tune an encoder trained in a smaller one and carried to it with `rph transfer`
//! (docs/TRAINING.md "Training in a window").
//!
//! The file must be bound to the run's phases (seed, period, frames) and optics at the run's own frame
//! size, and hold an edge gain map of the run's `--edge-map` nodes if it holds one at all (a file without
//! one starts the run's maps at 1); a version 1 file (no binding) is refused. Its cell (or, without a period, its frame) of every (layer, frame) of
//! each trained colour becomes that colour's parameters at every copy, its map nodes the run's maps;
//! Adam's moments start at zero, so the run warms up as a new one does.

use rph_core::lae::LaeFile;

use super::TrainError;
use super::trainer::Trainer;
use crate::io::lae_file::LaeData;

fn refuse(name: &str, why: String) -> TrainError {
    TrainError::Mismatch(format!("--init {name}: {why}"))
}

/// Sets `trainer`'s parameters (and their moving averages, when kept) to those `lae` holds; refused once
/// a step has been taken.
pub fn start_from(trainer: &mut Trainer, lae: &LaeData) -> Result<(), TrainError> {
    let name = lae.name().to_owned();
    if trainer.step != 0 {
        return Err(refuse(&name, format!("the run has taken {} steps already (--init starts a run)", trainer.step)));
    }
    let h = *lae.header();
    let s = &trainer.settings;
    let Some(binding) = h.binding else {
        return Err(refuse(
            &name,
            "a format version 1 LAE has no phase or optics binding: --init needs a file rph train wrote (version 2 \
             to 4)"
                .into(),
        ));
    };
    let phases =
        |p: Option<rph_core::phase::Period>| p.map_or("per-pixel".into(), |p| format!("--period {}x{}", p.x(), p.y()));
    if binding.period != s.phase_period() {
        return Err(refuse(
            &name,
            format!("trained for {} phases, this run has {}", phases(binding.period), phases(s.phase_period())),
        ));
    }
    // Layers, frames, colours, seed and optics first, each at the file's own size (what a carried window
    // file is bound to), so that a file of another size is only told to be carried when that would work;
    // once the sizes agree below, this was the check at the run's own optics.
    let mut at_file = *trainer.optics.params();
    (at_file.width, at_file.height) = (h.width, h.height);
    let optics_at_file = at_file.validate().map_err(|e| refuse(&name, e.to_string()))?;
    let colours = s.colour_list();
    lae.check_run(&optics_at_file, &colours, (s.frames, s.seed, s.phase_period()))
        .map_err(|e| refuse(&name, e.to_string()))?;
    let carry = |map: Option<(u32, u32)>| {
        format!(
            "rph transfer --lae {name} --config OPTICS.toml --resolution {}x{}{} --out FILE",
            s.width,
            s.height,
            map.map_or(String::new(), |(c, r)| format!(" --edge-map {c}x{r}"))
        )
    };
    if (h.width, h.height) != (s.width, s.height) {
        let why = match binding.period {
            None => "a per-pixel LAE fits only its own size".to_string(),
            Some(_) => format!("carry it to the run's size first with `{}`", carry(s.edge_map)),
        };
        return Err(refuse(
            &name,
            format!("made for {} x {}, this run is {} x {}: {why}", h.width, h.height, s.width, s.height),
        ));
    }
    match (h.gain_map, s.edge_map) {
        (Some(file), Some(run)) if file != run => {
            return Err(refuse(
                &name,
                format!(
                    "its edge gain map has {}x{} nodes, this run's --edge-map {}x{}: rewrite it with `{}`",
                    file.0,
                    file.1,
                    run.0,
                    run.1,
                    carry(Some(run))
                ),
            ));
        }
        (Some((c, r)), None) => {
            return Err(refuse(
                &name,
                format!("it holds an edge gain map of {c}x{r} nodes: train with --edge-map {c}x{r}"),
            ));
        }
        _ => {}
    }
    let file = lae.file().map_err(|e| refuse(&name, e.to_string()))?;
    let (layers, frames) = (h.layers, h.frames);
    let (w, hh) = (s.width as usize, s.height as usize);
    for (state, colour) in trainer.states.iter_mut().zip(&colours) {
        let c = colour.index() as u32;
        for l in 0..layers {
            for t in 0..frames {
                let (cell_s, cell_b, cw, ch) = cell_of(&file, (l, t, c)).map_err(|e| refuse(&name, e))?;
                let o = (l * frames + t) as usize * w * hh;
                for y in 0..hh {
                    let row = (y % ch) * cw;
                    for x in 0..w {
                        state.params.s[o + y * w + x] = cell_s[row + x % cw];
                        state.params.b[o + y * w + x] = cell_b[row + x % cw];
                    }
                }
                if let (Some(gain), Some((columns, rows))) = (state.gain.as_mut(), h.gain_map) {
                    let per = (columns * rows) as usize;
                    let at = (l * frames + t) as usize * per;
                    for j in 0..rows {
                        for i in 0..columns {
                            let g = file.gain((l, t, c), (i, j)).map_err(|e| refuse(&name, e.to_string()))?;
                            gain.maps[at + (j * columns + i) as usize] = f64::from(g);
                        }
                    }
                }
            }
        }
        if let Some(avg) = state.average.as_mut() {
            *avg = state.params.clone();
        }
        if let Some(gain) = state.gain.as_mut()
            && let Some(avg) = gain.average.as_mut()
        {
            avg.clone_from(&gain.maps);
        }
    }
    Ok(())
}

/// The scale and bias of the area plane (layer, frame, colour) of `file` covers (its period cell, or the
/// frame without a period), row-major, with its width and height.
fn cell_of(file: &LaeFile<'_>, plane: (u32, u32, u32)) -> Result<(Vec<f64>, Vec<f64>, usize, usize), String> {
    let h = file.header();
    let (cw, ch) = h.cell();
    let (mut s, mut b) = (vec![0.0; (cw * ch) as usize], vec![0.0; (cw * ch) as usize]);
    for ty in 0..h.tiles_down() {
        for tx in 0..h.tiles_across() {
            let tile = file.tile(plane.0, plane.1, plane.2, tx, ty).map_err(|e| e.to_string())?;
            let ((x0, y0), (tw, th)) = (tile.origin(), tile.size());
            for y in 0..th {
                for x in 0..tw {
                    let at = ((y0 + y) * cw + x0 + x) as usize;
                    (s[at], b[at]) = (f64::from(tile.scale(x, y)), f64::from(tile.bias(x, y)));
                }
            }
        }
    }
    Ok((s, b, cw as usize, ch as usize))
}
