//! Properties every scene must have, and what each scene is for.

use super::*;
use rph_core::optics::OpticsParams;

fn optics() -> Optics {
    OpticsParams { width: 96, height: 60, ..OpticsParams::default() }.validate().unwrap()
}

fn params(seed: u64) -> SceneParams {
    SceneParams::for_optics(seed, &optics())
}

fn occupied(mpi: &Mpi) -> Vec<usize> {
    (0..mpi.layer_count()).filter(|&i| !mpi.layer(i).is_empty()).collect()
}

#[test]
fn names_parse_and_list() {
    for k in SceneKind::ALL {
        assert_eq!(k.name().parse::<SceneKind>(), Ok(k));
        assert_eq!(k.to_string(), k.name());
        assert!(!k.description().is_empty());
    }
    assert_eq!(SceneKind::names(), ["pillars", "planes", "random", "chart"]);
    let e = "pilars".parse::<SceneKind>().unwrap_err().to_string();
    assert!(e.contains("pilars") && SceneKind::names().iter().all(|n| e.contains(n)), "{e}");
}

#[test]
fn deterministic_valid_and_sized_by_params() {
    let o = optics();
    for k in SceneKind::ALL {
        let a = k.generate(&params(7), &o).unwrap();
        assert_eq!(a, k.generate(&params(7), &o).unwrap(), "{k}");
        assert_eq!((a.width(), a.height(), a.layer_count()), (96, 60, 21));
        let diopters: Vec<f64> = o.layers().map(|l| l.diopter).collect();
        assert_eq!(a.diopters(), diopters.as_slice());
        for l in a.layers() {
            for g in l.colour.iter().chain([&l.alpha]) {
                assert!(g.data().iter().all(|v| (0.0..=1.0).contains(v)), "{k}");
            }
        }
        let small = SceneParams { seed: 7, width: 40, height: 24 };
        let b = k.generate(&small, &o).unwrap();
        assert_eq!((b.width(), b.height()), (40, 24), "{k}");
        assert!(!occupied(&b).is_empty(), "{k}");
    }
}

#[test]
fn seeds_change_every_scene_but_the_chart() {
    let o = optics();
    for k in [SceneKind::Pillars, SceneKind::Planes, SceneKind::Random] {
        assert_ne!(k.generate(&params(1), &o).unwrap(), k.generate(&params(2), &o).unwrap(), "{k}");
    }
    assert_eq!(chart::chart(&params(1), &o), chart::chart(&params(2), &o));
}

#[test]
fn pillars_occlude_in_the_centre_view() {
    let o = optics();
    let p = params(3);
    let mpi = pillars::pillars(&p, &o).unwrap();
    assert!(mpi.layer(0).alpha.data().iter().all(|&a| a == 1.0), "the wall is opaque");
    let layout = pillars::layout(&p, &o);
    let mut layers: Vec<usize> = layout.iter().map(|q| q.layer).collect();
    layers.dedup();
    assert_eq!(layers.len(), 9, "nine distinct, increasing layers: {layers:?}");
    assert!(layers.windows(2).all(|w| w[0] < w[1]) && layers[0] > 0);
    let mut expected = layers.clone();
    expected.insert(0, 0);
    assert_eq!(occupied(&mpi), expected);
    // Each front-row pillar (nearer, higher layer) fully covers pixels where the one behind it is
    // also fully opaque: a viewer on axis sees the front one there, the back one is hidden.
    for col in 0..3 {
        for (back, front) in [(col, col + 3), (col + 3, col + 6)] {
            let (lb, lf) = (mpi.layer(layout[back].layer), mpi.layer(layout[front].layer));
            let hidden = lb.alpha.data().iter().zip(lf.alpha.data()).filter(|&(&b, &f)| b == 1.0 && f == 1.0).count();
            let seen = lb.alpha.data().iter().zip(lf.alpha.data()).filter(|&(&b, &f)| b == 1.0 && f == 0.0).count();
            assert!(hidden > 20 && seen > 20, "pillar {back} behind {front}: {hidden} hidden, {seen} visible");
        }
    }
    // Nine distinct colours: mean colour of each pillar's opaque pixels.
    let means: Vec<[f32; 3]> = layout
        .iter()
        .map(|q| {
            let l = mpi.layer(q.layer);
            let idx: Vec<usize> = (0..l.alpha.len()).filter(|&i| l.alpha.data()[i] == 1.0).collect();
            [0, 1, 2].map(|c| idx.iter().map(|&i| l.colour[c].data()[i]).sum::<f32>() / idx.len() as f32)
        })
        .collect();
    for i in 0..9 {
        for j in 0..i {
            let d: f32 = (0..3).map(|c| (means[i][c] - means[j][c]).abs()).sum();
            assert!(d > 0.02, "pillars {i} and {j} look alike: {:?} {:?}", means[i], means[j]);
        }
    }
}

#[test]
fn planes_partially_cover_their_own_layers() {
    let mpi = planes::planes(&params(5), &optics()).unwrap();
    assert_eq!(occupied(&mpi), [0, 7, 13, 20]);
    for l in [0, 7, 13, 20] {
        let a = mpi.layer(l).alpha.data();
        let full = a.iter().filter(|&&v| v == 1.0).count() as f64 / a.len() as f64;
        assert!((0.15..0.6).contains(&full), "layer {l} covers {full}");
        assert!(a.contains(&0.0));
    }
}

#[test]
fn random_scenes_vary_layers_and_have_soft_edges() {
    let o = optics();
    let mut counts = std::collections::BTreeSet::new();
    for seed in 0..12 {
        let mpi = random::random(&params(seed), &o).unwrap();
        counts.insert(occupied(&mpi).len());
        let fractional = mpi.layers().iter().flat_map(|l| l.alpha.data()).filter(|&&a| a > 0.0 && a < 1.0).count();
        assert!(fractional > 0, "seed {seed}");
    }
    assert!(counts.len() >= 3, "occupied layer counts {counts:?}");
}

#[test]
fn chart_sits_at_far_mid_and_near() {
    let mpi = chart::chart(&SceneParams { seed: 0, width: 300, height: 180 }, &optics()).unwrap();
    assert_eq!(occupied(&mpi), [0, 10, 20]);
    assert_eq!(chart::periods(400.0), [50.0, 25.0, 12.0, 6.0, 3.0]);
    assert_eq!(chart::periods(8.0), [2.0]);
    // White bars on the dark panel: both extremes present on each panel layer.
    for l in [0, 10, 20] {
        let g = &mpi.layer(l).colour[1];
        assert!(g.data().contains(&1.0) && g.data().iter().any(|&v| v < 0.05));
    }
}

#[test]
fn scenes_work_with_few_layers_and_tiny_sizes() {
    let one = OpticsParams { layers: Some(1), diopter_max: 0.0, near_layer_m: 0.095, ..OpticsParams::default() };
    let two = OpticsParams { layers: Some(2), ..OpticsParams::default() };
    for p in [one, two] {
        let o = p.validate().unwrap();
        for k in SceneKind::ALL {
            for (w, h) in [(1, 1), (3, 2), (17, 9)] {
                let mpi = k.generate(&SceneParams { seed: 1, width: w, height: h }, &o).unwrap();
                assert_eq!((mpi.width(), mpi.height(), mpi.layer_count()), (w, h, o.layer_count() as usize));
            }
        }
    }
}

#[test]
fn denser_random_scenes_keep_density_one_exact_and_cover_more() {
    // Density 1 must reproduce the validation distribution draw for draw; density 4 has four times the
    // shapes on the same 21 layers, so summed over seeds it covers clearly more pixel-layers (occlusion
    // between shapes of one layer makes it less than 4x; 1.5x is far below what 4x the shapes give).
    let o = optics();
    let coverage = |m: &Mpi| m.layers().iter().flat_map(|l| l.alpha.data()).filter(|&&a| a > 0.0).count();
    let (mut plain, mut dense) = (0, 0);
    for seed in 0..8 {
        let a = random::random(&params(seed), &o).unwrap();
        assert_eq!(a, random::random_dense(&params(seed), &o, 1.0).unwrap(), "seed {seed}");
        assert_eq!(a, random::random_dense(&params(seed), &o, f64::NAN).unwrap(), "seed {seed}: NaN is 1");
        plain += coverage(&a);
        dense += coverage(&random::random_dense(&params(seed), &o, 4.0).unwrap());
    }
    assert!(dense as f64 > 1.5 * plain as f64, "covered pixel-layers {plain} -> {dense}");
}
