//! The trained encoders shipped under `assets/lae/`: each folder's LAE file parses, fits the optics beside
//! it and the phases its report says it was trained for (what `rph holo --lae` checks before it runs),
//! decodes to finite rows everywhere, and its report shows a gain over amplitude discard.

use std::path::{Path, PathBuf};

use rph_core::optics::Colour;
use rph_core::phase::Period;
use rph_host::io::lae_file::LaeData;

fn asset_dirs() -> Vec<PathBuf> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../assets/lae");
    let mut dirs: Vec<PathBuf> = std::fs::read_dir(&root)
        .unwrap_or_else(|e| panic!("{}: {e}", root.display()))
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.is_dir())
        .collect();
    dirs.sort();
    dirs
}

#[test]
fn shipped_encoders_fit_their_optics_and_phases() {
    let dirs = asset_dirs();
    assert!(!dirs.is_empty(), "no encoder under assets/lae");
    for dir in dirs {
        let name = dir.display().to_string();
        let optics = rph_host::config::load_optics(Some(&dir.join("optics.toml"))).expect(&name);
        let report: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(dir.join("report.json")).expect(&name)).expect(&name);
        let lae = LaeData::load(&dir.join("lae_i8.rlae")).expect(&name);
        let s = &report["settings"];
        let frames = s["frames"].as_u64().expect("settings.frames") as u32;
        let seed = s["seed"].as_u64().expect("settings.seed");
        let period = s["period"].as_array().map(|p| {
            let side = |i: usize| p[i].as_u64().expect("a period side") as u32;
            Period::new(side(0), side(1)).expect("a period")
        });
        let colours: Vec<Colour> = s["colours"]
            .as_array()
            .expect("settings.colours")
            .iter()
            .filter_map(|c| Colour::from_index(c.as_u64()? as usize))
            .collect();
        assert_eq!(lae.check_run(&optics, &colours, (frames, seed, period)).expect(&name), None, "{name}");
        // Every row of every trained plane decodes to finite values.
        let f = lae.file().expect(&name);
        let h = *f.header();
        let (mut sc, mut bi) = (vec![0.0f32; h.width as usize], vec![0.0f32; h.width as usize]);
        for l in 0..h.layers {
            for t in 0..h.frames {
                for c in &colours {
                    for y in 0..h.height {
                        f.row((l, t, c.index() as u32), y, &mut sc, &mut bi).expect(&name);
                        assert!(sc.iter().chain(&bi).all(|v| v.is_finite()), "{name}: row {y}");
                    }
                }
            }
        }
        let gain = report["exported_i8"]["mean_db"].as_f64().unwrap() - report["baseline"]["mean_db"].as_f64().unwrap();
        assert!(gain > 1.0, "{name}: the i8 file gains {gain:.2} dB over amplitude discard");
    }
}
