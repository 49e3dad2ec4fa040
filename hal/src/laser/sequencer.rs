//! Ties lasers to SLM frames.
//!
//! With a DLPC900 the per-frame timing is done in hardware: each LUT entry selects the LED
//! output of its colour (see [`crate::dlpc900::Dlpc900::lut_entry`]) and the LED enables or
//! TRIG_OUT gate the lasers. Software only arms the lasers, sets their power, starts the SLM and
//! makes sure that any failure leaves every laser off: [`show`].
//! For tests and mocks, [`step`] drives lasers frame by frame in software.

use super::{Laser, Permille};
use crate::error::{Error, ErrorKind};
use crate::slm::{Colour, PhaseSequence, Slm};

/// Why a show failed.
#[derive(Debug)]
pub enum ShowError<SE, LE> {
    /// The SLM failed.
    Slm(SE),
    /// A laser failed.
    Laser(LE),
    /// The sequence uses a colour that no laser channel lights.
    NoLaserFor(Colour),
}

impl<SE: Error, LE: Error> Error for ShowError<SE, LE> {
    fn kind(&self) -> ErrorKind {
        match self {
            ShowError::Slm(e) => e.kind(),
            ShowError::Laser(e) => e.kind(),
            ShowError::NoLaserFor(_) => ErrorKind::InvalidArgument,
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
        let _ = slm.stop();
        let _ = lasers.all_off();
    }
    r
}

/// Stop the SLM, then every laser off.
pub fn stop_show<S: Slm, L: Laser>(slm: &mut S, lasers: &mut L) -> Result<(), ShowError<S::Error, L::Error>> {
    let a = slm.stop().map_err(ShowError::Slm);
    let b = lasers.all_off().map_err(ShowError::Laser);
    a.and(b)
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
