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

use super::roots::{each_root, each_root_outside, refine};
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
const PATTERN: [f64; 7] = [1.0, 0.0, -1.0, 0.0, -1.0, 0.0, 1.0];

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

/// The brake pre-phase: nothing when `s` is within the limits and can stay so. Else an
/// acceleration beyond ±A is first ramped back to it (at full jerk towards zero, which leaves
/// the velocity it coasts to unchanged), then, when the velocity is (or, with the acceleration
/// it has, will be) beyond ±V, the fastest velocity change to (±V, 0).
pub(crate) fn brake<T: Real>(s: State<T>, l: &JerkLimits<T>) -> [(T, T); BRAKE] {
    let (vm, am, j) = (l.velocity, l.accel, l.jerk);
    let mut out = [(T::zero(), T::zero()); BRAKE];
    if s.qdd.abs() > am {
        out[0] = ((s.qdd.abs() - am) / j, -s.qdd.signum() * j);
    }
    let s = run(s, &out[..1]);
    let (v, a) = (s.qd, s.qdd);
    // The velocity once the acceleration has been ramped to zero as fast as allowed.
    let coast = v + a * a.abs() / (T::lit(2.0) * j);
    let over = |x: T| x > vm + tol(vm);
    let to = if over(v) || over(coast) {
        vm
    } else if over(-v) || over(-coast) {
        -vm
    } else {
        return out;
    };
    if let Some(change) = vc::fastest((v, a), (to, T::zero()), am, j) {
        out[1..].copy_from_slice(&change);
    }
    out
}

impl<T: Real> SCurve<T> {
    /// The time-optimal profile from `start` to `target` (position, velocity, acceleration;
    /// jerk ignored) under `limits`. The target's velocity and acceleration must be within the
    /// limits; a start beyond them is first braked into them (four phases at most, before the
    /// seven of the profile proper).
    pub fn between(
        start: State<T>,
        target: State<T>,
        limits: JerkLimits<T>,
    ) -> Result<Self, PlanError> {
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
        let (pre, from) = braked(start, &l);
        let mut best: Option<(T, [T; 7], T)> = None;
        for s in [T::one(), -T::one()] {
            let flip = |x: State<T>| State {
                q: (x.q - start.q) * s,
                qd: x.qd * s,
                qdd: x.qdd * s,
                jerk: T::zero(),
            };
            cases(flip(from), flip(target), &l, |d| {
                let t = d.iter().fold(T::zero(), |a, &b| a + b);
                let main = core::array::from_fn(|k| (d[k], T::lit(PATTERN[k]) * s * l.jerk));
                if best.is_none_or(|b| t < b.0) && fits(start, from, target, &l, main) {
                    best = Some((t, d, s));
                }
            });
        }
        let (_, d, s) = best.ok_or(PlanError::NoProfile)?;
        let mut phases = [(T::zero(), T::zero()); super::PH];
        phases[..BRAKE].copy_from_slice(&pre);
        for k in 0..7 {
            phases[BRAKE + k] = (d[k], T::lit(PATTERN[k]) * s * l.jerk);
        }
        Self::from_phases(start, phases)
            .rebased(from, &phases)
            .ending_on(target)
            .checked()
    }
}

/// The brake pre-phase from `start` and the state it ends in: after a velocity change to
/// (±V, 0) exactly that (a long brake's rounding left out, which would put the start of the
/// profile proper an ulp beyond the limit).
pub(crate) fn braked<T: Real>(start: State<T>, l: &JerkLimits<T>) -> ([(T, T); BRAKE], State<T>) {
    let pre = brake(start, l);
    let mut from = run(start, &pre);
    if pre[1..].iter().any(|p| p.0 > T::zero()) {
        from.qd = from.qd.signum() * l.velocity;
        from.qdd = T::zero();
    }
    (pre, from)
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
    each_root_outside(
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
    each_root_outside(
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
