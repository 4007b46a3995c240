//! The rest-to-rest S-curve: boundary states, every limit everywhere, continuity, the duration
//! each limit alone bounds from below and reaches when the others are out of the way.

use paw_plan::{PlanError, SCurve, State, Trajectory};
use proptest::prelude::*;

fn close(a: f64, b: f64, scale: f64) -> bool {
    (a - b).abs() <= 1e-9 * scale.max(1.0)
}

/// Samples densely and at every phase boundary (each side of it).
fn times(p: &SCurve<f64>) -> Vec<f64> {
    let end = p.end_time();
    let mut ts: Vec<f64> = (0..=4000).map(|k| end * f64::from(k) / 4000.0).collect();
    for b in p.boundaries() {
        ts.extend([b, (b - 1e-9).max(0.0), (b + 1e-9).min(end)]);
    }
    ts
}

proptest! {
    #[test]
    fn rest_to_rest_profiles_meet_their_ends_and_every_limit_everywhere(
        q0 in -500.0f64..500.0, d in -800.0f64..800.0,
        v in 0.5f64..400.0, a in 0.5f64..5000.0, j in 1.0f64..2e5,
    ) {
        let qf = q0 + d;
        let p = SCurve::rest_to_rest(q0, qf, v, a, j).unwrap();
        let scale = q0.abs().max(qf.abs());
        let s0 = p.at(0.0);
        prop_assert_eq!((s0.q, s0.qd, s0.qdd), (q0, 0.0, 0.0));
        prop_assert_eq!(p.at(p.end_time()), State::rest(qf));
        // The phases themselves arrive there (not only the stored end state).
        // δ before the end, the last phase (jerk j towards rest) leaves at most j·δ of q̈.
        let delta = p.end_time() * 1e-12;
        let before = p.at(p.end_time() - delta);
        prop_assert!(close(before.q, qf, scale), "{} vs {}", before.q, qf);
        // (Plus what rounding the time by an ulp of the end time changes.)
        let dt = delta + 4.0 * f64::EPSILON * p.end_time();
        prop_assert!(before.qdd.abs() <= j * dt + 1e-9 * a, "{before:?}");
        prop_assert!(before.qd.abs() <= j * dt * dt + a * dt + 1e-9 * v, "{before:?}");
        for dt in p.durations() {
            prop_assert!(dt >= 0.0);
        }
        for t in times(&p) {
            let s = p.at(t);
            prop_assert!(s.qd.abs() <= v * (1.0 + 1e-9), "v {} at {}", s.qd, t);
            prop_assert!(s.qdd.abs() <= a * (1.0 + 1e-9), "a {} at {}", s.qdd, t);
            prop_assert!(s.jerk.abs() <= j * (1.0 + 1e-12), "j {} at {}", s.jerk, t);
            prop_assert!(s.qd * d.signum() >= -1e-9 * v, "never backwards");
        }
        // Continuity: each side of every boundary within what one nanosecond changes.
        for b in p.boundaries() {
            let (l, r) = (p.at((b - 1e-9).max(0.0)), p.at(b));
            prop_assert!((l.q - r.q).abs() <= 1e-9 * v + 1e-9 * scale);
            prop_assert!((l.qd - r.qd).abs() <= 1e-9 * a + 1e-9 * v);
            prop_assert!((l.qdd - r.qdd).abs() <= 1e-9 * j + 1e-9 * a);
        }
        // No limit alone allows less time.
        let dd = d.abs();
        let bound = (dd / v).max(2.0 * (dd / a).sqrt()).max((32.0 * dd / j).cbrt());
        prop_assert!(p.end_time() >= bound * (1.0 - 1e-9), "{} < {}", p.end_time(), bound);
    }
}

#[test]
fn each_limit_alone_sets_the_duration_when_the_others_are_far_away() {
    let d = 10.0;
    let big = 1e9;
    // Velocity only: d / v.
    let p = SCurve::<f64>::rest_to_rest(0.0, d, 2.0, big, big * big).unwrap();
    assert!((p.end_time() - 5.0).abs() < 1e-3, "{}", p.end_time());
    // Acceleration only: 2 √(d / a).
    let p = SCurve::<f64>::rest_to_rest(0.0, d, big, 10.0, big).unwrap();
    assert!((p.end_time() - 2.0).abs() < 1e-3, "{}", p.end_time());
    // Jerk only: (32 d / j)^(1/3).
    let p = SCurve::<f64>::rest_to_rest(0.0, d, big, big, 40.0).unwrap();
    assert!((p.end_time() - 2.0).abs() < 1e-6, "{}", p.end_time());
    // A textbook case with all three: v 1, a 1, j 1 over 10 → 1 + 1 s jerk/accel phases…
    // accel phase 2 s (tj 1, ta 0), distance of both ramps 2, cruise 8 s: 12 s.
    let p = SCurve::<f64>::rest_to_rest(0.0, 10.0, 1.0, 1.0, 1.0).unwrap();
    assert!((p.end_time() - 12.0).abs() < 1e-12, "{}", p.end_time());
    assert_eq!(p.durations(), [1.0, 0.0, 1.0, 8.0, 1.0, 0.0, 1.0]);
}

#[test]
fn an_f32_profile_meets_its_target() {
    let p = SCurve::<f32>::rest_to_rest(1.0, -3.0, 2.0, 4.0, 20.0).unwrap();
    assert_eq!(p.at(p.end_time()).q, -3.0);
    assert!(p.end_time() > 2.0);
}

#[test]
fn bad_limits_and_ends_are_typed_errors() {
    for (what, r) in [
        ("velocity", SCurve::rest_to_rest(0.0, 1.0, 0.0, 1.0, 1.0)),
        ("accel", SCurve::rest_to_rest(0.0, 1.0, 1.0, -1.0, 1.0)),
        ("jerk", SCurve::rest_to_rest(0.0, 1.0, 1.0, 1.0, f64::NAN)),
        (
            "target",
            SCurve::rest_to_rest(0.0, f64::INFINITY, 1.0, 1.0, 1.0),
        ),
    ] {
        let e = r.unwrap_err();
        assert!(
            matches!(e, PlanError::NotPositive { what: w, .. } | PlanError::NonFinite { what: w } if w == what),
            "{what}: {e:?}"
        );
    }
    let p = SCurve::<f64>::rest_to_rest(3.0, 3.0, 1.0, 1.0, 1.0).unwrap();
    assert_eq!(p.end_time(), 0.0);
}

proptest! {
    #[test]
    fn degrees_of_freedom_end_together_each_within_its_own_limits(
        q0 in prop::array::uniform3(-100.0f64..100.0), d in prop::array::uniform3(-300.0f64..300.0),
        v in prop::array::uniform3(1.0f64..300.0), a in prop::array::uniform3(1.0f64..3000.0),
        j in prop::array::uniform3(10.0f64..1e5),
    ) {
        let qf: [f64; 3] = core::array::from_fn(|k| q0[k] + d[k]);
        let s = paw_plan::SCurves::rest_to_rest(q0, qf, v, a, j).unwrap();
        let slowest = (0..3)
            .map(|k| SCurve::rest_to_rest(q0[k], qf[k], v[k], a[k], j[k]).unwrap().end_time())
            .fold(0.0, f64::max);
        prop_assert_eq!(s.end_time(), slowest);
        for k in 0..3 {
            let p = s.dof(k).unwrap();
            if d[k] != 0.0 {
                let gap = (p.end_time() - slowest).abs();
                prop_assert!(gap <= 1e-9 * slowest, "dof {} ends {} from {}", k, gap, slowest);
            }
            let end = s.at(s.end_time())[k];
            prop_assert_eq!((end.q, end.qd, end.qdd), (qf[k], 0.0, 0.0));
            for i in 0..=2000 {
                let st = s.at(slowest * f64::from(i) / 2000.0)[k];
                prop_assert!(st.qd.abs() <= v[k] * (1.0 + 1e-9));
                prop_assert!(st.qdd.abs() <= a[k] * (1.0 + 1e-9));
                prop_assert!(st.jerk.abs() <= j[k] * (1.0 + 1e-12));
            }
        }
    }
}

#[test]
fn a_duration_below_the_fastest_is_refused() {
    let fastest = SCurve::<f64>::rest_to_rest(0.0, 10.0, 1.0, 1.0, 1.0).unwrap();
    assert_eq!(fastest.end_time(), 12.0);
    let e = SCurve::<f64>::rest_to_rest_in(0.0, 10.0, (1.0, 1.0, 1.0), 11.0).unwrap_err();
    assert!(
        matches!(e, PlanError::DurationTooShort { min, .. } if min == 12.0),
        "{e:?}"
    );
    let slow = SCurve::<f64>::rest_to_rest_in(0.0, 10.0, (1.0, 1.0, 1.0), 20.0).unwrap();
    assert!((slow.end_time() - 20.0).abs() < 1e-9, "{}", slow.end_time());
}

proptest! {
    /// Against Biagiotti & Melchiorri's closed form ("Trajectory Planning for Automatic
    /// Machines and Robots", double-S from rest to rest), written independently of paw's.
    #[test]
    fn the_duration_matches_the_double_s_closed_form_where_it_needs_no_iteration(
        d in 0.01f64..500.0, v in 0.5f64..400.0, a in 0.5f64..5000.0, j in 1.0f64..2e5,
    ) {
        let p = SCurve::rest_to_rest(0.0, d, v, a, j).unwrap();
        // With V reached: Ta from V, cruise from what is left.
        let ta = if v * j < a * a { 2.0 * (v / j).sqrt() } else { a / j + v / a };
        let tv = d / v - ta;
        let want = if tv >= 0.0 {
            Some(2.0 * ta + tv)
        } else {
            // No cruise, A reached: Ta = (A²/J + √(A⁴/J² + 4AD)) / 2A, valid when Ta ≥ 2 Tj.
            let tj = a / j;
            let ta = (a * a / j + (a.powi(4) / (j * j) + 4.0 * a * d).sqrt()) / (2.0 * a);
            (ta >= 2.0 * tj).then_some(2.0 * ta)
        };
        if let Some(t) = want {
            prop_assert!((p.end_time() - t).abs() <= 1e-9 * t, "{} vs {}", p.end_time(), t);
        }
    }
}
