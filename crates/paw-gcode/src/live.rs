//! The modal machine a line at a time, for senders that stream lines (the GRBL and Marlin
//! front doors, `paw console`): the same interpreter [`crate::parse_bytes`] runs over a file.

use crate::config::MachineConfig;
use crate::interp::State;
use crate::lex::{lex_line_into, GcodeError, Word};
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
    /// The coordinate system: 0 = G54 … 8 = G59.3.
    pub system: usize,
    /// G99 (canned cycles retract to R) rather than G98.
    pub retract_to_r: bool,
    /// The tool length offset (G43.1), mm: 0 is G49.
    pub tool_length: f64,
    /// G93 (inverse time) rather than G94.
    pub inverse_time: bool,
}

/// The column of a `*` outside comments, if the line has one.
fn star_column(text: &str) -> Option<usize> {
    let mut depth = false;
    for (i, c) in text.chars().enumerate() {
        match c {
            ';' if !depth => return None,
            '(' => depth = true,
            ')' => depth = false,
            '*' if !depth => return Some(i + 1),
            _ => {}
        }
    }
    None
}

/// A G-code interpreter fed one line at a time; modes, position and offsets carry over.
#[derive(Clone)]
pub struct Interpreter {
    st: State,
    name: String,
    /// The words of the line being run (a buffer kept from line to line).
    words: Vec<Word>,
}

impl Interpreter {
    /// An interpreter for `cfg`, the machine standing at `start` (machine mm). `name` is used
    /// in messages.
    pub fn new(name: &str, cfg: &MachineConfig, start: [f64; 4]) -> Self {
        Self {
            st: State::new(cfg, start),
            name: name.to_string(),
            words: Vec::with_capacity(16),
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
        if line.as_ref().is_ok_and(|t| t.trim() == "%") {
            // RS-274/NGC's program delimiters: the first `%` starts the program, the second
            // ends it (what follows is not read).
            self.st.ended = self.st.percent;
            self.st.percent = true;
            return Ok(());
        }
        if self.st.dialect == crate::Dialect::Grbl {
            if let Ok(t) = line {
                if let Some(col) = star_column(t) {
                    return Err(err((
                        col,
                        "`*` is not G-code in Grbl's reading (checksums are Marlin's)".into(),
                    )));
                }
            }
        }
        let mut words = std::mem::take(&mut self.words);
        let lexed = line.and_then(|t| lex_line_into(t, &mut words));
        let r = lexed.and_then(|()| self.st.run_line_into(&words, n, out));
        self.words = words;
        r.map_err(err)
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

    /// Holds `M350` on axes whose config names no driver to the board's `drivers`.
    pub fn set_board_drivers(&mut self, drivers: [paw_hal::Driver; 4]) {
        self.st.board_drivers = Some(drivers);
    }

    /// Reads the codes the dialects differ on as `dialect` does (G28, G30, G4's P: docs/gcode.md).
    pub fn set_dialect(&mut self, dialect: crate::Dialect) {
        self.st.dialect = dialect;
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

    /// The total work offset per axis (machine = program + offset: the active coordinate
    /// system, G92 and the tool length), mm — Grbl's `WCO:`.
    pub fn offset(&self) -> [f64; 4] {
        self.st.offset
    }

    /// The offsets in force, each on its own (`$#`).
    pub fn offsets(&self) -> crate::wcs::Offsets {
        self.st.off
    }

    /// Takes over another interpreter's offsets (a door's new session after a reset keeps the
    /// coordinate systems); the machine stays where it is.
    pub fn set_offsets(&mut self, off: crate::wcs::Offsets) {
        self.st.change_offsets(|o| *o = off);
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
            system: self.st.off.active,
            retract_to_r: self.st.retract_to_r,
            tool_length: self.st.off.tool_length,
            inverse_time: self.st.inverse_time,
        }
    }
}
