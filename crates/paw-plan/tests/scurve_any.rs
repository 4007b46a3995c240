//! S-curves from any state to any state: the target met, every limit everywhere once a start
//! beyond them has been braked, continuity, synchronised degrees of freedom, typed errors.
//! (Time-optimality against Ruckig is tests/tests/ruckig.rs.)

use paw_plan::{JerkLimits, PlanError, SCurve, SCurves, State, Trajectory};
use proptest::prelude::*;

fn st(q: f64, qd: f64, qdd: f64) -> State<f64> {
    State {
        q,
        qd,
        qdd,
        jerk: 0.0,
    }
}

/// Checks `p` from `from` to `to`: the ends, |q̇| ≤ V, |q̈| ≤ A and |q⃛| ≤ J sampled densely
/// and at each side of every phase boundary after the brake, and continuity at every boundary.
fn check(
    p: &SCurve<f64>,
    from: State<f64>,
    to: State<f64>,
    l: JerkLimits<f64>,
) -> Result<(), TestCaseError> {
    let (v, a, j) = (l.velocity, l.accel, l.jerk);
    let end = p.end_time();
    // Positions round at the size of the farthest the profile goes (a brake from far beyond
    // the limits can overshoot by thousands), 1e-9 of it.
    let far = p
        .boundary_states()
        .iter()
        .fold(0.0f64, |m, s| m.max(s.q.abs()));
    let scale = from.q.abs().max(to.q.abs()).max(far).max(1.0);
    let s0 = p.at(0.0);
    prop_assert_eq!((s0.q, s0.qd, s0.qdd), (from.q, from.qd, from.qdd));
    // The phases arrive at the target (not only the stored end state): δ before the end.
    let delta = end * 1e-12 + 4.0 * f64::EPSILON * end;
    let before = p.at(end - delta);
    prop_assert!(
        (before.q - to.q).abs() <= 1e-9 * scale + v * delta * 2.0,
        "{before:?} vs {to:?}"
    );
    prop_assert!(
        (before.qd - to.qd).abs() <= 1e-9 * v + a * delta * 2.0,
        "{before:?} vs {to:?}"
    );
    prop_assert!(
        (before.qdd - to.qdd).abs() <= 1e-9 * a + j * delta * 2.0,
        "{before:?} vs {to:?}"
    );
    let braked = p.brake_durations().iter().sum::<f64>();
    let mut ts: Vec<f64> = (0..=3000).map(|k| end * f64::from(k) / 3000.0).collect();
    for b in p.boundaries() {
        ts.extend([b, (b - 1e-9).max(0.0), (b + 1e-9).min(end)]);
    }
    for t in ts {
        let s = p.at(t);
        prop_assert!(s.jerk.abs() <= j * (1.0 + 1e-12), "j {} at {}", s.jerk, t);
        if t >= braked {
            prop_assert!(
                s.qd.abs() <= v * (1.0 + 1e-9),
                "v {} at {} of {}",
                s.qd,
                t,
                end
            );
            prop_assert!(
                s.qdd.abs() <= a * (1.0 + 1e-9),
                "a {} at {} of {}",
                s.qdd,
                t,
                end
            );
        }
    }
    for b in p.boundaries() {
        let (l, r) = (p.at((b - 1e-9).max(0.0)), p.at(b));
        // What one nanosecond at the speeds there changes, plus rounding at their size.
        let (qq, vv, aa) = (scale.max(r.q.abs()), v.max(r.qd.abs()), a.max(r.qdd.abs()));
        prop_assert!(
            (l.q - r.q).abs() <= 2e-9 * vv + 1e-9 * qq,
            "q jumps at {}",
            b
        );
        prop_assert!(
            (l.qd - r.qd).abs() <= 2e-9 * aa + 1e-9 * vv,
            "q̇ jumps at {}",
            b
        );
        prop_assert!(
            (l.qdd - r.qdd).abs() <= 2e-9 * j + 1e-9 * aa,
            "q̈ jumps at {}",
            b
        );
    }
    Ok(())
}

/// A state within the limits that stays so (`ahead` = +1: ramping its acceleration to zero
/// keeps |q̇| ≤ V, a start needing no brake) or was so (`ahead` = −1: a target some profile
/// can arrive at). `v`, `a` in [−1, 1] pick within the allowed ranges.
fn inside(q: f64, v: f64, a: f64, l: &JerkLimits<f64>, ahead: f64) -> State<f64> {
    let (vm, j) = (l.velocity, l.jerk);
    let a = a * l.accel.min(0.99 * (2.0 * j * vm).sqrt());
    let shift = ahead * a * a.abs() / (2.0 * j);
    let (lo, hi) = ((-vm).max(-vm - shift), vm.min(vm - shift));
    st(q, lo + (hi - lo) * (v + 1.0) / 2.0, a)
}

/// A target some profile can arrive at.
fn target(q: f64, v: f64, a: f64, l: &JerkLimits<f64>) -> State<f64> {
    inside(q, v, a, l, -1.0)
}

proptest! {
    #[test]
    fn profiles_between_any_states_meet_the_target_and_every_limit_after_the_brake(
        q0 in -50.0f64..50.0, v0 in -1.5f64..1.5, a0 in -1.5f64..1.5,
        qf in -50.0f64..50.0, vf in -1.0f64..1.0, af in -1.0f64..1.0,
        v in 0.5f64..40.0, a in 0.5f64..500.0, j in 1.0f64..2e4,
    ) {
        let l = JerkLimits::new(v, a, j).unwrap();
        let (from, to) = (st(q0, v0 * v, a0 * a), target(qf, vf, af, &l));
        let p = SCurve::between(from, to, l).unwrap();
        check(&p, from, to, l)?;
        let braked = p.brake_durations().iter().sum::<f64>();
        if braked == 0.0 {
            // Without a brake no faster than the velocity limit alone allows.
            prop_assert!(p.end_time() >= (qf - q0).abs() / v * (1.0 - 1e-9));
        }
    }

    #[test]
    fn between_rest_states_is_the_closed_form_rest_to_rest_profile(
        q0 in -500.0f64..500.0, d in -800.0f64..800.0,
        v in 0.5f64..400.0, a in 0.5f64..5000.0, j in 1.0f64..2e5,
    ) {
        let l = JerkLimits::new(v, a, j).unwrap();
        let p = SCurve::between(State::rest(q0), State::rest(q0 + d), l).unwrap();
        let want = SCurve::rest_to_rest(q0, q0 + d, v, a, j).unwrap().end_time();
        prop_assert!((p.end_time() - want).abs() <= 1e-9 * want.max(1e-9), "{} vs {}", p.end_time(), want);
    }

    #[test]
    fn degrees_of_freedom_from_any_states_end_together_each_within_its_limits(
        q0 in prop::array::uniform3(-20.0f64..20.0), v0 in prop::array::uniform3(-1.0f64..1.0),
        a0 in prop::array::uniform3(-1.0f64..1.0), qf in prop::array::uniform3(-20.0f64..20.0),
        vf in prop::array::uniform3(-1.0f64..1.0), af in prop::array::uniform3(-1.0f64..1.0),
        v in prop::array::uniform3(0.5f64..20.0), a in prop::array::uniform3(0.5f64..200.0),
        j in prop::array::uniform3(1.0f64..5e3),
    ) {
        let l: [JerkLimits<f64>; 3] = core::array::from_fn(|k| JerkLimits::new(v[k], a[k], j[k]).unwrap());
        let from: [State<f64>; 3] = core::array::from_fn(|k| inside(q0[k], v0[k], a0[k], &l[k], 1.0));
        let to: [State<f64>; 3] = core::array::from_fn(|k| target(qf[k], vf[k], af[k], &l[k]));
        let s = SCurves::between(from, to, l).unwrap();
        let slowest = (0..3)
            .map(|k| SCurve::between(from[k], to[k], l[k]).unwrap().end_time())
            .fold(0.0, f64::max);
        prop_assert!(s.end_time() >= slowest * (1.0 - 1e-12));
        for k in 0..3 {
            let p = s.dof(k).unwrap();
            let gap = (p.end_time() - s.end_time()).abs();
            prop_assert!(gap <= 1e-9 * s.end_time(), "dof {} ends {} early", k, gap);
            check(p, from[k], to[k], l[k])?;
        }
    }
}

#[test]
fn a_start_beyond_the_limits_is_braked_first_and_the_rest_stays_within_them() {
    let l = JerkLimits::new(1.0, 2.0, 10.0).unwrap();
    // Faster than V, and accelerating harder than A, towards the target.
    let from = st(0.0, 1.8, 3.0);
    let p = SCurve::between(from, State::rest(5.0), l).unwrap();
    let brake: f64 = p.brake_durations().iter().sum();
    assert!(brake > 0.0, "a brake pre-phase: {:?}", p.brake_durations());
    let after = p.at(brake);
    assert!(
        (after.qd - 1.0).abs() < 1e-9 && after.qdd.abs() < 1e-9,
        "{after:?}"
    );
    assert!(p.at(p.end_time()) == State::rest(5.0));
    // Only the acceleration beyond its limit: one ramp back to it.
    let p = SCurve::between(st(0.0, 0.0, -3.0), State::rest(5.0), l).unwrap();
    let d = p.brake_durations();
    assert!(
        (d[0] - 0.1).abs() < 1e-12 && d[1] == 0.0 && d[2] == 0.0,
        "{d:?}"
    );
}

#[test]
fn a_stretched_profile_from_moving_states_takes_exactly_the_given_duration() {
    let l = JerkLimits::new(2.0, 3.0, 20.0).unwrap();
    let (from, to) = (st(0.0, 1.0, 0.5), st(6.0, -0.5, 0.0));
    let fastest = SCurve::between(from, to, l).unwrap().end_time();
    for factor in [1.01, 1.3, 2.0, 5.0] {
        let p = SCurve::between_in(from, to, l, fastest * factor)
            .unwrap()
            .unwrap();
        assert!((p.end_time() - fastest * factor).abs() <= 1e-9 * fastest * factor);
        assert!(p.end_time() <= fastest * factor);
        check(&p, from, to, l).unwrap();
    }
    let short = SCurve::between_in(from, to, l, fastest * 0.9).unwrap_err();
    assert!(
        matches!(short, PlanError::DurationTooShort { .. }),
        "{short:?}"
    );
}

#[test]
fn impossible_inputs_are_typed_errors() {
    let l = JerkLimits::new(1.0, 1.0, 1.0).unwrap();
    let nan = SCurve::between(st(f64::NAN, 0.0, 0.0), State::rest(1.0), l).unwrap_err();
    assert_eq!(nan, PlanError::NonFinite { what: "start" });
    let inf = SCurve::between(State::rest(0.0), st(0.0, f64::INFINITY, 0.0), l).unwrap_err();
    assert_eq!(inf, PlanError::NonFinite { what: "target" });
    for (what, got) in [
        ("velocity", JerkLimits::new(0.0, 1.0, 1.0)),
        ("accel", JerkLimits::new(1.0, -1.0, 1.0)),
        ("jerk", JerkLimits::new(1.0, 1.0, f64::NAN)),
    ] {
        let e = got.unwrap_err();
        assert!(
            matches!(e, PlanError::NotPositive { what: w, .. } | PlanError::NonFinite { what: w } if w == what),
            "{e:?}"
        );
    }
    // Limits built without `new` are checked too.
    let zero = JerkLimits {
        velocity: 1.0,
        accel: 0.0,
        jerk: 1.0,
    };
    assert!(matches!(
        SCurve::between(State::rest(0.0), State::rest(1.0), zero),
        Err(PlanError::NotPositive { what: "accel", .. })
    ));
    let fast = SCurve::between(State::rest(0.0), st(1.0, 2.0, 0.0), l).unwrap_err();
    assert!(
        matches!(
            fast,
            PlanError::OutsideLimits {
                what: "target velocity",
                ..
            }
        ),
        "{fast:?}"
    );
    let hard = SCurve::between(State::rest(0.0), st(1.0, 0.0, 1.5), l).unwrap_err();
    assert!(matches!(
        hard,
        PlanError::OutsideLimits {
            what: "target acceleration",
            ..
        }
    ));
    // At V with a deceleration: a moment before it was faster than V.
    let late = SCurve::between(State::rest(0.0), st(1.0, 1.0, -0.5), l).unwrap_err();
    assert!(
        matches!(
            late,
            PlanError::OutsideLimits {
                what: "target velocity before its acceleration",
                ..
            }
        ),
        "{late:?}"
    );
}

#[test]
fn the_f32_solver_gives_the_f64_profile_to_single_precision() {
    let (from, to) = (st(0.0, 0.4, 0.2), st(3.0, -0.3, 0.1));
    let p64 = SCurve::between(from, to, JerkLimits::new(1.0, 2.0, 8.0).unwrap()).unwrap();
    let s = |x: State<f64>| State {
        q: x.q as f32,
        qd: x.qd as f32,
        qdd: x.qdd as f32,
        jerk: 0.0,
    };
    let p32 = SCurve::between(s(from), s(to), JerkLimits::new(1.0f32, 2.0, 8.0).unwrap()).unwrap();
    let (t32, t64) = (f64::from(p32.end_time()), p64.end_time());
    assert!((t32 - t64).abs() <= 1e-5 * t64, "{t32} vs {t64}");
    for k in 0..=100 {
        let t = t64 * f64::from(k) / 100.0;
        let (a, b) = (p32.at(t as f32), p64.at(t));
        assert!(
            (f64::from(a.q) - b.q).abs() < 1e-4,
            "q at {t}: {} vs {}",
            a.q,
            b.q
        );
    }
}

proptest! {
    #[test]
    fn the_path_profile_is_the_time_optimal_one_between_its_speeds(
        d in 0.01f64..500.0, fe in 0.0f64..=1.0, fx in 0.0f64..=1.0,
        v in 0.5f64..400.0, a in 0.5f64..5000.0, j in 1.0f64..2e5,
    ) {
        let l = JerkLimits::new(v, a, j).unwrap();
        let ve = fe * v.min(paw_plan::reach(0.0, d, a, j));
        // An exit the distance reaches from the entry, and the entry from the exit.
        let vx = (fx * v).min(paw_plan::reach(ve, d, a, j) * (1.0 - 1e-9));
        prop_assume!(paw_plan::reach(vx, d, a, j) >= ve * (1.0 + 1e-9));
        let p = SCurve::along(d, ve, vx, l).unwrap();
        let best = SCurve::between(st(0.0, ve, 0.0), st(d, vx, 0.0), l).unwrap();
        // Never slower than the general solver (to the rounding of a speed change over a tiny
        // distance at a tiny jerk); faster only by what its roots' rounding
        // leaves where the exit is at the very edge of the reach (a change with no room).
        prop_assert!(p.end_time() <= best.end_time() * (1.0 + 1e-8),
            "{} against {}", p.end_time(), best.end_time());
        prop_assert!(p.end_time() >= best.end_time() * (1.0 - 1e-7),
            "{} against {}", p.end_time(), best.end_time());
        check(&p, st(0.0, ve, 0.0), st(d, vx, 0.0), l)?;
    }

    #[test]
    fn a_path_profile_entered_above_its_limit_slows_to_it_at_the_limits_as_the_braked_solver_does(
        d in 0.01f64..500.0, over in 1.0001f64..3.0, fx in 0.0f64..=1.0,
        v in 0.5f64..400.0, a in 0.5f64..5000.0, j in 1.0f64..2e5,
    ) {
        let l = JerkLimits::new(v, a, j).unwrap();
        let (ve, vx) = (v * over, fx * v);
        // The distance of the fastest change between two speeds at rest acceleration: the
        // acceleration pulse is symmetric, so it runs at their mean speed.
        let change = |v0: f64, v1: f64| {
            let dv = (v1 - v0).abs();
            let t = if dv * j >= a * a { dv / a + a / j } else { 2.0 * (dv / j).sqrt() };
            (v0 + v1) / 2.0 * t
        };
        let needs = change(ve, v) + change(v, vx);
        let Ok(p) = SCurve::along(d, ve, vx, l) else {
            prop_assert!(needs > d * (1.0 - 1e-9), "refused with room: {needs} of {d}");
            return Ok(());
        };
        prop_assert!(needs <= d * (1.0 + 1e-9), "{needs} in {d}");
        // The braked general solver slows to (V, 0) first, as fast as the limits allow: the
        // same time (the slowing is the fastest change, the rest the optimal profile from V).
        let best = SCurve::between(st(0.0, ve, 0.0), st(d, vx, 0.0), l).unwrap();
        prop_assert!((p.end_time() - best.end_time()).abs() <= 1e-7 * best.end_time(),
            "{} against {}", p.end_time(), best.end_time());
        let end = p.end_time();
        let slowed = p.boundaries()[7];
        let mut last = ve;
        for k in 0..=3000 {
            let t = end * f64::from(k) / 3000.0;
            let s = p.at(t);
            prop_assert!(s.jerk.abs() <= j * (1.0 + 1e-12) && s.qdd.abs() <= a * (1.0 + 1e-9));
            if t <= slowed {
                prop_assert!(s.qd <= last * (1.0 + 1e-12), "speeds up at {t} while slowing");
                last = s.qd;
            } else {
                prop_assert!(s.qd <= v * (1.0 + 1e-9) && s.qd >= -1e-9 * v, "v {} at {t}", s.qd);
            }
        }
        let e = p.at(end);
        prop_assert!((e.q - d).abs() <= 1e-9 * d.max(1.0) && (e.qd - vx).abs() <= 1e-9 * v);
    }

    #[test]
    fn reach_is_the_speed_whose_fastest_change_takes_exactly_the_distance(
        v0 in 0.0f64..300.0, d in 0.001f64..500.0, a in 0.5f64..5000.0, j in 1.0f64..2e5,
    ) {
        let v1 = paw_plan::reach(v0, d, a, j);
        // (A change within a millionth of the speed is rounding, not a profile.)
        prop_assume!(v1 - v0 >= 1e-6 * v0.max(1.0));
        // The fastest change v0 → v1 with q̈ = 0 at both ends covers d (time-reversed too).
        let l = JerkLimits::new(v1.max(v0) * 2.0 + 1.0, a, j).unwrap();
        let p = SCurve::along(d, v0, v1, l).unwrap();
        prop_assert!(p.durations()[3] <= 1e-9 * p.end_time(), "no cruise at the reach: {:?}", p.durations());
        prop_assert!((p.at(p.end_time()).q - d).abs() <= 1e-9 * d.max(1.0));
        let trap = (v0 * v0 + 2.0 * a * d).sqrt();
        prop_assert!(v1 <= trap * (1.0 + 1e-12), "a jerk limit never reaches further than the trapezoid");
    }
}
