//! The simulated board through the real link: in memory, over a pseudo-terminal, with faults.
//! Final positions and step-trace checksums must equal a direct in-process run.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::thread;
use std::time::Duration;

use paw_device::AxisSettings;
use paw_host::Client;
use paw_host::SerialTransport;
use paw_proto::msg::{Command, ErrorCode, LinearMove, MachineState, Status};
use paw_proto::transport::{memory_pair, Faulty, Transport};
use paw_sim::SimBoard;
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use serialport::{SerialPort, TTYPort};

const T: Duration = Duration::from_secs(60);

fn random_moves(n: usize, seed: u64) -> Vec<Command> {
    let mut rng = StdRng::seed_from_u64(seed);
    (0..n)
        .map(|_| {
            let mut target = [0i32; 4];
            for t in target.iter_mut() {
                if rng.random_bool(0.7) {
                    *t = rng.random_range(-5_000..5_000); // ±5 mm
                }
            }
            Command::Move(LinearMove {
                target,
                feed: rng.random_range(1_000_000..6_000_000),
                ramp: if rng.random_bool(0.5) { 51 } else { 0 },
                entry: 0,
                exit: 0,
            })
        })
        .collect()
}

/// Serves a board on `io` in a thread; returns a stop flag and the thread.
fn serve<T: Transport + Send + 'static>(io: T) -> (Arc<AtomicBool>, thread::JoinHandle<SimBoard>) {
    serve_paced(io, false)
}

/// Like [`serve`]; `realtime` paces motion like a real board (for tests that act mid-move).
fn serve_paced<T: Transport + Send + 'static>(
    mut io: T,
    realtime: bool,
) -> (Arc<AtomicBool>, thread::JoinHandle<SimBoard>) {
    let stop = Arc::new(AtomicBool::new(false));
    let flag = stop.clone();
    let h = thread::spawn(move || {
        let mut board = SimBoard::new();
        board.realtime = realtime;
        board.run(&mut io, &flag).unwrap();
        board
    });
    (stop, h)
}

fn stream<T: Transport>(client: &mut Client<T>, cmds: &[Command]) -> Status {
    client.connect(T).unwrap();
    for c in cmds {
        client.send(c.clone(), T).unwrap();
    }
    client.wait_idle().unwrap()
}

/// The reference: the same commands through an in-memory link (no serial port, no faults).
fn direct(cmds: &[Command]) -> Status {
    let (host, dev) = memory_pair();
    let (stop, h) = serve(dev);
    let mut client = Client::new(host);
    let s = stream(&mut client, cmds);
    stop.store(true, Ordering::Relaxed);
    h.join().unwrap();
    s
}

fn expected_steps(um: [i32; 4]) -> [i32; 4] {
    let s = AxisSettings::default();
    um.map(|x| s.to_steps(x).unwrap())
}

fn last_target(cmds: &[Command]) -> [i32; 4] {
    match cmds.last() {
        Some(Command::Move(m)) => m.target,
        _ => [0; 4],
    }
}

#[test]
fn moves_through_an_in_memory_link_end_exactly_where_they_were_sent() {
    let cmds = random_moves(100, 1);
    let (host, dev) = memory_pair();
    let (stop, h) = serve(dev);
    let mut client = Client::new(host);
    let s = stream(&mut client, &cmds);
    stop.store(true, Ordering::Relaxed);
    h.join().unwrap();
    assert_eq!(s.state, MachineState::Idle);
    assert_eq!(s.steps, expected_steps(last_target(&cmds)));
    assert_eq!(s.position, last_target(&cmds));
    assert!(client.errors.is_empty(), "{:?}", client.errors);
}

#[test]
fn a_thousand_moves_over_a_pseudo_terminal_match_a_direct_run_exactly() {
    let cmds = random_moves(1000, 2);
    let (master, slave) = TTYPort::pair().unwrap();
    let path = slave.name().unwrap();
    let (stop, h) = serve(SerialTransport::from_port(Box::new(master)).unwrap());
    let mut client = Client::new(SerialTransport::open(&path, 115_200).unwrap());
    let s = stream(&mut client, &cmds);
    stop.store(true, Ordering::Relaxed);
    let board = h.join().unwrap();
    drop(slave);
    let reference = direct(&cmds);
    assert_eq!(s.steps, reference.steps);
    assert_eq!(s.trace_checksum, reference.trace_checksum);
    assert_eq!(s.steps, expected_steps(last_target(&cmds)));
    assert!(board.pins.pulses.iter().sum::<u64>() > 0);
    assert_eq!(client.finished, 1000);
}

#[test]
fn one_percent_faults_on_the_boards_link_lose_nothing() {
    let cmds = random_moves(300, 3);
    let (master, slave) = TTYPort::pair().unwrap();
    let path = slave.name().unwrap();
    let (stop, h) = serve(Faulty::new(
        SerialTransport::from_port(Box::new(master)).unwrap(),
        0.01,
        42,
    ));
    let mut client = Client::new(SerialTransport::open(&path, 115_200).unwrap());
    let s = stream(&mut client, &cmds);
    stop.store(true, Ordering::Relaxed);
    h.join().unwrap();
    let reference = direct(&cmds);
    assert_eq!(s.steps, reference.steps);
    assert_eq!(s.trace_checksum, reference.trace_checksum);
    assert_eq!(client.finished, 300);
    assert!(client.link_stats().retransmits + client.link_stats().crc_errors > 0);
}

#[test]
fn bad_commands_are_refused_with_a_code_and_move_nothing() {
    let (host, dev) = memory_pair();
    let (stop, h) = serve(dev);
    let mut client = Client::new(host);
    client.connect(T).unwrap();
    let bad = [
        Command::Move(LinearMove {
            target: [1000, 0, 0, 0],
            feed: 0,
            ramp: 0,
            entry: 0,
            exit: 0,
        }),
        Command::Move(LinearMove {
            target: [i32::MAX, 0, 0, 0],
            feed: 1_000_000,
            ramp: 0,
            entry: 0,
            exit: 0,
        }),
        Command::ConfigureAxis(paw_proto::msg::AxisConfig {
            axis: paw_proto::msg::Axis(0),
            steps_per_mm_milli: 80_000,
            microstep: 3,
            invert: false,
            max_feed: 6000,
            max_accel: 1000,
            max_jerk: 0,
            soft_limits: None,
            driver: None,
            pulse_ns: 0,
            dir_setup_ns: 0,
            dual_edge: false,
        }),
        Command::Segment(paw_proto::msg::JointSegment {
            duration_us: 0,
            end: [0; 4],
            end_velocity: [0; 4],
        }),
    ];
    // Each in a session of its own: after a refusal the board refuses the rest of a session.
    for c in bad {
        client.connect(T).unwrap();
        client.send(c, T).unwrap();
        client.wait_idle().unwrap();
    }
    let s = client.wait_idle().unwrap();
    let codes: Vec<ErrorCode> = client.errors.iter().map(|e| e.1).collect();
    assert_eq!(
        codes,
        [
            ErrorCode::OutOfRange,
            ErrorCode::OutOfRange,
            ErrorCode::InvalidMicrostep,
            ErrorCode::OutOfRange
        ]
    );
    // A good move after the refusal, same session: refused too, and nothing moves.
    client.send(mv(1_000, 1000), T).unwrap();
    let after = client.wait_idle().unwrap();
    assert_eq!(
        client.errors.last().map(|e| e.1),
        Some(ErrorCode::AfterRefusal)
    );
    assert_eq!(after.steps, [0; 4]);
    // A new session starts over.
    client.connect(T).unwrap();
    client.send(mv(1_000, 1000), T).unwrap();
    let moved = client.wait_idle().unwrap();
    stop.store(true, Ordering::Relaxed);
    h.join().unwrap();
    assert_eq!(client.errors.len(), 5);
    assert!(moved.steps[0] > 0);
    assert_eq!(s.steps, [0; 4]);
}

/// A move of X to `x_um` at `feed` mm/min.
fn mv(x_um: i32, feed: u32) -> Command {
    Command::Move(LinearMove {
        target: [x_um, 0, 0, 0],
        feed: feed * 1000,
        ramp: 0,
        entry: 0,
        exit: 0,
    })
}

/// X at 80 full steps/mm (a 1.8° motor on a 2.5 mm/turn drive) at 1/`microstep`.
fn x_axis(microstep: u16) -> Command {
    Command::ConfigureAxis(paw_proto::msg::AxisConfig {
        axis: paw_proto::msg::Axis(0),
        steps_per_mm_milli: 80_000 * u32::from(microstep),
        microstep,
        invert: false,
        max_feed: 6000,
        max_accel: 1000,
        max_jerk: 0,
        soft_limits: Some((-1_000, 300_000)),
        driver: Some(paw_proto::msg::Driver::Drv8825), // up to 1/32
        pulse_ns: 0,
        dir_setup_ns: 0,
        dual_edge: false,
    })
}

#[test]
fn a_microstep_change_takes_effect_in_queue_order_and_keeps_the_position() {
    let (host, dev) = memory_pair();
    let (stop, h) = serve(dev);
    let mut client = Client::new(host);
    client.connect(T).unwrap();
    for c in [x_axis(16), mv(10_000, 3000), x_axis(32)] {
        client.send(c, T).unwrap();
    }
    let s = client.wait_idle().unwrap();
    // 10 mm at 80 full steps/mm: 12 800 steps at 1/16, the same place as 25 600 at 1/32.
    assert_eq!((s.steps[0], s.position[0]), (25_600, 10_000));
    client.send(mv(20_000, 3000), T).unwrap();
    let s = client.wait_idle().unwrap();
    stop.store(true, Ordering::Relaxed);
    h.join().unwrap();
    assert_eq!((s.steps[0], s.position[0]), (51_200, 20_000));
}

#[test]
fn a_move_beyond_the_soft_limits_is_refused_and_moves_nothing() {
    let (host, dev) = memory_pair();
    let (stop, h) = serve(dev);
    let mut client = Client::new(host);
    client.connect(T).unwrap();
    client.send(x_axis(16), T).unwrap();
    client.send(mv(400_000, 3000), T).unwrap();
    let s = client.wait_idle().unwrap();
    stop.store(true, Ordering::Relaxed);
    h.join().unwrap();
    assert_eq!(
        client.errors.iter().map(|e| e.1).collect::<Vec<_>>(),
        [ErrorCode::SoftLimit]
    );
    assert_eq!(s.steps, [0; 4]);
}

#[test]
fn a_feed_hold_mid_move_reports_the_steps_emitted_and_resume_finishes_the_move() {
    let (host, dev) = memory_pair();
    let (stop, h) = serve_paced(dev, true);
    let mut client = Client::new(host);
    client.connect(T).unwrap();
    client.send(mv(40_000, 1200), T).unwrap(); // 40 mm at 20 mm/s: about two seconds
    thread::sleep(Duration::from_millis(300));
    client.send(Command::FeedHold, T).unwrap();
    thread::sleep(Duration::from_millis(300));
    // Hold covers the deceleration too: wait (under load the simulated board may lag) until
    // the position settles, then it must stay put.
    let mut held = client.status(T).unwrap();
    for _ in 0..50 {
        thread::sleep(Duration::from_millis(60));
        let again = client.status(T).unwrap();
        if again.steps == held.steps {
            break;
        }
        held = again;
    }
    assert_eq!(held.state, MachineState::Hold);
    assert!(
        held.steps[0] > 0 && held.steps[0] < 51_200,
        "{:?}",
        held.steps
    );
    thread::sleep(Duration::from_millis(100));
    assert_eq!(
        client.status(T).unwrap().steps,
        held.steps,
        "held means still"
    );
    client.send(Command::Resume, T).unwrap();
    let done = client.wait_idle().unwrap();
    stop.store(true, Ordering::Relaxed);
    let board = h.join().unwrap();
    assert_eq!(done.steps[0], 51_200);
    assert_eq!(
        board.pins.pulses[0], 51_200,
        "every step emitted exactly once"
    );
    assert_eq!(client.finished, 1);
}

#[test]
fn an_emergency_stop_mid_move_keeps_the_emitted_position_and_refuses_further_moves() {
    let (host, dev) = memory_pair();
    let (stop, h) = serve_paced(dev, true);
    let mut client = Client::new(host);
    client.connect(T).unwrap();
    client.send(mv(20_000, 1200), T).unwrap();
    client.send(mv(0, 1200), T).unwrap();
    thread::sleep(Duration::from_millis(300));
    client.send(Command::EmergencyStop, T).unwrap();
    let s = client.status(T).unwrap();
    client.send(mv(5_000, 1200), T).unwrap();
    thread::sleep(Duration::from_millis(100));
    let after = client.status(T).unwrap();
    stop.store(true, Ordering::Relaxed);
    let board = h.join().unwrap();
    assert_eq!(s.state, MachineState::EStop);
    assert_eq!((s.queue_depth, after.steps), (0, s.steps));
    assert_eq!(i64::from(s.steps[0]), board.pins.pulses[0] as i64);
    assert!(s.steps[0] > 0 && s.steps[0] < 25_600);
    assert_eq!(
        client.errors.last().map(|e| e.1),
        Some(ErrorCode::EStopActive)
    );
}
