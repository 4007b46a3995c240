//! Every root of a continuous function on an interval: the interval scanned in equal parts,
//! each sign change refined by false position (Illinois) with bisection as the fallback — or,
//! for a quartic, split where the quartic turns, so every root has a piece of its own.
//! Used where a profile case leaves one unknown whose equation is a polynomial of low degree.

use crate::real::Real;

/// Parts the interval is scanned in (the cases whose equation is not a polynomial in its
/// unknown, and the stretch of a synchronised profile): at most four roots, which this many
/// parts separate except where two nearly coincide — which the dip search finds. (Eight parts
/// had also scanned the quartic cases, and missed two close roots in one of 300 000 random
/// cases against Ruckig: those cases take [`each_root_quartic`] now.)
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
    outside(lo, hi, s, |a, b| each_root(a, b, &f, &mut found));
}

/// Calls `on` with `[lo, hi]` less the open interval `(−s, s)`: one range, or the two either
/// side of it.
fn outside<T: Real>(lo: T, hi: T, s: T, mut on: impl FnMut(T, T)) {
    if s > T::zero() {
        on(lo, hi.min(-s));
        on(lo.max(s), hi);
    } else {
        on(lo, hi);
    }
}

/// Every root in `[lo, hi]` of `f`, a polynomial of degree four at most (to rounding): what
/// [`each_root`] finds, without a scan. Five samples give the quartic; its extrema (the roots
/// of its cubic derivative, bracketed between the derivative's own extrema, a quadratic's
/// roots) split the interval into pieces on which `f` is monotone, so each piece holds one
/// root at most and a sign change of `f` at its ends shows it — however close two roots are.
/// An extremum where `|f|` comes near zero without a sign change is offered as a double root
/// (the caller's check of the end state accepts it or not), and so is an end `f` falls
/// towards, as in [`each_root`].
pub(crate) fn each_root_quartic<T: Real>(
    lo: T,
    hi: T,
    f: impl Fn(T) -> T,
    mut found: impl FnMut(T),
) {
    if !(lo <= hi) || !lo.is_finite() || !hi.is_finite() {
        return;
    }
    let (two, half) = (T::lit(2.0), T::lit(0.5));
    let (mid, w) = ((lo + hi) * half, (hi - lo) * half);
    let at = |t: T| {
        if t <= -T::one() {
            lo
        } else if t >= T::one() {
            hi
        } else {
            mid + w * t
        }
    };
    let (fm2, fm1, f0, f1, f2) = (f(lo), f(at(-half)), f(mid), f(at(half)), f(hi));
    if w == T::zero() {
        if f0 == T::zero() {
            found(lo);
        }
        return;
    }
    // p(t) = c0 + c1 t + … + c4 t⁴ through t = −1, −½, 0, ½, 1: the even and odd parts.
    let three = T::lit(3.0);
    let (e1, e2) = ((f1 + fm1) * half - f0, (f2 + fm2) * half - f0);
    let (o1, o2) = ((f1 - fm1) * half, (f2 - fm2) * half);
    let c2 = (T::lit(16.0) * e1 - e2) / three;
    let c4 = e2 - c2;
    let c1 = (T::lit(8.0) * o1 - o2) / three;
    let c3 = o2 - c1;
    // p′(t) = c1 + 2c2 t + 3c3 t² + 4c4 t³, and its extrema from p″ = 2c2 + 6c3 t + 12c4 t².
    let d = |t: T| c1 + t * (two * c2 + t * (three * c3 + t * T::lit(4.0) * c4));
    let mut cuts = [T::zero(); 4];
    let mut n = 0;
    for t in quadratic_roots(T::lit(12.0) * c4, T::lit(6.0) * c3, two * c2) {
        if t > -T::one() && t < T::one() {
            cuts[n] = t;
            n += 1;
        }
    }
    if n == 2 && cuts[1] < cuts[0] {
        cuts.swap(0, 1);
    }
    // The extrema of p: a root of p′ on each monotone piece of p′ where it changes sign.
    let mut ext = [T::zero(); 3];
    let mut m = 0;
    let mut a = -T::one();
    for &b in cuts[..n].iter().chain([T::one()].iter()) {
        let (da, db) = (d(a), d(b));
        if da == T::zero() && a > -T::one() {
            ext[m] = a;
            m += 1;
        } else if da * db < T::zero() {
            ext[m] = refine(a, da, b, db, &d);
            m += 1;
        }
        a = b;
    }
    // The points in order: the ends and the extrema, with f's values there.
    let mut xs = [T::zero(); 5];
    let mut fs = [T::zero(); 5];
    (xs[0], fs[0]) = (lo, fm2);
    for i in 0..m {
        xs[i + 1] = at(ext[i]);
        fs[i + 1] = f(xs[i + 1]);
    }
    (xs[m + 1], fs[m + 1]) = (hi, f2);
    let last = m + 1;
    // How near zero an extremum must come to be offered as a double root: well within the
    // samples' own scale (the caller's check of the end state is the judge).
    let near = T::lit(1e-6) * (fm2.abs() + f0.abs() + f2.abs());
    if fs[0] == T::zero() || (last > 0 && fs[0].abs() < fs[1].abs()) {
        found(xs[0]);
    }
    if fs[last] != T::zero() && fs[last].abs() < fs[last - 1].abs() {
        found(xs[last]);
    }
    for i in 1..=last {
        if fs[i] == T::zero() {
            if i < last {
                found(xs[i]);
            }
        } else if fs[i - 1] * fs[i] < T::zero() {
            found(refine(xs[i - 1], fs[i - 1], xs[i], fs[i], &f));
        } else if i < last
            && fs[i].abs() <= near
            && fs[i].abs() < fs[i - 1].abs()
            && fs[i].abs() < fs[i + 1].abs()
        {
            // An extremum of one sign with its neighbours, nearer zero than they are: the
            // nearest approach, a double root to rounding where it touches.
            found(xs[i]);
        }
    }
}

/// The real roots of `a t² + b t + c` (none, one or two; a linear equation where `a` is 0),
/// in the form that keeps the smaller root's digits.
fn quadratic_roots<T: Real>(a: T, b: T, c: T) -> impl Iterator<Item = T> {
    let mut r = [T::nan(); 2];
    if a == T::zero() {
        if b != T::zero() {
            r[0] = -c / b;
        }
    } else {
        let disc = b * b - T::lit(4.0) * a * c;
        if disc >= T::zero() {
            let q = -(b + b.signum() * disc.sqrt()) / T::lit(2.0);
            r[0] = q / a;
            if q != T::zero() {
                r[1] = c / q;
            }
        }
    }
    r.into_iter().filter(|x| x.is_finite())
}

/// [`each_root_quartic`] on `[lo, hi]` without the open interval `(−s, s)`, as
/// [`each_root_outside`].
pub(crate) fn each_root_quartic_outside<T: Real>(
    lo: T,
    hi: T,
    s: T,
    f: impl Fn(T) -> T,
    mut found: impl FnMut(T),
) {
    outside(lo, hi, s, |a, b| each_root_quartic(a, b, &f, &mut found));
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Roots of `f` on `[lo, hi]` as `each_root_quartic` reports them, sorted.
    fn roots(lo: f64, hi: f64, f: impl Fn(f64) -> f64) -> heapless::Vec<f64, 16> {
        let mut r = heapless::Vec::new();
        each_root_quartic(lo, hi, &f, |x| {
            let _ = r.push(x);
        });
        r.sort_unstable_by(f64::total_cmp);
        r
    }

    #[test]
    fn two_roots_closer_than_a_scans_parts_are_both_found() {
        // 0.07 apart between two of the eight-part scan's samples (0.477, 0.740), the
        // function of one sign at every sample: the scan saw neither.
        let f = |x: f64| 1e-3 * (x - 0.54) * (x - 0.61) * (x + 3.0) * (x + 5.0);
        let (lo, hi) = (-1.3584, 0.7396);
        let xs: heapless::Vec<f64, 9> = (0..=8).map(|i| lo + (hi - lo) * i as f64 / 8.0).collect();
        assert!(xs.iter().all(|&x| f(x) > 0.0), "a scan sees no sign change");
        let r = roots(lo, hi, f);
        assert!(r.iter().any(|x| (x - 0.54).abs() < 1e-12), "{r:?}");
        assert!(r.iter().any(|x| (x - 0.61).abs() < 1e-12), "{r:?}");
    }

    #[test]
    fn every_root_of_random_quartics_is_found() {
        let mut x = 0x2545_f491_4f6c_dd1du64;
        let mut uniform = |lo: f64, hi: f64| {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            lo + (hi - lo) * ((x >> 11) as f64 / (1u64 << 53) as f64)
        };
        for _ in 0..2000 {
            let z: [f64; 4] = core::array::from_fn(|_| uniform(-2.0, 2.0));
            let scale = uniform(1e-6, 1e3);
            let f = |t: f64| scale * z.iter().fold(1.0, |p, &r| p * (t - r));
            let r = roots(-1.0, 1.0, f);
            for &want in z.iter().filter(|r| r.abs() < 0.999) {
                // Two roots within 1e-6 of each other are one double root to this precision.
                assert!(
                    r.iter().any(|g| (g - want).abs() < 1e-6),
                    "{want} of {z:?} not among {r:?}"
                );
            }
        }
    }

    #[test]
    fn a_double_root_is_offered_where_it_touches() {
        let f = |x: f64| (x - 0.3) * (x - 0.3) * (x + 2.0);
        let r = roots(-1.0, 1.0, f);
        assert!(r.iter().any(|x| (x - 0.3).abs() < 1e-9), "{r:?}");
    }
}
