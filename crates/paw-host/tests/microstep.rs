//! Microstepping at the pin: the simulated board (the firmware's device code with recorded pin
//! levels) puts each driver's datasheet levels on the right axis, in queue order, from boot.

mod common;

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use paw_gcode::{job, parse_program, MachineConfig};
use paw_host::{stream, Silent};
use paw_proto::msg::{Axis, AxisConfig, Command, Driver, ErrorCode};
use paw_sim::SimBoard;

const T: Duration = Duration::from_secs(60);

fn axis(k: u8, microstep: u16, driver: Option<Driver>) -> Command {
    Command::ConfigureAxis(AxisConfig {
        axis: Axis(k),
        steps_per_mm_milli: 80_000,
        microstep,
        invert: false,
        max_feed: 6000,
        max_accel: 1000,
        max_jerk: 0,
        soft_limits: None,
        driver,
        pulse_ns: 0,
        dir_setup_ns: 0,
        dual_edge: false,
    })
}

/// One datasheet row: a divisor and its MS1, MS2, MS3 levels.
type Row = (u16, [u8; 3]);

/// MS1..MS3 bits (bit 0 = MS1) from the datasheet's printed rows (MS1 MS2 MS3).
fn bits(row: [u8; 3]) -> u8 {
    row[0] | row[1] << 1 | row[2] << 2
}

#[test]
fn the_board_drives_every_axis_microstep_pins_at_boot_before_any_step() {
    let b = SimBoard::new();
    // The simulated board has A4988s: 1/16 is MS1 MS2 MS3 all high.
    assert_eq!(b.pins.ms, [Some(bits([1, 1, 1])); 4]);
    assert!(b.pins.ms_changes.iter().all(|c| c.0 == 0), "at tick 0");
}

#[test]
fn each_driver_and_divisor_reaches_the_pins_as_its_datasheet_table_says() {
    let tables: [(Driver, &[Row]); 3] = [
        (
            Driver::A4988,
            &[
                (1, [0, 0, 0]),
                (2, [1, 0, 0]),
                (4, [0, 1, 0]),
                (8, [1, 1, 0]),
                (16, [1, 1, 1]),
            ],
        ),
        (
            Driver::Drv8825,
            &[
                (1, [0, 0, 0]),
                (2, [1, 0, 0]),
                (4, [0, 1, 0]),
                (8, [1, 1, 0]),
                (16, [0, 0, 1]),
                (32, [1, 0, 1]),
            ],
        ),
        (
            Driver::Tmc2209Standalone,
            &[
                (8, [0, 0, 0]),
                (16, [1, 1, 0]),
                (32, [1, 0, 0]),
                (64, [0, 1, 0]),
            ],
        ),
    ];
    for (driver, table) in tables {
        for &(divisor, row) in table {
            let (mut client, stop, h) = common::sim_board(false, true);
            client.send(axis(1, divisor, Some(driver)), T).unwrap();
            client.wait_idle().unwrap();
            stop.store(true, Ordering::Relaxed);
            let b = h.join().unwrap();
            assert!(
                client.errors.is_empty(),
                "{driver:?} 1/{divisor}: {:?}",
                client.errors
            );
            assert_eq!(b.pins.ms[1], Some(bits(row)), "{driver:?} 1/{divisor} on Y");
            for k in [0, 2, 3] {
                assert_eq!(
                    b.pins.ms[k],
                    Some(bits([1, 1, 1])),
                    "axis {k} kept its 1/16"
                );
            }
        }
    }
}

#[test]
fn a_divisor_the_driver_cannot_select_is_refused_and_changes_no_pin() {
    let (mut client, stop, h) = common::sim_board(false, true);
    client.send(axis(0, 32, Some(Driver::A4988)), T).unwrap();
    client.wait_idle().unwrap();
    client.connect(T).unwrap(); // a refusal ends what a session may do: start another
    client
        .send(axis(0, 2, Some(Driver::Tmc2209Standalone)), T)
        .unwrap();
    client.wait_idle().unwrap();
    stop.store(true, Ordering::Relaxed);
    let b = h.join().unwrap();
    let codes: Vec<ErrorCode> = client.errors.iter().map(|e| e.1).collect();
    assert_eq!(codes, [ErrorCode::UnsupportedMicrostep; 2]);
    assert_eq!(b.pins.ms_changes.len(), 4, "only the boot-time levels");
}

#[test]
fn m350_z2_switches_only_z_pins_and_only_after_the_move_before_it() {
    let cfg = MachineConfig::from_toml(
        "paw.toml",
        "[axis.x]\ndriver = \"a4988\"\n[axis.y]\ndriver = \"a4988\"\n\
         [axis.z]\ndriver = \"a4988\"\n[axis.e]\ndriver = \"a4988\"\n",
    )
    .unwrap();
    let prog = parse_program("t.gcode", "G1 X5 Z1 F3000\nM350 Z2\nG1 Z2 F300\n", &cfg);
    assert!(prog.errors.is_empty(), "{:?}", prog.errors);
    let job = job::build(&prog, &cfg, paw_host::SIM_TICK_HZ);
    let (mut client, stop, h) = common::sim_board(false, true);
    stream(&mut client, &job, &Silent, &AtomicBool::new(false)).unwrap();
    stop.store(true, Ordering::Relaxed);
    let b = h.join().unwrap();
    assert!(client.errors.is_empty(), "{:?}", client.errors);
    let ms = b.pins.ms;
    assert_eq!(
        ms[2],
        Some(bits([1, 0, 0])),
        "Z at half steps (A4988: MS1 high)"
    );
    assert_eq!(
        [ms[0], ms[1], ms[3]],
        [Some(bits([1, 1, 1])); 3],
        "X, Y, E at 1/16"
    );
    // Queue order: Z's pins change after the last step of the first move, before the next.
    let (tick, axis, _) = *b.pins.ms_changes.last().unwrap();
    assert_eq!(axis, 2);
    let trace = b.pins.trace.as_ref().unwrap();
    let first_move_end = trace
        .iter()
        .filter(|s| s.1 == 0)
        .map(|s| s.0)
        .max()
        .unwrap();
    let second_move_start = trace
        .iter()
        .filter(|s| s.0 > tick)
        .map(|s| s.0)
        .min()
        .unwrap();
    assert!(first_move_end <= tick && tick < second_move_start);
    // 1 mm at 1/16 then 1 mm at 1/2 on Z (400 steps/mm at 1/16: 25 full steps/mm): 400 + 50.
    assert_eq!(b.pins.pulses[2], 400 + 50);
}

#[test]
fn a_config_naming_a_driver_refuses_a_divisor_it_cannot_select() {
    let e = MachineConfig::from_toml("paw.toml", "[axis.z]\ndriver = \"a4988\"\nmicrostep = 32\n")
        .unwrap_err();
    assert_eq!(e.key(), Some("axis.z.microstep"), "{e}");
    let e = e.to_string();
    assert!(e.contains("a4988") && e.contains("1, 2, 4, 8, 16"), "{e}");
    let cfg = MachineConfig::from_toml("paw.toml", "[axis.z]\ndriver = \"tmc2209-standalone\"\n")
        .unwrap();
    let prog = parse_program("t.gcode", "M350 Z4\n", &cfg);
    assert_eq!(prog.errors.len(), 1);
    assert!(
        prog.errors[0].to_string().contains("8, 16, 32, 64"),
        "{}",
        prog.errors[0]
    );
}
