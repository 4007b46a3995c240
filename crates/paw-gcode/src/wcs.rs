//! Work coordinates, as Grbl 1.1 and LinuxCNC have them: the nine coordinate systems
//! G54–G59.3 (set by `G10 L2` / `G10 L20`), the G92 offset beside them, the dynamic tool length
//! offset (`G43.1 Z` / `G49`) and the stored positions of `G28.1` / `G30.1`.
//!
//! The program's coordinates are work coordinates; the board only ever moves in machine
//! coordinates: machine = work + the active system's offset + the G92 offset (+ the tool length
//! on Z). [`Stored`] is what outlives a restart (Grbl keeps it in EEPROM; paw in a state file
//! next to the machine config, [`crate::config_file::offsets_path`]); the G92 offset and the
//! tool length start at zero with every interpreter, as after a Grbl reset.

use serde::{Deserialize, Serialize};

use crate::block::{Block, Val};
use crate::interp::{LineResult, Op, State};

/// The coordinate systems' names, in order (their `P` numbers in `G10 L2 P…` are 1…9).
pub const SYSTEMS: [&str; 9] = [
    "G54", "G55", "G56", "G57", "G58", "G59", "G59.1", "G59.2", "G59.3",
];

/// What is kept across restarts: the coordinate systems' offsets and the two stored positions
/// (X, Y, Z in machine mm; E has none, as Grbl).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Stored {
    /// G54 … G59.3: each system's origin in machine coordinates, mm.
    #[serde(with = "systems")]
    pub systems: [[f64; 3]; 9],
    /// The position `G28` goes to (set by `G28.1`), machine mm.
    #[serde(rename = "G28")]
    pub g28: [f64; 3],
    /// The position `G30` goes to (set by `G30.1`), machine mm.
    #[serde(rename = "G30")]
    pub g30: [f64; 3],
}

/// The nine systems as a table keyed by their names (`G54 = [x, y, z]` …) in the state file.
mod systems {
    use super::SYSTEMS;
    use serde::{Deserialize, Deserializer, Serialize, Serializer};
    use std::collections::BTreeMap;

    pub(super) fn serialize<S: Serializer>(v: &[[f64; 3]; 9], s: S) -> Result<S::Ok, S::Error> {
        let map: BTreeMap<&str, [f64; 3]> = SYSTEMS.iter().copied().zip(*v).collect();
        map.serialize(s)
    }

    pub(super) fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<[[f64; 3]; 9], D::Error> {
        let map = BTreeMap::<String, [f64; 3]>::deserialize(d)?;
        let mut out = [[0.0; 3]; 9];
        for (name, v) in map {
            let k = SYSTEMS.iter().position(|s| *s == name).ok_or_else(|| {
                serde::de::Error::custom(format!(
                    "`{name}` is not a coordinate system (G54 … G59.3)"
                ))
            })?;
            if v.iter().any(|x| !x.is_finite()) {
                return Err(serde::de::Error::custom(format!(
                    "{name}: not a finite offset"
                )));
            }
            out[k] = v;
        }
        Ok(out)
    }
}

impl Stored {
    /// The state file's text: a comment saying what it is, then the values.
    pub fn to_toml(&self) -> String {
        let body = toml::to_string(self).unwrap_or_default();
        format!(
            "# paw's work offsets (G10 L2/L20, G28.1, G30.1), machine mm: written by paw as they\n\
             # change, read with the machine config beside it. Edit with care, or delete to clear.\n{body}"
        )
    }
}

/// The offsets in force in an interpreter.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Offsets {
    /// The systems and stored positions (what is kept).
    pub stored: Stored,
    /// The active system: 0 = G54 … 8 = G59.3.
    pub active: usize,
    /// The G92 offset, mm (X, Y, Z, E).
    pub g92: [f64; 4],
    /// The G92 offset a `G92.2` suspended, restored by `G92.3`.
    pub g92_saved: [f64; 4],
    /// The tool length offset on Z (`G43.1 Z…`), mm.
    pub tool_length: f64,
}

impl Offsets {
    /// Machine = work + this, per axis: the active system, G92 and the tool length on Z.
    pub fn total(&self) -> [f64; 4] {
        let w = self.stored.systems[self.active];
        [
            w[0] + self.g92[0],
            w[1] + self.g92[1],
            w[2] + self.g92[2] + self.tool_length,
            self.g92[3],
        ]
    }

    /// The active system's name (`G54` …).
    pub fn active_name(&self) -> &'static str {
        SYSTEMS[self.active]
    }
}

/// `P` of `G10 L2/L20` as a system index: P0 the active one, P1…P9 G54…G59.3.
fn system_of(st: &State, p: Val, col: usize) -> Result<usize, (usize, String)> {
    let Some((v, pcol)) = p else {
        return Err((
            col,
            "G10 needs P, the coordinate system: 0 the active one, 1…9 G54…G59.3".into(),
        ));
    };
    if !(v.fract() == 0.0 && (0.0..=9.0).contains(&v)) {
        return Err((
            pcol,
            format!("P{v} is not a coordinate system: 0 the active one, 1…9 G54…G59.3"),
        ));
    }
    Ok(if v == 0.0 {
        st.off.active
    } else {
        v as usize - 1
    })
}

/// Refuses E among the axes of a command that has X, Y and Z only.
fn xyz_only(b: &Block, what: &str) -> LineResult {
    match b.axes[3] {
        Some((_, col)) => Err((col, format!("{what} sets X, Y and Z only, not E"))),
        None => Ok(()),
    }
}

/// `G10 L2 Pn X… Y… Z…` sets system n's origin (machine mm); `G10 L20 Pn …` sets it so the
/// machine's position reads the given work coordinates in it. Only the named axes change.
pub(crate) fn g10(st: &mut State, col: usize, b: &Block, unit: f64) -> LineResult {
    let Some((l, lcol)) = b.l else {
        return Err((
            col,
            "G10 needs L2 (set an offset) or L20 (set it from the position)".into(),
        ));
    };
    if l != 2.0 && l != 20.0 {
        return Err((
            lcol,
            format!("G10 L{l} is not implemented: paw has L2 and L20 (no tool table)"),
        ));
    }
    if let Some((_, rcol)) = b.r {
        return Err((
            rcol,
            "G10 R (coordinate rotation) is not implemented".into(),
        ));
    }
    xyz_only(b, "G10")?;
    let k = system_of(st, b.p, col)?;
    let machine = st.machine();
    let mut sys = st.off.stored.systems[k];
    for (axis, v) in b.axes.iter().take(3).enumerate() {
        if let Some((v, _)) = *v {
            sys[axis] = if l == 2.0 {
                v * unit
            } else {
                let tlo = if axis == 2 { st.off.tool_length } else { 0.0 };
                machine[axis] - v * unit - st.off.g92[axis] - tlo
            };
        }
    }
    check_finite(&sys, col)?;
    st.change_offsets(|o| o.stored.systems[k] = sys);
    Ok(())
}

fn check_finite(v: &[f64], col: usize) -> LineResult {
    match v.iter().all(|x| x.abs() <= crate::MAX_POSITION_MM) {
        true => Ok(()),
        false => Err((
            col,
            format!(
                "an offset beyond the ±{} mm a board can address",
                crate::MAX_POSITION_MM
            ),
        )),
    }
}

/// `G92 X…` declares the position (the G92 offset takes up the difference), bare `G92` makes
/// the position 0 on every axis; `G92.1` clears the offset, `G92.2` suspends it, `G92.3` brings
/// a suspended one back.
pub(crate) fn g92(st: &mut State, code: i64, col: usize, b: &Block, unit: f64) -> LineResult {
    if code != 920 {
        if let Some((_, c)) = b.axes.iter().flatten().next() {
            return Err((
                *c,
                format!("{} takes no axis words", crate::block::name('G', code)),
            ));
        }
    }
    match code {
        921 => st.change_offsets(|o| {
            o.g92 = [0.0; 4];
            o.g92_saved = [0.0; 4];
        }),
        922 => st.change_offsets(|o| o.g92 = [0.0; 4]),
        923 => st.change_offsets(|o| o.g92 = o.g92_saved),
        _ if !b.any_axis() && st.dialect == crate::Dialect::Grbl => {
            return Err((
                col,
                "G92 needs axis words in Grbl's reading (paw's and Marlin's bare G92 sets every axis to 0)".into(),
            ));
        }
        _ => {
            let machine = st.machine();
            let mut g92 = st.off.g92;
            let base = Offsets {
                g92: [0.0; 4],
                ..st.off
            }
            .total();
            let any = b.any_axis();
            for k in 0..4 {
                let v = match b.axes[k] {
                    Some((v, _)) => v * unit,
                    None if !any => 0.0,
                    None => continue,
                };
                g92[k] = machine[k] - v - base[k];
            }
            check_finite(&g92, col)?;
            st.change_offsets(|o| {
                o.g92 = g92;
                o.g92_saved = g92;
            });
        }
    }
    Ok(())
}

/// `G43.1 Z…` sets the tool length offset, `G49` cancels it.
pub(crate) fn tool_length(
    st: &mut State,
    code: i64,
    col: usize,
    b: &Block,
    unit: f64,
) -> LineResult {
    let tlo = match code {
        490 => 0.0,
        _ => {
            if let Some((_, c)) = b.axes[..2].iter().chain(&b.axes[3..]).flatten().next() {
                return Err((*c, "G43.1 takes Z only (the tool's length)".into()));
            }
            let Some((z, _)) = b.axes[2] else {
                return Err((col, "G43.1 needs Z, the tool length offset".into()));
            };
            if let Some((m, _)) = b.motion {
                return Err((
                    col,
                    format!(
                        "G43.1 and {} both use the line's axis words",
                        crate::block::name('G', m)
                    ),
                ));
            }
            z * unit
        }
    };
    check_finite(&[tlo], col)?;
    st.change_offsets(|o| o.tool_length = tlo);
    Ok(())
}

/// `G28.1` / `G30.1`: the machine's position becomes the stored one.
pub(crate) fn store(st: &mut State, code: i64, b: &Block) -> LineResult {
    if let Some((_, c)) = b.axes.iter().flatten().next() {
        return Err((
            *c,
            format!(
                "{} stores the position the machine stands at: it takes no axis words",
                crate::block::name('G', code)
            ),
        ));
    }
    let m = st.machine();
    let at = [m[0], m[1], m[2]];
    st.change_offsets(|o| match code {
        281 => o.stored.g28 = at,
        _ => o.stored.g30 = at,
    });
    Ok(())
}

/// Grbl's `G28` / `G30`: a rapid to the intermediate point the axis words give (work
/// coordinates, in the distance mode), then to the stored position — only the named axes when
/// some are, all of X, Y and Z when none is.
pub(crate) fn go_stored(
    st: &mut State,
    code: i64,
    (line, col): (usize, usize),
    b: &Block,
    ops: &mut Vec<Op>,
) -> LineResult {
    xyz_only(b, crate::block::name('G', code).as_str())?;
    let unit = st.unit();
    let cols = crate::line::columns(&b.axes, col);
    if b.any_axis() {
        let via = crate::line::targets(st, b, unit);
        crate::interp::linear(st, via, true, line, cols, ops)?;
    }
    let stored = if code == 280 {
        st.off.stored.g28
    } else {
        st.off.stored.g30
    };
    let mut target = st.pos;
    for k in 0..3 {
        if !b.any_axis() || b.axes[k].is_some() {
            target[k] = stored[k] - st.offset[k];
        }
    }
    crate::interp::linear(st, target, true, line, cols, ops)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_state_file_keeps_every_system_and_both_stored_positions() {
        let mut s = Stored::default();
        s.systems[0] = [1.5, -2.0, 3.25];
        s.systems[8] = [9.0, 8.0, 7.0];
        s.g28 = [0.0, 0.0, -1.0];
        s.g30 = [10.0, 20.0, -5.0];
        let text = s.to_toml();
        assert!(text.contains("\"G59.3\" = [9.0, 8.0, 7.0]"), "{text}");
        assert!(text.starts_with("# paw's work offsets"), "{text}");
        let back: Stored = toml::from_str(&text).unwrap();
        assert_eq!(back, s);
    }

    #[test]
    fn a_state_file_naming_an_unknown_system_is_refused_with_its_name() {
        let e =
            toml::from_str::<Stored>("G28 = [0,0,0]\nG30 = [0,0,0]\n[systems]\nG60 = [1, 2, 3]\n")
                .unwrap_err();
        assert!(
            e.to_string().contains("`G60` is not a coordinate system"),
            "{e}"
        );
    }

    #[test]
    fn the_total_offset_adds_the_system_g92_and_the_tool_length_on_z_only() {
        let mut o = Offsets::default();
        o.stored.systems[1] = [10.0, 20.0, 30.0];
        o.active = 1;
        o.g92 = [1.0, 2.0, 3.0, 4.0];
        o.tool_length = 0.5;
        assert_eq!(o.total(), [11.0, 22.0, 33.5, 4.0]);
        assert_eq!(o.active_name(), "G55");
    }
}
