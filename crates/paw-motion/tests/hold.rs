//! Feed holds planned ahead of the engine (outside the interrupt's critical section): the same
//! steps at the same ticks as a hold planned at its tick, refused where the copy cannot know the
//! engine's future.

mod common;

use common::*;
use heapless::Deque;
use paw_hal::StepTiming;
use paw_motion::*;

fn cfg() -> EngineConfig {
    EngineConfig::uniform(HZ, StepTiming::default())
}

/// An engine `ticks` step ticks into a move of `jerk` (0: a trapezoid), with its pins and queue.
fn into_move(jerk: f32, ticks: u32) -> (Engine, Recorder, Deque<Segment, 2>) {
    let mut e = Engine::with_timing(cfg().timing);
    let mut rec = Recorder::default();
    let mut q: Deque<Segment, 2> = Deque::new();
    q.push_back(long_move(&cfg(), jerk)).unwrap();
    for _ in 0..ticks {
        rec.now += 1;
        e.tick(&mut rec, &mut q);
    }
    (e, rec, q)
}

fn run(e: &mut Engine, rec: &mut Recorder, q: &mut Deque<Segment, 2>, ticks: u32) {
    for _ in 0..ticks {
        rec.now += 1;
        e.tick(rec, q);
    }
}

#[test]
fn a_hold_planned_ahead_gives_the_steps_of_one_planned_at_its_tick() {
    for (jerk, at_tick) in [
        (0.0, 30_003),
        (0.0, 61_000),
        (40_000.0, 20_005),
        (40_000.0, 52_001),
    ] {
        // Ahead: a copy now, the stop from where the copy is HOLD_AHEAD profile ticks on.
        let (mut e, mut rec, mut q) = into_move(jerk, at_tick);
        let (decel, at) = e.clone().plan_hold_ahead(&cfg()).unwrap();
        assert_eq!(at, e.profile_count() + HOLD_AHEAD + 1);
        assert!(e.hold_at(decel, at));
        run(&mut e, &mut rec, &mut q, 200_000);
        assert_eq!(e.state(), EngineState::Held, "jerk {jerk}");
        // At its tick: run the engine to that profile tick, then hold it the old way.
        let (mut f, mut frec, mut fq) = into_move(jerk, at_tick);
        while f.profile_count() != at - 1 || f.ticks() % u64::from(SUBTICKS) != 0 {
            frec.now += 1;
            f.tick(&mut frec, &mut fq);
        }
        f.begin_hold(f.stop_now(&cfg()));
        let rest = 200_000 - (frec.now - u64::from(at_tick)) as u32;
        run(&mut f, &mut frec, &mut fq, rest);
        assert_eq!(e.steps(), f.steps(), "jerk {jerk}: the same stopping point");
        assert_eq!(
            rec.events, frec.events,
            "jerk {jerk}: every pin at the same tick"
        );
        assert_eq!(e.trace_checksum(), f.trace_checksum());
        check_pins(&rec, &cfg().timing);
    }
}

#[test]
fn a_hold_is_refused_ahead_when_the_move_ends_before_it_or_the_engine_moved_on() {
    // Near its end the move finishes before the copy's HOLD_AHEAD ticks: no prediction.
    let (e, _, _) = into_move(0.0, 40_000);
    let left = e.ticks_left();
    assert!(left > 0);
    let mut near = into_move(0.0, 40_000 + (left as u32 - 2) * SUBTICKS).0;
    assert!(
        !near.profile_ahead(HOLD_AHEAD),
        "the segment ends within the look"
    );
    // A stop handed over after its tick passed is refused, the engine untouched.
    let (decel, at) = e.clone().plan_hold_ahead(&cfg()).unwrap();
    let (mut late, mut rec, mut q) = into_move(0.0, 40_000);
    run(&mut late, &mut rec, &mut q, (HOLD_AHEAD + 2) * SUBTICKS);
    assert!(!late.hold_at(decel, at));
    assert!(!late.hold_pending());
    assert_eq!(late.state(), EngineState::Running);
}
