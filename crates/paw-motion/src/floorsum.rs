//! Sums of floors of a line, `Σ ⌊(a·i + b)/c⌋` and their weighted and squared kin, in
//! O(log) steps — what the jerk's remainder adds to a phase's distance (the increment's change
//! gains one unit at the ticks a Bresenham counter wraps; see [`crate::segment::Coef`]).
//!
//! The recursion is the Euclid-like one: the coefficients are first reduced below `c`, then
//! the roles of the two axes of the lattice under the line swap (counting points below the
//! line by columns or by rows), which takes `(a, c)` to `(c mod a, a)` as Euclid's algorithm
//! does.

/// `(f, g, h)` for `i = 0 ..= n`: `f = Σ ⌊(a i + b)/c⌋`, `g = Σ i ⌊(a i + b)/c⌋`,
/// `h = Σ ⌊(a i + b)/c⌋²`. Needs `c > 0` and `n < 2³²`; exact while the sums fit `i128`
/// (they do for arguments below 2³²; every call below has `n` and `m − 1` below the phase's
/// ticks).
pub(crate) fn sums(a: u64, b: u64, c: u64, n: u64) -> (i128, i128, i128) {
    if c == 0 {
        return (0, 0, 0);
    }
    let (ac, bc) = (i128::from(a / c), i128::from(b / c));
    let nn = i128::from(n);
    // Σ i and Σ i² = n(n+1)(2n+1)/6 without a 128-bit division (a long routine on a
    // Cortex-M): Σ i = 3q + r, and r(2n+1) is then a multiple of 3.
    // (n ≤ u32::MAX here, so n(n+1) fits 64 bits.)
    let t = n * (n + 1) / 2;
    let s1 = i128::from(t);
    let s2 = i128::from(t / 3) * (2 * nn + 1) + i128::from((t % 3) * (2 * n + 1) / 3);
    if ac != 0 || bc != 0 {
        let (f, g, h) = sums(a % c, b % c, c, n);
        return (
            f + ac * s1 + bc * (nn + 1),
            g + ac * s2 + bc * s1,
            h + ac * ac * s2 + bc * bc * (nn + 1) + 2 * ac * bc * s1 + 2 * bc * f + 2 * ac * g,
        );
    }
    if a == 0 {
        return (0, 0, 0); // every term ⌊b/c⌋ = 0
    }
    // a, b < c: m = the largest value the floor takes; count by rows instead.
    // In 64 bits below 2³² (a < c, b < c): (c−1)(n+1) fits.
    let m = match a.checked_mul(n).and_then(|x| x.checked_add(b)) {
        Some(x) => x / c,
        None => ((u128::from(a) * u128::from(n) + u128::from(b)) / u128::from(c)) as u64,
    };
    if m == 0 {
        return (0, 0, 0);
    }
    let (f1, g1, h1) = sums(c, c - b - 1, a, m - 1);
    let mm = i128::from(m);
    let f = nn * mm - f1;
    let g = (mm * nn * (nn + 1) - h1 - f1) >> 1; // even: the rows' count twice
    let h = nn * mm * (mm + 1) - 2 * g1 - 2 * f1 - f;
    (f, g, h)
}

/// `Σ_{s<τ} (τ−1−s)·⌊(s·r + e)/n⌋`: the distance (in units of the increment) that a change
/// of increment gaining one unit whenever `e + s·r` passes a multiple of `n` adds over the
/// first `τ` ticks, `r < n`, `e < n`.
pub(crate) fn carried(r: u32, e: u32, n: u32, tau: u32) -> i128 {
    if tau < 2 || r == 0 || n == 0 {
        return 0;
    }
    let (f, g, _) = sums(u64::from(r), u64::from(e), u64::from(n), u64::from(tau - 1));
    i128::from(tau - 1) * f - g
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
            assert_eq!(
                sums(a, b, c, n),
                brute(a, b, c, n),
                "a {a} b {b} c {c} n {n}"
            );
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
