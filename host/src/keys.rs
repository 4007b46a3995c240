//! The terminal's keys while `paw send` runs: space holds and resumes, `+`/`-` change the feed
//! override by 10 % (10–200 %), `r` the rapid override (100, 50, 25 %), Esc or Ctrl-C stops the
//! job, Esc twice within a second is an emergency stop ([`paw_host::pendant`]). Raw mode lasts as long as the returned
//! guard.

use std::sync::atomic::AtomicBool;
use std::sync::mpsc::channel;
use std::sync::Arc;
use std::time::{Duration, Instant};

use crossterm::event::{poll, read, Event, KeyCode, KeyEvent, KeyEventKind, KeyModifiers};
use crossterm::terminal::{disable_raw_mode, enable_raw_mode};
use paw_host::operator::OperatorInput;
use paw_host::pendant::{Button, Pendant};

/// The panel button a key is: space, `+` (or `=`), `-`, `r`, Esc or Ctrl-C.
fn button(key: KeyEvent) -> Option<Button> {
    let ctrl_c = key.code == KeyCode::Char('c') && key.modifiers.contains(KeyModifiers::CONTROL);
    Some(match key.code {
        KeyCode::Esc => Button::Stop,
        _ if ctrl_c => Button::Stop,
        KeyCode::Char(' ') => Button::HoldResume,
        KeyCode::Char('+' | '=') => Button::FeedUp,
        KeyCode::Char('-') => Button::FeedDown,
        KeyCode::Char('r') => Button::Rapid,
        _ => return None,
    })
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
        let mut panel = Pendant::default();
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
            if let Some(op) = button(k).map(|b| panel.press(b, Instant::now())) {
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
    fn each_key_is_its_panel_button_and_other_keys_are_none() {
        let c = KeyEvent::new(KeyCode::Char('c'), KeyModifiers::CONTROL);
        for (k, b) in [
            (key(KeyCode::Char(' ')), Button::HoldResume),
            (key(KeyCode::Char('+')), Button::FeedUp),
            (key(KeyCode::Char('=')), Button::FeedUp),
            (key(KeyCode::Char('-')), Button::FeedDown),
            (key(KeyCode::Char('r')), Button::Rapid),
            (key(KeyCode::Esc), Button::Stop),
            (c, Button::Stop),
        ] {
            assert_eq!(button(k), Some(b), "{k:?}");
        }
        assert_eq!(button(key(KeyCode::Char('c'))), None, "c without Ctrl");
        assert_eq!(button(key(KeyCode::Enter)), None);
    }
}
