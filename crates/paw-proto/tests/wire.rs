//! Messages and frames: round trips, sizes, limits and typed errors.

use paw_proto::frame::{self, Decoder, FrameError, Header, Kind, MAX_FRAME};
use paw_proto::msg::*;
use paw_proto::{check_handshake, HandshakeError, PROTOCOL_VERSION, SCHEMA_FINGERPRINT};

fn data(seq: u8, ack: u8) -> Header {
    Header {
        kind: Kind::Data,
        seq,
        ack,
    }
}

fn wire<M: serde::Serialize>(h: Header, m: Option<&M>) -> Vec<u8> {
    let mut out = [0u8; MAX_FRAME];
    let n = frame::encode(h, m, &mut out).unwrap();
    out[..n].to_vec()
}

fn decode_all(bytes: &[u8]) -> Vec<Result<frame::RawFrame, FrameError>> {
    let mut d = Decoder::new();
    bytes.iter().filter_map(|&b| d.push(b)).collect()
}

fn typical_move() -> Command {
    Command::Move(LinearMove::EXAMPLE)
}

fn every_command() -> Vec<Command> {
    vec![
        Command::Hello {
            protocol: PROTOCOL_VERSION,
            schema: SCHEMA_FINGERPRINT,
        },
        Command::ConfigureAxis(AxisConfig {
            axis: Axis(3),
            steps_per_mm_milli: u32::MAX,
            microstep: 256,
            invert: true,
            max_feed: u32::MAX,
            max_accel: u32::MAX,
            max_jerk: u32::MAX,
            soft_limits: Some((i32::MIN, i32::MAX)),
            driver: None,
            pulse_ns: 0,
            dir_setup_ns: 0,
            dual_edge: false,
        }),
        typical_move(),
        Command::Move(LinearMove {
            target: [i32::MIN; 4],
            feed: u32::MAX,
            ramp: 255,
            entry: 255,
            exit: 255,
        }),
        Command::Segment(JointSegment {
            duration_us: u32::MAX,
            end: [i32::MAX; 4],
            end_velocity: [i32::MIN; 4],
        }),
        Command::SegmentJoints(JointEnds {
            end: [i32::MIN; 4],
            end_velocity: [i32::MAX; 4],
        }),
        Command::QueryJoint { joint: u8::MAX },
        Command::ConfigureJoint(JointConfig {
            joint: u8::MAX,
            counts_per_rev: u32::MAX,
            kp: f32::MAX,
            ki: f32::MIN,
            kd: f32::MIN_POSITIVE,
            torque: f32::INFINITY,
            rate_hz: u16::MAX,
            limits: Some((i32::MIN, i32::MAX)),
            invert: true,
        }),
        Command::Moves(MoveBatch {
            feed: Some(u32::MAX),
            ramp: 255,
            moves: core::iter::repeat_n(
                DeltaMove {
                    delta: [-100, 0, 3, 0],
                    exit: 200,
                },
                BATCH,
            )
            .collect(),
        }),
        Command::Dwell { ms: 250 },
        Command::SetPosition {
            position: [0, -1, 2, -3],
        },
        Command::FeedHold,
        Command::Resume,
        Command::EmergencyStop,
        Command::QueryStatus,
        Command::Motors { enabled: false },
        Command::Tool(ToolChange {
            tool: Tool::Servo(3),
            value: u16::MAX,
            laser: true,
        }),
        Command::HardLimits { mask: u16::MAX },
    ]
}

fn every_reply() -> Vec<Reply> {
    vec![
        Reply::Hello(DeviceInfo {
            firmware: (0, 1, 0),
            protocol: PROTOCOL_VERSION,
            schema: SCHEMA_FINGERPRINT,
            tick_hz: 40_000,
            axes: 4,
            queue_capacity: 32,
        }),
        Reply::Accepted {
            command: u32::MAX,
            free_slots: u16::MAX,
        },
        Reply::Status(Status {
            steps: [i32::MIN; 4],
            position: [i32::MAX; 4],
            state: MachineState::EStop,
            queue_depth: u16::MAX,
            trace_checksum: u32::MAX,
            starved: u32::MAX,
            switches: u16::MAX,
        }),
        Reply::Joint(JointStatus {
            joint: u8::MAX,
            configured: true,
            angle: i32::MIN,
            tracking: i32::MIN,
            peak: u32::MAX,
            updates: u32::MAX,
        }),
        Reply::Error {
            command: 7,
            code: ErrorCode::SoftLimit,
        },
        Reply::Event(Event::MoveFinished {
            command: 12,
            finished: 13,
        }),
        Reply::Event(Event::LimitReached { axis: Axis(2) }),
        Reply::Event(Event::Alarm {
            switches: u16::MAX,
            command: u32::MAX,
        }),
    ]
}

#[test]
fn every_command_and_reply_round_trips_through_a_frame_even_at_extreme_values() {
    for (i, c) in every_command().iter().enumerate() {
        let bytes = wire(data(i as u8 % 16, 3), Some(c));
        assert!(bytes.len() <= MAX_FRAME);
        let got = decode_all(&bytes);
        let f = got[0].as_ref().unwrap();
        assert_eq!(f.header, data(i as u8 % 16, 3));
        assert_eq!(frame::decode_body::<Command>(f).unwrap(), *c);
    }
    for r in every_reply() {
        let bytes = wire(data(15, 15), Some(&r));
        let got = decode_all(&bytes);
        assert_eq!(
            frame::decode_body::<Reply>(got[0].as_ref().unwrap()).unwrap(),
            r
        );
    }
}

#[test]
fn a_typical_four_axis_move_takes_25_bytes_on_the_wire_with_all_framing() {
    let bytes = wire(data(5, 2), Some(&typical_move()));
    // COBS 1 + header 2 + tag 1 + targets 3+3+2+3 + feed 4 (3 000 000 thousandths of mm/min)
    // + 3 bytes + CRC 2 + 0x00.
    assert_eq!(bytes.len(), 25, "{bytes:02x?}");
    assert_eq!(*bytes.last().unwrap(), 0);
    assert!(!bytes[..24].contains(&0));
}

fn short_moves(n: usize, feed: Option<u32>) -> Command {
    Command::Moves(MoveBatch {
        feed,
        ramp: 0,
        moves: core::iter::repeat_n(
            DeltaMove {
                delta: [100, 0, 0, 0],
                exit: 255,
            },
            n,
        )
        .collect(),
    })
}

#[test]
fn eight_short_moves_travel_in_one_58_byte_frame_7_25_bytes_each() {
    let bytes = wire(data(7, 3), Some(&short_moves(BATCH, None)));
    assert_eq!(bytes.len(), 58, "{bytes:02x?}");
    // With the feed (0.001 mm/min units, 720 000 = F720) it still fits one frame.
    assert!(wire(data(7, 3), Some(&short_moves(BATCH, Some(720_000)))).len() <= MAX_FRAME);
    // At 115 200 baud, 8N1: 11 520 bytes/s carry 1 588 such moves per second.
    assert_eq!(11_520 * BATCH / bytes.len(), 1_588);
}

#[test]
fn a_batch_that_does_not_fit_a_frame_is_refused_by_the_encoder_not_cut() {
    let b = Command::Moves(MoveBatch {
        feed: Some(u32::MAX),
        ramp: 255,
        moves: core::iter::repeat_n(
            DeltaMove {
                delta: [i32::MIN; 4],
                exit: 255,
            },
            BATCH,
        )
        .collect(),
    });
    let mut out = [0u8; MAX_FRAME];
    assert_eq!(
        frame::encode(data(0, 0), Some(&b), &mut out),
        Err(FrameError::MessageTooLarge)
    );
}

#[test]
fn an_ack_frame_takes_6_bytes() {
    assert_eq!(
        wire::<()>(
            Header {
                kind: Kind::Ack,
                seq: 0,
                ack: 9
            },
            None
        )
        .len(),
        6
    );
}

#[test]
fn a_flipped_bit_anywhere_is_caught_by_the_crc_or_the_framing() {
    let bytes = wire(data(1, 0), Some(&typical_move()));
    for i in 0..bytes.len() - 1 {
        for bit in 0..8 {
            let mut b = bytes.clone();
            b[i] ^= 1 << bit;
            for r in decode_all(&b) {
                assert!(r.is_err(), "flip of byte {i} bit {bit} went through");
            }
        }
    }
}

#[test]
fn a_run_longer_than_the_maximum_frame_is_an_oversized_error() {
    let mut bytes = vec![0x55; MAX_FRAME + 10];
    bytes.push(0);
    assert_eq!(decode_all(&bytes), vec![Err(FrameError::Oversized)]);
    // The decoder recovers at once: the next frame decodes.
    let mut d = Decoder::new();
    for &b in &bytes {
        d.push(b);
    }
    let good = wire(data(0, 0), Some(&Command::QueryStatus));
    let r: Vec<_> = good.iter().filter_map(|&b| d.push(b)).collect();
    assert!(r[0].is_ok());
}

#[test]
fn an_unknown_message_tag_is_a_body_error() {
    // A well-framed body whose enum tag (200) names no Command.
    let raw = frame::RawFrame {
        header: data(0, 0),
        body: heapless::Vec::from_slice(&[200]).unwrap(),
    };
    assert_eq!(frame::decode_body::<Command>(&raw), Err(FrameError::Body));
    // Trailing bytes after a whole message are refused too.
    let raw = frame::RawFrame {
        header: data(0, 0),
        body: heapless::Vec::from_slice(&[9, 0]).unwrap(),
    };
    assert_eq!(frame::decode_body::<Command>(&raw), Err(FrameError::Body));
}

#[test]
fn a_version_or_schema_mismatch_is_a_typed_error() {
    assert_eq!(
        check_handshake(PROTOCOL_VERSION, SCHEMA_FINGERPRINT),
        Ok(())
    );
    assert_eq!(
        check_handshake(PROTOCOL_VERSION + 1, SCHEMA_FINGERPRINT),
        Err(HandshakeError::Version {
            ours: PROTOCOL_VERSION,
            theirs: PROTOCOL_VERSION + 1
        })
    );
    assert!(matches!(
        check_handshake(PROTOCOL_VERSION, SCHEMA_FINGERPRINT ^ 1),
        Err(HandshakeError::Schema { .. })
    ));
}

#[test]
fn urgent_commands_are_exactly_hold_resume_and_estop() {
    let urgent: Vec<_> = every_command()
        .into_iter()
        .filter(Command::is_urgent)
        .collect();
    assert_eq!(
        urgent,
        [Command::FeedHold, Command::Resume, Command::EmergencyStop]
    );
}
