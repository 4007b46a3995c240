//! Phase synchronisation: every degree of freedom follows one normalised profile, so the
//! samples of a move along a straight line stay on that line — where time synchronisation
//! only makes them start and end together.

use paw_plan::{JerkLimits, SCurves, State, Trajectory};

fn st(q: f64, qd: f64, qdd: f64) -> State<f64> {
    State {
        q,
        qd,
        qdd,
        jerk: 0.0,
    }
}

/// The largest distance of the profile's samples from the line through `a` and `b`.
fn off_line(p: &SCurves<f64, 3>, a: [f64; 3], b: [f64; 3]) -> f64 {
    let d: [f64; 3] = core::array::from_fn(|k| b[k] - a[k]);
    let len = d.iter().map(|x| x * x).sum::<f64>().sqrt();
    let u = d.map(|x| x / len);
    (0..=20_000)
        .map(|i| {
            let s = p.at(p.end_time() * f64::from(i) / 20_000.0);
            let r: [f64; 3] = core::array::from_fn(|k| s[k].q - a[k]);
            let along = (0..3).map(|k| r[k] * u[k]).sum::<f64>();
            (0..3)
                .map(|k| (r[k] - along * u[k]).powi(2))
                .sum::<f64>()
                .sqrt()
        })
        .fold(0.0, f64::max)
}

/// Asserts every degree of freedom of `p` keeps its velocity and acceleration limits at `n` + 1
/// samples (`what` names the case in a failure).
fn within_limits(p: &SCurves<f64, 3>, limits: &[JerkLimits<f64>; 3], n: u32, what: &str) {
    let end = p.end_time();
    for i in 0..=n {
        let s = p.at(end * f64::from(i) / f64::from(n));
        for k in 0..3 {
            assert!(
                s[k].qd.abs() <= limits[k].velocity * (1.0 + 1e-9),
                "{what}: v{k} at sample {i}"
            );
            assert!(
                s[k].qdd.abs() <= limits[k].accel * (1.0 + 1e-9),
                "{what}: a{k} at sample {i}"
            );
        }
    }
}

#[test]
fn a_phase_synchronised_straight_line_stays_on_the_line_to_1e_9() {
    let (a, b) = ([1.0, -2.0, 0.5], [7.0, 3.0, -4.0]);
    let d: [f64; 3] = core::array::from_fn(|k| b[k] - a[k]);
    // Moving along the line at the start (0.4 of the direction per second, accelerating),
    // arriving along it at the end.
    let start = core::array::from_fn(|k| st(a[k], 0.4 * d[k] / 9.0, 0.1 * d[k] / 9.0));
    let target = core::array::from_fn(|k| st(b[k], 0.2 * d[k] / 9.0, 0.0));
    let limits = [
        JerkLimits::new(2.0, 3.0, 9.0).unwrap(),
        JerkLimits::new(1.5, 5.0, 7.0).unwrap(),
        JerkLimits::new(3.0, 2.0, 12.0).unwrap(),
    ];
    let phase = SCurves::between_phase(start, target, limits).unwrap();
    assert!(phase.phase_synchronised());
    let off = off_line(&phase, a, b);
    assert!(off <= 1e-9, "{off} off the line");
    let time = SCurves::between(start, target, limits).unwrap();
    assert!(!time.phase_synchronised());
    // Time synchronisation bends the path (each axis its own profile shape): the test can tell.
    assert!(off_line(&time, a, b) > 1e-3);
    // Every degree of freedom within its own limits, on its ends.
    let end = phase.end_time();
    assert!(
        end >= time.end_time() * (1.0 - 1e-9),
        "never faster than time sync"
    );
    within_limits(&phase, &limits, 20_000, "the line");
    for k in 0..3 {
        let (s0, s1) = (phase.at(0.0)[k], phase.at(end)[k]);
        assert_eq!(
            (s0.q, s0.qd, s0.qdd),
            (start[k].q, start[k].qd, start[k].qdd)
        );
        assert_eq!(
            (s1.q, s1.qd, s1.qdd),
            (target[k].q, target[k].qd, target[k].qdd)
        );
        let before = phase.at(end * (1.0 - 1e-12))[k];
        assert!((before.q - target[k].q).abs() <= 1e-9, "{k}: {before:?}");
    }
    // One axis uses its limit: the profile is as fast as the tightest share allows.
    let peak = (0..=20_000)
        .map(|i| phase.at(end * f64::from(i) / 20_000.0))
        .map(|s| {
            (0..3)
                .map(|k| s[k].qd.abs() / limits[k].velocity)
                .fold(0.0, f64::max)
        })
        .fold(0.0, f64::max);
    assert!(peak > 0.999, "peak velocity share {peak}");
}

#[test]
fn states_off_the_line_are_time_synchronised_instead() {
    let start = [st(0.0, 0.5, 0.0), st(0.0, 0.0, 0.0), st(0.0, 0.0, 0.0)];
    let target = [st(1.0, 0.0, 0.0), st(2.0, 0.0, 0.0), st(-1.0, 0.0, 0.0)];
    let l = [JerkLimits::new(1.0, 2.0, 5.0).unwrap(); 3];
    let p = SCurves::between_phase(start, target, l).unwrap();
    assert!(!p.phase_synchronised());
    assert_eq!(p, SCurves::between(start, target, l).unwrap());
}

#[test]
fn random_lines_stay_straight_and_every_axis_within_its_limits() {
    let mut seed = 0x5eed_0033u64;
    let mut uniform = |lo: f64, hi: f64| {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        lo + (hi - lo) * (seed >> 11) as f64 / (1u64 << 53) as f64
    };
    for case in 0..300 {
        let a: [f64; 3] = core::array::from_fn(|_| uniform(-5.0, 5.0));
        let b: [f64; 3] = core::array::from_fn(|_| uniform(-5.0, 5.0));
        let limits: [JerkLimits<f64>; 3] = core::array::from_fn(|_| {
            JerkLimits::new(uniform(0.5, 3.0), uniform(0.5, 5.0), uniform(1.0, 20.0)).unwrap()
        });
        let d: [f64; 3] = core::array::from_fn(|k| b[k] - a[k]);
        let len = d.iter().map(|x| x * x).sum::<f64>().sqrt();
        // Path speeds within the tightest share's limits, so the states are reachable.
        let (vp, ap, vf) = (uniform(-0.3, 0.3), uniform(-0.2, 0.2), uniform(0.0, 0.3));
        let start = core::array::from_fn(|k| st(a[k], vp * d[k] / len, ap * d[k] / len));
        let target = core::array::from_fn(|k| st(b[k], vf * d[k] / len, 0.0));
        let p = SCurves::between_phase(start, target, limits).unwrap();
        assert!(
            p.phase_synchronised(),
            "case {case}: {start:?} {target:?} {limits:?}"
        );
        let off = off_line(&p, a, b);
        assert!(
            off <= 1e-9 * len.max(1.0),
            "case {case}: {off} off the line"
        );
        within_limits(&p, &limits, 2_000, &format!("case {case}"));
    }
}
