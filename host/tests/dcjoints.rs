//! The arm on the board: DC joints closed by the board's own PID at 300 Hz on the simulated
//! rotor and encoder, steppers and RC servos from the same arm file, every joint's range checked
//! before anything moves.

mod common;

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::thread;
use std::time::Duration;

use common::{example, example_with, paw};
use paw_arm::arm::{plan_arm, StepsSection};
use paw_arm::joints::Drive;
use paw_gcode::MachineConfig;
use paw_hal::Tool;
use paw_host::arm::{plan_commands, ArmOutputs, SERVO_FRAME_S};
use paw_host::{Client, SimOptions, SIM_TICK_HZ};
use paw_plan::Trajectory;
use paw_proto::msg::{Command, ErrorCode, JointConfig, JointEnds, JointSegment};
use paw_proto::transport::memory_pair;
use paw_sim::SimBoard;

const T: Duration = Duration::from_secs(60);

fn stderr(o: &std::process::Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// `paw plan arm ARM --send --config CFG --report`: the report.
fn send_arm(arm: &str, cfg: &str) -> serde_json::Value {
    let report = std::env::temp_dir().join(format!(
        "paw-dc-{}-{:x}.json",
        std::process::id(),
        (arm.len() * 31 + cfg.len()) ^ cfg.bytes().map(usize::from).sum::<usize>()
    ));
    let r = report.display().to_string();
    let o = paw(&[
        "plan", "arm", arm, "--send", "--config", cfg, "--report", &r,
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    serde_json::from_str(&std::fs::read_to_string(&report).unwrap()).unwrap()
}

/// The last keypoint's joint angles, degrees, from `paw plan arm --keypoints`.
fn last_keypoint(arm: &str) -> [f64; 3] {
    let o = paw(&["plan", "arm", arm, "--keypoints"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = String::from_utf8_lossy(&o.stdout).into_owned();
    let row: Vec<f64> = text
        .lines()
        .take_while(|l| !l.is_empty())
        .last()
        .unwrap()
        .split(',')
        .map(|x| x.parse().unwrap())
        .collect();
    [row[2], row[3], row[4]]
}

#[test]
fn dc_joints_follow_the_seeds_five_keypoints_within_a_tenth_of_a_degree_at_300_hz() {
    let arm = example("arm-dc.toml");
    let r = send_arm(&arm, &example("arm-dc.machine.toml"));
    let last = last_keypoint(&arm);
    let dc = r["dc_joints"].as_array().unwrap();
    assert_eq!(dc.len(), 3);
    for (j, d) in dc.iter().enumerate() {
        let peak = d["peak_tracking_deg"].as_f64().unwrap();
        assert!(
            peak > 0.0 && peak < 0.1,
            "joint {j}: peak tracking error {peak}°"
        );
        // It ends where the last keypoint is, within the loop's error.
        let angle = d["angle_deg"].as_f64().unwrap();
        assert!(
            (angle - last[j]).abs() < 0.1,
            "joint {j}: {angle}° vs {}°",
            last[j]
        );
        // 300 updates a second, from the configuration to the end of the motion (the approach
        // of at least 0.5 s plus the 4.1 s of keypoints).
        let updates = d["updates"].as_u64().unwrap() as f64;
        assert!(updates >= 300.0 * 4.6 - 2.0, "joint {j}: {updates} updates");
    }
}

#[test]
fn the_old_example_gain_kd_30_rings_at_300_hz_on_an_encoders_velocity() {
    // kd·T/I = 30 / 300 / 0.05 = 2: the derivative loop's limit, crossed by the encoder's
    // backward difference (half a period late) — the loop rings at the torque limit.
    let cfg = example_with("arm-dc.machine.toml", "kd = 20.0", "kd = 30.0");
    let r = send_arm(&example("arm-dc.toml"), &cfg.display().to_string());
    let worst = r["dc_joints"]
        .as_array()
        .unwrap()
        .iter()
        .map(|d| d["peak_tracking_deg"].as_f64().unwrap())
        .fold(0.0, f64::max);
    assert!(worst > 0.2, "peak tracking error {worst}°");
}

#[test]
fn a_fine_encoder_wraps_its_16_bit_counter_many_times_and_the_joint_still_arrives() {
    // 1 000 000 counts per turn: the wrist's 225° is 625 000 counts, the counter wraps ~10 times.
    let cfg = example_with(
        "arm-dc.machine.toml",
        "counts_per_rev = 40000",
        "counts_per_rev = 1000000",
    );
    let arm = example("arm-dc.toml");
    let r = send_arm(&arm, &cfg.display().to_string());
    let last = last_keypoint(&arm);
    for (j, d) in r["dc_joints"].as_array().unwrap().iter().enumerate() {
        let angle = d["angle_deg"].as_f64().unwrap();
        assert!(
            (angle - last[j]).abs() < 0.1,
            "joint {j}: {angle}° vs {}°",
            last[j]
        );
    }
}

#[test]
fn a_joint_out_of_range_is_refused_before_anything_moves_naming_the_keypoint_and_joint() {
    let cfg = example_with(
        "arm-dc.machine.toml",
        "min_deg = -270.0",
        "min_deg = -200.0",
    );
    let o = paw(&[
        "plan",
        "arm",
        &example("arm-dc.toml"),
        "--send",
        "--config",
        &cfg.display().to_string(),
    ]);
    assert!(!o.status.success());
    let e = stderr(&o);
    assert!(
        e.contains(
            "keypoint 1: joint q3 (dc 2) at -225.529° is outside the joint's range [-200, 0]°"
        ),
        "{e}"
    );
    assert!(
        !String::from_utf8_lossy(&o.stdout).contains("sent"),
        "nothing was sent"
    );
    // A servo angle outside the servo's range.
    let arm = example_with("arm-dc.toml", "q3 = \"dc 2\"", "q3 = \"servo 0\"");
    let cfg = example_with(
        "arm-dc.machine.toml",
        "[joint.2]",
        "[servo.0]\nmin_deg = -200.0\nmax_deg = 0.0\n\n[joint.2]",
    );
    let o = paw(&[
        "plan",
        "arm",
        &arm.display().to_string(),
        "--send",
        "--config",
        &cfg.display().to_string(),
    ]);
    assert!(!o.status.success());
    assert!(
        stderr(&o).contains(
            "keypoint 1: joint q3 (servo 0) at -225.529° is outside the servo's range [-200, 0]°"
        ),
        "{}",
        stderr(&o)
    );
}

/// A simulated board with `opts`' rotors (on the wall clock with `opts.realtime`), serving in
/// a thread.
fn board(
    opts: SimOptions,
) -> (
    Client<paw_proto::transport::MemoryEnd>,
    Arc<AtomicBool>,
    thread::JoinHandle<SimBoard>,
) {
    let (host, mut dev) = memory_pair();
    let stop = Arc::new(AtomicBool::new(false));
    let flag = stop.clone();
    let h = thread::spawn(move || {
        let mut b = SimBoard::new();
        b.realtime = opts.realtime;
        b.pins.motors = opts.motors;
        b.pins.trace = Some(Vec::new());
        b.run(&mut dev, &flag).unwrap();
        b
    });
    (Client::new(host), stop, h)
}

#[test]
fn a_mixed_arm_ends_exactly_on_the_last_keypoints_steps_and_servo_pulse() {
    let text = std::fs::read_to_string(example("arm-line.toml")).unwrap();
    let (plan, file) = plan_arm("arm-line.toml", &text).unwrap();
    let cfg = MachineConfig::from_toml(
        "m.toml",
        "[servo.0]\nmin_deg = -270.0\nmax_deg = 0.0\nmin_us = 500\nmax_us = 2500\n",
    )
    .unwrap();
    let drives = [Drive::Stepper(0), Drive::Stepper(1), Drive::Servo(0)];
    let steps: StepsSection = file.steps.unwrap();
    let out = ArmOutputs::new(drives, steps, &cfg).unwrap();
    let cmds = plan_commands(&plan, &out, SIM_TICK_HZ).unwrap();
    let (mut client, stop, h) = board(SimOptions::machine(&cfg));
    client.connect(T).unwrap();
    for c in &cmds {
        client.send(c.clone(), T).unwrap();
    }
    let s = client.wait_idle().unwrap();
    stop.store(true, Ordering::Relaxed);
    let b = h.join().unwrap();
    assert!(client.errors.is_empty(), "{:?}", client.errors);
    let last = plan.q[plan.q.len() - 1].map(f64::to_degrees);
    // Steps exactly as the axis' steps per degree make the last keypoint's angle (to the
    // board's millidegree).
    let per_mdeg = (out.steps_per_degree() * 1000.0).round() / 1e6;
    for (k, deg) in last.iter().enumerate().take(2) {
        let want = ((deg * 1000.0).round() * per_mdeg).round() as i64;
        assert_eq!(b.pins.position[k], want, "axis {k}");
        assert_eq!(i64::from(s.steps[k]), want);
    }
    assert!(b.pins.timing_violations.is_empty());
    // The servo's last pulse is the last keypoint's angle's, and it got one per 20 ms frame.
    let servo: Vec<(u64, u16)> = b
        .pins
        .tool_changes
        .iter()
        .filter(|c| c.1 == Tool::Servo(0))
        .map(|c| (c.0, c.2))
        .collect();
    let want = cfg.servos[0].unwrap().pulse_us(last[2]).unwrap();
    assert_eq!(servo.last().unwrap().1, want);
    let frames = plan
        .times
        .windows(2)
        .map(|w| ((w[1] - w[0]) / SERVO_FRAME_S).ceil() as usize);
    assert_eq!(servo.len(), 1 + frames.sum::<usize>());
    // Each pulse goes out as its frame starts: 20 ms apart on the board's clock, to a tick.
    let frame_ticks = (SERVO_FRAME_S * f64::from(SIM_TICK_HZ)) as i64;
    let gaps: Vec<i64> = servo.windows(2).map(|w| (w[1].0 - w[0].0) as i64).collect();
    for &gap in &gaps[1..] {
        assert!(
            (gap - frame_ticks).abs() <= 8,
            "servo pulses {gap} ticks apart"
        );
    }
    // The steppers flow through the 20 ms pieces: at every step the count is the spline's, to
    // half a step of placement and half a step of the piece's end (a segment ends on a whole
    // step), and a little for the millidegree ends; pieces that stopped at their ends would be
    // two steps off mid-piece.
    let t0 = servo[1].0; // the first piece starts with its servo pulse
    let per_degree = per_mdeg * 1000.0;
    let mut count = [0i64; 2];
    let mut worst = 0.0f64;
    for &(tick, axis, up) in b.pins.trace.as_ref().unwrap() {
        let k = usize::from(axis);
        if k >= 2 {
            continue;
        }
        count[k] += if up { 1 } else { -1 };
        if tick < t0 {
            continue;
        }
        let t = plan.times[0] + (tick - t0) as f64 / f64::from(SIM_TICK_HZ);
        let want = plan.splines[k].at(t).q.to_degrees() * per_degree;
        worst = worst.max((count[k] as f64 - want).abs());
    }
    assert!(
        worst <= 1.1,
        "a stepper strayed {worst} steps from its spline"
    );
}

#[test]
fn the_board_refuses_bad_joint_settings_and_segments_and_runs_none_of_them() {
    let (mut client, stop, h) = board(SimOptions::default());
    client.connect(T).unwrap();
    let good = JointConfig {
        joint: 0,
        counts_per_rev: 4000,
        kp: 400.0,
        ki: 200.0,
        kd: 20.0,
        torque: 50.0,
        rate_hz: 300,
        limits: Some((-90_000, 90_000)),
        invert: false,
    };
    let refused = |c: &mut Client<_>, cmd: Command| {
        let i = c.send(cmd, T).unwrap();
        c.wait_idle().unwrap();
        let code = c.errors.iter().find(|e| e.0 == i).map(|e| e.1);
        // A new session after each refusal (its commands are numbered from 0 again).
        c.errors.clear();
        c.connect(T).unwrap();
        code
    };
    let bad = [
        (
            JointConfig {
                kp: f32::NAN,
                ..good
            },
            ErrorCode::OutOfRange,
        ),
        (
            JointConfig {
                torque: 0.0,
                ..good
            },
            ErrorCode::OutOfRange,
        ),
        (JointConfig { rate_hz: 0, ..good }, ErrorCode::OutOfRange),
        (
            JointConfig {
                counts_per_rev: 0,
                ..good
            },
            ErrorCode::OutOfRange,
        ),
        (
            JointConfig {
                limits: Some((5, 5)),
                ..good
            },
            ErrorCode::OutOfRange,
        ),
        (JointConfig { joint: 4, ..good }, ErrorCode::NoSuchAxis),
    ];
    for (c, code) in bad {
        assert_eq!(
            refused(&mut client, Command::ConfigureJoint(c)),
            Some(code),
            "{c:?}"
        );
    }
    let ends = |deg: i32| JointEnds {
        end: [deg, 0, 0, 0],
        end_velocity: [0; 4],
    };
    // Joint 0 not configured yet: it cannot be moved.
    assert_eq!(
        refused(&mut client, Command::SegmentJoints(ends(1_000))),
        Some(ErrorCode::NoSuchAxis)
    );
    client.send(Command::ConfigureJoint(good), T).unwrap();
    assert_eq!(
        refused(&mut client, Command::SegmentJoints(ends(90_001))),
        Some(ErrorCode::SoftLimit)
    );
    assert_eq!(
        refused(&mut client, Command::QueryJoint { joint: 9 }),
        Some(ErrorCode::NoSuchAxis)
    );
    let j = client.joint(0, T).unwrap();
    assert!(j.configured && j.angle == 0 && j.peak == 0);
    stop.store(true, Ordering::Relaxed);
    h.join().unwrap();
}

#[test]
fn a_joint_part_not_right_before_its_segment_is_dropped_and_the_joint_holds() {
    let cfg = MachineConfig::from_toml("m.toml", "[joint.0]\n").unwrap();
    let (mut client, stop, h) = board(SimOptions::machine(&cfg));
    client.connect(T).unwrap();
    client
        .send(
            Command::ConfigureJoint(cfg.joints[0].unwrap().to_wire(0)),
            T,
        )
        .unwrap();
    let seg = Command::Segment(JointSegment {
        duration_us: 500_000,
        end: [0; 4],
        end_velocity: [0; 4],
    });
    let ends = JointEnds {
        end: [20_000, 0, 0, 0],
        end_velocity: [0; 4],
    };
    client.send(Command::SegmentJoints(ends), T).unwrap();
    client.send(Command::Dwell { ms: 10 }, T).unwrap();
    client.send(seg.clone(), T).unwrap();
    client.wait_idle().unwrap();
    let held = client.joint(0, T).unwrap();
    assert!(held.angle.abs() < 20, "held at {} mdeg", held.angle);
    // Right before it, the joint goes to 20°.
    client.send(Command::SegmentJoints(ends), T).unwrap();
    client.send(seg, T).unwrap();
    client.wait_idle().unwrap();
    let moved = client.joint(0, T).unwrap();
    assert!(
        (moved.angle - 20_000).abs() < 100,
        "at {} mdeg",
        moved.angle
    );
    assert!(client.errors.is_empty(), "{:?}", client.errors);
    stop.store(true, Ordering::Relaxed);
    let b = h.join().unwrap();
    assert!((b.pins.motors[0].unwrap().degrees() - 20.0).abs() < 0.1);
}

#[test]
fn a_feed_hold_stops_a_dc_joint_with_the_steppers_and_the_resume_finishes_both_together() {
    let cfg = MachineConfig::from_toml("m.toml", "[joint.0]\n").unwrap();
    let opts = SimOptions {
        realtime: true,
        ..SimOptions::machine(&cfg)
    };
    let (mut client, stop, h) = board(opts);
    client.connect(T).unwrap();
    for c in paw_gcode::job::configure(&cfg, paw_host::SIM_TICK_HZ) {
        client.send(c, T).unwrap();
    }
    client
        .send(
            Command::ConfigureJoint(cfg.joints[0].unwrap().to_wire(0)),
            T,
        )
        .unwrap();
    client
        .send(
            Command::SegmentJoints(JointEnds {
                end: [40_000, 0, 0, 0],
                end_velocity: [0; 4],
            }),
            T,
        )
        .unwrap();
    client
        .send(
            Command::Segment(JointSegment {
                duration_us: 2_000_000,
                end: [2_000, 0, 0, 0],
                end_velocity: [0; 4],
            }),
            T,
        )
        .unwrap();
    // X never runs backwards on the way (a slow cubic's jerk is below its fixed point's unit).
    let mut last = 0;
    for _ in 0..8 {
        thread::sleep(Duration::from_millis(100));
        let x = client.status(T).unwrap().steps[0];
        assert!(x >= last, "X went back from {last} to {x}");
        last = x;
    }
    client.send(Command::FeedHold, T).unwrap();
    thread::sleep(Duration::from_millis(300));
    let (a, x) = (
        client.joint(0, T).unwrap().angle,
        client.status(T).unwrap().steps[0],
    );
    thread::sleep(Duration::from_millis(300));
    let (b, y) = (
        client.joint(0, T).unwrap().angle,
        client.status(T).unwrap().steps[0],
    );
    assert!(a > 5_000 && a < 35_000, "held part way: {a} mdeg");
    assert!(
        (b - a).abs() < 50,
        "the joint stands while held: {a} → {b} mdeg"
    );
    assert_eq!(x, y, "the steppers stand too");
    client.send(Command::Resume, T).unwrap();
    let s = client.wait_idle().unwrap();
    let j = client.joint(0, T).unwrap();
    stop.store(true, Ordering::Relaxed);
    h.join().unwrap();
    assert!(client.errors.is_empty(), "{:?}", client.errors);
    assert_eq!(s.steps[0], 160, "X ends on its 2 mm");
    assert!(
        (j.angle - 40_000).abs() < 100,
        "the joint ends on 40°: {} mdeg",
        j.angle
    );
    // No jump anywhere: the reference froze at the hold and went on from there.
    assert!(j.peak < 500, "peak tracking error {} mdeg", j.peak);
}
