//! From a start beyond the limits: the brake back within them as fast as the jerk allows,
//! ending at whichever acceleration makes the whole profile fastest (docs/math.md, "From
//! beyond the limits").

use super::any::{fastest_main, JerkLimits, PATTERN};
use super::vc::{self, tol};
use super::{run, BRAKE};
use crate::real::Real;
use crate::sample::State;
use crate::PlanError;

/// Where a start beyond the limits comes back within them: the acceleration ramp that
/// brings an acceleration beyond ±A back to it (at full jerk towards zero; zero length when
/// within), the state after it, and — when the velocity is (or, with the acceleration it
/// has, will be) beyond ±V — the velocity `to` (±V) it comes back at and the acceleration
/// `deepest` the hardest brake (full jerk against the motion, then −A held) has there, or the
/// deepest that does not carry the velocity past the opposite limit: the brake's end state is
/// (`to`, a) for any a from `deepest` to 0 (docs/math.md, "From beyond the limits").
pub(crate) struct Reentry<T> {
    /// The acceleration ramp (duration, jerk).
    pub ramp: (T, T),
    /// The state after the ramp.
    pub after: State<T>,
    /// The velocity the brake ends at and the acceleration of the hardest brake there.
    pub brake: Option<(T, T)>,
}

/// The [`Reentry`] of `s` under `l`.
pub(crate) fn reentry<T: Real>(s: State<T>, l: &JerkLimits<T>) -> Reentry<T> {
    let (vm, am, j) = (l.velocity, l.accel, l.jerk);
    let mut ramp = (T::zero(), T::zero());
    if s.qdd.abs() > am {
        ramp = ((s.qdd.abs() - am) / j, -s.qdd.signum() * j);
    }
    let after = run(s, &[ramp]);
    let (v, a) = (after.qd, after.qdd);
    // The velocity once the acceleration has been ramped to zero as fast as allowed.
    let coast = v + a * a.abs() / (T::lit(2.0) * j);
    let over = |x: T| x > vm + tol(vm);
    let to = if over(v) || over(coast) {
        vm
    } else if over(-v) || over(-coast) {
        -vm
    } else {
        return Reentry {
            ramp,
            after,
            brake: None,
        };
    };
    // In the frame where the brake slows +V: the hardest brake crosses V with the acceleration
    // −√(a² + 2J(v − V)) while its ramp lasts, −A once the ramp has reached it.
    // An end acceleration beyond √(4JV) would carry the velocity on past the opposite limit
    // (from V, −a takes it down by a²/2J before the jerk can stop it): the brake ends before.
    let sg = to.signum();
    let (vs, as_) = (v * sg, a * sg);
    let two = T::lit(2.0);
    let crossing = (as_ * as_ + two * j * (vs - vm)).max(T::zero()).sqrt();
    let opposite = (two * two * j * vm).sqrt();
    let deepest = -crossing.min(am).min(opposite) * sg;
    Reentry {
        ramp,
        after,
        brake: Some((to, deepest)),
    }
}

/// A brake's phases and the state it ends in.
pub(crate) type Brake<T> = ([(T, T); BRAKE], State<T>);

/// The brake pre-phase from `r` ending at acceleration `a_end` (from `deepest` to 0; 0: at
/// rest acceleration, the brake paw had before), and the state it ends in — after a velocity
/// change exactly (±V, `a_end`), the long brake's rounding left out (it would put the start
/// of the profile proper an ulp beyond the limit).
pub(crate) fn brake_to<T: Real>(r: &Reentry<T>, a_end: T, l: &JerkLimits<T>) -> Option<Brake<T>> {
    let mut pre = [(T::zero(), T::zero()); BRAKE];
    pre[0] = r.ramp;
    let Some((to, _)) = r.brake else {
        return Some((pre, r.after));
    };
    let change = vc::fastest((r.after.qd, r.after.qdd), (to, a_end), l.accel, l.jerk)?;
    pre[1..].copy_from_slice(&change);
    let mut from = run(r.after, &change);
    from.qd = to;
    from.qdd = a_end;
    Some((pre, from))
}

/// The brake to (±V, 0) (what a profile stretched to a longer duration starts with).
pub(crate) fn braked<T: Real>(start: State<T>, l: &JerkLimits<T>) -> Brake<T> {
    let r = reentry(start, l);
    brake_to(&r, T::zero(), l).unwrap_or(([(T::zero(), T::zero()); BRAKE], r.after))
}

/// A brake and main profile: the brake's phases, the state it ends in, the main phases'
/// durations and their direction.
pub(crate) type Braked<T> = ([(T, T); BRAKE], State<T>, [T; 7], T);

/// The brake of `r` ending at `a_end` and the fastest main profile after it, with the
/// whole duration first.
fn timed_after<T: Real>(
    start: State<T>,
    target: State<T>,
    l: &JerkLimits<T>,
    r: &Reentry<T>,
    a_end: T,
) -> Option<(T, Braked<T>)> {
    let (pre, from) = brake_to(r, a_end, l)?;
    let (t, d, s) = fastest_main(start, from, target, l)?;
    Some((vc::total(&pre) + t, (pre, from, d, s)))
}

/// [`timed_after`] without its duration.
pub(crate) fn main_after<T: Real>(
    start: State<T>,
    target: State<T>,
    l: &JerkLimits<T>,
    r: &Reentry<T>,
    a_end: T,
) -> Option<Braked<T>> {
    timed_after(start, target, l, r, a_end).map(|p| p.1)
}

/// Samples of the brake's end acceleration before the search refines the best.
const BRAKE_SAMPLES: usize = 32;

/// The golden ratio's conjugate, the golden-section search's step.
const GOLDEN: f64 = 0.618_033_988_749_894_8;

/// A search over the brake's end (as a fraction of the deepest), keeping the fastest
/// profile any point it tries gives.
struct Search<T, F> {
    plan: F,
    best: Option<(T, T, Braked<T>)>, // (duration, fraction, profile)
}

impl<T: Real, F: Fn(T) -> Option<(T, Braked<T>)>> Search<T, F> {
    /// The duration at `f` (the largest value where no profile is), kept if it is the best.
    fn time(&mut self, f: T) -> T {
        match (self.plan)(f) {
            Some((t, p)) => {
                if self.best.as_ref().is_none_or(|b| t < b.0) {
                    self.best = Some((t, f, p));
                }
                t
            }
            None => T::max_value(),
        }
    }

    /// Golden section on `[a, b]` for `steps` steps (the best point tried is kept, not the
    /// bracket's midpoint, which can land on the wrong side of a jump).
    fn golden(&mut self, mut a: T, mut b: T, steps: usize) {
        let r = T::lit(GOLDEN);
        let (mut c, mut d) = (b - (b - a) * r, a + (b - a) * r);
        let (mut tc, mut td) = (self.time(c), self.time(d));
        for _ in 0..steps {
            if tc < td {
                (b, d, td) = (d, c, tc);
                c = b - (b - a) * r;
                tc = self.time(c);
            } else {
                (a, c, tc) = (c, d, td);
                d = a + (b - a) * r;
                td = self.time(d);
            }
        }
    }

    /// The edge, between `inside` (duration at most `near`) and `out` (above it), of the
    /// branch `inside` is on (40 bisection steps).
    fn edge(&mut self, mut inside: T, mut out: T, near: T) -> T {
        for _ in 0..40 {
            let mid = (inside + out) / T::lit(2.0);
            if self.time(mid) <= near {
                inside = mid;
            } else {
                out = mid;
            }
        }
        inside
    }
}

/// The brake and main profile together fastest from a start beyond the limits: the brake's
/// end acceleration (`deepest` … 0, as a fraction of `deepest`) sampled at 33 points, the
/// best samples that are local minima (up to three, within 1 % of the best) refined by golden
/// section between their neighbours — or, where a neighbour is far above (a jump: the main
/// profile's case changed, or none fits), between the edge of the sample's branch, found by
/// bisection — and a last golden section close around the best point found.
pub(crate) fn best_brake<T: Real>(
    start: State<T>,
    target: State<T>,
    l: &JerkLimits<T>,
    r: &Reentry<T>,
) -> Result<Braked<T>, PlanError> {
    let deepest = r.brake.map_or(T::zero(), |b| b.1);
    // Only profiles that meet the target to a tight tolerance: where a case's root is about
    // to vanish (a double root), the nearest approach passes `fits`' looser one, and a search
    // over the brake would settle on that near miss, a hair faster than what is possible.
    // The tolerance scales with how far the profile goes and where (a brake from far beyond
    // the limits under a low jerk can end millions of units away, where positions round at
    // that size).
    let ulps = T::epsilon().sqrt() * T::epsilon().sqrt().sqrt();
    let room = l.velocity * l.velocity / l.accel + start.q.abs() + target.q.abs();
    let meets = |(_, from, d, s): &Braked<T>| {
        let main: [(T, T); 7] =
            core::array::from_fn(|k| (d[k].max(T::zero()), T::lit(PATTERN[k]) * *s * l.jerk));
        let scale = room + (target.q - from.q).abs() + from.q.abs();
        (run(*from, &main).q - target.q).abs() <= ulps * scale
    };
    let plan = |f: T| timed_after(start, target, l, r, deepest * f).filter(|p| meets(&p.1));
    let mut search = Search { plan, best: None };
    let n = T::lit(BRAKE_SAMPLES as f64);
    let at = |i: usize| T::lit(i as f64) / n;
    let times: [T; BRAKE_SAMPLES + 1] = core::array::from_fn(|i| search.time(at(i)));
    let first = search.best.as_ref().ok_or(PlanError::NoProfile)?.0;
    let mut minima: [(T, usize); 3] = [(T::max_value(), 0); 3];
    for i in 0..=BRAKE_SAMPLES {
        let left = if i > 0 { times[i - 1] } else { T::max_value() };
        let right = times.get(i + 1).copied().unwrap_or(T::max_value());
        if times[i] < T::max_value() && times[i] <= left && times[i] <= right {
            if let Some(slot) = minima.iter().position(|m| times[i] < m.0) {
                minima[slot..].rotate_right(1);
                minima[slot] = (times[i], i);
            }
        }
    }
    for &(t, i) in &minima {
        // Another basin only where its sample is within a hundredth of the best one's.
        if t == T::max_value() || t > first * T::lit(1.01) {
            continue;
        }
        let near = t + t.abs() * T::lit(0.05);
        let mut side = |j: usize| {
            if times[j] <= near {
                at(j)
            } else {
                search.edge(at(i), at(j), near)
            }
        };
        let a = if i > 0 { side(i - 1) } else { T::zero() };
        let b = if i < BRAKE_SAMPLES {
            side(i + 1)
        } else {
            T::one()
        };
        // 56 steps shrink the bracket to 10⁻¹³ of the range.
        search.golden(a, b, 56);
    }
    // A last look close around the best point found (a kink between two close minima can
    // draw the search into the other by a hair).
    if let Some(f) = search.best.as_ref().map(|b| b.1) {
        let w = T::one() / n / T::lit(16.0);
        search.golden((f - w).max(T::zero()), (f + w).min(T::one()), 48);
    }
    search.best.map(|b| b.2).ok_or(PlanError::NoProfile)
}
