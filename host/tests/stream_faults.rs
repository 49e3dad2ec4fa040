//! Faults end dark, for `rph stream --device emulated`: every fault kind the emulator injects, at every
//! write report of each USB phase of a stream (configuring video-pattern mode, running: one status read
//! after each presented frame, stop), through the functions the command runs (`video_pattern_session`,
//! `present_paced`, `present_emulated`). Each combination must end with every laser off, the controller
//! not left running (unless it was unplugged) and one error whose kind fits the fault. The table for
//! docs/HAL.md: `cargo test -p rph-host --test stream_faults -- --nocapture`.

use std::time::Duration;

use rph_hal::board::{BOARDS, Placement};
use rph_hal::dlpc900::Dlpc900;
use rph_hal::dlpc900::driver::Options;
use rph_hal::dlpc900::plm::PlmConfig;
use rph_hal::frames::FrameList;
use rph_hal::laser::Permille;
use rph_hal::mock::MockLasers;
use rph_hal::transport::emulator::{Emulator, Fault, FaultTable, VideoSource};
use rph_hal::{Colour, ErrorKind, FrameTiming};
use rph_host::stream::{
    EmulatedFrame, FrameQueue, PresentCounts, StreamFault, present_emulated, present_paced, video_pattern_session,
};

const FRAMES: usize = 3;
const PHASES: [&str; 3] = ["configure (load/start)", "running", "stop"];

fn timing(j: usize) -> FrameTiming {
    FrameTiming { colour: Colour::ALL[j / 8 % 3], exposure_us: 600, dark_us: 0 }
}

/// 24 phase frames of 20 x 4 levels, different for each stream frame `k`.
fn holo(k: usize) -> FrameList {
    let mut f = FrameList::new(20, 4);
    for j in 0..24 {
        let levels = (0..80).map(|i| ((i * 7 + j * 3 + k * 5) % 16) as u8).collect();
        f.push(timing(j), levels).unwrap();
    }
    f
}

/// Each board's layout at a small size.
fn boards() -> impl Iterator<Item = (&'static str, PlmConfig)> {
    BOARDS.iter().map(|b| (b.name, PlmConfig { width: 24, height: 6, ..b.plm }))
}

fn driver(cfg: PlmConfig) -> Dlpc900<Emulator, Vec<u32>> {
    let mut emu = Emulator::new(cfg);
    emu.set_video_source(Some(VideoSource {
        width: cfg.mirror_width(),
        height: cfg.mirror_height(),
        period_us: 16_666,
    }));
    let scratch = vec![0u32; Dlpc900::<Emulator, Vec<u32>>::scratch_len(&cfg)];
    Dlpc900::new(emu, scratch, cfg, Options::default()).unwrap()
}

/// One stream of `FRAMES` frames, all waiting in the queue before presenting starts (so the presents,
/// and with them the writes, are the same in every run), as `rph stream --device emulated` runs it.
fn stream(
    d: &mut Dlpc900<Emulator, Vec<u32>>,
    lasers: &mut MockLasers,
    cfg: PlmConfig,
) -> Result<PresentCounts, StreamFault> {
    let place = Placement::centred((cfg.width, cfg.height), (20, 4), 0).unwrap();
    let q = FrameQueue::new(FRAMES);
    for k in 0..FRAMES {
        q.push(EmulatedFrame::pack(k, holo(k), cfg, place));
    }
    q.finish();
    let timings: Vec<_> = (0..24).map(timing).collect();
    video_pattern_session(d, lasers, &timings, 16_666, [Permille(400); 3], |d| {
        present_paced(&q, Duration::ZERO, |f: EmulatedFrame| present_emulated(d, place, &f))
    })
}

/// Write reports at which each phase begins, and the total, from a clean run.
fn phase_bounds(cfg: PlmConfig) -> [u64; 4] {
    let mut d = driver(cfg);
    let timings: Vec<_> = (0..24).map(timing).collect();
    d.start_video_pattern(&timings, 16_666).unwrap();
    let b1 = d.transport().writes();
    let mut d = driver(cfg);
    let mut lasers = MockLasers::new();
    let c = stream(&mut d, &mut lasers, cfg).unwrap();
    assert_eq!((c.presented, c.repeats), (FRAMES as u64, 0));
    assert_eq!(d.transport().video_frames(), FRAMES as u64);
    assert!(lasers.all_dark() && !d.transport().is_running());
    let total = d.transport().writes();
    // Running: one status read per frame presented; stop: one write.
    [0, b1, b1 + FRAMES as u64, total]
}

#[test]
fn every_fault_at_every_write_of_a_stream_ends_dark_with_one_error() {
    let mut table = FaultTable::new();
    let mut per_phase = Vec::new();
    for (name, cfg) in boards() {
        let bounds = phase_bounds(cfg);
        per_phase.push((name, bounds.windows(2).map(|w| w[1] - w[0]).collect::<Vec<_>>()));
        assert_eq!(bounds[3] - bounds[2], 1, "{name}: the stop is one write");
        for (fi, &fault) in Fault::ALL.iter().enumerate() {
            for (p, phase) in PHASES.iter().enumerate() {
                for n in bounds[p]..bounds[p + 1] {
                    let mut d = driver(cfg);
                    let mut lasers = MockLasers::new();
                    d.transport().inject(n, fault);
                    let r = stream(&mut d, &mut lasers, cfg);
                    let at = format!("{name}: {} at write {n} ({phase})", fault.name());
                    assert!(lasers.all_dark(), "{at}: lasers not dark");
                    let emu = d.transport();
                    let unplugged = !emu.is_connected();
                    assert!(unplugged || !emu.is_running(), "{at}: controller left running");
                    let outcome = match &r {
                        Ok(c) => {
                            // Absorbed: the whole stream was shown.
                            assert_eq!(c.presented, FRAMES as u64, "{at}");
                            "ok (fault absorbed)".to_string()
                        }
                        Err(e) => {
                            assert!(fault.fits(e.kind), "{at}: {e}");
                            let text = e.to_string();
                            assert!(text.contains("lasers switched off"), "{at}: {text}");
                            assert_eq!(e.stop_failed.is_some(), unplugged, "{at}: {text}");
                            format!("error: {:?}{}", e.kind, if unplugged { ", unplugged" } else { "" })
                        }
                    };
                    table.record(fi, p, outcome);
                }
            }
        }
    }
    // Disconnect is never absorbed: the write it hits fails, and so does everything after it.
    table.assert_disconnect_never_absorbed();
    let tried = table.tries();
    eprintln!("{tried} combinations; write reports per phase (configure, running, stop): {per_phase:?}");
    eprint!("{}", table.markdown(&PHASES));
    let writes: u64 = per_phase.iter().flat_map(|(_, v)| v.iter()).sum();
    assert_eq!(tried as u64, 6 * writes);
    assert!(tried > 6 * 2 * (24 + FRAMES));
}

/// The decoded-equal check can fail: a packed frame that is not the holograms it claims is an error (and
/// the stream still ends dark).
#[test]
fn a_frame_that_decodes_to_other_levels_is_an_error() {
    for (name, cfg) in boards() {
        let place = Placement::centred((cfg.width, cfg.height), (20, 4), 0).unwrap();
        let mut d = driver(cfg);
        let mut lasers = MockLasers::new();
        let timings: Vec<_> = (0..24).map(timing).collect();
        let mut wrong = EmulatedFrame::pack(1, holo(1), cfg, place);
        wrong.holo = holo(2);
        let r = video_pattern_session(&mut d, &mut lasers, &timings, 16_666, [Permille(400); 3], |d| {
            present_emulated(d, place, &EmulatedFrame::pack(0, holo(0), cfg, place))?;
            present_emulated(d, place, &wrong)
        });
        let e = r.unwrap_err();
        assert_eq!(e.kind, ErrorKind::Protocol, "{name}: {e}");
        assert_eq!(
            e.to_string(),
            "presenting frame 1: the emulator decoded different phase frames (24) than were sent (24) (video \
             pattern stopped, lasers switched off)"
        );
        assert_eq!(d.transport().video_frames(), 2);
        assert!(lasers.all_dark() && !d.transport().is_running(), "{name}");
    }
}
