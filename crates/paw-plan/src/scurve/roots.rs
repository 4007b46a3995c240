//! Every root of a continuous function on an interval: the interval scanned in equal parts,
//! each sign change refined by false position (Illinois) with bisection as the fallback.
//! Used where a profile case leaves one unknown whose equation is a polynomial of low degree.

use crate::real::Real;

/// Parts the interval is scanned in: the case equations have at most four roots, which
/// this many parts separate except where two roots nearly coincide (a case boundary, which the
/// neighbouring case also reaches).
pub(crate) const PARTS: usize = 12;

/// Calls `found` with every root of `f` in `[lo, hi]` that the scan brackets (roots exactly
/// at a sample point included once).
pub(crate) fn each_root<T: Real>(lo: T, hi: T, f: impl Fn(T) -> T, mut found: impl FnMut(T)) {
    if !(lo <= hi) || !lo.is_finite() || !hi.is_finite() {
        return;
    }
    let n = T::lit(PARTS as f64);
    let at = |i: usize| {
        if i == PARTS {
            hi
        } else {
            lo + (hi - lo) * T::lit(i as f64) / n
        }
    };
    let (mut x0, mut f0) = (lo, f(lo));
    if f0 == T::zero() {
        found(x0);
    }
    for i in 1..=PARTS {
        let x1 = at(i);
        let f1 = f(x1);
        if f1 == T::zero() {
            found(x1);
        } else if f0 * f1 < T::zero() {
            found(refine(x0, f0, x1, f1, &f));
        }
        (x0, f0) = (x1, f1);
    }
}

/// The root between `a` and `b` (`f(a)`, `f(b)` of opposite signs).
pub(crate) fn refine<T: Real>(mut a: T, mut fa: T, mut b: T, mut fb: T, f: &impl Fn(T) -> T) -> T {
    let mut side = 0i8;
    for i in 0..100 {
        // False position, with the retained end's value halved after two steps on one side;
        // every fourth step a bisection so slow convergence never drags on.
        let mut x = if i % 4 == 3 {
            (a + b) / T::lit(2.0)
        } else {
            (a * fb - b * fa) / (fb - fa)
        };
        if !(x > a.min(b) && x < a.max(b)) {
            x = (a + b) / T::lit(2.0);
            if !(x > a.min(b) && x < a.max(b)) {
                break;
            }
        }
        let fx = f(x);
        if fx == T::zero() {
            return x;
        }
        if fx * fb < T::zero() {
            (a, fa) = (b, fb);
            (b, fb) = (x, fx);
            side = 0;
        } else {
            (b, fb) = (x, fx);
            side += 1;
            if side >= 2 {
                fa = fa / T::lit(2.0);
            }
        }
    }
    if fa.abs() < fb.abs() {
        a
    } else {
        b
    }
}

/// [`each_root`] on `[lo, hi]` without the open interval `(−s, s)` (nothing left out when
/// `s` is not positive): where a case's hold time would be negative.
pub(crate) fn each_root_outside<T: Real>(
    lo: T,
    hi: T,
    s: T,
    f: impl Fn(T) -> T,
    mut found: impl FnMut(T),
) {
    if s > T::zero() {
        each_root(lo, hi.min(-s), &f, &mut found);
        each_root(lo.max(s), hi, &f, &mut found);
    } else {
        each_root(lo, hi, f, found);
    }
}
