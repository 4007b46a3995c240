//! Reading a program a line at a time from any reader, within paw's limits, and planning it as
//! it is read ([`Planner`]): memory stays bounded whatever the file's size — a line, the
//! lookahead's window and the steps ready to run, never the program.

use std::io::BufRead;

use crate::interp::{MAX_FILE_BYTES, MAX_LINE_BYTES};
use crate::job::{configure, Step};
use crate::lex::GcodeError;
use crate::resume::Resume;
use crate::stream::Streamer;
use crate::{Interpreter, MachineConfig, Op, Warning};

/// Why reading stopped before the end of the program.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ReadError {
    /// The reader failed.
    #[error("{name}: {source}")]
    Io {
        /// The program's name in messages.
        name: String,
        /// What the system said.
        source: std::io::Error,
    },
    /// A line longer than [`MAX_LINE_BYTES`]: reading stopped there.
    #[error("{name}:{line}:1: the line is longer than {MAX_LINE_BYTES} bytes (4 MiB), the longest paw reads: reading stopped here")]
    LineTooLong {
        /// The program's name in messages.
        name: String,
        /// Its line.
        line: usize,
    },
    /// More than `limit` bytes from a reader that is not a regular file (a pipe, a FIFO, a
    /// device): reading stopped there.
    #[error("{name}: more than {limit} bytes from a source that is not a regular file, the most paw reads from one: reading stopped at line {line}")]
    TooLarge {
        /// The program's name in messages.
        name: String,
        /// The limit, bytes.
        limit: u64,
        /// The line reading stopped at.
        line: usize,
    },
}

/// Lines of a reader ended by LF, CR LF or a lone CR, each checked for length and UTF-8.
pub struct LineReader<R> {
    inner: R,
    name: String,
    buf: Vec<u8>,
    line: usize,
    bytes: u64,
    limit: Option<u64>,
    /// The last line ended in CR: an LF first on the next is part of its end.
    after_cr: bool,
    failed: bool,
}

impl<R: BufRead> LineReader<R> {
    /// Lines of a regular file (no limit on its size: it is read a line at a time). `name` is
    /// used in messages.
    pub fn file(name: &str, inner: R) -> Self {
        Self {
            inner,
            name: name.to_string(),
            buf: Vec::new(),
            line: 0,
            bytes: 0,
            limit: None,
            after_cr: false,
            failed: false,
        }
    }

    /// Lines of a pipe, FIFO or device: at most [`MAX_FILE_BYTES`] are read.
    pub fn stream(name: &str, inner: R) -> Self {
        Self::limited(name, inner, MAX_FILE_BYTES as u64)
    }

    fn limited(name: &str, inner: R, limit: u64) -> Self {
        Self {
            limit: Some(limit),
            ..Self::file(name, inner)
        }
    }

    /// Bytes read so far.
    pub fn bytes(&self) -> u64 {
        self.bytes
    }

    /// The next line: its number (1-based) and its text, or where it stops being text (column,
    /// message). `None` at the end; after an `Err`, nothing more is read.
    #[allow(clippy::type_complexity)]
    pub fn next_line(
        &mut self,
    ) -> Option<Result<(usize, Result<&str, (usize, String)>), ReadError>> {
        if self.failed {
            return None;
        }
        match self.fill() {
            Ok(false) => None,
            Ok(true) => {
                // A UTF-8 byte-order mark (some Windows editors write one) is not text.
                let bom = if self.line == 1 && self.buf.starts_with(BOM) {
                    BOM.len()
                } else {
                    0
                };
                Some(Ok((self.line, text(&self.buf[bom..]))))
            }
            Err(e) => {
                self.failed = true;
                Some(Err(e))
            }
        }
    }

    /// Reads the next line into `buf`; false at the end.
    fn fill(&mut self) -> Result<bool, ReadError> {
        self.buf.clear();
        let mut any = false;
        loop {
            let avail = self.inner.fill_buf().map_err(|source| ReadError::Io {
                name: self.name.clone(),
                source,
            })?;
            if avail.is_empty() {
                if any {
                    self.line += 1;
                }
                return Ok(any);
            }
            if std::mem::take(&mut self.after_cr) && avail[0] == b'\n' {
                self.inner.consume(1);
                self.count(1)?;
                continue;
            }
            any = true;
            let (take, end) = match memchr::memchr2(b'\n', b'\r', avail) {
                Some(i) => (i, Some(avail[i])),
                None => (avail.len(), None),
            };
            if self.buf.len() + take > MAX_LINE_BYTES {
                return Err(ReadError::LineTooLong {
                    name: self.name.clone(),
                    line: self.line + 1,
                });
            }
            self.buf.extend_from_slice(&avail[..take]);
            let used = take + usize::from(end.is_some());
            self.inner.consume(used);
            self.count(used)?;
            if let Some(b) = end {
                self.after_cr = b == b'\r';
                self.line += 1;
                return Ok(true);
            }
        }
    }

    fn count(&mut self, n: usize) -> Result<(), ReadError> {
        self.bytes += n as u64;
        match self.limit {
            Some(limit) if self.bytes > limit => Err(ReadError::TooLarge {
                name: self.name.clone(),
                limit,
                line: self.line + 1,
            }),
            _ => Ok(()),
        }
    }
}

/// A line's bytes as text, or the column where they stop being UTF-8.
fn text(line: &[u8]) -> Result<&str, (usize, String)> {
    std::str::from_utf8(line).map_err(|e| {
        let good = &line[..e.valid_up_to()];
        let col = String::from_utf8_lossy(good).chars().count() + 1;
        (
            col,
            "not UTF-8 text (a binary file, or another encoding?)".to_string(),
        )
    })
}

/// What planning a program as it is read yields, in order.
#[derive(Debug)]
// Nearly every event is a step: boxing it would add an allocation per move and save nothing.
#[allow(clippy::large_enum_variant)]
pub enum Event {
    /// A step to run, from G-code line `.1`.
    Step(Step, usize),
    /// A line paw could not run (nothing of it took effect).
    Error(GcodeError),
    /// A code paw skipped.
    Warning(Warning),
    /// Reading stopped: nothing more follows.
    Stopped(ReadError),
}

/// The UTF-8 byte-order mark, skipped at the start of a file.
pub(crate) const BOM: &[u8] = b"\xEF\xBB\xBF";

/// A program planned as it is read: lines → the interpreter → the lookahead → steps, with the
/// configuration sent first. What it holds is a line's operations, the lookahead's window of
/// moves (see [`Streamer::exact`]) and the steps ready to run.
pub struct Planner<R> {
    lines: LineReader<R>,
    interp: Interpreter,
    streamer: Streamer,
    resume: Option<Resume>,
    pending: std::collections::VecDeque<Event>,
    /// A probing cycle was handed out: no line after it is read until the next call, so that
    /// [`Planner::probed`] can say where it stopped first.
    after_probe: bool,
    done: bool,
    last_op_line: usize,
    /// A line's operations and warnings (buffers kept between lines).
    ops: Vec<Op>,
    warns: Vec<Warning>,
}

impl<R: BufRead> Planner<R> {
    /// Plans `lines` for `cfg` on a board ticking at `tick_hz`, the machine standing at `start`
    /// (mm), after the first probing moves ended at `probes` (mm, in order).
    pub fn new(
        lines: LineReader<R>,
        cfg: &MachineConfig,
        tick_hz: u32,
        (start, probes): ([f64; 4], &[[f64; 4]]),
    ) -> Self {
        let mut interp = Interpreter::new(&lines.name, cfg, start);
        interp.set_probes(probes);
        interp.set_lazy_arcs(true);
        let pending = configure(cfg, tick_hz)
            .into_iter()
            .map(|c| Event::Step(Step::Send(c, None), 0))
            .collect();
        Self {
            lines,
            interp,
            streamer: Streamer::exact(cfg, tick_hz),
            resume: None,
            pending,
            after_probe: false,
            done: false,
            last_op_line: 0,
            ops: Vec::new(),
            warns: Vec::new(),
        }
    }

    /// Runs the program from line `line` on, the machine standing at `at` (see
    /// [`crate::resume::from_line`]).
    pub fn from_line(mut self, line: usize, at: [f64; 4]) -> Self {
        self.resume = Some(Resume::new(self.interp.config(), line, at));
        self
    }

    /// A probing move ended at `at` (machine mm): the lines after it are planned from there.
    pub fn probed(&mut self, at: [f64; 4]) {
        self.interp.resync(at);
    }

    /// Bytes read so far.
    pub fn bytes(&self) -> u64 {
        self.lines.bytes()
    }

    /// Reads no more: the moves waiting in the lookahead are planned to rest and handed out,
    /// then the program ends (what a sender does at a line it cannot run).
    pub fn end(&mut self) {
        if !self.done {
            self.finish();
        }
    }

    /// Lines read so far.
    pub fn lines(&self) -> usize {
        self.lines.line
    }

    /// The last line that gave an operation, so far.
    pub fn last_op_line(&self) -> usize {
        self.last_op_line
    }

    /// Holds `M350` on axes whose config names no driver to the board's `drivers`.
    pub fn set_board_drivers(&mut self, drivers: [paw_hal::Driver; 4]) {
        self.interp.set_board_drivers(drivers);
    }

    /// The work offsets in force after the lines read so far.
    pub fn offsets(&self) -> crate::wcs::Offsets {
        self.interp.offsets()
    }

    /// The first move whose feed the board's step rate capped, so far.
    pub fn step_rate_cap(&self) -> Option<crate::lookahead::StepRateCap> {
        self.streamer.step_rate_cap()
    }

    /// The next event; `None` at the end of the program.
    pub fn next_event(&mut self) -> Option<Event> {
        loop {
            if let Some(e) = self.pending.pop_front() {
                return Some(e);
            }
            // Looked at in place, then moved once into the event.
            if let Some((step, _)) = self.streamer.peek() {
                if matches!(
                    step,
                    Step::Cycle {
                        command: paw_proto::msg::Command::Probe(_),
                        ..
                    }
                ) {
                    self.after_probe = true;
                }
                return self
                    .streamer
                    .pop()
                    .map(|(step, line)| Event::Step(step, line));
            }
            if std::mem::take(&mut self.after_probe) {
                // The caller has had the probe's step: read on at its next call.
                continue;
            }
            if self.done {
                return None;
            }
            self.read_line();
        }
    }

    /// Reads and plans one line (or ends the program).
    fn read_line(&mut self) {
        let next = if self.interp.ended() {
            None
        } else {
            self.lines.next_line()
        };
        let (n, line) = match next {
            None => return self.finish(),
            Some(Err(e)) => {
                self.pending.push_back(Event::Stopped(e));
                return self.finish();
            }
            Some(Ok(l)) => l,
        };
        let (mut ops, mut warns) = (
            std::mem::take(&mut self.ops),
            std::mem::take(&mut self.warns),
        );
        match self.interp.line_into(n, line, (&mut ops, &mut warns)) {
            Ok(()) => {
                self.pending.extend(warns.drain(..).map(Event::Warning));
                let arcs = self.interp.take_arcs();
                if !ops.is_empty() || !arcs.is_empty() {
                    self.last_op_line = n;
                }
                if arcs.is_empty() {
                    // Nearly every line: its operations in order, nothing between them.
                    for op in ops.drain(..) {
                        self.push(op, n);
                    }
                    (self.ops, self.warns) = (ops, warns);
                    return;
                }
                // An arc's chords are made one at a time as they are planned.
                let mut arcs = arcs.into_iter().peekable();
                for (i, op) in ops.drain(..).enumerate() {
                    while let Some((_, moves)) = arcs.next_if(|a| a.0 <= i) {
                        moves.for_each(|m| self.push(Op::Move(m), n));
                    }
                    self.push(op, n);
                }
                for (_, moves) in arcs {
                    moves.for_each(|m| self.push(Op::Move(m), n));
                }
            }
            Err(e) => self.pending.push_back(Event::Error(e)),
        }
        (self.ops, self.warns) = (ops, warns);
    }

    fn push(&mut self, op: Op, line: usize) {
        match &mut self.resume {
            Some(r) => {
                let s = &mut self.streamer;
                r.push(op, line, &mut |op, l| s.push(&op, l));
            }
            None => self.streamer.push(&op, line),
        }
    }

    fn finish(&mut self) {
        if let Some(mut r) = self.resume.take() {
            let s = &mut self.streamer;
            r.finish(&mut |op, l| s.push(&op, l));
        }
        self.streamer.flush();
        self.done = true;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lines(bytes: &[u8]) -> Vec<Result<(usize, String), String>> {
        let mut r = LineReader::file("t.gcode", bytes);
        let mut out = Vec::new();
        while let Some(l) = r.next_line() {
            out.push(match l {
                Ok((n, Ok(t))) => Ok((n, t.to_string())),
                Ok((n, Err((c, m)))) => Err(format!("{n}:{c}: {m}")),
                Err(e) => Err(e.to_string()),
            });
        }
        out
    }

    #[test]
    fn lines_end_in_lf_cr_lf_or_a_lone_cr_and_the_last_needs_no_end() {
        let got = lines(b"a\nb\r\nc\rd\r\n\ne");
        let want: Vec<_> = ["a", "b", "c", "d", "", "e"]
            .iter()
            .enumerate()
            .map(|(i, t)| Ok((i + 1, t.to_string())))
            .collect();
        assert_eq!(got, want);
        assert!(lines(b"").is_empty());
        assert_eq!(lines(b"\n"), vec![Ok((1, String::new()))]);
    }

    #[test]
    fn a_cr_lf_split_across_reads_is_one_line_end() {
        let data: &[u8] = b"G1 X1\r\nG1 X2\r\n";
        // A reader that hands out one byte at a time.
        let r = std::io::BufReader::with_capacity(1, data);
        let mut l = LineReader::file("t.gcode", r);
        let mut n = 0;
        while let Some(Ok((k, Ok(t)))) = l.next_line() {
            n = k;
            assert!(t.starts_with("G1 X"), "{t:?}");
        }
        assert_eq!(n, 2);
    }

    #[test]
    fn a_line_that_is_not_utf8_is_an_error_at_its_column_and_reading_goes_on() {
        let got = lines(b"G1 X1\nG1 \xff\nG1 X2\n");
        assert_eq!(
            got[1],
            Err("2:4: not UTF-8 text (a binary file, or another encoding?)".into())
        );
        assert_eq!(got[2], Ok((3, "G1 X2".into())));
    }

    #[test]
    fn a_line_over_the_limit_stops_reading_with_an_error_naming_the_limit() {
        let mut data = b"G1 X1\n".to_vec();
        data.extend(std::iter::repeat_n(b'(', MAX_LINE_BYTES + 1));
        let got = lines(&data);
        assert_eq!(got.len(), 2);
        let e = got[1].clone().unwrap_err();
        assert!(
            e.contains("t.gcode:2:1") && e.contains("4194304 bytes"),
            "{e}"
        );
    }

    /// Every step and error of `text` as a [`Planner`] gives them.
    fn planned(text: &str, cfg: &MachineConfig) -> (Vec<(Step, usize)>, Vec<String>) {
        let mut p = Planner::new(
            LineReader::file("t.gcode", text.as_bytes()),
            cfg,
            200_000,
            ([0.0; 4], &[]),
        );
        let (mut steps, mut errors) = (Vec::new(), Vec::new());
        while let Some(e) = p.next_event() {
            match e {
                Event::Step(s, l) => steps.push((s, l)),
                Event::Error(e) => errors.push(e.to_string()),
                _ => {}
            }
        }
        (steps, errors)
    }

    #[test]
    fn arcs_made_into_chords_as_they_are_planned_give_the_steps_of_the_whole_program() {
        let mut cfg = MachineConfig::default();
        cfg.axes[0].soft_limits = Some((-50.0, 50.0));
        let text = "G21 G90 G1 X10 F600\nG2 X10 Y0 I-10 J0 Z2 E1\nG18 G3 X0 Z0 I-5 K-1\n\
                    G17 G92 X5\nG2 X-5 Y0 I-5 J0 M3\nG2 X-5 Y0 I40 J0\nG1 X0 Y0\n";
        let (steps, errors) = planned(text, &cfg);
        let prog = crate::parse_program("t.gcode", text, &cfg);
        let job = crate::job::build(&prog, &cfg, 200_000);
        let whole: Vec<(Step, usize)> = job.steps.into_iter().zip(job.lines).collect();
        assert!(steps == whole, "a step differs");
        // The arc that leaves the soft limits on its way is refused whole, at its line.
        assert_eq!(errors.len(), 1, "{errors:?}");
        assert!(
            errors[0].starts_with("t.gcode:6:") && errors[0].contains("soft limits"),
            "{errors:?}"
        );
        assert_eq!(prog.errors.len(), 1);
        assert!(
            steps.iter().filter(|s| s.1 == 2).count() > 50,
            "the helix has its chords"
        );
    }

    #[test]
    fn a_stream_stops_past_its_limit_and_names_it() {
        let zeros = std::io::Read::take(std::io::repeat(b'\n'), 1 << 20);
        let mut r = LineReader::limited("<stdin>", std::io::BufReader::new(zeros), 1000);
        let mut last = None;
        while let Some(l) = r.next_line() {
            if let Err(e) = l {
                last = Some(e.to_string());
            }
        }
        let e = last.expect("an error");
        assert!(
            e.contains("more than 1000 bytes") && e.contains("line 1001"),
            "{e}"
        );
    }
}
