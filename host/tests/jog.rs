//! Jogging through the via-point streamer, with scripted keys against the simulated board.

use std::sync::atomic::Ordering;
use std::time::Duration;

use paw_gcode::MachineConfig;
use paw_host::jog::Jogger;
use paw_host::session::serve_in_thread;
use paw_host::Client;
use paw_proto::msg::{Command, MachineState};
use paw_proto::transport::memory_pair;

#[test]
fn holding_right_for_a_second_at_10_mm_s_jogs_10_mm_and_stops_on_release() {
    let mut jog = Jogger::new([0.0; 3], 0.1, 10.0).unwrap();
    let mut cmds = Vec::new();
    for _ in 0..10 {
        cmds.extend(jog.step([1, 0, 0]).unwrap());
    }
    cmds.extend(jog.step([0, 0, 0]).unwrap()); // release: one stopping segment
    assert!(
        jog.step([0, 0, 0]).unwrap().is_none(),
        "at rest nothing more is sent"
    );
    assert_eq!(cmds.len(), 11);
    let Command::Segment(last) = cmds[10] else {
        panic!()
    };
    assert_eq!(last.end_velocity, [0; 4]);
    assert_eq!(last.end[0], 10_000);

    let (host, dev) = memory_pair();
    let (stop, h) = serve_in_thread(dev, paw_host::SimOptions::default());
    let mut client = Client::new(host);
    let t = Duration::from_secs(10);
    client.connect(t).unwrap();
    for c in paw_gcode::job::configure(&MachineConfig::default()) {
        client.send(c, t).unwrap();
    }
    for c in cmds {
        client.send(c, t).unwrap();
    }
    let s = client.wait_idle(t).unwrap();
    stop.store(true, Ordering::Relaxed);
    h.join().unwrap().unwrap();
    assert!(client.errors.is_empty(), "{:?}", client.errors);
    assert_eq!(s.state, MachineState::Idle);
    assert_eq!(s.steps[0], 800, "10 mm at 80 steps/mm");
    assert_eq!(s.position, [10_000, 0, 0, 0]);
}

#[test]
fn diagonal_and_z_jogs_follow_every_held_key() {
    let mut jog = Jogger::new([5.0, 5.0, 5.0], 0.05, 20.0).unwrap();
    for _ in 0..4 {
        jog.step([1, -1, 0]).unwrap();
    }
    jog.step([0, 0, 1]).unwrap();
    let t = jog.target();
    assert!((t[0] - 9.0).abs() < 1e-9 && (t[1] - 1.0).abs() < 1e-9 && (t[2] - 6.0).abs() < 1e-9);
}
