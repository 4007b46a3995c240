//! What the engine tests share: a pin recorder with step-tick times, the checked runner that
//! compares every step with the engine's continuous profile, and the driver-timing checks.
#![allow(dead_code)] // each test file uses its own part

use heapless::Deque;
use paw_hal::{StepDir, StepTiming, SwitchInputs, Tool, ToolOutputs, AXES};
use paw_motion::*;

/// One pin write.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Pin {
    /// Step pin high.
    StepHigh(usize),
    /// Step pin low.
    StepLow(usize),
    /// Direction pin.
    Dir(usize, bool),
    /// Drivers enabled.
    Enabled(bool),
}

/// Every pin write with the step tick it happened in.
#[derive(Default)]
pub struct Recorder {
    pub now: u64,
    pub events: Vec<(u64, Pin)>,
}

/// The axes of a mask, in order.
fn axes_of(mask: u8) -> impl Iterator<Item = usize> {
    (0..AXES).filter(move |k| mask & (1 << k) != 0)
}

impl StepDir for Recorder {
    fn set_steps(&mut self, mask: u8, levels: u8) {
        for axis in axes_of(mask) {
            let pin = if levels & (1 << axis) != 0 {
                Pin::StepHigh(axis)
            } else {
                Pin::StepLow(axis)
            };
            self.events.push((self.now, pin));
        }
    }
    fn set_dirs(&mut self, mask: u8, positive: u8) {
        for axis in axes_of(mask) {
            let pin = Pin::Dir(axis, positive & (1 << axis) != 0);
            self.events.push((self.now, pin));
        }
    }
    fn set_enabled(&mut self, enabled: bool) {
        self.events.push((self.now, Pin::Enabled(enabled)));
    }
    fn set_microstep(&mut self, _axis: usize, _levels: u8) {}
}

impl ToolOutputs for Recorder {
    fn set_tool(&mut self, _tool: Tool, _value: u16) {}
}

impl SwitchInputs for Recorder {
    fn switches(&mut self) -> u16 {
        0
    }
    fn wired(&self) -> u16 {
        0
    }
}

/// The boards' step rate.
pub const HZ: u32 = 200_000;

/// Speed and acceleration limits on a machine of 80 steps/mm on X and Y, 400 on Z.
pub fn limits(v_max: f32, accel: f32) -> Resume {
    Resume {
        v_max,
        accel,
        jerk: 0.0,
        v_exit: 0.0,
        path_per_step: [1.0 / 80.0, 1.0 / 80.0, 1.0 / 400.0, 0.0],
    }
}

/// A move of 500 mm on X and 150 on Y at 200 mm/s, 3000 mm/s² (an S-curve with `jerk` > 0),
/// planned from rest at 0 for `cfg`.
pub fn long_move(cfg: &EngineConfig, jerk: f32) -> Segment {
    let mv = LinearMove {
        index: 0,
        target: [40_000, -12_000, 0, 0],
        limits: Resume {
            jerk,
            ..limits(200.0, 3000.0)
        },
        v_entry: 0.0,
    };
    plan_linear(cfg, [0; AXES], &mv).unwrap()
}

/// The engine's continuous profile of one phase at profile time `tau` (profile ticks into the
/// phase, real), relative to the phase's start, in 2⁻³² steps:
/// v τ + a τ(τ−1)/2 + j τ(τ−1)(τ−2)/6 + rem·τ/N — the polynomial whose values at whole ticks
/// are the forward differences' sums — plus what the jerk's remainder has added by then
/// (exact at whole ticks, along the chord between them).
pub fn continuous(c: &Coef, big_n: u32, tau: f64) -> f64 {
    let (v, a, j) = (c.v as f64, c.a as f64, c.j as f64);
    let plain = Coef { jrem: 0, ..*c };
    let carried = |t: u32| (c.position(big_n, t) - plain.position(big_n, t)) as f64;
    let lo = (tau.max(0.0).floor() as u32).min(big_n);
    let hi = (lo + 1).min(big_n);
    let f = (tau - f64::from(lo)).clamp(0.0, 1.0);
    v * tau
        + a * tau * (tau - 1.0) / 2.0
        + j * tau * (tau - 1.0) * (tau - 2.0) / 6.0
        + f64::from(c.rem) * tau / f64::from(big_n)
        + carried(lo)
        + f * (carried(hi) - carried(lo))
}

/// How far the step ticks' linear interpolation may be from the profile within a phase, in
/// 2⁻³² steps: a chord's sag over one profile tick (|q̈|/8) and the step ticks' rounding to
/// 2⁻²⁴ steps over a profile tick's eight (2¹¹ of 2⁻³²), a millionth of a step.
fn interpolation_slack(c: &Coef, n: u32) -> f64 {
    let last = c.a as f64 + c.j as f64 * f64::from(n);
    (c.a as f64).abs().max(last.abs()) / 8.0 + 4096.0
}

/// Runs `moves` one after another from rest on `cfg` (jerk 0: trapezoids), checking that every
/// step comes within one step tick after the continuous profile crosses its half-step (never
/// before it), and that each move ends exactly on its target.
pub fn run_checked(
    cfg: &EngineConfig,
    moves: &[[i32; AXES]],
    v_max: f32,
    accel: f32,
    jerk: f32,
) -> (Recorder, Engine) {
    let l = Resume {
        jerk,
        ..limits(v_max, accel)
    };
    run_checked_with(cfg, moves, l)
}

/// [`run_checked`] with the moves' limits and path geometry given whole.
pub fn run_checked_with(
    cfg: &EngineConfig,
    moves: &[[i32; AXES]],
    l: Resume,
) -> (Recorder, Engine) {
    let mut eng = Engine::with_timing(cfg.timing);
    let mut rec = Recorder::default();
    let mut src: Deque<Segment, 4> = Deque::new();
    let sub = f64::from(SUBTICKS);
    for (i, target) in moves.iter().enumerate() {
        let mv = LinearMove {
            index: i as u32,
            target: *target,
            limits: l,
            v_entry: 0.0,
        };
        let seg = plan_linear(cfg, eng.position(), &mv).unwrap();
        let start = eng.position();
        src.push_back(seg).unwrap();
        let mut base: [i128; AXES] = core::array::from_fn(|k| i128::from(start[k]));
        for p in 0..PHASES {
            let big_n = seg.ticks[p];
            for f in 0..big_n * SUBTICKS {
                rec.now += 1;
                let before = rec.events.len();
                eng.tick(&mut rec, &mut src);
                let tau = f64::from(f + 1) / sub;
                for &(_, ev) in &rec.events[before..] {
                    let k = match ev {
                        Pin::StepHigh(k) => k,
                        Pin::StepLow(k) if cfg.timing[k].dual_edge => k,
                        _ => continue,
                    };
                    let c = &seg.coef[p][k];
                    let slack = interpolation_slack(c, big_n);
                    let positive = i64::from(target[k]) << 32 > start[k];
                    let half = if positive { -0.5 } else { 0.5 };
                    // The half-step just crossed, relative to the phase's start.
                    let thr =
                        ((i128::from(eng.steps()[k]) << 32) - base[k]) as f64 + half * 4294967296.0;
                    let now = continuous(c, big_n, tau);
                    let prev = continuous(c, big_n, tau - 1.0 / sub);
                    if positive {
                        assert!(now >= thr - slack, "axis {k} step at {tau} before its time");
                        assert!(
                            prev < thr + slack,
                            "axis {k} step at {tau} more than a tick late"
                        );
                    } else {
                        assert!(now < thr + slack, "axis {k} step at {tau} before its time");
                        assert!(
                            prev >= thr - slack,
                            "axis {k} step at {tau} more than a tick late"
                        );
                    }
                }
            }
            for (b, c) in base.iter_mut().zip(&seg.coef[p]) {
                *b += c.distance(big_n);
            }
        }
        // A marker tick lets a zero-length segment load and finish.
        if seg.duration_ticks() == 0 {
            for _ in 0..SUBTICKS {
                rec.now += 1;
                eng.tick(&mut rec, &mut src);
            }
        }
        assert_eq!(eng.steps(), *target, "move {i} ends exactly on its target");
    }
    (rec, eng)
}

/// Pulse widths, gaps and direction set-up as each axis' timing says, from the pin record: a
/// rising-edge driver's pulse is exactly `pulse_ticks` high and at least as long low; a
/// dual-edge driver's every level lasts at least `pulse_ticks`; every step edge comes at least
/// `dir_setup_ticks` after the last direction change.
pub fn check_pins(rec: &Recorder, timing: &[StepTiming; AXES]) {
    let mut last_dir = [None::<u64>; AXES];
    let mut last_edge = [None::<(u64, bool)>; AXES];
    for &(t, ev) in &rec.events {
        let (k, high) = match ev {
            Pin::Dir(k, _) => {
                last_dir[k] = Some(t);
                continue;
            }
            Pin::StepHigh(k) => (k, true),
            Pin::StepLow(k) => (k, false),
            Pin::Enabled(_) => continue,
        };
        let w = u64::from(timing[k].pulse_ticks);
        let steps = high || timing[k].dual_edge;
        if steps {
            if let Some(d) = last_dir[k] {
                let setup = u64::from(timing[k].dir_setup_ticks);
                assert!(
                    t >= d + setup,
                    "axis {k}: step edge at {t} inside the direction set-up"
                );
            }
        }
        if let Some((e, was_high)) = last_edge[k] {
            assert_ne!(was_high, high, "axis {k}: two edges the same way");
            if !timing[k].dual_edge && !high {
                assert_eq!(t - e, w, "axis {k}: pulse width at {t}");
            } else {
                assert!(
                    t - e >= w,
                    "axis {k}: level shorter than the driver's minimum at {t}"
                );
            }
        } else {
            assert!(high, "axis {k}: the first edge falls");
        }
        last_edge[k] = Some((t, high));
    }
}

/// The position a driver would reach from the pins alone: each step edge (rising, or either for
/// a dual-edge driver) moves one step the way its direction pin shows.
pub fn pin_position(rec: &Recorder, timing: &[StepTiming; AXES]) -> [i32; AXES] {
    let mut dir = [None::<bool>; AXES];
    let mut pos = [0; AXES];
    for &(_, ev) in &rec.events {
        let k = match ev {
            Pin::Dir(k, d) => {
                dir[k] = Some(d);
                continue;
            }
            Pin::StepHigh(k) => k,
            Pin::StepLow(k) if timing[k].dual_edge => k,
            _ => continue,
        };
        pos[k] += if dir[k].expect("a step before any direction was set") {
            1
        } else {
            -1
        };
    }
    pos
}

/// Step edges of axis `k` in the record (what its driver counts).
pub fn step_edges(rec: &Recorder, timing: &[StepTiming; AXES], k: usize) -> Vec<u64> {
    rec.events
        .iter()
        .filter(|(_, e)| *e == Pin::StepHigh(k) || (timing[k].dual_edge && *e == Pin::StepLow(k)))
        .map(|&(t, _)| t)
        .collect()
}
