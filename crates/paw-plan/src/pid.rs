//! The joint-level PID controller of the seed's step 8.

use crate::real::{finite, positive, Real};
use crate::PlanError;

/// Gains and output limits of a [`Pid`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PidGains<T> {
    /// Proportional gain `kp` (≥ 0).
    pub kp: T,
    /// Integral gain `ki` (≥ 0).
    pub ki: T,
    /// Derivative gain `kd` (≥ 0).
    pub kd: T,
    /// Lowest output (e.g. negative torque limit).
    pub out_min: T,
    /// Highest output.
    pub out_max: T,
}

/// `u = kp·e + kd·ė + ki·∫e`, `e = q_d − q_a`, `ė = q̇_d − q̇_a`, clamped to
/// `[out_min, out_max]`.
///
/// Anti-windup by conditional integration: while the output is saturated, the integral is not
/// grown in the direction that deepens the saturation, so it unwinds at once when the error turns.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pid<T> {
    gains: PidGains<T>,
    integral: T,
}

impl<T: Real> Pid<T> {
    /// A controller with zero integral; gains must be finite and non-negative, `out_min < out_max`.
    pub fn new(gains: PidGains<T>) -> Result<Self, PlanError> {
        for (what, g) in [("kp", gains.kp), ("ki", gains.ki), ("kd", gains.kd)] {
            let g = finite(what, g)?;
            if g < T::zero() {
                return Err(PlanError::NotPositive {
                    what,
                    value: g.wide(),
                });
            }
        }
        let lo = finite("out_min", gains.out_min)?;
        let hi = finite("out_max", gains.out_max)?;
        if lo >= hi {
            return Err(PlanError::EmptyRange {
                what: "PID output limits",
            });
        }
        Ok(Self {
            gains,
            integral: T::zero(),
        })
    }

    /// One control update over `dt` seconds; returns the clamped control input `u`.
    ///
    /// Non-finite measurements or a non-positive `dt` are errors and leave the state untouched.
    pub fn update(&mut self, desired: (T, T), actual: (T, T), dt: T) -> Result<T, PlanError> {
        let dt = positive("dt", dt)?;
        let e = finite("position error", desired.0 - actual.0)?;
        let ed = finite("velocity error", desired.1 - actual.1)?;
        let g = &self.gains;
        let grown = self.integral + e * dt;
        let u_grown = g.kp * e + g.kd * ed + g.ki * grown;
        let deepens =
            (u_grown > g.out_max && e > T::zero()) || (u_grown < g.out_min && e < T::zero());
        if !deepens && grown.is_finite() {
            self.integral = grown;
        }
        let u = g.kp * e + g.kd * ed + g.ki * self.integral;
        Ok(u.max(g.out_min).min(g.out_max))
    }

    /// The accumulated integral `∫e dt`.
    pub fn integral(&self) -> T {
        self.integral
    }

    /// Clears the integral (e.g. after an emergency stop).
    pub fn reset(&mut self) {
        self.integral = T::zero();
    }
}

/// The joint a [`Pid`] is tuned against: a rotor `I q̈ = τ − b q̇` (inertia `I`, viscous friction
/// `b`), integrated by semi-implicit Euler with the torque held over each call. `paw plan arm
/// --pid` and the simulated board's DC joints both run it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rotor<T> {
    /// Inertia at the joint (> 0; a rotor without it does not move).
    pub inertia: T,
    /// Viscous friction, torque per unit of velocity (≥ 0).
    pub friction: T,
    /// Angle (rad).
    pub angle: T,
    /// Angular velocity (rad/s).
    pub velocity: T,
}

impl<T: Real> Rotor<T> {
    /// Runs `seconds` on under `torque` in `steps` equal steps (at least one); nothing for a
    /// non-positive inertia or duration.
    pub fn advance(&mut self, torque: T, seconds: T, steps: u32) {
        if !(self.inertia > T::zero()) || !(seconds > T::zero()) {
            return;
        }
        let n = steps.max(1);
        let h = seconds / T::lit(f64::from(n));
        for _ in 0..n {
            self.velocity =
                self.velocity + h * (torque - self.friction * self.velocity) / self.inertia;
            self.angle = self.angle + h * self.velocity;
        }
    }
}
