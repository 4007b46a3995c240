//! The time-optimal S-curve from any state to any state, one degree of freedom.
//!
//! The time-optimal profile (for a start within the limits) has the shape up-down-down-up:
//! jerk `+J, 0, −J, 0, −J, 0, +J` in the direction `s` it first pushes, or the mirror image.
//! Which phases have length is one of eight cases: the cruise at ±V reached or not, the
//! acceleration limit reached on the way up (`ACC0`), on the way down (`ACC1`), both, or
//! neither. With the cruise the case is closed-form (two velocity changes and a cruise
//! between); without it one unknown is left (a peak acceleration or a hold time) whose
//! position equation is solved by [`each_root`]. Every root of every case for both directions
//! is checked against the limits, and the fastest valid profile is taken. A start beyond the
//! limits is first brought within them (the brake pre-phase). docs/math.md derives the cases.

use super::brake::{best_brake, main_after, reentry, Braked};
use super::roots::{each_root, each_root_outside, each_root_quartic_outside, refine};
use super::vc::{self, tol};
use super::{distance, run, SCurve, BRAKE};
use crate::real::{finite, positive, Real};
use crate::sample::State;
use crate::PlanError;

/// Velocity, acceleration and jerk limits of one degree of freedom (all > 0).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JerkLimits<T> {
    /// |q̇| at most this.
    pub velocity: T,
    /// |q̈| at most this.
    pub accel: T,
    /// |q⃛| at most this.
    pub jerk: T,
}

impl<T: Real> JerkLimits<T> {
    /// The limits, each checked to be finite and positive (the error names the first that is not).
    pub fn new(velocity: T, accel: T, jerk: T) -> Result<Self, PlanError> {
        Ok(Self {
            velocity: positive("velocity", velocity)?,
            accel: positive("accel", accel)?,
            jerk: positive("jerk", jerk)?,
        })
    }
}

/// The main profile's jerk signs for direction +1.
pub(crate) const PATTERN: [f64; 7] = [1.0, 0.0, -1.0, 0.0, -1.0, 0.0, 1.0];

/// Checks a state's entries are finite; `what` names the state.
pub(crate) fn finite_state<T: Real>(
    what: &'static str,
    s: State<T>,
) -> Result<State<T>, PlanError> {
    finite(what, s.q)?;
    finite(what, s.qd)?;
    finite(what, s.qdd)?;
    Ok(State {
        jerk: T::zero(),
        ..s
    })
}

impl<T: Real> SCurve<T> {
    /// The time-optimal profile from `start` to `target` (position, velocity, acceleration;
    /// jerk ignored) under `limits`. The target's velocity and acceleration must be within the
    /// limits. A start beyond them is first braked back within them as fast as the jerk
    /// allows (four phases at most, before the seven of the profile proper), the brake ending
    /// at whichever acceleration makes the whole profile fastest (docs/math.md, "From beyond
    /// the limits").
    pub fn between(
        start: State<T>,
        target: State<T>,
        limits: JerkLimits<T>,
    ) -> Result<Self, PlanError> {
        let (start, target, l) = checked(start, target, limits)?;
        let rest = |x: State<T>| x.qd == T::zero() && x.qdd == T::zero();
        if rest(start) && rest(target) {
            // At rest at both ends: the closed form (the general solver's profile, faster).
            let (v, a, j) = (l.velocity, l.accel, l.jerk);
            return Self::rest_to_rest(start.q, target.q, v, a, j);
        }
        let r = reentry(start, &l);
        let (pre, from, d, s) = match r.brake {
            None => main_after(start, target, &l, &r, T::zero()).ok_or(PlanError::NoProfile)?,
            Some(_) => best_brake(start, target, &l, &r)?,
        };
        assemble(start, target, &l, (pre, from, d, s))
    }

    /// The accelerations a brake from `start` may end at (from the hardest brake's to zero),
    /// as `(deepest, 0)` or `(0, deepest)`; `None` when `start` needs no velocity brake.
    /// [`SCurve::between`] takes the best of them; [`SCurve::between_braking_to`] plans one.
    pub fn brake_ends(start: State<T>, limits: JerkLimits<T>) -> Option<(T, T)> {
        let (_, deepest) = reentry(start, &limits).brake?;
        Some((deepest.min(T::zero()), deepest.max(T::zero())))
    }

    /// The fastest profile from `start` to `target` whose brake ends at acceleration `a_end`
    /// (one of [`SCurve::brake_ends`]; ignored when `start` needs no velocity brake): what
    /// [`SCurve::between`] chooses among. `NoProfile` where none exists from there (a
    /// brake end beyond the range, or one from which the target cannot be met in the limits).
    pub fn between_braking_to(
        start: State<T>,
        target: State<T>,
        limits: JerkLimits<T>,
        a_end: T,
    ) -> Result<Self, PlanError> {
        let (start, target, l) = checked(start, target, limits)?;
        let r = reentry(start, &l);
        let a_end = finite("brake end acceleration", a_end)?;
        if let Some((lo, hi)) = Self::brake_ends(start, l) {
            if a_end < lo || a_end > hi {
                return Err(PlanError::NoProfile);
            }
        }
        let main = main_after(start, target, &l, &r, a_end).ok_or(PlanError::NoProfile)?;
        assemble(start, target, &l, main)
    }
}

/// A start and target checked, and the limits.
type Checked<T> = (State<T>, State<T>, JerkLimits<T>);

/// `start`, `target` and `limits` checked: finite states, positive limits, a target within
/// the limits (and its velocity before its acceleration too).
fn checked<T: Real>(
    start: State<T>,
    target: State<T>,
    limits: JerkLimits<T>,
) -> Result<Checked<T>, PlanError> {
    let start = finite_state("start", start)?;
    let target = finite_state("target", target)?;
    let l = JerkLimits::new(limits.velocity, limits.accel, limits.jerk)?;
    // The velocity the target had before its acceleration was ramped up: beyond ±V, no
    // profile within the limits arrives there.
    let arrival = target.qd - target.qdd * target.qdd.abs() / (T::lit(2.0) * l.jerk);
    for (what, value, limit) in [
        ("target velocity", target.qd, l.velocity),
        ("target acceleration", target.qdd, l.accel),
        (
            "target velocity before its acceleration",
            arrival,
            l.velocity,
        ),
    ] {
        if value.abs() > limit {
            return Err(PlanError::OutsideLimits {
                what,
                value: value.wide(),
                limit: limit.wide(),
            });
        }
    }
    Ok((start, target, l))
}

/// The profile of `plan` from `start`, checked to end on `target` within the limits.
fn assemble<T: Real>(
    start: State<T>,
    target: State<T>,
    l: &JerkLimits<T>,
    (pre, from, d, s): Braked<T>,
) -> Result<SCurve<T>, PlanError> {
    let mut phases = [(T::zero(), T::zero()); super::PH];
    phases[..BRAKE].copy_from_slice(&pre);
    for k in 0..7 {
        phases[BRAKE + k] = (d[k], T::lit(PATTERN[k]) * s * l.jerk);
    }
    SCurve::from_phases(start, phases)
        .rebased(from, &phases)
        .ending_on(target)
        .checked()
}

/// The fastest main profile (durations, direction) from `from` (after the brake from
/// `start`) to `target`, with its duration.
pub(crate) fn fastest_main<T: Real>(
    start: State<T>,
    from: State<T>,
    target: State<T>,
    l: &JerkLimits<T>,
) -> Option<(T, [T; 7], T)> {
    let mut best: Option<(T, [T; 7], T)> = None;
    for s in [T::one(), -T::one()] {
        let flip = |x: State<T>| State {
            q: (x.q - start.q) * s,
            qd: x.qd * s,
            qdd: x.qdd * s,
            jerk: T::zero(),
        };
        cases(flip(from), flip(target), l, |d| {
            let t = d.iter().fold(T::zero(), |a, &b| a + b);
            let main = core::array::from_fn(|k| (d[k], T::lit(PATTERN[k]) * s * l.jerk));
            if best.is_none_or(|b| t < b.0) && fits(start, from, target, l, main) {
                best = Some((t, d, s));
            }
        });
    }
    best
}

/// Whether the main phases (duration, jerk) take `from` (the state after the brake from
/// `start`) to `target` within the limits:
/// every duration ≥ 0, the end state met, |q̇| ≤ V and |q̈| ≤ A at every phase boundary and
/// wherever the acceleration crosses zero inside a phase.
pub(crate) fn fits<T: Real>(
    start: State<T>,
    from: State<T>,
    target: State<T>,
    l: &JerkLimits<T>,
    main: [(T, T); 7],
) -> bool {
    let (vm, am, j) = (l.velocity, l.accel, l.jerk);
    let loose = T::epsilon().sqrt();
    // Limits are met to rounding — of the limit (a cruise at V computed as V + 1 ulp still
    // fits) and of the speeds a brake from far beyond the limits came down from.
    // (`start`: where the profile began, before its brake: the scale of its rounding.)
    let coast = start.qd.abs() + start.qdd * start.qdd / (T::lit(2.0) * j);
    let (sv, sa) = (vm.max(coast), am.max(start.qdd.abs()));
    let over = |x: T, lim: T| {
        let scale = if lim == vm { sv } else { sa };
        x.abs() > lim + T::lit(1024.0) * T::epsilon() * scale
    };
    let mut x = from;
    for &(dk, jk) in &main {
        if !(dk >= -tol(am / j + dk.abs())) {
            return false;
        }
        let dt = dk.max(T::zero());
        let next = run(x, &[(dt, jk)]);
        if jk != T::zero() && x.qdd * next.qdd < T::zero() {
            let turn = run(x, &[(-x.qdd / jk, jk)]);
            if over(turn.qd, vm) {
                return false;
            }
        }
        x = next;
        if over(x.qd, vm) || over(x.qdd, am) {
            return false;
        }
    }
    let scale = (target.q - from.q).abs() + vm * vm / am + T::min_positive_value();
    (x.q - target.q).abs() <= loose * scale
        && (x.qd - target.qd).abs() <= loose * vm
        && (x.qdd - target.qdd).abs() <= loose * am
}

/// Calls `keep` with the main phases' durations of every case's every root, in the mirrored
/// frame where the profile first pushes in +q (`from.q` = 0).
fn cases<T: Real>(from: State<T>, to: State<T>, l: &JerkLimits<T>, mut keep: impl FnMut([T; 7])) {
    let (vm, am, j) = (l.velocity, l.accel, l.jerk);
    let (v0, a0, vf, af, d) = (from.qd, from.qdd, to.qd, to.qdd, to.q);
    let two = T::lit(2.0);
    let dv = vf - v0;
    // Cruise at +V: up to (V, 0), cruise, down to the target.
    let up = vc::shaped((v0, a0), (vm, T::zero()), am, j, T::one());
    let down = vc::shaped((vm, T::zero()), (vf, af), am, j, -T::one());
    if let (Some(h1), Some(h2)) = (up, down) {
        let d1 = run(from, &h1).q;
        let d2 = run(State::rest(T::zero()).with_velocity(vm), &h2).q;
        let cruise = (d - d1 - d2) / vm;
        keep([h1[0].0, h1[1].0, h1[2].0, cruise, h2[0].0, h2[1].0, h2[2].0]);
    }
    // No cruise: acceleration up to `ap` (held `t2`), down to `am_` (held `t6`), up to af.
    let phases = |ap: T, t2: T, low: T, t6: T| {
        [
            (ap - a0) / j,
            t2,
            (ap - low) / j,
            T::zero(),
            T::zero(),
            t6,
            (af - low) / j,
        ]
    };
    // How far the no-cruise profile `p` ends from the target (its slots 3 and 4 are empty).
    let miss = |p: [T; 7]| {
        let ramps = [
            (p[0], j),
            (p[1], T::zero()),
            (p[2], -j),
            (p[5], T::zero()),
            (p[6], j),
        ];
        from.q + distance(v0, a0, &ramps) - d
    };
    let k = (two * j * dv + a0 * a0 - af * af) / two;
    let root_k = k.max(T::zero()).sqrt();
    // Each case is scanned only where its durations and the valley are within bounds.
    let sqrt_pos = |x: T| x.max(T::zero()).sqrt();
    // NONE: 2ap² − 2low² = 2J·Δv + a0² − af², the valley below zero or (k ≥ 0) above it.
    // Below: low ≥ −A needs ap² ≤ k + A²; low ≤ af < 0 needs ap² ≥ k + af².
    if k + am * am >= T::zero() {
        let lo = a0.max(-am).max(if k > T::zero() { root_k } else { -am });
        let hi = am.min((k + am * am).sqrt());
        let s = if af < T::zero() {
            sqrt_pos(k + af * af)
        } else {
            T::zero()
        };
        let low = move |ap: T| -sqrt_pos(ap * ap - k);
        let p = move |ap: T| phases(ap, T::zero(), low(ap), T::zero());
        each_root_outside(lo, hi, s, |ap| miss(p(ap)), |ap| keep(p(ap)));
    }
    // Above (0 ≤ low ≤ min(af, A)): ap² ≤ k + min(af, A)².
    if k >= T::zero() && af >= T::zero() {
        let top = af.min(am);
        let (lo, hi) = (a0.max(root_k), am.min((k + top * top).sqrt()));
        let low = move |ap: T| sqrt_pos(ap * ap - k);
        let p = move |ap: T| phases(ap, T::zero(), low(ap), T::zero());
        each_root(lo, hi, |ap| miss(p(ap)), |ap| keep(p(ap)));
    }
    // ACC0: the peak at +A, held (t2 ≥ 0 where low² ≥ m0); the valley `low` free.
    let hold0 =
        |low: T| (dv - (two * am * am - two * low * low - a0 * a0 + af * af) / (two * j)) / am;
    let m0 = (two * am * am - a0 * a0 + af * af - two * j * dv) / two;
    let p0 = |low: T| phases(am, hold0(low), low, T::zero());
    // (Its hold is quadratic in `low`, so the position equation is a quartic: no scan.)
    each_root_quartic_outside(
        -am,
        af.min(am),
        sqrt_pos(m0),
        |x| miss(p0(x)),
        |x| keep(p0(x)),
    );
    // ACC1: the valley at −A, held (t6 ≥ 0 where ap² ≥ m1); the peak free.
    let hold1 = |ap: T| ((two * ap * ap - two * am * am - a0 * a0 + af * af) / (two * j) - dv) / am;
    let m1 = (two * am * am + a0 * a0 - af * af + two * j * dv) / two;
    let p1 = |ap: T| phases(ap, T::zero(), -am, hold1(ap));
    // (A quartic in `ap` likewise.)
    each_root_quartic_outside(
        a0.max(-am),
        am,
        sqrt_pos(m1),
        |x| miss(p1(x)),
        |x| keep(p1(x)),
    );
    // ACC0_ACC1: both held; t6 = t2 − c, and the position a quadratic in t2.
    let c = (dv - (af * af - a0 * a0) / (two * j)) / am;
    let p01 = |t2: T| phases(am, t2, -am, t2 - c);
    let x0 = c.max(T::zero());
    let h = am / j + x0 + T::one();
    let (f0, f1, f2) = (miss(p01(x0)), miss(p01(x0 + h)), miss(p01(x0 + two * h)));
    let cq = (f2 - two * f1 + f0) / two;
    let bq = f1 - f0 - cq;
    let disc = bq * bq - T::lit(4.0) * cq * f0;
    if cq != T::zero() && disc >= T::zero() {
        for sign in [-T::one(), T::one()] {
            let u = (-bq + sign * disc.sqrt()) / (two * cq);
            if u >= T::zero() {
                keep(p01(polish(x0 + u * h, &|x| miss(p01(x)))));
            }
        }
    } else if cq == T::zero() && bq != T::zero() && -f0 / bq >= T::zero() {
        keep(p01(x0 + -f0 / bq * h));
    }
}

/// A root found in closed form, refined on the true function where a small bracket shows a
/// sign change around it (the fit's rounding removed).
fn polish<T: Real>(x: T, f: &impl Fn(T) -> T) -> T {
    let w = tol(x.abs() + T::one()) * T::lit(1e3);
    let (a, b) = (x - w, x + w);
    let (fa, fb) = (f(a), f(b));
    if fa * fb < T::zero() {
        refine(a, fa, b, fb, f)
    } else {
        x
    }
}

impl<T: Real> State<T> {
    /// The same state with velocity `v`.
    pub(crate) fn with_velocity(self, v: T) -> Self {
        Self { qd: v, ..self }
    }
}
