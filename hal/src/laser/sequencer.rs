//! Ties lasers to SLM frames.
//!
//! With a DLPC900 the per-frame timing is done in hardware: each LUT entry selects the LED
//! output of its colour (see [`crate::dlpc900::Dlpc900::lut_entry`]) and the LED enables or
//! TRIG_OUT gate the lasers. Software only arms the lasers, sets their power, starts the SLM and
//! makes sure that any failure leaves every laser off: [`show`].
//! For tests and mocks, [`step`] drives lasers frame by frame in software.

use super::{Laser, Permille};
use crate::error::{Error, ErrorKind};
use crate::slm::{Colour, PhaseSequence, Slm, SlmStatus};

/// Why a show failed.
#[derive(Debug)]
pub enum ShowError<SE, LE> {
    /// The SLM failed.
    Slm(SE),
    /// A laser failed.
    Laser(LE),
    /// The sequence uses a colour that no laser channel lights.
    NoLaserFor(Colour),
    /// While showing, the SLM said it was not running (it was reset or stopped by something else).
    NotRunning(SlmStatus),
}

impl<SE: Error, LE: Error> Error for ShowError<SE, LE> {
    fn kind(&self) -> ErrorKind {
        match self {
            ShowError::Slm(e) => e.kind(),
            ShowError::Laser(e) => e.kind(),
            ShowError::NoLaserFor(_) => ErrorKind::InvalidArgument,
            ShowError::NotRunning(_) => ErrorKind::InvalidState,
        }
    }
}

impl<SE: core::fmt::Display, LE: core::fmt::Display> core::fmt::Display for ShowError<SE, LE> {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            ShowError::Slm(e) => write!(f, "SLM: {e} (lasers switched off)"),
            ShowError::Laser(e) => write!(f, "laser: {e} (lasers switched off)"),
            ShowError::NoLaserFor(c) => write!(f, "no laser lights {c:?}, which the sequence uses"),
            ShowError::NotRunning(st) => write!(f, "the SLM stopped showing (status {st:?}; lasers switched off)"),
        }
    }
}

fn colours_used<S: PhaseSequence + ?Sized>(seq: &S) -> [bool; 3] {
    let mut used = [false; 3];
    for j in 0..seq.frame_count() {
        used[seq.timing(j).colour.index()] = true;
    }
    used
}

/// Lasers off, load `seq`, arm and power the lasers of the colours it uses, start. On any error
/// the SLM is stopped and every laser is switched off (power 0, then disable) before returning.
pub fn show<S, L, Q>(
    slm: &mut S,
    lasers: &mut L,
    seq: &Q,
    power: [Permille; 3],
) -> Result<(), ShowError<S::Error, L::Error>>
where
    S: Slm,
    L: Laser,
    Q: PhaseSequence,
{
    let r = (|| {
        lasers.all_off().map_err(ShowError::Laser)?;
        let used = colours_used(seq);
        for c in Colour::ALL {
            if used[c.index()] && lasers.channel_of(c).is_none() {
                return Err(ShowError::NoLaserFor(c));
            }
        }
        slm.load(seq).map_err(ShowError::Slm)?;
        for c in Colour::ALL {
            if let (true, Some(ch)) = (used[c.index()], lasers.channel_of(c)) {
                lasers.arm(ch).map_err(ShowError::Laser)?;
                lasers.emit(ch, power[c.index()]).map_err(ShowError::Laser)?;
            }
        }
        slm.start().map_err(ShowError::Slm)
    })();
    if r.is_err() {
        stop_slm(slm).ok();
        let _ = lasers.all_off();
    }
    r
}

/// Stop the SLM; if that fails, once more (a driver recovers from a lost report or reply on the next call).
fn stop_slm<S: Slm>(slm: &mut S) -> Result<(), S::Error> {
    slm.stop().or_else(|_| slm.stop())
}

/// Stop the SLM (tried twice), then every laser off (always, whatever the SLM did). The first error is
/// returned.
pub fn stop_show<S: Slm, L: Laser>(slm: &mut S, lasers: &mut L) -> Result<(), ShowError<S::Error, L::Error>> {
    let a = stop_slm(slm).map_err(ShowError::Slm);
    let b = lasers.all_off().map_err(ShowError::Laser);
    a.and(b)
}

/// While a sequence is shown: `polls` times, run `between(i)` (a sleep on hardware) and read the SLM's
/// status. On an error, or a status that is not running, stop the SLM and switch every laser off before
/// returning the error (`ShowError::Slm`, or `ShowError::NotRunning` with the status seen).
pub fn watch<S: Slm, L: Laser>(
    slm: &mut S,
    lasers: &mut L,
    polls: usize,
    mut between: impl FnMut(usize),
) -> Result<(), ShowError<S::Error, L::Error>> {
    for i in 0..polls {
        between(i);
        let r = match slm.status() {
            Ok(SlmStatus::Running { .. }) => Ok(()),
            Ok(other) => Err(ShowError::NotRunning(other)),
            Err(e) => Err(ShowError::Slm(e)),
        };
        if r.is_err() {
            stop_slm(slm).ok();
            let _ = lasers.all_off();
            return r;
        }
    }
    Ok(())
}

/// The whole life of a show, as `rph show` runs it: [`show`] (load, arm, start), [`watch`] for `polls`
/// status reads, [`stop_show`]. Every path ends with every laser off; the first error is the one
/// returned (later ones, from the clean-up, are dropped).
pub fn show_for<S, L, Q>(
    slm: &mut S,
    lasers: &mut L,
    seq: &Q,
    power: [Permille; 3],
    polls: usize,
    between: impl FnMut(usize),
) -> Result<(), ShowError<S::Error, L::Error>>
where
    S: Slm,
    L: Laser,
    Q: PhaseSequence,
{
    let r = show(slm, lasers, seq, power).and_then(|()| watch(slm, lasers, polls, between));
    let stopped = stop_show(slm, lasers);
    r.and(stopped)
}

/// Software sequencing (mocks): for each frame, only the laser of its colour emits, at `power`,
/// then `on_frame(j)` runs (e.g. to advance a mock SLM). Ends, on success or error, with all off.
pub fn step<L, Q, E>(
    lasers: &mut L,
    seq: &Q,
    power: [Permille; 3],
    mut on_frame: impl FnMut(usize) -> Result<(), E>,
) -> Result<(), ShowError<E, L::Error>>
where
    L: Laser,
    Q: PhaseSequence,
{
    let r = (|| {
        for j in 0..seq.frame_count() {
            let c = seq.timing(j).colour;
            let ch = lasers.channel_of(c).ok_or(ShowError::NoLaserFor(c))?;
            for other in 0..lasers.channels().len() {
                if other != ch {
                    lasers.off(other).map_err(ShowError::Laser)?;
                }
            }
            if lasers.state(ch) == super::LaserState::Off {
                lasers.arm(ch).map_err(ShowError::Laser)?;
            }
            lasers.emit(ch, power[c.index()]).map_err(ShowError::Laser)?;
            on_frame(j).map_err(ShowError::Slm)?;
        }
        Ok(())
    })();
    let off = lasers.all_off().map_err(ShowError::Laser);
    r.and(off)
}

#[cfg(all(test, feature = "std"))]
mod tests {
    use super::*;
    use crate::dlpc900::commands::{Leds, LutEntry};
    use crate::dlpc900::driver::{Dlpc900, Options};
    use crate::dlpc900::plm::PlmConfig;
    use crate::laser::LaserState;
    use crate::mock::{LaserEvent, MockLasers, MockSlm};
    use crate::slm::{FrameTiming, Geometry};
    use crate::transport::emulator::Emulator;
    use std::vec::Vec;

    /// T frames per colour, interleaved R, G, B.
    struct Interleaved(usize);
    impl PhaseSequence for Interleaved {
        fn frame_count(&self) -> usize {
            3 * self.0
        }
        fn timing(&self, j: usize) -> FrameTiming {
            FrameTiming { colour: Colour::ALL[j % 3], exposure_us: 700 + j as u32, dark_us: 30 }
        }
        fn level(&self, j: usize, x: u16, y: u16) -> u8 {
            ((j + x as usize + 2 * y as usize) % 16) as u8
        }
    }

    /// Frames × colours → LUT: LED select per colour, exposure, dark time, image/bit position,
    /// trigger out 2 on every entry, TRIG_IN wait only on the first when asked.
    #[test]
    fn lut_from_frames_and_colours() {
        let cfg = PlmConfig { width: 4, height: 2, ..PlmConfig::P67 };
        let opts = Options { wait_for_trigger: true, ..Options::default() };
        let d = Dlpc900::new(Emulator::new(cfg), std::vec![0u32; 16], cfg, opts).unwrap();
        let seq = Interleaved(24);
        let e: Vec<LutEntry> = (0..72).map(|j| d.lut_entry(&seq, j)).collect();
        assert_eq!((e[0].leds, e[1].leds, e[2].leds), (Leds::RED, Leds::GREEN, Leds::BLUE));
        assert_eq!((e[25].image_index, e[25].bit_position), (1, 1));
        assert_eq!((e[71].image_index, e[71].bit_position, e[71].exposure_us, e[71].dark_us), (2, 23, 771, 30));
        assert!(e.iter().all(|x| x.trigger_out_2 && x.bit_depth == 1 && x.clear_after && x.is_valid()));
        assert!(e[0].wait_for_trigger && !e[1].wait_for_trigger);
        // Entry 1 in bytes: index 1, 701 µs, green 1-bit clear, 30 µs dark, trig out 2, image 0 bit 1.
        assert_eq!(e[1].to_bytes(), [0x01, 0x00, 0xBD, 0x02, 0x00, 0x21, 0x1E, 0x00, 0x00, 0x01, 0x00, 0x08]);
    }

    /// Mock lasers in step with a mock SLM: at each frame only the laser of its colour emits.
    #[test]
    fn software_steps_keep_one_laser_on_per_frame() {
        let mut slm = MockSlm::new(Geometry { width: 3, height: 2, pitch_nm: 10_800 });
        let mut lasers = MockLasers::new();
        let seq = Interleaved(2);
        show(&mut slm, &mut lasers, &seq, [Permille(100), Permille(200), Permille(300)]).unwrap();
        assert_eq!(slm.frames.len(), 6);
        assert_eq!(slm.frames[4], std::vec![4, 5, 6, 6, 7, 8]);
        lasers.all_off().unwrap();
        lasers.log.clear();
        let power = [Permille(100), Permille(200), Permille(300)];
        let mut seen = Vec::new();
        step(&mut lasers, &seq, power, |j| {
            seen.push(j);
            slm.advance(j)
        })
        .unwrap();
        assert_eq!(seen, [0, 1, 2, 3, 4, 5]);
        assert!(lasers.all_dark());
        let emits: Vec<usize> =
            lasers.log.iter().filter_map(|e| if let LaserEvent::Emit(ch, _) = e { Some(*ch) } else { None }).collect();
        assert_eq!(emits, [0, 1, 2, 0, 1, 2]);
        // Every emit of a channel comes after the other channels were switched off.
        let mut on = [false; 3];
        for e in &lasers.log {
            match *e {
                LaserEvent::Emit(ch, p) => {
                    assert_eq!(p, power[ch]);
                    on[ch] = true;
                    assert_eq!(on.iter().filter(|&&b| b).count(), 1);
                }
                LaserEvent::Off(ch) => on[ch] = false,
                LaserEvent::Arm(_) => {}
            }
        }
        // An SLM failure in the middle leaves everything off.
        slm.fail_next = Some(crate::ErrorKind::Timeout);
        let e = step(&mut lasers, &seq, power, |j| slm.advance(j)).unwrap_err();
        assert_eq!(e.kind(), crate::ErrorKind::Timeout);
        assert!(lasers.all_dark());
        assert_eq!(lasers.state(0), LaserState::Off);
        // A missing laser colour is refused before anything emits.
        let only_blue =
            crate::slm::from_fn(1, |_| FrameTiming { colour: Colour::Blue, exposure_us: 1, dark_us: 0 }, |_, _, _| 0);
        let mut slm2 = MockSlm::new(Geometry { width: 1, height: 1, pitch_nm: 1 });
        slm2.fail_next = Some(crate::ErrorKind::Device);
        assert_eq!(show(&mut slm2, &mut lasers, &only_blue, power).unwrap_err().kind(), crate::ErrorKind::Device);
        assert!(lasers.all_dark());
    }
}
