//! One line run in RS-274/NGC's order of execution: the modes (units, plane, distance, tool
//! length, coordinate system), F, S, the spindle, the coolant, the machine codes, G4, the
//! non-modal commands (G10, G28, G30, G92), the motion, and last the stops (M0, M1, M2, M30).

use crate::block::{name, Block, Val};
use crate::interp::{arc, linear, Dialect, LineResult, Motion, Op, State, Warning};
use crate::interp::{AXIS_LETTERS, MAX_DWELL_S, MAX_FEED, MIN_FEED};
use crate::lex::Word;

/// Codes for hardware paw does not drive: accepted with a warning and skipped.
pub(crate) fn skipped_m(code: i64) -> Option<&'static str> {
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

fn skipped_g(code: i64, dialect: Dialect) -> Option<&'static str> {
    Some(match code {
        290..=299 | 310 => "bed levelling",
        300 if dialect == Dialect::Marlin => "bed levelling",
        _ => return None,
    })
}

/// Codes that would change the geometry in ways paw does not implement.
fn unsupported_g(code: i64) -> Option<&'static str> {
    Some(match code {
        410 | 420 | 411 | 421 => "cutter radius compensation",
        430 => "tool length offsets from a tool table (G43.1 Z sets one)",
        432 => "added tool length offsets",
        510 | 500 => "scaling",
        680 | 690 => "coordinate rotation",
        901 => "absolute arc centres",
        950 => "feed per revolution",
        840..=890 => "canned cycles other than G81, G82 and G83",
        50..=59 => "splines",
        _ => return None,
    })
}

/// Runs one line's words (see the module's order).
pub(crate) fn line_ops(
    st: &mut State,
    words: &[Word],
    line: usize,
    ops: &mut Vec<Op>,
    warns: &mut Vec<Warning>,
) -> LineResult {
    // Only G28 and M593 may name axes without numbers (`G28 X Y`, Marlin's homing of those
    // axes; `M593 X F40`, the axes shaped).
    let homing = words
        .iter()
        .any(|w| (w.letter == 'G' && w.value == 28.0) || (w.letter == 'M' && w.value == 593.0));
    if let Some(w) = words
        .iter()
        .find(|w| w.value.is_nan() && !(homing && AXIS_LETTERS.contains(&w.letter)))
    {
        return Err((w.col, format!("word `{}` has no number", w.letter)));
    }
    // Borrowed where it lies, not moved out of the result (the block is over 500 bytes).
    let block = Block::of(words);
    let b = match &block {
        Ok(b) => b,
        Err(e) => return Err(e.clone()),
    };
    if let Some((_, col)) = b.t {
        warns.push(Warning {
            line,
            col,
            msg: "tool change skipped (paw has no tool changer)".into(),
        });
    }
    modes(st, b, line, warns)?;
    unused(st, b)?;
    let unit = st.unit();
    st.inverse = None;
    st.line_feed = None;
    if let Some((v, col)) = b.f.filter(|_| st.inverse_time) {
        if !(v > 0.0 && v.is_finite()) {
            return Err((
                col,
                format!("inverse-time feed F{v} must be greater than zero"),
            ));
        }
        st.inverse = Some(v);
        st.feed_col = col;
    } else if let Some((v, col)) = b.f.filter(|_| b.m_other.is_none_or(|m| m.0 != 593)) {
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
    // S: a speed for M3/M4 on the line, a new speed for a running spindle, or G4's seconds.
    let dwell = b.non_modal.is_some_and(|(c, _)| c == 40);
    if let Some(w) = b.s.filter(|_| !dwell && b.m_other.is_none()) {
        st.spindle_speed = crate::tools::speed(w)?;
        if b.m_spindle.is_none() && st.spindle != crate::tools::Spindle::Off {
            ops.push(crate::tools::spindle_op(
                st.spindle,
                st.spindle_speed,
                &st.cfg,
            ));
        }
    }
    for (code, col) in [b.m_spindle, b.m_coolant].into_iter().flatten() {
        tool(st, code, col, b, ops)?;
    }
    if let Some((code, col)) = b.m_other {
        mcode(st, code, col, b, line, ops, warns)?;
    }
    // Axis words belong to one command: a non-modal one (G10, G28, G30, G92), G43.1, a machine
    // code taking axis letters as parameters (M92, M203 …), or else the motion.
    let axes_taken = match b.non_modal {
        Some((100 | 280 | 300 | 920, col)) if b.motion.is_some() && b.any_axis() => {
            return Err((
                col,
                format!(
                    "{} and {} both use the line's axis words",
                    name('G', b.non_modal.map_or(0, |n| n.0)),
                    name('G', b.motion.map_or(0, |m| m.0))
                ),
            ));
        }
        Some((100 | 280 | 300 | 920, _)) => true,
        _ => b.modal(8).is_some_and(|(c, _)| c == 431),
    } || (b.m_other.is_some_and(|(c, _)| !matches!(c, 82 | 83))
        && b.motion.is_none());
    if let Some((code, col)) = b.non_modal {
        non_modal(st, code, col, b, line, ops, warns)?;
    }
    if !axes_taken {
        motion(st, b, line, ops)?;
    } else if let Some((c, col)) = b.motion {
        // G0 … G3 with no axes set the mode for the lines after.
        set_motion(st, c, col)?;
    }
    if let Some((code, _)) = b.m_stop {
        match code {
            2 | 30 => st.ended = true,
            _ => ops.push(Op::Pause {
                optional: code == 1,
            }),
        }
    }
    Ok(())
}

/// Q and L belong to commands that use them (G83; G10 and the canned cycles): elsewhere
/// they are words nothing reads, refused as Grbl does (its error:36).
fn unused(st: &State, b: &Block) -> LineResult {
    let drilling = match b.motion {
        Some((c, _)) => (810..=830).contains(&c),
        None => b.any_axis() && matches!(st.motion, Some(Motion::Drill(_))),
    };
    let peck = match b.motion {
        Some((c, _)) => c == 830,
        None => b.any_axis() && st.motion == Some(Motion::Drill(830)),
    };
    if let (Some((_, col)), false) = (b.q, peck) {
        return Err((
            col,
            "Q is read only by G83 (the peck depth): nothing on this line uses it".into(),
        ));
    }
    let g10 = b.non_modal.is_some_and(|(c, _)| c == 100);
    if let (Some((_, col)), false) = (b.l, g10 || drilling) {
        return Err((
            col,
            "L is read only by G10 and the canned cycles: nothing on this line uses it".into(),
        ));
    }
    Ok(())
}

/// The modal groups other than motion, in RS-274's order.
fn modes(st: &mut State, b: &Block, line: usize, warns: &mut Vec<Warning>) -> LineResult {
    for &(group, code, col) in &b.modal {
        match (group, code) {
            (2, _) => st.plane = ((code - 170) / 10) as usize,
            (6, _) => st.inch = code == 200,
            (3, 900) => {
                st.relative = false;
                st.e_relative = false;
            }
            (3, _) => {
                st.relative = true;
                st.e_relative = true;
            }
            (5, 930) | (5, 940) => st.inverse_time = code == 930,
            (4, 911) | (7, 400) | (13, _) => {}
            (10, _) => st.retract_to_r = code == 990,
            (12, _) | (8, _) => {}
            _ => {
                if let Some(why) = unsupported_g(code) {
                    return Err((
                        col,
                        format!("{} ({why}) is not implemented", name('G', code)),
                    ));
                }
                if let Some(why) = skipped_g(code, st.dialect) {
                    warns.push(Warning {
                        line,
                        col,
                        msg: format!("{} skipped ({why})", name('G', code)),
                    });
                    continue;
                }
                return Err((col, format!("unknown code {}", name('G', code))));
            }
        }
    }
    // The tool length, then the coordinate system: both move the work origin, not the machine.
    if let Some((code, col)) = b.modal(8) {
        let unit = st.unit();
        crate::wcs::tool_length(st, code, col, b, unit)?;
    }
    if let Some((code, _)) = b.modal(12) {
        let k = match code {
            540..=590 => (code - 540) / 10,
            _ => code - 591 + 6, // G59.1 … G59.3
        } as usize;
        st.change_offsets(|o| o.active = k);
    }
    Ok(())
}

fn tool(st: &mut State, code: i64, col: usize, b: &Block, ops: &mut Vec<Op>) -> LineResult {
    let r = crate::tools::mcode(
        code as u32,
        col,
        b.p,
        b.s,
        &mut st.spindle,
        &mut st.spindle_speed,
        &st.cfg,
    );
    ops.extend(r.unwrap_or_else(|| Ok(Vec::new()))?);
    Ok(())
}

/// G4, G10, G28, G28.1, G30, G30.1 and the G92 family.
fn non_modal(
    st: &mut State,
    code: i64,
    col: usize,
    b: &Block,
    line: usize,
    ops: &mut Vec<Op>,
    warns: &mut Vec<Warning>,
) -> LineResult {
    let unit = st.unit();
    match code {
        40 => {
            // G4's P: seconds in Grbl's reading, milliseconds in paw's and Marlin's.
            let per_s = if st.dialect == Dialect::Grbl {
                1.0
            } else {
                1000.0
            };
            let (v, c) =
                b.p.map(|(v, c)| (v / per_s, c))
                    .or(b.s)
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
        100 => crate::wcs::g10(st, col, b, unit)?,
        920..=923 => crate::wcs::g92(st, code, col, b, unit)?,
        281 | 301 => crate::wcs::store(st, code, b)?,
        280 if st.dialect != Dialect::Grbl => crate::cycles::home(st, &b.axes, line, col, ops)?,
        300 if st.dialect == Dialect::Marlin => warns.push(Warning {
            line,
            col,
            msg: "G30 skipped (bed levelling)".into(),
        }),
        280 | 300 => crate::wcs::go_stored(st, code, (line, col), b, ops)?,
        _ => {}
    }
    Ok(())
}

fn set_motion(st: &mut State, code: i64, col: usize) -> LineResult {
    st.motion = match code {
        0 => Some(Motion::Rapid),
        10 => Some(Motion::Linear),
        20 => Some(Motion::Cw),
        30 => Some(Motion::Ccw),
        800 => None,
        810..=830 => Some(Motion::Drill(code)),
        382..=385 => st.motion,
        _ => return Err((col, format!("unknown code {}", name('G', code)))),
    };
    if !matches!(st.motion, Some(Motion::Drill(_))) {
        st.drill = None;
    }
    Ok(())
}

/// The line's motion: the one it names, or the modal one when it has axis words.
fn motion(st: &mut State, b: &Block, line: usize, ops: &mut Vec<Op>) -> LineResult {
    let unit = st.unit();
    let (code, col) = match b.motion {
        Some((800, col)) if b.any_axis() => {
            return Err((
                b.axes.iter().flatten().next().map_or(col, |a| a.1),
                "axis words with G80 (the motion mode is cancelled)".into(),
            ))
        }
        Some(m) => m,
        None if b.any_axis() => match st.motion_code() {
            Some(c) => (i64::from(c), 1),
            None => {
                return Err((
                    b.axes.iter().flatten().next().map_or(1, |a| a.1),
                    "coordinates without a motion mode (G0/G1/G2/G3)".into(),
                ))
            }
        },
        None => return Ok(()),
    };
    let cols = columns(&b.axes, col);
    let centre = b.ijk.iter().any(Option::is_some) || b.r.is_some();
    if matches!(code, 0 | 10 | 20 | 30) && !b.any_axis() && !(code >= 20 && centre) {
        // A motion code alone sets the mode for the lines after it (Grbl, LinuxCNC).
        return set_motion(st, code, col);
    }
    if let Some((_, gcol)) = b.machine {
        if !matches!(code, 0 | 10) {
            return Err((gcol, format!("G53 needs G0 or G1, not {}", name('G', code))));
        }
    }
    let was_drilling = matches!(st.motion, Some(Motion::Drill(_)));
    set_motion(st, code, col)?;
    match code {
        382..=385 => {
            let target = targets(st, b, unit);
            crate::cycles::probe(st, target, code, (line, col), cols, ops)?;
        }
        0 | 10 => {
            let target = targets(st, b, unit);
            if code == 10 && st.inverse_time {
                let inv = inverse_f(st, col)?;
                let d: [f64; 4] = core::array::from_fn(|k| target[k] - st.pos[k]);
                let length = crate::lookahead::path_speed_cap(&d, &st.cfg).0;
                st.line_feed = Some(inverse_feed(length, inv, col)?);
            } else if code == 10 && st.feed.is_none() {
                return Err((col, "G1 without a feed rate (F)".into()));
            }
            linear(st, target, code == 0, line, cols, ops)?;
        }
        20 | 30 => {
            if st.inverse_time {
                inverse_f(st, col)?;
            } else if st.feed.is_none() {
                return Err((col, "arc without a feed rate (F)".into()));
            }
            if let (Some((_, rcol)), true) = (b.r, b.ijk.iter().any(Option::is_some)) {
                return Err((
                    rcol,
                    "an arc takes R or I/J/K, not both: give its centre one way".into(),
                ));
            }
            let target = targets(st, b, unit);
            let ijk = b.ijk.map(|v| v.map(|(x, _)| x));
            arc(
                st,
                target,
                ijk,
                b.r,
                code == 20,
                unit,
                (line, col),
                cols,
                ops,
            )?;
        }
        810..=830 if st.inverse_time => {
            return Err((
                col,
                "canned cycles cannot run in inverse time (G93): G94 first".into(),
            ))
        }
        810..=830 => crate::drill::cycle(st, code, b, (line, col), was_drilling, ops)?,
        _ => {}
    }
    Ok(())
}

/// G93's F for this motion line, which it must give.
fn inverse_f(st: &State, col: usize) -> Result<f64, (usize, String)> {
    st.inverse.ok_or((
        col,
        "G93 (inverse time) needs a feed rate (F) on every G1, G2 and G3 line".into(),
    ))
}

/// The feed (mm/min) that takes a path of `length` mm in 1/`inv` minutes (G93), within what a
/// board can be told.
pub(crate) fn inverse_feed(length: f64, inv: f64, col: usize) -> Result<f64, (usize, String)> {
    let feed = length * inv;
    if length > 0.0 && !(MIN_FEED..=MAX_FEED).contains(&feed) {
        return Err((
            col,
            format!("inverse-time F{inv} over {length:.3} mm is a feed of {feed:.3} mm/min, outside the {MIN_FEED}…{MAX_FEED} a board can be told"),
        ));
    }
    Ok(feed)
}

/// Where a move's named axes go (work mm), in the distance mode, or in machine coordinates
/// under G53.
pub(crate) fn targets(st: &State, b: &Block, unit: f64) -> [f64; 4] {
    core::array::from_fn(|k| match b.axes[k] {
        Some((v, _)) if b.machine.is_some() => v * unit - st.offset[k],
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
pub(crate) fn columns(axes: &[Val; 4], col: usize) -> [usize; 4] {
    core::array::from_fn(|k| axes[k].map_or(col, |a| a.1))
}

/// The machine codes outside the spindle, coolant and stop groups.
fn mcode(
    st: &mut State,
    code: i64,
    col: usize,
    b: &Block,
    line: usize,
    ops: &mut Vec<Op>,
    warns: &mut Vec<Warning>,
) -> LineResult {
    let named: Vec<(usize, f64, usize)> = (0..4)
        .filter_map(|k| b.axes[k].map(|(v, c)| (k, v, c)))
        .collect();
    if matches!(code, 106 | 107 | 280) {
        return tool(st, code, col, b, ops);
    }
    let (p, s) = (b.p, b.s);
    match code {
        82 => st.e_relative = false,
        83 => st.e_relative = true,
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
        114 => ops.push(Op::Report(st.pos)),
        900 => {
            crate::shaping::m900(st.cfg_mut(), b.ijk[2], col)?;
            let at = b.ijk[2].map_or(col, |k| k.1);
            st.cfg.validate().map_err(|e| (at, e.to_string()))?;
            ops.push(Op::Wait);
            ops.push(Op::Configure(Box::new((*st.cfg).clone())));
        }
        593 => {
            // The shaping changes with the machine standing: everything before runs first.
            let axes: Vec<(usize, usize)> = named.iter().map(|n| (n.0, n.2)).collect();
            crate::shaping::m593(st.cfg_mut(), &axes, b.f, b.d, p, col)?;
            let at = b.f.or(b.d).or(p).map_or(col, |v| v.1);
            st.cfg.validate().map_err(|e| (at, e.to_string()))?;
            ops.push(Op::Wait);
            ops.push(Op::Configure(Box::new((*st.cfg).clone())));
        }
        92 | 350 | 203 | 204 | 871 | 870 => {
            crate::interp::configure(st, code, col, named, (p, s), ops)?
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
