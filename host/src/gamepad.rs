//! Game controllers for `paw jog --arm --gamepad`: Linux's event interface through the evdev
//! crate, or a script of the same events for where no controller is plugged in (the tests).

use std::path::Path;
use std::sync::mpsc::Sender;
use std::time::Duration;

use anyhow::{anyhow, Result};
use paw_host::arm_jog::{PadEvent, PadRange, PAD_AXES, PAD_QUIT};

use paw_host::arm_drive::Input;

/// The names a script may use, and their codes.
const NAMES: [(&str, u16, bool); 5] = [
    ("ABS_X", PAD_AXES[0], true),
    ("ABS_Y", PAD_AXES[1], true),
    ("ABS_RX", PAD_AXES[2], true),
    ("BTN_START", PAD_QUIT[0], false),
    ("BTN_EAST", PAD_QUIT[1], false),
];

/// A script's events, each after its delay.
pub fn read_script(path: &Path) -> Result<Vec<(Duration, PadEvent)>> {
    let text = crate::output::read(path)?;
    let mut out = Vec::new();
    for (n, line) in text.lines().enumerate() {
        let line = line.split('#').next().unwrap_or("").trim();
        if line.is_empty() {
            continue;
        }
        let bad = || {
            anyhow!(
                "{}:{}: `{line}`: a line is `MS CODE VALUE` (e.g. `500 ABS_X 32767`)",
                path.display(),
                n + 1
            )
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

/// Sends a script's events as they fall due.
pub fn replay(events: Vec<(Duration, PadEvent)>, tx: Sender<Input>) {
    for (wait, e) in events {
        std::thread::sleep(wait);
        if tx.send(Input::Pad(e)).is_err() {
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
/// its sticks' ranges.
#[cfg(target_os = "linux")]
pub fn open(path: &str) -> Result<([PadRange; 3], Source)> {
    use evdev::AbsoluteAxisCode as A;
    let dev = if path == "auto" {
        evdev::enumerate()
            .map(|(_, d)| d)
            .find(|d| {
                d.supported_absolute_axes()
                    .is_some_and(|a| a.contains(A::ABS_X) && a.contains(A::ABS_RX))
            })
            .ok_or_else(|| anyhow!("--gamepad: no controller with two sticks in /dev/input (name one: --gamepad /dev/input/eventN)"))?
    } else {
        evdev::Device::open(path).map_err(|e| anyhow!("--gamepad {path}: {e}"))?
    };
    let mut ranges = [PadRange::XPAD_STICK; 3];
    for (code, info) in dev.get_absinfo()? {
        if let Some(k) = PAD_AXES.iter().position(|&c| c == code.0) {
            ranges[k] = PadRange {
                min: info.minimum(),
                max: info.maximum(),
                flat: info.flat(),
            };
        }
    }
    eprintln!("gamepad: {}", dev.name().unwrap_or("(unnamed)"));
    Ok((ranges, Source { dev }))
}

/// Game controllers are read through Linux's event interface only.
#[cfg(not(target_os = "linux"))]
pub fn open(path: &str) -> Result<([PadRange; 3], Source)> {
    Err(anyhow!("--gamepad {path}: controllers are read through Linux's event interface (use --gamepad-script elsewhere)"))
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
