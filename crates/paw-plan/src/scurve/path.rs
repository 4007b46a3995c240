//! S-curves along a path, as a machine's lookahead and its board need them: how fast a
//! distance lets the speed change (acceleration zero at both ends), the path jerk of a move
//! from its axes' limits, and the fastest stop from a moving state.

use super::vc;
use super::{SCurve, BRAKE, PH};
use crate::real::Real;
use crate::sample::State;
use crate::PlanError;

use super::any::JerkLimits;

/// The highest speed reachable from `v0` within distance `d` when the acceleration starts and
/// ends at zero, under acceleration `a` and jerk `j` (by time reversal also the highest speed
/// that can slow to `v0` within `d`). Without a jerk limit (`j` not > 0, or infinite) it is
/// the trapezoid's `√(v0² + 2ad)`.
///
/// The speed change `Δ` takes `T = Δ/a + a/j` when it reaches `a` (`Δ ≥ a²/j`), else `2√(Δ/j)`;
/// the distance is `(2v0 + Δ)/2 · T`. With `a` reached that is a quadratic in `Δ`; without it,
/// with `τ = T/2`, the cubic `jτ³ + 2v0τ = d`, increasing and convex, solved by Newton from
/// above (where it converges monotonically).
pub fn reach<T: Real>(v0: T, d: T, a: T, j: T) -> T {
    let (two, four) = (T::lit(2.0), T::lit(4.0));
    let v0 = v0.max(T::zero());
    let d = d.max(T::zero());
    if !(j > T::zero() && j.is_finite()) {
        return (v0 * v0 + two * a * d).sqrt();
    }
    // Without a reached: the cubic, from the smaller of two upper bounds.
    let mut tau = (d / j).cbrt();
    if v0 > T::zero() {
        tau = tau.min(d / (two * v0));
    }
    for _ in 0..32 {
        let f = j * tau * tau * tau + two * v0 * tau - d;
        let df = T::lit(3.0) * j * tau * tau + two * v0;
        if !(df > T::zero()) {
            break;
        }
        let next = tau - f / df;
        if !(next < tau && next >= T::zero()) {
            break;
        }
        tau = next;
    }
    let delta = j * tau * tau;
    if delta <= a * a / j {
        return v0 + delta;
    }
    // With a reached: Δ²/a + Δ(2v0/a + a/j) + 2v0·a/j − 2d = 0, the positive root.
    let b = two * v0 / a + a / j;
    let c = two * v0 * a / j - two * d;
    let disc = (b * b - four * c / a).max(T::zero());
    v0 + (-b + disc.sqrt()) * a / two
}

/// The path jerk of a move whose axes take `share[k]` of the path: the tightest
/// `max_jerk[k] / share[k]` of the moving axes, or zero (no jerk limit: trapezoids) when a
/// moving axis has none.
pub fn path_jerk<T: Real, const N: usize>(share: &[T; N], max_jerk: &[T; N]) -> T {
    let mut jerk = T::infinity();
    for k in (0..N).filter(|&k| share[k] > T::zero()) {
        if !(max_jerk[k] > T::zero()) {
            return T::zero();
        }
        jerk = jerk.min(max_jerk[k] / share[k]);
    }
    if jerk.is_finite() {
        jerk
    } else {
        T::zero()
    }
}

/// Duration and distance of the fastest speed change from `v0` to `v1` (both ≥ 0) with zero
/// acceleration at both ends: `T = Δ/a + a/j` with `a` reached, else `2√(Δ/j)`, and the
/// distance `(v0 + v1)/2 · T` (the acceleration pulse is symmetric).
fn change<T: Real>(v0: T, v1: T, a: T, j: T) -> (T, T) {
    let dv = (v1 - v0).abs();
    let t = if dv * j >= a * a {
        dv / a + a / j
    } else {
        T::lit(2.0) * (dv / j).sqrt()
    };
    (t, (v0 + v1) / T::lit(2.0) * t)
}

impl<T: Real> SCurve<T> {
    /// The time-optimal S-curve along a path of length `d` from speed `ve` to speed `vx` (`vx`
    /// within `[0, V]`), acceleration zero at both ends: what a linear move on a jerk-limited
    /// machine runs. Up to a peak speed `vp`, a cruise, down to `vx`; `vp` is `V` when the
    /// distance allows a cruise there, else the root of `d(ve→vp) + d(vp→vx) = d`, which is
    /// increasing in `vp` (bisection; no case enumeration, so cheap enough for the board's
    /// planner). A `d` shorter than the direct change `ve → vx` takes is refused (`NoProfile`;
    /// a lookahead within [`reach`] never asks for one).
    ///
    /// An entry above `V` (a lower feed override that meets the move running) first slows to
    /// `V` at the acceleration and jerk limits, then cruises there: the same three phases as a
    /// speed-up, mirrored. Where `d` leaves no room for that and the slowing to `vx` after it,
    /// it is refused (`NoProfile`): the caller keeps the entry speed.
    pub fn along(d: T, ve: T, vx: T, limits: JerkLimits<T>) -> Result<Self, PlanError> {
        let l = JerkLimits::new(limits.velocity, limits.accel, limits.jerk)?;
        let d = crate::real::finite("distance", d)?.max(T::zero());
        let (a, j, vm) = (l.accel, l.jerk, l.velocity);
        let ve = crate::real::finite("entry speed", ve)?.max(T::zero());
        let vx = crate::real::finite("exit speed", vx)?.clamp(T::zero(), vm);
        let span = |vp: T| change(ve, vp, a, j).1 + change(vp, vx, a, j).1;
        let low = ve.max(vx);
        let vp = if span(vm) <= d {
            vm
        } else if ve > vm {
            return Err(PlanError::NoProfile);
        } else if span(low) >= d {
            // Rounding of a speed change near an ulp of the speeds is not a short distance:
            // the change's time, hence its distance, is as uncertain as Δv is.
            let dv = (vx - ve).abs().max(T::min_positive_value());
            let slack = d * (T::lit(1e-4) + T::lit(8.0) * T::epsilon() * (ve + vx) / dv);
            if span(low) > d + slack {
                return Err(PlanError::NoProfile);
            }
            low
        } else {
            let (mut lo, mut hi) = (low, vm);
            for _ in 0..64 {
                let mid = (lo + hi) / T::lit(2.0);
                if !(mid > lo && mid < hi) {
                    break;
                }
                if span(mid) > d {
                    hi = mid;
                } else {
                    lo = mid;
                }
            }
            lo
        };
        let rise = if vp < ve { -T::one() } else { T::one() };
        let up = vc::shaped((ve, T::zero()), (vp, T::zero()), a, j, rise);
        let down = vc::shaped((vp, T::zero()), (vx, T::zero()), a, j, -T::one());
        let (Some(up), Some(down)) = (up, down) else {
            return Err(PlanError::NoProfile);
        };
        let cruise = if vp > T::zero() {
            ((d - span(vp)) / vp).max(T::zero())
        } else {
            T::zero()
        };
        let mut phases = [(T::zero(), T::zero()); PH];
        phases[BRAKE..BRAKE + 3].copy_from_slice(&up);
        phases[BRAKE + 3] = (cruise, T::zero());
        phases[BRAKE + 4..].copy_from_slice(&down);
        let start = State {
            qd: ve,
            ..State::rest(T::zero())
        };
        let p = Self::from_phases(start, phases);
        let end = p.at[PH];
        p.ending_on(State {
            qd: vx,
            ..State::rest(end.q)
        })
        .checked()
    }

    /// The fastest stop from `from` (its velocity and acceleration) to rest, wherever that is:
    /// a velocity change to zero under the acceleration and jerk limits (a start beyond them
    /// braked first). A feed hold on a jerk-limited machine.
    pub fn stop(from: State<T>, limits: JerkLimits<T>) -> Result<Self, PlanError> {
        let from = super::any::finite_state("start", from)?;
        let l = JerkLimits::new(limits.velocity, limits.accel, limits.jerk)?;
        let mut phases = [(T::zero(), T::zero()); PH];
        if from.qdd.abs() > l.accel {
            phases[0] = (
                (from.qdd.abs() - l.accel) / l.jerk,
                -from.qdd.signum() * l.jerk,
            );
        }
        let s = super::run(from, &phases[..1]);
        let change = vc::fastest((s.qd, s.qdd), (T::zero(), T::zero()), l.accel, l.jerk)
            .ok_or(PlanError::NoProfile)?;
        phases[BRAKE..BRAKE + 3].copy_from_slice(&change);
        let p = Self::from_phases(from, phases);
        let end = p.at[PH];
        p.ending_on(State::rest(end.q)).checked()
    }
}
