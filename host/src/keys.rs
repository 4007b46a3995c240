//! The terminal's keys while `paw send` runs: space holds and resumes, `+`/`-` change the feed
//! override by 10 % (10–200 %), `r` the rapid override (100, 50, 25 %), Esc or Ctrl-C stops the
//! job, Esc twice within a second is an emergency stop. Raw mode lasts as long as the returned
//! guard.

use std::sync::atomic::AtomicBool;
use std::sync::mpsc::channel;
use std::sync::Arc;
use std::time::{Duration, Instant};

use crossterm::event::{poll, read, Event, KeyCode, KeyEvent, KeyEventKind, KeyModifiers};
use crossterm::terminal::{disable_raw_mode, enable_raw_mode};
use paw_host::operator::{Operator, OperatorInput};

/// What the keys have set so far.
#[derive(Debug, Clone, Copy)]
pub struct Keys {
    held: bool,
    feed: u8,
    rapid: u8,
    last_esc: Option<Instant>,
}

impl Default for Keys {
    fn default() -> Self {
        Self {
            held: false,
            feed: 100,
            rapid: 100,
            last_esc: None,
        }
    }
}

impl Keys {
    /// The action of one key pressed at `now`.
    pub fn action(&mut self, key: KeyEvent, now: Instant) -> Option<Operator> {
        let ctrl_c =
            key.code == KeyCode::Char('c') && key.modifiers.contains(KeyModifiers::CONTROL);
        match key.code {
            KeyCode::Esc => {
                let twice = self
                    .last_esc
                    .is_some_and(|t| now.duration_since(t) < Duration::from_secs(1));
                self.last_esc = Some(now);
                Some(if twice {
                    Operator::EStop
                } else {
                    Operator::Stop
                })
            }
            _ if ctrl_c => Some(Operator::Stop),
            KeyCode::Char(' ') => {
                self.held = !self.held;
                Some(if self.held {
                    Operator::Hold
                } else {
                    Operator::Resume
                })
            }
            KeyCode::Char('+') | KeyCode::Char('=') => {
                self.feed = (self.feed + 10).min(200);
                Some(Operator::Feed(self.feed))
            }
            KeyCode::Char('r') => {
                // Grbl's steps: 100 → 50 → 25 → 100.
                self.rapid = match self.rapid {
                    100 => 50,
                    50 => 25,
                    _ => 100,
                };
                Some(Operator::Rapid(self.rapid))
            }
            KeyCode::Char('-') => {
                self.feed = self.feed.saturating_sub(10).max(10);
                Some(Operator::Feed(self.feed))
            }
            _ => None,
        }
    }
}

/// Leaves raw mode when dropped.
pub struct RawMode;

impl Drop for RawMode {
    fn drop(&mut self) {
        let _ = disable_raw_mode();
    }
}

/// Controls from the terminal's keys (in raw mode while the guard lives) and `stop`.
pub fn controls(stop: Arc<AtomicBool>) -> std::io::Result<(OperatorInput, RawMode)> {
    enable_raw_mode()?;
    let guard = RawMode;
    let (tx, rx) = channel();
    std::thread::spawn(move || {
        let mut keys = Keys::default();
        loop {
            match poll(Duration::from_millis(100)) {
                Ok(true) => {}
                Ok(false) => continue,
                Err(_) => break,
            }
            let Ok(Event::Key(k)) = read() else { continue };
            if k.kind == KeyEventKind::Release {
                continue;
            }
            if let Some(op) = keys.action(k, Instant::now()) {
                if tx.send(op).is_err() {
                    break;
                }
            }
        }
    });
    Ok((OperatorInput::from_channel(stop, rx), guard))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn key(code: KeyCode) -> KeyEvent {
        KeyEvent::new(code, KeyModifiers::NONE)
    }

    #[test]
    fn space_toggles_hold_plus_and_minus_step_the_override_and_esc_twice_is_an_estop() {
        let mut k = Keys::default();
        let t = Instant::now();
        assert_eq!(k.action(key(KeyCode::Char(' ')), t), Some(Operator::Hold));
        assert_eq!(k.action(key(KeyCode::Char(' ')), t), Some(Operator::Resume));
        for _ in 0..15 {
            k.action(key(KeyCode::Char('+')), t);
        }
        assert_eq!(k.feed, 200);
        for _ in 0..25 {
            k.action(key(KeyCode::Char('-')), t);
        }
        assert_eq!(
            k.action(key(KeyCode::Char('-')), t),
            Some(Operator::Feed(10))
        );
        assert_eq!(k.action(key(KeyCode::Esc), t), Some(Operator::Stop));
        let later = t + Duration::from_millis(300);
        assert_eq!(k.action(key(KeyCode::Esc), later), Some(Operator::EStop));
        let much_later = later + Duration::from_secs(5);
        assert_eq!(
            k.action(key(KeyCode::Esc), much_later),
            Some(Operator::Stop)
        );
        let c = KeyEvent::new(KeyCode::Char('c'), KeyModifiers::CONTROL);
        assert_eq!(k.action(c, t), Some(Operator::Stop));
        let r: Vec<_> = (0..4)
            .map(|_| k.action(key(KeyCode::Char('r')), t))
            .collect();
        let r: Vec<_> = r.into_iter().flatten().collect();
        assert_eq!(
            r,
            [50, 25, 100, 50].map(Operator::Rapid),
            "Grbl's rapid steps"
        );
    }
}
