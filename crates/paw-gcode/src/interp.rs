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
enum Motion {
    Rapid,
    Linear,
    Cw,
    Ccw,
}

/// The modal machine's state between lines.
#[derive(Clone)]
pub(crate) struct State {
    /// Shared until a line changes it (M92, M203 …): the snapshot taken before every line
    /// costs a reference count, not a copy.
    pub(crate) cfg: std::sync::Arc<MachineConfig>,
    /// Logical position (what the program's coordinates mean), mm.
    pub(crate) pos: [f64; 4],
    /// G92 offset: machine = logical + offset.
    pub(crate) offset: [f64; 4],
    pub(crate) inch: bool,
    pub(crate) relative: bool,
    pub(crate) e_relative: bool,
    pub(crate) plane: usize,
    motion: Option<Motion>,
    pub(crate) feed: Option<f64>,
    /// Column of the F word that set `feed` (for errors about the feed).
    pub(crate) feed_col: usize,
    pub(crate) spindle: crate::tools::Spindle,
    /// The modal spindle speed (S).
    pub(crate) spindle_speed: f64,
    pub(crate) ended: bool,
    /// Where the machine stood after each probing move already run (machine mm), in order:
    /// a probe with a result continues from there; one without, from its target.
    pub(crate) probes: Vec<[f64; 4]>,
    /// Probing moves seen so far.
    pub(crate) probe_count: usize,
    /// G4's P is seconds (Grbl) rather than milliseconds (Marlin, paw).
    pub(crate) p_seconds: bool,
    /// Arcs made into chords only as they are planned ([`crate::Planner`]): each checked
    /// whole here, then kept as its [`ArcMoves`] and where it goes among the line's operations.
    pub(crate) lazy_arcs: Option<Vec<(usize, ArcMoves)>>,
}

/// Codes for hardware paw does not drive: accepted with a warning and skipped.
fn skipped_m(code: u32) -> Option<&'static str> {
    Some(match code {
        104 | 109 | 140 | 190 | 141 | 191 | 105 | 155 => "temperature",
        6 => "tool change",
        117 | 73 | 118 => "display message",
        201 | 205 | 566 | 900 => "firmware tuning",
        221 => "flow override",
        80 | 81 => "power supply",
        420 | 851 | 500..=503 => "bed levelling / settings storage",
        115 | 119 | 120 | 121 | 302 | 907 => "firmware query or state",
        _ => return None,
    })
}

fn skipped_g(code: f64) -> Option<&'static str> {
    let c = (code * 10.0).round() as i64;
    Some(match c {
        290..=299 | 300 | 310 => "bed levelling",
        _ => return None,
    })
}

/// Codes that would change the geometry in ways paw does not implement.
fn unsupported_g(code: f64) -> Option<&'static str> {
    let c = (code * 10.0).round() as i64;
    Some(match c {
        410 | 420 | 411 | 421 => "cutter radius compensation",
        430 | 431 => "tool length offset",
        510 | 500 => "scaling",
        680 | 690 => "coordinate rotation",
        100 => "work offsets (G10)",
        530 => "machine coordinates (G53)",
        550..=599 => "work coordinate systems other than G54",
        930 | 950 => "feed modes other than G94",
        810..=890 => "canned cycles",
        50..=59 => "splines",
        _ => return None,
    })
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
        Self {
            cfg: std::sync::Arc::new(cfg.clone()),
            pos: start,
            offset: [0.0; 4],
            inch: false,
            relative: false,
            e_relative: false,
            plane: 0,
            motion: None,
            feed: None,
            feed_col: 1,
            spindle: crate::tools::Spindle::Off,
            spindle_speed: 0.0,
            ended: false,
            probes: Vec::new(),
            probe_count: 0,
            p_seconds: false,
            lazy_arcs: None,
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
        match line_ops(self, words, line, ops, warns) {
            Ok(()) => Ok(()),
            Err(e) => {
                before.restore(self);
                ops.truncate(n_ops);
                warns.truncate(n_warns);
                if let Some(a) = &mut self.lazy_arcs {
                    a.truncate(n_arcs);
                }
                Err(e)
            }
        }
    }

    /// The motion mode as its G number ×10 (0 G0, 10 G1, 20 G2, 30 G3), if one is set.
    pub(crate) fn motion_code(&self) -> Option<u32> {
        self.motion.map(|m| match m {
            Motion::Rapid => 0,
            Motion::Linear => 10,
            Motion::Cw => 20,
            Motion::Ccw => 30,
        })
    }
}

/// The modal state before a line, restored when the line turns out to be bad.
struct StateSnapshot(
    std::sync::Arc<MachineConfig>,
    [f64; 4],
    [f64; 4],
    bool,
    bool,
    bool,
    usize,
    Option<Motion>,
    Option<f64>,
    (crate::tools::Spindle, f64),
);

impl StateSnapshot {
    fn of(s: &State) -> Self {
        Self(
            s.cfg.clone(),
            s.pos,
            s.offset,
            s.inch,
            s.relative,
            s.e_relative,
            s.plane,
            s.motion,
            s.feed,
            (s.spindle, s.spindle_speed),
        )
    }
    fn restore(self, s: &mut State) {
        (
            s.cfg,
            s.pos,
            s.offset,
            s.inch,
            s.relative,
            s.e_relative,
            s.plane,
            s.motion,
            s.feed,
            (s.spindle, s.spindle_speed),
        ) = (
            self.0, self.1, self.2, self.3, self.4, self.5, self.6, self.7, self.8, self.9,
        );
    }
}

pub(crate) type LineResult = Result<(), (usize, String)>;

fn line_ops(
    st: &mut State,
    words: &[Word],
    line: usize,
    ops: &mut Vec<Op>,
    warns: &mut Vec<Warning>,
) -> LineResult {
    // Only G28 may name axes without numbers (`G28 X Y`).
    let homing = words.iter().any(|w| w.letter == 'G' && w.value == 28.0);
    if let Some(w) = words
        .iter()
        .find(|w| w.value.is_nan() && !(homing && AXIS_LETTERS.contains(&w.letter)))
    {
        return Err((w.col, format!("word `{}` has no number", w.letter)));
    }
    let mut axes: [Option<(f64, usize)>; 4] = [None; 4];
    let mut ijk: [Option<f64>; 3] = [None; 3];
    let (mut r, mut p, mut s, mut f) = (None, None, None, None);
    let mut gs: Vec<(f64, usize)> = Vec::new();
    let mut m: Option<(u32, usize)> = None;
    for w in words {
        match w.letter {
            'G' => gs.push((w.value, w.col)),
            'M' => {
                if m.is_some() {
                    return Err((w.col, "more than one M code on a line".into()));
                }
                if w.value.fract() != 0.0 || w.value < 0.0 {
                    return Err((w.col, format!("M{} is not a valid M code", w.value)));
                }
                m = Some((w.value as u32, w.col));
            }
            'X' | 'Y' | 'Z' | 'E' => {
                let k = AXIS_LETTERS
                    .iter()
                    .position(|&c| c == w.letter)
                    .unwrap_or(0);
                if axes[k].is_some() {
                    return Err((w.col, format!("{} given twice", w.letter)));
                }
                axes[k] = Some((w.value, w.col));
            }
            'I' | 'J' | 'K' => ijk[(w.letter as u8 - b'I') as usize] = Some(w.value),
            'R' => r = Some((w.value, w.col)),
            'P' => p = Some((w.value, w.col)),
            'S' => s = Some((w.value, w.col)),
            'F' => f = Some((w.value, w.col)),
            'N' | 'D' | 'H' => {}
            'T' => warns.push(Warning {
                line,
                col: w.col,
                msg: "tool change skipped (paw has no tool changer)".into(),
            }),
            'A' | 'B' | 'C' | 'U' | 'V' | 'W' => {
                return Err((
                    w.col,
                    format!(
                        "axis {} is not supported: paw drives X, Y, Z and E",
                        w.letter
                    ),
                ))
            }
            other => return Err((w.col, format!("unknown word `{other}`"))),
        }
    }
    // Modal G codes first, then the rest.
    let mut action: Option<(f64, usize)> = None;
    for &(g, col) in &gs {
        let code = (g * 10.0).round() as i64;
        match code {
            200 => st.inch = true,
            210 => st.inch = false,
            900 => {
                st.relative = false;
                st.e_relative = false;
            }
            910 => {
                st.relative = true;
                st.e_relative = true;
            }
            170 => st.plane = 0,
            180 => st.plane = 1,
            190 => st.plane = 2,
            940 | 540 | 400 | 800 | 490 | 610 | 640 => {}
            0 | 10 | 20 | 30 | 40 | 280 | 920 | 382..=385 => {
                if action.is_some() {
                    return Err((col, "two motion or setting codes on one line".into()));
                }
                action = Some((g, col));
            }
            _ => {
                if let Some(why) = unsupported_g(g) {
                    return Err((col, format!("G{g} ({why}) is not implemented")));
                }
                if let Some(why) = skipped_g(g) {
                    warns.push(Warning {
                        line,
                        col,
                        msg: format!("G{g} skipped ({why})"),
                    });
                    continue;
                }
                return Err((col, format!("unknown code G{g}")));
            }
        }
    }
    let unit = if st.inch { 25.4 } else { 1.0 };
    if let Some((v, col)) = f {
        if !(v > 0.0) {
            return Err((col, format!("feed F{v} must be greater than zero")));
        }
        if !(v * unit >= MIN_FEED) || !(v * unit <= MAX_FEED) {
            return Err((
                col,
                format!(
                    "feed F{v} is outside the {MIN_FEED}…{MAX_FEED} mm/min a board can be told"
                ),
            ));
        }
        st.feed = Some(v * unit);
        st.feed_col = col;
    }
    if let Some((code, col)) = m {
        mcode(st, code, col, &axes, p, s, line, ops, warns)?;
        // Many M codes take axis letters as parameters (M92, M201, M203, M350 …): only an
        // explicit G code, or the E-mode codes M82/M83, let coordinates on the line move.
        if action.is_none() && !matches!(code, 82 | 83) {
            return Ok(());
        }
    }
    let dwell = matches!(action, Some((g, _)) if (g * 10.0).round() as i64 == 40);
    if let Some(w) = s {
        if m.is_none() && !dwell {
            // A new spindle speed (or laser power) from here on, applied between the moves.
            st.spindle_speed = crate::tools::speed(w)?;
            if st.spindle != crate::tools::Spindle::Off {
                ops.push(crate::tools::spindle_op(
                    st.spindle,
                    st.spindle_speed,
                    &st.cfg,
                ));
            }
        }
    }
    let any_axis = axes.iter().any(Option::is_some);
    let code = match action {
        Some((g, col)) => Some(((g * 10.0).round() as i64, col)),
        None if any_axis => match st.motion {
            Some(mo) => Some((
                match mo {
                    Motion::Rapid => 0,
                    Motion::Linear => 10,
                    Motion::Cw => 20,
                    Motion::Ccw => 30,
                },
                1,
            )),
            None => {
                return Err((
                    axes.iter().flatten().next().map_or(1, |a| a.1),
                    "coordinates without a motion mode (G0/G1/G2/G3)".into(),
                ))
            }
        },
        None => None,
    };
    let Some((code, col)) = code else {
        return Ok(());
    };
    match code {
        40 => {
            let per_s = if st.p_seconds { 1.0 } else { 1000.0 };
            let (v, c) = p
                .map(|(v, c)| (v / per_s, c))
                .or(s)
                .ok_or((col, "G4 needs P (ms) or S (s)".to_string()))?;
            if !(v >= 0.0) {
                return Err((c, "dwell must not be negative".into()));
            }
            if v > MAX_DWELL_S {
                return Err((
                    c,
                    format!("dwell of {v} s is longer than the {MAX_DWELL_S} s (24 h) paw allows"),
                ));
            }
            ops.push(Op::Dwell(v));
        }
        920 => {
            let mut any = false;
            for (k, given) in axes.iter().enumerate() {
                if let Some((v, _)) = *given {
                    let v = v * unit;
                    let machine = st.pos[k] + st.offset[k];
                    st.pos[k] = v;
                    st.offset[k] = machine - v;
                    any = true;
                }
            }
            if !any {
                for k in 0..4 {
                    st.offset[k] += st.pos[k];
                    st.pos[k] = 0.0;
                }
            }
        }
        280 => crate::cycles::home(st, &axes, line, col, ops)?,
        382..=385 => {
            let target = targets(st, &axes, unit);
            crate::cycles::probe(st, target, code, (line, col), columns(&axes, col), ops)?;
        }
        0 | 10 => {
            st.motion = Some(if code == 0 {
                Motion::Rapid
            } else {
                Motion::Linear
            });
            let target = targets(st, &axes, unit);
            if code == 10 && st.feed.is_none() {
                return Err((col, "G1 without a feed rate (F)".into()));
            }
            linear(st, target, code == 0, line, columns(&axes, col), ops)?;
        }
        20 | 30 => {
            st.motion = Some(if code == 20 { Motion::Cw } else { Motion::Ccw });
            if st.feed.is_none() {
                return Err((col, "arc without a feed rate (F)".into()));
            }
            let target = targets(st, &axes, unit);
            arc(
                st,
                target,
                ijk,
                r,
                code == 20,
                unit,
                (line, col),
                columns(&axes, col),
                ops,
            )?;
        }
        _ => {}
    }
    Ok(())
}

fn targets(st: &State, axes: &[Option<(f64, usize)>; 4], unit: f64) -> [f64; 4] {
    core::array::from_fn(|k| match axes[k] {
        Some((v, _)) => {
            let rel = if k == 3 { st.e_relative } else { st.relative };
            if rel {
                st.pos[k] + v * unit
            } else {
                v * unit
            }
        }
        None => st.pos[k],
    })
}

/// The column of each axis word, or `col` for axes not on the line.
fn columns(axes: &[Option<(f64, usize)>; 4], col: usize) -> [usize; 4] {
    core::array::from_fn(|k| axes[k].map_or(col, |a| a.1))
}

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
        st.feed.unwrap_or(0.0)
    };
    if from != to {
        let d: [f64; 4] = core::array::from_fn(|k| to[k] - from[k]);
        let (length, cap) = crate::lookahead::path_speed_cap(&d, &st.cfg);
        let t = length / (feed.min(cap) / 60.0);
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

/// An arc's moves, made one chord at a time as it is planned: what [`linear`] makes of each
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
fn arc(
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
    if st.lazy_arcs.is_none() {
        for chord in chords {
            linear(st, point(chord), false, line, cols, ops)?;
        }
        return Ok(());
    }
    // Every chord checked as it will run, none kept: they are made again as they are planned.
    let (offset, feed, ramp) = (st.offset, st.feed.unwrap_or(0.0), st.cfg.ramp);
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

#[allow(clippy::too_many_arguments)]
fn mcode(
    st: &mut State,
    code: u32,
    col: usize,
    axes: &[Option<(f64, usize)>; 4],
    p: Option<(f64, usize)>,
    s: Option<(f64, usize)>,
    line: usize,
    ops: &mut Vec<Op>,
    warns: &mut Vec<Warning>,
) -> LineResult {
    let named = |_: &State| -> Vec<(usize, f64, usize)> {
        (0..4)
            .filter_map(|k| axes[k].map(|(v, c)| (k, v, c)))
            .collect()
    };
    if let Some(r) = crate::tools::mcode(
        code,
        col,
        p,
        s,
        &mut st.spindle,
        &mut st.spindle_speed,
        &st.cfg,
    ) {
        ops.extend(r?);
        return Ok(());
    }
    match code {
        82 => st.e_relative = false,
        83 => st.e_relative = true,
        2 | 30 => st.ended = true,
        17 => ops.push(Op::Motors(true)),
        18 | 84 => ops.push(Op::Motors(false)),
        112 => ops.push(Op::EmergencyStop),
        400 => ops.push(Op::Wait),
        220 => {
            let (v, c) = s.ok_or((
                col,
                "M220 needs S, the feed override in percent".to_string(),
            ))?;
            if !(10.0..=200.0).contains(&v) {
                return Err((c, format!("feed override S{v} is outside 10…200 %")));
            }
            ops.push(Op::FeedOverride(v.round() as u8));
        }
        0 | 1 => ops.push(Op::Pause {
            optional: code == 1,
        }),
        114 => ops.push(Op::Report(st.pos)),
        92 => {
            for (k, v, c) in named(st) {
                if !(v > 0.0) {
                    return Err((c, "steps per unit must be greater than zero".into()));
                }
                // Marlin's meaning (and paw's): steps per mm at the current microstepping.
                std::sync::Arc::make_mut(&mut st.cfg).axes[k].steps_per_mm = v;
                st.cfg.validate().map_err(|e| (c, e.to_string()))?;
            }
            ops.push(Op::Configure(Box::new((*st.cfg).clone())));
        }
        350 => {
            let given: Vec<(usize, f64, usize)> = match s {
                Some((v, c)) if axes.iter().all(Option::is_none) => {
                    (0..4).map(|k| (k, v, c)).collect()
                }
                _ => named(st),
            };
            for (k, v, c) in given {
                let d = v as u32;
                if v.fract() != 0.0 || paw_plan::Microstep::new(d).is_err() {
                    return Err((c, format!("microstep {v} is not one of 1, 2, 4, … 256")));
                }
                crate::config::check_microstep(st.cfg.axes[k].driver, d)
                    .map_err(|e| (c, e.to_string()))?;
                // The motor's steps per mm stay; the driver counts d/old as many.
                let ax = &mut std::sync::Arc::make_mut(&mut st.cfg).axes[k];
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
                std::sync::Arc::make_mut(&mut st.cfg).axes[k].max_feed = v * 60.0; // Marlin: mm/s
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
            for ax in std::sync::Arc::make_mut(&mut st.cfg)
                .axes
                .iter_mut()
                .take(3)
            {
                ax.max_accel = v.0;
            }
            st.cfg.validate().map_err(|e| (v.1, e.to_string()))?;
            ops.push(Op::Configure(Box::new((*st.cfg).clone())));
        }
        871 => {
            // Maximum jerk, mm/s³: S for X, Y and Z, or per axis; 0 turns S-curves off.
            let mut set: Vec<(usize, f64, usize)> = named(st);
            if let Some((v, c)) = s {
                set.extend((0..3).filter(|k| axes[*k].is_none()).map(|k| (k, v, c)));
            }
            if set.is_empty() {
                return Err((
                    col,
                    "M871 needs S (X, Y and Z) or axis letters: the maximum jerk in mm/s³, 0 = off"
                        .to_string(),
                ));
            }
            for (k, v, c) in set {
                std::sync::Arc::make_mut(&mut st.cfg).axes[k].max_jerk = v;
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
            std::sync::Arc::make_mut(&mut st.cfg).ramp = v.0;
        }
        other => match skipped_m(other) {
            Some(why) => warns.push(Warning {
                line,
                col,
                msg: format!("M{other} skipped ({why})"),
            }),
            None => return Err((col, format!("unknown code M{other}"))),
        },
    }
    Ok(())
}
