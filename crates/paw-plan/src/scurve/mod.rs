//! Jerk-limited (S-curve) profiles for one degree of freedom: seven phases of constant jerk
//! (+J, 0, −J, cruise, −J, 0, +J at most), so acceleration is continuous and bounded where a
//! trapezoid's jumps at every phase change.
//!
//! docs/math.md, "S-curves": the time-optimal profile from rest to rest in closed form, the
//! same stretched to a longer duration, the time-optimal profile from any state to any state
//! ([`SCurve::between`], in `any`), N degrees of freedom ending together ([`SCurves`], in
//! `sync`), and the evaluator every profile of phases shares.

mod any;
mod brake;
mod path;
mod phase;
mod roots;
mod sync;
mod vc;

pub use any::JerkLimits;
pub use path::{path_jerk, reach};
pub use sync::SCurves;

use crate::real::{finite, positive, Real};
use crate::sample::{State, Trajectory};
use crate::PlanError;

/// Phases a profile holds: four of the brake pre-phase, seven of the profile proper.
const PH: usize = 11;
/// Phases of the brake pre-phase.
const BRAKE: usize = 4;

/// A profile of constant-jerk phases from a start state: up to four braking a start beyond
/// the limits back into them, then seven (+J, 0, −J, cruise, −J, 0, +J in one direction or
/// the other); phases may take no time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SCurve<T> {
    /// The state at each phase boundary: `at[0]` the start, `at[PH]` the end (jerk unused).
    at: [State<T>; PH + 1],
    /// Start time of each phase (`t[PH]` the end time), from 0.
    t: [T; PH + 1],
    /// The jerk of each phase.
    jerk: [T; PH],
}

/// The state after `phases` (duration, jerk) from `s`.
pub(crate) fn run<T: Real>(s: State<T>, phases: &[(T, T)]) -> State<T> {
    phases.iter().fold(s, |x, &(dt, j)| step(x, j, dt))
}

/// [`advance`], with a ramp that ends within rounding of zero acceleration ending on zero: a
/// cruise after it then holds its velocity instead of drifting by the residue times its length.
fn step<T: Real>(s: State<T>, j: T, dt: T) -> State<T> {
    if dt == T::zero() {
        return State { jerk: j, ..s };
    }
    let mut x = advance(s, j, dt);
    if x.qdd.abs() <= vc::tol(s.qdd.abs() + (j * dt).abs()) {
        x.qdd = T::zero();
    }
    x
}

/// The distance `phases` (duration, jerk) cover from velocity `v` and acceleration `a`
/// (Horner form, no state kept but q, q̇, q̈: the searches' inner function).
pub(crate) fn distance<T: Real>(mut v: T, mut a: T, phases: &[(T, T)]) -> T {
    let (half, sixth) = (T::lit(0.5), T::one() / T::lit(6.0));
    let mut q = T::zero();
    for &(dt, j) in phases {
        q = q + dt * (v + dt * (a * half + dt * j * sixth));
        v = v + dt * (a + dt * j * half);
        a = a + j * dt;
    }
    q
}

/// The state after `dt` of constant jerk `j` from `s`.
fn advance<T: Real>(s: State<T>, j: T, dt: T) -> State<T> {
    let (two, six) = (T::lit(2.0), T::lit(6.0));
    State {
        q: s.q + s.qd * dt + s.qdd * dt * dt / two + j * dt * dt * dt / six,
        qd: s.qd + s.qdd * dt + j * dt * dt / two,
        qdd: s.qdd + j * dt,
        jerk: j,
    }
}

impl<T: Real> SCurve<T> {
    /// The profile of `phases` (duration ≥ 0, jerk) from `start`.
    fn from_phases(start: State<T>, phases: [(T, T); PH]) -> Self {
        let mut at = [start; PH + 1];
        let mut t = [T::zero(); PH + 1];
        for k in 0..PH {
            at[k + 1] = step(at[k], phases[k].1, phases[k].0);
            t[k + 1] = t[k] + phases[k].0;
        }
        Self {
            at,
            t,
            jerk: phases.map(|p| p.1),
        }
    }

    /// The same profile with the state after the brake exactly `from` (the brake's end, ±V at
    /// rest acceleration, without the rounding of a long brake), the phases after it re-run
    /// from there.
    fn rebased(mut self, from: State<T>, phases: &[(T, T); PH]) -> Self {
        if self.at[BRAKE].qd == from.qd && self.at[BRAKE].qdd == from.qdd {
            return self;
        }
        self.at[BRAKE] = State {
            jerk: self.at[BRAKE].jerk,
            ..from
        };
        // From the phases' own durations (differences of the boundary times would round).
        for (k, &(dt, j)) in phases.iter().enumerate().skip(BRAKE) {
            self.at[k + 1] = step(self.at[k], j, dt);
        }
        self
    }

    /// The profile of the seven main phases `durations` at `jerks` from `start` (no brake).
    fn from_main(start: State<T>, durations: [T; 7], jerks: [T; 7]) -> Self {
        let mut phases = [(T::zero(), T::zero()); PH];
        for k in 0..7 {
            phases[BRAKE + k] = (durations[k], jerks[k]);
        }
        Self::from_phases(start, phases)
    }

    /// The time-optimal profile from rest at `q0` to rest at `qf` with |q̇| ≤ `v_max`,
    /// |q̈| ≤ `a_max`, |q⃛| ≤ `j_max` (all finite, limits > 0).
    ///
    /// The acceleration phase ramps jerk up and down: it reaches `a_max` only when
    /// `v_max · j_max ≥ a_max²`, and the cruise `v_max` only when the distance allows; otherwise
    /// the peak velocity is the largest the distance takes (a quadratic with `a_max` reached, a
    /// cube root without).
    pub fn rest_to_rest(q0: T, qf: T, v_max: T, a_max: T, j_max: T) -> Result<Self, PlanError> {
        let q0 = finite("start", q0)?;
        let qf = finite("target", qf)?;
        let v = positive("velocity", v_max)?;
        let a = positive("accel", a_max)?;
        let j = positive("jerk", j_max)?;
        let d = (qf - q0).abs();
        let sign = if qf < q0 { -T::one() } else { T::one() };
        let (two, four) = (T::lit(2.0), T::lit(4.0));
        // Peak velocity vp and its acceleration phase: jerk time tj, constant-accel time ta.
        let phase = |vp: T| -> (T, T) {
            if vp * j >= a * a {
                (a / j, vp / a - a / j)
            } else {
                ((vp / j).sqrt(), T::zero())
            }
        };
        // Distance of the accel and decel phases to and from vp: vp · (2 tj + ta).
        let span = |vp: T| {
            let (tj, ta) = phase(vp);
            vp * (two * tj + ta)
        };
        let vp = if span(v) <= d {
            v
        } else {
            // With a_max reached: d = vp²/a + vp·a/j; without: d = 2 vp^(3/2) / √j.
            let b = a / j;
            let with_a = (-b + (b * b + four * d / a).sqrt()) * a / two;
            if with_a * j >= a * a {
                with_a
            } else {
                (d * j.sqrt() / two).powf(T::lit(2.0 / 3.0))
            }
        };
        let (tj, ta) = phase(vp);
        let cruise = if vp > T::zero() {
            ((d - span(vp)) / vp).max(T::zero())
        } else {
            T::zero()
        };
        let s = sign * j;
        let durations = [tj, ta, tj, cruise, tj, ta, tj];
        let jerks = [s, T::zero(), -s, T::zero(), -s, T::zero(), s];
        let p = Self::from_main(State::rest(q0), durations, jerks);
        if p.t.iter().all(|x| x.is_finite()) && p.at.iter().all(|s| s.q.is_finite()) {
            Ok(p.ending_on(State::rest(qf)))
        } else {
            Err(PlanError::NonFinite { what: "profile" })
        }
    }

    /// The rest-to-rest profile that takes exactly `duration` (at least the time-optimal
    /// one's): the same acceleration and jerk limits, the cruise velocity lowered until it does
    /// (in closed form; bisection where rounding defeats it). This is how degrees of freedom
    /// are synchronised to the slowest.
    pub fn rest_to_rest_in(
        q0: T,
        qf: T,
        (v_max, a_max, j_max): (T, T, T),
        duration: T,
    ) -> Result<Self, PlanError> {
        let fastest = Self::rest_to_rest(q0, qf, v_max, a_max, j_max)?;
        Self::stretched_to(fastest, q0, qf, (v_max, a_max, j_max), duration)
    }

    /// [`SCurve::rest_to_rest_in`] from the time-optimal profile `fastest` already planned.
    pub(crate) fn stretched_to(
        fastest: Self,
        q0: T,
        qf: T,
        (v_max, a_max, j_max): (T, T, T),
        duration: T,
    ) -> Result<Self, PlanError> {
        let tf = finite("duration", duration)?;
        let t_min = fastest.end_time();
        if tf < t_min * (T::one() - T::lit(1e-12)) {
            return Err(PlanError::DurationTooShort {
                value: tf.wide(),
                min: t_min.wide(),
            });
        }
        if tf <= t_min || q0 == qf {
            return Ok(fastest);
        }
        // The cruise speed whose profile takes tf, in closed form: without A reached,
        // tf = 2√(vp/J) + D/vp (Newton on u = √vp from the left, where it is decreasing and
        // convex); with it, tf = A/J + vp/A + D/vp (the smaller root of a quadratic).
        let d = (qf - q0).abs();
        let two = T::lit(2.0);
        let sj = j_max.sqrt();
        let mut u = (d / tf).sqrt();
        for _ in 0..64 {
            let f = two * u / sj + d / (u * u) - tf;
            let df = two / sj - two * d / (u * u * u);
            let next = u - f / df;
            if !(next.is_finite() && next > T::zero()) || next == u {
                break;
            }
            u = next;
        }
        let vp = if u * u * j_max <= a_max * a_max {
            u * u
        } else {
            let b = tf * a_max - a_max * a_max / j_max;
            (b - (b * b - T::lit(4.0) * d * a_max).max(T::zero()).sqrt()) / two
        };
        // Never past tf (it is the slowest one's end): a few ulps faster where rounding says so.
        let mut vp = vp.min(v_max);
        for _ in 0..8 {
            let closed = Self::rest_to_rest(q0, qf, vp, a_max, j_max)?;
            let late = closed.end_time() - tf;
            if late <= T::zero() && -late <= T::lit(1e-9) * tf {
                return Ok(closed);
            }
            if late < T::zero() || vp >= v_max {
                break;
            }
            vp = (vp * (T::one() + T::lit(8.0) * T::epsilon())).min(v_max);
        }
        // Where rounding defeats the closed form, bisection on the speed: slow enough for tf
        // at the low end (the whole distance at that speed takes at least tf).
        let (mut lo, mut hi) = (d / tf, v_max);
        let mut best = fastest;
        for _ in 0..200 {
            let mid = (lo + hi) / two;
            if !(mid > lo && mid < hi) {
                break;
            }
            let p = Self::rest_to_rest(q0, qf, mid, a_max, j_max)?;
            if p.end_time() > tf {
                lo = mid;
            } else {
                hi = mid;
                best = p;
            }
        }
        Ok(best)
    }

    /// The same profile with its last state exactly `target`'s position, velocity and
    /// acceleration (the phases' rounding left out of the boundary, where it would show as a
    /// target missed by an ulp).
    fn ending_on(mut self, target: State<T>) -> Self {
        self.at[PH] = State {
            jerk: T::zero(),
            ..target
        };
        self
    }

    /// The profile, or `NonFinite` where its inputs were so extreme that a time or a state
    /// overflowed (never a NaN out).
    fn checked(self) -> Result<Self, PlanError> {
        let ok = |s: &State<T>| s.q.is_finite() && s.qd.is_finite() && s.qdd.is_finite();
        if self.t.iter().all(|x| x.is_finite()) && self.at.iter().all(ok) {
            Ok(self)
        } else {
            Err(PlanError::NonFinite { what: "profile" })
        }
    }

    /// The main phases' durations, in order (+J, 0, −J, cruise, −J, 0, +J for a profile that
    /// first pushes towards +q; the signs mirrored for one that first pushes towards −q).
    pub fn durations(&self) -> [T; 7] {
        core::array::from_fn(|k| self.t[BRAKE + k + 1] - self.t[BRAKE + k])
    }

    /// The brake pre-phase's durations (all zero for a start within the limits).
    pub fn brake_durations(&self) -> [T; BRAKE] {
        core::array::from_fn(|k| self.t[k + 1] - self.t[k])
    }

    /// The jerk of each phase: four of the brake, seven of the profile proper.
    pub fn jerks(&self) -> [T; PH] {
        self.jerk
    }

    /// The state at each phase boundary (the start, then the end of each phase).
    pub fn boundary_states(&self) -> [State<T>; PH + 1] {
        self.at
    }

    /// The state `dt` after the start of phase `k` on that phase's own polynomial (extended
    /// beyond the phase where `dt` is negative or past its end): what a sampler that rounds
    /// phase boundaries to its own clock evaluates, so a cruise stays a cruise.
    pub fn in_phase(&self, k: usize, dt: T) -> State<T> {
        match (self.at.get(k), self.jerk.get(k)) {
            (Some(&s), Some(&j)) => advance(s, j, dt),
            _ => self.at[PH],
        }
    }

    /// The times the phases start (and, last, the end time).
    pub fn boundaries(&self) -> [T; PH + 1] {
        self.t
    }
}

impl<T: Real> Trajectory<T> for SCurve<T> {
    type Point = State<T>;

    fn start_time(&self) -> T {
        T::zero()
    }

    fn end_time(&self) -> T {
        self.t[PH]
    }

    fn at(&self, t: T) -> State<T> {
        if !(t < self.t[PH]) {
            return self.at[PH];
        }
        let t = t.max(T::zero());
        let k = (0..PH).rev().find(|&k| t >= self.t[k]).unwrap_or(0);
        advance(self.at[k], self.jerk[k], t - self.t[k])
    }
}
