//! The step engine against its own continuous profile: exact ends, step times within one tick,
//! pulse and direction timing, rate limit, feed hold and e-stop.

use heapless::Deque;
use paw_hal::{StepOutputs, StepTiming, AXES};
use paw_motion::*;
use proptest::prelude::*;

#[derive(Debug, Clone, Copy, PartialEq)]
enum Pin {
    StepHigh(usize),
    StepLow(usize),
    Dir(usize, bool),
    Enabled(bool),
}

#[derive(Default)]
struct Recorder {
    now: u64,
    events: Vec<(u64, Pin)>,
}

impl StepOutputs for Recorder {
    fn set_step(&mut self, axis: usize, high: bool) {
        self.events.push((
            self.now,
            if high {
                Pin::StepHigh(axis)
            } else {
                Pin::StepLow(axis)
            },
        ));
    }
    fn set_dir(&mut self, axis: usize, positive: bool) {
        self.events.push((self.now, Pin::Dir(axis, positive)));
    }
    fn set_enabled(&mut self, enabled: bool) {
        self.events.push((self.now, Pin::Enabled(enabled)));
    }
}

const HZ: u32 = 40_000;

fn limits(v_max: f32, accel: f32) -> Resume {
    Resume {
        v_max,
        accel,
        jerk: 0.0,
        v_exit: 0.0,
        path_per_step: [1.0 / 80.0, 1.0 / 80.0, 1.0 / 400.0, 0.0],
    }
}

/// The continuous profile of the running phase at local tick `n`, times the phase length N
/// (so it stays an exact integer): N·(v n + a n(n−1)/2 + j n(n−1)(n−2)/6) + rem·n.
fn continuous_times_n(c: &Coef, big_n: u32, n: u32) -> i128 {
    let (nn, n) = (i128::from(big_n), i128::from(n));
    nn * (i128::from(c.v) * n
        + i128::from(c.a) * n * (n - 1) / 2
        + i128::from(c.j) * n * (n - 1) * (n - 2) / 6)
        + i128::from(c.rem) * n
}

/// Runs segments one after another, checking every step against the continuous profile.
/// Returns the recorder and the final engine.
fn run_checked(
    cfg: &EngineConfig,
    moves: &[[i32; AXES]],
    v_max: f32,
    accel: f32,
) -> (Recorder, Engine) {
    run_checked_jerk(cfg, moves, v_max, accel, 0.0)
}

/// [`run_checked`] with a path jerk limit (S-curve segments; 0: trapezoids).
fn run_checked_jerk(
    cfg: &EngineConfig,
    moves: &[[i32; AXES]],
    v_max: f32,
    accel: f32,
    jerk: f32,
) -> (Recorder, Engine) {
    let mut eng = Engine::new(cfg.timing);
    let mut rec = Recorder::default();
    let mut src: Deque<Segment, 4> = Deque::new();
    for (i, target) in moves.iter().enumerate() {
        let mv = LinearMove {
            index: i as u32,
            target: *target,
            limits: Resume {
                jerk,
                ..limits(v_max, accel)
            },
            v_entry: 0.0,
        };
        let seg = plan_linear(cfg, eng.position(), &mv).unwrap();
        let start = eng.position();
        src.push_back(seg).unwrap();
        // Walk the phases alongside the engine.
        let mut base: [i128; AXES] = core::array::from_fn(|k| i128::from(start[k]));
        for p in 0..PHASES {
            let big_n = seg.ticks[p];
            for n in 1..=big_n {
                rec.now += 1;
                let before = rec.events.len();
                eng.tick(&mut rec, &mut src);
                for &(_, ev) in &rec.events[before..] {
                    if let Pin::StepHigh(k) = ev {
                        let steps = eng.steps()[k];
                        let c = &seg.coef[p][k];
                        // The threshold just crossed: half a step short of the new position.
                        let positive = i64::from(target[k]) << 32 > start[k];
                        let thr = (i128::from(steps) << 32)
                            - if positive {
                                1i128 << 31
                            } else {
                                -(1i128 << 31)
                            };
                        let nn = i128::from(big_n);
                        let now = base[k] * nn + continuous_times_n(c, big_n, n);
                        let prev = base[k] * nn + continuous_times_n(c, big_n, n - 1);
                        if positive {
                            assert!(
                                now >= thr * nn - nn,
                                "axis {k} step at local tick {n} before its time"
                            );
                            assert!(
                                prev < thr * nn + nn,
                                "axis {k} step at local tick {n} more than a tick late"
                            );
                        } else {
                            assert!(now < thr * nn + nn, "axis {k} step early (negative)");
                            assert!(prev >= thr * nn - nn, "axis {k} step late (negative)");
                        }
                    }
                }
            }
            for (b, c) in base.iter_mut().zip(&seg.coef[p]) {
                *b += continuous_times_n(c, big_n.max(1), big_n) / i128::from(big_n.max(1));
            }
        }
        // A marker tick lets a zero-length segment load and finish.
        if seg.duration_ticks() == 0 {
            rec.now += 1;
            eng.tick(&mut rec, &mut src);
        }
        assert_eq!(eng.steps(), *target, "move {i} ends exactly on its target");
    }
    (rec, eng)
}

/// Pulse width, direction setup and the rate limit, from the pin record.
fn check_pins(rec: &Recorder, timing: StepTiming) {
    let mut last_dir = [0u64; AXES];
    let mut last_high = [None::<u64>; AXES];
    for &(t, ev) in &rec.events {
        match ev {
            Pin::Dir(k, _) => last_dir[k] = t,
            Pin::StepHigh(k) => {
                assert!(
                    t >= last_dir[k] + u64::from(timing.dir_setup_ticks),
                    "step inside the direction setup time"
                );
                if let Some(h) = last_high[k] {
                    assert!(
                        t - h >= 2 * u64::from(timing.pulse_ticks),
                        "axis {k} above the engine's maximum rate"
                    );
                }
                last_high[k] = Some(t);
            }
            Pin::StepLow(k) => {
                let h = last_high[k].expect("low without high");
                assert_eq!(t - h, u64::from(timing.pulse_ticks), "pulse width");
            }
            Pin::Enabled(_) => {}
        }
    }
}

/// The position a driver would reach from the pins alone: each rising step edge moves one step
/// in the direction its direction pin shows (unknown before the first direction write).
fn pin_position(rec: &Recorder) -> [i32; AXES] {
    let mut dir = [None::<bool>; AXES];
    let mut pos = [0; AXES];
    for &(_, ev) in &rec.events {
        match ev {
            Pin::Dir(k, d) => dir[k] = Some(d),
            Pin::StepHigh(k) => {
                pos[k] += if dir[k].expect("a step before any direction was set") {
                    1
                } else {
                    -1
                }
            }
            _ => {}
        }
    }
    pos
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
        pulse in 1u8..3, setup in 1u8..3,
    ) {
        let timing = StepTiming { pulse_ticks: pulse, dir_setup_ticks: setup };
        let cfg = EngineConfig { tick_hz: HZ, timing };
        let (rec, _) = run_checked(&cfg, &moves, v_max, accel);
        check_pins(&rec, timing);
        prop_assert_eq!(pin_position(&rec), *moves.last().unwrap());
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 40, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn random_jerk_limited_moves_end_exactly_with_every_step_within_a_tick_of_its_time(
        moves in prop::collection::vec(target(), 1..4),
        v_max in 20.0f32..300.0, accel in 50.0f32..20_000.0, jerk in 500.0f32..1.0e6,
        pulse in 1u8..3, setup in 1u8..3,
    ) {
        let timing = StepTiming { pulse_ticks: pulse, dir_setup_ticks: setup };
        let cfg = EngineConfig { tick_hz: HZ, timing };
        let (rec, _) = run_checked_jerk(&cfg, &moves, v_max, accel, jerk);
        check_pins(&rec, timing);
        prop_assert_eq!(pin_position(&rec), *moves.last().unwrap());
    }
}

#[test]
fn a_fast_diagonal_move_is_capped_at_the_engines_maximum_rate() {
    let timing = StepTiming::default();
    let cfg = EngineConfig {
        tick_hz: HZ,
        timing,
    };
    let (rec, eng) = run_checked(&cfg, &[[4000, -4000, 100, 0]], 10_000.0, 1.0e6);
    check_pins(&rec, timing);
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
    let cfg = EngineConfig {
        tick_hz: HZ,
        timing: StepTiming::default(),
    };
    let mut eng = Engine::new(cfg.timing);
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
    for _ in 0..20_000 {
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
    for _ in 0..5000 {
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
    for _ in 0..200_000 {
        eng.tick(&mut rec, &mut src);
    }
    assert_eq!(eng.steps(), [8000, 3000, 0, 0]);
}

#[test]
fn an_emergency_stop_ends_pulses_at_once_and_keeps_the_position() {
    let cfg = EngineConfig {
        tick_hz: HZ,
        timing: StepTiming::default(),
    };
    let mut eng = Engine::new(cfg.timing);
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
    for _ in 0..10_000 {
        eng.tick(&mut rec, &mut src);
    }
    eng.estop(&mut rec);
    let at_stop = rec.events.len();
    for _ in 0..10_000 {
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
    let cfg = EngineConfig {
        tick_hz: HZ,
        timing: StepTiming::default(),
    };
    let (_, a) = run_checked(&cfg, &[[300, 200, 0, 0], [0, 0, 10, 5]], 80.0, 2000.0);
    let (_, b) = run_checked(&cfg, &[[300, 200, 0, 0], [0, 0, 10, 5]], 80.0, 2000.0);
    let (_, c) = run_checked(&cfg, &[[300, 200, 0, 0], [0, 0, 10, 6]], 80.0, 2000.0);
    assert_eq!(a.trace_checksum(), b.trace_checksum());
    assert_ne!(a.trace_checksum(), c.trace_checksum());
}

#[test]
fn a_cubic_joint_segment_ends_exactly_on_its_target() {
    let cfg = EngineConfig {
        tick_hz: HZ,
        timing: StepTiming::default(),
    };
    let mut eng = Engine::new(cfg.timing);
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
    for _ in 0..25_000 {
        rec.now += 1;
        eng.tick(&mut rec, &mut src);
    }
    assert_eq!(eng.steps(), [1500, -700, 30, 0]);
    check_pins(&rec, cfg.timing);
}

#[test]
fn a_joint_segment_too_fast_for_the_engine_is_refused() {
    let cfg = EngineConfig {
        tick_hz: HZ,
        timing: StepTiming::default(),
    };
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
