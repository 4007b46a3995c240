//! Pressure advance on the melt model: the flow out of the nozzle against the flow the moves
//! ask for, with K = the melt's lag against K = 0, at speed steps and at a corner; E's final
//! steps exact, retracts left alone.

use heapless::Deque;
use paw_hal::{StepTiming, AXES};
use paw_motion::shaper::{Advance, Shape, Shaping};
use paw_motion::*;
use paw_sim::{Melt, SIM_TICK_HZ};

const LAG_S: f64 = 0.04;
/// 80 steps/mm on X and Y, 400 on E.
const PER_STEP: [f32; 4] = [1.0 / 80.0, 1.0 / 80.0, 1.0 / 400.0, 1.0 / 400.0];

fn cfg() -> EngineConfig {
    EngineConfig::uniform(SIM_TICK_HZ, StepTiming::default())
}

/// What a run gives: the final steps, the flow error (∫|flow − asked| over ∫asked), and E's
/// fastest step rate (steps/s, over 1 ms).
struct Flow {
    steps: [i32; AXES],
    error: f64,
    peak_rate: f64,
}

/// Runs `moves` (targets, mm/s) from rest with pressure advance `adv`, E's melt lagging
/// `LAG_S`: the flow out of the nozzle beside the flow the planned E asks for at the moment
/// the nozzle is there (the planned motion's, as late as the advance delays every axis).
fn run(adv: Advance, moves: &[([i32; AXES], f32)]) -> Flow {
    let cfg = cfg();
    let mut eng = Engine::with_timing(cfg.timing);
    let mut shaping = Shaping::new();
    assert!(shaping.set_advance(adv, &[0; AXES]));
    let mut pins = paw_sim::RecordingPins::default();
    let mut melt = Melt::new(LAG_S, 0.0, SIM_TICK_HZ);
    let mut q: Deque<Segment, 8> = Deque::new();
    let mut from = [0i64; AXES];
    for (i, (t, v)) in moves.iter().enumerate() {
        let mv = LinearMove {
            index: i as u32,
            target: *t,
            limits: Resume {
                v_max: *v,
                accel: 2000.0,
                jerk: 0.0,
                v_exit: 0.0,
                path_per_step: PER_STEP,
            },
            v_entry: 0.0,
        };
        q.push_back(plan_linear(&cfg, from, &mv).unwrap()).unwrap();
        from = t.map(|s| i64::from(s) << 32);
    }
    let delay = adv.delay() as usize;
    let sub = u64::from(SUBTICKS);
    let profile_hz = f64::from(cfg.profile_hz());
    let mut planned_e: Vec<i64> = vec![0];
    let (mut err, mut asked) = (0.0, 0.0);
    let mut e_at_ms: Vec<i32> = vec![0];
    for tick in 1..=u64::from(SIM_TICK_HZ) * 10 {
        pins.advance(1);
        melt.advance(pins.position[3] as f64, 1);
        eng.tick_shaped(&mut pins, &mut q, &mut shaping);
        if tick % 200 == 0 {
            e_at_ms.push(eng.steps()[3]);
        }
        if tick % sub == 0 {
            planned_e.push(eng.position()[3]);
            let p = planned_e.len() - 1;
            // The planned E velocity `delay` profile ticks ago, steps/s.
            let want = if p > delay {
                let d = planned_e[p - delay] - planned_e[p - delay - 1];
                d as f64 / 4294967296.0 * profile_hz
            } else {
                0.0
            };
            err += (melt.flow(pins.position[3] as f64) - want).abs();
            asked += want.abs();
        }
        if eng.state() == EngineState::Idle && q.is_empty() && tick > 1000 {
            // Let the melt catch up with the last of the motion.
            if melt.flow(pins.position[3] as f64).abs() < 1.0 {
                break;
            }
        }
    }
    let peak_rate = e_at_ms
        .windows(2)
        .map(|w| f64::from((w[1] - w[0]).abs()) * 1000.0)
        .fold(0.0, f64::max);
    assert!(shaping.settled());
    Flow {
        steps: eng.steps(),
        error: err / asked,
        peak_rate,
    }
}

fn k(k_s: f64, smooth_s: f64) -> Advance {
    Advance::new(k_s, smooth_s, cfg().profile_hz()).unwrap()
}

/// 0.05 mm of filament per mm of path (400 steps/mm on E, 80 on X and Y).
fn extrude(x: i32, y: i32) -> i32 {
    let mm = (f64::from(x) / 80.0).hypot(f64::from(y) / 80.0);
    (mm * 0.05 * 400.0).round() as i32
}

#[test]
fn with_k_at_the_melts_lag_the_flow_error_at_speed_steps_and_a_corner_is_a_fifth_or_less() {
    // Slow, fast, slow along X; then a 90° corner onto Y.
    let mut e = 0;
    let mut at = [0, 0];
    let mut moves = Vec::new();
    for (dx, dy, v) in [
        (800, 0, 20.0),
        (2400, 0, 80.0),
        (800, 0, 20.0),
        (0, 1600, 60.0),
    ] {
        at = [at[0] + dx, at[1] + dy];
        e += extrude(dx, dy);
        moves.push(([at[0], at[1], 0, e], v));
    }
    let off = run(Advance::OFF, &moves);
    for smooth in [0.005, 0.02, 0.04] {
        let on = run(k(LAG_S, smooth), &moves);
        println!(
            "smooth {smooth} s: flow error {:.4} without, {:.4} with K = {LAG_S}: {:.1}x less; \
             E's fastest rate {:.0} / {:.0} steps/s",
            off.error,
            on.error,
            off.error / on.error,
            off.peak_rate,
            on.peak_rate
        );
        assert_eq!(on.steps, off.steps, "E ends on its exact step");
        assert_eq!(on.steps[3], e);
        assert!(
            off.error / on.error >= 5.0,
            "smooth {smooth}: {} -> {}",
            off.error,
            on.error
        );
    }
}

#[test]
fn a_retract_and_a_prime_are_not_advanced() {
    // E alone back 2 mm and forward again: no X or Y moves, so the advance adds nothing and
    // the steps are those without it (only delayed with every axis).
    let moves = [([0, 0, 0, -800], 30.0), ([0, 0, 0, 0], 30.0)];
    let off = run(Advance::OFF, &moves);
    let on = run(k(LAG_S, 0.02), &moves);
    assert_eq!(on.steps, off.steps);
    assert!(
        (on.peak_rate - off.peak_rate).abs() <= 1000.0,
        "{} against {}",
        on.peak_rate,
        off.peak_rate
    );
}

#[test]
fn pressure_advance_outside_its_range_is_refused() {
    let hz = cfg().profile_hz();
    assert!(Advance::new(-0.1, 0.04, hz).is_none());
    assert!(Advance::new(1.5, 0.04, hz).is_none());
    assert!(Advance::new(0.04, f64::NAN, hz).is_none());
    assert!(
        Advance::new(0.04, 0.0, hz).is_none(),
        "a window below one sample"
    );
    assert!(
        Advance::new(0.04, 1.0, hz).is_none(),
        "a window beyond the history"
    );
    assert_eq!(Advance::new(0.0, 0.04, hz), Some(Advance::OFF));
}
