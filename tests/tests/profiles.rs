//! The shared property suite: every profile type of paw-plan, one set of properties.
//!
//! Boundary conditions met to 1e-9 relative (f64); q and q̇ continuous at every phase boundary
//! and knot; q̈ continuous where C² is claimed; LSPB velocity never above V; the sampler ends
//! exactly at the end time; and no constructor or evaluation panics on arbitrary input.

use paw_plan::{
    Cubic, JerkLimits, KeypointSpline, Lspb, LspbSpec, Quintic, SCurve, Sampler, SplineKind, State,
    Trajectory, Trapezoid,
};
use proptest::prelude::*;

type Dyn<'a> = &'a dyn Trajectory<f64, Point = State<f64>>;

/// What a generated profile promises.
struct Promise {
    /// (t, q, q̇, optional q̈) the profile must pass through.
    points: Vec<(f64, f64, f64, Option<f64>)>,
    /// Interior phase boundaries and knots.
    boundaries: Vec<f64>,
    /// Whether q̈ is continuous.
    c2: bool,
    /// A velocity bound, if the profile promises one.
    vmax: Option<f64>,
}

fn tol(scale: f64) -> f64 {
    1e-9 * scale.abs().max(1.0)
}

fn check(traj: Dyn<'_>, p: &Promise) -> Result<(), TestCaseError> {
    let (t0, t1) = (traj.start_time(), traj.end_time());
    let qscale = p.points.iter().map(|x| x.1.abs()).fold(1.0, f64::max);
    let vscale = p.points.iter().map(|x| x.2.abs()).fold(1.0, f64::max);
    for &(t, q, qd, qdd) in &p.points {
        let s = traj.at(t);
        prop_assert!((s.q - q).abs() <= tol(qscale), "q({t}) = {} ≠ {q}", s.q);
        let vtol = tol(vscale.max(qscale / (t1 - t0).max(1e-300)));
        prop_assert!((s.qd - qd).abs() <= vtol, "q̇({t}) = {} ≠ {qd}", s.qd);
        if let Some(a) = qdd {
            let atol = tol(vtol / 1e-9 / (t1 - t0).max(1e-300) + a.abs());
            prop_assert!((s.qdd - a).abs() <= atol, "q̈({t}) = {} ≠ {a}", s.qdd);
        }
    }
    // Derivative bounds from a dense grid, for the continuity tolerances.
    // (Also at and around every boundary: a phase shorter than the grid's spacing is there.)
    let eps = 1e-7 * (t1 - t0);
    let grid: Vec<State<f64>> = (0..=4000)
        .map(|k| t0 + (t1 - t0) * f64::from(k) / 4000.0)
        .chain(p.boundaries.iter().flat_map(|&b| [b - eps, b, b + eps]))
        .map(|t| traj.at(t))
        .collect();
    let max = |f: fn(&State<f64>) -> f64| grid.iter().map(f).fold(0.0, f64::max) * 1.5;
    let (vm, am, jm) = (
        max(|s| s.qd.abs()),
        max(|s| s.qdd.abs()),
        max(|s| s.jerk.abs()),
    );
    if let Some(v) = p.vmax {
        prop_assert!(
            vm / 1.5 <= v * (1.0 + 1e-12),
            "velocity {} above V = {v}",
            vm / 1.5
        );
    }
    for &b in &p.boundaries {
        let (l, r) = (traj.at(b - eps), traj.at(b + eps));
        prop_assert!(
            (l.q - r.q).abs() <= 2.0 * eps * vm + tol(qscale),
            "q jumps at {b}"
        );
        prop_assert!(
            (l.qd - r.qd).abs() <= 2.0 * eps * am + tol(vm),
            "q̇ jumps at {b}"
        );
        if p.c2 {
            prop_assert!(
                (l.qdd - r.qdd).abs() <= 2.0 * eps * jm + tol(am),
                "q̈ jumps at {b}"
            );
        }
    }
    let rate = 300.0_f64.min(20_000.0 / (t1 - t0).max(1e-300));
    let samples: Vec<f64> = Sampler::new(traj, rate).unwrap().map(|s| s.0).collect();
    prop_assert_eq!(*samples.last().unwrap(), t1);
    prop_assert!(samples.windows(2).all(|w| w[1] > w[0]));
    Ok(())
}

fn pos() -> impl Strategy<Value = f64> {
    -1000.0..1000.0
}
fn vel() -> impl Strategy<Value = f64> {
    -100.0..100.0
}

fn lspb_case() -> impl Strategy<Value = (f64, f64, LspbSpec<f64>, u8)> {
    (pos(), pos(), 0.05..50.0, 0.01..=0.5, 0.001..1.0, 0u8..6).prop_map(
        |(q0, qf, x, p, u, which)| {
            let d = (qf - q0).abs();
            let spec = match which {
                0 => LspbSpec::DurationBlend {
                    duration: x,
                    blend: p,
                },
                1 => LspbSpec::VelocityBlend {
                    velocity: x,
                    blend: p,
                },
                2 => LspbSpec::DurationVelocity {
                    duration: x,
                    velocity: d / x * (1.0 + u),
                },
                3 => LspbSpec::VelocityAccel {
                    velocity: x,
                    accel: x * u * 10.0,
                },
                4 => LspbSpec::DurationAccel {
                    duration: x,
                    accel: 4.0 * d / (x * x) * (1.0 + u),
                },
                _ => LspbSpec::AccelBlend { accel: x, blend: p },
            };
            (q0, qf, spec, which)
        },
    )
}

fn keypoints() -> impl Strategy<Value = (Vec<f64>, Vec<f64>, Vec<f64>)> {
    (2usize..8).prop_flat_map(|m| {
        (
            prop::collection::vec(0.05..5.0, m),
            prop::collection::vec(pos(), m),
            prop::collection::vec(vel(), m),
        )
            .prop_map(|(gaps, q, v)| {
                let times = gaps
                    .iter()
                    .scan(-1.0, |t, g| {
                        *t += g;
                        Some(*t)
                    })
                    .collect();
                (times, q, v)
            })
    })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 200, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn a_cubic_keeps_its_promises(t0 in -100.0..100.0, h in 0.01..100.0,
                                  q0 in pos(), q1 in pos(), v0 in vel(), v1 in vel()) {
        let c = Cubic::new(t0, t0 + h, q0, q1, v0, v1).unwrap();
        check(&c, &Promise {
            points: vec![(t0, q0, v0, None), (t0 + h, q1, v1, None)],
            boundaries: vec![], c2: true, vmax: None,
        })?;
    }

    #[test]
    fn a_quintic_keeps_its_promises(t0 in -100.0..100.0, h in 0.05..100.0,
                                    s in (pos(), vel(), vel()), e in (pos(), vel(), vel())) {
        let c = Quintic::new(t0, t0 + h, s, e).unwrap();
        check(&c, &Promise {
            points: vec![(t0, s.0, s.1, Some(s.2)), (t0 + h, e.0, e.1, Some(e.2))],
            boundaries: vec![], c2: true, vmax: None,
        })?;
    }

    #[test]
    fn an_lspb_in_every_parametrisation_keeps_its_promises((q0, qf, spec, which) in lspb_case()) {
        let p = Lspb::new(q0, qf, spec).unwrap();
        let (tf, tb) = (p.duration(), p.blend_time());
        let vmax = match spec {
            LspbSpec::VelocityBlend { velocity, .. }
            | LspbSpec::DurationVelocity { velocity, .. }
            | LspbSpec::VelocityAccel { velocity, .. } => velocity,
            _ => p.velocity().abs(),
        };
        prop_assume!(tf > 1e-6 || q0 == qf);
        check(&p, &Promise {
            points: vec![(0.0, q0, 0.0, None), (tf, qf, 0.0, None), (tf / 2.0, (q0 + qf) / 2.0, p.velocity(), None)],
            boundaries: if tb > 0.0 { vec![tb, tf - tb] } else { vec![] },
            c2: false,
            vmax: Some(vmax),
        }).map_err(|e| TestCaseError::fail(format!("spec {which}: {e}")))?;
    }

    #[test]
    fn a_trapezoid_with_entry_and_exit_speeds_keeps_its_promises(
        d in 0.01..500.0f64, vmax in 1.0..200.0f64, a in 1.0..5000.0f64, fe in 0.0..=1.0f64, fx in 0.0..=1.0f64,
    ) {
        // Entry and exit speeds that the distance allows.
        let reach = (2.0 * a * d).sqrt();
        let ve = (fe * vmax).min(reach);
        let vx = (fx * vmax).min((ve * ve + 2.0 * a * d).sqrt()).min(vmax);
        let vx = if ve * ve - vx * vx > 2.0 * a * d { (ve * ve - 2.0 * a * d).sqrt() } else { vx };
        let p = Trapezoid::new(d, ve, vx, vmax, a).unwrap();
        let [t1, t2, _] = p.phase_times();
        let tf = p.end_time();
        check(&p, &Promise {
            points: vec![(0.0, 0.0, ve, None), (tf, d, vx, None)],
            boundaries: [t1, t1 + t2].into_iter().filter(|&b| b > 1e-9 && b < tf - 1e-9).collect(),
            c2: false,
            vmax: Some(vmax),
        })?;
    }

    #[test]
    fn a_rest_to_rest_s_curve_keeps_its_promises(
        q0 in pos(), d in -500.0..500.0f64, v in 1.0..200.0f64, a in 1.0..5000.0f64, j in 10.0..1e5f64,
    ) {
        let p = SCurve::rest_to_rest(q0, q0 + d, v, a, j).unwrap();
        let tf = p.end_time();
        let b = p.boundaries();
        check(&p, &Promise {
            points: vec![(0.0, q0, 0.0, Some(0.0)), (tf, q0 + d, 0.0, Some(0.0))],
            boundaries: b[1..b.len() - 1].iter().copied().filter(|&x| x > 1e-9 && x < tf - 1e-9).collect(),
            c2: true,
            vmax: Some(v),
        })?;
    }

    #[test]
    fn an_s_curve_between_moving_states_keeps_its_promises(
        q0 in pos(), qf in pos(), fv in (-1.0..1.0f64, -1.0..1.0f64), fa in (-1.0..1.0f64, -1.0..1.0f64),
        v in 1.0..200.0f64, a in 1.0..5000.0f64, j in 10.0..1e5f64,
    ) {
        // States within the limits that need no brake (start) and can be arrived at (target).
        let state = |q: f64, fv: f64, fa: f64, ahead: f64| {
            let acc = fa * a.min(0.99 * (2.0 * j * v).sqrt());
            let shift = ahead * acc * acc.abs() / (2.0 * j);
            let (lo, hi) = ((-v).max(-v - shift), v.min(v - shift));
            State { q, qd: lo + (hi - lo) * (fv + 1.0) / 2.0, qdd: acc, jerk: 0.0 }
        };
        let (s, e) = (state(q0, fv.0, fa.0, 1.0), state(qf, fv.1, fa.1, -1.0));
        let p = SCurve::between(s, e, JerkLimits::new(v, a, j).unwrap()).unwrap();
        let tf = p.end_time();
        let b = p.boundaries();
        check(&p, &Promise {
            points: vec![(0.0, s.q, s.qd, Some(s.qdd)), (tf, e.q, e.qd, Some(e.qdd))],
            boundaries: b[1..b.len() - 1].iter().copied().filter(|&x| x > 1e-9 && x < tf - 1e-9).collect(),
            c2: true,
            vmax: Some(v),
        })?;
    }

    #[test]
    fn a_hermite_spline_keeps_its_promises((times, q, v) in keypoints()) {
        let s = KeypointSpline::<f64, 8>::new(SplineKind::Hermite, &times, &q, &v).unwrap();
        let points = (0..times.len()).map(|i| (times[i], q[i], v[i], None)).collect();
        let boundaries = times[1..times.len() - 1].to_vec();
        check(&s, &Promise { points, boundaries, c2: false, vmax: None })?;
    }

    #[test]
    fn a_c2_spline_keeps_its_promises((times, q, v) in keypoints()) {
        let s = KeypointSpline::<f64, 8>::new(SplineKind::C2, &times, &q, &v).unwrap();
        let m = times.len();
        let mut points: Vec<_> = (0..m).map(|i| (times[i], q[i], s.at(times[i]).qd, None)).collect();
        points[0].2 = v[0];
        points[m - 1].2 = v[m - 1];
        let boundaries = times[1..m - 1].to_vec();
        check(&s, &Promise { points, boundaries, c2: true, vmax: None })?;
    }

    #[test]
    fn no_constructor_or_evaluation_panics_on_any_input(
        x in prop::array::uniform8(any::<f64>()), t in any::<f64>(), which in 0u8..6,
    ) {
        let spec = match which {
            0 => LspbSpec::DurationBlend { duration: x[2], blend: x[3] },
            1 => LspbSpec::VelocityBlend { velocity: x[2], blend: x[3] },
            2 => LspbSpec::DurationVelocity { duration: x[2], velocity: x[3] },
            3 => LspbSpec::VelocityAccel { velocity: x[2], accel: x[3] },
            4 => LspbSpec::DurationAccel { duration: x[2], accel: x[3] },
            _ => LspbSpec::AccelBlend { accel: x[2], blend: x[3] },
        };
        let mut trajs: Vec<Box<dyn Trajectory<f64, Point = State<f64>>>> = Vec::new();
        if let Ok(p) = Lspb::new(x[0], x[1], spec) { trajs.push(Box::new(p)); }
        if let Ok(c) = Cubic::new(x[0], x[1], x[2], x[3], x[4], x[5]) { trajs.push(Box::new(c)); }
        if let Ok(c) = Quintic::new(x[0], x[1], (x[2], x[3], x[4]), (x[5], x[6], x[7])) { trajs.push(Box::new(c)); }
        if let Ok(c) = SCurve::rest_to_rest(x[0], x[1], x[2], x[3], x[4]) {
            prop_assert!(c.end_time().is_finite() && c.at(t).q.is_finite(), "S-curve: {c:?}");
            trajs.push(Box::new(c));
        }
        let st = |q, qd, qdd| State { q, qd, qdd, jerk: 0.0 };
        let limits = JerkLimits { velocity: x[6], accel: x[7], jerk: x[2].abs() };
        if let Ok(c) = SCurve::between(st(x[0], x[1], x[2]), st(x[3], x[4], x[5]), limits) {
            prop_assert!(c.end_time().is_finite() && c.at(t).q.is_finite(), "S-curve: {c:?}");
            trajs.push(Box::new(c));
        }
        if let Ok(Some(c)) = SCurve::between_in(st(x[0], x[1], x[2]), st(x[3], x[4], x[5]), limits, t) {
            prop_assert!(c.end_time().is_finite() && c.at(t).q.is_finite(), "stretched: {c:?}");
        }
        if let Ok(c) = SCurve::stop(st(x[0], x[1], x[2]), limits) {
            prop_assert!(c.end_time().is_finite() && c.at(t).q.is_finite(), "stop: {c:?}");
        }
        for kind in [SplineKind::Hermite, SplineKind::C2] {
            if let Ok(s) = KeypointSpline::<f64, 4>::new(kind, &x[0..3], &x[3..6], &x[5..8]) { trajs.push(Box::new(s)); }
        }
        let lspb32 = Lspb::<f32>::new(x[0] as f32, x[1] as f32, LspbSpec::VelocityAccel { velocity: x[2] as f32, accel: x[3] as f32 });
        if let Ok(p) = lspb32 { let _ = p.at(t as f32); }
        for tr in &trajs {
            let _ = tr.at(t);
            let _ = tr.at(tr.end_time());
            if let Ok(s) = Sampler::new(tr.as_ref(), x[7]) { let _ = s.take(64).count(); }
        }
    }
}
