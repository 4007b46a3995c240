//! # paw-proto — the wire between the host and every board
//!
//! `#![no_std]` (the `std` feature adds [`transport`]). The single definition of every message,
//! every limit and the version:
//!
//! - [`msg`]: host → device [`Command`]s and device → host [`Reply`]s (serde, postcard).
//! - [`frame`]: link header + postcard body + CRC-16, COBS-encoded, 0x00-delimited,
//!   at most [`frame::MAX_FRAME`] bytes.
//! - [`link`]: the reliable sans-IO link (window, acks, naks, retransmit with backoff).
//! - [`flow`]: host-side flow control from the device's advertised free slots.
//!
//! The byte-level format, with exact examples, is in `docs/protocol.md`.
#![cfg_attr(not(feature = "std"), no_std)]
#![deny(missing_docs)]

pub mod flow;
pub mod frame;
pub mod link;
pub mod msg;
#[cfg(feature = "std")]
pub mod transport;
#[cfg(feature = "std")]
pub mod units;

/// The byte-exact examples of docs/protocol.md, run as doc tests.
#[cfg(doctest)]
#[doc = include_str!("../../../docs/protocol.md")]
pub struct ProtocolDoc;

pub use flow::FlowControl;
pub use frame::{Decoder, FrameError};
pub use link::{Link, LinkConfig, LinkError, LinkStats};
pub use msg::{Command, Reply};

/// The protocol version; a host and a device must have the same one.
pub const PROTOCOL_VERSION: u16 = 2;

/// The message layouts this crate encodes, in words. Any change to a message type must change
/// this text (the golden-bytes tests fail until it does), which changes the fingerprint.
pub const SCHEMA: &str = "paw-proto 2: frame [kind<<4|seq][ack] kinds data,ack,nak,reset postcard crc16-ibm-sdlc cobs 0x00; \
Command{Hello{u16,u32},ConfigureAxis{u8,u32 driver-steps/mm/1000,u16,bool,u32,u32,u32 jerk,Option<(i32,i32)>,Option<Driver{A4988,Drv8825,Tmc2209Standalone,Fixed}>,u32 pulse-ns,u32 dir-setup-ns,bool dual-edge},\
Move{[i32;4],u32 feed/1000,u8,u8,u8},Segment{u32,[i32;4],[i32;4]},Moves{Option<u32>,u8,Vec<{[i32;4],u8};8>},Dwell{u32},SetPosition{[i32;4]},\
FeedHold,Resume,EmergencyStop,QueryStatus,Motors{bool},Tool{Tool{Spindle,CoolantMist,CoolantFlood,Fan,Servo(u8)},u16,bool},HardLimits{u16},\
Home{u8,bool,u32,u32,i32,i32,i32},Probe{[i32;4],u32,bool},QueryProbe,Unlock,Abort,FeedOverride{u8},RapidOverride{u8},MotionMode{bool},ConfigureJoint{u8,u32 counts/rev,f32 kp,f32 ki,f32 kd,f32 torque,u16 hz,Option<(i32,i32)>,bool},SegmentJoints{[i32;4] mdeg,[i32;4] mdeg/s},QueryJoint{u8},HostTimeout{u16 ms}}; \
Reply{Hello{(u8,u8,u8),u16,u32,u32,u8,u16},Accepted{u32,u16},\
Status{[i32;4],[i32;4],MachineState{Idle,Running,Hold,EStop,Error,Alarm},u16,u32,u32,u16 switches},\
Error{u32,ErrorCode{VersionMismatch,OutOfRange,SoftLimit,InvalidMicrostep,QueueFull,EStopActive,NoSuchAxis,UnsupportedMicrostep,AfterRefusal,Alarm,Busy}},\
Event{MoveFinished{u32,u32},Room{u32,u16},Alarm{u16,u32},Probed{u32,{bool,[i32;4]}},Homed{u32,HomeOutcome{Homed,NotFound,Stuck}},LimitReached{u8}},\
Probe(Option<{bool,[i32;4]}>),Joint{u8,bool,i32 mdeg,i32 tracking,u32 peak,u32 updates}}";

/// CRC-32 of [`SCHEMA`]: exchanged in the hello so a host never misreads a device.
pub const SCHEMA_FINGERPRINT: u32 =
    crc::Crc::<u32>::new(&crc::CRC_32_ISO_HDLC).checksum(SCHEMA.as_bytes());

/// Why a hello was refused.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum HandshakeError {
    /// The peer speaks another protocol version.
    Version {
        /// Ours.
        ours: u16,
        /// Theirs.
        theirs: u16,
    },
    /// Same version, different message layouts.
    Schema {
        /// Ours.
        ours: u32,
        /// Theirs.
        theirs: u32,
    },
}

impl core::fmt::Display for HandshakeError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Self::Version { ours, theirs } => write!(
                f,
                "protocol version mismatch: this side speaks {ours}, the peer {theirs}"
            ),
            Self::Schema { ours, theirs } => write!(
                f,
                "schema mismatch: fingerprint {ours:#010x} here, {theirs:#010x} on the peer"
            ),
        }
    }
}

impl core::error::Error for HandshakeError {}

/// Checks a peer's hello against ours.
pub fn check_handshake(protocol: u16, schema: u32) -> Result<(), HandshakeError> {
    if protocol != PROTOCOL_VERSION {
        Err(HandshakeError::Version {
            ours: PROTOCOL_VERSION,
            theirs: protocol,
        })
    } else if schema != SCHEMA_FINGERPRINT {
        Err(HandshakeError::Schema {
            ours: SCHEMA_FINGERPRINT,
            theirs: schema,
        })
    } else {
        Ok(())
    }
}
