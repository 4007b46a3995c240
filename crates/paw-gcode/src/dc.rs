//! DC joints in the machine configuration (`[joint.N]`): a motor on an H-bridge with a
//! quadrature encoder, closed by the board's PID at `rate_hz` (docs/gcode.md lists the keys).

use paw_hal::JOINTS;
use paw_proto::msg::JointConfig;
use serde::Deserialize;

/// One DC joint (`[joint.N]`).
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DcJointConfig {
    /// Encoder counts per revolution of the joint: edges of both channels (×4) times the
    /// gearbox (a 500-line encoder on a 20:1 gearbox: 40 000).
    pub counts_per_rev: u32,
    /// Proportional gain, N·m per rad.
    pub kp: f64,
    /// Integral gain, N·m per rad·s.
    pub ki: f64,
    /// Derivative gain, N·m per rad/s.
    pub kd: f64,
    /// Torque at full duty, N·m: the loop's output limit.
    pub torque: f64,
    /// Control rate, Hz (the seed's 300).
    pub rate_hz: u16,
    /// The joint's range, degrees: a segment ending outside is refused before anything moves.
    pub min_deg: f64,
    /// See [`DcJointConfig::min_deg`].
    pub max_deg: f64,
    /// The encoder counts down when the joint turns forward.
    pub invert: bool,
    /// The simulated board's rotor: inertia at the joint, kg·m².
    pub inertia: f64,
    /// The simulated board's rotor: viscous friction, N·m per rad/s.
    pub friction: f64,
}

impl Default for DcJointConfig {
    /// The seed example's joint (the `[pid]` plant of examples/arm-line.toml) with a 40 000-count
    /// encoder, at 300 Hz over ±180°.
    fn default() -> Self {
        Self {
            counts_per_rev: 40_000,
            kp: 400.0,
            ki: 200.0,
            kd: 20.0,
            torque: 50.0,
            rate_hz: 300,
            min_deg: -180.0,
            max_deg: 180.0,
            invert: false,
            inertia: 0.05,
            friction: 0.1,
        }
    }
}

impl DcJointConfig {
    /// Checks every value is in range; `n` names the joint in the message.
    pub fn validate(&self, n: usize) -> Result<(), crate::config::ConfigError> {
        let bad = |why: &str| crate::config::ConfigError::value(format!("joint.{n}"), why);
        let fin = |v: f64| v.is_finite();
        if self.counts_per_rev == 0 || !(1..=10_000).contains(&self.rate_hz) {
            return Err(bad("counts_per_rev must be > 0 and rate_hz 1…10000"));
        }
        if ![self.kp, self.ki, self.kd]
            .iter()
            .all(|&g| fin(g) && g >= 0.0)
        {
            return Err(bad("kp, ki and kd must be ≥ 0"));
        }
        if !(fin(self.torque) && self.torque > 0.0) {
            return Err(bad("torque must be > 0"));
        }
        let range = |v: f64| fin(v) && v.abs() <= 2_000_000.0;
        if !(range(self.min_deg) && range(self.max_deg) && self.min_deg < self.max_deg) {
            return Err(bad("min_deg must be below max_deg"));
        }
        if !(fin(self.inertia) && self.inertia > 0.0 && fin(self.friction) && self.friction >= 0.0)
        {
            return Err(bad("inertia must be > 0 and friction ≥ 0"));
        }
        Ok(())
    }

    /// Whether `deg` is within the joint's range.
    pub fn contains(&self, deg: f64) -> bool {
        deg >= self.min_deg && deg <= self.max_deg
    }

    /// The board's message for joint `n`.
    pub fn to_wire(&self, n: u8) -> JointConfig {
        let mdeg = |d: f64| paw_proto::units::Millidegrees::from_deg(d).0;
        JointConfig {
            joint: n,
            counts_per_rev: self.counts_per_rev,
            kp: self.kp as f32,
            ki: self.ki as f32,
            kd: self.kd as f32,
            torque: self.torque as f32,
            rate_hz: self.rate_hz,
            limits: Some((mdeg(self.min_deg), mdeg(self.max_deg))),
            invert: self.invert,
        }
    }
}

/// The most DC joints a configuration names (`[joint.0]` … `[joint.3]`), as boards have.
pub const MAX_JOINTS: usize = JOINTS;
