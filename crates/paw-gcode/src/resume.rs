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
    let k = prog
        .lines
        .iter()
        .position(|&l| l >= line)
        .unwrap_or(prog.ops.len());
    let mut cfg = cfg.clone();
    let mut tools: Vec<(Tool, u16, bool)> = Vec::new();
    let mut start = at;
    for op in &prog.ops[..k] {
        match op {
            Op::Configure(c) => cfg = (**c).clone(),
            Op::Tool { tool, value, laser } => {
                tools.retain(|t| t.0 != *tool);
                tools.push((*tool, *value, *laser));
            }
            Op::Move(m) => start = m.to,
            Op::Probe { mv, .. } => start = mv.to,
            _ => {}
        }
    }
    if let Some(Op::Move(m)) = prog.ops[k..].iter().find(|o| matches!(o, Op::Move(_))) {
        start = m.from;
    }
    let mut out = Program::default();
    let mut push = |op: Op| {
        out.ops.push(op);
        out.lines.push(line);
    };
    push(Op::Configure(Box::new(cfg.clone())));
    for (tool, value, laser) in tools {
        push(Op::Tool { tool, value, laser });
    }
    // E stays where the board has it: the rest of the program's E is shifted to continue from
    // there (as a G92 E would), so nothing is extruded or retracted by the approach.
    let de = at[3] - start[3];
    let safe_z = at[2].max(start[2]);
    let mut here = at;
    for to in [
        [at[0], at[1], safe_z, at[3]],
        [start[0], start[1], safe_z, at[3]],
        [start[0], start[1], start[2], at[3]],
    ] {
        if to != here {
            push(Op::Move(Move {
                from: here,
                to,
                feed: f64::INFINITY,
                rapid: true,
                ramp: 0.0,
                line,
            }));
            here = to;
        }
    }
    for op in &prog.ops[k..] {
        out.ops.push(match op {
            Op::Move(m) => Op::Move(shift_e(*m, de)),
            Op::Probe { mv, away, require } => Op::Probe {
                mv: shift_e(*mv, de),
                away: *away,
                require: *require,
            },
            other => other.clone(),
        });
    }
    out.lines.extend_from_slice(&prog.lines[k..]);
    Ok((out, cfg))
}

fn shift_e(mut m: Move, de: f64) -> Move {
    m.from[3] += de;
    m.to[3] += de;
    m
}
