//! A mock laser set (red, green, blue) that keeps the rules of [`Laser`] and remembers what was
//! asked of it, for tests and the host's `--device mock`. No allocation.

use super::{ChannelInfo, Laser, LaserState, Permille};
use crate::error::ErrorKind;
use crate::slm::Colour;

/// One thing that happened to a mock channel.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Event {
    /// Channel armed.
    Arm(usize),
    /// Channel emitting at a power.
    Emit(usize, Permille),
    /// Channel off.
    Off(usize),
}

/// Three channels: red 638 nm, green 520 nm, blue 450 nm.
pub struct MockLasers {
    info: [ChannelInfo; 3],
    state: [LaserState; 3],
    power: [Permille; 3],
    /// What happened, oldest first (the first 256 events).
    pub log: heapless::Vec<Event, 256>,
    /// Fail the next `arm` or `emit` (the channel is then switched off).
    pub fail_next: bool,
}

impl Default for MockLasers {
    fn default() -> Self {
        Self::new()
    }
}

impl MockLasers {
    /// All off.
    pub fn new() -> Self {
        Self {
            info: [
                ChannelInfo { colour: Colour::Red, wavelength_nm: 638 },
                ChannelInfo { colour: Colour::Green, wavelength_nm: 520 },
                ChannelInfo { colour: Colour::Blue, wavelength_nm: 450 },
            ],
            state: [LaserState::Off; 3],
            power: [Permille::ZERO; 3],
            log: heapless::Vec::new(),
            fail_next: false,
        }
    }

    /// Power of channel `ch` (0 unless emitting).
    pub fn power(&self, ch: usize) -> Permille {
        self.power.get(ch).copied().unwrap_or(Permille::ZERO)
    }

    /// True when every channel is off with power 0.
    pub fn all_dark(&self) -> bool {
        self.state.iter().all(|s| *s == LaserState::Off) && self.power.iter().all(|p| *p == Permille::ZERO)
    }

    fn check(&self, ch: usize) -> Result<(), ErrorKind> {
        if ch < 3 { Ok(()) } else { Err(ErrorKind::InvalidArgument) }
    }

    fn injected(&mut self, ch: usize) -> Result<(), ErrorKind> {
        if self.fail_next {
            self.fail_next = false;
            let _ = self.off(ch);
            return Err(ErrorKind::Hardware);
        }
        Ok(())
    }
}

impl Laser for MockLasers {
    type Error = ErrorKind;
    fn channels(&self) -> &[ChannelInfo] {
        &self.info
    }
    fn state(&self, ch: usize) -> LaserState {
        self.state.get(ch).copied().unwrap_or(LaserState::Off)
    }
    fn arm(&mut self, ch: usize) -> Result<(), ErrorKind> {
        self.check(ch)?;
        self.injected(ch)?;
        if self.state[ch] == LaserState::Off {
            self.state[ch] = LaserState::Armed;
            let _ = self.log.push(Event::Arm(ch));
        }
        Ok(())
    }
    fn emit(&mut self, ch: usize, power: Permille) -> Result<(), ErrorKind> {
        self.check(ch)?;
        if self.state[ch] == LaserState::Off {
            return Err(ErrorKind::InvalidState);
        }
        self.injected(ch)?;
        if power > Permille::FULL {
            let _ = self.off(ch);
            return Err(ErrorKind::InvalidArgument);
        }
        self.state[ch] = LaserState::Emitting;
        self.power[ch] = power;
        let _ = self.log.push(Event::Emit(ch, power));
        Ok(())
    }
    fn off(&mut self, ch: usize) -> Result<(), ErrorKind> {
        self.check(ch)?;
        if self.state[ch] != LaserState::Off || self.power[ch] != Permille::ZERO {
            let _ = self.log.push(Event::Off(ch));
        }
        self.power[ch] = Permille::ZERO;
        self.state[ch] = LaserState::Off;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn emit_needs_arm_and_failures_leave_it_off() {
        let mut l = MockLasers::new();
        assert_eq!(l.emit(0, Permille(10)), Err(ErrorKind::InvalidState));
        l.arm(0).unwrap();
        l.emit(0, Permille(10)).unwrap();
        l.fail_next = true;
        assert_eq!(l.emit(0, Permille(20)), Err(ErrorKind::Hardware));
        assert!(l.all_dark());
        assert_eq!(l.arm(3), Err(ErrorKind::InvalidArgument));
        assert_eq!(&l.log[..], &[Event::Arm(0), Event::Emit(0, Permille(10)), Event::Off(0)]);
    }
}
