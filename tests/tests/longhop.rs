//! The core's f32 long hop (full frame and overlap-save tiles) against the host's f64 padded ASM with the
//! same band-edge taper, relative L2 <= 1e-3.
//!
//! Grid choice: a 256 x 160 random-phase field at 20 mm on the default 10.8 um pitch, all three colours. A
//! full-size case (1280 x 800 at 100 mm) needs 2048^2 f64 FFTs for the reference and takes tens of seconds
//! in a test build; at 20 mm the spread (25/29/57 px for 450/520/660 nm) is the same fraction of the field
//! as 100 mm is of 1280 px (~0.2), the tiles (256 points, halo = spread + 24 px, block 94-150 px, 2-6
//! tiles) still cut the field in both directions and the tile grid still samples H's chirp without the
//! band limit binding (256 p^2 / (lambda z) = 2.3 at 660 nm). The full-size numbers are in
//! docs/ACCURACY.md ("Long hop"), from `cargo run --release -p rph-tests --example longhop_full`.

use rph_core::longhop::{Complex32, Fft2, FftSize, FullFrame, HopWork, Tiled};
use rph_core::optics::{Colour, Optics, OpticsParams};
use rph_host::engine::fft::{RustFft, smooth_5};
use rph_host::grid::Field;
use rph_host::reference::{AsmOptions, AsmPropagator, Padding};
use rph_host::test_support::{field_of, rel_l2, speckle};

const W: usize = 256;
const H: usize = 160;
const Z: f64 = -20e-3;
const TAPER: f64 = 0.1;

fn optics() -> Optics {
    OpticsParams { width: W as u32, height: H as u32, ..OpticsParams::default() }.validate().unwrap()
}

/// Unit-amplitude random phases (the long hop's input is a random-phase speckle field).
fn input() -> Vec<Complex32> {
    speckle(W * H, 0x5EED)
}

/// The host's f64 reference: padded by 3x the spread (the taper makes the result converge long before).
fn reference(optics: &Optics, colour: Colour, x: &[Complex32]) -> Field {
    let options = AsmOptions { padding: Padding::SpreadMultiple(3.0), taper: TAPER, aperture: None };
    AsmPropagator::with_cache_limit(0).propagate(&field_of(W, H, x), optics, colour, Z, &options).unwrap()
}

#[test]
fn tiled_and_full_frame_match_the_f64_reference() {
    let optics = optics();
    let x = input();
    for colour in Colour::ALL {
        let want = reference(&optics, colour, &x);

        let full = FullFrame::with_distance(&optics, colour, Z, TAPER).unwrap();
        let mut out = vec![Complex32::new(0.0, 0.0); W * H];
        let mut work = vec![Complex32::new(0.0, 0.0); full.work_len()];
        let mut column = vec![Complex32::new(0.0, 0.0); full.column_len()];
        full.run(&full.microfft().unwrap(), &x, &mut out, HopWork::new(&mut work, &mut column)).unwrap();
        let e_full = rel_l2(&out, want.data());

        let tiled = Tiled::with_distance(&optics, colour, Z, TAPER, 1e-3, FftSize::N256).unwrap();
        let mut tile = vec![Complex32::new(0.0, 0.0); tiled.tile_len()];
        let mut column = vec![Complex32::new(0.0, 0.0); tiled.tile()];
        let mut table = vec![Complex32::new(0.0, 0.0); tiled.tile_len()];
        tiled.transfer().fill(&mut table).unwrap();
        tiled.run(&x, &mut out, HopWork::new(&mut tile, &mut column).with_table(Some(&table))).unwrap();
        let e_tiled = rel_l2(&out, want.data());

        // The host's rustfft on the smallest 5-smooth grid (what `rph holo` runs), same bound.
        let (mw, mh) = FullFrame::min_grid(&optics, colour, Z, TAPER).unwrap();
        let grid = (smooth_5(mw).unwrap(), smooth_5(mh).unwrap());
        let mixed = FullFrame::with_grid(&optics, colour, Z, TAPER, grid).unwrap();
        let mut planner = rustfft::FftPlanner::new();
        let fft = Fft2 { x: RustFft::new(&mut planner, grid.0), y: RustFft::new(&mut planner, grid.1) };
        let mut work = vec![Complex32::new(0.0, 0.0); mixed.work_len()];
        let mut column = vec![Complex32::new(0.0, 0.0); mixed.column_len()];
        let mut table = vec![Complex32::new(0.0, 0.0); mixed.work_len()];
        mixed.transfer().fill(&mut table).unwrap();
        mixed.run(&fft, &x, &mut out, HopWork::new(&mut work, &mut column).with_table(Some(&table))).unwrap();
        let e_mixed = rel_l2(&out, want.data());
        println!("{colour:?}: rustfft {grid:?} grid, err {e_mixed:.2e}");
        assert!(e_mixed <= 1e-3, "{colour:?} rustfft full frame: {e_mixed}");

        println!(
            "{colour:?}: full {:?} grid, err {e_full:.2e}; tiled halo {} block {} tiles {:?}, err {e_tiled:.2e}",
            full.grid(),
            tiled.halo(),
            tiled.block(),
            tiled.tiles()
        );
        assert!(e_full <= 1e-3, "{colour:?} full frame: {e_full}");
        assert!(e_tiled <= 1e-3, "{colour:?} tiled: {e_tiled}");
    }
}
