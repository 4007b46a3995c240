//! Phase synchronisation (Ruckig's `Synchronization::Phase`): every degree of freedom follows
//! the same normalised profile, so a straight line in joint or task space stays straight —
//! not only ends together. Possible when the start and target velocities and accelerations
//! all lie along the line from start to target (at rest, say); elsewhere the degrees of
//! freedom are time-synchronised instead, as Ruckig falls back.

use super::any::JerkLimits;
use super::sync::SCurves;
use super::SCurve;
use crate::real::Real;
use crate::sample::State;
use crate::PlanError;

impl<T: Real> SCurve<T> {
    /// This profile of a path coordinate `s` as the degree of freedom `origin + share·s`.
    fn along_line(&self, origin: T, share: T) -> Self {
        let map = |x: State<T>| State {
            q: origin + share * x.q,
            qd: share * x.qd,
            qdd: share * x.qdd,
            jerk: share * x.jerk,
        };
        Self {
            at: self.at.map(map),
            t: self.t,
            jerk: self.jerk.map(|j| share * j),
        }
    }
}

/// `x`'s component along the unit vector `u`, if `x` lies along it (to 1e-12 of its size).
fn along<T: Real, const N: usize>(x: &[T; N], u: &[T; N]) -> Option<T> {
    let dot = (0..N).fold(T::zero(), |s, k| s + x[k] * u[k]);
    let size = x.iter().fold(T::zero(), |m, v| m.max(v.abs()));
    let off = (0..N).fold(T::zero(), |m, k| m.max((x[k] - dot * u[k]).abs()));
    (off <= T::lit(1e-12).max(T::epsilon() * T::lit(64.0)) * size).then_some(dot)
}

impl<T: Real, const N: usize> SCurves<T, N> {
    /// Phase-synchronised profiles from `start` to `target` within each degree of freedom's
    /// `limits`: one time-optimal S-curve of the path coordinate along the straight line from
    /// start to target (its limits the tightest any degree of freedom's share of the line
    /// allows), each degree of freedom that profile scaled by its share, so every sample lies
    /// on the line. Where the start's or the target's velocity or acceleration does not lie
    /// along the line (or the line has no length) there is no such profile: the degrees of
    /// freedom are time-synchronised ([`SCurves::between`]) instead, and
    /// [`SCurves::phase_synchronised`] says which it was.
    pub fn between_phase(
        start: [State<T>; N],
        target: [State<T>; N],
        limits: [JerkLimits<T>; N],
    ) -> Result<Self, PlanError> {
        let d: [T; N] = core::array::from_fn(|k| target[k].q - start[k].q);
        let length = d.iter().fold(T::zero(), |s, &x| s + x * x).sqrt();
        if !(length > T::zero() && length.is_finite()) {
            return Self::between(start, target, limits);
        }
        let u: [T; N] = core::array::from_fn(|k| d[k] / length);
        let part = |f: fn(&State<T>) -> T, s: &[State<T>; N]| {
            along(&core::array::from_fn(|k| f(&s[k])), &u)
        };
        let (Some(v0), Some(a0), Some(vf), Some(af)) = (
            part(|s| s.qd, &start),
            part(|s| s.qdd, &start),
            part(|s| s.qd, &target),
            part(|s| s.qdd, &target),
        ) else {
            return Self::between(start, target, limits);
        };
        // The path's limits: each degree of freedom moves `u[k]` per unit of path.
        let tightest = |f: fn(&JerkLimits<T>) -> T| {
            (0..N)
                .filter(|&k| u[k] != T::zero())
                .map(|k| f(&limits[k]) / u[k].abs())
                .fold(T::max_value(), T::min)
        };
        let path = JerkLimits::new(
            tightest(|l| l.velocity),
            tightest(|l| l.accel),
            tightest(|l| l.jerk),
        )?;
        let st = |q, qd, qdd| State {
            q,
            qd,
            qdd,
            jerk: T::zero(),
        };
        let s = SCurve::between(st(T::zero(), v0, a0), st(length, vf, af), path)?;
        let dofs = core::array::from_fn(|k| {
            let mut p = s.along_line(start[k].q, u[k]);
            // The ends exactly as given (the scaling's rounding left out of them): the start
            // at every boundary before time has passed.
            for i in (0..p.at.len()).take_while(|&i| p.t[i] == T::zero()) {
                p.at[i] = State {
                    jerk: p.at[i].jerk,
                    ..start[k]
                };
            }
            p.ending_on(target[k])
        });
        Ok(Self::from_dofs(dofs, true))
    }
}
