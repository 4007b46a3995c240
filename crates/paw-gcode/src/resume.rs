//! Starting a program part-way (what `paw send FILE --from-line N` runs).

use paw_hal::Tool;

use crate::config::MachineConfig;
use crate::interp::{Move, Op, Program};

/// Why a program cannot start at a line.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum ResumeError {
    /// The line holds no operation of the program, nor does any after it.
    #[error("line {line}: the program's operations are on lines 1…{last}")]
    NoSuchLine {
        /// The line asked for.
        line: usize,
        /// The program's last line with an operation.
        last: usize,
    },
}

/// The program from line `line` on, for a machine standing at `at` (mm): the configuration
/// and the tool outputs in force at that line replayed first, then a safe approach to where
/// the line starts — up in Z first (to the higher of here and there), across in X/Y at rapid
/// speed, down in Z — then the rest. Units, distance modes, plane and feed need no replay: the
/// interpreter has resolved them into every move. Homing, probing, pauses and waits before
/// the line are not replayed. Returns the program and the configuration in force at the line.
pub fn from_line(
    prog: &Program,
    cfg: &MachineConfig,
    line: usize,
    at: [f64; 4],
) -> Result<(Program, MachineConfig), ResumeError> {
    let last = prog.lines.last().copied().unwrap_or(0);
    if line == 0 || line > last {
        return Err(ResumeError::NoSuchLine { line, last });
    }
    let mut out = Program::default();
    let mut r = Resume::new(cfg, line, at);
    let mut push = |op: Op, l: usize| {
        out.ops.push(op);
        out.lines.push(l);
    };
    for (op, &l) in prog.ops.iter().zip(&prog.lines) {
        r.push(op.clone(), l, &mut push);
    }
    let cfg = r.finish(&mut push);
    Ok((out, cfg))
}

/// Where a [`Resume`] is in the program.
enum Phase {
    /// Before the line: what is in force is noted, nothing is run.
    Before,
    /// From the line on, until its first move says where the approach goes.
    Waiting(Vec<(Op, usize)>),
    /// Running: every operation passes, its E shifted.
    Running,
}

/// [`from_line`] as operations arrive (what a program planned as it is read uses): give it
/// every operation in order, then [`Resume::finish`].
pub struct Resume {
    line: usize,
    at: [f64; 4],
    cfg: MachineConfig,
    tools: Vec<(Tool, u16, bool)>,
    start: [f64; 4],
    de: f64,
    phase: Phase,
}

impl Resume {
    /// Starts at `line` for a machine standing at `at` (mm), `cfg` in force before the program.
    pub fn new(cfg: &MachineConfig, line: usize, at: [f64; 4]) -> Self {
        Self {
            line,
            at,
            cfg: cfg.clone(),
            tools: Vec::new(),
            start: at,
            de: 0.0,
            phase: Phase::Before,
        }
    }

    /// Takes operation `op` of G-code line `l`; what runs goes to `out`.
    pub fn push(&mut self, op: Op, l: usize, out: &mut dyn FnMut(Op, usize)) {
        match &mut self.phase {
            Phase::Before if l < self.line => {
                match &op {
                    Op::Configure(c) => self.cfg = (**c).clone(),
                    Op::Tool { tool, value, laser } => {
                        self.tools.retain(|t| t.0 != *tool);
                        self.tools.push((*tool, *value, *laser));
                    }
                    Op::Move(m) => self.start = m.to,
                    Op::Probe { mv, .. } => self.start = mv.to,
                    _ => {}
                }
                return;
            }
            Phase::Before => self.phase = Phase::Waiting(Vec::new()),
            Phase::Waiting(_) | Phase::Running => {}
        }
        if let Phase::Waiting(held) = &mut self.phase {
            let Op::Move(m) = &op else {
                held.push((op, l));
                return;
            };
            self.start = m.from;
            held.push((op, l));
            self.begin(out);
            return;
        }
        out(self.shifted(op), l);
    }

    /// The end of the program: runs what still waits for a move. Returns the configuration in
    /// force at the line.
    pub fn finish(&mut self, out: &mut dyn FnMut(Op, usize)) -> MachineConfig {
        if matches!(self.phase, Phase::Waiting(_)) {
            self.begin(out);
        }
        self.cfg.clone()
    }

    /// The configuration, the tools, the approach, then what waited.
    fn begin(&mut self, out: &mut dyn FnMut(Op, usize)) {
        let Phase::Waiting(held) = std::mem::replace(&mut self.phase, Phase::Running) else {
            return;
        };
        let (line, at, start) = (self.line, self.at, self.start);
        out(Op::Configure(Box::new(self.cfg.clone())), line);
        for (tool, value, laser) in std::mem::take(&mut self.tools) {
            out(Op::Tool { tool, value, laser }, line);
        }
        // E stays where the board has it: the rest of the program's E is shifted to continue
        // from there (as a G92 E would), so nothing is extruded or retracted by the approach.
        self.de = at[3] - start[3];
        let safe_z = at[2].max(start[2]);
        let mut here = at;
        for to in [
            [at[0], at[1], safe_z, at[3]],
            [start[0], start[1], safe_z, at[3]],
            [start[0], start[1], start[2], at[3]],
        ] {
            if to != here {
                let mv = Move {
                    from: here,
                    to,
                    feed: f64::INFINITY,
                    rapid: true,
                    ramp: 0.0,
                    line,
                };
                out(Op::Move(mv), line);
                here = to;
            }
        }
        for (op, l) in held {
            out(self.shifted(op), l);
        }
    }

    fn shifted(&self, op: Op) -> Op {
        match op {
            Op::Move(m) => Op::Move(shift_e(m, self.de)),
            Op::Probe { mv, away, require } => Op::Probe {
                mv: shift_e(mv, self.de),
                away,
                require,
            },
            other => other,
        }
    }
}

fn shift_e(mut m: Move, de: f64) -> Move {
    m.from[3] += de;
    m.to[3] += de;
    m
}
