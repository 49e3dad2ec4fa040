//! Compositing tests: occlusion is exact, transparent layers only propagate, one layer is one ASM hop.

use num_complex::Complex64;
use rph_core::optics::{Colour, Optics, OpticsParams};

use super::*;
use crate::grid::{Grid, Plane};
use crate::mpi::{Mpi, MpiLayer, OpticsMismatch};
use crate::reference::lae::Lae;
use crate::reference::phases::CorePhases;
use crate::reference::test_util::{random_plane, rel_l2};

const W: usize = 24;
const H: usize = 16;

/// 24 x 16 px, 3 layers at 0 / 3 / 6 D placed 1.0 / 1.25 / 1.5 mm from the SLM.
fn optics(layers: u32) -> Optics {
    let single = layers == 1;
    OpticsParams {
        width: W as u32,
        height: H as u32,
        layers: Some(layers),
        diopter_max: if single { 0.0 } else { 6.0 },
        far_layer_m: 1e-3,
        near_layer_m: if single { 1e-3 } else { 1.5e-3 },
        ..Default::default()
    }
    .validate()
    .unwrap()
}

/// What every compositing test starts from: the optics of `layers` layers, a propagator and the core's
/// phases of `seed`.
fn rig(layers: u32, seed: u64) -> (Optics, AsmPropagator, CorePhases) {
    (optics(layers), AsmPropagator::new(), CorePhases::new(seed))
}

fn to_f32(p: &Plane) -> Grid<f32> {
    p.map(|&v| v as f32)
}

/// A layer with random colour and the given alpha plane.
fn layer(seed: u64, alpha: Grid<f32>) -> MpiLayer {
    let colour = [0, 1, 2].map(|c| to_f32(&random_plane(W, H, seed * 3 + c)));
    MpiLayer { colour, alpha }
}

fn random_alpha(seed: u64) -> Grid<f32> {
    to_f32(&random_plane(W, H, 1000 + seed))
}

fn mpi(optics: &Optics, layers: Vec<MpiLayer>) -> Mpi {
    Mpi::new(optics.layers().map(|l| l.diopter).collect(), layers).unwrap()
}

/// The field E of one layer, as composite() builds it without an LAE.
fn layer_field(src: &MpiLayer, colour: Colour, phases: &CorePhases, layer: u32) -> Field {
    let phi = phases.phase(colour, 0, layer, W, H);
    Field::from_fn(W, H, |x, y| {
        Complex64::from_polar(f64::from(src.colour[colour.index()][(x, y)]).sqrt(), phi[(x, y)])
    })
}

#[test]
fn an_opaque_layer_hides_everything_behind_it_exactly() {
    // U (1 - 1) + E 1 = E exactly for finite U: whatever lies behind an opaque layer cannot change a bit.
    let (o, prop, phases) = rig(3, 1);
    let opaque = Grid::new(W, H, 1.0f32);
    let front = layer(3, random_alpha(3));
    let a = mpi(&o, vec![layer(1, random_alpha(1)), layer(2, opaque.clone()), front.clone()]);
    let b = mpi(&o, vec![layer(9, random_alpha(9)), layer(2, opaque.clone()), front]);
    let opts = CompositeOptions::default();
    for c in Colour::ALL {
        let va = composite(&prop, &a, &o, c, 0, &phases, None, &opts).unwrap();
        let vb = composite(&prop, &b, &o, c, 0, &phases, None, &opts).unwrap();
        assert_eq!(va, vb, "{c:?}");
    }
    // Opaque last layer: the SLM field is the long hop of that layer's own field, bit for bit.
    let last = layer(5, opaque);
    let m = mpi(&o, vec![layer(1, random_alpha(1)), layer(2, random_alpha(2)), last.clone()]);
    let v = composite(&prop, &m, &o, Colour::Green, 0, &phases, None, &opts).unwrap();
    let e = layer_field(&last, Colour::Green, &phases, 2);
    let direct = prop.propagate(&e, &o, Colour::Green, -1.5e-3, &AsmOptions::default()).unwrap();
    assert_eq!(v, direct);
}

#[test]
fn transparent_layers_only_propagate() {
    // Layers 1 and 2 have colour but alpha = 0: U (1 - 0) + E 0 = U, so the result is the plain chain of
    // hops (bit for bit), and periodic hops compose: H(g1) H(g2) H(-z2) = H(-z0) inside the band (no band
    // limit binds at <= 1.5 mm on this 0.26 mm window: 130 c/mm > Nyquist 46 c/mm), equal up to the
    // rounding of the summed phases (k z ~ 1.4e4 rad: ~1e-12 rad) and four extra FFTs (~1e-15).
    // Tolerance 1e-10.
    let (o, prop, phases) = rig(3, 2);
    let zero = Grid::new(W, H, 0.0f32);
    let back = layer(1, random_alpha(1));
    let m = mpi(&o, vec![back.clone(), layer(2, zero.clone()), layer(3, zero)]);
    for opts in [CompositeOptions::default(), CompositeOptions::periodic()] {
        let v = composite(&prop, &m, &o, Colour::Red, 0, &phases, None, &opts).unwrap();
        let e = layer_field(&back, Colour::Red, &phases, 0);
        let a = back.alpha.map(|&a| f64::from(a));
        let e = Field::from_fn(W, H, |x, y| e[(x, y)] * a[(x, y)]);
        let mut chain = e.clone();
        for gap in [0.25e-3, 0.25e-3] {
            chain = prop.propagate(&chain, &o, Colour::Red, gap, &opts.gap).unwrap();
        }
        chain = prop.propagate(&chain, &o, Colour::Red, -1.5e-3, &opts.long_hop).unwrap();
        assert_eq!(v, chain);
        if opts == CompositeOptions::periodic() {
            let one_hop = prop.propagate(&e, &o, Colour::Red, -1e-3, &AsmOptions::periodic()).unwrap();
            let err = rel_l2(&v, &one_hop);
            assert!(err < 1e-10, "{err}");
        }
    }
}

#[test]
fn a_one_layer_mpi_is_one_asm_hop_of_its_own_field() {
    let (o, prop, phases) = rig(1, 3);
    let src = layer(4, Grid::new(W, H, 1.0f32));
    let m = mpi(&o, vec![src.clone()]);
    let v = composite(&prop, &m, &o, Colour::Blue, 0, &phases, None, &CompositeOptions::default()).unwrap();
    let e = layer_field(&src, Colour::Blue, &phases, 0);
    assert_eq!(v, prop.propagate(&e, &o, Colour::Blue, -1e-3, &AsmOptions::default()).unwrap());
}

#[test]
fn lae_scale_and_bias_enter_linearly() {
    // s = 2, b = 0 doubles every E, and every later operation is linear with power-of-two scaling exact in
    // binary floating point: the result is exactly twice the identity's.
    let (o, prop, phases) = rig(3, 4);
    let m = mpi(&o, (0..3).map(|l| layer(l, random_alpha(l))).collect());
    let opts = CompositeOptions::default();
    let plain = composite(&prop, &m, &o, Colour::Green, 0, &phases, None, &opts).unwrap();
    let n = 3 * 2 * 3;
    let lae = Lae::new(3, 2, vec![Plane::new(W, H, 2.0); n], vec![Plane::new(W, H, 0.0); n]).unwrap();
    let doubled = composite(&prop, &m, &o, Colour::Green, 1, &phases, Some(&lae), &opts).unwrap();
    // Frame 1 of the phases differs from frame 0; compare against the identity LAE at frame 1.
    let id = Lae::identity(3, 2, W, H);
    let plain1 = composite(&prop, &m, &o, Colour::Green, 1, &phases, Some(&id), &opts).unwrap();
    assert_eq!(doubled, plain1.map(|v| v * 2.0));
    assert_ne!(plain, plain1, "phases differ per frame");
}

#[test]
fn an_empty_mpi_gives_a_dark_slm() {
    let o = optics(3);
    let zero = Grid::new(W, H, 0.0f32);
    let m = mpi(&o, (0..3).map(|l| layer(l, zero.clone())).collect());
    let v = composite(
        &AsmPropagator::new(),
        &m,
        &o,
        Colour::Red,
        0,
        &CorePhases::new(0),
        None,
        &CompositeOptions::default(),
    );
    assert!(v.unwrap().data().iter().all(|v| v.norm() == 0.0));
}

#[test]
fn mismatched_inputs_are_errors() {
    let (o, prop, phases) = rig(3, 0);
    let opts = CompositeOptions::default();
    let m = mpi(&o, (0..3).map(|l| layer(l, random_alpha(l))).collect());
    // Layer count.
    let m1 = mpi(&optics(1), vec![layer(0, random_alpha(0))]);
    assert!(matches!(
        composite(&prop, &m1, &o, Colour::Red, 0, &phases, None, &opts),
        Err(ReferenceError::Mismatch(OpticsMismatch::LayerCount { .. }))
    ));
    // Shape.
    let small = OpticsParams { width: 8, ..*o.params() }.validate().unwrap();
    assert!(matches!(
        composite(&prop, &m, &small, Colour::Red, 0, &phases, None, &opts),
        Err(ReferenceError::Mismatch(OpticsMismatch::Resolution { .. }))
    ));
    // Diopters.
    let shifted = Mpi::new(vec![0.0, 3.5, 6.0], m.layers().to_vec()).unwrap();
    assert!(matches!(
        composite(&prop, &shifted, &o, Colour::Red, 0, &phases, None, &opts),
        Err(ReferenceError::Mismatch(OpticsMismatch::Diopter { .. }))
    ));
    // LAE frames and shape.
    let lae = Lae::identity(3, 1, W, H);
    assert!(composite(&prop, &m, &o, Colour::Red, 1, &phases, Some(&lae), &opts).is_err());
    let lae = Lae::identity(3, 1, W, H + 1);
    assert!(composite(&prop, &m, &o, Colour::Red, 0, &phases, Some(&lae), &opts).is_err());
    // A phase source of the wrong shape, or with NaN.
    let bad = |_: Colour, _: u32, _: u32, w: usize, h: usize| Plane::new(w + 1, h, 0.0);
    assert!(matches!(composite(&prop, &m, &o, Colour::Red, 0, &bad, None, &opts), Err(ReferenceError::Shape { .. })));
    let nan = |_: Colour, _: u32, _: u32, w: usize, h: usize| Plane::new(w, h, f64::NAN);
    assert!(composite(&prop, &m, &o, Colour::Red, 0, &nan, None, &opts).is_err());
    assert!(composite_colours(&prop, &m, &o, 0, &phases, None, &opts).is_ok());
}
