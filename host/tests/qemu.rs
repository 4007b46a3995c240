//! End to end: the real firmware binary in QEMU (STM32F405) ↔ the real `paw` over a
//! pseudo-terminal. Final steps and the step-trace checksum must equal the host's simulation.
//!
//! Needs `qemu-system-arm` (`cargo xtask test` installs it when missing). QEMU runs SysTick in
//! real time, so these runs take their planned machine time; they compare step counts and
//! checksums, never wall-clock rates.

mod common;

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use common::{load_program, paw};
use paw_gcode::job;
use paw_gcode::MachineConfig;
use paw_host::Client;
use paw_host::SerialTransport;
use paw_host::{simulate, SIM_TICK_HZ};
use paw_proto::msg::{Command, ErrorCode, LinearMove, MachineState};
use paw_proto::transport::Transport;
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use xtask::qemu::{build_firmware, Qemu};

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn firmware() -> PathBuf {
    build_firmware(&repo()).expect("firmware builds")
}

/// One emulated board at a time: on a 2-core machine parallel QEMUs starve each other's
/// real-time SysTick and every run gets slower.
static ONE_AT_A_TIME: std::sync::Mutex<()> = std::sync::Mutex::new(());

fn boot() -> (Qemu, std::sync::MutexGuard<'static, ()>) {
    let guard = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let q = Qemu::start(&firmware(), Duration::from_secs(20))
        .expect("qemu-system-arm starts (cargo xtask test installs it)");
    (q, guard)
}

/// Streams `file` to a fresh emulated board with `paw send`; returns (steps, checksum).
fn send_to_qemu(file: &str) -> ([i64; 4], u64) {
    let (q, _one) = boot();
    let report = std::env::temp_dir().join(format!(
        "paw-qemu-{}-{}.json",
        std::process::id(),
        Path::new(file).file_stem().unwrap().to_string_lossy()
    ));
    let o = paw(&[
        "send",
        file,
        "--port",
        &q.pty,
        "--quiet",
        "--report",
        report.to_str().unwrap(),
    ]);
    assert!(
        o.status.success(),
        "{file}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&report).unwrap()).unwrap();
    let st = &v["final_position_steps"];
    (
        ["x", "y", "z", "e"].map(|k| st[k].as_i64().unwrap()),
        v["trace_checksum"].as_u64().unwrap(),
    )
}

fn simulated(file: &str) -> ([i64; 4], u64) {
    let cfg = MachineConfig::default();
    let prog = load_program(Path::new(file), &cfg, false).unwrap();
    let s = simulate(&job::build(&prog, &cfg, SIM_TICK_HZ)).unwrap();
    (s.steps.map(i64::from), u64::from(s.trace_checksum))
}

#[test]
fn the_weld_example_on_the_emulated_board_matches_the_host_simulation_exactly() {
    let file = repo().join("examples/weld.gcode").display().to_string();
    assert_eq!(send_to_qemu(&file), simulated(&file));
}

#[test]
fn the_s_curve_example_on_the_emulated_board_matches_the_host_simulation_exactly() {
    // Jerk-limited moves (M871): the same f32 S-curve solve on the MCU as on the host.
    let file = repo().join("examples/scurve.gcode").display().to_string();
    assert_eq!(send_to_qemu(&file), simulated(&file));
}

#[test]
fn a_probing_move_runs_as_a_cycle_on_the_emulated_board_and_matches_the_simulation() {
    // QEMU models no GPIO inputs, so the firmware wires no switches there: the probe never
    // changes, G38.3 runs to its target (no error), and the moves after it go on from there.
    let text = "G1 X2 Y1 F3000\nG38.3 Z-1.5 F300\nG91 G1 X1 Z1 F1200\nG90 G38.3 X0 F600\nG1 Y0\n";
    let file = std::env::temp_dir().join(format!("paw-qemu-probe-{}.gcode", std::process::id()));
    std::fs::write(&file, text).unwrap();
    let file = file.display().to_string();
    assert_eq!(send_to_qemu(&file), simulated(&file));
}

#[test]
fn shaped_axes_and_pressure_advance_on_the_emulated_board_match_the_host_simulation_exactly() {
    // 2-hump EI on X and Y (four impulses), MZV on Z, pressure advance on E: the interrupt's
    // fixed-point shaping is the same code on both, so the same steps at the same ticks.
    let moves = "G1 X8 Y3 E0.4 F6000\nG1 Y-4 Z0.6 E0.5\nG1 E-1 F2400\nG1 X-6 Y0 Z0 E0.9 F4800\n\
                 G1 X0 E0.3\n";
    let shaped = format!("G21 G90 M83\nM593 X Y F42 D0.08 P5\nM593 Z F60 P2\nM900 K0.04\n{moves}");
    let file = temp_gcode("shaped", &shaped).display().to_string();
    let board = send_to_qemu(&file);
    assert_eq!(board, simulated(&file));
    // And the shaping ran: without it the same moves end on the same steps by other ticks.
    let plain = temp_gcode("plain", &format!("G21 G90 M83\n{moves}"))
        .display()
        .to_string();
    let unshaped = simulated(&plain);
    assert_eq!(unshaped.0, board.0);
    assert_ne!(unshaped.1, board.1);
}

#[test]
fn random_moves_on_the_emulated_board_match_the_host_simulation_exactly() {
    let mut rng = StdRng::seed_from_u64(6);
    let mut text = String::from("G21 G90\n");
    for _ in 0..40 {
        let (x, y, z) = (
            rng.random_range(-5.0..5.0),
            rng.random_range(-5.0..5.0),
            rng.random_range(0.0..1.0),
        );
        text.push_str(&format!(
            "G1 X{x:.3} Y{y:.3} Z{z:.3} E{:.3} F{}\n",
            rng.random_range(0.0..2.0),
            rng.random_range(1000..9000)
        ));
    }
    let file = std::env::temp_dir().join(format!("paw-qemu-random-{}.gcode", std::process::id()));
    std::fs::write(&file, text).unwrap();
    let file = file.display().to_string();
    assert_eq!(send_to_qemu(&file), simulated(&file));
}

#[test]
fn garbage_corrupt_frames_and_bad_moves_get_errors_and_the_board_keeps_running_right() {
    let (q, _one) = boot();
    let t = Duration::from_secs(10);
    // Garbage and a corrupted frame straight onto the serial line first.
    let mut raw = SerialTransport::open(&q.pty, 115_200).unwrap();
    raw.write_all(&[
        0x13, 0x37, 0xff, 0x00, 0x05, 0x30, 0x00, 0x99, 0x98, 0x00, 0x00,
    ])
    .unwrap();
    raw.write_all(&[0x42; 200]).unwrap();
    raw.write_all(&[0x00]).unwrap();
    drop(raw);
    let start = Instant::now();
    let mut client = Client::new(SerialTransport::open(&q.pty, 115_200).unwrap());
    client.connect(t).unwrap();
    println!("boot-to-handshake (after garbage): {:?}", start.elapsed());
    let bad = [
        Command::Move(LinearMove {
            target: [i32::MAX, 0, 0, 0],
            feed: 1_000_000,
            ramp: 0,
            entry: 0,
            exit: 0,
        }),
        Command::Move(LinearMove {
            target: [1000, 0, 0, 0],
            feed: 0,
            ramp: 0,
            entry: 0,
            exit: 0,
        }),
        Command::Dwell { ms: u32::MAX },
    ];
    // Each in its own session: after a refusal the board refuses the rest of a session.
    for c in bad {
        client.send(c, t).unwrap();
        client.wait_idle().unwrap();
        client.connect(t).unwrap();
    }
    client
        .send(
            Command::Move(LinearMove {
                target: [2000, -1000, 0, 0],
                feed: 3_000_000,
                ramp: 0,
                entry: 0,
                exit: 0,
            }),
            t,
        )
        .unwrap();
    let s = client.wait_idle().unwrap();
    let codes: Vec<ErrorCode> = client.errors.iter().map(|e| e.1).collect();
    assert_eq!(
        codes,
        [
            ErrorCode::OutOfRange,
            ErrorCode::OutOfRange,
            ErrorCode::OutOfRange
        ]
    );
    assert_eq!(s.state, MachineState::Idle);
    // Default axes: 80 full steps/mm × 16.
    assert_eq!(s.steps, [2560, -1280, 0, 0]);
}

#[test]
fn the_emulated_board_answers_the_handshake_soon_after_boot() {
    let (q, _one) = boot();
    let started = q.started;
    let mut client = Client::new(SerialTransport::open(&q.pty, 115_200).unwrap());
    let info = client.connect(Duration::from_secs(10)).unwrap();
    let took = started.elapsed();
    println!("boot-to-handshake: {took:?}");
    assert_eq!((info.tick_hz, info.axes), (200_000, 4));
}

/// Runs `paw send FILE --port PTY --report` against a board already running; returns the
/// report.
fn send_report(pty: &str, file: &Path, tag: &str) -> serde_json::Value {
    let report = std::env::temp_dir().join(format!("paw-qemu-{}-{tag}.json", std::process::id()));
    let o = paw(&[
        "send",
        file.to_str().unwrap(),
        "--port",
        pty,
        "--quiet",
        "--report",
        report.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    serde_json::from_str(&std::fs::read_to_string(&report).unwrap()).unwrap()
}

fn temp_gcode(tag: &str, text: &str) -> PathBuf {
    let file = std::env::temp_dir().join(format!("paw-qemu-{}-{tag}.gcode", std::process::id()));
    std::fs::write(&file, text).unwrap();
    file
}

#[test]
fn thousands_of_short_fast_moves_end_on_the_same_steps_under_qemu_without_a_dead_stop() {
    let mut text = String::from("G21 G90\nG1 X0 F12000\n");
    for i in 1..=2000 {
        text.push_str(&format!("G1 X{:.1}\n", f64::from(i) * 0.1));
    }
    let file = temp_gcode("short", &text);
    let (q, _one) = boot();
    let r = send_report(&q.pty, &file, "short");
    let st = &r["final_position_steps"];
    let steps = ["x", "y", "z", "e"].map(|k| st[k].as_i64().unwrap());
    assert_eq!(steps, [200 * 80, 0, 0, 0]);
    assert_eq!(steps, simulated(file.to_str().unwrap()).0);
    // The board plans every move to be able to stop: a stop the link forces is a decelerated
    // one, counted. The emulated UART outruns the motion, so only the first move (sent before
    // its successor could be) may end at standstill — unless the machine running QEMU and paw
    // is too busy to keep the emulated board's wall-clock time: that shows as retransmits
    // (acks too late), and then the queue may starve too, which only costs time.
    println!(
        "starved stops under QEMU: {}, retransmits {}",
        r["starved"], r["retransmits"]
    );
    if r["retransmits"].as_u64() == Some(0) {
        assert!(r["starved"].as_u64().unwrap() <= 1, "{r}");
    }
}

#[test]
fn a_relative_move_after_a_job_continues_from_where_the_board_stands() {
    let first = temp_gcode("rel-a", "G21 G90\nG1 X10 F3000\n");
    let second = temp_gcode("rel-b", "G91\nG1 X5 F3000\n");
    let (q, _one) = boot();
    send_report(&q.pty, &first, "rel-a");
    let r = send_report(&q.pty, &second, "rel-b");
    assert_eq!(r["start_position_mm"]["x"].as_f64(), Some(10.0));
    assert_eq!(r["final_position_mm"]["x"].as_f64(), Some(15.0));
    assert_eq!(r["final_position_steps"]["x"].as_i64(), Some(15 * 80));
}
