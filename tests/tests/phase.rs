//! The core's counter-based phases as the host reference's `PhaseSource`: the phases the pipeline applies
//! (the phasor table's, 2 pi / 1024 steps) are the ones the reference composites with, and any tile the
//! core generates alone is bit-identical to the same region of the whole plane.

use rph_core::optics::Colour;
use rph_core::phase::{PHASOR_BITS, RandomPhase, index_to_radians, table_entry};
use rph_host::grid::Plane;
use rph_host::reference::PhaseSource;

/// The phase the core's phasor table applies to an index, radians.
fn applied(index: u16) -> f64 {
    index_to_radians(((table_entry(index) as u32) << (16 - PHASOR_BITS)) as u16) as f64
}

#[test]
fn core_phases_feed_the_host_reference_tile_by_tile() {
    let g = RandomPhase::new(2024);
    let source = move |c: Colour, t: u32, l: u32, w: usize, h: usize| {
        Plane::from_fn(w, h, |x, y| applied(g.index(c, t, l, x as u32, y as u32)))
    };
    let whole = source.phase(Colour::Blue, 1, 9, 160, 100);
    assert!(whole.data().iter().all(|&p| (0.0..std::f64::consts::TAU).contains(&p)));
    let mut tile = vec![0u16; 48 * 30];
    g.fill_tile(Colour::Blue, 1, 9, (64, 50), (48, 30), &mut tile).unwrap();
    for y in 0..30 {
        for x in 0..48 {
            assert_eq!(applied(tile[y * 48 + x]).to_bits(), whole[(64 + x, 50 + y)].to_bits());
        }
    }
}
