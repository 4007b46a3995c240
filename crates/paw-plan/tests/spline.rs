//! Keypoint splines, the sampler and the via-point streamer.

use paw_plan::{
    Cubic, JointSpline, KeypointSpline, PlanError, Sampler, SplineKind, Trajectory, ViaStreamer,
    DEFAULT_RATE_HZ,
};

const T: [f64; 5] = [0.0, 1.1, 2.1, 3.1, 4.1];
const Q: [f64; 5] = [10.0, 20.0, 15.0, 40.0, 30.0];
const V: [f64; 5] = [0.0, 5.0, -2.0, 3.0, 0.0];

#[test]
fn a_hermite_spline_hits_every_keypoint_position_and_velocity() {
    let s = KeypointSpline::<f64, 8>::new(SplineKind::Hermite, &T, &Q, &V).unwrap();
    for i in 0..5 {
        let st = s.at(T[i]);
        assert!(
            (st.q - Q[i]).abs() < 1e-9 && (st.qd - V[i]).abs() < 1e-9,
            "keypoint {i}"
        );
    }
}

#[test]
fn a_c2_spline_has_continuous_acceleration_at_every_interior_keypoint() {
    let s = KeypointSpline::<f64, 8>::new(SplineKind::C2, &T, &Q, &V).unwrap();
    let seg = s.segments();
    for i in 1..4 {
        let left = seg[i - 1].eval(T[i]);
        let right = seg[i].eval(T[i]);
        assert!((left.q - right.q).abs() < 1e-9);
        assert!((left.qd - right.qd).abs() < 1e-9);
        assert!((left.qdd - right.qdd).abs() < 1e-9, "knot {i}");
    }
    // Clamped end velocities are kept; interior ones were solved.
    assert!(s.at(0.0).qd.abs() < 1e-12 && s.at(4.1).qd.abs() < 1e-12);
}

#[test]
fn a_c2_spline_through_samples_of_a_cubic_is_that_cubic() {
    let f = Cubic::new(0.0, 4.0, 1.0, -3.0, 2.0, 0.5).unwrap();
    let times = [0.0, 0.7, 1.5, 2.0, 3.1, 4.0];
    let q: Vec<f64> = times.iter().map(|&t| f.at(t).q).collect();
    let v: Vec<f64> = times.iter().map(|&t| f.at(t).qd).collect();
    let s = KeypointSpline::<f64, 8>::new(SplineKind::C2, &times, &q, &v).unwrap();
    for k in 0..=40 {
        let t = f64::from(k) * 0.1;
        assert!((s.at(t).q - f.at(t).q).abs() < 1e-9);
        assert!((s.at(t).qdd - f.at(t).qdd).abs() < 1e-8);
    }
}

#[test]
fn spline_input_errors_name_the_problem() {
    type S = KeypointSpline<f64, 4>;
    assert_eq!(
        S::new(SplineKind::C2, &[0.0], &[1.0], &[0.0]).unwrap_err(),
        PlanError::TooFewKeypoints { given: 1 }
    );
    assert_eq!(
        S::new(SplineKind::C2, &T, &Q, &V).unwrap_err(),
        PlanError::TooManyKeypoints {
            given: 5,
            capacity: 4
        }
    );
    assert_eq!(
        S::new(SplineKind::Hermite, &[0.0, 1.0, 1.0], &[0.0; 3], &[0.0; 3]).unwrap_err(),
        PlanError::TimesNotIncreasing { index: 2 }
    );
    assert_eq!(
        S::new(SplineKind::Hermite, &[0.0, 1.0], &[0.0; 3], &[0.0; 2]).unwrap_err(),
        PlanError::LengthMismatch {
            what: "positions",
            given: 3,
            expected: 2
        }
    );
    assert_eq!(
        S::new(SplineKind::Hermite, &[0.0, f64::NAN], &[0.0; 2], &[0.0; 2]).unwrap_err(),
        PlanError::NonFinite {
            what: "keypoint time"
        }
    );
}

#[test]
fn a_joint_spline_has_the_seeds_a_kp_shape_four_by_segments_by_joints() {
    let q: Vec<[f64; 3]> = Q.iter().map(|&x| [x, -x, 2.0 * x]).collect();
    let v: Vec<[f64; 3]> = V.iter().map(|&x| [x, -x, 2.0 * x]).collect();
    let s = JointSpline::<f64, 3, 8>::new(SplineKind::Hermite, &T, &q, &v).unwrap();
    for j in 0..3 {
        assert_eq!(s.joint(j).unwrap().segments().len(), 4);
    }
    let at = s.at(2.1);
    assert!((at[1].q + 15.0).abs() < 1e-9 && (at[2].q - 30.0).abs() < 1e-9);
    assert!(s.joint(3).is_none());
}

#[test]
fn the_sampler_runs_at_300_hz_and_ends_exactly_at_the_end_time() {
    let s = KeypointSpline::<f64, 8>::new(SplineKind::Hermite, &T, &Q, &V).unwrap();
    let samples: Vec<_> = Sampler::new(&s, DEFAULT_RATE_HZ).unwrap().collect();
    // 4.1 s at 300 Hz: t = k/300 for k = 0..=1229 (1229/300 < 4.1), then 4.1 itself.
    assert_eq!(samples.len(), 1231);
    assert_eq!(samples[0].0, 0.0);
    assert_eq!(samples.last().unwrap().0, 4.1);
    assert!((samples[600].0 - 2.0).abs() < 1e-15);
    assert!((samples.last().unwrap().1.q - 30.0).abs() < 1e-9);
}

#[test]
fn the_sampler_does_not_repeat_an_end_time_that_falls_on_the_grid() {
    let c = Cubic::new(0.0, 2.0, 0.0, 1.0, 0.0, 0.0).unwrap();
    let times: Vec<f64> = Sampler::new(&c, 300.0).unwrap().map(|(t, _)| t).collect();
    assert_eq!(times.len(), 601);
    assert_eq!(*times.last().unwrap(), 2.0);
    assert!(times.windows(2).all(|w| w[1] > w[0]));
}

#[test]
fn a_sampler_with_a_zero_or_nan_rate_is_an_error() {
    let c = Cubic::new(0.0, 2.0, 0.0, 1.0, 0.0, 0.0).unwrap();
    assert!(Sampler::new(&c, 0.0).is_err());
    assert!(Sampler::new(&c, f64::NAN).is_err());
}

#[test]
fn the_via_streamer_reaches_each_point_within_t_nav_and_stays_continuous() {
    let mut via = ViaStreamer::<f64, 2>::new(0.0, [0.0, 0.0]).unwrap();
    let t_nav = 0.1;
    let mut now = 0.0;
    let targets = [[1.0, 0.5], [2.0, 0.0], [2.5, -1.0], [2.5, -1.0]];
    for (k, target) in targets.iter().enumerate() {
        let before = via.sample(now);
        via.push(now, *target, [0.0, 0.0], t_nav).unwrap();
        let after = via.sample(now);
        for j in 0..2 {
            assert!(
                (before[j].q - after[j].q).abs() < 1e-12,
                "position jump at point {k}"
            );
            assert!(
                (before[j].qd - after[j].qd).abs() < 1e-9,
                "velocity jump at point {k}"
            );
        }
        // Interrupt the segment before it ends, except the last one.
        let arrive = via.sample(now + t_nav - 1e-12);
        if k == targets.len() - 1 {
            assert!((arrive[0].q - target[0]).abs() < 1e-9);
        }
        now += 0.6 * t_nav;
    }
    let rest = via.sample(10.0);
    assert_eq!((rest[0].q, rest[0].qd, rest[1].q), (2.5, 0.0, -1.0));
}

#[test]
fn a_bad_via_point_changes_nothing() {
    let mut via = ViaStreamer::<f64, 2>::new(0.0, [1.0, 2.0]).unwrap();
    assert!(via.push(0.0, [f64::NAN, 0.0], [0.0; 2], 0.1).is_err());
    assert!(via.push(0.0, [3.0, 0.0], [0.0; 2], 0.0).is_err());
    assert_eq!(via.sample(1.0)[0].q, 1.0);
    assert_eq!(via.sample(1.0)[1].q, 2.0);
}
