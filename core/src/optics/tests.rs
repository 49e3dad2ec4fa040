use super::*;

fn check_err(p: OpticsParams, field: Field) -> ConfigError {
    match p.validate() {
        Ok(_) => panic!("expected an error on {}", field.name()),
        Err(e) => {
            assert_eq!(e.field, field, "{e}");
            e
        }
    }
}

#[test]
fn defaults_give_21_layers_0_3_d_apart_with_uniform_quarter_mm_gaps() {
    let o = OpticsParams::default().validate().unwrap();
    assert_eq!(o.layer_count(), 21);
    assert!((o.diopter_step() - 0.3).abs() < 1e-15);
    let layers: [Layer; 21] = core::array::from_fn(|i| o.layer(i as u32).unwrap());
    assert_eq!(layers[0].diopter, 0.0);
    assert_eq!(layers[20].diopter, 6.0);
    assert!((layers[0].distance_m - 0.095).abs() < 1e-15);
    assert!((layers[20].distance_m - 0.100).abs() < 1e-15);
    assert_eq!(layers[0].gap_before_m, 0.0);
    for l in &layers[1..] {
        assert!((l.gap_before_m - 0.25e-3).abs() < 1e-15, "gap {} at layer {}", l.gap_before_m, l.index);
    }
    assert!(o.layer(21).is_none());
    assert_eq!(o.layers().count(), 21);
    assert_eq!(Optics::default(), o);
}

#[test]
fn layer_count_follows_ceil_range_over_step_plus_one() {
    // Exact multiples must not gain a layer from f64 rounding: 6 / 0.3 = 20.000000000000004.
    for (step, n) in [(0.31, 21), (0.3, 21), (0.5, 13), (0.29, 22), (6.0, 2), (7.0, 2)] {
        let p = OpticsParams { max_diopter_step: step, ..Default::default() };
        assert_eq!(p.validate().unwrap().layer_count(), n, "step {step}");
    }
    let p = OpticsParams { layers: Some(5), ..Default::default() };
    let o = p.validate().unwrap();
    assert_eq!(o.layer_count(), 5);
    assert!((o.diopter_step() - 1.5).abs() < 1e-15);
}

#[test]
fn thin_lens_gaps_shrink_towards_the_viewer_and_sum_to_the_depth() {
    let o = OpticsParams { eyepiece: EyepieceModel::ThinLens, ..Default::default() }.validate().unwrap();
    let gaps: heapless::Vec<f64, 32> = o.layers().skip(1).map(|l| l.gap_before_m).collect();
    assert_eq!(gaps.len(), 20);
    for w in gaps.windows(2) {
        assert!(w[1] < w[0], "gaps must shrink: {w:?}");
    }
    // The holography notes derive 0.294 mm at the 0 D end and 0.212 mm at the 6 D end (f = 31.5 mm).
    assert!((gaps[0] - 0.294e-3).abs() < 0.5e-6, "{}", gaps[0]);
    assert!((gaps[19] - 0.212e-3).abs() < 0.5e-6, "{}", gaps[19]);
    let total: f64 = gaps.iter().sum();
    assert!((total - 5e-3).abs() < 1e-15);
    assert!((o.focal_length().unwrap() - 31.476e-3).abs() < 1e-5);
}

#[test]
fn diffraction_figures_match_design_section_3() {
    let o = Optics::default();
    // Spread at 100 mm: 193 / 223 / 283 px for 450 / 520 / 660 nm (docs/DESIGN.md section 3, rounded); the padding is its
    // ceiling, so red (283.05 px) pads 284.
    for (c, spread, pad) in [(Colour::Blue, 192.94, 193), (Colour::Green, 222.97, 223), (Colour::Red, 283.05, 284)] {
        assert!((o.spread_px(c, 0.1) - spread).abs() < 0.01, "{c:?}: {}", o.spread_px(c, 0.1));
        assert_eq!(o.long_hop_padding_px(c), pad);
    }
    let theta = o.diffraction_half_angle(Colour::Green);
    assert!((libm::sin(theta) - 520e-9 / 21.6e-6).abs() < 1e-15);
}

#[test]
fn rejects_bad_pitch_and_wavelengths_naming_the_field() {
    let e = check_err(OpticsParams { pitch_m: 0.0, ..Default::default() }, Field::Pitch);
    assert_eq!(e.expected, Expected::Above(0.0));
    check_err(OpticsParams { pitch_m: -1e-6, ..Default::default() }, Field::Pitch);
    check_err(OpticsParams { pitch_m: f64::NAN, ..Default::default() }, Field::Pitch);
    let mut p = OpticsParams::default();
    p.wavelengths_m[1] = 21.6e-6; // exactly 2 x pitch
    let e = check_err(p, Field::Wavelength(Colour::Green));
    assert_eq!(e.expected, Expected::Below(21.6e-6));
    p.wavelengths_m[1] = f64::INFINITY;
    check_err(p, Field::Wavelength(Colour::Green));
    p.wavelengths_m[1] = 0.0;
    check_err(p, Field::Wavelength(Colour::Green));
}

#[test]
fn rejects_bad_distances_layers_and_sizes() {
    check_err(OpticsParams { far_layer_m: -0.001, ..Default::default() }, Field::FarLayerDistance);
    check_err(OpticsParams { far_layer_m: f64::NAN, ..Default::default() }, Field::FarLayerDistance);
    check_err(OpticsParams { near_layer_m: f64::INFINITY, ..Default::default() }, Field::NearLayerDistance);
    check_err(OpticsParams { near_layer_m: 0.095, ..Default::default() }, Field::NearLayerDistance);
    check_err(OpticsParams { layers: Some(0), ..Default::default() }, Field::Layers);
    check_err(OpticsParams { layers: Some(1), ..Default::default() }, Field::Layers);
    check_err(OpticsParams { layers: Some(MAX_LAYERS + 1), ..Default::default() }, Field::Layers);
    check_err(OpticsParams { max_diopter_step: 0.0, ..Default::default() }, Field::MaxDiopterStep);
    check_err(OpticsParams { max_diopter_step: 1e-9, ..Default::default() }, Field::MaxDiopterStep);
    check_err(OpticsParams { diopter_min: -1.0, ..Default::default() }, Field::DiopterMin);
    check_err(OpticsParams { diopter_max: -0.5, diopter_min: 0.0, ..Default::default() }, Field::DiopterMax);
    check_err(OpticsParams { width: 0, ..Default::default() }, Field::Width);
    check_err(OpticsParams { height: MAX_SIDE + 1, ..Default::default() }, Field::Height);
    // 32768 x 32768 x 21 x 3 samples do not index in 32 bits.
    let e = check_err(OpticsParams { width: MAX_SIDE, height: MAX_SIDE, ..Default::default() }, Field::Layers);
    assert_eq!(e.expected, Expected::AtMost(1.0));
    // A wavelength just below 2 x pitch spreads so far that the padded long-hop grid overflows.
    let mut p = OpticsParams::default();
    p.wavelengths_m[2] = 21.6e-6 * (1.0 - 1e-12);
    let e = check_err(p, Field::Wavelength(Colour::Blue));
    // The bound it states is the real one: just below it the grid fits, just above it does not.
    let Expected::Below(lambda_max) = e.expected else { panic!("{e}") };
    p.wavelengths_m[2] = lambda_max * (1.0 - 1e-6);
    assert!(p.validate().is_ok(), "{:?}", p.validate());
    p.wavelengths_m[2] = lambda_max * (1.0 + 1e-6);
    check_err(p, Field::Wavelength(Colour::Blue));
    // Unit mistakes are caught as such, on the field that holds them, not blamed on another.
    check_err(OpticsParams { pitch_m: 1.08e-2, ..Default::default() }, Field::Pitch);
    check_err(OpticsParams { far_layer_m: 1e297, ..Default::default() }, Field::FarLayerDistance);
    check_err(OpticsParams { near_layer_m: 11.0, ..Default::default() }, Field::NearLayerDistance);
}

#[test]
fn single_plane_volume_is_valid() {
    let p = OpticsParams { diopter_max: 0.0, near_layer_m: 0.095, ..Default::default() };
    let o = p.validate().unwrap();
    assert_eq!(o.layer_count(), 1);
    assert_eq!(o.long_hop_distance(), 0.095);
    assert_eq!(o.focal_length(), None);
    check_err(OpticsParams { diopter_max: 0.0, ..Default::default() }, Field::NearLayerDistance);
    check_err(
        OpticsParams { diopter_max: 0.0, layers: Some(3), near_layer_m: 0.095, ..Default::default() },
        Field::DiopterMax,
    );
}

#[test]
fn huge_values_are_printed_in_exponent_form() {
    use core::fmt::Write;
    let e = OpticsParams { pitch_m: 1e294, ..Default::default() }.validate().unwrap_err();
    let mut s: heapless::String<160> = heapless::String::new();
    write!(s, "{e}").unwrap();
    assert!(s.starts_with("slm.pitch_um = 1e300: expected <= 1000 "), "{s}");
}

#[test]
fn error_messages_read_in_user_units() {
    use core::fmt::Write;
    let e = OpticsParams { pitch_m: 0.0, ..Default::default() }.validate().unwrap_err();
    let mut s: heapless::String<160> = heapless::String::new();
    write!(s, "{e}").unwrap();
    assert_eq!(s.as_str(), "slm.pitch_um = 0: expected > 0 (pixels have a positive size)");
    let mut p = OpticsParams::default();
    p.wavelengths_m[0] = 30e-6;
    let mut s: heapless::String<200> = heapless::String::new();
    write!(s, "{}", p.validate().unwrap_err()).unwrap();
    assert!(s.starts_with("light.wavelengths_nm[0] (red) = 30000: expected < 21600"), "{s}");
}
