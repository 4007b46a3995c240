//! Jogging by distance, as `paw jog` takes it from lines (`X 1`, `y -0.1`, `stop`) and a
//! GUI's jog buttons would: one relative move of one axis at that axis' feed (at most
//! 1000 mm/min), within the soft limits, run to its end or until the operator stops it.

use std::cell::RefCell;
use std::collections::VecDeque;
use std::io::BufRead;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::Receiver;
use std::sync::Arc;
use std::time::Duration;

use paw_gcode::MachineConfig;
use paw_proto::msg::{Command, LinearMove, Status};
use paw_proto::transport::Transport;
use paw_proto::units::{Micrometres, Milli};

use crate::operator::{wait_idle, Controls, Operator};
use crate::session::SessionError;
use crate::{to_mm, Client};

/// The fastest jog, mm/min.
pub const MAX_JOG_FEED: f64 = 1000.0;
/// The longest jog, mm.
pub const MAX_JOG_MM: f64 = 10_000.0;

/// A jog line.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum JogLine {
    /// Stop the motion.
    Stop,
    /// Move axis `.0` (0 = X … 3 = E) by `.1` mm.
    By(usize, f64),
}

/// A line of jog input that is not a jog: the line, and what a jog line is.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("`{line}`: {why}")]
pub struct JogLineError {
    /// The line.
    pub line: String,
    /// What is wrong with it.
    pub why: &'static str,
}

/// Reads a jog line: `stop`, or an axis letter and a distance (`X 1`, `z -0.5`); `Ok(None)`
/// for a blank line; what is wrong with any other.
pub fn parse_jog_line(line: &str) -> Result<Option<JogLine>, JogLineError> {
    let bad = |why| JogLineError {
        line: line.into(),
        why,
    };
    let words: Vec<&str> = line.split_whitespace().collect();
    match words.as_slice() {
        [] => Ok(None),
        ["stop"] => Ok(Some(JogLine::Stop)),
        [axis, dist] => {
            let k = match axis.to_ascii_uppercase().as_str() {
                "X" => 0,
                "Y" => 1,
                "Z" => 2,
                "E" => 3,
                _ => return Err(bad("the axis is one of X, Y, Z, E")),
            };
            let d = dist
                .parse()
                .ok()
                .filter(|d: &f64| d.is_finite() && d.abs() <= MAX_JOG_MM)
                .ok_or_else(|| bad("the distance is a number of mm, at most 10000"))?;
            Ok(Some(JogLine::By(k, d)))
        }
        _ => Err(bad("a jog is an axis and a distance (`X 1`), or `stop`")),
    }
}

/// Jog lines read in a thread: a `stop` line (or `interrupted`: Ctrl-C, SIGTERM) stops a jog
/// while it runs ([`Controls`]); the other lines wait their turn ([`JogInput::next`]).
pub struct JogInput {
    rx: Receiver<String>,
    waiting: RefCell<VecDeque<String>>,
    interrupted: Arc<AtomicBool>,
}

impl JogInput {
    /// Reads `input`'s lines in a thread of their own.
    pub fn new(input: impl BufRead + Send + 'static, interrupted: Arc<AtomicBool>) -> Self {
        let (tx, rx) = std::sync::mpsc::channel();
        std::thread::spawn(move || {
            for line in input.lines().map_while(Result::ok) {
                if tx.send(line).is_err() {
                    break;
                }
            }
        });
        Self {
            rx,
            waiting: RefCell::default(),
            interrupted,
        }
    }

    /// The next line to run (`None`: the input ended, or the operator interrupted).
    pub fn next(&self) -> Option<String> {
        if self.interrupted.load(Ordering::Relaxed) {
            return None;
        }
        let waiting = self.waiting.borrow_mut().pop_front();
        waiting.or_else(|| self.rx.recv().ok())
    }
}

impl Controls for JogInput {
    fn poll(&self) -> Option<Operator> {
        if self.interrupted.load(Ordering::Relaxed) {
            return Some(Operator::Stop);
        }
        while let Ok(line) = self.rx.try_recv() {
            if line.trim().eq_ignore_ascii_case("stop") {
                // A stop drops the jogs typed before it, too.
                self.waiting.borrow_mut().clear();
                return Some(Operator::Stop);
            }
            self.waiting.borrow_mut().push_back(line);
        }
        None
    }
}

/// How a jog ended.
#[derive(Debug, Clone, PartialEq)]
pub enum Jogged {
    /// It ran to its end: the board's status then.
    Done(Status),
    /// The operator stopped it: where the board stands.
    Stopped(Status),
    /// It would leave the soft limits `(lo, hi)` at `target` mm: not moved.
    OutsideLimits {
        /// Where the axis would have gone, mm.
        target: f64,
        /// The axis' soft limits, mm.
        limits: (f64, f64),
    },
}

/// One relative jog of axis `k` by `d` mm on the board behind `client`.
pub fn jog_by<T: Transport>(
    client: &mut Client<T>,
    cfg: &MachineConfig,
    (k, d): (usize, f64),
    controls: &dyn Controls,
) -> Result<Jogged, SessionError> {
    let t = Duration::from_secs(30);
    let s = client.status(t)?;
    let mut target = to_mm(s.position);
    target[k] += d;
    if let Some((lo, hi)) = cfg.axes[k].soft_limits {
        if target[k] < lo || target[k] > hi {
            return Ok(Jogged::OutsideLimits {
                target: target[k],
                limits: (lo, hi),
            });
        }
    }
    let feed = cfg.axes[k].max_feed.min(MAX_JOG_FEED);
    client.send(
        Command::Move(LinearMove {
            target: Micrometres::axes(target),
            feed: Milli::from_f64(feed).0,
            ramp: 0,
            entry: 0,
            exit: 0,
        }),
        t,
    )?;
    let every = Duration::from_millis(2);
    Ok(match wait_idle(client, controls, every, &mut |_| {})? {
        Ok(s) => Jogged::Done(s),
        Err(s) => Jogged::Stopped(s),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_stop_line_stops_the_running_jog_and_drops_the_lines_typed_before_it() {
        let input = std::io::Cursor::new(b"X 1\nY 2\nstop\nZ 3\n".to_vec());
        let jogs = JogInput::new(input, Arc::new(AtomicBool::new(false)));
        assert_eq!(jogs.next().as_deref(), Some("X 1"));
        // While X 1 runs, the reader's thread delivers the rest (however slowly it is scheduled:
        // up to a minute).
        let mut polled = None;
        for _ in 0..60_000 {
            polled = polled.or(jogs.poll());
            if jogs.waiting.borrow().len() == 1 {
                break;
            }
            std::thread::sleep(Duration::from_millis(1));
        }
        assert_eq!(polled, Some(Operator::Stop), "the stop acts during the jog");
        assert_eq!(
            jogs.next().as_deref(),
            Some("Z 3"),
            "Y 2 was dropped with the stop"
        );
    }

    #[test]
    fn an_interrupt_stops_the_jog_and_ends_the_input() {
        let flag = Arc::new(AtomicBool::new(true));
        let jogs = JogInput::new(std::io::Cursor::new(b"X 1\n".to_vec()), flag);
        assert_eq!(jogs.poll(), Some(Operator::Stop));
        assert_eq!(jogs.next(), None);
    }

    #[test]
    fn jog_lines_are_an_axis_and_a_distance_or_stop_and_anything_else_is_named() {
        assert_eq!(parse_jog_line("  "), Ok(None));
        assert_eq!(parse_jog_line("stop"), Ok(Some(JogLine::Stop)));
        assert_eq!(parse_jog_line("y -0.1"), Ok(Some(JogLine::By(1, -0.1))));
        assert_eq!(parse_jog_line("E 2"), Ok(Some(JogLine::By(3, 2.0))));
        for bad in ["A 1", "X far", "X 1e9", "X NaN", "X 1 2"] {
            let e = parse_jog_line(bad).unwrap_err();
            assert_eq!(e.line, bad, "{e}");
            assert!(e.to_string().starts_with(&format!("`{bad}`: ")), "{e}");
        }
    }
}
