//! One line's words sorted into a block, as RS-274/NGC reads it: at most one code of each
//! modal group (two of one group are refused, naming both, as Grbl's `error:21`), the axis and
//! parameter words beside them. [`crate::interp`] then runs the block in RS-274's order of
//! execution.

use crate::interp::AXIS_LETTERS;
use crate::lex::Word;

/// A word's value and its column.
pub(crate) type Val = Option<(f64, usize)>;

/// A G or M code (G as its number ×10: G38.2 is 382) and its column.
pub(crate) type Code = Option<(i64, usize)>;

/// A line's words, by what they do.
#[derive(Debug, Default)]
pub(crate) struct Block {
    /// X, Y, Z, E.
    pub axes: [Val; 4],
    /// I, J, K.
    pub ijk: [Val; 3],
    pub r: Val,
    pub p: Val,
    pub s: Val,
    pub f: Val,
    /// D (M593's damping; G41's tool radius, which paw does not compensate).
    pub d: Val,
    pub q: Val,
    pub l: Val,
    /// T (a tool number: skipped, paw has no tool changer).
    pub t: Val,
    /// Group 1: G0 G1 G2 G3 G38.x G80 G81 G82 G83.
    pub motion: Code,
    /// Group 0: G4 G10 G28 G28.1 G30 G30.1 G92 G92.1 G92.2 G92.3 (G53 is `machine`).
    pub non_modal: Code,
    /// G53: this line's coordinates are machine coordinates.
    pub machine: Code,
    /// The modal groups other than motion, each at most once: (group, code, column).
    pub modal: Vec<(u8, i64, usize)>,
    /// M0 M1 M2 M30.
    pub m_stop: Code,
    /// M3 M4 M5.
    pub m_spindle: Code,
    /// M7 M8 M9.
    pub m_coolant: Code,
    /// Any other M code (paw's and Marlin's machine codes): one per line.
    pub m_other: Code,
}

/// A G code's modal group (RS-274/NGC's numbering; 0 = non-modal, 100 = G53), or `None` for a
/// code outside every group paw knows.
fn g_group(code: i64) -> Option<u8> {
    Some(match code {
        0 | 10 | 20 | 30 | 382..=385 | 800..=830 => 1,
        40 | 100 | 280 | 281 | 300 | 301 | 920..=923 => 0,
        530 => 100,
        170 | 180 | 190 => 2,
        900 | 910 => 3,
        901 | 911 => 4,
        930 | 940 | 950 => 5,
        200 | 210 => 6,
        400..=420 => 7,
        430 | 431 | 490 => 8,
        980 | 990 => 10,
        540 | 550 | 560 | 570 | 580 | 590..=593 => 12,
        610 | 611 | 640 => 13,
        _ => return None,
    })
}

/// An M code's group: 4 stop, 7 spindle, 8 coolant, 0 the rest.
fn m_group(code: i64) -> u8 {
    match code {
        0 | 1 | 2 | 30 => 4,
        3..=5 => 7,
        7..=9 => 8,
        _ => 0,
    }
}

/// A code as G-code writes it: `G38.2`, `G1`, `M30`.
pub(crate) fn name(letter: char, code: i64) -> String {
    if letter == 'M' || code % 10 == 0 {
        let n = if letter == 'M' { code } else { code / 10 };
        format!("{letter}{n}")
    } else {
        format!("{letter}{}.{}", code / 10, code % 10)
    }
}

/// Two codes of one group on a line.
fn conflict(letter: char, (first, second): (i64, i64), col: usize, what: &str) -> (usize, String) {
    (
        col,
        format!(
            "{} and {} on one line: both {what} (one modal group; Grbl's error:21)",
            name(letter, first),
            name(letter, second)
        ),
    )
}

fn what_group(g: u8) -> &'static str {
    match g {
        0 => "are non-modal commands",
        1 => "set the motion mode",
        2 => "select the plane",
        3 => "set the distance mode",
        4 => "set the arc distance mode",
        5 => "set the feed rate mode",
        6 => "set the units",
        7 => "set cutter compensation",
        8 => "set the tool length offset",
        10 => "set the canned cycles' return mode",
        12 => "select the coordinate system",
        13 => "set the path control mode",
        _ => "are in one group",
    }
}

impl Block {
    /// Sorts `words` into a block; `homing` lines (G28) may name axes without numbers.
    pub(crate) fn of(words: &[Word]) -> Result<Self, (usize, String)> {
        let mut b = Block::default();
        for w in words {
            let val = Some((w.value, w.col));
            match w.letter {
                'G' => b.g(w)?,
                'M' => b.m(w)?,
                'X' | 'Y' | 'Z' | 'E' => {
                    let k = AXIS_LETTERS
                        .iter()
                        .position(|&c| c == w.letter)
                        .unwrap_or(0);
                    once(&mut b.axes[k], val, w)?;
                }
                'I' | 'J' | 'K' => once(&mut b.ijk[(w.letter as u8 - b'I') as usize], val, w)?,
                'R' => once(&mut b.r, val, w)?,
                'P' => once(&mut b.p, val, w)?,
                'S' => once(&mut b.s, val, w)?,
                'F' => once(&mut b.f, val, w)?,
                'Q' => once(&mut b.q, val, w)?,
                'L' => once(&mut b.l, val, w)?,
                'T' => once(&mut b.t, val, w)?,
                'D' => once(&mut b.d, val, w)?,
                'N' | 'H' => {}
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
        Ok(b)
    }

    fn g(&mut self, w: &Word) -> Result<(), (usize, String)> {
        let code = paw_proto::units::round(w.value * 10.0) as i64;
        let Some(group) = g_group(code) else {
            // Codes outside the groups (G29 levelling, G5 splines …) are the caller's to judge.
            self.modal.push((u8::MAX, code, w.col));
            return Ok(());
        };
        let slot = match group {
            1 => &mut self.motion,
            0 => &mut self.non_modal,
            100 => &mut self.machine,
            _ => {
                if let Some(&(_, first, _)) = self.modal.iter().find(|m| m.0 == group) {
                    return Err(conflict('G', (first, code), w.col, what_group(group)));
                }
                self.modal.push((group, code, w.col));
                return Ok(());
            }
        };
        if let Some((first, _)) = *slot {
            return Err(conflict('G', (first, code), w.col, what_group(group)));
        }
        *slot = Some((code, w.col));
        Ok(())
    }

    fn m(&mut self, w: &Word) -> Result<(), (usize, String)> {
        if w.value.fract() != 0.0 || w.value < 0.0 {
            return Err((w.col, format!("M{} is not a valid M code", w.value)));
        }
        let code = w.value as i64;
        let (slot, what) = match m_group(code) {
            4 => (&mut self.m_stop, "stop the program"),
            7 => (&mut self.m_spindle, "set the spindle"),
            8 => (&mut self.m_coolant, "set the coolant"),
            _ => (
                &mut self.m_other,
                "are machine codes (paw runs one of those per line)",
            ),
        };
        if let Some((first, _)) = *slot {
            return Err(conflict('M', (first, code), w.col, what));
        }
        *slot = Some((code, w.col));
        Ok(())
    }

    /// Whether an axis word is on the line.
    pub(crate) fn any_axis(&self) -> bool {
        self.axes.iter().any(Option::is_some)
    }

    /// The code of modal `group` on the line.
    pub(crate) fn modal(&self, group: u8) -> Code {
        self.modal
            .iter()
            .find(|m| m.0 == group)
            .map(|&(_, c, col)| (c, col))
    }
}

/// A parameter word given once per line.
fn once(slot: &mut Val, val: Val, w: &Word) -> Result<(), (usize, String)> {
    if slot.is_some() {
        return Err((w.col, format!("{} given twice", w.letter)));
    }
    *slot = val;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lex::lex_line;

    fn block(line: &str) -> Result<Block, (usize, String)> {
        Block::of(&lex_line(line).unwrap())
    }

    #[test]
    fn codes_of_different_groups_share_a_line() {
        let b = block("G17 G20 G90 G94 G54 M0 M5 M9").unwrap();
        assert_eq!(b.m_stop, Some((0, 21)));
        assert_eq!(b.m_spindle, Some((5, 24)));
        assert_eq!(b.m_coolant, Some((9, 27)));
        assert_eq!(b.modal(12), Some((540, 17)));
    }

    #[test]
    fn two_codes_of_one_group_are_refused_naming_both() {
        let (col, msg) = block("G17 G18 G2 X1").unwrap_err();
        assert_eq!(col, 5);
        assert!(
            msg.contains("G17 and G18") && msg.contains("error:21"),
            "{msg}"
        );
        let (_, msg) = block("G0 G38.2 Z-1").unwrap_err();
        assert!(msg.contains("G0 and G38.2"), "{msg}");
        let (_, msg) = block("M3 M4").unwrap_err();
        assert!(msg.contains("M3 and M4"), "{msg}");
        let (_, msg) = block("G55 G59.1").unwrap_err();
        assert!(msg.contains("G55 and G59.1"), "{msg}");
        let (_, msg) = block("M92 X80 M203 X5").unwrap_err();
        assert!(msg.contains("M92 and M203"), "{msg}");
    }

    #[test]
    fn g53_sits_beside_a_motion_code() {
        let b = block("G53 G0 Z0").unwrap();
        assert_eq!(b.machine, Some((530, 1)));
        assert_eq!(b.motion, Some((0, 5)));
    }
}
