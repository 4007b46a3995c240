//! Canned drilling cycles, as LinuxCNC and grblHAL run them: `G81` (drill), `G82` (drill,
//! dwell at the bottom), `G83` (peck drill), with `G98` / `G99` (retract to the Z before the
//! cycles began, or to R) and `G80` (cancel). Each hole becomes rapid and feed moves and dwells
//! in the XY plane (G17):
//! 1. a rapid up to R, once, if the tool starts below it;
//! 2. a rapid to the hole's X Y;  3. a rapid down to R;
//! 4. a feed to Z (G83: in pecks of Q, a rapid up to R after each and back down to just above
//!    the last depth, [`PECK_CLEARANCE`]);  5. G82: a dwell of P seconds;
//! 6. a rapid up to R (G99) or to the higher of R and the Z the cycles began at (G98).
//!
//! Z, R, Q and P are sticky while the cycle mode lasts; a later line with only X or Y drills
//! the next hole. Under G91, X and Y are increments from the last hole, R from the Z the tool
//! stands at, Z from R, and `L` repeats the increments.

use crate::block::Block;
use crate::interp::{linear, LineResult, Op, State};

/// How far above the last depth a peck's rapid comes back down (LinuxCNC's 0.010 in), mm.
pub const PECK_CLEARANCE: f64 = 0.254;
/// The most holes one line may repeat (`L`).
const MAX_REPEATS: f64 = 10_000.0;

/// The words a cycle keeps between its lines, in mm, as given (absolute or incremental).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Sticky {
    z: Option<f64>,
    r: Option<f64>,
    q: Option<f64>,
    p: f64,
    /// The Z the tool stood at when the cycles began (work mm): G98's retract height.
    start_z: f64,
}

/// Runs canned cycle `code` (810, 820, 830) for one line: its holes' moves into `ops`.
pub(crate) fn cycle(
    st: &mut State,
    code: i64,
    b: &Block,
    (line, col): (usize, usize),
    continuing: bool,
    ops: &mut Vec<Op>,
) -> LineResult {
    if st.plane != 0 {
        return Err((col, "canned cycles run in the XY plane (G17) only".into()));
    }
    if st.feed.is_none() {
        return Err((col, "a canned cycle needs a feed rate (F)".into()));
    }
    if let Some((_, c)) = b.axes[3] {
        return Err((c, "a canned cycle cannot move E".into()));
    }
    let unit = st.unit();
    let mut sticky = match st.drill.filter(|_| continuing) {
        Some(s) => s,
        None => Sticky {
            z: None,
            r: None,
            q: None,
            p: 0.0,
            start_z: st.pos[2],
        },
    };
    if let Some((z, _)) = b.axes[2] {
        sticky.z = Some(z * unit);
    }
    if let Some((r, _)) = b.r {
        sticky.r = Some(r * unit);
    }
    if let Some((q, qcol)) = b.q {
        if !(q > 0.0) {
            return Err((qcol, format!("peck Q{q} must be greater than zero")));
        }
        sticky.q = Some(q * unit);
    }
    if let Some((p, pcol)) = b.p {
        if !(0.0..=crate::MAX_DWELL_S).contains(&p) {
            return Err((
                pcol,
                format!("dwell P{p} must be 0…{} s", crate::MAX_DWELL_S),
            ));
        }
        sticky.p = p;
    }
    let (Some(z), Some(r)) = (sticky.z, sticky.r) else {
        return Err((
            col,
            "a canned cycle needs Z (the hole's bottom) and R (the retract plane)".into(),
        ));
    };
    let q = match (code, sticky.q) {
        (830, None) => return Err((col, "G83 needs Q, the peck depth".into())),
        (_, q) => q,
    };
    let repeats = match b.l {
        None => 1,
        Some((l, _)) if l >= 1.0 && l.fract() == 0.0 && l <= MAX_REPEATS => l as usize,
        Some((l, lcol)) => {
            return Err((
                lcol,
                format!("L{l} must be a whole number of holes, 1…{MAX_REPEATS}"),
            ))
        }
    };
    st.drill = Some(sticky);
    // Work-coordinate heights of this line's holes.
    let (r_abs, z_abs) = if st.relative {
        (st.pos[2] + r, st.pos[2] + r + z)
    } else {
        (r, z)
    };
    if z_abs > r_abs {
        return Err((
            col,
            format!("the hole's bottom Z {z_abs:.3} is above its retract plane R {r_abs:.3}"),
        ));
    }
    let clear = if st.retract_to_r {
        r_abs
    } else {
        r_abs.max(sticky.start_z)
    };
    let cols = crate::line::columns(&b.axes, col);
    let step = |st: &mut State, target: [f64; 4], rapid: bool, ops: &mut Vec<Op>| {
        linear(st, target, rapid, line, cols, ops)
    };
    if st.pos[2] < r_abs {
        let mut up = st.pos;
        up[2] = r_abs;
        step(st, up, true, ops)?;
    }
    for _ in 0..repeats {
        let mut hole = st.pos;
        for (k, given) in b.axes.iter().take(2).enumerate() {
            if let Some((v, _)) = *given {
                hole[k] = if st.relative {
                    st.pos[k] + v * unit
                } else {
                    v * unit
                };
            }
        }
        step(st, hole, true, ops)?;
        let at = |zz: f64| [hole[0], hole[1], zz, hole[3]];
        step(st, at(r_abs), true, ops)?;
        match q {
            Some(q) if code == 830 => {
                let mut depth = r_abs;
                while depth > z_abs {
                    if depth < r_abs {
                        step(st, at((depth + PECK_CLEARANCE).min(r_abs)), true, ops)?;
                    }
                    depth = (depth - q).max(z_abs);
                    step(st, at(depth), false, ops)?;
                    if depth > z_abs {
                        step(st, at(r_abs), true, ops)?;
                    }
                }
            }
            _ => step(st, at(z_abs), false, ops)?,
        }
        if code == 820 && sticky.p > 0.0 {
            ops.push(Op::Dwell(sticky.p));
        }
        step(st, at(clear), true, ops)?;
        if ops.len() > crate::MAX_OPS_PER_LINE {
            return Err((
                col,
                format!(
                    "the line expands to more than {} moves",
                    crate::MAX_OPS_PER_LINE
                ),
            ));
        }
    }
    Ok(())
}
