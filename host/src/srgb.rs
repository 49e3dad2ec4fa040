//! The sRGB transfer function (IEC 61966-2-1), in one place: files store sRGB, the optics work in linear
//! intensity, and metrics may be reported in either.

/// Linear intensity -> sRGB-encoded value. Input clamped to [0, 1]; NaN -> 0.
pub fn encode(linear: f64) -> f64 {
    let l = if linear > 0.0 { linear.min(1.0) } else { 0.0 };
    if l <= 0.003_130_8 { 12.92 * l } else { 1.055 * l.powf(1.0 / 2.4) - 0.055 }
}

/// sRGB-encoded value -> linear intensity. Input clamped to [0, 1]; NaN -> 0.
pub fn decode(encoded: f64) -> f64 {
    let v = if encoded > 0.0 { encoded.min(1.0) } else { 0.0 };
    if v <= 0.040_45 { v / 12.92 } else { ((v + 0.055) / 1.055).powf(2.4) }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn known_values_and_clamping() {
        // 1.055 * 0.5^(1/2.4) - 0.055 and ((0.5 + 0.055) / 1.055)^2.4, evaluated in Python (f64).
        assert!((encode(0.5) - 0.735_356_983_052_449_5).abs() < 1e-15);
        assert!((decode(0.5) - 0.214_041_140_482_232_55).abs() < 1e-15);
        assert!((encode(0.001) - 0.012_92).abs() < 1e-17);
        // 1.055 - 0.055 is 1 - 1 ulp in f64.
        assert_eq!((encode(-1.0), encode(f64::NAN)), (0.0, 0.0));
        assert!((encode(2.0) - 1.0).abs() < 1e-15);
        assert_eq!((decode(-1.0), decode(2.0), decode(f64::NAN)), (0.0, 1.0, 0.0));
        for i in 0..=1000 {
            let v = i as f64 / 1000.0;
            assert!((decode(encode(v)) - v).abs() < 1e-12);
        }
    }
}
