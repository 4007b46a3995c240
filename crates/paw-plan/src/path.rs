//! A coordinated move's path: its length, each axis' share of it, and the speed and acceleration
//! that keep every moving axis within its own limits (GRBL's rule). The host's lookahead (f64)
//! and the board (f32) plan with this one definition.

use crate::Real;

/// What a move's path allows, in the units of the limits given.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PathLimits<T, const N: usize> {
    /// Path length: the distance over the path axes, or |Δ| of the only moving axis when no
    /// path axis moves (an extruder-only move).
    pub length: T,
    /// Each axis' share of the path, |Δₖ| / length (0 for a move of no length).
    pub share: [T; N],
    /// The highest path speed: every moving axis k at most `max_speed[k]` (+∞ when none moves).
    pub speed: T,
    /// The highest path acceleration, likewise (+∞ when none moves).
    pub accel: T,
}

/// The path of a move by `delta` whose first `path_axes` axes make the path (X, Y, Z); the others
/// ride along unless they move alone. An axis' `max_speed[k]` along its own direction allows
/// `max_speed[k] / share[k]` along the path; the path gets the tightest of them, as does the
/// acceleration.
pub fn path_limits<T: Real, const N: usize>(
    delta: &[T; N],
    path_axes: usize,
    max_speed: &[T; N],
    max_accel: &[T; N],
) -> PathLimits<T, N> {
    let along = delta
        .iter()
        .take(path_axes)
        .fold(T::zero(), |s, d| s + *d * *d)
        .sqrt();
    let length = if along > T::zero() {
        along
    } else {
        delta.iter().fold(T::zero(), |m, d| m.max(d.abs()))
    };
    let share: [T; N] = core::array::from_fn(|k| {
        if length > T::zero() {
            delta[k].abs() / length
        } else {
            T::zero()
        }
    });
    let (mut speed, mut accel) = (T::infinity(), T::infinity());
    for k in (0..N).filter(|&k| share[k] > T::zero()) {
        speed = speed.min(max_speed[k] / share[k]);
        accel = accel.min(max_accel[k] / share[k]);
    }
    PathLimits {
        length,
        share,
        speed,
        accel,
    }
}

/// The acceleration of the lecture notes' ramp (docs/math.md): blends taking the fraction `p` of
/// the duration at cruise speed `v` over a path of `length`, `a = v²(1 − p)/(p · length)`.
pub fn ramp_accel<T: Real>(v: T, p: T, length: T) -> T {
    v * v * (T::one() - p) / (p * length)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_long_x_move_with_a_little_z_is_limited_by_each_axis_for_its_share() {
        // X 100 mm and Z 1 mm: Z's 10 mm/s and 100 mm/s² allow ~1000 and ~10 000 along the path.
        let l = path_limits(
            &[100.0f64, 0.0, 1.0, 0.0],
            3,
            &[200.0, 200.0, 10.0, 50.0],
            &[2000.0, 2000.0, 100.0, 1000.0],
        );
        assert!((l.length - 100.005).abs() < 1e-3);
        assert!((l.speed - 200.0 / (100.0 / l.length)).abs() < 1e-9);
        assert!((l.accel - 2000.0 / (100.0 / l.length)).abs() < 1e-9);
    }

    #[test]
    fn an_extruder_only_move_is_its_own_path_and_no_move_allows_anything() {
        let l = path_limits(&[0.0, 0.0, 0.0, -3.0f32], 3, &[1.0; 4], &[2.0; 4]);
        assert_eq!(
            (l.length, l.share[3], l.speed, l.accel),
            (3.0, 1.0, 1.0, 2.0)
        );
        let none = path_limits(&[0.0f64; 4], 3, &[1.0; 4], &[1.0; 4]);
        assert_eq!((none.length, none.speed), (0.0, f64::INFINITY));
    }
}
