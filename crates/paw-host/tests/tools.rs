//! Tool outputs in step with the motion: set exactly between the moves where they stand in the
//! file, never stalling them; laser power that follows the speed; RC servo pulses.

mod common;

use std::sync::atomic::{AtomicBool, Ordering};

use paw_gcode::{job, parse_program, MachineConfig};
use paw_hal::Tool;
use paw_host::{stream, Silent, SIM_TICK_HZ};
use paw_sim::SimBoard;

fn run(text: &str, cfg: &MachineConfig) -> SimBoard {
    let prog = parse_program("t.gcode", text, cfg);
    assert!(prog.errors.is_empty(), "{:?}", prog.errors);
    let job = job::build(&prog, cfg, SIM_TICK_HZ);
    let (mut client, stop, h) = common::sim_board(false, true);
    stream(&mut client, &job, &Silent, &AtomicBool::new(false)).unwrap();
    stop.store(true, Ordering::Relaxed);
    let b = h.join().unwrap();
    assert!(client.errors.is_empty(), "{:?}", client.errors);
    b
}

fn changes(b: &SimBoard, tool: Tool) -> Vec<(u64, u16)> {
    b.pins
        .tool_changes
        .iter()
        .filter(|c| c.1 == tool)
        .map(|c| (c.0, c.2))
        .collect()
}

fn steps(b: &SimBoard, axis: u8, positive: bool) -> Vec<u64> {
    let t = b.pins.trace.as_ref().unwrap();
    t.iter()
        .filter(|s| s.1 == axis && s.2 == positive)
        .map(|s| s.0)
        .collect()
}

#[test]
fn the_weld_torch_goes_on_after_the_approach_and_off_after_the_circles_last_step() {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../examples/weld.gcode"
    ))
    .unwrap();
    let b = run(&text, &MachineConfig::default());
    let torch = changes(&b, Tool::Spindle);
    assert_eq!(torch.iter().map(|c| c.1).collect::<Vec<_>>(), [65_535, 0]);
    let (on, off) = (torch[0].0, torch[1].0);
    let t = b.pins.trace.as_ref().unwrap();
    // Z10 → Z2 ends before the torch goes on; the circle is the X/Y steps until Z rises again.
    let lowered = t
        .iter()
        .filter(|s| s.1 == 2 && !s.2 && s.0 <= on)
        .map(|s| s.0)
        .max();
    let lifted = t
        .iter()
        .filter(|s| s.1 == 2 && s.2 && s.0 > on)
        .map(|s| s.0)
        .min()
        .unwrap();
    let circle: Vec<u64> = t
        .iter()
        .filter(|s| s.1 < 2 && s.0 > on && s.0 < lifted)
        .map(|s| s.0)
        .collect();
    assert!(lowered.is_some() && !circle.is_empty());
    assert!(on < circle[0], "on at {on}, circle from {}", circle[0]);
    // Nothing of the circle before the torch: no X/Y step between the lowering and `on`.
    assert!(!t
        .iter()
        .any(|s| s.1 < 2 && s.0 > lowered.unwrap() && s.0 <= on));
    let last = *circle.last().unwrap();
    assert!(
        last <= off && off < lifted,
        "off at {off}: circle to {last}, lift at {lifted}"
    );
}

#[test]
fn m280_sends_the_servo_its_pulse_width_in_queue_order() {
    let cfg = MachineConfig::from_toml(
        "paw.toml",
        "[servo.0]\nmin_us = 1000\nmax_us = 2000\nmin_deg = 0\nmax_deg = 180\n",
    )
    .unwrap();
    let b = run("G1 X1 F600\nM280 P0 S90\nG1 X2\nM280 P0 S0\n", &cfg);
    let servo = changes(&b, Tool::Servo(0));
    assert_eq!(servo.iter().map(|c| c.1).collect::<Vec<_>>(), [1500, 1000]);
    // Between the moves: after the first millimetre's last step.
    let x = steps(&b, 0, true);
    assert!(x[79] <= servo[0].0 && servo[0].0 < x[80]);
    let mut text = paw_sim::tool_row(Tool::Servo(0), 1500);
    assert_eq!((text.0.as_str(), text.1.as_str()), ("servo0", "1500"));
    text = paw_sim::tool_row(Tool::Spindle, 32_768);
    assert_eq!(text.1, "0.5000");
}

#[test]
fn a_tool_change_between_two_moves_does_not_stop_them() {
    let b = run(
        "G1 X10 F3000\nM106 S128\nG1 X20\n",
        &MachineConfig::default(),
    );
    let fan = changes(&b, Tool::Fan);
    assert_eq!(fan.len(), 1);
    let x = steps(&b, 0, true);
    // At 50 mm/s and 80 steps/mm a step every 50 ticks: around the fan change, no gap longer.
    let i = x.iter().position(|&t| t >= fan[0].0).unwrap();
    let gaps: Vec<u64> = x[i - 5..i + 5].windows(2).map(|w| w[1] - w[0]).collect();
    assert!(
        gaps.iter().all(|&g| g <= 51),
        "gaps around the change: {gaps:?}"
    );
}

#[test]
fn laser_mode_power_follows_the_speed_and_is_off_at_standstill() {
    let b = run(
        "M4 S1000\nG1 X10 F600\nG1 X20 F600\nM5\n",
        &MachineConfig::default(),
    );
    let power = changes(&b, Tool::Spindle);
    let values: Vec<u16> = power.iter().map(|c| c.1).collect();
    // Off while standing, rising through the acceleration, full at cruise, falling, off.
    assert_eq!(values[0], 0);
    let peak = *values.iter().max().unwrap();
    assert!(peak >= 64_880, "full power at cruise, within 1 %: {peak}");
    assert!(
        values.iter().any(|&v| v > 6_553 && v < 58_981),
        "{values:?}"
    );
    assert_eq!(*values.last().unwrap(), 0);
    let x = steps(&b, 0, true);
    let full = power.iter().find(|c| c.1 == peak).unwrap().0;
    assert!(full > x[0], "full power only once moving");
    // The two moves join at full speed: the power does not dip between them.
    let join = x[799];
    assert!(
        !power
            .iter()
            .any(|c| c.0 > join - 40 && c.0 < join + 40 && c.1 < 60_000),
        "{power:?}"
    );
}

#[test]
fn servo_and_spindle_codes_refuse_what_the_machine_cannot_do() {
    let cfg =
        MachineConfig::from_toml("paw.toml", "[servo.1]\nmin_deg = -90\nmax_deg = 90\n").unwrap();
    for (text, col, what) in [
        ("M280 P0 S10\n", 6, "servo 0 is not configured"),
        ("M280 P1 S120\n", 9, "outside servo 1's range"),
        ("M280 P9 S0\n", 6, "not one of 0…3"),
        ("M280 S0\n", 1, "needs P"),
        ("M106 S300\n", 6, "outside 0…255"),
        ("M3 S-5\n", 4, "zero or more"),
    ] {
        let p = parse_program("t.gcode", text, &cfg);
        assert_eq!(p.errors.len(), 1, "{text}");
        let e = &p.errors[0];
        assert!(e.col == col && e.msg.contains(what), "{text}: {e}");
    }
}

#[test]
fn an_emergency_stop_turns_the_spindle_coolant_and_fan_off() {
    let prog_text = "M3 S1000\nM8\nM106\nG1 X10 F600\nM112\n";
    let cfg = MachineConfig::default();
    let prog = parse_program("t.gcode", prog_text, &cfg);
    let job = job::build(&prog, &cfg, SIM_TICK_HZ);
    let (mut client, stop, h) = common::sim_board(true, true);
    let (_, interrupted) = stream(&mut client, &job, &Silent, &AtomicBool::new(false)).unwrap();
    stop.store(true, Ordering::Relaxed);
    let b = h.join().unwrap();
    assert!(interrupted);
    for tool in [Tool::Spindle, Tool::CoolantFlood, Tool::Fan] {
        let c = changes(&b, tool);
        assert_eq!(c.last().map(|c| c.1), Some(0), "{tool:?}: {c:?}");
    }
}
