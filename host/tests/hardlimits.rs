//! Hard limits: a switch that closes while the machine moves stops every pulse within a tick,
//! the board stands in alarm (a new session does not clear it), and `paw send` names the switch
//! and the line.

mod common;

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use common::paw;
use paw_gcode::{job, parse_program, MachineConfig};
use paw_host::{stream, SessionError, Silent, SIM_TICK_HZ};
use paw_proto::msg::{Command, ErrorCode, LinearMove, MachineState};

const CONFIG: &str =
    "hard_limits = true\n[axis.x]\nendstop = \"max\"\n[sim]\nendstops = { x = 50.0 }\n";

#[test]
fn a_move_into_a_limit_switch_stops_within_a_tick_and_the_board_stays_in_alarm() {
    let cfg = MachineConfig::from_toml("paw.toml", CONFIG).unwrap();
    let prog = parse_program("t.gcode", "G1 X10 F3000\nG1 X100\nG1 X0\n", &cfg);
    let job = job::build(&prog, &cfg, SIM_TICK_HZ);
    let (mut client, stop, h) = common::machine_sim_board(false, true, None, cfg.sim.endstops.mm());
    let r = stream(&mut client, &job, &Silent, &AtomicBool::new(false));
    match &r {
        Err(SessionError::Alarm { line, switches }) => {
            assert_eq!((*line, switches.as_str()), (2, "limit_x"));
        }
        other => panic!("expected the alarm, got {other:?}"),
    }
    // A new session does not clear it, and motion is refused.
    client.connect(Duration::from_secs(10)).unwrap();
    let s = client.status(Duration::from_secs(10)).unwrap();
    assert_eq!(s.state, MachineState::Alarm);
    client
        .send(
            Command::Move(LinearMove {
                target: [0; 4],
                feed: 600_000,
                ramp: 0,
                entry: 0,
                exit: 0,
            }),
            Duration::from_secs(10),
        )
        .unwrap();
    client.wait_idle().unwrap();
    stop.store(true, Ordering::Relaxed);
    let b = h.join().unwrap();
    assert_eq!(client.errors.last().map(|e| e.1), Some(ErrorCode::Alarm));
    // The switch closed at X50 (4000 steps); the engine saw it the next tick and emitted
    // nothing after: the last step is the one that reached it.
    let (closed_at, mask) = b.pins.switch_changes[0];
    assert_eq!(mask, paw_hal::switch::LIMIT_X);
    let trace = b.pins.trace.as_ref().unwrap();
    let last = trace.iter().map(|s| s.0).max().unwrap();
    assert!(
        last < closed_at,
        "a step at {last} after the switch closed at {closed_at}"
    );
    assert_eq!(b.pins.position[0], 4000);
    assert_eq!(s.steps[0], 4000);
}

#[test]
fn a_switch_that_is_already_closed_does_not_stop_a_move_away_from_it() {
    // X powers on pressing its min switch (it reads closed at 0 and below): moving away is no
    // closing edge, so nothing trips.
    let cfg = MachineConfig::from_toml(
        "paw.toml",
        "hard_limits = true\n[axis.x]\nendstop = \"min\"\n[sim]\nendstops = { x = 0.0 }\n",
    )
    .unwrap();
    let prog = parse_program("t.gcode", "G1 X5 F3000\n", &cfg);
    let job = job::build(&prog, &cfg, SIM_TICK_HZ);
    let (mut client, stop, h) =
        common::machine_sim_board(false, false, None, cfg.sim.endstops.mm());
    let (s, _) = stream(&mut client, &job, &Silent, &AtomicBool::new(false)).unwrap();
    stop.store(true, Ordering::Relaxed);
    let b = h.join().unwrap();
    assert_eq!((s.state, s.steps[0]), (MachineState::Idle, 400));
    assert_eq!(
        b.pins.switch_changes[0].1,
        paw_hal::switch::LIMIT_X,
        "it was closed"
    );
}

#[test]
fn paw_send_exits_non_zero_naming_the_switch_and_the_line() {
    let dir = std::env::temp_dir();
    let cfg = dir.join(format!("paw-limits-{}.toml", std::process::id()));
    let file = dir.join(format!("paw-limits-{}.gcode", std::process::id()));
    std::fs::write(&cfg, CONFIG).unwrap();
    std::fs::write(&file, "G21\nG1 X80 F6000\n").unwrap();
    let o = paw(&[
        "send",
        file.to_str().unwrap(),
        "--config",
        cfg.to_str().unwrap(),
        "--quiet",
    ]);
    assert_ne!(o.status.code(), Some(0));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains(":2:") && err.contains("limit_x") && err.contains("alarm"),
        "{err}"
    );
}
