//! The step engine against its own continuous profile: exact ends, step times within one tick,
//! pulse and direction timing, rate limit, feed hold and e-stop.

mod common;

use common::*;
use heapless::Deque;
use paw_hal::{StepTiming, AXES};
use paw_motion::*;
use proptest::prelude::*;

fn uniform(timing: StepTiming) -> EngineConfig {
    EngineConfig::uniform(HZ, timing)
}

fn target() -> impl Strategy<Value = [i32; AXES]> {
    prop::array::uniform4(prop_oneof![Just(0i32), -600i32..600])
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 40, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn random_moves_end_exactly_with_every_step_within_a_tick_of_its_time(
        moves in prop::collection::vec(target(), 1..4),
        v_max in 20.0f32..300.0, accel in 50.0f32..20_000.0,
        pulse in 1u8..3, setup in 1u8..3, dual_edge in any::<[bool; AXES]>(),
    ) {
        let cfg = EngineConfig {
            tick_hz: HZ,
            timing: dual_edge.map(|dual_edge| StepTiming { pulse_ticks: pulse, dir_setup_ticks: setup, dual_edge }),
        };
        let (rec, _) = run_checked(&cfg, &moves, v_max, accel, 0.0);
        check_pins(&rec, &cfg.timing);
        prop_assert_eq!(pin_position(&rec, &cfg.timing), *moves.last().unwrap());
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 40, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn random_jerk_limited_moves_end_exactly_with_every_step_within_a_tick_of_its_time(
        moves in prop::collection::vec(target(), 1..4),
        v_max in 20.0f32..300.0, accel in 50.0f32..20_000.0, jerk in 500.0f32..1.0e6,
        pulse in 1u8..3, setup in 1u8..3, dual_edge in any::<bool>(),
    ) {
        let cfg = uniform(StepTiming { pulse_ticks: pulse, dir_setup_ticks: setup, dual_edge });
        let (rec, _) = run_checked(&cfg, &moves, v_max, accel, jerk);
        check_pins(&rec, &cfg.timing);
        prop_assert_eq!(pin_position(&rec, &cfg.timing), *moves.last().unwrap());
    }
}

#[test]
fn a_fast_diagonal_move_is_capped_at_the_engines_maximum_rate() {
    let cfg = uniform(StepTiming::default());
    let (rec, eng) = run_checked(&cfg, &[[4000, -4000, 100, 0]], 10_000.0, 1.0e6, 0.0);
    check_pins(&rec, &cfg.timing);
    let highs = rec
        .events
        .iter()
        .filter(|e| matches!(e.1, Pin::StepHigh(_)))
        .count();
    assert_eq!(highs, 8100);
    // 4000 steps at most one per 2 ticks: at least 8000 ticks.
    assert!(eng.ticks() >= 8000, "{}", eng.ticks());
}

#[test]
fn a_feed_hold_mid_move_stops_with_the_position_equal_to_the_steps_emitted_and_resumes() {
    let cfg = uniform(StepTiming::default());
    let mut eng = Engine::with_timing(cfg.timing);
    let mut rec = Recorder::default();
    let mut src: Deque<Segment, 4> = Deque::new();
    let mv = LinearMove {
        index: 0,
        target: [8000, 3000, 0, 0],
        limits: limits(100.0, 1000.0),
        v_entry: 0.0,
    };
    src.push_back(plan_linear(&cfg, eng.position(), &mv).unwrap())
        .unwrap();
    for _ in 0..100_000 {
        eng.tick(&mut rec, &mut src);
    }
    // Decelerate every axis linearly to rest along the path (what the device does).
    let decel = plan_stop(
        &cfg,
        eng.velocity(),
        eng.acceleration(),
        eng.current().unwrap(),
    );
    let interrupted = eng.begin_hold(Some(decel)).unwrap();
    for _ in 0..25_000 {
        eng.tick(&mut rec, &mut src);
    }
    assert_eq!(eng.state(), EngineState::Held);
    let emitted: [i32; AXES] = core::array::from_fn(|k| {
        rec.events
            .iter()
            .filter(|e| e.1 == Pin::StepHigh(k))
            .count() as i32
    });
    assert_eq!(eng.steps(), emitted);
    assert!(eng.steps()[0] > 0 && eng.steps()[0] < 8000);
    let rest = LinearMove {
        index: 0,
        target: interrupted.target,
        limits: interrupted.resume,
        v_entry: 0.0,
    };
    eng.resume(Some(plan_linear(&cfg, eng.position(), &rest).unwrap()));
    for _ in 0..1_000_000 {
        eng.tick(&mut rec, &mut src);
    }
    assert_eq!(eng.steps(), [8000, 3000, 0, 0]);
}

#[test]
fn an_emergency_stop_ends_pulses_at_once_and_keeps_the_position() {
    let cfg = uniform(StepTiming::default());
    let mut eng = Engine::with_timing(cfg.timing);
    let mut rec = Recorder::default();
    let mut src: Deque<Segment, 4> = Deque::new();
    let mv = LinearMove {
        index: 0,
        target: [8000, 0, 0, 0],
        limits: limits(100.0, 1000.0),
        v_entry: 0.0,
    };
    src.push_back(plan_linear(&cfg, eng.position(), &mv).unwrap())
        .unwrap();
    for _ in 0..50_000 {
        eng.tick(&mut rec, &mut src);
    }
    eng.estop(&mut rec);
    let at_stop = rec.events.len();
    for _ in 0..50_000 {
        eng.tick(&mut rec, &mut src);
    }
    assert!(!rec.events[at_stop..]
        .iter()
        .any(|e| matches!(e.1, Pin::StepHigh(_))));
    let emitted = rec
        .events
        .iter()
        .filter(|e| e.1 == Pin::StepHigh(0))
        .count() as i32;
    assert_eq!(eng.steps()[0], emitted);
    assert_eq!(eng.position()[0], i64::from(emitted) << 32);
    assert_eq!(eng.state(), EngineState::EStop);
}

#[test]
fn the_trace_checksum_is_the_same_for_the_same_moves_and_differs_for_others() {
    let cfg = uniform(StepTiming::default());
    let (_, a) = run_checked(&cfg, &[[300, 200, 0, 0], [0, 0, 10, 5]], 80.0, 2000.0, 0.0);
    let (_, b) = run_checked(&cfg, &[[300, 200, 0, 0], [0, 0, 10, 5]], 80.0, 2000.0, 0.0);
    let (_, c) = run_checked(&cfg, &[[300, 200, 0, 0], [0, 0, 10, 6]], 80.0, 2000.0, 0.0);
    assert_eq!(a.trace_checksum(), b.trace_checksum());
    assert_ne!(a.trace_checksum(), c.trace_checksum());
}

#[test]
fn a_cubic_joint_segment_ends_exactly_on_its_target() {
    let cfg = uniform(StepTiming::default());
    let mut eng = Engine::with_timing(cfg.timing);
    let mut rec = Recorder::default();
    let mut src: Deque<Segment, 4> = Deque::new();
    let seg = plan_cubic(
        &cfg,
        0,
        eng.position(),
        [0; AXES],
        [1500, -700, 30, 0],
        [0.0; AXES],
        0.5,
    )
    .unwrap();
    src.push_back(seg).unwrap();
    for _ in 0..125_000 {
        rec.now += 1;
        eng.tick(&mut rec, &mut src);
    }
    assert_eq!(eng.steps(), [1500, -700, 30, 0]);
    check_pins(&rec, &cfg.timing);
}

#[test]
fn a_slow_cubic_follows_its_curve_within_a_step_and_never_runs_backwards() {
    // 160 steps over 2 s: the cubic's jerk is 0.07 of the fixed point's unit per tick³. Kept
    // whole in one phase it rounded to 0 and the remainder, made up linearly, sent the axis 53
    // steps the wrong way first.
    let cfg = uniform(StepTiming::default());
    let mut eng = Engine::with_timing(cfg.timing);
    let mut rec = Recorder::default();
    let mut src: Deque<Segment, 4> = Deque::new();
    let (d, seconds) = (160.0, 2.0f32);
    let seg = plan_cubic(
        &cfg,
        0,
        [0; AXES],
        [0; AXES],
        [160, 0, 0, 0],
        [0.0; AXES],
        seconds,
    )
    .unwrap();
    src.push_back(seg).unwrap();
    let ticks = (f64::from(seconds) * f64::from(cfg.tick_hz)) as u64;
    let mut last = 0;
    for i in 1..=ticks + 16 {
        rec.now += 1;
        eng.tick(&mut rec, &mut src);
        let s = (i as f64 / ticks as f64).min(1.0);
        let want = d * s * s * (3.0 - 2.0 * s);
        let x = eng.steps()[0];
        assert!(x >= last, "tick {i}: back from {last} to {x}");
        assert!(
            (f64::from(x) - want).abs() <= 1.0,
            "tick {i}: {x} steps, the curve {want:.2}"
        );
        last = x;
    }
    assert_eq!(eng.steps()[0], 160);
    check_pins(&rec, &cfg.timing);
}

#[test]
fn a_joint_segment_too_fast_for_the_engine_is_refused() {
    let cfg = uniform(StepTiming::default());
    let r = plan_cubic(
        &cfg,
        0,
        [0; AXES],
        [0; AXES],
        [100_000, 0, 0, 0],
        [0.0; AXES],
        0.1,
    );
    assert_eq!(r, Err(MotionError::TooFast { axis: 0 }));
}
