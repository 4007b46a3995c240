//! Batches of delta moves on the board: one command index per move, refusals that name the very
//! move, and bad batches refused.

mod common;

use std::sync::atomic::Ordering;
use std::time::Duration;

use paw_device::{Device, DeviceConfig};
use paw_proto::msg::{Axis, AxisConfig, Command, DeltaMove, ErrorCode, LinearMove, MoveBatch};
use paw_proto::{PROTOCOL_VERSION, SCHEMA_FINGERPRINT};
use paw_sim::{SIM_DRIVERS, SIM_TICK_HZ};

const T: Duration = Duration::from_secs(30);

fn checker() -> Device<paw_motion::DiscardMotion> {
    let mut d = Device::checker(DeviceConfig {
        tick_hz: SIM_TICK_HZ,
        firmware: (0, 0, 0),
        drivers: SIM_DRIVERS,
    });
    d.check(Command::Hello {
        protocol: PROTOCOL_VERSION,
        schema: SCHEMA_FINGERPRINT,
    })
    .unwrap();
    d
}

fn batch(feed: Option<u32>, deltas: &[[i32; 4]]) -> Command {
    Command::Moves(MoveBatch {
        feed,
        ramp: 0,
        moves: deltas
            .iter()
            .map(|&delta| DeltaMove { delta, exit: 0 })
            .collect(),
    })
}

#[test]
fn a_batch_without_a_feed_before_it_is_refused() {
    let mut d = checker();
    assert_eq!(
        d.check(batch(None, &[[100, 0, 0, 0]])),
        Err(ErrorCode::OutOfRange)
    );
}

#[test]
fn an_empty_batch_is_refused() {
    let mut d = checker();
    assert_eq!(
        d.check(batch(Some(600_000), &[])),
        Err(ErrorCode::OutOfRange)
    );
}

#[test]
fn a_delta_beyond_the_micrometre_range_is_refused() {
    let mut d = checker();
    let far = LinearMove {
        target: [i32::MAX - 10, 0, 0, 0],
        feed: 600_000,
        ramp: 0,
        entry: 0,
        exit: 0,
    };
    // Far beyond the step counter already: refused by range; a delta past i32 is refused too.
    assert_eq!(d.check(Command::Move(far)), Err(ErrorCode::OutOfRange));
    let mut d = checker();
    d.check(batch(Some(600_000), &[[1000, 0, 0, 0]])).unwrap();
    assert_eq!(
        d.check(batch(None, &[[i32::MAX, 0, 0, 0]])),
        Err(ErrorCode::OutOfRange)
    );
}

#[test]
fn a_refused_move_inside_a_batch_is_named_by_its_own_index_and_the_ones_before_it_ran() {
    let (mut client, stop, h) = common::sim_board(false, false);
    client
        .send(
            Command::ConfigureAxis(AxisConfig {
                axis: Axis(0),
                steps_per_mm_milli: 80_000,
                microstep: 16,
                invert: false,
                max_feed: 6000,
                max_accel: 1000,
                max_jerk: 0,
                soft_limits: Some((0, 2_500)),
                driver: None,
                pulse_ns: 0,
                dir_setup_ns: 0,
                dual_edge: false,
            }),
            T,
        )
        .unwrap();
    let first = client
        .send(
            Command::Move(LinearMove {
                target: [0, 0, 0, 0],
                feed: 600_000,
                ramp: 0,
                entry: 0,
                exit: 0,
            }),
            T,
        )
        .unwrap();
    // Moves to 1, 2, 3 mm: the third is outside the 2.5 mm soft limit.
    let b = client.send(batch(None, &[[1000, 0, 0, 0]; 3]), T).unwrap();
    let s = client.wait_idle().unwrap();
    stop.store(true, Ordering::Relaxed);
    h.join().unwrap();
    assert_eq!(b, first + 1);
    assert_eq!(client.errors, [(b + 2, ErrorCode::SoftLimit)]);
    assert_eq!(
        s.steps[0],
        2 * 80,
        "the two moves before the refused one ran"
    );
}
