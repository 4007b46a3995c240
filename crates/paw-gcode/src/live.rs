//! The modal machine a line at a time, for senders that stream lines (the GRBL and Marlin
//! front doors, `paw console`): the same interpreter [`crate::parse_bytes`] runs over a file.

use crate::config::MachineConfig;
use crate::interp::State;
use crate::lex::{lex_line, GcodeError};
use crate::{Op, Warning};

/// The modes in force, as Grbl's `$G` reports them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Modes {
    /// The motion mode's G number ×10 (0, 10, 20, 30; G0 before any motion, as on Grbl).
    pub motion: u32,
    /// The arc plane: 0 XY (G17), 1 ZX (G18), 2 YZ (G19).
    pub plane: usize,
    /// G20.
    pub inch: bool,
    /// G91.
    pub relative: bool,
    /// M83 (or G91).
    pub e_relative: bool,
    /// The modal feed, mm/min (0 before any F).
    pub feed: f64,
    /// The modal spindle speed (S).
    pub spindle_speed: f64,
    /// The spindle's M code: 3, 4 or 5.
    pub spindle: u32,
}

/// A G-code interpreter fed one line at a time; modes, position and offsets carry over.
#[derive(Clone)]
pub struct Interpreter {
    st: State,
    name: String,
}

impl Interpreter {
    /// An interpreter for `cfg`, the machine standing at `start` (machine mm). `name` is used
    /// in messages.
    pub fn new(name: &str, cfg: &MachineConfig, start: [f64; 4]) -> Self {
        Self {
            st: State::new(cfg, start),
            name: name.to_string(),
        }
    }

    /// Where the machine stood after each probing move already run (machine mm), in order.
    pub fn set_probes(&mut self, probes: &[[f64; 4]]) {
        self.st.probes = probes.to_vec();
    }

    /// Interprets line `n`: its operations and warnings, or its error, in which case nothing of
    /// it took effect (modes and position are as before it). `line` is the text, or an error
    /// found before lexing (column, message).
    pub fn line(
        &mut self,
        n: usize,
        line: Result<&str, (usize, String)>,
    ) -> Result<(Vec<Op>, Vec<Warning>), GcodeError> {
        let (mut ops, mut warns) = (Vec::new(), Vec::new());
        self.line_into(n, line, (&mut ops, &mut warns))?;
        Ok((ops, warns))
    }

    /// [`Interpreter::line`] appending the line's operations to `ops` and its warnings to
    /// `warns` (buffers the caller keeps between lines); on an error nothing is appended.
    pub fn line_into(
        &mut self,
        n: usize,
        line: Result<&str, (usize, String)>,
        out: (&mut Vec<Op>, &mut Vec<Warning>),
    ) -> Result<(), GcodeError> {
        let err = |(col, msg): (usize, String)| GcodeError {
            file: self.name.clone(),
            line: n,
            col,
            msg,
        };
        let words = line.and_then(lex_line).map_err(err)?;
        self.st.run_line_into(&words, n, out).map_err(err)
    }

    /// Makes arcs into chords only as they are taken ([`Interpreter::take_arcs`]) instead of
    /// among a line's operations: a reader that plans as it goes never holds a whole arc.
    pub fn set_lazy_arcs(&mut self, on: bool) {
        self.st.lazy_arcs = on.then(Vec::new);
    }

    /// The arcs of the last line (with [`Interpreter::set_lazy_arcs`]): each with the index
    /// among the line's operations it comes before (the count of them: after the last).
    pub fn take_arcs(&mut self) -> Vec<(usize, crate::interp::ArcMoves)> {
        self.st
            .lazy_arcs
            .as_mut()
            .map(std::mem::take)
            .unwrap_or_default()
    }

    /// Reads G4's P as seconds, as Grbl does (paw and Marlin read milliseconds).
    pub fn set_dwell_p_seconds(&mut self, on: bool) {
        self.st.p_seconds = on;
    }

    /// Whether the program ended (M2, M30, `%`): later lines are not run.
    pub fn ended(&self) -> bool {
        self.st.ended
    }

    /// Starts a new program after an end (M2/M30): the modes stay, as on Grbl.
    pub fn restart(&mut self) {
        self.st.ended = false;
    }

    /// The planned machine position after every line so far, mm.
    pub fn machine_position(&self) -> [f64; 4] {
        core::array::from_fn(|k| self.st.pos[k] + self.st.offset[k])
    }

    /// The G92 offset per axis (machine = program + offset), mm.
    pub fn offset(&self) -> [f64; 4] {
        self.st.offset
    }

    /// The machine stands at `machine` (mm) — after a stop, an abort, a homing cycle or a
    /// probe the host did not plan — so the next line starts from there; offsets stay.
    pub fn resync(&mut self, machine: [f64; 4]) {
        self.st.pos = core::array::from_fn(|k| machine[k] - self.st.offset[k]);
    }

    /// The configuration in force (M92, M203 … change it).
    pub fn config(&self) -> &MachineConfig {
        &self.st.cfg
    }

    /// Replaces the configuration (a setting written by the sender, `$100=…`).
    pub fn set_config(&mut self, cfg: MachineConfig) {
        self.st.cfg = std::sync::Arc::new(cfg);
    }

    /// The modes in force.
    pub fn modes(&self) -> Modes {
        Modes {
            motion: self.st.motion_code().unwrap_or(0),
            plane: self.st.plane,
            inch: self.st.inch,
            relative: self.st.relative,
            e_relative: self.st.e_relative,
            feed: self.st.feed.unwrap_or(0.0),
            spindle_speed: self.st.spindle_speed,
            spindle: self.st.spindle.m_code(),
        }
    }
}
