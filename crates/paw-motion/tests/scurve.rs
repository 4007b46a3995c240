//! Jerk-limited linear moves on the engine: the segment follows paw-plan's continuous S-curve
//! (duration, position at every phase boundary), its acceleration never jumps by more than
//! one tick of jerk, every step is within a tick of the segment's own profile, and a hold
//! from an S-curve starts from the acceleration the axis has.

use heapless::Deque;
use paw_hal::{NoPins, StepTiming, AXES};
use paw_motion::*;
use paw_plan::{JerkLimits, SCurve, State, Trajectory};
use proptest::prelude::*;

/// The boards' step rate, and the profile's (the segments' ticks).
const STEP_HZ: u32 = 200_000;
const HZ: u32 = STEP_HZ / SUBTICKS;

fn cfg() -> EngineConfig {
    EngineConfig::uniform(STEP_HZ, StepTiming::default())
}

fn limits(v_max: f32, accel: f32, jerk: f32) -> Resume {
    Resume {
        v_max,
        accel,
        jerk,
        v_exit: 0.0,
        path_per_step: [1.0 / 80.0, 1.0 / 80.0, 1.0 / 400.0, 0.0],
    }
}

/// The increment of the first tick after `n` ticks of `c`, and its change then.
fn after(c: &Coef, n: u32) -> (f64, f64) {
    let (v, a) = c.after(n, n);
    (v as f64, a as f64)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn an_s_curve_segment_follows_the_continuous_profile_without_acceleration_jumps(
        x in 50i32..40_000, y in -20_000i32..20_000,
        v_max in 20.0f32..250.0, accel in 200.0f32..10_000.0, jerk in 2_000.0f32..500_000.0,
        entry in 0.0f32..1.0, exit in 0.0f32..1.0,
    ) {
        let c = cfg();
        let mut l = limits(v_max, accel, jerk);
        l.v_exit = exit * v_max;
        let mv = LinearMove { index: 0, target: [x, y, 0, 0], limits: l, v_entry: entry * v_max };
        let seg = plan_linear(&c, [0; AXES], &mv).unwrap();
        let dist = (f32::hypot(x as f32, y as f32)) / 80.0;
        // The continuous profile the board planned (its own entry and exit).
        let ve = (entry * v_max).min(v_max);
        let vx = seg.resume.v_exit;
        let p = SCurve::between(
            State { qd: ve, ..State::rest(0.0f32) },
            State { qd: vx, ..State::rest(dist) },
            JerkLimits::new(v_max, accel, jerk).unwrap(),
        ).unwrap();
        let ticks = seg.duration_ticks() as f64;
        let want = f64::from(p.end_time()) * f64::from(HZ);
        prop_assert!((ticks - want).abs() <= 4.0, "{ticks} ticks against {want}");
        // Two ticks of jerk per axis (each boundary rounded to its nearest tick by up to half
        // a tick, a phase shorter than a tick between two others, at up to 2J between
        // them), in the engine's units (2⁻³² steps per tick³), plus a unit or so each side
        // for the jerk's remainder and the rounding of a and j (no longer half a unit per
        // tick of the phases: the jerk's remainder is spread over the phase).
        let one_tick = |k: usize| f64::from(jerk) * [x, y][k].unsigned_abs() as f64 / f64::from(dist)
            / f64::from(HZ).powi(3) * 2f64.powi(32);
        let mut t = 0u32;
        let mut pos = [0i128; 2];
        for i in 0..PHASES {
            let n = seg.ticks[i];
            if n == 0 {
                continue;
            }
            let next = (i + 1..PHASES).find(|&m| seg.ticks[m] > 0);
            for (k, pk) in pos.iter_mut().enumerate() {
                let co = &seg.coef[i][k];
                *pk += co.distance(n);
                if let Some(m) = next {
                    // Second differences less the jerk: the continuous acceleration at the
                    // boundary as each phase's cubic has it.
                    let jerk_of = |c: &Coef, n: u32| c.j as f64 + f64::from(c.jrem) / f64::from(n);
                    let a_end = after(co, n).1 - jerk_of(co, n);
                    let a_next = seg.coef[m][k].a as f64 - jerk_of(&seg.coef[m][k], seg.ticks[m]);
                    let jump = (a_next - a_end).abs();
                    prop_assert!(jump <= 2.0 * one_tick(k) + 4.0,
                        "axis {k}: acceleration jumps {jump} at phase {i}→{m} (one tick of jerk {})", one_tick(k));
                }
            }
            t += n;
            // At every phase boundary within a step of the continuous profile.
            let q = f64::from(p.at(t as f32 / HZ as f32).q);
            for (k, steps) in [x, y].iter().enumerate() {
                let want = q / f64::from(dist) * f64::from(*steps);
                let got = pos[k] as f64 / 2f64.powi(32);
                prop_assert!((got - want).abs() <= 1.0 + 1e-4 * f64::from(*steps).abs(),
                    "axis {k} at tick {t}: {got} steps against {want}");
            }
        }
    }
}

#[test]
fn jerk_limited_moves_end_exactly_and_keep_the_pulse_timing() {
    let c = cfg();
    let mut eng = Engine::with_timing(c.timing);
    let mut src: Deque<Segment, 4> = Deque::new();
    for (i, target) in [[4000, 1000, 0, 0], [-300, 5000, 800, 0], [0, 0, 0, 0]]
        .into_iter()
        .enumerate()
    {
        let mv = LinearMove {
            index: i as u32,
            target,
            limits: limits(150.0, 3000.0, 60_000.0),
            v_entry: 0.0,
        };
        let seg = plan_linear(&c, eng.position(), &mv).unwrap();
        src.push_back(seg).unwrap();
        for _ in 0..seg.duration_ticks() * u64::from(SUBTICKS) {
            eng.tick(&mut NoPins, &mut src);
        }
        assert_eq!(eng.steps(), target, "move {i} ends on its target");
    }
}

#[test]
fn a_hold_during_an_s_curve_starts_from_the_acceleration_the_axis_has() {
    let c = cfg();
    let mut eng = Engine::with_timing(c.timing);
    let mut src: Deque<Segment, 4> = Deque::new();
    let jerk = 40_000.0;
    let mv = LinearMove {
        index: 0,
        target: [40_000, 0, 0, 0],
        limits: limits(200.0, 4000.0, jerk),
        v_entry: 0.0,
    };
    let seg = plan_linear(&c, [0; AXES], &mv).unwrap();
    src.push_back(seg).unwrap();
    // Into the first phase: the acceleration is rising.
    for _ in 0..seg.ticks[0] / 2 * SUBTICKS {
        eng.tick(&mut NoPins, &mut src);
    }
    let (v, a) = (eng.velocity(), eng.acceleration());
    assert!(a[0] > 0, "accelerating when the hold comes");
    let stop = plan_stop(&c, v, a, eng.current().unwrap());
    let one_tick = f64::from(jerk) * 80.0 / f64::from(HZ).powi(3) * 2f64.powi(32);
    let first = stop
        .coef
        .iter()
        .zip(stop.ticks)
        .find(|(_, n)| *n > 0)
        .unwrap()
        .0[0];
    let start_accel = first.a as f64 - first.j as f64;
    assert!(
        (start_accel - a[0] as f64).abs() <= 2.0 * one_tick + 2.0,
        "{start_accel} against {}",
        a[0]
    );
    assert!(
        (first.v as f64 - v[0] as f64).abs() <= a[0] as f64 + one_tick + 2.0,
        "no speed jump"
    );
    // It stops: the increment at its end is zero within a tick of deceleration.
    let last = (0..PHASES).rev().find(|&i| stop.ticks[i] > 0).unwrap();
    let (v_end, _) = after(&stop.coef[last][0], stop.ticks[last]);
    assert!(
        v_end.abs() <= 4.0 * one_tick * 1e3 + 1e3,
        "ends at rest: {v_end}"
    );
}

#[test]
fn a_low_jerk_s_curve_runs_at_the_continuous_profiles_speed_at_every_tick() {
    // About 10³ mm/s³ on 80 steps/mm is 22.5 units of jerk per tick³ (2⁻³² steps at 25 kHz):
    // a whole-unit jerk alone was off by half a unit, and its speed by δj·n²/12 (0.74 mm/s
    // measured) at the ends of its 15 600-tick phases (a speed jump where the next phase
    // starts from the continuous profile).
    let c = cfg();
    let jerk = 22.5 * (HZ as f32).powi(3) / (80.0 * ONE as f32);
    let (v_max, accel) = (400.0f32, 1_000.0f32);
    let mv = LinearMove {
        index: 0,
        target: [48_000, 0, 0, 0],
        limits: limits(v_max, accel, jerk),
        v_entry: 0.0,
    };
    let seg = plan_linear(&c, [0; AXES], &mv).unwrap();
    let p = SCurve::between(
        State::rest(0.0f32),
        State::rest(600.0),
        JerkLimits::new(v_max, accel, jerk).unwrap(),
    )
    .unwrap();
    let mut eng = Engine::with_timing(c.timing);
    let mut src: Deque<Segment, 4> = Deque::new();
    src.push_back(seg).unwrap();
    let mm_s = |v: i64| v as f64 / 2f64.powi(32) * f64::from(HZ) / 80.0;
    let (mut worst, mut worst_jump, mut last) = (0.0f64, 0.0f64, 0.0f64);
    for t in 0..seg.duration_ticks() {
        for _ in 0..SUBTICKS {
            eng.tick(&mut NoPins, &mut src);
        }
        if eng.current().is_none() {
            break;
        }
        // The increment the next profile tick adds is the speed over (t + 1, t + 2).
        let v = mm_s(eng.velocity()[0]);
        let want = f64::from(p.at((t as f32 + 1.5) / HZ as f32).qd);
        worst = worst.max((v - want).abs());
        worst_jump = worst_jump.max((v - last).abs());
        last = v;
    }
    assert_eq!(eng.steps()[0], 48_000, "ends on its step");
    // The profile's own f32 rounding at its phase boundaries is a few µm/s; the whole-unit
    // jerk alone was 0.74 mm/s.
    assert!(worst < 0.02, "{worst} mm/s from the continuous speed");
    // One tick of the acceleration limit is 0.04 mm/s: no jump beyond it.
    let one_tick = f64::from(accel) / f64::from(HZ);
    assert!(
        worst_jump <= one_tick * 1.01,
        "the speed jumps {worst_jump} mm/s in a tick (the acceleration limit allows {one_tick})"
    );
}
