//! The modal machine: words to operations in machine millimetres.

use crate::arc::Arc;
use crate::config::MachineConfig;
use crate::lex::{GcodeError, Word};

/// Axis letters in order.
pub const AXIS_LETTERS: [char; 4] = ['X', 'Y', 'Z', 'E'];

/// One straight move in machine coordinates (mm).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Move {
    /// Start position.
    pub from: [f64; 4],
    /// End position.
    pub to: [f64; 4],
    /// Feed, mm/min (rapids use the axes' maximum).
    pub feed: f64,
    /// G0.
    pub rapid: bool,
    /// Blend fraction in force (0 = acceleration-limited).
    pub ramp: f64,
    /// Source line.
    pub line: usize,
}

/// What a program asks the machine to do, in order.
#[derive(Debug, Clone, PartialEq)]
pub enum Op {
    /// A straight move (arcs arrive as several).
    Move(Move),
    /// G4: wait this many seconds.
    Dwell(f64),
    /// M92/M350/M203/M204 changed the machine configuration to this.
    Configure(Box<MachineConfig>),
    /// M400: wait until all moves are done.
    Wait,
    /// M112.
    EmergencyStop,
    /// M17 (true) / M18, M84 (false).
    Motors(bool),
    /// M0 (and M1, `optional`): pause after the moves before it until the operator resumes.
    Pause {
        /// M1: only with optional stops on.
        optional: bool,
    },
    /// M220 S: the feed override, percent (sent when the stream reaches it).
    FeedOverride(u8),
    /// M114: report the position (planned, mm) at this point.
    Report([f64; 4]),
    /// G28 on axes with switches: home them, one after another in this order (each ends at its
    /// `home_position`).
    Home(Vec<usize>),
    /// G38.2–G38.5: move towards `mv.to` until the probe closes (or opens, `away`); `require`
    /// (G38.2, G38.4): no contact is an error.
    Probe {
        /// The move if the probe never changes.
        mv: Move,
        /// Until the probe opens (G38.4, G38.5).
        away: bool,
        /// No contact is an error (G38.2, G38.4).
        require: bool,
    },
    /// A tool output (M3/M4/M5/S, M7/M8/M9, M106/M107, M280), in queue order with the moves.
    Tool {
        /// Which output.
        tool: paw_hal::Tool,
        /// Its value (duty in 1/65 535, on/off, or servo pulse µs).
        value: u16,
        /// Laser mode: power follows the path speed.
        laser: bool,
    },
}

/// A code paw accepts and skips, with why.
#[derive(Debug, Clone, PartialEq)]
pub struct Warning {
    /// Line.
    pub line: usize,
    /// Column.
    pub col: usize,
    /// Message.
    pub msg: String,
}

/// A parsed program.
#[derive(Debug, Clone, Default)]
pub struct Program {
    /// The operations.
    pub ops: Vec<Op>,
    /// The line each operation came from, 1-based (parallel to `ops`).
    pub lines: Vec<usize>,
    /// Codes skipped.
    pub warnings: Vec<Warning>,
    /// Every error (a program with errors sends nothing unless lenient).
    pub errors: Vec<GcodeError>,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Motion {
    Rapid,
    Linear,
    Cw,
    Ccw,
    /// A canned cycle: G81, G82 or G83 (its number ×10).
    Drill(i64),
}

/// Whose reading of the codes that differ between the dialects paw speaks.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Dialect {
    /// `paw send`'s: G28 homes, G30 goes to the G30.1 position, G4 P is milliseconds.
    #[default]
    Paw,
    /// Grbl 1.1's (the GRBL door): G28 and G30 go to their stored positions, G4 P is seconds.
    Grbl,
    /// Marlin's (the Marlin door): G28 homes, G30 is bed probing (skipped).
    Marlin,
}

/// The modal machine's state between lines.
#[derive(Clone)]
pub(crate) struct State {
    /// Shared until a line changes it (M92, M203 …; through [`State::cfg_mut`]).
    pub(crate) cfg: std::sync::Arc<MachineConfig>,
    /// What the line being run changed of the configuration and the offsets, as they were
    /// before it (kept only once it changes them: most lines change neither), for an error
    /// to restore.
    undo: (
        Option<std::sync::Arc<MachineConfig>>,
        Option<crate::wcs::Offsets>,
    ),
    /// Logical position (what the program's coordinates mean), mm.
    pub(crate) pos: [f64; 4],
    /// The offsets in force (work coordinate systems, G92, tool length).
    pub(crate) off: crate::wcs::Offsets,
    /// Their total, per axis: machine = logical + offset.
    pub(crate) offset: [f64; 4],
    /// G99: canned cycles retract to R (G98, the default: to the Z before the cycles began).
    pub(crate) retract_to_r: bool,
    /// The canned cycle in force: its sticky words and the Z before the cycles began.
    pub(crate) drill: Option<crate::drill::Sticky>,
    /// Whose reading of the codes that differ between dialects (G28, G30, G4 P).
    pub(crate) dialect: Dialect,
    pub(crate) inch: bool,
    pub(crate) relative: bool,
    pub(crate) e_relative: bool,
    pub(crate) plane: usize,
    pub(crate) motion: Option<Motion>,
    pub(crate) feed: Option<f64>,
    /// Column of the F word that set `feed` (for errors about the feed).
    pub(crate) feed_col: usize,
    /// G93: F is the inverse of each move's time (1/min), given on every feed line.
    pub(crate) inverse_time: bool,
    /// This line's feed, mm/min, where it is not the modal one (G93's, from its F and the
    /// motion's length).
    pub(crate) line_feed: Option<f64>,
    pub(crate) spindle: crate::tools::Spindle,
    /// The modal spindle speed (S).
    pub(crate) spindle_speed: f64,
    pub(crate) ended: bool,
    /// A `%` line was read: the next one ends the program.
    pub(crate) percent: bool,
    /// Where the machine stood after each probing move already run (machine mm), in order:
    /// a probe with a result continues from there; one without, from its target.
    pub(crate) probes: Vec<[f64; 4]>,
    /// Probing moves seen so far.
    pub(crate) probe_count: usize,
    /// The board's drivers, for axes whose config leaves the driver to the board (M350 is
    /// held to what they can select).
    pub(crate) board_drivers: Option<[paw_hal::Driver; 4]>,
    /// G93's F on this line (1/min), if one was given.
    pub(crate) inverse: Option<f64>,
    /// Arcs made into chords only as they are planned ([`crate::Planner`]): each checked
    /// whole here, then kept as its [`ArcMoves`] and where it goes among the line's operations.
    pub(crate) lazy_arcs: Option<Vec<(usize, ArcMoves)>>,
}

/// The farthest machine position a board can address: ±(2³¹ − 1) µm.
pub const MAX_POSITION_MM: f64 = 2_147_483.647;
/// The slowest and fastest feeds a move can carry to a board, mm/min (thousandths of mm/min
/// on the wire).
pub const MIN_FEED: f64 = 0.001;
/// See [`MIN_FEED`].
pub const MAX_FEED: f64 = 1.0e6;
/// The longest dwell, s.
pub const MAX_DWELL_S: f64 = 86_400.0;
/// The longest one move may take, s: 12 h, inside what a board times a segment in (2³¹ profile
/// ticks: 23.8 h at the STM32's 25 kHz profile rate).
pub const MAX_MOVE_S: f64 = 43_200.0;
/// The farthest step a board's step counter holds, ±2³⁰.
pub const MAX_STEPS: f64 = paw_hal::MAX_STEPS as f64;
/// The most moves one line may expand to (an arc's chords).
pub const MAX_OPS_PER_LINE: usize = 10_000;

/// The largest G-code file paw reads, bytes.
pub const MAX_FILE_BYTES: usize = 256 * 1024 * 1024;
/// The longest line paw reads, bytes.
pub const MAX_LINE_BYTES: usize = 4 * 1024 * 1024;

/// Lines of a file ended by LF, CR LF or a lone CR (old Mac files, some senders).
fn split_lines(bytes: &[u8]) -> impl Iterator<Item = &[u8]> {
    let mut rest = bytes;
    std::iter::from_fn(move || {
        if rest.is_empty() {
            return None;
        }
        let end = rest
            .iter()
            .position(|&b| b == b'\n' || b == b'\r')
            .unwrap_or(rest.len());
        let line = &rest[..end];
        let skip = match (rest.get(end), rest.get(end + 1)) {
            (Some(b'\r'), Some(b'\n')) => 2,
            (Some(_), _) => 1,
            (None, _) => 0,
        };
        rest = &rest[end + skip..];
        Some(line)
    })
}

/// Parses a whole file's bytes: lines may end in LF, CR LF or CR; a line that is not UTF-8, or
/// longer than [`MAX_LINE_BYTES`], is an error at its line and column, as is a file larger than
/// [`MAX_FILE_BYTES`] (then nothing is parsed). `name` is used in messages. The machine starts
/// at 0 on every axis.
pub fn parse_bytes(name: &str, bytes: &[u8], cfg: &MachineConfig) -> Program {
    parse_bytes_from(name, bytes, cfg, [0.0; 4])
}

/// [`parse_bytes`] for a machine that starts at `start` (mm, the board's position): relative
/// moves, lookahead and limits all begin there.
pub fn parse_bytes_from(name: &str, bytes: &[u8], cfg: &MachineConfig, start: [f64; 4]) -> Program {
    parse_bytes_probed(name, bytes, cfg, start, &[])
}

/// [`parse_bytes_from`] after the first probing moves of the file have run: `probes` are where
/// the machine stood after each (machine mm), and the program after them continues from there.
pub fn parse_bytes_probed(
    name: &str,
    bytes: &[u8],
    cfg: &MachineConfig,
    start: [f64; 4],
    probes: &[[f64; 4]],
) -> Program {
    let mut prog = Program::default();
    if bytes.len() > MAX_FILE_BYTES {
        prog.errors.push(GcodeError {
            file: name.to_string(),
            line: 1,
            col: 1,
            msg: format!(
                "the file has {} bytes; paw reads at most {MAX_FILE_BYTES} (256 MiB)",
                bytes.len()
            ),
        });
        return prog;
    }
    let bytes = bytes.strip_prefix(crate::source::BOM).unwrap_or(bytes);
    let lines = split_lines(bytes).map(|line| {
        if line.len() > MAX_LINE_BYTES {
            return Err((
                1,
                format!(
                    "the line has {} bytes; paw reads at most {MAX_LINE_BYTES} (4 MiB) per line",
                    line.len()
                ),
            ));
        }
        std::str::from_utf8(line).map_err(|e| {
            let good = &line[..e.valid_up_to()];
            let col = String::from_utf8_lossy(good).chars().count() + 1;
            (
                col,
                "not UTF-8 text (a binary file, or another encoding?)".to_string(),
            )
        })
    });
    parse_lines(name, lines, cfg, prog, (start, probes))
}

/// Parses a whole file. `name` is used in messages.
pub fn parse_program(name: &str, text: &str, cfg: &MachineConfig) -> Program {
    parse_bytes(name, text.as_bytes(), cfg)
}

fn parse_lines<'a>(
    name: &str,
    lines: impl Iterator<Item = Result<&'a str, (usize, String)>>,
    cfg: &MachineConfig,
    mut prog: Program,
    (start, probes): ([f64; 4], &[[f64; 4]]),
) -> Program {
    let mut it = crate::Interpreter::new(name, cfg, start);
    it.set_probes(probes);
    for (i, line) in lines.enumerate() {
        if it.ended() {
            break;
        }
        let n = i + 1;
        match it.line(n, line) {
            Ok((ops, warns)) => {
                prog.lines.extend(std::iter::repeat_n(n, ops.len()));
                prog.ops.extend(ops);
                prog.warnings.extend(warns);
            }
            Err(e) => prog.errors.push(e),
        }
    }
    prog
}

impl State {
    /// A machine standing at `start` (mm) in the default modes.
    pub(crate) fn new(cfg: &MachineConfig, start: [f64; 4]) -> Self {
        let off = crate::wcs::Offsets {
            stored: cfg.offsets,
            ..Default::default()
        };
        let offset = off.total();
        Self {
            cfg: std::sync::Arc::new(cfg.clone()),
            undo: (None, None),
            pos: core::array::from_fn(|k| start[k] - offset[k]),
            off,
            offset,
            retract_to_r: false,
            drill: None,
            dialect: Dialect::Paw,
            inch: false,
            relative: false,
            e_relative: false,
            plane: 0,
            motion: None,
            feed: None,
            feed_col: 1,
            inverse_time: false,
            line_feed: None,
            spindle: crate::tools::Spindle::Off,
            spindle_speed: 0.0,
            ended: false,
            percent: false,
            probes: Vec::new(),
            probe_count: 0,
            lazy_arcs: None,
            inverse: None,
            board_drivers: None,
        }
    }

    /// Runs one line's words, appending its operations to `ops` and its warnings to `warns`
    /// (buffers a streaming reader keeps); on an error they, and the state, are as before the
    /// line.
    pub(crate) fn run_line_into(
        &mut self,
        words: &[Word],
        line: usize,
        (ops, warns): (&mut Vec<Op>, &mut Vec<Warning>),
    ) -> Result<(), (usize, String)> {
        let (n_ops, n_warns) = (ops.len(), warns.len());
        let n_arcs = self.lazy_arcs.as_ref().map_or(0, Vec::len);
        let before = StateSnapshot::of(self);
        // `undo` is empty between lines: filled only by a line that changes what it keeps.
        match crate::line::line_ops(self, words, line, ops, warns) {
            Ok(()) => {
                // Emptied in place (a `take` would copy the offsets out to drop them).
                if self.undo.0.is_some() {
                    self.undo.0 = None;
                }
                if self.undo.1.is_some() {
                    self.undo.1 = None;
                }
                Ok(())
            }
            Err(e) => {
                before.restore(self);
                if let Some(cfg) = self.undo.0.take() {
                    self.cfg = cfg;
                }
                if let Some(off) = self.undo.1.take() {
                    self.off = off;
                }
                ops.truncate(n_ops);
                warns.truncate(n_warns);
                if let Some(a) = &mut self.lazy_arcs {
                    a.truncate(n_arcs);
                }
                Err(e)
            }
        }
    }

    /// The configuration, to change (the one before the line kept first, for an error).
    pub(crate) fn cfg_mut(&mut self) -> &mut MachineConfig {
        if self.undo.0.is_none() {
            self.undo.0 = Some(self.cfg.clone());
        }
        std::sync::Arc::make_mut(&mut self.cfg)
    }

    /// The motion mode as its G number ×10 (0 G0, 10 G1, 20 G2, 30 G3), if one is set.
    pub(crate) fn motion_code(&self) -> Option<u32> {
        self.motion.map(|m| match m {
            Motion::Rapid => 0,
            Motion::Linear => 10,
            Motion::Cw => 20,
            Motion::Ccw => 30,
            Motion::Drill(c) => c as u32,
        })
    }

    /// The machine position (mm) the program stands at.
    pub(crate) fn machine(&self) -> [f64; 4] {
        core::array::from_fn(|k| self.pos[k] + self.offset[k])
    }

    /// Millimetres per program unit (25.4 under G20).
    pub(crate) fn unit(&self) -> f64 {
        if self.inch {
            25.4
        } else {
            1.0
        }
    }

    /// Changes the offsets; the machine stays where it is, so the work position moves.
    pub(crate) fn change_offsets(&mut self, f: impl FnOnce(&mut crate::wcs::Offsets)) {
        if self.undo.1.is_none() {
            self.undo.1 = Some(self.off);
        }
        let machine: [f64; 4] = core::array::from_fn(|k| self.pos[k] + self.offset[k]);
        f(&mut self.off);
        self.offset = self.off.total();
        self.pos = core::array::from_fn(|k| machine[k] - self.offset[k]);
    }
}

/// The modal state before a line, restored when the line turns out to be bad (with what
/// [`State`]'s `undo` kept of the configuration and the offsets).
struct StateSnapshot {
    pos: [f64; 4],
    offset: [f64; 4],
    modes: (bool, bool, bool, usize, bool, bool),
    motion: Option<Motion>,
    feed: Option<f64>,
    spindle: (crate::tools::Spindle, f64),
    drill: Option<crate::drill::Sticky>,
}

impl StateSnapshot {
    fn of(s: &State) -> Self {
        Self {
            pos: s.pos,
            offset: s.offset,
            modes: (
                s.inch,
                s.relative,
                s.e_relative,
                s.plane,
                s.retract_to_r,
                s.inverse_time,
            ),
            motion: s.motion,
            feed: s.feed,
            spindle: (s.spindle, s.spindle_speed),
            drill: s.drill,
        }
    }
    fn restore(self, s: &mut State) {
        s.pos = self.pos;
        s.offset = self.offset;
        (
            s.inch,
            s.relative,
            s.e_relative,
            s.plane,
            s.retract_to_r,
            s.inverse_time,
        ) = self.modes;
        s.motion = self.motion;
        s.feed = self.feed;
        (s.spindle, s.spindle_speed) = self.spindle;
        s.drill = self.drill;
    }
}

pub(crate) type LineResult = Result<(), (usize, String)>;

pub(crate) fn linear(
    st: &mut State,
    target: [f64; 4],
    rapid: bool,
    line: usize,
    cols: [usize; 4],
    ops: &mut Vec<Op>,
) -> LineResult {
    let from: [f64; 4] = core::array::from_fn(|k| st.pos[k] + st.offset[k]);
    let to: [f64; 4] = core::array::from_fn(|k| target[k] + st.offset[k]);
    for k in 0..4 {
        if !(to[k].abs() <= MAX_POSITION_MM) {
            return Err((
                cols[k],
                format!(
                    "{} {:.3} is beyond the ±{MAX_POSITION_MM} mm a board can address",
                    AXIS_LETTERS[k], to[k]
                ),
            ));
        }
        let spm = st.cfg.steps_per_mm(k);
        if !(to[k].abs() * spm <= MAX_STEPS) {
            return Err((
                cols[k],
                format!(
                    "{} {:.3} is beyond the ±{:.3} mm the board's step counter holds at {spm} steps/mm",
                    AXIS_LETTERS[k],
                    to[k],
                    MAX_STEPS / spm
                ),
            ));
        }
        if let Some((lo, hi)) = st.cfg.axes[k].soft_limits {
            if to[k] < lo || to[k] > hi {
                return Err((
                    cols[k],
                    format!(
                        "{} {:.3} is outside the soft limits [{lo}, {hi}]",
                        AXIS_LETTERS[k], to[k]
                    ),
                ));
            }
        }
    }
    let feed = if rapid {
        f64::INFINITY
    } else {
        st.line_feed.or(st.feed).unwrap_or(0.0)
    };
    if from != to {
        let d: [f64; 4] = core::array::from_fn(|k| to[k] - from[k]);
        // At once where a bound says so (nearly every move): the path is at most the sum of
        // the axes' distances, and the feed cap at least the slowest axis' `max_feed` (each
        // axis' share of the path is at most all of it).
        let longest = d.iter().map(|x| x.abs()).sum::<f64>();
        let slowest = st
            .cfg
            .axes
            .iter()
            .map(|a| a.max_feed)
            .fold(f64::INFINITY, f64::min);
        let surely = longest / (feed.min(slowest) / 60.0) <= MAX_MOVE_S;
        let (t, cap) = if surely {
            (0.0, feed)
        } else {
            let (length, cap) = crate::lookahead::path_speed_cap(&d, &st.cfg);
            (length / (feed.min(cap) / 60.0), cap)
        };
        if !(t <= MAX_MOVE_S) {
            let col = if rapid { cols[0] } else { st.feed_col };
            return Err((
                col,
                format!(
                    "this move takes {t:.0} s at {:.3} mm/min; a board times moves of at most {MAX_MOVE_S} s (12 h)",
                    feed.min(cap)
                ),
            ));
        }
        if ops.len() >= MAX_OPS_PER_LINE {
            return Err(too_many(cols));
        }
        ops.push(Op::Move(Move {
            from,
            to,
            feed,
            rapid,
            ramp: st.cfg.ramp,
            line,
        }));
    }
    st.pos = target;
    Ok(())
}

fn too_many(cols: [usize; 4]) -> (usize, String) {
    (
        cols[0],
        format!("the line expands to more than {MAX_OPS_PER_LINE} moves"),
    )
}

/// An arc's moves, made one chord at a time as it is planned: what `linear` makes of each
/// chord, the arc having been checked whole first.
#[derive(Debug, Clone, PartialEq)]
pub struct ArcMoves {
    chords: crate::arc::Chords,
    /// Where the arc starts and ends (logical mm), and where the last chord ended.
    from: [f64; 4],
    target: [f64; 4],
    at: [f64; 4],
    /// The plane's axes and the normal one.
    axes: (usize, usize, usize),
    offset: [f64; 4],
    feed: f64,
    ramp: f64,
    line: usize,
}

impl Iterator for ArcMoves {
    type Item = Move;

    fn next(&mut self) -> Option<Move> {
        loop {
            let (pt, frac) = self.chords.next()?;
            let p = chord_point(self.from, self.target, self.axes, pt, frac);
            let from: [f64; 4] = core::array::from_fn(|k| self.at[k] + self.offset[k]);
            let to: [f64; 4] = core::array::from_fn(|k| p[k] + self.offset[k]);
            self.at = p;
            if from != to {
                return Some(Move {
                    from,
                    to,
                    feed: self.feed,
                    rapid: false,
                    ramp: self.ramp,
                    line: self.line,
                });
            }
        }
    }
}

/// A chord's end (logical mm): on the circle in the plane (a, b), the normal axis c and E
/// moving in proportion, the last exactly at the target.
fn chord_point(
    from: [f64; 4],
    target: [f64; 4],
    (a, b, c): (usize, usize, usize),
    pt: [f64; 2],
    frac: f64,
) -> [f64; 4] {
    if frac >= 1.0 {
        return target;
    }
    let mut p = from;
    p[a] = pt[0];
    p[b] = pt[1];
    p[c] = from[c] + (target[c] - from[c]) * frac;
    p[3] = from[3] + (target[3] - from[3]) * frac;
    p
}

#[allow(clippy::too_many_arguments)]
pub(crate) fn arc(
    st: &mut State,
    target: [f64; 4],
    ijk: [Option<f64>; 3],
    r: Option<(f64, usize)>,
    cw: bool,
    unit: f64,
    (line, col): (usize, usize),
    cols: [usize; 4],
    ops: &mut Vec<Op>,
) -> LineResult {
    // Plane axes (a, b) and the normal axis c; offsets from I, J, K accordingly.
    let (a, b, c, ia, ib) = match st.plane {
        0 => (0, 1, 2, 0, 1),
        1 => (2, 0, 1, 2, 0),
        _ => (1, 2, 0, 1, 2),
    };
    let start = [st.pos[a], st.pos[b]];
    let end = [target[a], target[b]];
    let center = match r {
        Some((rv, rcol)) => {
            Arc::center_from_radius(start, end, rv * unit, cw).map_err(|m| (rcol, m.to_string()))?
        }
        None => {
            if ijk[ia].is_none() && ijk[ib].is_none() {
                return Err((col, "arc needs I/J/K offsets or R".into()));
            }
            [
                start[0] + ijk[ia].unwrap_or(0.0) * unit,
                start[1] + ijk[ib].unwrap_or(0.0) * unit,
            ]
        }
    };
    let geom = Arc {
        start,
        end,
        center,
        clockwise: cw,
    };
    geom.check().map_err(|m| (col, m.to_string()))?;
    let from = st.pos;
    let chords = geom
        .chord_points(st.cfg.arc_tolerance)
        .map_err(|m| (col, m.to_string()))?;
    let point = |(pt, frac)| chord_point(from, target, (a, b, c), pt, frac);
    if let Some(inv) = st.inverse {
        // G93: the whole arc takes 1/F minutes, every chord at the one feed that gives it.
        let (mut at, mut length) = (from, 0.0);
        for chord in chords.clone() {
            let p = point(chord);
            let d: [f64; 4] = core::array::from_fn(|k| p[k] - at[k]);
            length += crate::lookahead::path_speed_cap(&d, &st.cfg).0;
            at = p;
        }
        st.line_feed = Some(crate::line::inverse_feed(length, inv, col)?);
    }
    if st.lazy_arcs.is_none() {
        for chord in chords {
            linear(st, point(chord), false, line, cols, ops)?;
        }
        return Ok(());
    }
    // Every chord checked as it will run, none kept: they are made again as they are planned.
    let (offset, feed, ramp) = (
        st.offset,
        st.line_feed.or(st.feed).unwrap_or(0.0),
        st.cfg.ramp,
    );
    let (mut made, mut one) = (ops.len(), Vec::with_capacity(1));
    for chord in chords.clone() {
        linear(st, point(chord), false, line, cols, &mut one)?;
        made += one.len();
        one.clear();
        if made > MAX_OPS_PER_LINE {
            return Err(too_many(cols));
        }
    }
    let moves = ArcMoves {
        chords,
        from,
        target,
        at: from,
        axes: (a, b, c),
        offset,
        feed,
        ramp,
        line,
    };
    if let Some(arcs) = &mut st.lazy_arcs {
        arcs.push((ops.len(), moves));
    }
    Ok(())
}

/// The machine codes that change the configuration (M92, M203, M204, M350, M870, M871):
/// `named` are the line's axis words (axis, value, column).
pub(crate) fn configure(
    st: &mut State,
    code: i64,
    col: usize,
    named: Vec<(usize, f64, usize)>,
    (p, s): (crate::block::Val, crate::block::Val),
    ops: &mut Vec<Op>,
) -> LineResult {
    let named = |_: &State| named.clone();
    match code {
        92 => {
            for (k, v, c) in named(st) {
                if !(v > 0.0) {
                    return Err((c, "steps per unit must be greater than zero".into()));
                }
                // Marlin's meaning (and paw's): steps per mm at the current microstepping.
                st.cfg_mut().axes[k].steps_per_mm = v;
                st.cfg.validate().map_err(|e| (c, e.to_string()))?;
            }
            ops.push(Op::Configure(Box::new((*st.cfg).clone())));
        }
        350 => {
            let given: Vec<(usize, f64, usize)> = match s {
                Some((v, c)) if named(st).is_empty() => (0..4).map(|k| (k, v, c)).collect(),
                _ => named(st),
            };
            for (k, v, c) in given {
                let d = v as u32;
                if v.fract() != 0.0 || paw_plan::Microstep::new(d).is_err() {
                    return Err((c, format!("microstep {v} is not one of 1, 2, 4, … 256")));
                }
                let driver = st.cfg.axes[k].driver.or(st.board_drivers.map(|b| b[k]));
                crate::config::check_microstep(driver, d).map_err(|e| (c, e.to_string()))?;
                // The motor's steps per mm stay; the driver counts d/old as many.
                let ax = &mut st.cfg_mut().axes[k];
                ax.steps_per_mm *= f64::from(d) / f64::from(ax.microstep);
                ax.microstep = d;
                st.cfg.validate().map_err(|e| (c, e.to_string()))?;
            }
            ops.push(Op::Configure(Box::new((*st.cfg).clone())));
        }
        203 => {
            for (k, v, c) in named(st) {
                if !(v > 0.0) {
                    return Err((c, "maximum feed must be greater than zero".into()));
                }
                st.cfg_mut().axes[k].max_feed = v * 60.0; // Marlin: mm/s
                st.cfg.validate().map_err(|e| (c, e.to_string()))?;
            }
            ops.push(Op::Configure(Box::new((*st.cfg).clone())));
        }
        204 => {
            let v = s
                .or(p)
                .ok_or((col, "M204 needs S (or P) acceleration".to_string()))?;
            if !(v.0 > 0.0) {
                return Err((v.1, "acceleration must be greater than zero".into()));
            }
            for ax in st.cfg_mut().axes.iter_mut().take(3) {
                ax.max_accel = v.0;
            }
            st.cfg.validate().map_err(|e| (v.1, e.to_string()))?;
            ops.push(Op::Configure(Box::new((*st.cfg).clone())));
        }
        871 => {
            // Maximum jerk, mm/s³: S for X, Y and Z, or per axis; 0 turns S-curves off.
            let mut set: Vec<(usize, f64, usize)> = named(st);
            if let Some((v, c)) = s {
                let given: Vec<usize> = named(st).iter().map(|n| n.0).collect();
                set.extend((0..3).filter(|k| !given.contains(k)).map(|k| (k, v, c)));
            }
            if set.is_empty() {
                return Err((
                    col,
                    "M871 needs S (X, Y and Z) or axis letters: the maximum jerk in mm/s³, 0 = off"
                        .to_string(),
                ));
            }
            for (k, v, c) in set {
                st.cfg_mut().axes[k].max_jerk = v;
                st.cfg.validate().map_err(|e| (c, e.to_string()))?;
            }
            ops.push(Op::Configure(Box::new((*st.cfg).clone())));
        }
        870 => {
            let v = p.ok_or((
                col,
                "M870 needs P, the blend fraction (0 = off, up to 0.5)".to_string(),
            ))?;
            if !(0.0..=0.5).contains(&v.0) {
                return Err((v.1, format!("blend fraction {} is outside [0, 0.5]", v.0)));
            }
            st.cfg_mut().ramp = v.0;
        }
        _ => {}
    }
    Ok(())
}
