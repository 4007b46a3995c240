//! Switch inputs — limit switches, the probe and the control buttons (e-stop, feed hold,
//! cycle start, as Grbl's control pins) — as the step engine reads them: one bit each in a
//! mask, active when closed, debounced over embedded-hal `InputPin`s.

use embedded_hal::digital::InputPin;

/// X's limit switch.
pub const LIMIT_X: u16 = 1 << 0;
/// Y's limit switch.
pub const LIMIT_Y: u16 = 1 << 1;
/// Z's limit switch.
pub const LIMIT_Z: u16 = 1 << 2;
/// The probe input.
pub const PROBE: u16 = 1 << 8;
/// The emergency-stop button: the step engine stops every pulse in the profile tick it reads
/// it closed, turns the outputs off and latches in e-stop until unlocked.
pub const ESTOP: u16 = 1 << 9;
/// The feed-hold button: the board holds as on `!`.
pub const FEED_HOLD: u16 = 1 << 10;
/// The cycle-start button: the board resumes a hold as on `~`.
pub const CYCLE_START: u16 = 1 << 11;
/// The control buttons.
pub const CONTROLS: u16 = ESTOP | FEED_HOLD | CYCLE_START;
/// How many switch inputs a board may wire (the entries of [`ALL`]).
pub const INPUTS: usize = 7;

/// The limit switch of axis `k` (0 = X … 2 = Z); none for E.
pub fn limit(k: usize) -> u16 {
    match k {
        0 => LIMIT_X,
        1 => LIMIT_Y,
        2 => LIMIT_Z,
        _ => 0,
    }
}

/// Every switch with its name, as the trace and the host's messages write it.
pub const ALL: [(u16, &str); INPUTS] = [
    (LIMIT_X, "limit_x"),
    (LIMIT_Y, "limit_y"),
    (LIMIT_Z, "limit_z"),
    (PROBE, "probe"),
    (ESTOP, "estop"),
    (FEED_HOLD, "hold"),
    (CYCLE_START, "start"),
];

/// The names of the switches in `mask` (`limit_x`, `limit_y`, `limit_z`, `probe`, `estop`,
/// `hold`, `start`).
pub fn names(mask: u16) -> impl Iterator<Item = &'static str> {
    ALL.into_iter()
        .filter(move |(bit, _)| mask & bit != 0)
        .map(|(_, n)| n)
}

/// The switch of a name of [`ALL`] (`estop`, `limit_x`, …), if there is one.
pub fn named(name: &str) -> Option<u16> {
    ALL.into_iter()
        .find(|(_, n)| *n == name)
        .map(|(bit, _)| bit)
}

/// A switch on an input pin: active high or low as wired, and closed only after `debounce`
/// consecutive reads agree (one read per profile tick: 40 µs each on a 200 kHz board).
#[derive(Debug)]
pub struct SwitchInput<P> {
    pin: P,
    active_high: bool,
    debounce: u8,
    run: u8,
    closed: bool,
}

impl<P: InputPin> SwitchInput<P> {
    /// A switch on `pin`, closed when the pin reads `active_high`, after `debounce` agreeing
    /// reads (at least one).
    pub fn new(pin: P, active_high: bool, debounce: u8) -> Self {
        Self {
            pin,
            active_high,
            debounce: debounce.max(1),
            run: 0,
            closed: false,
        }
    }

    /// Reads the pin once and returns the debounced state (a pin that cannot be read keeps it).
    pub fn read(&mut self) -> bool {
        let Ok(high) = self.pin.is_high() else {
            return self.closed;
        };
        let now = high == self.active_high;
        if now == self.closed {
            self.run = 0;
        } else {
            self.run += 1;
            if self.run >= self.debounce {
                self.closed = now;
                self.run = 0;
            }
        }
        self.closed
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use core::convert::Infallible;

    struct Pin<'a>(&'a [bool], usize);
    impl embedded_hal::digital::ErrorType for Pin<'_> {
        type Error = Infallible;
    }
    impl InputPin for Pin<'_> {
        fn is_high(&mut self) -> Result<bool, Infallible> {
            let v = self.0[self.1.min(self.0.len() - 1)];
            self.1 += 1;
            Ok(v)
        }
        fn is_low(&mut self) -> Result<bool, Infallible> {
            self.is_high().map(|h| !h)
        }
    }

    #[test]
    fn a_bounce_shorter_than_the_debounce_is_ignored_and_a_steady_level_is_taken() {
        // Active low (a switch to ground with a pull-up): low = closed.
        let levels = [true, false, true, false, false, false, false, true];
        let mut s = SwitchInput::new(Pin(&levels, 0), false, 3);
        let mut seen = [false; 8];
        for v in seen.iter_mut() {
            *v = s.read();
        }
        assert_eq!(seen, [false, false, false, false, false, true, true, true]);
    }

    #[test]
    fn the_names_of_a_mask_are_the_trace_names() {
        let mut n = names(LIMIT_X | PROBE);
        assert_eq!(
            (n.next(), n.next(), n.next()),
            (Some("limit_x"), Some("probe"), None)
        );
    }
}
