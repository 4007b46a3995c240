//! Checking a G-code program for `paw send` and `paw check` (paw_host::pass): the whole file
//! read once through the interpreter, the lookahead and the board's rules, in bounded memory,
//! with a progress bar on a big file; errors and grouped warnings printed.

use std::io::IsTerminal;
use std::time::Duration;

use anyhow::{anyhow, Result};
use indicatif::{ProgressBar, ProgressStyle};
use paw_host::pass::{self, Outline, Plan, SHOWN_ERRORS};
pub use paw_host::program::{is_stdin, name};

use crate::UsageError;

/// What to do with a check's findings.
#[derive(Debug, Clone, Copy, Default)]
pub struct CheckMode {
    /// Bad lines are skipped (said), not a reason to refuse the file.
    pub lenient: bool,
    /// Print the warnings (a second check of the same file does not repeat them).
    pub warn: bool,
    /// Lay the job out for `--plot`.
    pub timeline: bool,
    /// No progress bar.
    pub quiet: bool,
    /// The check is a send's: a refusal says nothing was sent.
    pub sending: bool,
}

/// Checks `plan`'s whole file; errors (all of them) make it unusable unless `lenient`, and so
/// does a line the board would refuse.
pub fn check(plan: &Plan, mode: CheckMode) -> Result<Outline> {
    let bar = if mode.quiet || !std::io::stderr().is_terminal() {
        ProgressBar::hidden()
    } else {
        let b = ProgressBar::new(std::fs::metadata(&plan.file).map(|m| m.len()).unwrap_or(0));
        b.set_style(
            ProgressStyle::with_template("checking {bar:30} {bytes}/{total_bytes}  {msg}")
                .unwrap_or_else(|_| ProgressStyle::default_bar()),
        );
        b
    };
    let began = std::time::Instant::now();
    let mut shown = false;
    let o = pass::check(plan, &[], mode.timeline, &mut |bytes, lines| {
        // Only a check that takes a while gets a bar.
        let t = began.elapsed();
        if t < Duration::from_millis(300) {
            return;
        }
        if !shown {
            shown = true;
            bar.reset_elapsed();
        }
        bar.set_position(bytes);
        bar.set_message(format!(
            "{lines} lines, {:.0} lines/s",
            lines as f64 / t.as_secs_f64()
        ));
    })
    .map_err(|e| UsageError::new(e.to_string()))?;
    bar.finish_and_clear();
    let file = name(&plan.file);
    if mode.warn {
        for g in &o.warnings.kinds {
            let times = if g.count > 1 {
                format!(" ×{} (first here)", g.count)
            } else {
                String::new()
            };
            let (line, col) = g.at;
            eprintln!("{file}:{line}:{col}: warning: {}{times}", g.msg);
        }
        if o.warnings.others > 0 {
            eprintln!("{file}: and {} warnings of other kinds", o.warnings.others);
        }
    }
    for e in &o.shown_errors {
        if mode.lenient {
            eprintln!("{e} (line skipped: --lenient)");
        } else {
            eprintln!("{e}");
        }
    }
    if o.errors > SHOWN_ERRORS {
        eprintln!("{file}: and {} more errors", o.errors - SHOWN_ERRORS);
    }
    let then = if mode.sending { ": nothing sent" } else { "" };
    if o.errors > 0 && !mode.lenient {
        return Err(anyhow!("{} error(s) in {file}{then}", o.errors));
    }
    if let Some((line, code)) = o.refused {
        return Err(anyhow!(
            "{file}:{line}: the board would refuse this line ({code:?}){then}"
        ));
    }
    if let Some(n) = plan.from_line {
        if n == 0 || n > o.last_op_line {
            return Err(UsageError::arg(
                "--from-line",
                paw_gcode::resume::ResumeError::NoSuchLine {
                    line: n,
                    last: o.last_op_line,
                },
            )
            .into());
        }
    }
    Ok(o)
}
