//! Control that acts now, whatever the board's queue holds: stop, hold, e-stop and the feed
//! override against the realtime simulated board, read back from its step trace. The board's
//! tick clock is the wall clock, so the tick of each request is known and the pulses must
//! change within 50 ms of it (plus the deceleration the acceleration limit needs).

mod common;

use common::script::{Clocked, Script};
use paw_gcode::{job, parse_program, MachineConfig};
use paw_host::operator::Operator;
use paw_host::{stream, Silent, SIM_TICK_HZ};
use paw_proto::msg::{MachineState, Status};

/// X's resolution and acceleration limit in the default machine.
const STEPS_PER_MM: f64 = 80.0;
const ACCEL: f64 = 2000.0;

/// Board ticks in `ms` milliseconds.
fn ticks(ms: f64) -> u64 {
    (ms * f64::from(SIM_TICK_HZ) / 1000.0) as u64
}

/// What a scripted run left: the final status, the board, and the tick of the first request.
struct Run {
    status: Status,
    interrupted: bool,
    board: paw_sim::SimBoard,
    request: u64,
}

impl Run {
    fn new(gcode: &str, events: &[(u64, Operator)]) -> Self {
        Self::on(Clocked::start(), gcode, events)
    }

    /// `gcode` on a board whose buttons are pressed at `presses` (button, s of board time);
    /// the request tick is the first press's.
    fn pressed(gcode: &str, presses: &[(u16, f64)]) -> Self {
        Self::pressed_in(&MachineConfig::default(), gcode, presses)
    }

    /// [`Run::pressed`] on the machine `cfg`.
    fn pressed_in(cfg: &MachineConfig, gcode: &str, presses: &[(u16, f64)]) -> Self {
        let at: Vec<(u16, u64)> = presses
            .iter()
            .map(|&(b, s)| (b, (s * f64::from(SIM_TICK_HZ)) as u64))
            .collect();
        let first = at[0].1;
        let b = Clocked::with(move |board| {
            for (button, tick) in at {
                board.pins.press(button, tick);
            }
        });
        let mut r = Self::configured(b, cfg, gcode, &[]);
        r.request = first;
        r
    }

    fn on(b: Clocked, gcode: &str, events: &[(u64, Operator)]) -> Self {
        Self::configured(b, &MachineConfig::default(), gcode, events)
    }

    fn configured(
        mut b: Clocked,
        cfg: &MachineConfig,
        gcode: &str,
        events: &[(u64, Operator)],
    ) -> Self {
        let prog = parse_program("control.gcode", gcode, cfg);
        assert!(prog.errors.is_empty(), "{:?}", prog.errors);
        let job = job::build(&prog, cfg, SIM_TICK_HZ);
        let script = Script::on_board(events, &b);
        let (status, interrupted) = stream(&mut b.client, &job, &Silent, &script).unwrap();
        // The board's own time of the request: on a loaded machine its clock lags the wall's.
        let request = script.fired_ticks.borrow().first().copied().unwrap_or(0);
        Self {
            status,
            interrupted,
            board: b.finish(),
            request,
        }
    }

    fn trace(&self) -> &[(u64, u8, bool)] {
        self.board.pins.trace.as_deref().unwrap()
    }

    /// X's position at every board tick.
    fn x(&self) -> Vec<i64> {
        common::position_per_tick(self.trace(), 0, self.board.pins.now)
    }

    /// The tick of X's last step.
    fn last_step(&self) -> u64 {
        self.trace()
            .iter()
            .filter(|t| t.1 == 0)
            .map(|t| t.0)
            .max()
            .unwrap()
    }

    /// X's speed (mm/s) over the `ms` milliseconds from tick `at`.
    fn speed(&self, x: &[i64], at: u64, ms: f64) -> f64 {
        let (a, b) = (at as usize, (at + ticks(ms)) as usize);
        (x[b] - x[a]) as f64 / STEPS_PER_MM / (ms / 1000.0)
    }

    /// X ran at `from` mm/s just before the request and at `to` once 50 ms and the change of
    /// speed at the limit had passed; within the limit throughout, every step accounted for.
    fn assert_speed_changed(&self, from: f64, to: f64) {
        self.assert_speed_changed_in(from, to, braking_ms((from - to).abs()));
    }

    /// [`Run::assert_speed_changed`] for a change that takes `brake` ms.
    fn assert_speed_changed_in(&self, from: f64, to: f64, brake: f64) {
        let x = self.x();
        let before = self.speed(&x, self.request - ticks(30.0), 20.0);
        let after = self.speed(&x, self.request + ticks(50.0 + brake), 20.0);
        assert!(
            (before - from).abs() < 0.3,
            "before: {before} mm/s, not {from}"
        );
        assert!((after - to).abs() < 0.3, "after: {after} mm/s, not {to}");
        self.assert_within_the_acceleration_limit();
        self.assert_position_is_the_report();
    }

    /// No step faster than the acceleration limit allows, anywhere in the trace.
    fn assert_within_the_acceleration_limit(&self) {
        let x = self.x();
        let window = ticks(2.5) as usize;
        let dt = window as f64 / f64::from(SIM_TICK_HZ);
        let bound = ACCEL * STEPS_PER_MM * dt * dt + 4.0;
        let worst = common::largest_second_difference(&x, window) as f64;
        assert!(worst <= bound, "acceleration: {worst} > {bound}");
    }

    /// A stop or hold at the request: idle with nothing queued in the end, no step after the
    /// braking from `v` mm/s that began within 50 ms, none faster than the limit allows.
    fn assert_stood_after_braking(&self, v: f64) {
        assert!(self.interrupted);
        assert_eq!(
            (self.status.state, self.status.queue_depth),
            (MachineState::Idle, 0)
        );
        assert!(self.last_step() <= self.request + ticks(50.0 + braking_ms(v)));
        self.assert_within_the_acceleration_limit();
        self.assert_position_is_the_report();
    }

    /// A hold at the request and a start 1 s later on `G1 X20`: X stood from `stood` ms after
    /// the hold to the start, moved again by `moving` ms, ended on its target, within the
    /// acceleration limit, every step accounted for.
    fn assert_held_then_resumed(&self, stood: f64, moving: f64) {
        assert!(!self.interrupted);
        assert_eq!(self.status.steps[0], 20 * 80, "the move ends on its target");
        let x = self.x();
        let at = |ms: f64| x[(self.request + ticks(ms)) as usize];
        // Standing between the hold's stop and the start.
        assert_eq!(at(stood), at(990.0));
        assert!(at(moving) > at(990.0));
        self.assert_within_the_acceleration_limit();
        self.assert_position_is_the_report();
    }

    /// The board stands where it says and where its pins are: every step accounted for.
    fn assert_position_is_the_report(&self) {
        assert_eq!(i64::from(self.status.steps[0]), self.board.pins.position[0]);
        // Every pulse once, on a move one way.
        assert_eq!(
            self.board.pins.pulses[0] as i64,
            self.board.pins.position[0].abs()
        );
    }
}

/// A 10 s move on X at 10 mm/s and 60 short ones behind it: the board's queue stays full.
fn full_queue() -> String {
    let mut g = String::from("G1 X100 F600\n");
    for i in 1..=60 {
        g.push_str(&format!("G1 X{:.1}\n", 100.0 - f64::from(i) * 0.1));
    }
    g
}

/// The deceleration from `v` mm/s at the limit, ms, and 1 ms of slack for the ticks' rounding.
fn braking_ms(v: f64) -> f64 {
    v / ACCEL * 1000.0 + 1.0
}

#[test]
fn an_estop_behind_a_full_queue_stops_the_pulses_within_50_ms() {
    let r = Run::new(&full_queue(), &[(1000, Operator::EStop)]);
    assert!(r.interrupted);
    assert_eq!(r.status.state, MachineState::EStop);
    let late = r.last_step() as f64 - r.request as f64;
    assert!(
        late <= ticks(50.0) as f64,
        "last step {:.1} ms after the request",
        late / f64::from(SIM_TICK_HZ) * 1000.0
    );
    r.assert_position_is_the_report();
}

#[test]
fn a_stop_behind_a_full_queue_brakes_at_the_limit_within_50_ms_and_leaves_the_board_idle() {
    let r = Run::new(&full_queue(), &[(1000, Operator::Stop)]);
    r.assert_stood_after_braking(10.0);
}

#[test]
fn a_hold_behind_a_full_queue_stands_within_50_ms_and_a_stop_then_ends_the_job() {
    let r = Run::new(
        &full_queue(),
        &[(1000, Operator::Hold), (1500, Operator::Stop)],
    );
    // Nothing moved after the hold's deceleration: the stop added no step.
    r.assert_stood_after_braking(10.0);
}

#[test]
fn feed_50_behind_a_full_queue_halves_the_running_move_within_50_ms() {
    let r = Run::new(
        &full_queue(),
        &[(1000, Operator::Feed(50)), (1400, Operator::Stop)],
    );
    r.assert_speed_changed(10.0, 5.0);
}

#[test]
fn feed_50_and_150_on_one_long_move_change_its_step_rate_within_50_ms_at_the_limit() {
    for (pct, expected) in [(50u8, 10.0), (150, 30.0)] {
        // 40 mm at 20 mm/s; the override 1 s in.
        let r = Run::new("G1 X40 F1200\n", &[(1000, Operator::Feed(pct))]);
        assert!(!r.interrupted);
        assert_eq!(r.status.steps[0], 40 * 80, "the move ends on its target");
        r.assert_speed_changed(20.0, expected);
    }
}

#[test]
fn feed_50_and_150_on_one_jerk_limited_move_change_its_step_rate_within_50_ms_at_the_limits() {
    let cfg = MachineConfig::from_toml("m.toml", "[axis.x]\nmax_jerk = 20000\n").unwrap();
    for (pct, expected) in [(50u8, 10.0), (150, 30.0)] {
        let r = Run::configured(
            Clocked::start(),
            &cfg,
            "G1 X40 F1200\n",
            &[(1000, Operator::Feed(pct))],
        );
        assert!(!r.interrupted);
        assert_eq!(r.status.steps[0], 40 * 80, "the move ends on its target");
        // A change of 10 mm/s at 20 000 mm/s³ (the acceleration limit not reached): 2√(Δv/J).
        r.assert_speed_changed_in(
            20.0,
            expected,
            2.0 * (10.0f64 / 20_000.0).sqrt() * 1000.0 + 1.0,
        );
    }
}

#[test]
fn a_stop_during_m400_brakes_within_50_ms() {
    let r = Run::new("G1 X20 F600\nM400\nG1 X0\n", &[(1000, Operator::Stop)]);
    r.assert_stood_after_braking(10.0);
    assert!(r.status.steps[0] < 20 * 80);
}

#[test]
fn an_estop_during_the_final_wait_stops_the_pulses_within_50_ms() {
    let r = Run::new("G1 X20 F600\n", &[(1000, Operator::EStop)]);
    assert!(r.interrupted);
    assert_eq!(r.status.state, MachineState::EStop);
    assert!(r.last_step() <= r.request + ticks(50.0));
    r.assert_position_is_the_report();
}

#[test]
fn an_estop_during_an_m0_pause_latches_and_nothing_after_it_runs() {
    let r = Run::new("G1 X5 F600\nM0\nG1 X20\n", &[(1000, Operator::EStop)]);
    assert!(r.interrupted);
    assert_eq!(r.status.state, MachineState::EStop);
    assert_eq!(r.status.steps[0], 5 * 80, "the move after M0 never ran");
    r.assert_position_is_the_report();
}

#[test]
fn a_stop_while_a_stop_is_braking_can_still_become_an_estop() {
    // Esc, then Esc again: the second is an e-stop even while the first stop waits.
    let r = Run::new(
        "G1 X100 F3000\n",
        &[(500, Operator::Stop), (505, Operator::EStop)],
    );
    assert!(r.interrupted);
    assert_eq!(r.status.state, MachineState::EStop);
    r.assert_position_is_the_report();
}

#[test]
fn the_estop_button_stops_the_pulses_and_the_spindle_in_the_profile_tick_it_closes_and_latches() {
    let r = Run::pressed(
        "M3 S500\nG1 X100 F600\nG1 X0\n",
        &[(paw_hal::switch::ESTOP, 1.0)],
    );
    assert_eq!(r.status.state, MachineState::EStop);
    // The engine reads the buttons every profile tick (8 step ticks).
    let late = r.last_step().saturating_sub(r.request);
    assert!(late <= 8, "last step {late} ticks after the button");
    let off = r
        .board
        .pins
        .tool_changes
        .iter()
        .find(|c| c.0 >= r.request && c.1 == paw_hal::Tool::Spindle && c.2 == 0)
        .expect("the spindle went off");
    assert!(
        off.0 <= r.request + 8,
        "spindle off {} ticks late",
        off.0 - r.request
    );
    assert!(r.status.steps[0] > 0 && r.status.steps[0] < 100 * 80);
    r.assert_position_is_the_report();
}

#[test]
fn the_hold_and_start_buttons_hold_at_the_limit_and_resume_to_the_exact_end() {
    use paw_hal::switch::{CYCLE_START, FEED_HOLD};
    let r = Run::pressed("G1 X20 F600\n", &[(FEED_HOLD, 0.5), (CYCLE_START, 1.5)]);
    r.assert_held_then_resumed(50.0 + braking_ms(10.0), 1050.0);
}

#[test]
fn feed_50_on_one_second_moves_halves_the_running_one_within_50_ms() {
    // Ten 10 mm moves at 10 mm/s in a line: the override meets one in its middle.
    let g: String = (1..=10).map(|i| format!("G1 X{} F600\n", i * 10)).collect();
    let r = Run::new(&g, &[(1500, Operator::Feed(50)), (2500, Operator::Stop)]);
    r.assert_speed_changed(10.0, 5.0);
}

#[test]
fn a_stop_during_a_homing_cycle_brakes_within_50_ms_and_leaves_the_board_idle() {
    // X's switch 100 mm away at the 500 mm/min seek: 12 s of seeking.
    let cfg = MachineConfig::from_toml("m.toml", "[axis.x]\nendstop = \"min\"\n").unwrap();
    let sim = paw_gcode::config::SimConfig {
        endstops: paw_gcode::config::SimEndstops {
            x: Some(-100.0),
            ..Default::default()
        },
        ..Default::default()
    };
    let b = Clocked::in_machine(sim, |_| {});
    let r = Run::configured(b, &cfg, "G28 X\n", &[(1000, Operator::Stop)]);
    r.assert_stood_after_braking(500.0 / 60.0);
    assert!(r.status.steps[0] < 0 && r.status.steps[0] > -20 * 80);
}

/// X shaped by a 2-hump EI at 42 Hz (its last impulse 36 ms after the first), with pressure
/// advance on E (every axis 10 ms late).
fn shaped() -> MachineConfig {
    MachineConfig::from_toml(
        "m.toml",
        "pressure_advance = 0.04\n[axis.x]\nshaper = \"2hump_ei\"\nshaper_freq_hz = 42.0\n",
    )
    .unwrap()
}

/// The shaping's whole delay on X, ms: its last impulse and the advance's half window.
const SHAPED_MS: f64 = 36.0 + 10.0;

#[test]
fn with_x_shaped_an_estop_still_stops_the_pulses_within_50_ms() {
    // The e-stop is not shaped: the pulses end at once, the machine stands where they ended.
    let r = Run::configured(
        Clocked::start(),
        &shaped(),
        &full_queue(),
        &[(1000, Operator::EStop)],
    );
    assert_eq!(r.status.state, MachineState::EStop);
    assert!(r.last_step() <= r.request + ticks(50.0));
    r.assert_position_is_the_report();
}

#[test]
fn with_x_shaped_a_hold_stands_after_the_braking_and_the_shapers_tail_and_resumes_exactly() {
    use paw_hal::switch::{CYCLE_START, FEED_HOLD};
    let presses = [(FEED_HOLD, 0.5), (CYCLE_START, 1.5)];
    let r = Run::pressed_in(&shaped(), "G1 X20 F600\n", &presses);
    // The stop is shaped like any motion: it stands once the braking and the tail have run,
    // and a weighted mean of accelerations within the limit is within it.
    r.assert_held_then_resumed(50.0 + braking_ms(10.0) + SHAPED_MS, 1100.0);
}

#[test]
fn with_x_shaped_a_stop_leaves_the_board_idle_only_once_the_tail_has_run() {
    let r = Run::configured(
        Clocked::start(),
        &shaped(),
        &full_queue(),
        &[(1000, Operator::Stop)],
    );
    assert!(r.interrupted);
    assert_eq!(
        (r.status.state, r.status.queue_depth),
        (MachineState::Idle, 0)
    );
    assert!(r.last_step() <= r.request + ticks(50.0 + braking_ms(10.0) + SHAPED_MS));
    // Idle means standing: nothing stepped after the status said so.
    r.assert_within_the_acceleration_limit();
    r.assert_position_is_the_report();
}
