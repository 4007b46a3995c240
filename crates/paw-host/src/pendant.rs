//! An operator's panel, as a sender's buttons or a terminal's keys drive it: one button holds
//! and resumes in turn, the feed override goes up and down by 10 % (10–200 %), the rapid
//! override steps through Grbl's 100, 50 and 25 %, and stop pressed twice within a second is
//! an emergency stop. Each press gives the [`Operator`] action to take.

use std::time::{Duration, Instant};

use crate::operator::Operator;

/// A second stop within this long of the first is an emergency stop.
pub const ESTOP_WITHIN: Duration = Duration::from_secs(1);

/// A panel's buttons.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Button {
    /// Hold, or resume when held.
    HoldResume,
    /// Feed override up 10 %.
    FeedUp,
    /// Feed override down 10 %.
    FeedDown,
    /// The next rapid override.
    Rapid,
    /// Stop (twice: e-stop).
    Stop,
}

/// What the buttons have set so far.
#[derive(Debug, Clone, Copy)]
pub struct Pendant {
    held: bool,
    feed: u8,
    rapid: u8,
    last_stop: Option<Instant>,
}

impl Default for Pendant {
    fn default() -> Self {
        Self {
            held: false,
            feed: 100,
            rapid: 100,
            last_stop: None,
        }
    }
}

impl Pendant {
    /// The action of `button` pressed at `now`.
    pub fn press(&mut self, button: Button, now: Instant) -> Operator {
        match button {
            Button::Stop => {
                let twice = self
                    .last_stop
                    .is_some_and(|t| now.duration_since(t) < ESTOP_WITHIN);
                self.last_stop = Some(now);
                if twice {
                    Operator::EStop
                } else {
                    Operator::Stop
                }
            }
            Button::HoldResume => {
                self.held = !self.held;
                if self.held {
                    Operator::Hold
                } else {
                    Operator::Resume
                }
            }
            Button::FeedUp => {
                self.feed = (self.feed + 10).min(200);
                Operator::Feed(self.feed)
            }
            Button::FeedDown => {
                self.feed = self.feed.saturating_sub(10).max(10);
                Operator::Feed(self.feed)
            }
            Button::Rapid => {
                self.rapid = match self.rapid {
                    100 => 50,
                    50 => 25,
                    _ => 100,
                };
                Operator::Rapid(self.rapid)
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn overrides_stay_in_their_ranges_and_hold_alternates_with_resume() {
        let (mut p, t) = (Pendant::default(), Instant::now());
        for _ in 0..15 {
            p.press(Button::FeedUp, t);
        }
        assert_eq!(p.press(Button::FeedUp, t), Operator::Feed(200));
        for _ in 0..30 {
            p.press(Button::FeedDown, t);
        }
        assert_eq!(p.press(Button::FeedDown, t), Operator::Feed(10));
        let rapids: Vec<_> = (0..4).map(|_| p.press(Button::Rapid, t)).collect();
        assert_eq!(
            rapids,
            [50, 25, 100, 50].map(Operator::Rapid),
            "Grbl's rapid steps"
        );
        assert_eq!(p.press(Button::HoldResume, t), Operator::Hold);
        assert_eq!(p.press(Button::HoldResume, t), Operator::Resume);
    }

    #[test]
    fn a_second_stop_within_a_second_is_an_emergency_stop_and_a_later_one_is_not() {
        let (mut p, t) = (Pendant::default(), Instant::now());
        assert_eq!(p.press(Button::Stop, t), Operator::Stop);
        assert_eq!(
            p.press(Button::Stop, t + Duration::from_millis(900)),
            Operator::EStop
        );
        assert_eq!(
            p.press(Button::Stop, t + Duration::from_millis(2000)),
            Operator::Stop,
            "1.1 s after the last: a stop again"
        );
    }
}
