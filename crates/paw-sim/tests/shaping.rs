//! Input shaping on a resonant axis: the step engine with each shaper against none, the
//! carriage a damped spring behind the motor, and the vibration left after the move measured
//! from the carriage — beside the impulse tables' theory. Every move still ends on its step.

use heapless::Deque;
use paw_hal::{StepTiming, AXES};
use paw_motion::shaper::{Impulses, Shape, ShaperKind, Shaping, Taps};
use paw_motion::*;
use paw_sim::{Carriage, RecordingPins, SIM_TICK_HZ};

/// 640 steps/mm (8× microstepping on a 16-tooth GT2 pulley): a step is 1.6 µm, far below the
/// vibration measured.
const STEPS_PER_MM: f64 = 640.0;
const RES_HZ: f64 = 42.0;
const ZETA: f64 = 0.08;

fn cfg() -> EngineConfig {
    EngineConfig::uniform(SIM_TICK_HZ, StepTiming::default())
}

/// What one run leaves: the final steps, the carriage's swing about them once the motor's
/// last step is made (the free ring-down's amplitude, mm), how many ticks the machine read as
/// running after the planned motion ended, and the tick of the last step.
struct Run {
    steps: [i32; AXES],
    swing_mm: f64,
    tail_ticks: u64,
    shaped_end: u64,
}

/// A sharp move on X: `mm` at 60 mm/s and 5000 mm/s² (12 ms of acceleration: its start and
/// end ring together), on a carriage at `res_hz`, shaped by `taps`.
fn run(taps: Taps, res_hz: f64, targets: &[[i32; AXES]]) -> Run {
    let cfg = cfg();
    let mut eng = Engine::with_timing(cfg.timing);
    let mut shaping = Shaping::new();
    assert!(shaping.set_taps(0, taps, &[0; AXES]));
    assert!(shaping.set_taps(1, taps, &[0; AXES]));
    let mut pins = RecordingPins::default();
    pins.carriages[0] = Some(Carriage::new(res_hz, ZETA, 0.0, SIM_TICK_HZ));
    pins.carriages[1] = Some(Carriage::new(res_hz, ZETA, 0.0, SIM_TICK_HZ));
    let mut q: Deque<Segment, 4> = Deque::new();
    let limits = Resume {
        v_max: 60.0,
        accel: 5000.0,
        jerk: 0.0,
        v_exit: 0.0,
        path_per_step: [1.0 / STEPS_PER_MM as f32; 4],
    };
    let mut from = [0i64; AXES];
    for (i, t) in targets.iter().enumerate() {
        let mv = LinearMove {
            index: i as u32,
            target: *t,
            limits,
            v_entry: 0.0,
        };
        let seg = plan_linear(&cfg, from, &mv).unwrap();
        from = t.map(|s| i64::from(s) << 32);
        q.push_back(seg).unwrap();
    }
    let (mut planned_end, mut last_step) = (None, 0);
    let mut tail_ticks = 0;
    let mut before = pins.position;
    for tick in 1..=SIM_TICK_HZ as u64 * 3 {
        pins.advance(1);
        eng.tick_shaped(&mut pins, &mut q, &mut shaping);
        if pins.position != before {
            last_step = tick;
            before = pins.position;
        }
        if planned_end.is_none() && eng.current().is_none() && q.is_empty() {
            planned_end = Some(tick);
        }
        if planned_end.is_some() && eng.state() == EngineState::Running {
            tail_ticks += 1;
        }
        if eng.state() == EngineState::Idle && planned_end.is_some() {
            assert!(shaping.settled());
            break;
        }
    }
    // The carriage's free ring-down about the motor's last step, every run alike.
    let swing = |k: usize| {
        let c = pins.carriages[k].unwrap();
        c.swing(pins.position[k] as f64) / STEPS_PER_MM
    };
    let swing_mm = swing(0).max(swing(1));
    Run {
        steps: eng.steps(),
        swing_mm,
        tail_ticks,
        shaped_end: last_step,
    }
}

fn taps(kind: ShaperKind) -> Taps {
    Taps::for_axis(kind, RES_HZ, ZETA, cfg().profile_hz()).unwrap()
}

#[test]
fn every_shaper_ends_each_move_on_its_exact_target_step() {
    let targets = [[12_800, 0, 0, 0], [12_800, 7_001, 0, 0], [-3, -5, 0, 0]];
    for kind in ShaperKind::ALL {
        let r = run(taps(kind), RES_HZ, &targets);
        assert_eq!(r.steps, [-3, -5, 0, 0], "{kind:?}");
        // The machine reads as running until the shaped motion has stood still: the last
        // impulse's delay after the planned motion, give or take a sample.
        let span = u64::from(taps(kind).span()) * u64::from(SUBTICKS);
        assert!(
            r.tail_ticks >= span && r.tail_ticks <= span + 3 * 64,
            "{kind:?}: {} ticks of tail for a span of {span}",
            r.tail_ticks
        );
        assert!(r.shaped_end > 0);
    }
}

#[test]
fn each_weight_table_sums_to_exactly_one_and_its_delays_fit_the_history() {
    for kind in ShaperKind::ALL {
        for f in [12.5, 20.0, 42.0, 97.3, 250.0] {
            for z in [0.0, 0.05, 0.1, 0.3] {
                match Taps::for_axis(kind, f, z, cfg().profile_hz()) {
                    Ok(t) => {
                        assert_eq!(t.weights().iter().sum::<u32>(), 1 << 16, "{kind:?} {f}");
                        assert_eq!(t.delays()[0], 0);
                        assert!(t.span() <= shaper::MAX_DELAY);
                    }
                    Err(shaper::ShaperError::TooLow { min_mhz }) => {
                        assert!(f64::from(min_mhz) > f * 1000.0, "{kind:?} {f}: {min_mhz}");
                        assert!(
                            Taps::for_axis(kind, f64::from(min_mhz) / 1000.0, z, 25_000).is_ok()
                        );
                    }
                    Err(e) => panic!("{kind:?} {f} {z}: {e}"),
                }
            }
        }
    }
    for bad in [f64::NAN, 0.0, -3.0, f64::INFINITY] {
        assert!(Impulses::new(ShaperKind::Zv, bad, 0.1).is_err());
    }
    for bad in [f64::NAN, -0.1, 1.0, 2.0] {
        assert!(Impulses::new(ShaperKind::Zv, 42.0, bad).is_err());
    }
}

/// The swing after a sharp move on X alone, unshaped and with `kind`, on a carriage at
/// `res_hz` (the shaper tuned to 42 Hz), and the theory's ratio.
fn reduction(kind: ShaperKind, res_hz: f64, targets: &[[i32; AXES]]) -> (f64, f64, f64) {
    let none = run(Taps::OFF, res_hz, targets).swing_mm;
    let shaped = run(taps(kind), res_hz, targets).swing_mm;
    let theory = Impulses::new(kind, RES_HZ, ZETA)
        .unwrap()
        .residual(res_hz, ZETA);
    (none, shaped, theory)
}

#[test]
fn at_the_tuned_frequency_every_shaper_leaves_a_twentieth_of_the_vibration_or_less() {
    let sharp = [[12_800, 0, 0, 0]];
    // A 90° corner: 20 mm on X, then 20 mm on Y (each from standstill).
    let corner = [[12_800, 0, 0, 0], [12_800, 12_800, 0, 0]];
    for kind in ShaperKind::ALL {
        for (what, targets) in [("move", &sharp[..]), ("corner", &corner[..])] {
            let (none, shaped, theory) = reduction(kind, RES_HZ, targets);
            println!(
                "{kind:?} {what} at 42 Hz: none {none:.5} mm, shaped {shaped:.6} mm: {:.1}x \
                 (theory: {:.4} of it left)",
                none / shaped,
                theory
            );
            assert!(none > 0.02, "the unshaped move must ring: {none}");
            assert!(none / shaped >= 20.0, "{kind:?} {what}: {none} -> {shaped}");
            // What is left is the theory's (steps and delays in whole ticks leave 0.3 %).
            assert!(
                shaped / none < theory + 0.003,
                "{kind:?} {what}: {shaped} of {none}"
            );
        }
    }
}

#[test]
fn twenty_percent_off_the_tuned_frequency_every_shaper_but_zv_leaves_a_quarter_or_less() {
    let sharp = [[12_800, 0, 0, 0]];
    for kind in ShaperKind::ALL {
        for res in [RES_HZ * 0.8, RES_HZ * 1.2] {
            let (none, shaped, theory) = reduction(kind, res, &sharp);
            println!(
                "{kind:?} at {res:.1} Hz: none {none:.5} mm, shaped {shaped:.6} mm: {:.1}x \
                 (theory: {:.4} of it left)",
                none / shaped,
                theory
            );
            // ZV alone is narrow: it leaves about a quarter there (its theory's 0.28 and 0.26).
            if kind != ShaperKind::Zv {
                assert!(
                    none / shaped >= 4.0,
                    "{kind:?} at {res}: {none} -> {shaped}"
                );
            }
            let measured = shaped / none;
            assert!(
                (measured - theory).abs() < 0.1 * theory + 0.003,
                "{kind:?} at {res}: {measured} left, the theory says {theory}"
            );
        }
    }
}

#[test]
fn how_long_the_machine_stood_before_a_move_changes_none_of_its_steps() {
    // A board runs its idle ticks, a simulation skips them: the history must not age while
    // everything stands, or the samples fall elsewhere in the move and the steps move.
    let cfg = cfg();
    let checksum = |idle: u64| {
        let mut eng = Engine::with_timing(cfg.timing);
        let mut shaping = Shaping::new();
        assert!(shaping.set_taps(0, taps(ShaperKind::TwoHumpEi), &[0; AXES]));
        let mut pins = RecordingPins::default();
        let mut q: Deque<Segment, 4> = Deque::new();
        for _ in 0..idle {
            eng.tick_shaped(&mut pins, &mut q, &mut shaping);
        }
        let mv = LinearMove {
            index: 0,
            target: [3_001, 0, 0, 0],
            limits: Resume {
                v_max: 60.0,
                accel: 5000.0,
                jerk: 0.0,
                v_exit: 0.0,
                path_per_step: [1.0 / STEPS_PER_MM as f32; 4],
            },
            v_entry: 0.0,
        };
        q.push_back(plan_linear(&cfg, eng.position(), &mv).unwrap())
            .unwrap();
        for _ in 0..SIM_TICK_HZ {
            eng.tick_shaped(&mut pins, &mut q, &mut shaping);
        }
        assert_eq!(eng.steps()[0], 3_001);
        eng.trace_checksum()
    };
    let first = checksum(0);
    for idle in [1, 7, 8, 63, 64, 1_001, 77_777] {
        assert_eq!(checksum(idle), first, "after {idle} idle ticks");
    }
}
