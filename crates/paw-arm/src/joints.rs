//! `[joints]` of an arm file: what drives each joint — a stepper axis, an RC servo or a DC joint
//! (a motor with an encoder, closed by the board's PID).
//!
//! ```toml
//! [joints]
//! q1 = "x"        # stepper on axis X (x, y, z or e)
//! q2 = "servo 0"  # RC servo output 0 ([servo.0] of the machine config)
//! q3 = "dc 1"     # DC joint 1 ([joint.1] of the machine config)
//! ```

use std::fmt;
use std::str::FromStr;

use serde::Deserialize;

use crate::InputError;

/// What drives one joint.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Drive {
    /// A stepper on this axis (0 = X … 3 = E), its angle in the axis' "mm" (degrees).
    Stepper(usize),
    /// RC servo output N: the angle becomes a pulse width (`[servo.N]`).
    Servo(u8),
    /// DC joint N: the board's closed loop follows the angle (`[joint.N]`).
    Dc(u8),
}

/// A drive name that is not one (the name as given).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("`{0}`: use an axis (\"x\" … \"e\" or \"stepper x\"), \"servo N\" or \"dc N\" (N = 0…3)")]
pub struct DriveNameError(pub String);

impl FromStr for Drive {
    type Err = DriveNameError;
    fn from_str(s: &str) -> Result<Self, DriveNameError> {
        let words: Vec<&str> = s.split_whitespace().collect();
        let axis = |w: &str| {
            ["x", "y", "z", "e"]
                .iter()
                .position(|a| w.eq_ignore_ascii_case(a))
        };
        let number = |w: &str| w.parse::<u8>().ok().filter(|&n| usize::from(n) < 4);
        let bad = || DriveNameError(s.into());
        match words.as_slice() {
            [a] | ["stepper", a] => axis(a).map(Drive::Stepper).ok_or_else(bad),
            ["servo", n] => number(n).map(Drive::Servo).ok_or_else(bad),
            ["dc", n] => number(n).map(Drive::Dc).ok_or_else(bad),
            _ => Err(bad()),
        }
    }
}

impl fmt::Display for Drive {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Drive::Stepper(k) => write!(f, "stepper {}", ["x", "y", "z", "e"][(*k).min(3)]),
            Drive::Servo(n) => write!(f, "servo {n}"),
            Drive::Dc(n) => write!(f, "dc {n}"),
        }
    }
}

/// `[joints]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JointsSection {
    /// Joint 1 (the base).
    pub q1: String,
    /// Joint 2 (the elbow).
    pub q2: String,
    /// Joint 3 (the wrist).
    pub q3: String,
}

/// Without a `[joints]` section: steppers on X, Y and Z (the `[steps]` section's motors).
pub const STEPPERS_XYZ: [Drive; 3] = [Drive::Stepper(0), Drive::Stepper(1), Drive::Stepper(2)];

impl JointsSection {
    /// Each joint's drive; no two joints may share an output.
    pub fn drives(&self) -> Result<[Drive; 3], InputError> {
        let mut out = STEPPERS_XYZ;
        for (j, text) in [&self.q1, &self.q2, &self.q3].into_iter().enumerate() {
            out[j] = text
                .parse()
                .map_err(|e| InputError::new(format!("joints.q{}: {e}", j + 1)))?;
            if let Some(i) = out[..j].iter().position(|d| *d == out[j]) {
                return Err(InputError::new(format!(
                    "joints.q{}: {} already drives q{}",
                    j + 1,
                    out[j],
                    i + 1
                )));
            }
        }
        Ok(out)
    }
}
