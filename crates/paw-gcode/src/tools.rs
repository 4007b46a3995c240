//! Tool outputs in the dialect: spindle and laser (M3/M4/M5 and the S word), coolant (M7/M8/M9),
//! the fan (M106/M107) and RC servos (M280). Each becomes an [`Op::Tool`], queued with the moves.

use paw_hal::{Tool, FULL_DUTY};

use crate::config::MachineConfig;
use crate::Op;

/// The spindle's modal state.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub(crate) enum Spindle {
    /// M5.
    #[default]
    Off,
    /// M3: constant power.
    On,
    /// M4: laser mode, power follows the path speed.
    Laser,
}

impl Spindle {
    /// Its M code: 3, 4 or 5.
    pub(crate) fn m_code(self) -> u32 {
        match self {
            Self::Off => 5,
            Self::On => 3,
            Self::Laser => 4,
        }
    }
}

type Word = Option<(f64, usize)>;

/// Spindle power `s` as a duty (S / max_s, clamped to full).
fn duty(s: f64, cfg: &MachineConfig) -> u16 {
    ((s / cfg.spindle_max_s).clamp(0.0, 1.0) * f64::from(FULL_DUTY)).round() as u16
}

fn op(tool: Tool, value: u16, laser: bool) -> Op {
    Op::Tool { tool, value, laser }
}

/// The spindle op for the current state and speed.
pub(crate) fn spindle_op(mode: Spindle, speed: f64, cfg: &MachineConfig) -> Op {
    match mode {
        Spindle::Off => op(Tool::Spindle, 0, false),
        Spindle::On => op(Tool::Spindle, duty(speed, cfg), false),
        Spindle::Laser => op(Tool::Spindle, duty(speed, cfg), true),
    }
}

/// Checks an S word as a spindle speed.
pub(crate) fn speed(s: (f64, usize)) -> Result<f64, (usize, String)> {
    if s.0.is_finite() && s.0 >= 0.0 {
        Ok(s.0)
    } else {
        Err((s.1, format!("spindle speed S{} must be zero or more", s.0)))
    }
}

/// The ops of tool M code `code`, or `None` when it is not one.
pub(crate) fn mcode(
    code: u32,
    col: usize,
    p: Word,
    s: Word,
    mode: &mut Spindle,
    spindle_speed: &mut f64,
    cfg: &MachineConfig,
) -> Option<Result<Vec<Op>, (usize, String)>> {
    let ops = match code {
        3..=5 => {
            if let Some(w) = s {
                match speed(w) {
                    Ok(v) => *spindle_speed = v,
                    Err(e) => return Some(Err(e)),
                }
            }
            *mode = match code {
                3 => Spindle::On,
                4 => Spindle::Laser,
                _ => Spindle::Off,
            };
            Ok(vec![spindle_op(*mode, *spindle_speed, cfg)])
        }
        7 => Ok(vec![op(Tool::CoolantMist, 1, false)]),
        8 => Ok(vec![op(Tool::CoolantFlood, 1, false)]),
        9 => Ok(vec![
            op(Tool::CoolantMist, 0, false),
            op(Tool::CoolantFlood, 0, false),
        ]),
        106 => match s {
            Some((v, c)) if !(0.0..=255.0).contains(&v) => {
                Err((c, format!("fan speed S{v} is outside 0…255")))
            }
            _ => {
                let v = s.map_or(255.0, |w| w.0);
                let d = (v / 255.0 * f64::from(FULL_DUTY)).round() as u16;
                Ok(vec![op(Tool::Fan, d, false)])
            }
        },
        107 => Ok(vec![op(Tool::Fan, 0, false)]),
        280 => servo(col, p, s, cfg),
        _ => return None,
    };
    Some(ops)
}

/// M280 P<servo> S<degrees>.
fn servo(col: usize, p: Word, s: Word, cfg: &MachineConfig) -> Result<Vec<Op>, (usize, String)> {
    let (n, pc) = p.ok_or((col, "M280 needs P, the servo number".to_string()))?;
    let (deg, sc) = s.ok_or((col, "M280 needs S, the angle in degrees".to_string()))?;
    let max = crate::config::MAX_SERVOS;
    if !(n >= 0.0 && n.fract() == 0.0 && (n as usize) < max) {
        return Err((pc, format!("servo P{n} is not one of 0…{}", max - 1)));
    }
    let n = n as usize;
    let sv = cfg.servos[n].ok_or((
        pc,
        format!("servo {n} is not configured (add a [servo.{n}] table to the machine config)"),
    ))?;
    let us = sv.pulse_us(deg).ok_or((
        sc,
        format!(
            "angle S{deg} is outside servo {n}'s range [{}, {}]°",
            sv.min_deg, sv.max_deg
        ),
    ))?;
    Ok(vec![op(Tool::Servo(n as u8), us, false)])
}
