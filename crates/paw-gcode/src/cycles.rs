//! G28 with switches (homing) and G38.2–G38.5 (probing): the operations, and where the
//! program continues after them.

use crate::interp::{linear, LineResult, Op, State};

/// G28: the named axes (X, Y and Z when none is named) that have a switch are homed, in the
/// configured order, and end at their `home_position`; the others move to machine zero at
/// rapid speed, as without switches.
pub(crate) fn home(
    st: &mut State,
    axes: &[Option<(f64, usize)>; 4],
    line: usize,
    col: usize,
    ops: &mut Vec<Op>,
) -> LineResult {
    let named: Vec<usize> = (0..3).filter(|&k| axes[k].is_some()).collect();
    let which = if named.is_empty() {
        vec![0, 1, 2]
    } else {
        named
    };
    let switched: Vec<usize> = st
        .cfg
        .homing_order
        .iter()
        .copied()
        .filter(|k| which.contains(k) && st.cfg.axes[*k].endstop.is_some())
        .collect();
    if !switched.is_empty() {
        for &k in &switched {
            st.pos[k] = st.cfg.axes[k].home_position - st.offset[k];
        }
        ops.push(Op::Home(switched.clone()));
    }
    let rest: Vec<usize> = which
        .into_iter()
        .filter(|k| !switched.contains(k))
        .collect();
    if !rest.is_empty() {
        let mut target = st.pos;
        for k in rest {
            target[k] = -st.offset[k];
        }
        linear(st, target, true, line, [col; 4], ops)?;
    }
    Ok(())
}

/// G38.2 (`code` 382) … G38.5 (385): a probing move to `target` at the modal feed. Where the
/// machine stands after it is the board's to say: with a result for this probe (the program
/// re-planned after it ran) the program continues from there, without one from the target.
pub(crate) fn probe(
    st: &mut State,
    target: [f64; 4],
    code: i64,
    (line, col): (usize, usize),
    cols: [usize; 4],
    ops: &mut Vec<Op>,
) -> LineResult {
    if st.feed.is_none() {
        return Err((col, "a probing move needs a feed rate (F)".into()));
    }
    if target[3] != st.pos[3] {
        return Err((cols[3], "a probing move cannot move E".into()));
    }
    let n = ops.len();
    linear(st, target, false, line, cols, ops)?;
    let mv = match ops.pop() {
        Some(Op::Move(mv)) if ops.len() == n => mv,
        other => {
            ops.extend(other);
            return Err((
                col,
                "the probe's target is where the machine already stands".into(),
            ));
        }
    };
    ops.push(Op::Probe {
        mv,
        away: code >= 384,
        require: code == 382 || code == 384,
    });
    if let Some(at) = st.probes.get(st.probe_count) {
        st.pos = core::array::from_fn(|k| at[k] - st.offset[k]);
    }
    st.probe_count += 1;
    Ok(())
}
