//! The core engine with an LAE: identity, a global scale, and per-layer bias against the same encoder
//! folded into the MPI's amplitude.

use std::sync::Arc;

use num_complex::Complex32;
use rph_core::crsd::F32;
use rph_core::lae::{LaeBinding, LaeHeader, Storage, write};
use rph_core::optics::{Colour, Optics};
use rph_core::phase::Period;

use super::*;
use crate::grid::Grid;
use crate::mpi::MpiLayer;
use crate::scene::{SceneKind, SceneParams};

const SMALL: &str = "[slm]\nwidth = 48\nheight = 32\n[volume]\nlayers = 5\n";

fn setup() -> (Optics, Mpi) {
    let optics = crate::config::optics_from_str(SMALL, "test").unwrap();
    let mpi = SceneKind::Pillars.generate(&SceneParams::for_optics(3, &optics), &optics).unwrap();
    (optics, mpi)
}

/// An LAE over the optics' frame (tiles 16 x 12, so edge tiles are partial) with `f(l, t, c, x, y)`.
pub(crate) fn lae_with(
    optics: &Optics,
    frames: u32,
    storage: Storage,
    f: impl Fn(u32, u32, u32, u32, u32) -> (f32, f32),
) -> LaeData {
    lae_of(optics, frames, storage, None, f)
}

/// [`lae_with`] with a binding (a version 2 file, or with a period a version 3 file of one 16 x 12 cell;
/// `f` is then asked for the cell's pixels only).
fn lae_of(
    optics: &Optics,
    frames: u32,
    storage: Storage,
    binding: Option<LaeBinding>,
    f: impl Fn(u32, u32, u32, u32, u32) -> (f32, f32),
) -> LaeData {
    let h = LaeHeader {
        storage,
        layers: optics.layer_count(),
        frames,
        colours: 3,
        width: optics.width(),
        height: optics.height(),
        tile_width: 16,
        tile_height: 12,
        binding,
        gain_map: None,
    };
    let mut buf = vec![0u8; write::file_len(&h).unwrap()];
    write::start(&h, &mut buf).unwrap();
    for ((l, t, c), (tx, ty)) in h.records() {
        let (x0, y0, w, hh) = h.tile_rect(tx, ty);
        let (s, b): (Vec<f32>, Vec<f32>) =
            (y0..y0 + hh).flat_map(|y| (x0..x0 + w).map(move |x| (x, y))).map(|(x, y)| f(l, t, c, x, y)).unzip();
        write::put_tile(&h, &mut buf, (l, t, c), (tx, ty), &s, &b).unwrap();
    }
    write::finish(&h, &mut buf).unwrap();
    LaeData::from_bytes("test.lae", buf).unwrap()
}

fn options(arithmetic: Arithmetic, lae: Option<LaeData>) -> EngineOptions {
    EngineOptions {
        arithmetic,
        lae: lae.map(Arc::new),
        ..EngineOptions::new(Colour::ALL.to_vec(), 2, 7, Levels::Continuous)
    }
}

fn holograms(mpi: &Mpi, optics: &Optics, o: &EngineOptions) -> (HoloSet, EngineReport) {
    core_holograms(mpi, optics, o, &ProgressBar::hidden()).unwrap()
}

#[test]
fn identity_lae_is_bit_identical_to_no_lae() {
    let (optics, mpi) = setup();
    for arithmetic in [Arithmetic::Fixed, Arithmetic::F32] {
        let lae = lae_with(&optics, 2, Storage::I8, |_, _, _, _, _| (1.0, 0.0));
        let (plain, _) = holograms(&mpi, &optics, &options(arithmetic, None));
        let (with, report) = holograms(&mpi, &optics, &options(arithmetic, Some(lae)));
        for c in Colour::ALL {
            assert_eq!(plain.phases(c), with.phases(c), "{arithmetic:?} {}", c.name());
        }
        assert_eq!(report.lae.as_deref(), Some("test.lae"));
        assert!(with.description().ends_with(", LAE test.lae"), "{}", with.description());
    }
}

fn wrapped(a: f64, b: f64) -> f64 {
    let d = (a - b).rem_euclid(std::f64::consts::TAU);
    d.min(std::f64::consts::TAU - d)
}

/// A global scale s = 2 scales the whole (linear) field, so the phases do not change; in f32 the only
/// difference is rounding. The decoded scale is `1 + 127 * (1 / 127)` in f32 (within one ulp of 2).
#[test]
fn a_global_scale_keeps_the_phases() {
    let (optics, mpi) = setup();
    let lae = lae_with(&optics, 2, Storage::I8, |_, _, _, _, _| (2.0, 0.0));
    let s = lae.file().unwrap().tile(0, 0, 0, 0, 0).unwrap().scale(0, 0);
    assert!((s - 2.0).abs() <= 2.0 * f32::EPSILON, "{s}");
    let (plain, _) = holograms(&mpi, &optics, &options(Arithmetic::F32, None));
    let (with, _) = holograms(&mpi, &optics, &options(Arithmetic::F32, Some(lae)));
    let mut worst = 0.0f64;
    for c in Colour::ALL {
        for (p, q) in plain.phases(c).unwrap().iter().zip(with.phases(c).unwrap()) {
            for (&a, &b) in p.data().iter().zip(q.data()) {
                worst = worst.max(wrapped(a, b));
            }
        }
    }
    assert!(worst <= 1e-4, "largest phase change {worst} rad");
}

/// The MPI with `s * A + b` (the decoded LAE values, frame `t`) folded into its colour: `(s A + b)^2`.
fn folded(mpi: &Mpi, lae: &LaeData, t: u32) -> Mpi {
    let file = lae.file().unwrap();
    let (w, h) = (mpi.width(), mpi.height());
    let (mut s, mut b) = (vec![0.0f32; w], vec![0.0f32; w]);
    let layers = mpi
        .layers()
        .iter()
        .enumerate()
        .map(|(l, layer)| {
            let colour = std::array::from_fn(|c| {
                let mut g = Grid::new(w, h, 0.0f32);
                for y in 0..h {
                    file.row((l as u32, t, c as u32), y as u32, &mut s, &mut b).unwrap();
                    for (x, v) in g.row_mut(y).iter_mut().enumerate() {
                        let a = layer.colour[c].row(y)[x].max(0.0).sqrt() as f64;
                        let e = s[x] as f64 * a + b[x] as f64;
                        assert!(e >= 0.0);
                        *v = (e * e) as f32;
                    }
                }
                g
            });
            MpiLayer { colour, alpha: layer.alpha.clone() }
        })
        .collect();
    Mpi::new(mpi.diopters().to_vec(), layers).unwrap()
}

fn max_norm(v: &[Complex32]) -> f32 {
    v.iter().fold(0.0f32, |m, z| m.max(z.norm()))
}

/// A bias (with s = 0.9, keeping the folded colour <= 1) on one layer and a varying scale on another change the field, and match the same encoder folded
/// into the MPI's amplitude (f32 arithmetic: the only difference is the f32 rounding of the folded colour).
#[test]
fn a_per_layer_lae_matches_the_amplitude_folded_into_the_mpi() {
    let (optics, mpi) = setup();
    let lae = lae_with(&optics, 1, Storage::I16, |l, _, c, x, y| match l {
        2 => (0.9, 0.03 + 0.01 * c as f32 + 0.002 * ((x + y) % 7) as f32),
        4 => (0.6 + 0.01 * (x % 9) as f32 + 0.005 * (y % 5) as f32, 0.0),
        _ => (1.0, 0.0),
    });
    let fold = folded(&mpi, &lae, 0);
    let with = options(Arithmetic::F32, Some(lae.clone()));
    let without = options(Arithmetic::F32, None);
    for colour in Colour::ALL {
        let kernels = gap_kernels(&optics, colour, &with).unwrap();
        let (a, _) = front_field::<F32>(&mpi, &optics, colour, 0, &kernels, &with).unwrap();
        let (b, _) = front_field::<F32>(&fold, &optics, colour, 0, &kernels, &without).unwrap();
        let (plain, _) = front_field::<F32>(&mpi, &optics, colour, 0, &kernels, &without).unwrap();
        let diff = |p: &[Complex32], q: &[Complex32]| {
            p.iter().zip(q).fold(0.0f32, |m, (u, v)| m.max((u - v).norm())) / max_norm(q)
        };
        let folded_err = diff(&a, &b);
        assert!(folded_err <= 1e-6, "{}: LAE vs folded MPI {folded_err}", colour.name());
        let change = diff(&a, &plain);
        assert!(change >= 1e-2, "{}: the LAE changed the field by only {change}", colour.name());
    }
    // Frame 1 is past this LAE's frames.
    let kernels = gap_kernels(&optics, Colour::Green, &with).unwrap();
    let e = front_field::<F32>(&mpi, &optics, Colour::Green, 1, &kernels, &with).unwrap_err();
    assert!(e.to_string().contains("frames = 1"), "{e}");
}

/// The reference's [`crate::reference::lae::Lae`] converted from the file applies the same encoder: the f64
/// reference with it matches the f64 reference on the folded MPI (f32 rounding of the folded colour only).
#[test]
fn the_reference_lae_from_the_file_matches_the_folded_mpi() {
    use crate::reference::asm::AsmPropagator;
    use crate::reference::composite::{CompositeOptions, composite};
    use crate::reference::phases::CorePhases;
    let (optics, mpi) = setup();
    let lae = lae_with(&optics, 1, Storage::I16, |l, _, c, x, _| {
        (0.8, 0.02 + 0.01 * (c + l) as f32 + 0.001 * (x % 11) as f32)
    });
    let reference = lae.to_reference().unwrap();
    let fold = folded(&mpi, &lae, 0);
    let (prop, phases, o) = (AsmPropagator::new(), CorePhases::new(7), CompositeOptions::default());
    for colour in Colour::ALL {
        let a = composite(&prop, &mpi, &optics, colour, 0, &phases, Some(&reference), &o).unwrap();
        let b = composite(&prop, &fold, &optics, colour, 0, &phases, None, &o).unwrap();
        let plain = composite(&prop, &mpi, &optics, colour, 0, &phases, None, &o).unwrap();
        let err = crate::metrics::relative_l2(&a, &b).unwrap();
        assert!(err <= 1e-6, "{}: reference LAE vs folded MPI {err}", colour.name());
        assert!(crate::metrics::relative_l2(&a, &plain).unwrap() >= 1e-2, "{}", colour.name());
    }
}

/// A version 3 file (one 16 x 12 cell, tile-periodic) against a version 1 file that spells the same
/// encoder out over the whole 48 x 36 frame in 16 x 12 tiles: every tile of the latter holds the cell, so
/// its quantisation steps and codes are the cell's, and the two paths (the cell's rows repeated by
/// `LaeFile::row`, against plain tile lookups) must give the same rows and the same holograms bit for bit.
#[test]
fn a_periodic_lae_is_its_cell_spelled_out_over_the_frame() {
    let optics =
        crate::config::optics_from_str("[slm]\nwidth = 48\nheight = 36\n[volume]\nlayers = 5\n", "test").unwrap();
    let mpi = SceneKind::Pillars.generate(&SceneParams::for_optics(3, &optics), &optics).unwrap();
    let period = Period::new(16, 12);
    let cell = |l: u32, t: u32, c: u32, x: u32, y: u32| {
        let k = (l * 5 + t * 3 + c) as f32;
        (0.8 + 0.01 * ((x * 7 + y * 3) % 11) as f32 + 0.01 * k, 0.02 * ((x + 2 * y) % 5) as f32)
    };
    let binding = LaeBinding { seed: 7, optics: 0, period };
    let v3 = lae_of(&optics, 2, Storage::I8, Some(binding), cell);
    let v2 = lae_of(&optics, 2, Storage::I8, None, |l, t, c, x, y| cell(l, t, c, x % 16, y % 12));
    assert_eq!((v3.header().version(), v2.header().version()), (3, 1));
    let bytes = |l: &LaeData| l.header().geometry().unwrap().1;
    assert!(bytes(&v3) * 8 < bytes(&v2), "{} vs {} bytes", bytes(&v3), bytes(&v2));
    let (f3, f2) = (v3.file().unwrap(), v2.file().unwrap());
    let row = |f: &rph_core::lae::LaeFile<'_>, y| {
        let (mut s, mut b) = (vec![0.0f32; 48], vec![0.0f32; 48]);
        f.row((3, 1, 2), y, &mut s, &mut b).unwrap();
        (s, b)
    };
    for y in 0..36 {
        assert_eq!(row(&f3, y), row(&f2, y), "row {y}");
    }
    for arithmetic in [Arithmetic::Fixed, Arithmetic::F32] {
        let run = |lae: &LaeData| {
            let o = EngineOptions { phase_period: period, ..options(arithmetic, Some(lae.clone())) };
            holograms(&mpi, &optics, &o).0
        };
        let (a, b) = (run(&v3), run(&v2));
        for c in Colour::ALL {
            assert_eq!(a.phases(c), b.phases(c), "{arithmetic:?} {}", c.name());
        }
    }
}
