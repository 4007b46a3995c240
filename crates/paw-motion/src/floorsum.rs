//! Sums of floors of a line, `Σ ⌊(a·i + b)/c⌋` and their weighted and squared kin, in
//! O(log) steps — what the jerk's remainder adds to a phase's distance (the increment's change
//! gains one unit at the ticks a Bresenham counter wraps; see [`crate::segment::Coef`]).
//!
//! The recursion is the Euclid-like one: the coefficients are first reduced below `c`, then
//! the roles of the two axes of the lattice under the line swap (counting points below the
//! line by columns or by rows), which takes `(a, c)` to `(c mod a, a)` as Euclid's algorithm
//! does.

use core::ops::{Add, Mul, Shr, Sub};

/// The integers the sums are taken in: `i64` where they fit (phases below 2¹⁹ ticks, the
/// sums below 2⁶¹: a Cortex-M's 64-bit arithmetic is a few instructions, its 128-bit one
/// dozens), `i128` beyond.
pub(crate) trait Wide:
    Copy
    + From<i64>
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Shr<u32, Output = Self>
{
}
impl Wide for i64 {}
impl Wide for i128 {}

/// `(f, g, h)` for `i = 0 ..= n`: `f = Σ ⌊(a i + b)/c⌋`, `g = Σ i ⌊(a i + b)/c⌋`,
/// `h = Σ ⌊(a i + b)/c⌋²`. Needs `c > 0` and `n < 2³²`; exact while the sums fit `T`.
/// Every value below is at most about `N³` for a first call with `a, b, c, n + 1 ≤ N` (the
/// lattice points under the line, counted with weights up to `N`), and every recursive call
/// has its `n` below `N`.
pub(crate) fn sums<T: Wide>(a: u64, b: u64, c: u64, n: u64) -> (T, T, T) {
    let w = |x: u64| T::from(x as i64);
    let zero = w(0);
    if c == 0 {
        return (zero, zero, zero);
    }
    let (ac, bc) = (w(a / c), w(b / c));
    let nn = w(n);
    let two = w(2);
    // Σ i and Σ i² = n(n+1)(2n+1)/6 without a wide division (a long routine on a Cortex-M):
    // Σ i = 3q + r, and r(2n+1) is then a multiple of 3 (n < 2³²: n(n+1) fits 64 bits).
    let t = n * (n + 1) / 2;
    let s1 = w(t);
    let s2 = w(t / 3) * (two * nn + w(1)) + w((t % 3) * (2 * n + 1) / 3);
    if a >= c || b >= c {
        let (f, g, h) = sums::<T>(a % c, b % c, c, n);
        return (
            f + ac * s1 + bc * (nn + w(1)),
            g + ac * s2 + bc * s1,
            h + ac * ac * s2
                + bc * bc * (nn + w(1))
                + two * ac * bc * s1
                + two * bc * f
                + two * ac * g,
        );
    }
    if a == 0 {
        return (zero, zero, zero); // every term ⌊b/c⌋ = 0
    }
    // a, b < c: m = the largest value the floor takes; count by rows instead.
    // In 64 bits below 2³² (a < c, b < c): (c−1)(n+1) fits.
    let m = match a.checked_mul(n).and_then(|x| x.checked_add(b)) {
        Some(x) => x / c,
        None => ((u128::from(a) * u128::from(n) + u128::from(b)) / u128::from(c)) as u64,
    };
    if m == 0 {
        return (zero, zero, zero);
    }
    let (f1, g1, h1) = sums::<T>(c, c - b - 1, a, m - 1);
    let mm = w(m);
    let f = nn * mm - f1;
    let g = (mm * nn * (nn + w(1)) - h1 - f1) >> 1; // even: the rows' count twice
    let h = nn * mm * (mm + w(1)) - two * g1 - two * f1 - f;
    (f, g, h)
}

/// `Σ_{s<τ} (τ−1−s)·⌊(s·r + e)/n⌋`: the distance (in units of the increment) that a change
/// of increment gaining one unit whenever `e + s·r` passes a multiple of `n` adds over the
/// first `τ` ticks, `r < n`, `e < n`.
#[inline]
pub(crate) fn carried(r: u32, e: u32, n: u32, tau: u32) -> i128 {
    if tau < 2 || r == 0 || n == 0 {
        return 0; // no remainder (every trapezoid): nothing to sum
    }
    carried_sum(r, e, n, tau)
}

/// [`carried`] where there is something to sum (out of line).
fn carried_sum(r: u32, e: u32, n: u32, tau: u32) -> i128 {
    let args = (u64::from(r), u64::from(e), u64::from(n), u64::from(tau - 1));
    if n < 1 << 19 {
        let (f, g, _) = sums::<i64>(args.0, args.1, args.2, args.3);
        i128::from(i64::from(tau - 1) * f - g)
    } else {
        let (f, g, _) = sums::<i128>(args.0, args.1, args.2, args.3);
        i128::from(tau - 1) * f - g
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn brute(a: u64, b: u64, c: u64, n: u64) -> (i128, i128, i128) {
        (0..=n).fold((0, 0, 0), |(f, g, h), i| {
            let v = i128::from((a * i + b) / c);
            (f + v, g + i128::from(i) * v, h + v * v)
        })
    }

    #[test]
    fn the_sums_equal_the_terms_added_one_by_one() {
        let mut seed = 7u64;
        let mut next = |m: u64| {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 33) % m
        };
        for _ in 0..3000 {
            let c = 1 + next(5000);
            let (a, b, n) = (next(3 * c), next(3 * c), next(3000));
            let (f, g, h) = brute(a, b, c, n);
            assert_eq!(
                sums::<i128>(a, b, c, n),
                (f, g, h),
                "a {a} b {b} c {c} n {n}"
            );
            let narrow = (f as i64, g as i64, h as i64);
            assert_eq!(
                sums::<i64>(a, b, c, n),
                narrow,
                "i64: a {a} b {b} c {c} n {n}"
            );
        }
    }

    #[test]
    fn the_64_bit_sums_agree_with_the_128_bit_ones_up_to_their_bound() {
        let mut x = 0x2545_f491_4f6c_dd1du64;
        let mut next = || {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            x
        };
        let edge = (1u32 << 19) - 1;
        let mut cases: heapless::Vec<(u32, u32, u32), 1100> = heapless::Vec::new();
        for r in [1, 2, 3, 1000, edge / 3, edge / 2 + 1, edge - 2, edge - 1] {
            for tau in [2, edge / 2, edge] {
                let _ = cases.push((edge, r, tau));
            }
        }
        while !cases.is_full() {
            let n = 2 + (next() % u64::from(edge - 1)) as u32;
            let (r, tau) = (
                (next() % u64::from(n)) as u32,
                2 + (next() % u64::from(n - 1)) as u32,
            );
            let _ = cases.push((n, r, tau));
        }
        for (n, r, tau) in cases {
            let args = (
                u64::from(r),
                u64::from(n / 2),
                u64::from(n),
                u64::from(tau - 1),
            );
            let (f, g, h) = sums::<i128>(args.0, args.1, args.2, args.3);
            let wide = i128::from(tau - 1) * f - g;
            assert!(h < 1 << 61 && g < 1 << 61, "r {r}: within 64 bits");
            // (A debug build panics on an overflow of the 64-bit path's own steps.)
            assert_eq!(carried(r, n / 2, n, tau), wide, "n {n} r {r} tau {tau}");
        }
    }

    #[test]
    fn the_carried_distance_equals_the_bresenham_counters_run_tick_by_tick() {
        for n in [1u32, 2, 3, 7, 100, 2_500, 40_001] {
            for r in [0, 1, n / 3, n / 2, n.saturating_sub(1)] {
                let e = n / 2;
                // Tick by tick as the engine runs it: x += v; v += a; a gains one on a wrap.
                let (mut x, mut v, mut a, mut err) = (0i128, 0i128, 0i128, e);
                for _ in 0..n {
                    x += v;
                    v += a;
                    err += r;
                    if err >= n {
                        a += 1;
                        err -= n;
                    }
                }
                assert_eq!(carried(r, e, n, n), x, "r {r} n {n}");
            }
        }
    }
}
