//! Measures the core's f32 long hop at full size (1280 x 800, 100 mm, all three colours) against the
//! host's f64 padded ASM with the same 10 % band-edge taper, and times it. The numbers go into
//! docs/ACCURACY.md ("Long hop").
//!
//! Run: `cargo run --release -p rph-tests --example longhop_full`

use std::time::Instant;

use rph_core::longhop::{Complex32, Fft2, FftSize, FullFrame, HopWork, Tiled};
use rph_core::optics::{Colour, Optics};
use rph_host::engine::fft::RustFft;
use rph_host::reference::{AsmOptions, AsmPropagator, Padding};
use rph_host::test_support::{field_of, rel_l2, speckle};

const TAPER: f64 = 0.1;

fn main() {
    let optics = Optics::default();
    let (w, h) = (optics.width() as usize, optics.height() as usize);
    let z = -optics.long_hop_distance();
    let x = speckle(w * h, 0x5EED);
    let field = field_of(w, h, &x);
    let asm = AsmPropagator::with_cache_limit(0);
    println!("{w} x {h}, z = {:.1} mm, taper {TAPER}, reference: host f64 ASM padded 2x the spread per side", z * 1e3);
    for colour in Colour::ALL {
        let t = Instant::now();
        let options = AsmOptions { padding: Padding::SpreadMultiple(2.0), taper: TAPER, aperture: None };
        let reference = asm.propagate(&field, &optics, colour, z, &options).expect("reference");
        let t_ref = t.elapsed().as_secs_f64();
        let err = |got: &[Complex32]| rel_l2(got, reference.data());

        let full = FullFrame::new(&optics, colour, TAPER).expect("full-frame plan");
        let mut out = vec![Complex32::new(0.0, 0.0); w * h];
        let mut work = vec![Complex32::new(0.0, 0.0); full.work_len()];
        let mut column = vec![Complex32::new(0.0, 0.0); full.column_len()];
        let t = Instant::now();
        full.run(&full.microfft().expect("power-of-two grid"), &x, &mut out, HopWork::new(&mut work, &mut column))
            .expect("full frame");
        let t_full = t.elapsed().as_secs_f64();
        let e_full = err(&out);
        let mut table = vec![Complex32::new(0.0, 0.0); full.work_len()];
        full.transfer().fill(&mut table).expect("table");
        let t = Instant::now();
        full.run(
            &full.microfft().expect("power-of-two grid"),
            &x,
            &mut out,
            HopWork::new(&mut work, &mut column).with_table(Some(&table)),
        )
        .expect("full frame");
        let t_full_table = t.elapsed().as_secs_f64();

        let tiled = Tiled::new(&optics, colour, TAPER, 1e-3, FftSize::N1024).expect("tile plan");
        let mut tile = vec![Complex32::new(0.0, 0.0); tiled.tile_len()];
        let mut column = vec![Complex32::new(0.0, 0.0); tiled.tile()];
        let mut table = vec![Complex32::new(0.0, 0.0); tiled.tile_len()];
        tiled.transfer().fill(&mut table).expect("table");
        let t = Instant::now();
        tiled.run(&x, &mut out, HopWork::new(&mut tile, &mut column).with_table(Some(&table))).expect("tiled");
        let t_tiled = t.elapsed().as_secs_f64();
        let e_tiled = err(&out);
        // The engine's default: the smallest 5-smooth grid of at least (W + pad) x (H + pad), rustfft.
        let mut smooth = |taper: f64| {
            let plan = rph_host::engine::rustfft_long_hop(&optics, colour, taper).expect("5-smooth plan");
            let (gw, gh) = plan.grid();
            let mut planner = rustfft::FftPlanner::new();
            let fft = Fft2 { x: RustFft::new(&mut planner, gw), y: RustFft::new(&mut planner, gh) };
            let mut work = vec![Complex32::new(0.0, 0.0); plan.work_len()];
            let mut column = vec![Complex32::new(0.0, 0.0); plan.column_len()];
            plan.run(&fft, &x, &mut out, HopWork::new(&mut work, &mut column)).expect("5-smooth hop");
            (plan.grid(), out.clone())
        };
        let (grid_s, out_s) = smooth(TAPER);
        let e_smooth = err(&out_s);
        println!("{:>5}: engine 5-smooth grid {grid_s:?} taper {TAPER}: err {e_smooth:.2e}", colour.name());
        if colour == Colour::Green {
            let untapered = AsmOptions { padding: Padding::SpreadMultiple(2.0), taper: 0.0, aperture: None };
            let reference0 = asm.propagate(&field, &optics, colour, z, &untapered).expect("reference");
            let (grid0, out0) = smooth(0.0);
            let (mut num, mut den) = (0.0, 0.0);
            for (g, r) in out0.iter().zip(reference0.data()) {
                num += (g.re as f64 - r.re).powi(2) + (g.im as f64 - r.im).powi(2);
                den += r.norm_sqr();
            }
            println!("{:>5}: engine 5-smooth grid {grid0:?} no taper: err {:.2e}", colour.name(), (num / den).sqrt());
        }
        println!(
            "{:>5}: full {:?} pad {} err {e_full:.2e} {:.0} ms ({:.0} ms with a stored H) | tiled {} halo {} block {} tiles {:?} err {e_tiled:.2e} {:.0} ms (stored H) | f64 reference {:.0} ms",
            colour.name(),
            full.grid(),
            full.pad(),
            t_full * 1e3,
            t_full_table * 1e3,
            tiled.tile(),
            tiled.halo(),
            tiled.block(),
            tiled.tiles(),
            t_tiled * 1e3,
            t_ref * 1e3,
        );
    }
}
