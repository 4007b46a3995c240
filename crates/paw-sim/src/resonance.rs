//! What stands behind the motors. A resonant axis: the carriage is a mass on a spring (the belt) behind the motor, damped,
//! `x'' = ω²(u − x) − 2ζω x'`, with `u` the motor's position. Between two steps `u` stands
//! still, so the carriage moves by the oscillator's exact solution over that time: no
//! integration error, however long the interval.
//!
//! An extruder's melt: what leaves the nozzle lags what the motor pushes, to first order
//! (`τ m' + m = u`), solved exactly between steps as well.
//!
//! Positions are in steps (the board's unit); the trace converts them.

/// One axis' carriage.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Carriage {
    /// Natural frequency, rad/s, and damping ratio.
    w: f64,
    zeta: f64,
    /// Position and velocity, steps and steps/s.
    x: f64,
    v: f64,
    /// The transition over one tick, for `ticks = 1` (the common case): e, v ← Φ (e, v).
    phi: [f64; 4],
    tick_s: f64,
}

impl Carriage {
    /// A carriage at rest at `at` steps, ringing at `freq_hz` with damping ratio `damping`
    /// (in (0, 1)), advanced in ticks of `tick_hz`.
    pub fn new(freq_hz: f64, damping: f64, at: f64, tick_hz: u32) -> Self {
        let tick_s = 1.0 / f64::from(tick_hz);
        let mut c = Self {
            w: 2.0 * core::f64::consts::PI * freq_hz,
            zeta: damping.clamp(1e-6, 0.999),
            x: at,
            v: 0.0,
            phi: [0.0; 4],
            tick_s,
        };
        c.phi = c.transition(tick_s);
        c
    }

    /// Φ(t): the map of (x − u, x') over `t` seconds with `u` standing still.
    fn transition(&self, t: f64) -> [f64; 4] {
        let s = self.zeta * self.w;
        let wd = self.w * (1.0 - self.zeta * self.zeta).sqrt();
        let (sin, cos) = (wd * t).sin_cos();
        let decay = (-s * t).exp();
        [
            decay * (cos + s / wd * sin),
            decay * sin / wd,
            -decay * self.w * self.w / wd * sin,
            decay * (cos - s / wd * sin),
        ]
    }

    /// Lets `ticks` ticks pass with the motor at `u` steps.
    pub fn advance(&mut self, u: f64, ticks: u64) {
        if ticks == 0 {
            return;
        }
        let phi = if ticks == 1 {
            self.phi
        } else {
            self.transition(ticks as f64 * self.tick_s)
        };
        let e = self.x - u;
        let (e, v) = (phi[0] * e + phi[1] * self.v, phi[2] * e + phi[3] * self.v);
        self.x = u + e;
        self.v = v;
    }

    /// The carriage's position, steps.
    pub fn position(&self) -> f64 {
        self.x
    }

    /// The carriage's velocity, steps/s.
    pub fn velocity(&self) -> f64 {
        self.v
    }

    /// How far the carriage swings about `u` (the envelope of its free ring-down: the
    /// amplitude of its offset and velocity), steps.
    pub fn swing(&self, u: f64) -> f64 {
        let e = self.x - u;
        let wd = self.w * (1.0 - self.zeta * self.zeta).sqrt();
        let s = self.zeta * self.w;
        // e(t) = e^{−σt}(A cos ω_d t + B sin ω_d t): its amplitude √(A² + B²).
        let b = (self.v + s * e) / wd;
        (e * e + b * b).sqrt()
    }
}

/// An extruder's melt: the filament out of the nozzle `m` follows the motor's `u` with a
/// first-order lag of `tau` seconds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Melt {
    tau: f64,
    m: f64,
    /// e^(−dt/τ) over one tick.
    decay: f64,
    tick_s: f64,
}

impl Melt {
    /// A melt at rest at `at` steps with lag `tau_s` (> 0), advanced in ticks of `tick_hz`.
    pub fn new(tau_s: f64, at: f64, tick_hz: u32) -> Self {
        let tick_s = 1.0 / f64::from(tick_hz);
        let tau = tau_s.max(1e-6);
        Self {
            tau,
            m: at,
            decay: (-tick_s / tau).exp(),
            tick_s,
        }
    }

    /// Lets `ticks` ticks pass with the motor at `u` steps.
    pub fn advance(&mut self, u: f64, ticks: u64) {
        let decay = if ticks == 1 {
            self.decay
        } else {
            (-(ticks as f64) * self.tick_s / self.tau).exp()
        };
        self.m = u + (self.m - u) * decay;
    }

    /// The filament out of the nozzle so far, steps.
    pub fn extruded(&self) -> f64 {
        self.m
    }

    /// The flow out of the nozzle with the motor at `u`, steps/s.
    pub fn flow(&self, u: f64) -> f64 {
        (u - self.m) / self.tau
    }
}

/// A motor and its load at one moment.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    /// Board tick.
    pub tick: u64,
    /// Which axis.
    pub axis: u8,
    /// The motor's position, steps.
    pub motor: i64,
    /// The carriage's position (X, Y, Z), or the filament out of the nozzle (E), steps.
    pub load: f64,
}

/// Ticks between two samples (1 ms).
pub const SAMPLE_TICKS: u64 = crate::board::SIM_TICK_HZ as u64 / 1000;

/// The most samples a run keeps (14 MB: ten minutes of one axis moving); later ones are
/// dropped.
pub const MAX_SAMPLES: usize = 600_000;

/// A load closer than this to standing on its motor (steps) is not sampled.
const STILL: f64 = 1e-4;

/// A carriage or a melt: what [`RecordingPins::advance`] moves on behind a motor.
pub(crate) trait Load {
    fn advance(&mut self, u: f64, ticks: u64);
    fn position(&self) -> f64;
    /// How far it still is from standing on its motor at `u`.
    fn unsettled(&self, u: f64) -> f64;
}

impl Load for Carriage {
    fn advance(&mut self, u: f64, ticks: u64) {
        Carriage::advance(self, u, ticks);
    }
    fn position(&self) -> f64 {
        Carriage::position(self)
    }
    fn unsettled(&self, u: f64) -> f64 {
        self.swing(u)
    }
}

impl Load for Melt {
    fn advance(&mut self, u: f64, ticks: u64) {
        Melt::advance(self, u, ticks);
    }
    fn position(&self) -> f64 {
        self.extruded()
    }
    fn unsettled(&self, u: f64) -> f64 {
        (u - self.extruded()).abs()
    }
}

/// Moves `load` on `ticks` ticks from `now` behind a motor at `u`, sampled at each whole
/// [`SAMPLE_TICKS`] the interval crosses while it still moves (when `samples` is given).
pub(crate) fn carry(
    load: &mut dyn Load,
    axis: u8,
    u: i64,
    (now, ticks): (u64, u64),
    mut samples: Option<&mut Vec<Sample>>,
) {
    let (mut t, end) = (now, now + ticks);
    let uf = u as f64;
    if let Some(rows) = samples.as_mut() {
        while t < end && load.unsettled(uf) > STILL {
            let next = (t / SAMPLE_TICKS + 1) * SAMPLE_TICKS;
            let to = next.min(end);
            load.advance(uf, to - t);
            t = to;
            if t == next && rows.len() < MAX_SAMPLES {
                rows.push(Sample {
                    tick: t,
                    axis,
                    motor: u,
                    load: load.position(),
                });
            }
        }
    }
    load.advance(uf, end - t);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_melt_closes_a_step_of_the_motor_by_1_minus_1_over_e_in_one_lag() {
        let mut m = Melt::new(0.04, 0.0, 200_000);
        m.advance(100.0, 8_000); // 40 ms at once
        assert!((m.extruded() - 100.0 * (1.0 - (-1.0f64).exp())).abs() < 1e-9);
        let mut n = Melt::new(0.04, 0.0, 200_000);
        for _ in 0..8_000 {
            n.advance(100.0, 1);
        }
        assert!((n.extruded() - m.extruded()).abs() < 1e-9);
        assert!((m.flow(100.0) - (100.0 - m.extruded()) / 0.04).abs() < 1e-9);
    }

    #[test]
    fn a_step_of_the_motor_rings_at_the_damped_frequency_and_decays_at_the_damping() {
        let (f, z, hz) = (42.0, 0.08, 200_000);
        let mut c = Carriage::new(f, z, 0.0, hz);
        // One step of 1, from rest: e(t) = −e^{−σt}(cos ω_d t + σ/ω_d sin ω_d t), whose
        // envelope is 1/√(1 − ζ²).
        let first = 1.0 / (1.0 - z * z).sqrt();
        assert!((c.swing(1.0) - first).abs() < 1e-12);
        let period = 1.0 / (f * (1.0 - z * z).sqrt());
        let ticks = (period * f64::from(hz)).round() as u64;
        for _ in 0..ticks {
            c.advance(1.0, 1);
        }
        let decay = (-z * 2.0 * core::f64::consts::PI * f * ticks as f64 / f64::from(hz)).exp();
        assert!(
            (c.swing(1.0) - first * decay).abs() < 1e-6,
            "{}",
            c.swing(1.0)
        );
        // Tick by tick or all at once: the same exact solution.
        let mut d = Carriage::new(f, z, 0.0, hz);
        d.advance(1.0, ticks);
        assert!((d.position() - c.position()).abs() < 1e-9);
        assert!((d.velocity() - c.velocity()).abs() < 1e-6);
    }
}
