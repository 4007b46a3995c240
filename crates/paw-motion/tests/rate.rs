//! The engine at the boards' step rate: four axes at 100 000 steps/s each, uncapped and on
//! time; dual-edge drivers at twice that; driver timing from nanoseconds; and the simulation's
//! skipped quiet ticks equal to ticking each one.

mod common;

use common::*;
use paw_hal::{Driver, DriverTiming, StepTiming, AXES};
use paw_motion::*;

/// 400 steps/mm on X, Y and Z (E moves alongside, outside the path).
fn fine_axes(v_max: f32, accel: f32) -> Resume {
    Resume {
        v_max,
        accel,
        jerk: 0.0,
        v_exit: 0.0,
        path_per_step: [1.0 / 400.0, 1.0 / 400.0, 1.0 / 400.0, 0.0],
    }
}

/// Steps per second of axis `k` over its cruise: steps between the middle 80 % of its step edges
/// divided by their time.
fn cruise_rate(rec: &Recorder, timing: &[StepTiming; AXES], k: usize) -> f64 {
    let edges = step_edges(rec, timing, k);
    let (a, b) = (edges.len() / 10, edges.len() * 9 / 10);
    (b - a) as f64 / ((edges[b] - edges[a]) as f64 / f64::from(HZ))
}

#[test]
fn four_axes_at_100_000_steps_per_second_each_run_uncapped_with_every_step_on_time() {
    let cfg = EngineConfig::uniform(HZ, Driver::A4988.timing().ticks(HZ));
    // 250 mm/s per axis at 400 steps/mm: the path (X, Y, Z) at 250·√3 mm/s.
    let (v, a) = (250.0 * 3f32.sqrt(), 20_000.0 * 3f32.sqrt());
    let n = 100_000; // 250 mm per axis
    let l = fine_axes(v * 0.999_99, a);
    let seg = plan_linear(
        &cfg,
        [0; AXES],
        &LinearMove {
            index: 0,
            target: [n; AXES],
            limits: l,
            v_entry: 0.0,
        },
    )
    .unwrap();
    let d = 250.0 * 3f64.sqrt();
    let want = d / f64::from(l.v_max) + f64::from(l.v_max) / f64::from(a);
    let planned = seg.duration_ticks() as f64 / f64::from(cfg.profile_hz());
    assert!(
        (planned - want).abs() <= 2.0 / f64::from(cfg.profile_hz()),
        "planned {planned} s against d/v + v/a = {want} s: capped"
    );
    let (rec, _) = run_checked_with(&cfg, &[[n; AXES]], l);
    check_pins(&rec, &cfg.timing);
    for k in 0..AXES {
        let rate = cruise_rate(&rec, &cfg.timing, k);
        assert!(
            (rate - 99_999.0).abs() < 20.0,
            "axis {k} cruises at {rate} steps/s"
        );
    }
}

#[test]
fn a_dual_edge_driver_steps_on_both_edges_at_up_to_twice_the_rate() {
    let timing = DriverTiming {
        dual_edge: true,
        ..Driver::Tmc2209Standalone.timing()
    };
    let cfg = EngineConfig::uniform(HZ, timing.ticks(HZ));
    assert_eq!(cfg.max_step_rate(0), 200_000.0);
    let l = fine_axes(450.0 * 3f32.sqrt(), 40_000.0);
    let target = [60_000, -60_000, 60_000, 0];
    let (rec, _) = run_checked_with(&cfg, &[target], l);
    check_pins(&rec, &cfg.timing);
    assert_eq!(pin_position(&rec, &cfg.timing), target);
    let rate = cruise_rate(&rec, &cfg.timing, 0);
    assert!(
        (rate - 180_000.0).abs() < 200.0,
        "cruises at {rate} steps/s"
    );
    // Half the pin writes of a pulse per step: one toggle.
    let writes = rec
        .events
        .iter()
        .filter(|(_, e)| matches!(e, Pin::StepHigh(0) | Pin::StepLow(0)))
        .count();
    assert_eq!(writes, 60_000);
}

#[test]
fn driver_timing_in_nanoseconds_rounds_up_to_whole_ticks() {
    for (driver, mhz_ticks) in [
        (Driver::A4988, (1, 1)),
        (Driver::Drv8825, (2, 1)),
        (Driver::Tmc2209Standalone, (1, 1)),
    ] {
        let t = driver.timing();
        // At the boards' 5 µs tick every datasheet figure fits one tick.
        let at_board = t.ticks(HZ);
        assert_eq!(
            (at_board.pulse_ticks, at_board.dir_setup_ticks),
            (1, 1),
            "{driver:?}"
        );
        assert_eq!(at_board.max_rate_hz(HZ), 100_000.0);
        // At a 1 MHz tick the DRV8825's 1.9 µs pulse takes two.
        let fast = t.ticks(1_000_000);
        assert_eq!(
            (fast.pulse_ticks, fast.dir_setup_ticks),
            mhz_ticks,
            "{driver:?}"
        );
        assert!(u32::from(fast.pulse_ticks) * 1000 >= t.pulse_ns);
        assert!(u32::from(fast.dir_setup_ticks) * 1000 >= t.dir_setup_ns);
    }
    let slow = DriverTiming {
        pulse_ns: 12_000,
        dir_setup_ns: 5_001,
        dual_edge: false,
    };
    let t = slow.ticks(HZ);
    assert_eq!((t.pulse_ticks, t.dir_setup_ticks), (3, 2));
    assert_eq!(t.max_rate_hz(HZ), HZ as f64 / 6.0);
}

/// Runs `moves` through a [`LocalMotion`], each tick or skipping the quiet ones.
fn run_port(moves: &[([i32; AXES], Resume)], skip: bool) -> (Recorder, u32, [i32; AXES], u64) {
    let cfg = EngineConfig::uniform(HZ, StepTiming::default());
    let mut port = LocalMotion::new(Engine::with_timing(cfg.timing));
    let mut rec = Recorder::default();
    let mut at = [0i64; AXES];
    for (i, (target, l)) in moves.iter().enumerate() {
        let mv = LinearMove {
            index: i as u32,
            target: *target,
            limits: *l,
            v_entry: 0.0,
        };
        let seg = plan_linear(&cfg, at, &mv).unwrap();
        at = target.map(|t| i64::from(t) << 32);
        port.enqueue(seg).unwrap();
    }
    let total = 3_000_000;
    let mut rounds = 0;
    if skip {
        port.run(&mut rec, total, |r, n| {
            r.now += n;
            rounds += 1;
        });
    } else {
        for _ in 0..total {
            rec.now += 1;
            port.tick(&mut rec);
        }
    }
    port.engine(|e, _| (rec, e.trace_checksum(), e.steps(), rounds))
}

#[test]
fn skipping_quiet_ticks_gives_the_same_pins_at_the_same_ticks_as_ticking_each() {
    let moves = [
        ([4000, -1500, 300, 20], limits(120.0, 3000.0)),
        (
            [-200, 800, 0, 0],
            Resume {
                jerk: 50_000.0,
                ..limits(80.0, 2000.0)
            },
        ),
        ([0, 0, -40, 0], limits(5.0, 100.0)),
    ];
    let (a, sum_a, steps_a, _) = run_port(&moves, false);
    let (b, sum_b, steps_b, rounds) = run_port(&moves, true);
    assert!(
        rounds < 300_000,
        "{rounds} ticks or skips for 3 000 000 ticks"
    );
    assert_eq!(steps_a, [0, 0, -40, 0]);
    assert_eq!(steps_a, steps_b);
    assert_eq!(sum_a, sum_b);
    assert_eq!(a.events, b.events, "every pin write at the same tick");
}

/// The pin writes of one move after `idle` ticks at rest, timed from the move's first tick.
fn after_idle(idle: u64) -> Vec<(u64, Pin)> {
    let cfg = EngineConfig::uniform(HZ, StepTiming::default());
    let mut port = LocalMotion::new(Engine::with_timing(cfg.timing));
    let mut rec = Recorder::default();
    port.run(&mut rec, idle, |r, n| r.now += n);
    let mv = LinearMove {
        index: 0,
        target: [3000, -2000, 0, 0],
        limits: limits(100.0, 2000.0),
        v_entry: 0.0,
    };
    port.enqueue(plan_linear(&cfg, [0; AXES], &mv).unwrap())
        .unwrap();
    port.run(&mut rec, 1_000_000, |r, n| r.now += n);
    rec.events.iter().map(|&(t, e)| (t - idle, e)).collect()
}

#[test]
fn a_move_after_hours_at_rest_steps_as_one_after_a_moment() {
    // 2³² ticks and more: the step times' wrapping compare must not age out (6 h at 200 kHz).
    let soon = after_idle(8);
    assert!(soon.len() > 5000);
    assert_eq!(after_idle(5_000_000_000), soon);
    assert_eq!(after_idle((1 << 31) + 8), soon);
}
