//! Degrees of freedom that end together: each profile stretched to the slowest one's
//! duration. A stretched profile from any state is a velocity change to a cruise speed `vc`,
//! the cruise, and a velocity change to the target; `vc` is the root of "the profile takes
//! `T`" (scanned on both sides of zero, as a profile may cruise backwards).

use super::any::{finite_state, fits, JerkLimits};
use super::brake::braked;
use super::roots::{each_root, golden};
use super::vc::{self, total};
use super::{distance, SCurve, BRAKE, PH};
use crate::real::{finite, Real};
use crate::sample::{State, Trajectory};
use crate::PlanError;

impl<T: Real> SCurve<T> {
    /// A profile from `start` to `target` within `limits` that takes exactly `duration`
    /// (within 1e-9 relative, never longer), or `None` where none is found: a cruise speed
    /// below the limit is tried first, then (where a non-zero acceleration at an end leaves
    /// durations just above the fastest that no cruise meets) the time-optimal profile under
    /// a lower jerk.
    pub fn between_in(
        start: State<T>,
        target: State<T>,
        limits: JerkLimits<T>,
        duration: T,
    ) -> Result<Option<Self>, PlanError> {
        let fastest = Self::between(start, target, limits)?;
        let tf = finite("duration", duration)?;
        stretch(start, target, limits, &fastest, tf, true)
    }
}

/// [`SCurve::between_in`] with the time-optimal profile `fastest` already known; `soft`:
/// try a lower jerk where no cruise speed meets `tf` (64 solves: not inside a search).
fn stretch<T: Real>(
    start: State<T>,
    target: State<T>,
    limits: JerkLimits<T>,
    fastest: &SCurve<T>,
    tf: T,
    soft: bool,
) -> Result<Option<SCurve<T>>, PlanError> {
    {
        let t_min = fastest.end_time();
        if tf < t_min * (T::one() - T::lit(1e-12)) {
            return Err(PlanError::DurationTooShort {
                value: tf.wide(),
                min: t_min.wide(),
            });
        }
        if tf <= t_min * (T::one() + T::lit(1e-12)) {
            return Ok(Some(*fastest));
        }
        let (start, target) = (
            finite_state("start", start)?,
            finite_state("target", target)?,
        );
        let l = limits;
        let (pre, from) = braked(start, &l);
        let left = tf - total(&pre);
        let d = target.q - from.q;
        let rest = |x: State<T>| x.qd == T::zero() && x.qdd == T::zero();
        if d == T::zero() && rest(from) && rest(target) {
            // Nothing to move: standing still for the time.
            let mut phases = [(T::zero(), T::zero()); PH];
            phases[..BRAKE].copy_from_slice(&pre);
            phases[BRAKE + 3] = (left, T::zero());
            return SCurve::from_phases(start, phases)
                .rebased(from, &phases)
                .ending_on(target)
                .checked()
                .map(Some);
        }
        let mut best: Option<(T, [(T, T); 7])> = None;
        let profile = |vc_: T| cruising(from, target, &l, vc_);
        // The time left over once the profile at `vc` has run (a large value where the
        // velocity changes do not exist, so no false root is bracketed there).
        let late = |vc_: T| match profile(vc_) {
            Some(p) => total(&p) - left,
            None => T::max_value().sqrt(),
        };
        let tiny = l.velocity * T::lit(1e-9);
        // The side of zero the target lies on first; the other only if that one has no fit.
        let mut sides = [(tiny, l.velocity), (-l.velocity, -tiny)];
        if d < T::zero() {
            sides.swap(0, 1);
        }
        let close = T::lit(1e-9) * tf + super::vc::tol(tf);
        for (lo, hi) in sides {
            if best.is_some_and(|b| b.0 <= close) {
                break;
            }
            each_root(lo, hi, late, |x| {
                if let Some(p) = profile(x) {
                    let err = (total(&p) - left).abs();
                    if best.is_none_or(|b| err < b.0) && fits(start, from, target, &l, p) {
                        best = Some((err, p));
                    }
                }
            });
        }
        match best {
            Some((err, main)) if err <= close => {
                let mut phases = [(T::zero(), T::zero()); PH];
                phases[..BRAKE].copy_from_slice(&pre);
                phases[BRAKE..].copy_from_slice(&main);
                SCurve::from_phases(start, phases)
                    .rebased(from, &phases)
                    .ending_on(target)
                    .checked()
                    .map(Some)
            }
            _ => Ok(if soft {
                softer(start, target, l, tf)
            } else {
                None
            }),
        }
    }
}

/// The profile of the stretch family at cruise speed `vc`: the fastest velocity change from
/// `from` to (`vc`, 0), the cruise, the fastest change to the target (the cruise's duration
/// negative where the changes alone overshoot; `None` where a change does not exist).
fn cruising<T: Real>(
    from: State<T>,
    target: State<T>,
    l: &JerkLimits<T>,
    vc_: T,
) -> Option<[(T, T); 7]> {
    let h1 = vc::fastest((from.qd, from.qdd), (vc_, T::zero()), l.accel, l.jerk)?;
    let h2 = vc::fastest((vc_, T::zero()), (target.qd, target.qdd), l.accel, l.jerk)?;
    let d1 = distance(from.qd, from.qdd, &h1);
    let d2 = distance(vc_, T::zero(), &h2);
    let cruise = (target.q - from.q - d1 - d2) / vc_;
    Some([
        h1[0],
        h1[1],
        h1[2],
        (cruise, T::zero()),
        h2[0],
        h2[1],
        h2[2],
    ])
}

/// About the earliest duration the stretch family reaches from `start` to `target` (brake
/// included): its fastest valid profile over a grid of cruise speeds on both sides of zero,
/// refined by golden section around the best — where a degree of freedom cannot be stretched
/// to the slowest one's time, the time it can be.
fn earliest<T: Real>(start: State<T>, target: State<T>, l: &JerkLimits<T>) -> Option<T> {
    let (pre, from) = braked(start, l);
    let valid = |vc_: T| -> Option<T> {
        let p = cruising(from, target, l, vc_)?;
        (p[3].0 >= T::zero() && fits(start, from, target, l, p)).then(|| total(&p))
    };
    const GRID: usize = 48;
    let tiny = l.velocity * T::lit(1e-9);
    let mut best: Option<(T, T, T)> = None; // (time, vc, grid step)
    for (lo, hi) in [(tiny, l.velocity), (-l.velocity, -tiny)] {
        let step = (hi - lo) / T::lit(GRID as f64);
        for i in 0..=GRID {
            let x = lo + step * T::lit(i as f64);
            if let Some(t) = valid(x) {
                if best.is_none_or(|b| t < b.0) {
                    best = Some((t, x, step));
                }
            }
        }
    }
    let (mut t_best, x, step) = best?;
    // Golden section between the neighbours, keeping only valid improvements.
    let g = |v: T| valid(v).unwrap_or(T::max_value());
    t_best = t_best.min(g(golden(x - step, x + step, g)));
    Some(total(&pre) + t_best)
}

/// The time-optimal profile under a lower jerk whose duration is `tf` (bisection on the
/// jerk: the optimum only lengthens as the jerk allowed falls), never ending after `tf`.
fn softer<T: Real>(
    start: State<T>,
    target: State<T>,
    l: JerkLimits<T>,
    tf: T,
) -> Option<SCurve<T>> {
    let (mut lo, mut hi) = (T::zero(), l.jerk);
    let mut best = None;
    for _ in 0..64 {
        let mid = (lo + hi) / T::lit(2.0);
        match SCurve::between(start, target, JerkLimits { jerk: mid, ..l }) {
            Ok(p) if p.end_time() <= tf => {
                if tf - p.end_time() <= T::lit(1e-9) * tf {
                    return Some(p);
                }
                best = Some(p);
                hi = mid;
            }
            _ => lo = mid,
        }
    }
    best.filter(|p| tf - p.end_time() <= T::lit(1e-9) * tf)
}

/// `N` S-curves that start and end together: each degree of freedom stretched to the slowest
/// one's time-optimal duration, each within its own limits.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SCurves<T, const N: usize> {
    dofs: [SCurve<T>; N],
    /// Whether every degree of freedom follows one normalised profile (phase
    /// synchronisation), not only ends with the others.
    phase: bool,
}

impl<T: Real, const N: usize> SCurves<T, N> {
    /// Plans every degree of freedom `k` from rest at `q0[k]` to rest at `qf[k]` with its
    /// limits `(v_max[k], a_max[k], j_max[k])`.
    pub fn rest_to_rest(
        q0: [T; N],
        qf: [T; N],
        v_max: [T; N],
        a_max: [T; N],
        j_max: [T; N],
    ) -> Result<Self, PlanError> {
        let mut dofs =
            [SCurve::from_main(State::rest(T::zero()), [T::zero(); 7], [T::zero(); 7]); N];
        let mut slowest = T::zero();
        for k in 0..N {
            dofs[k] = SCurve::rest_to_rest(q0[k], qf[k], v_max[k], a_max[k], j_max[k])?;
            slowest = slowest.max(dofs[k].end_time());
        }
        for k in 0..N {
            if dofs[k].end_time() < slowest {
                let limits = (v_max[k], a_max[k], j_max[k]);
                dofs[k] = SCurve::stretched_to(dofs[k], q0[k], qf[k], limits, slowest)?;
            }
        }
        Ok(Self::from_dofs(dofs, false))
    }

    /// Plans every degree of freedom `k` from `start[k]` to `target[k]` within `limits[k]`,
    /// all ending at the slowest one's time-optimal end; where a degree of freedom cannot be
    /// stretched to exactly that (a non-zero acceleration at an end can make a short range of
    /// durations unreachable), the common end is moved later until every one can.
    pub fn between(
        start: [State<T>; N],
        target: [State<T>; N],
        limits: [JerkLimits<T>; N],
    ) -> Result<Self, PlanError> {
        let rest = |x: &State<T>| x.qd == T::zero() && x.qdd == T::zero();
        if start.iter().chain(&target).all(rest) {
            // At rest at both ends: the closed forms (what the general search finds, faster).
            let l = |f: fn(&JerkLimits<T>) -> T| core::array::from_fn(|k| f(&limits[k]));
            let (v, a, j) = (l(|l| l.velocity), l(|l| l.accel), l(|l| l.jerk));
            return Self::rest_to_rest(start.map(|s| s.q), target.map(|s| s.q), v, a, j);
        }
        let mut fastest =
            [SCurve::from_main(State::rest(T::zero()), [T::zero(); 7], [T::zero(); 7]); N];
        let mut slowest = T::zero();
        for k in 0..N {
            fastest[k] = SCurve::between(start[k], target[k], limits[k])?;
            slowest = slowest.max(fastest[k].end_time());
        }
        // Every DoF at `tf`, the one that failed last tried first (a failing probe is cheap).
        let mut first = 0;
        let mut all = |tf: T| -> Result<Option<[SCurve<T>; N]>, PlanError> {
            let mut dofs = fastest;
            for i in 0..N {
                let k = (first + i) % N;
                match stretch(start[k], target[k], limits[k], &fastest[k], tf, false)? {
                    Some(p) => dofs[k] = p,
                    None => {
                        first = k;
                        return Ok(None);
                    }
                }
            }
            Ok(Some(dofs))
        };
        if let Some(dofs) = all(slowest)? {
            return Ok(Self::from_dofs(dofs, false));
        }
        // The earliest each degree of freedom's stretch family reaches: the common end there.
        let mut tf = slowest;
        for k in 0..N {
            if stretch(start[k], target[k], limits[k], &fastest[k], slowest, false)?.is_none() {
                if let Some(t) = earliest(start[k], target[k], &limits[k]) {
                    tf = tf.max(t * (T::one() + T::lit(1e-12)));
                }
            }
        }
        if tf > slowest {
            if let Some(dofs) = all(tf)? {
                return Ok(Self::from_dofs(dofs, false));
            }
        }
        // Later until every one fits, then back towards the earliest that does (to 2⁻¹²
        // of the last step: the common end a little later than it need be, not earlier).
        let (mut bad, mut step) = (tf, tf * T::lit(1e-5) + T::epsilon());
        let mut good = None;
        for _ in 0..60 {
            let tf = bad + step;
            if let Some(dofs) = all(tf)? {
                good = Some((tf, dofs));
                break;
            }
            bad = tf;
            step = step * T::lit(2.0);
        }
        let (mut hi, mut dofs) = good.ok_or(PlanError::NoProfile)?;
        for _ in 0..12 {
            let mid = (bad + hi) / T::lit(2.0);
            match all(mid)? {
                Some(d) => (hi, dofs) = (mid, d),
                None => bad = mid,
            }
        }
        Ok(Self::from_dofs(dofs, false))
    }

    /// The profiles, `phase`: whether they follow one normalised profile.
    pub(super) fn from_dofs(dofs: [SCurve<T>; N], phase: bool) -> Self {
        Self { dofs, phase }
    }

    /// Whether the degrees of freedom follow one normalised profile (what
    /// [`SCurves::between_phase`] plans where the states lie along the line), so a straight
    /// line stays straight; `false`: they only start and end together.
    pub fn phase_synchronised(&self) -> bool {
        self.phase
    }

    /// Degree of freedom `k`'s profile.
    pub fn dof(&self, k: usize) -> Option<&SCurve<T>> {
        self.dofs.get(k)
    }
}

impl<T: Real, const N: usize> Trajectory<T> for SCurves<T, N> {
    type Point = [State<T>; N];

    fn start_time(&self) -> T {
        T::zero()
    }

    fn end_time(&self) -> T {
        self.dofs
            .iter()
            .map(|d| d.end_time())
            .fold(T::zero(), T::max)
    }

    fn at(&self, t: T) -> [State<T>; N] {
        core::array::from_fn(|k| self.dofs[k].at(t))
    }
}
