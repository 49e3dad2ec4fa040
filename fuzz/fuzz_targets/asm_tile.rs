//! The long ASM hop (full frame and overlap-save tiles) on small arbitrary fields and geometries.
//!
//! Checks: no panic; refusals are `LongHopError` values; output finite for finite input; the full-frame hop
//! never adds energy (|H| <= 1 on the padded grid, so the cropped output has at most the input's energy);
//! a precomputed transfer table gives the same result as on-the-fly evaluation.
#![no_main]
use arbitrary::Arbitrary;
use libfuzzer_sys::fuzz_target;
use num_complex::Complex32;
use rph_core::longhop::{FftSize, FullFrame, HopWork, LongHopError, Tiled, Transfer};
use rph_core::optics::{Colour, OpticsParams};

#[derive(Arbitrary, Debug)]
enum Distance {
    /// -0.2 m .. 0.2 m in 1/32767 steps.
    Mapped(i16),
    Raw(f64),
}

#[derive(Arbitrary, Debug)]
enum Taper {
    Mapped(u8),
    Raw(f64),
}

#[derive(Arbitrary, Debug)]
struct Input {
    width: u8,
    height: u8,
    pitch: u8,
    wavelength: u8,
    colour: u8,
    distance: Distance,
    taper: Taper,
    tile: u8,
    halo: u8,
    tolerance: u8,
    tiled: bool,
    explicit_halo: bool,
    use_table: bool,
    field: Vec<(i16, i16)>,
}

fn finite(v: &[Complex32]) -> bool {
    v.iter().all(|c| c.re.is_finite() && c.im.is_finite())
}

fn energy(v: &[Complex32]) -> f64 {
    v.iter().map(|c| c.norm_sqr() as f64).sum()
}

fn zeros(n: usize) -> Vec<Complex32> {
    vec![Complex32::new(0.0, 0.0); n]
}

/// The plan, or `None` for a refused one (whose error must still format).
fn planned<P>(plan: Result<P, LongHopError>) -> Option<P> {
    plan.map_err(|e| format!("{e}")).ok()
}

/// The plan's transfer table (`len` samples), checked finite and passive (|H| <= 1 up to f32 rounding).
fn checked_table(transfer: &Transfer, len: usize) -> Vec<Complex32> {
    let mut table = zeros(len);
    transfer.fill(&mut table).unwrap();
    assert!(finite(&table) && table.iter().all(|h| h.norm() <= 1.0 + 1e-5));
    table
}

/// A run given a buffer of the wrong length must say so, not panic or write.
fn assert_length_error(run: Result<(), LongHopError>) {
    assert!(matches!(run, Err(LongHopError::BufferLength { .. })), "{run:?}");
}

fuzz_target!(|inp: Input| {
    let params = OpticsParams {
        width: inp.width as u32 % 48 + 1,
        height: inp.height as u32 % 48 + 1,
        pitch_m: 1e-6 + inp.pitch as f64 * 0.1e-6,
        wavelengths_m: [400e-9 + inp.wavelength as f64 * 1e-9, 520e-9, 450e-9],
        ..OpticsParams::default()
    };
    let Ok(optics) = params.validate() else { return };
    let colour = Colour::ALL[inp.colour as usize % 3];
    let z = match inp.distance {
        Distance::Mapped(v) => v as f64 / 32767.0 * 0.2,
        Distance::Raw(v) => v,
    };
    let taper = match inp.taper {
        Taper::Mapped(v) => v as f64 / 255.0,
        Taper::Raw(v) => v,
    };
    let n = (optics.width() * optics.height()) as usize;
    let pick = |i: usize| inp.field.get(i % inp.field.len().max(1)).copied().unwrap_or((0, 0));
    let input: Vec<Complex32> = (0..n)
        .map(|i| {
            let (a, b) = pick(i);
            Complex32::new(a as f32 / 4096.0, b as f32 / 4096.0)
        })
        .collect();
    let mut output = vec![Complex32::new(f32::NAN, 0.0); n];

    if inp.tiled {
        let size = FftSize::ALL[inp.tile as usize % 4]; // 16..=128
        let tol = [1e-2, 1e-3, 1e-4, 0.5, 0.0][inp.tolerance as usize % 5];
        let plan = if inp.explicit_halo {
            Tiled::with_halo(&optics, colour, z, taper, size, inp.halo as usize)
        } else {
            Tiled::with_distance(&optics, colour, z, taper, tol, size)
        };
        let Some(plan) = planned(plan) else { return };
        assert!(plan.block() >= 1 && plan.block() + 2 * plan.halo() == plan.tile());
        let (tx, ty) = plan.tiles();
        if tx * ty * plan.tile_len() > 1 << 20 {
            return;
        }
        let (mut buf, mut col) = (zeros(plan.tile_len()), zeros(plan.tile()));
        let table = checked_table(plan.transfer(), plan.tile_len());
        plan.run(&input, &mut output, HopWork::new(&mut buf, &mut col)).unwrap();
        assert!(finite(&output), "tiled output not finite");
        if inp.use_table {
            let mut out2 = zeros(n);
            plan.run(&input, &mut out2, HopWork::new(&mut buf, &mut col).with_table(Some(&table))).unwrap();
            for (a, b) in output.iter().zip(&out2) {
                assert!((a - b).norm() <= 1e-4 * (1.0 + a.norm()), "table vs on-the-fly: {a} {b}");
            }
            assert_length_error(plan.run(
                &input,
                &mut out2,
                HopWork::new(&mut buf, &mut col).with_table(Some(&table[1..])),
            ));
        }
        assert_length_error(plan.run(&input[1..], &mut output, HopWork::new(&mut buf, &mut col)));
        assert_length_error(plan.run(&input, &mut output, HopWork::new(&mut buf[1..], &mut col)));
    } else {
        let Some(plan) = planned(FullFrame::with_distance(&optics, colour, z, taper)) else { return };
        let (gw, gh) = plan.grid();
        assert!(gw >= optics.width() as usize && gh >= optics.height() as usize);
        if plan.work_len() > 1 << 18 {
            return;
        }
        let (mut work, mut col) = (zeros(plan.work_len()), zeros(plan.column_len()));
        let table = checked_table(plan.transfer(), plan.work_len());
        let fft = plan.microfft().unwrap();
        plan.run(
            &fft,
            &input,
            &mut output,
            HopWork::new(&mut work, &mut col).with_table(inp.use_table.then_some(&table[..])),
        )
        .unwrap();
        assert!(finite(&output), "full-frame output not finite");
        let (ei, eo) = (energy(&input), energy(&output));
        assert!(eo <= ei * (1.0 + 1e-4) + 1e-9, "the hop added energy: {ei} -> {eo}");
        assert_length_error(plan.run(&fft, &input, &mut output[1..], HopWork::new(&mut work, &mut col)));
        assert_length_error(plan.run(&fft, &input, &mut output, HopWork::new(&mut work[1..], &mut col)));
    }
});
