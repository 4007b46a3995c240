//! Every root of a continuous function on an interval: the interval scanned in equal parts,
//! each sign change refined by false position (Illinois) with bisection as the fallback.
//! Used where a profile case leaves one unknown whose equation is a polynomial of low degree.

use crate::real::Real;

/// Parts the interval is scanned in: the case equations have at most four roots, which this
/// many parts separate except where two nearly coincide — which the dip search finds. (Against
/// Ruckig on 40 000 random cases three parts were still enough, two not: eight keep a margin.)
pub(crate) const PARTS: usize = 8;

/// Calls `found` with every root of `f` in `[lo, hi]` that the scan brackets (roots exactly
/// at a sample point included once), with an end `f` falls towards, and with the roots of a
/// dip between samples: where three
/// samples show |f| falling and rising again, the extremum between them is found (golden
/// section) when a parabola through them says it nears or crosses zero — two close roots, or
/// a double root where the profile just reaches its target (an exit at the edge of what the
/// distance allows), which no sign change shows.
pub(crate) fn each_root<T: Real>(lo: T, hi: T, f: impl Fn(T) -> T, mut found: impl FnMut(T)) {
    if !(lo <= hi) || !lo.is_finite() || !hi.is_finite() {
        return;
    }
    let n = T::lit(PARTS as f64);
    let xs: [T; PARTS + 1] = core::array::from_fn(|i| {
        if i == PARTS {
            hi
        } else {
            lo + (hi - lo) * T::lit(i as f64) / n
        }
    });
    let fs: [T; PARTS + 1] = core::array::from_fn(|i| f(xs[i]));
    // An end the function falls towards may be a root to rounding (a case's boundary, where
    // its hold or valley just vanishes): offered, for the caller's check to accept or not.
    if fs[0] == T::zero() || fs[0].abs() < fs[1].abs() {
        found(xs[0]);
    }
    if fs[PARTS] != T::zero() && fs[PARTS].abs() < fs[PARTS - 1].abs() {
        found(xs[PARTS]);
    }
    for i in 1..=PARTS {
        if fs[i] == T::zero() {
            found(xs[i]);
        } else if fs[i - 1] * fs[i] < T::zero() {
            found(refine(xs[i - 1], fs[i - 1], xs[i], fs[i], &f));
        } else if i < PARTS && dips(fs[i - 1], fs[i], fs[i + 1]) {
            // Minimise |f| (with f's sign there) between the neighbours.
            let s = fs[i].signum();
            let m = golden(xs[i - 1], xs[i + 1], |x| f(x) * s);
            let fm = f(m);
            if fm * s <= T::zero() {
                if fm == T::zero() {
                    found(m);
                } else {
                    found(refine(xs[i - 1], fs[i - 1], m, fm, &f));
                    found(refine(m, fm, xs[i + 1], fs[i + 1], &f));
                }
            } else {
                // Nearest approach: a double root to rounding, which the caller's check of
                // the end state accepts or not.
                found(m);
            }
        }
    }
}

/// Whether samples `a`, `b`, `c` (one sign, equally spaced) dip towards zero at `b` and a
/// parabola through them comes within half of `b` of zero, or crosses it.
fn dips<T: Real>(a: T, b: T, c: T) -> bool {
    if !(a * b > T::zero() && b * c > T::zero() && b.abs() < a.abs() && b.abs() < c.abs()) {
        return false;
    }
    let curve = a - T::lit(2.0) * b + c;
    let least = b - (c - a) * (c - a) / (T::lit(8.0) * curve);
    least * b.signum() <= b.abs() / T::lit(2.0)
}

/// The minimiser of `g` on `[a, b]` (golden-section search, 48 steps).
pub(crate) fn golden<T: Real>(mut a: T, mut b: T, g: impl Fn(T) -> T) -> T {
    let r = T::lit(0.618_033_988_749_894_8);
    let (mut c, mut d) = (b - (b - a) * r, a + (b - a) * r);
    let (mut gc, mut gd) = (g(c), g(d));
    for _ in 0..48 {
        if gc < gd {
            b = d;
            (d, gd) = (c, gc);
            c = b - (b - a) * r;
            gc = g(c);
        } else {
            a = c;
            (c, gc) = (d, gd);
            d = a + (b - a) * r;
            gd = g(d);
        }
    }
    (a + b) / T::lit(2.0)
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
