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

impl<T: Real> SCurve<T> {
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
        Ok(p.ending_on(State::rest(end.q)))
    }
}
