//! A new speed for the running move (an override that meets it): its remainder planned again
//! ahead of the engine and swapped in at a profile tick, the speed continuous and every change
//! of it within the acceleration limit, the move still ending exactly on its target.

mod common;

use common::*;
use heapless::Deque;
use paw_hal::{StepTiming, AXES};
use paw_motion::*;

fn cfg() -> EngineConfig {
    EngineConfig::uniform(HZ, StepTiming::default())
}

fn a_move(jerk: f32) -> Segment {
    long_move(&cfg(), jerk)
}

/// Runs the engine to its end (at most `ticks`): the increment X's exact position made at
/// every profile tick (2⁻³² steps), from the tick before the first.
fn run(e: &mut Engine, rec: &mut Recorder, q: &mut Deque<Segment, 2>, ticks: u32) -> Vec<i64> {
    let mut v = Vec::new();
    let mut last = e.position()[0];
    for _ in 0..ticks {
        rec.now += 1;
        e.tick(rec, q);
        if e.ticks() % u64::from(SUBTICKS) == 1 {
            let x = e.position()[0];
            if e.state() == EngineState::Running {
                v.push(x - last);
            }
            last = x;
        }
        if e.state() == EngineState::Idle {
            break;
        }
    }
    v
}

/// The largest change of X's increment between profile ticks.
fn largest_change(v: &[i64]) -> i64 {
    v.windows(2).map(|w| (w[1] - w[0]).abs()).max().unwrap_or(0)
}

/// X's path speed, mm/s, of an increment (2⁻³² steps per profile tick).
fn mm_s(inc: i64) -> f64 {
    inc as f64 / ONE as f64 * f64::from(cfg().profile_hz()) / 80.0
}

/// X's share of the path: 500 of the move's 522 mm.
fn share() -> f64 {
    500.0 / (500.0f64.powi(2) + 150.0f64.powi(2)).sqrt()
}

/// X's increments `after` a new path speed `new` (mm/s) show the move cruising at it: its
/// peak for a higher speed than the 200 mm/s planned, the middle of the rest for a lower one.
fn assert_cruises_at(after: &[i64], new: f32) {
    let peak = after.iter().copied().map(|v| v.abs()).max().unwrap();
    let top = if new > 200.0 {
        peak
    } else {
        after[after.len() / 2]
    };
    assert!(
        (mm_s(top) - f64::from(new) * share()).abs() < 0.5,
        "{new}: cruises at {} mm/s on X",
        mm_s(top)
    );
}

#[test]
fn a_new_speed_swapped_in_ahead_is_reached_at_the_limit_and_the_move_ends_on_its_target() {
    for new in [100.0f32, 300.0] {
        let mut e = Engine::with_timing(cfg().timing);
        let mut rec = Recorder::default();
        let mut q: Deque<Segment, 2> = Deque::new();
        q.push_back(a_move(0.0)).unwrap();
        // Accelerating, then cruising: the change meets the move in either.
        let before = run(&mut e, &mut rec, &mut q, 200_000);
        let (rest, at) = e
            .clone()
            .plan_speed_ahead(&cfg(), new, true)
            .expect("a trapezoid with room for it");
        assert!(e.replace_at(rest, at));
        assert!(e.speed_pending() && !e.hold_pending());
        let after = run(&mut e, &mut rec, &mut q, 2_000_000);
        assert_eq!(e.state(), EngineState::Idle);
        assert_eq!(&e.steps()[..2], &[40_000, -12_000], "{new}: ends on target");
        // The acceleration limit: the change per profile tick the original plan used.
        let mut plain = Engine::with_timing(cfg().timing);
        let mut q2: Deque<Segment, 2> = Deque::new();
        q2.push_back(a_move(0.0)).unwrap();
        let limit = largest_change(&run(
            &mut plain,
            &mut Recorder::default(),
            &mut q2,
            2_000_000,
        ));
        let joined: Vec<i64> = before.iter().chain(&after).copied().collect();
        assert!(
            largest_change(&joined) <= limit + limit / 100 + 2,
            "{new}: a speed jump ({} > {limit})",
            largest_change(&joined)
        );
        assert_cruises_at(&after, new);
        check_pins(&rec, &cfg().timing);
    }
}

/// The largest change of the change of X's increment between profile ticks (its jerk).
fn largest_jerk(v: &[i64]) -> i64 {
    let a: Vec<i64> = v.windows(2).map(|w| w[1] - w[0]).collect();
    largest_change(&a)
}

#[test]
fn an_s_curve_takes_a_new_speed_once_it_cruises_within_its_acceleration_and_jerk_limits() {
    for new in [100.0f32, 300.0] {
        let mut e = Engine::with_timing(cfg().timing);
        let mut rec = Recorder::default();
        let mut q: Deque<Segment, 2> = Deque::new();
        q.push_back(a_move(40_000.0)).unwrap();
        // 50 ms in it is still speeding up: asked again later.
        let mut before = run(&mut e, &mut rec, &mut q, 10_000);
        let early = e.clone().plan_speed_ahead(&cfg(), new, true);
        assert_eq!(early.err(), Some(NoSpeed::Ramping));
        before.extend(run(&mut e, &mut rec, &mut q, 190_000));
        let (rest, at) = e
            .clone()
            .plan_speed_ahead(&cfg(), new, true)
            .expect("a cruising S-curve with room for it");
        assert!(e.replace_at(rest, at));
        let after = run(&mut e, &mut rec, &mut q, 2_000_000);
        assert_eq!(e.state(), EngineState::Idle);
        assert_eq!(&e.steps()[..2], &[40_000, -12_000], "{new}: ends on target");
        // The limits, X's share of 3000 mm/s² and 40 000 mm/s³ (80 steps/mm) per profile tick
        // (2⁻³² steps), with room for the phases' boundaries: each is placed at the profile's
        // f32 position, 2⁻²⁴ of the move's 40 000 steps (10⁷ units), and a phase whose
        // distance is made exact spreads that over its ticks (625 here: 1.6·10⁴ units of
        // speed between two phases, 1 % of a tick's acceleration, 0.001 mm/s).
        let hz = f64::from(cfg().profile_hz());
        let fixed = |x: f64, n: i32| (x * share() * 80.0 / hz.powi(n) * ONE as f64) as i64;
        let accel = fixed(3000.0, 2);
        // The jerk: what the plain run itself has, where its phases meet included (the phase
        // boundaries' rounding: docs/math.md, "On the board").
        let mut plain = Engine::with_timing(cfg().timing);
        let mut q2: Deque<Segment, 2> = Deque::new();
        q2.push_back(a_move(40_000.0)).unwrap();
        let jerk = largest_jerk(&run(
            &mut plain,
            &mut Recorder::default(),
            &mut q2,
            2_000_000,
        ));
        assert!(jerk >= fixed(40_000.0, 3));
        let joined: Vec<i64> = before.iter().chain(&after).copied().collect();
        assert!(
            largest_change(&joined) <= accel + 2 * ((40_000 * ONE) >> 24) / 625,
            "{new}: above the acceleration limit ({} > {accel})",
            largest_change(&joined)
        );
        assert!(
            largest_jerk(&joined) <= jerk + jerk / 100 + 2,
            "{new}: above the jerk limit ({} > {jerk})",
            largest_jerk(&joined)
        );
        assert_cruises_at(&after, new);
        check_pins(&rec, &cfg().timing);
    }
}

#[test]
fn a_new_speed_is_not_planned_for_a_move_that_ends_first() {
    let mut rec = Recorder::default();
    // A trapezoid in its last profile ticks: the copy cannot look far enough.
    let mut e = Engine::with_timing(cfg().timing);
    let mut q: Deque<Segment, 2> = Deque::new();
    q.push_back(a_move(0.0)).unwrap();
    run(&mut e, &mut rec, &mut q, 200_000);
    let left = e.ticks_left() as u32;
    run(&mut e, &mut rec, &mut q, (left - 2) * SUBTICKS);
    assert_eq!(
        e.clone().plan_speed_ahead(&cfg(), 100.0, true).err(),
        Some(NoSpeed::Never)
    );
}

#[test]
fn a_hold_takes_the_place_of_a_new_speed_waiting_for_its_tick_and_not_the_other_way() {
    let mut e = Engine::with_timing(cfg().timing);
    let mut rec = Recorder::default();
    let mut q: Deque<Segment, 2> = Deque::new();
    q.push_back(a_move(0.0)).unwrap();
    run(&mut e, &mut rec, &mut q, 200_000);
    let (rest, at) = e.clone().plan_speed_ahead(&cfg(), 100.0, true).unwrap();
    let (decel, hold_at) = e.clone().plan_hold_ahead(&cfg()).unwrap();
    assert!(e.replace_at(rest, at));
    assert!(
        e.hold_at(decel, hold_at),
        "a hold is never refused for a new speed"
    );
    assert!(e.hold_pending() && !e.speed_pending());
    assert!(!e.replace_at(rest, at), "a new speed never replaces a hold");
    run(&mut e, &mut rec, &mut q, 400_000);
    assert_eq!(e.state(), EngineState::Held);
}

#[test]
fn a_trapezoid_entered_above_its_limit_slows_to_it_at_the_limit_and_ends_exactly() {
    let mv = LinearMove {
        index: 0,
        target: [8_000, 0, 0, 0],
        limits: Resume {
            v_exit: 20.0,
            ..limits(50.0, 2000.0)
        },
        v_entry: 100.0,
    };
    let seg = plan_linear(&cfg(), [0; AXES], &mv).unwrap();
    assert!(
        (seg.resume.v_exit - 20.0).abs() < 1e-3,
        "{}",
        seg.resume.v_exit
    );
    // 100 → 50 mm/s at 2000 mm/s²: 25 ms; the cruise; 50 → 20: 15 ms.
    let hz = f64::from(cfg().profile_hz());
    assert!((f64::from(seg.ticks[0]) / hz - 0.025).abs() < 1e-4);
    assert!((f64::from(seg.ticks[2]) / hz - 0.015).abs() < 1e-4);
    let mut e = Engine::with_timing(cfg().timing);
    let mut rec = Recorder::default();
    let mut q: Deque<Segment, 2> = Deque::new();
    q.push_back(seg).unwrap();
    let v = run(&mut e, &mut rec, &mut q, 2_000_000);
    assert_eq!(e.steps()[0], 8_000);
    assert!((mm_s(v[1]) - 100.0).abs() < 0.2, "enters at {}", mm_s(v[1]));
    assert!((mm_s(v[v.len() / 2]) - 50.0).abs() < 0.05);
}
