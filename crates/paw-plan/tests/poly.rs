//! Cubic and quintic segments: boundary conditions, large start times, the seed's matrix form.

use paw_plan::{Cubic, PlanError, Quintic, Trajectory};

fn close(a: f64, b: f64, scale: f64) -> bool {
    (a - b).abs() <= 1e-9 * scale.max(1.0)
}

#[test]
fn a_cubic_meets_position_and_velocity_at_both_ends() {
    let c = Cubic::new(1.0, 3.0, 10.0, -4.0, 2.0, 5.0).unwrap();
    let (s0, s1) = (c.at(1.0), c.at(3.0));
    assert!(close(s0.q, 10.0, 10.0) && close(s0.qd, 2.0, 10.0));
    assert!(close(s1.q, -4.0, 10.0) && close(s1.qd, 5.0, 10.0));
}

#[test]
fn a_cubic_stays_exact_at_a_start_time_of_a_million_seconds() {
    let t0 = 1.0e6;
    let c = Cubic::new(t0, t0 + 0.01, 0.0, 1.0, 0.0, 0.0).unwrap();
    assert!(close(c.at(t0 + 0.01).q, 1.0, 1.0));
    assert!(close(c.at(t0 + 0.005).q, 0.5, 1.0));
}

#[test]
fn the_global_coefficients_are_the_seeds_four_by_four_solution() {
    // Solving the seed's matrix M a = b means the global polynomial meets every row of b.
    let (t0, t1) = (2.0_f64, 3.5_f64);
    let c = Cubic::new(t0, t1, 1.0, 4.0, -1.0, 0.5).unwrap();
    let a = c.global_coefficients();
    let q = |t: f64| a[0] + a[1] * t + a[2] * t * t + a[3] * t * t * t;
    let qd = |t: f64| a[1] + 2.0 * a[2] * t + 3.0 * a[3] * t * t;
    assert!(close(q(t0), 1.0, 100.0) && close(q(t1), 4.0, 100.0));
    assert!(close(qd(t0), -1.0, 100.0) && close(qd(t1), 0.5, 100.0));
}

#[test]
fn a_cubic_with_zero_or_negative_duration_is_an_error() {
    assert!(matches!(
        Cubic::new(1.0, 1.0, 0.0, 1.0, 0.0, 0.0),
        Err(PlanError::NotPositive { .. })
    ));
    assert!(matches!(
        Cubic::new(2.0, 1.0, 0.0, 1.0, 0.0, 0.0),
        Err(PlanError::NotPositive { .. })
    ));
    assert_eq!(
        Cubic::new(0.0, 1.0, 0.0, 1.0, f64::NAN, 0.0),
        Err(PlanError::NonFinite { what: "v0" })
    );
}

#[test]
fn a_quintic_meets_position_velocity_and_acceleration_at_both_ends() {
    let q = Quintic::new(0.5, 2.0, (1.0, -2.0, 3.0), (7.0, 0.5, -1.0)).unwrap();
    let (s0, s1) = (q.at(0.5), q.at(2.0));
    assert!(close(s0.q, 1.0, 10.0) && close(s0.qd, -2.0, 10.0) && close(s0.qdd, 3.0, 10.0));
    assert!(close(s1.q, 7.0, 10.0) && close(s1.qd, 0.5, 10.0) && close(s1.qdd, -1.0, 10.0));
}

#[test]
fn the_quintic_global_coefficients_reproduce_the_local_polynomial() {
    let q = Quintic::new(3.0, 4.0, (0.0, 0.0, 0.0), (1.0, 0.0, 0.0)).unwrap();
    let g = q.global_coefficients();
    for t in [3.0_f64, 3.25, 3.5, 4.0] {
        let v: f64 = g
            .iter()
            .enumerate()
            .map(|(k, c)| c * t.powi(k as i32))
            .sum();
        assert!((v - q.at(t).q).abs() < 1e-7);
    }
}

#[test]
fn a_rest_to_rest_quintic_has_the_textbook_jerk_at_its_ends() {
    // q = 10τ³ − 15τ⁴ + 6τ⁵ on [0, 1]: jerk 60 at both ends, 0 velocity and acceleration.
    let q = Quintic::new(0.0, 1.0, (0.0, 0.0, 0.0), (1.0, 0.0, 0.0)).unwrap();
    assert!(close(q.at(0.0).jerk, 60.0, 60.0));
    assert!(close(q.at(1.0).jerk, 60.0, 60.0));
    assert!(close(q.at(0.5).q, 0.5, 1.0));
}

#[test]
fn a_trajectory_holds_its_end_points_outside_its_interval() {
    let c = Cubic::new(0.0, 1.0, 0.0, 1.0, 0.0, 0.0).unwrap();
    assert_eq!(c.at(-5.0).q, 0.0);
    assert_eq!(c.at(9.0).q, 1.0);
    assert_eq!(c.at(f64::NAN).q, 0.0);
}
