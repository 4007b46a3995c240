//! The building block of every S-curve: a velocity change in at most three constant-jerk
//! phases, the acceleration going from `a0` to a peak (or a valley) and on to `a1`, held at
//! the acceleration limit where the peak would pass it.

use crate::real::Real;

/// Three phases `(duration, jerk)`: ramp, hold, ramp.
pub(crate) type Three<T> = [(T, T); 3];

/// A tolerance for durations that are zero in exact arithmetic: 64 ulps of `scale`.
pub(crate) fn tol<T: Real>(scale: T) -> T {
    T::lit(64.0) * T::epsilon() * scale.abs().max(T::min_positive_value())
}

/// The velocity change from `(v0, a0)` to `(v1, a1)` whose acceleration rises to a peak
/// (`sigma` = +1: jerk +J, 0, −J) or falls to a valley (`sigma` = −1: −J, 0, +J), under
/// |q̈| ≤ `a`, jerk `j`; `None` when that shape cannot make the change.
///
/// With peak `p` and hold `h` the velocity gained is `(2p² − a0² − a1²)/(2J) + p·h`: without a
/// hold, `p = √(J·Δv + (a0² + a1²)/2)`; where that passes `a`, `p = a` and the hold makes up
/// the rest.
pub(crate) fn shaped<T: Real>(
    (v0, a0): (T, T),
    (v1, a1): (T, T),
    a: T,
    j: T,
    sigma: T,
) -> Option<Three<T>> {
    let (a0, a1, dv) = (a0 * sigma, a1 * sigma, (v1 - v0) * sigma);
    let two = T::lit(2.0);
    let k = j * dv + (a0 * a0 + a1 * a1) / two;
    // A change of zero computed as an ulp below it (a brake that ended on V) is zero.
    let k = if k < T::zero() && k >= -tol(j * (v0.abs() + v1.abs()) + a0 * a0 + a1 * a1) {
        T::zero()
    } else {
        k
    };
    if !(k >= T::zero()) {
        return None;
    }
    let (mut p, mut hold) = (k.sqrt(), T::zero());
    if p > a {
        p = a;
        hold = ((dv - (two * a * a - a0 * a0 - a1 * a1) / (two * j)) / a).max(T::zero());
    }
    let slack = tol(a.max(a0.abs()).max(a1.abs())) / j;
    let (up, down) = ((p - a0) / j, (p - a1) / j);
    if up < -slack || down < -slack || !(hold.is_finite()) {
        return None;
    }
    let sj = sigma * j;
    Some([
        (up.max(T::zero()), sj),
        (hold, T::zero()),
        (down.max(T::zero()), -sj),
    ])
}

/// The time-optimal velocity change: the faster of the peak and the valley shapes.
pub(crate) fn fastest<T: Real>(from: (T, T), to: (T, T), a: T, j: T) -> Option<Three<T>> {
    let up = shaped(from, to, a, j, T::one());
    let down = shaped(from, to, a, j, -T::one());
    match (up, down) {
        (Some(u), Some(d)) => Some(if total(&u) <= total(&d) { u } else { d }),
        (u, d) => u.or(d),
    }
}

/// The summed duration of phases.
pub(crate) fn total<T: Real>(phases: &[(T, T)]) -> T {
    phases.iter().fold(T::zero(), |s, p| s + p.0)
}
