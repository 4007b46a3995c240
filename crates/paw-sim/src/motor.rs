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

/// Longest integration step, s.
const STEP_S: f64 = 50e-6;

/// One simulated DC joint.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DcMotor {
    /// Rotor inertia at the joint, kg·m² (> 0).
    pub inertia: f64,
    /// Viscous friction at the joint, N·m per rad/s (≥ 0).
    pub friction: f64,
    /// Torque at full duty, N·m (the torque limit).
    pub torque: f64,
    /// Encoder counts per joint revolution.
    pub counts_per_rev: u32,
    /// The encoder counts down when the joint turns forward.
    pub invert: bool,
    /// Joint angle, rad.
    pub angle: f64,
    /// Joint velocity, rad/s.
    pub velocity: f64,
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
            inertia,
            friction,
            torque,
            counts_per_rev,
            invert: false,
            angle: angle_deg.to_radians(),
            velocity: 0.0,
            duty: 0,
        }
    }

    /// Runs the rotor `seconds` on at the current duty.
    pub fn advance(&mut self, seconds: f64) {
        if !(self.inertia > 0.0) || !(seconds > 0.0) {
            return;
        }
        let duty = f64::from(self.duty.clamp(-i32::from(FULL_DUTY), i32::from(FULL_DUTY)));
        let tau = duty / f64::from(FULL_DUTY) * self.torque;
        let n = (seconds / STEP_S).ceil().max(1.0);
        let h = seconds / n;
        for _ in 0..n as u64 {
            self.velocity += h * (tau - self.friction * self.velocity) / self.inertia;
            self.angle += h * self.velocity;
        }
    }

    /// The encoder's count (unwrapped).
    pub fn count(&self) -> i64 {
        let c = (self.angle / TAU * f64::from(self.counts_per_rev)).floor() as i64;
        if self.invert {
            -c
        } else {
            c
        }
    }

    /// The joint angle, degrees.
    pub fn degrees(&self) -> f64 {
        self.angle.to_degrees()
    }
}
