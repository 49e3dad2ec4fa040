//! Faults end dark: every fault kind the emulator injects, at every write report of every phase of a
//! show (load, start, running, stop), through `sequencer::show_for`, the function `rph show` runs. Each
//! combination must end with every laser off, the controller not left running (unless it was unplugged)
//! and one error of a kind that fits the fault. The table of outcomes is printed for docs/HAL.md:
//! `cargo test -p rph-hal --features std --test faults -- --nocapture`.
#![cfg(feature = "std")]

use rph_hal::board::BOARDS;
use rph_hal::dlpc900::Dlpc900;
use rph_hal::dlpc900::driver::Options;
use rph_hal::dlpc900::plm::PlmConfig;
use rph_hal::laser::Permille;
use rph_hal::laser::mock::MockLasers;
use rph_hal::laser::sequencer::show_for;
use rph_hal::transport::emulator::{Emulator, Fault, FaultTable};
use rph_hal::{Colour, Error, FrameTiming, PhaseSequence, Slm};

struct Frames(usize);

impl PhaseSequence for Frames {
    fn frame_count(&self) -> usize {
        self.0
    }
    fn timing(&self, j: usize) -> FrameTiming {
        FrameTiming { colour: Colour::ALL[j % 3], exposure_us: 900, dark_us: 20 }
    }
    fn level(&self, j: usize, x: u16, y: u16) -> u8 {
        let v = ((j as u64) << 40 ^ (x as u64) << 20 ^ y as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15);
        (v >> 60) as u8
    }
}

/// Each board's layout (controllers, flip) at a small size, so that every write can be tried.
fn boards() -> impl Iterator<Item = (&'static str, PlmConfig)> {
    BOARDS.iter().map(|b| (b.name, PlmConfig { width: 24, height: 6, ..b.plm }))
}

fn driver(cfg: PlmConfig) -> Dlpc900<Emulator, Vec<u32>> {
    let scratch = vec![0u32; Dlpc900::<Emulator, Vec<u32>>::scratch_len(&cfg)];
    Dlpc900::new(Emulator::new(cfg), scratch, cfg, Options::default()).unwrap()
}

const POLLS: usize = 3;
const PHASES: [&str; 4] = ["load", "start", "running", "stop"];

/// Write reports at which each phase begins, and the total, from a clean run.
fn phase_bounds(cfg: PlmConfig, seq: &Frames) -> [u64; 5] {
    let mut d = driver(cfg);
    let mut b = [0u64; 5];
    d.load(seq).unwrap();
    b[1] = d.transport().writes();
    d.start().unwrap();
    b[2] = d.transport().writes();
    for _ in 0..POLLS {
        d.status().unwrap();
    }
    b[3] = d.transport().writes();
    d.stop().unwrap();
    b[4] = d.transport().writes();
    b
}

#[test]
fn every_fault_at_every_write_of_every_phase_ends_dark_with_one_error() {
    let seq = Frames(30); // two 24-bit images (each two halves on the DLP670S board)
    let mut table = FaultTable::new();
    let mut per_phase = Vec::new();
    for ((name, cfg), (fi, &fault)) in boards().flat_map(|b| Fault::ALL.iter().enumerate().map(move |f| (b, f))) {
        let bounds = phase_bounds(cfg, &seq);
        if fi == 0 {
            per_phase.push((name, bounds.windows(2).map(|w| w[1] - w[0]).collect::<Vec<_>>()));
        }
        for (p, _) in PHASES.iter().enumerate() {
            for n in bounds[p]..bounds[p + 1] {
                let mut d = driver(cfg);
                let mut lasers = MockLasers::new();
                d.transport().inject(n, fault);
                let r = show_for(&mut d, &mut lasers, &seq, [Permille(400); 3], POLLS, |_| {});
                assert!(lasers.all_dark(), "{} at write {n} ({}): lasers not dark", fault.name(), PHASES[p]);
                let emu = d.transport();
                let unplugged = !emu.is_connected();
                assert!(
                    unplugged || !emu.is_running(),
                    "{} at write {n} ({}): controller left running",
                    fault.name(),
                    PHASES[p]
                );
                let outcome = match &r {
                    Ok(()) => "ok (fault absorbed)".to_string(),
                    Err(e) => {
                        assert!(fault.fits(e.kind()), "{} at write {n} ({}): {e:?}", fault.name(), PHASES[p]);
                        let text = e.to_string();
                        assert!(text.contains("lasers switched off"), "{text}");
                        format!("error: {}{}", e.kind(), if unplugged { ", unplugged" } else { "" })
                    }
                };
                table.record(fi, p, outcome);
            }
        }
    }
    // Disconnect and reconnect are never absorbed: the write they hit fails.
    table.assert_disconnect_never_absorbed();
    let tried = table.tries();
    eprintln!("{tried} combinations; write reports per phase (load, start, running, stop): {per_phase:?}");
    eprint!("{}", table.markdown(&PHASES));
    assert!(tried > 2 * 6 * 4 * 3);
}

/// After each kind of fault in the middle of a load, a retry (after plugging back in where needed)
/// shows the right frames.
#[test]
fn a_retry_after_each_fault_succeeds() {
    let seq = Frames(30);
    for ((_, cfg), fault) in boards().flat_map(|b| Fault::ALL.map(move |f| (b, f))) {
        let bounds = phase_bounds(cfg, &seq);
        let mut d = driver(cfg);
        let mut lasers = MockLasers::new();
        d.transport().inject((bounds[0] + bounds[1]) / 2, fault);
        assert!(show_for(&mut d, &mut lasers, &seq, [Permille(400); 3], POLLS, |_| {}).is_err(), "{fault:?}");
        if !d.transport().is_connected() {
            d.transport().reconnect();
        }
        d.load(&seq).unwrap();
        d.start().unwrap();
        let shown = d.transport().frames().unwrap();
        assert_eq!(shown.len(), 30);
        for (j, f) in shown.iter().enumerate() {
            for y in 0..cfg.height {
                for x in 0..cfg.width {
                    assert_eq!(f.levels[y as usize * cfg.width as usize + x as usize], seq.level(j, x, y));
                }
            }
        }
    }
}
