//! The simulated board's DC joints: a motor on an H-bridge turning a rotor, and the quadrature
//! encoder on its shaft — the plant `paw plan arm --pid` documents, so the device's own loop
//! closes on it.
//!
//! The rotor: `J·q̈ = τ − b·q̇` with `τ = duty · τ_full` (the bridge's duty times the torque at
//! full duty, which is also the torque limit; back-EMF folded into `b`), integrated by
//! semi-implicit Euler in steps of at most 50 µs with the duty held between the device's
//! updates. The encoder counts `⌊q · counts_per_rev / 2π⌋`, as a ×4 quadrature decoder does.

use core::f64::consts::TAU;

use paw_hal::FULL_DUTY;
use paw_plan::Rotor;

/// Longest integration step, s.
const STEP_S: f64 = 50e-6;

/// One simulated DC joint.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DcMotor {
    /// The rotor at the joint: inertia kg·m², viscous friction N·m per rad/s, angle rad,
    /// velocity rad/s (paw-plan's, as `paw plan arm --pid` runs it).
    pub rotor: Rotor<f64>,
    /// Torque at full duty, N·m (the torque limit).
    pub torque: f64,
    /// Encoder counts per joint revolution.
    pub counts_per_rev: u32,
    /// The encoder counts down when the joint turns forward.
    pub invert: bool,
    /// The bridge's duty as last driven, −65 535 … 65 535.
    pub duty: i32,
}

impl DcMotor {
    /// A motor at rest at `angle_deg`.
    pub fn new(
        inertia: f64,
        friction: f64,
        torque: f64,
        counts_per_rev: u32,
        angle_deg: f64,
    ) -> Self {
        Self {
            rotor: Rotor {
                inertia,
                friction,
                angle: angle_deg.to_radians(),
                velocity: 0.0,
            },
            torque,
            counts_per_rev,
            invert: false,
            duty: 0,
        }
    }

    /// Runs the rotor `seconds` on at the current duty.
    pub fn advance(&mut self, seconds: f64) {
        let duty = f64::from(self.duty.clamp(-i32::from(FULL_DUTY), i32::from(FULL_DUTY)));
        let tau = duty / f64::from(FULL_DUTY) * self.torque;
        let steps = (seconds / STEP_S).ceil().clamp(1.0, f64::from(u32::MAX)) as u32;
        self.rotor.advance(tau, seconds, steps);
    }

    /// The encoder's count (unwrapped).
    pub fn count(&self) -> i64 {
        let c = (self.rotor.angle / TAU * f64::from(self.counts_per_rev)).floor() as i64;
        if self.invert {
            -c
        } else {
            c
        }
    }

    /// The joint angle, degrees.
    pub fn degrees(&self) -> f64 {
        self.rotor.angle.to_degrees()
    }
}
