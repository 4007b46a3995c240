//! A trapezoidal speed profile with entry and exit speeds: the path profile of one G-code move.

use crate::real::{finite, positive, Real};
use crate::sample::{State, Trajectory};
use crate::PlanError;

/// Speed along a path of length `D` from `v_entry` up to at most `v_max` with acceleration `a`,
/// then down to `v_exit` (triangular when `v_max` is not reached). Starts at `t = 0`, `s = 0`.
///
/// This is the LSPB generalised to nonzero end speeds, which lookahead needs so consecutive
/// moves blend without stopping.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Trapezoid<T> {
    d: T,
    ve: T,
    vp: T,
    vx: T,
    a: T,
    t1: T,
    t2: T,
    t3: T,
}

impl<T: Real> Trapezoid<T> {
    /// Plans the profile; `v_entry` and `v_exit` must not exceed `v_max`, and the speed change
    /// between them must be possible within `distance` at `accel`.
    pub fn new(distance: T, v_entry: T, v_exit: T, v_max: T, accel: T) -> Result<Self, PlanError> {
        let d = finite("distance", distance)?;
        if d < T::zero() {
            return Err(PlanError::NotPositive {
                what: "distance",
                value: d.wide(),
            });
        }
        let vmax = positive("velocity", v_max)?;
        let a = positive("accel", accel)?;
        let ve = finite("entry speed", v_entry)?;
        let vx = finite("exit speed", v_exit)?;
        for (what, v) in [("entry speed", ve), ("exit speed", vx)] {
            if v < T::zero() {
                return Err(PlanError::NotPositive {
                    what,
                    value: v.wide(),
                });
            }
            if v > vmax {
                return Err(PlanError::VelocityTooHigh {
                    value: v.wide(),
                    max: vmax.wide(),
                });
            }
        }
        let two = T::lit(2.0);
        if (ve * ve - vx * vx).abs() > two * a * d * T::lit(1.0 + 1e-9) {
            return Err(PlanError::AccelTooLow {
                value: a.wide(),
                min: ((ve * ve - vx * vx).abs() / (two * d)).wide(),
            });
        }
        let peak2 = a * d + (ve * ve + vx * vx) / two;
        let vp = peak2.sqrt().min(vmax).max(ve).max(vx);
        let t1 = (vp - ve) / a;
        let t3 = (vp - vx) / a;
        let d1 = (vp * vp - ve * ve) / (two * a);
        let d3 = (vp * vp - vx * vx) / (two * a);
        let d2 = (d - d1 - d3).max(T::zero());
        let t2 = if vp > T::zero() { d2 / vp } else { T::zero() };
        let p = Self {
            d,
            ve,
            vp,
            vx,
            a,
            t1,
            t2,
            t3,
        };
        if [t1, t2, t3, vp].iter().all(|x| x.is_finite()) {
            Ok(p)
        } else {
            Err(PlanError::Overflow { what: "trapezoid" })
        }
    }

    /// Path length.
    pub fn distance(&self) -> T {
        self.d
    }
    /// Highest speed reached.
    pub fn peak_velocity(&self) -> T {
        self.vp
    }
    /// Entry speed.
    pub fn entry_velocity(&self) -> T {
        self.ve
    }
    /// Exit speed.
    pub fn exit_velocity(&self) -> T {
        self.vx
    }
    /// Durations of the accelerating, cruising and decelerating phases.
    pub fn phase_times(&self) -> [T; 3] {
        [self.t1, self.t2, self.t3]
    }
    /// Acceleration magnitude.
    pub fn acceleration(&self) -> T {
        self.a
    }
}

impl<T: Real> Trajectory<T> for Trapezoid<T> {
    type Point = State<T>;
    fn start_time(&self) -> T {
        T::zero()
    }
    fn end_time(&self) -> T {
        self.t1 + self.t2 + self.t3
    }
    fn at(&self, t: T) -> State<T> {
        let t = t.max(T::zero()).min(self.end_time());
        let half = T::lit(0.5);
        let (q, qd, qdd) = if t < self.t1 {
            (
                self.ve * t + half * self.a * t * t,
                self.ve + self.a * t,
                self.a,
            )
        } else if t <= self.t1 + self.t2 {
            let d1 = self.ve * self.t1 + half * self.a * self.t1 * self.t1;
            (d1 + self.vp * (t - self.t1), self.vp, T::zero())
        } else {
            let r = self.end_time() - t;
            (
                self.d - self.vx * r - half * self.a * r * r,
                self.vx + self.a * r,
                -self.a,
            )
        };
        State {
            q,
            qd,
            qdd,
            jerk: T::zero(),
        }
    }
}
