//! Game controllers for an arm jog ([`crate::arm_drive`]): Linux's event interface through the
//! evdev crate, or a script of the same events for where no controller is plugged in (the
//! tests). Each event goes to the jog loop as an [`Input::Pad`]; a script's as an
//! [`Input::PadAt`], timed on the jog's own clock.

use std::sync::mpsc::Sender;
use std::time::Duration;

use crate::arm_drive::Input;
use crate::arm_jog::{PadEvent, PadRange, PAD_AXES, PAD_QUIT};

/// The names a script may use, and their codes.
const NAMES: [(&str, u16, bool); 5] = [
    ("ABS_X", PAD_AXES[0], true),
    ("ABS_Y", PAD_AXES[1], true),
    ("ABS_RX", PAD_AXES[2], true),
    ("BTN_START", PAD_QUIT[0], false),
    ("BTN_EAST", PAD_QUIT[1], false),
];

/// Why a controller or a script of its events cannot be read.
#[derive(Debug, thiserror::Error)]
pub enum GamepadError {
    /// A script line that is not an event.
    #[error("{file}:{line}: `{text}`: a line is `MS CODE VALUE` (e.g. `500 ABS_X 32767`)")]
    Script {
        /// The script's name.
        file: String,
        /// The line, 1-based.
        line: usize,
        /// Its text.
        text: String,
    },
    /// No event device has two sticks.
    #[error("no controller with two sticks in /dev/input (name one: /dev/input/eventN)")]
    NoController,
    /// The device could not be opened or read.
    #[error("{path}: {error}")]
    Device {
        /// The device.
        path: String,
        /// What failed.
        error: std::io::Error,
    },
    /// Not on Linux.
    #[error("{0}: controllers are read through Linux's event interface (use a script of events elsewhere)")]
    Unsupported(String),
}

/// A script's events (`text` of the file `file`), each after its delay.
pub fn parse_script(file: &str, text: &str) -> Result<Vec<(Duration, PadEvent)>, GamepadError> {
    let mut out = Vec::new();
    for (n, line) in text.lines().enumerate() {
        let line = line.split('#').next().unwrap_or("").trim();
        if line.is_empty() {
            continue;
        }
        let bad = || GamepadError::Script {
            file: file.into(),
            line: n + 1,
            text: line.into(),
        };
        let w: Vec<&str> = line.split_whitespace().collect();
        let [ms, name, value] = w.as_slice() else {
            return Err(bad());
        };
        let ms: u64 = ms.parse().map_err(|_| bad())?;
        let value: i32 = value.parse().map_err(|_| bad())?;
        let &(_, code, axis) = NAMES.iter().find(|(n, ..)| n == name).ok_or_else(bad)?;
        let e = if axis {
            PadEvent::Axis { code, value }
        } else {
            PadEvent::Button {
                code,
                pressed: value != 0,
            }
        };
        out.push((Duration::from_millis(ms), e));
    }
    Ok(out)
}

/// Hands a script's events to the jog loop at once, each with when it falls due (its delay
/// added to those before it) on the jog's own clock ([`Input::PadAt`]): the loop applies it
/// when that much navigation time has passed, so a script steers alike on a busy machine.
pub fn replay(events: Vec<(Duration, PadEvent)>, tx: Sender<Input>) {
    let mut due = Duration::ZERO;
    for (wait, e) in events {
        due += wait;
        if tx.send(Input::PadAt(due, e)).is_err() {
            return;
        }
    }
}

/// An open controller.
pub struct Source {
    #[cfg(target_os = "linux")]
    dev: evdev::Device,
}

/// Opens the controller at `path` (`auto`: the first event device with two sticks) and reads
/// its sticks' ranges, and its name.
#[cfg(target_os = "linux")]
pub fn open(path: &str) -> Result<([PadRange; 3], Source, String), GamepadError> {
    use evdev::AbsoluteAxisCode as A;
    let dev = if path == "auto" {
        evdev::enumerate()
            .map(|(_, d)| d)
            .find(|d| {
                d.supported_absolute_axes()
                    .is_some_and(|a| a.contains(A::ABS_X) && a.contains(A::ABS_RX))
            })
            .ok_or(GamepadError::NoController)?
    } else {
        evdev::Device::open(path).map_err(|error| GamepadError::Device {
            path: path.into(),
            error,
        })?
    };
    let mut ranges = [PadRange::XPAD_STICK; 3];
    let info = dev.get_absinfo().map_err(|error| GamepadError::Device {
        path: path.into(),
        error,
    })?;
    for (code, info) in info {
        if let Some(k) = PAD_AXES.iter().position(|&c| c == code.0) {
            ranges[k] = PadRange {
                min: info.minimum(),
                max: info.maximum(),
                flat: info.flat(),
            };
        }
    }
    let name = dev.name().unwrap_or("(unnamed)").to_string();
    Ok((ranges, Source { dev }, name))
}

/// Game controllers are read through Linux's event interface only.
#[cfg(not(target_os = "linux"))]
pub fn open(path: &str) -> Result<([PadRange; 3], Source, String), GamepadError> {
    Err(GamepadError::Unsupported(path.into()))
}

impl Source {
    /// Sends the controller's stick and button events until it goes away.
    #[cfg(target_os = "linux")]
    pub fn run(mut self, tx: Sender<Input>) {
        use evdev::EventSummary;
        loop {
            let Ok(events) = self.dev.fetch_events() else {
                let _ = tx.send(Input::End);
                return;
            };
            for ev in events {
                let e = match ev.destructure() {
                    EventSummary::AbsoluteAxis(_, code, value) => PadEvent::Axis {
                        code: code.0,
                        value,
                    },
                    EventSummary::Key(_, code, value) => PadEvent::Button {
                        code: code.0,
                        pressed: value == 1,
                    },
                    _ => continue,
                };
                if tx.send(Input::Pad(e)).is_err() {
                    return;
                }
            }
        }
    }

    /// Nothing to read off Linux.
    #[cfg(not(target_os = "linux"))]
    pub fn run(self, tx: Sender<Input>) {
        let _ = tx.send(Input::End);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_script_gives_its_events_with_their_delays_and_names_a_bad_line() {
        let text = "# sticks\n500 ABS_X 32767\n0 BTN_START 1 # quit\n";
        let events = parse_script("pad.txt", text).unwrap();
        assert_eq!(events.len(), 2);
        assert_eq!(events[0].0, Duration::from_millis(500));
        assert_eq!(
            events[0].1,
            PadEvent::Axis {
                code: PAD_AXES[0],
                value: 32767
            }
        );
        assert_eq!(
            events[1].1,
            PadEvent::Button {
                code: PAD_QUIT[0],
                pressed: true
            }
        );
        let e = parse_script("pad.txt", "10 ABS_Z 1\n").unwrap_err();
        assert!(matches!(e, GamepadError::Script { line: 1, .. }), "{e}");
    }
}
