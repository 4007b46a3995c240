//! What `paw send` shows while a job runs: a progress bar on a terminal, progress lines off one.

use std::cell::Cell;
use std::time::{Duration, Instant};

use indicatif::ProgressBar;
use paw_host::{Done, Progress};

/// A progress bar on the terminal (hidden with `--quiet`), counting the moves the board has
/// *finished*, with the line it is on and the planned time left; off a terminal, a progress
/// line on stderr each second instead. Notes (M114, probes) and the reason a job stopped go to
/// stderr when there is no bar. Also notes when the first and the last move went out (the
/// link's throughput).
pub struct Bar {
    /// The bar (hidden with `--quiet` or off a terminal).
    pub bar: ProgressBar,
    /// When the first and the last move were sent.
    pub sent: Cell<Option<(Instant, Instant)>>,
    /// Moves sent so far.
    pub sent_moves: Cell<usize>,
    /// How far the board has got.
    pub done: Cell<Done>,
    /// The job's planned duration, s.
    pub total: f64,
    /// Moves in the job.
    pub moves: usize,
    /// Off a terminal: when the last progress line was written.
    pub plain: Option<Cell<Instant>>,
}

impl Bar {
    /// Moves per second between the first move sent and the last (of those sent: a job
    /// stopped early counts what went out).
    pub fn send_rate(&self) -> Option<f64> {
        let (a, b) = self.sent.get()?;
        let t = (b - a).as_secs_f64();
        let moves = self.sent_moves.get();
        (moves > 1 && t > 0.0).then(|| (moves - 1) as f64 / t)
    }

    /// Prints a line above the bar, or on stderr when there is none.
    pub fn say(&self, line: &str) {
        if self.bar.is_hidden() {
            eprintln!("{line}");
        } else {
            self.bar.println(line);
        }
    }
}

impl Progress for Bar {
    fn moved(&self, _: f64, _: f64) {
        self.sent_moves.set(self.sent_moves.get() + 1);
        let now = Instant::now();
        self.sent
            .set(Some(self.sent.get().map_or((now, now), |(a, _)| (a, now))));
    }
    fn progressed(&self, d: &Done) {
        self.done.set(*d);
        self.bar.set_position(d.moves as u64);
        let left = (self.total - d.planned_s).max(0.0);
        let overrides = match d.overrides {
            (100, 100) => String::new(),
            (f, r) => format!(" · feed {f} % rapid {r} %"),
        };
        self.bar.set_message(format!(
            "line {} · {:.1}/{:.1} s planned · {left:.1} s left{overrides}",
            d.line, d.planned_s, self.total
        ));
        if let Some(last) = &self.plain {
            if last.get().elapsed() >= Duration::from_secs(1) {
                last.set(Instant::now());
                eprintln!(
                    "progress: {}/{} moves finished, line {}, {:.1} of {:.1} s planned, {left:.1} s left{overrides}",
                    d.moves, self.moves, d.line, d.planned_s, self.total
                );
            }
        }
    }
    fn note(&self, line: &str) {
        self.say(line);
    }
    fn abandoned(&self, why: &str) {
        if self.bar.is_hidden() {
            eprintln!("{why}");
        }
        self.bar.abandon_with_message(why.to_string());
    }
    fn finished(&self, total: f64) {
        self.done.set(Done {
            moves: self.moves,
            planned_s: total,
            ..self.done.get()
        });
        self.bar
            .finish_with_message(format!("planned {total:.1} s"));
    }
}
