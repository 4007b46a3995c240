//! Linear segments with parabolic blends (trapezoidal velocity), in every parametrisation.

use crate::real::{finite, positive, Real};
use crate::sample::{State, Trajectory};
use crate::PlanError;

/// Which two quantities fix an LSPB besides its end positions.
///
/// Velocities and accelerations are magnitudes (> 0); the sign of the move comes from
/// `qf − q0`. A blend fraction `p` is the share of the duration spent in each blend,
/// `tb = p·tf`, with `0 < p ≤ 0.5` (`p = 0.5` is the triangular profile).
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub enum LspbSpec<T> {
    /// Duration and blend fraction — the seed's scenario 1.
    DurationBlend {
        /// Total duration `tf`.
        duration: T,
        /// Blend fraction `p`.
        blend: T,
    },
    /// Cruise velocity and blend fraction — the seed's scenario 2.
    VelocityBlend {
        /// Cruise velocity `V`.
        velocity: T,
        /// Blend fraction `p`.
        blend: T,
    },
    /// Duration and cruise velocity: needs `|D|/tf < V ≤ 2|D|/tf`.
    DurationVelocity {
        /// Total duration `tf`.
        duration: T,
        /// Cruise velocity `V`.
        velocity: T,
    },
    /// Velocity and acceleration limits — what G-code feeds need; triangular when the move is too
    /// short to reach `V`.
    VelocityAccel {
        /// Maximum velocity `V`.
        velocity: T,
        /// Acceleration `a`.
        accel: T,
    },
    /// Duration and acceleration: needs `a ≥ 4|D|/tf²`.
    DurationAccel {
        /// Total duration `tf`.
        duration: T,
        /// Acceleration `a`.
        accel: T,
    },
    /// Acceleration and blend fraction.
    AccelBlend {
        /// Acceleration `a`.
        accel: T,
        /// Blend fraction `p`.
        blend: T,
    },
}

/// A solved LSPB from `q0` at `t = 0` to `qf` at `t = tf`.
///
/// `q(t) = q0 + a t²/2` for `t < tb`; `(q0 + qf − V tf)/2 + V t` while cruising;
/// `qf − a (tf − t)²/2` for `t > tf − tb` (signed `V` and `a`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Lspb<T> {
    q0: T,
    qf: T,
    tf: T,
    tb: T,
    v: T,
    a: T,
}

fn blend<T: Real>(p: T) -> Result<T, PlanError> {
    let p = finite("blend", p)?;
    if p > T::zero() && p <= T::lit(0.5) {
        Ok(p)
    } else {
        Err(PlanError::BlendOutOfRange { value: p.wide() })
    }
}

impl<T: Real> Lspb<T> {
    /// Solves the LSPB from `q0` to `qf` fixed by `spec`.
    pub fn new(q0: T, qf: T, spec: LspbSpec<T>) -> Result<Self, PlanError> {
        let q0 = finite("q0", q0)?;
        let qf = finite("qf", qf)?;
        let d = qf - q0;
        finite("distance qf - q0", d)?;
        let dist = d.abs();
        let two = T::lit(2.0);
        let (tf, tb) = match spec {
            LspbSpec::DurationBlend { duration, blend: p } => {
                let tf = positive("duration", duration)?;
                (tf, blend(p)? * tf)
            }
            LspbSpec::VelocityBlend { velocity, blend: p } => {
                let v = positive("velocity", velocity)?;
                let p = blend(p)?;
                let tf = dist / (v * (T::one() - p));
                (tf, p * tf)
            }
            LspbSpec::DurationVelocity { duration, velocity } => {
                let tf = positive("duration", duration)?;
                let v = positive("velocity", velocity)?;
                if dist == T::zero() {
                    (tf, T::zero())
                } else if v <= dist / tf {
                    return Err(PlanError::VelocityTooLow {
                        value: v.wide(),
                        min: (dist / tf).wide(),
                    });
                } else if v > two * dist / tf {
                    return Err(PlanError::VelocityTooHigh {
                        value: v.wide(),
                        max: (two * dist / tf).wide(),
                    });
                } else {
                    // V (tf − tb) = |D|; clamp rounding so the profile stays at most triangular.
                    (tf, (tf - dist / v).min(tf / two))
                }
            }
            LspbSpec::VelocityAccel { velocity, accel } => {
                let v = positive("velocity", velocity)?;
                let a = positive("accel", accel)?;
                let tb = v / a;
                if v * tb <= dist {
                    (dist / v + tb, tb)
                } else {
                    let tb = (dist / a).sqrt();
                    (two * tb, tb)
                }
            }
            LspbSpec::DurationAccel { duration, accel } => {
                let tf = positive("duration", duration)?;
                let a = positive("accel", accel)?;
                let min = T::lit(4.0) * dist / (tf * tf);
                if a < min {
                    return Err(PlanError::AccelTooLow {
                        value: a.wide(),
                        min: min.wide(),
                    });
                }
                // Root of a tb² − a tf tb + |D| = 0, in the form free of cancellation.
                let disc = (tf * tf - T::lit(4.0) * dist / a).max(T::zero());
                (tf, (two * dist / a) / (tf + disc.sqrt()))
            }
            LspbSpec::AccelBlend { accel, blend: p } => {
                let a = positive("accel", accel)?;
                let p = blend(p)?;
                let tf = (dist / (a * p * (T::one() - p))).sqrt();
                (tf, p * tf)
            }
        };
        Self::from_times(q0, qf, tf, tb)
    }

    /// Derives `V` and `a` from the times so the three pieces join exactly.
    fn from_times(q0: T, qf: T, tf: T, tb: T) -> Result<Self, PlanError> {
        if !tf.is_finite() || !tb.is_finite() {
            return Err(PlanError::Overflow { what: "duration" });
        }
        let d = qf - q0;
        let (v, a) = if d == T::zero() {
            (T::zero(), T::zero())
        } else {
            let v = d / (tf - tb);
            (v, v / tb)
        };
        if !v.is_finite() || !a.is_finite() {
            return Err(PlanError::Overflow {
                what: "velocity or acceleration",
            });
        }
        Ok(Self {
            q0,
            qf,
            tf,
            tb,
            v,
            a,
        })
    }

    /// Scenario 1 of the seed: `tf` and blend fraction `p`.
    pub fn with_duration_blend(q0: T, qf: T, duration: T, blend: T) -> Result<Self, PlanError> {
        Self::new(q0, qf, LspbSpec::DurationBlend { duration, blend })
    }

    /// Scenario 2 of the seed: cruise velocity and blend fraction.
    pub fn with_velocity_blend(q0: T, qf: T, velocity: T, blend: T) -> Result<Self, PlanError> {
        Self::new(q0, qf, LspbSpec::VelocityBlend { velocity, blend })
    }

    /// Velocity and acceleration limits (trapezoidal, or triangular for short moves).
    pub fn with_velocity_accel(q0: T, qf: T, velocity: T, accel: T) -> Result<Self, PlanError> {
        Self::new(q0, qf, LspbSpec::VelocityAccel { velocity, accel })
    }

    /// Start position.
    pub fn q0(&self) -> T {
        self.q0
    }
    /// End position.
    pub fn qf(&self) -> T {
        self.qf
    }
    /// Blend duration `tb` (each of the two blends).
    pub fn blend_time(&self) -> T {
        self.tb
    }
    /// Signed cruise (peak) velocity `V`.
    pub fn velocity(&self) -> T {
        self.v
    }
    /// Signed blend acceleration `a` (the first blend; the second has `−a`).
    pub fn acceleration(&self) -> T {
        self.a
    }
    /// True when no cruise remains (`tb = tf/2`).
    pub fn is_triangular(&self) -> bool {
        self.tb * T::lit(2.0) >= self.tf
    }
}

impl<T: Real> Trajectory<T> for Lspb<T> {
    type Point = State<T>;
    fn start_time(&self) -> T {
        T::zero()
    }
    fn end_time(&self) -> T {
        self.tf
    }
    fn at(&self, t: T) -> State<T> {
        let t = t.max(T::zero()).min(self.tf);
        let half = T::lit(0.5);
        let (q, qd, qdd) = if t < self.tb {
            (self.q0 + half * self.a * t * t, self.a * t, self.a)
        } else if t <= self.tf - self.tb {
            let q = (self.q0 + self.qf - self.v * self.tf) * half + self.v * t;
            (q, self.v, T::zero())
        } else {
            let r = self.tf - t;
            (self.qf - half * self.a * r * r, self.a * r, -self.a)
        };
        State {
            q,
            qd,
            qdd,
            jerk: T::zero(),
        }
    }
}
