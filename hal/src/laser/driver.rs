//! A laser whose power is a PWM duty cycle and whose driver has an enable pin, over embedded-hal
//! 1.0. [`PwmLaser`] is the checked state machine (it implements [`Laser`]); [`Typed`] wraps it
//! in type states so that "power while disabled" does not compile.

use super::{ChannelInfo, Laser, LaserState, Permille};
use crate::error::{Error, ErrorKind};
use core::marker::PhantomData;
use embedded_hal::delay::DelayNs;
use embedded_hal::digital::OutputPin;
use embedded_hal::pwm::SetDutyCycle;

/// Ramp and timing limits.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RampConfig {
    /// Steps from the current power to a higher one (at least 1, at most 64).
    pub steps: u8,
    /// Wait after each step, µs.
    pub step_delay_us: u32,
    /// Wait after enable before any power (the driver's emission delay), µs.
    pub enable_delay_us: u32,
    /// Highest power this driver will set.
    pub max_power: Permille,
}

impl Default for RampConfig {
    fn default() -> Self {
        Self { steps: 4, step_delay_us: 1_000, enable_delay_us: 10_000, max_power: Permille::FULL }
    }
}

/// Errors of the PWM laser.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LaserError<PinE, PwmE> {
    /// The enable pin failed.
    Pin(PinE),
    /// The PWM failed.
    Pwm(PwmE),
    /// Wrong state for the call (emit while Off).
    InvalidState,
    /// Power above the configured maximum, or a channel that does not exist.
    InvalidArgument,
}

impl<P: core::fmt::Debug, W: core::fmt::Debug> Error for LaserError<P, W> {
    fn kind(&self) -> ErrorKind {
        match self {
            LaserError::Pin(_) | LaserError::Pwm(_) => ErrorKind::Hardware,
            LaserError::InvalidState => ErrorKind::InvalidState,
            LaserError::InvalidArgument => ErrorKind::InvalidArgument,
        }
    }
}

type LErr<EN, PWM> =
    LaserError<<EN as embedded_hal::digital::ErrorType>::Error, <PWM as embedded_hal::pwm::ErrorType>::Error>;

struct Parts<EN, PWM, D> {
    en: EN,
    pwm: PWM,
    delay: D,
}

/// One laser channel: enable pin, PWM power, delay.
pub struct PwmLaser<EN: OutputPin, PWM: SetDutyCycle, D: DelayNs> {
    parts: Option<Parts<EN, PWM, D>>,
    info: [ChannelInfo; 1],
    config: RampConfig,
    max_duty: u16,
    duty: u16,
    state: LaserState,
}

impl<EN: OutputPin, PWM: SetDutyCycle, D: DelayNs> PwmLaser<EN, PWM, D> {
    /// Take the peripherals and force the safe state: power 0, then enable low. If either
    /// fails, the error is returned (and the peripherals are dropped) rather than a
    /// half-initialised laser.
    pub fn new(en: EN, pwm: PWM, delay: D, info: ChannelInfo, mut config: RampConfig) -> Result<Self, LErr<EN, PWM>> {
        config.steps = config.steps.clamp(1, 64);
        config.max_power = config.max_power.min(Permille::FULL);
        let max_duty = pwm.max_duty_cycle();
        let mut l = Self {
            parts: Some(Parts { en, pwm, delay }),
            info: [info],
            config,
            max_duty,
            duty: 0,
            state: LaserState::Off,
        };
        l.safe_off()?;
        Ok(l)
    }

    fn duty_for(&self, p: Permille) -> u16 {
        (self.max_duty as u32 * p.0.min(1000) as u32 / 1000) as u16
    }

    /// Power 0, then enable low; both are tried even if the first fails.
    fn safe_off(&mut self) -> Result<(), LErr<EN, PWM>> {
        self.state = LaserState::Off;
        self.duty = 0;
        let Some(p) = self.parts.as_mut() else { return Ok(()) };
        let a = p.pwm.set_duty_cycle_fully_off().map_err(LaserError::Pwm);
        let b = p.en.set_low().map_err(LaserError::Pin);
        a.and(b)
    }

    fn fail<T>(&mut self, e: LErr<EN, PWM>) -> Result<T, LErr<EN, PWM>> {
        let _ = self.safe_off();
        Err(e)
    }

    fn arm_inner(&mut self) -> Result<(), LErr<EN, PWM>> {
        if self.state != LaserState::Off {
            return Ok(());
        }
        let Some(p) = self.parts.as_mut() else { return Err(LaserError::InvalidState) };
        let r = p
            .pwm
            .set_duty_cycle_fully_off()
            .map_err(LaserError::Pwm)
            .and_then(|_| p.en.set_high().map_err(LaserError::Pin))
            .map(|_| p.delay.delay_us(self.config.enable_delay_us));
        match r {
            Ok(()) => {
                self.state = LaserState::Armed;
                Ok(())
            }
            Err(e) => self.fail(e),
        }
    }

    fn emit_inner(&mut self, power: Permille) -> Result<(), LErr<EN, PWM>> {
        if self.state == LaserState::Off {
            return Err(LaserError::InvalidState);
        }
        if power > self.config.max_power {
            return self.fail(LaserError::InvalidArgument);
        }
        let target = self.duty_for(power);
        let from = self.duty;
        let steps = if target > from { self.config.steps as u32 } else { 1 };
        let delay = self.config.step_delay_us;
        for i in 1..=steps {
            let d = (from as u32 + (target as u32 - from.min(target) as u32) * i / steps) as u16;
            let d = if target <= from { target } else { d };
            let Some(p) = self.parts.as_mut() else { return Err(LaserError::InvalidState) };
            if let Err(e) = p.pwm.set_duty_cycle(d) {
                return self.fail(LaserError::Pwm(e));
            }
            self.duty = d;
            if target > from {
                p.delay.delay_us(delay);
            }
        }
        self.state = LaserState::Emitting;
        Ok(())
    }

    /// Current duty cycle.
    pub fn duty(&self) -> u16 {
        self.duty
    }

    /// Switch off and give the peripherals back.
    pub fn release(mut self) -> Result<(EN, PWM, D), LErr<EN, PWM>> {
        self.safe_off()?;
        let p = self.parts.take().ok_or(LaserError::InvalidState)?;
        Ok((p.en, p.pwm, p.delay))
    }
}

impl<EN: OutputPin, PWM: SetDutyCycle, D: DelayNs> Drop for PwmLaser<EN, PWM, D> {
    /// Power 0, then disable. Drop is not guaranteed (abort, power loss): keep a hardware
    /// interlock and watchdog.
    fn drop(&mut self) {
        let _ = self.safe_off();
    }
}

impl<EN: OutputPin, PWM: SetDutyCycle, D: DelayNs> Laser for PwmLaser<EN, PWM, D> {
    type Error = LErr<EN, PWM>;
    fn channels(&self) -> &[ChannelInfo] {
        &self.info
    }
    fn state(&self, _ch: usize) -> LaserState {
        self.state
    }
    fn arm(&mut self, ch: usize) -> Result<(), Self::Error> {
        if ch != 0 {
            return Err(LaserError::InvalidArgument);
        }
        self.arm_inner()
    }
    fn emit(&mut self, ch: usize, power: Permille) -> Result<(), Self::Error> {
        if ch != 0 {
            return Err(LaserError::InvalidArgument);
        }
        self.emit_inner(power)
    }
    fn off(&mut self, ch: usize) -> Result<(), Self::Error> {
        if ch != 0 {
            return Err(LaserError::InvalidArgument);
        }
        self.safe_off()
    }
}

/// Type state: off.
pub struct Off;
/// Type state: armed.
pub struct Armed;
/// Type state: emitting.
pub struct Emitting;

/// [`PwmLaser`] with its state in the type. Every failed transition hands back the laser as
/// `Typed<Off>` together with the error, since the failure switched it off.
///
/// Arming comes before emission:
///
/// ```
/// use embedded_hal_mock::eh1::{delay::NoopDelay, digital::{Mock as Pin, State, Transaction as P},
///     pwm::{Mock as Pwm, Transaction as W}};
/// use rph_hal::laser::{ChannelInfo, Permille, driver::{RampConfig, Typed}};
/// use rph_hal::Colour;
/// let mut pin = Pin::new(&[P::set(State::Low), P::set(State::High), P::set(State::Low)]);
/// let mut pwm = Pwm::new(&[W::max_duty_cycle(100), W::set_duty_cycle(0), W::set_duty_cycle(0),
///     W::set_duty_cycle(50), W::set_duty_cycle(0)]);
/// let info = ChannelInfo { colour: Colour::Green, wavelength_nm: 520 };
/// let cfg = RampConfig { steps: 1, ..RampConfig::default() };
/// let off = Typed::new(pin.clone(), pwm.clone(), NoopDelay, info, cfg).unwrap();
/// let on = off.arm().map_err(|e| e.0).unwrap().emit(Permille(500)).map_err(|e| e.0).unwrap();
/// drop(on); // power 0, then enable low
/// pin.done();
/// pwm.done();
/// ```
///
/// and emitting from `Off` does not compile:
///
/// ```compile_fail
/// use embedded_hal_mock::eh1::{delay::NoopDelay, digital::Mock as Pin, pwm::Mock as Pwm};
/// use rph_hal::laser::{ChannelInfo, Permille, driver::{RampConfig, Typed}};
/// use rph_hal::Colour;
/// let info = ChannelInfo { colour: Colour::Green, wavelength_nm: 520 };
/// let off = Typed::new(Pin::new(&[]), Pwm::new(&[]), NoopDelay, info, RampConfig::default()).unwrap();
/// let _ = off.emit(Permille(500));
/// ```
pub struct Typed<EN: OutputPin, PWM: SetDutyCycle, D: DelayNs, S> {
    laser: PwmLaser<EN, PWM, D>,
    _s: PhantomData<S>,
}

/// A failed transition: the error and the laser, now off.
pub type Failed<EN, PWM, D> = (LErr<EN, PWM>, Typed<EN, PWM, D, Off>);

/// The result of a transition to state `S`.
pub type Transition<EN, PWM, D, S> = Result<Typed<EN, PWM, D, S>, Failed<EN, PWM, D>>;

impl<EN: OutputPin, PWM: SetDutyCycle, D: DelayNs, S> Typed<EN, PWM, D, S> {
    fn to<T>(self) -> Typed<EN, PWM, D, T> {
        Typed { laser: self.laser, _s: PhantomData }
    }
    /// Power 0 then disable, from any state. The laser is off even when this returns an error.
    pub fn off(mut self) -> Transition<EN, PWM, D, Off> {
        match self.laser.safe_off() {
            Ok(()) => Ok(self.to()),
            Err(e) => Err((e, self.to())),
        }
    }
    /// Current duty cycle.
    pub fn duty(&self) -> u16 {
        self.laser.duty
    }
}

impl<EN: OutputPin, PWM: SetDutyCycle, D: DelayNs> Typed<EN, PWM, D, Off> {
    /// Take the peripherals and force the safe state.
    pub fn new(en: EN, pwm: PWM, delay: D, info: ChannelInfo, config: RampConfig) -> Result<Self, LErr<EN, PWM>> {
        Ok(Typed { laser: PwmLaser::new(en, pwm, delay, info, config)?, _s: PhantomData })
    }
    /// Power 0, then enable.
    pub fn arm(mut self) -> Transition<EN, PWM, D, Armed> {
        match self.laser.arm_inner() {
            Ok(()) => Ok(self.to()),
            Err(e) => Err((e, self.to())),
        }
    }
    /// Give the peripherals back (after power 0, enable low).
    pub fn release(self) -> Result<(EN, PWM, D), LErr<EN, PWM>> {
        self.laser.release()
    }
}

impl<EN: OutputPin, PWM: SetDutyCycle, D: DelayNs> Typed<EN, PWM, D, Armed> {
    /// Ramp up to `power`.
    pub fn emit(mut self, power: Permille) -> Transition<EN, PWM, D, Emitting> {
        match self.laser.emit_inner(power) {
            Ok(()) => Ok(self.to()),
            Err(e) => Err((e, self.to())),
        }
    }
}

impl<EN: OutputPin, PWM: SetDutyCycle, D: DelayNs> Typed<EN, PWM, D, Emitting> {
    /// Change power (ramped when rising).
    pub fn set_power(mut self, power: Permille) -> Result<Self, Failed<EN, PWM, D>> {
        match self.laser.emit_inner(power) {
            Ok(()) => Ok(self),
            Err(e) => Err((e, self.to())),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::slm::Colour;
    use embedded_hal_mock::eh1::MockError;
    use embedded_hal_mock::eh1::delay::{CheckedDelay, Transaction as D};
    use embedded_hal_mock::eh1::digital::State::{High, Low};
    use embedded_hal_mock::eh1::digital::{Mock as PinMock, State, Transaction as P};
    use embedded_hal_mock::eh1::pwm::{Mock as PwmMock, Transaction as W};
    use std::io::ErrorKind as IoKind;
    use std::vec::Vec;

    const INFO: ChannelInfo = ChannelInfo { colour: Colour::Red, wavelength_nm: 638 };
    const CFG: RampConfig = RampConfig { steps: 2, step_delay_us: 10, enable_delay_us: 100, max_power: Permille(800) };

    fn err() -> MockError {
        MockError::Io(IoKind::Other)
    }

    /// The enable pin set to each of `levels` in turn.
    fn pins(levels: &[State]) -> Vec<P> {
        levels.iter().map(|&s| P::set(s)).collect()
    }

    /// The PWM's maximum read once, then the duty cycle set to each of `duty` in turn.
    fn duties(max: u16, duty: &[u16]) -> Vec<W> {
        std::iter::once(W::max_duty_cycle(max)).chain(duty.iter().map(|&d| W::set_duty_cycle(d))).collect()
    }

    /// A delay of each of `us` in turn.
    fn delays(us: &[u32]) -> Vec<D> {
        us.iter().map(|&u| D::delay_us(u)).collect()
    }

    /// Runs `test` on mocks that expect these pin, PWM and delay transactions, then checks that each
    /// saw all of its own.
    fn with_mocks(pin: &[P], pwm: &[W], delay: &[D], test: impl FnOnce(PinMock, PwmMock, CheckedDelay)) {
        let (mut p, mut w, mut d) = (PinMock::new(pin), PwmMock::new(pwm), CheckedDelay::new(delay));
        test(p.clone(), w.clone(), d.clone());
        p.done();
        w.done();
        d.done();
    }

    /// new → arm → emit 50 % → drop: the exact pin, PWM and delay sequence.
    #[test]
    fn typestate_happy_path_exact_sequence() {
        let pin = pins(&[Low, High, Low]);
        let pwm = duties(1000, &[0, 0, 250, 500, 0]);
        let delay = delays(&[100, 10, 10]);
        with_mocks(&pin, &pwm, &delay, |pin, pwm, delay| {
            let l = Typed::new(pin, pwm, delay, INFO, CFG).unwrap();
            let l = l.arm().map_err(|e| e.0).unwrap();
            let l = l.emit(Permille(500)).map_err(|e| e.0).unwrap();
            assert_eq!(l.duty(), 500);
        });
    }

    /// A PWM error in the middle of the ramp: power 0, then disable, and the laser comes back Off.
    #[test]
    fn pwm_error_during_ramp_is_fail_safe() {
        let pin = pins(&[Low, High, Low, Low]);
        let mut pwm = duties(1000, &[0, 0, 250, 500, 0, 0]);
        pwm[4] = W::set_duty_cycle(500).with_error(err());
        let delay = delays(&[100, 10]);
        with_mocks(&pin, &pwm, &delay, |pin, pwm, delay| {
            let l = Typed::new(pin, pwm, delay, INFO, CFG).unwrap();
            let l = l.arm().map_err(|e| e.0).unwrap();
            let (e, off) = l.emit(Permille(500)).err().unwrap();
            assert_eq!(e.kind(), ErrorKind::Hardware);
            assert_eq!(off.duty(), 0);
            // dropped here: power 0, disable once more
        });
    }

    /// The enable pin fails while arming: power is still forced to 0 and enable low is tried.
    #[test]
    fn pin_error_while_arming() {
        let mut pin = pins(&[Low, High, Low, Low]);
        pin[1] = P::set(State::High).with_error(err());
        let pwm = duties(1000, &[0, 0, 0, 0]);
        let delay = delays(&[]);
        with_mocks(&pin, &pwm, &delay, |pin, pwm, delay| {
            let mut l = PwmLaser::new(pin, pwm, delay, INFO, CFG).unwrap();
            assert_eq!(l.arm(0).unwrap_err().kind(), ErrorKind::Hardware);
            assert_eq!(l.state(0), LaserState::Off);
            assert_eq!(l.emit(0, Permille(10)).unwrap_err(), LaserError::InvalidState);
        });
    }

    /// Power above the limit is refused and switches the laser off; lowering is one step.
    #[test]
    fn limit_and_ramp_down() {
        let pin = pins(&[Low, High, Low, Low]);
        let pwm = duties(100, &[0, 0, 20, 40, 10, 0, 0]);
        let delay = delays(&[100, 10, 10]);
        with_mocks(&pin, &pwm, &delay, |pin, pwm, delay| {
            let mut l = PwmLaser::new(pin, pwm, delay, INFO, CFG).unwrap();
            l.arm(0).unwrap();
            l.emit(0, Permille(400)).unwrap();
            l.emit(0, Permille(100)).unwrap();
            assert_eq!(l.emit(0, Permille(900)).unwrap_err(), LaserError::InvalidArgument);
            assert_eq!(l.state(0), LaserState::Off);
            assert_eq!(l.arm(1).unwrap_err(), LaserError::InvalidArgument);
        });
    }

    /// Construction forces power 0 then disable, and release does it again.
    #[test]
    fn new_and_release() {
        let pin = pins(&[Low, Low]);
        let pwm = duties(10, &[0, 0]);
        let delay = delays(&[]);
        with_mocks(&pin, &pwm, &delay, |pin, pwm, delay| {
            let l = Typed::new(pin, pwm, delay, INFO, CFG).unwrap();
            let (p, w, d) = l.release().unwrap();
            drop((p, w, d));
        });
    }
}
