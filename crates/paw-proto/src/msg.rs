//! Every message of the protocol: host → device [`Command`]s and device → host [`Reply`]s.
//!
//! Encodings are chosen for size: positions are exact fixed point in micrometres (`i32`, zigzag
//! varints on the wire), speeds are integer mm/min varints, fractions are one byte.

pub use paw_hal::Driver;
use serde::{Deserialize, Serialize};

/// Number of axes every position carries: X, Y, Z, E.
pub const AXES: usize = 4;

/// A position in micrometres (0.001 mm, G-code's usual three decimals), exact.
pub type Micrometres = i32;

/// An axis index: 0 = X, 1 = Y, 2 = Z, 3 = E.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Axis(pub u8);

/// Host → device.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[non_exhaustive]
pub enum Command {
    /// Opens a session: the host's protocol version and schema fingerprint.
    Hello {
        /// [`crate::PROTOCOL_VERSION`] of the host.
        protocol: u16,
        /// [`crate::SCHEMA_FINGERPRINT`] of the host.
        schema: u32,
    },
    /// Configures one axis.
    ConfigureAxis(AxisConfig),
    /// A coordinated linear move of all axes to an absolute target.
    Move(LinearMove),
    /// A joint-space cubic segment per axis (keypoint splines, streamed via points).
    Segment(JointSegment),
    /// Waits this many milliseconds, in queue order.
    Dwell {
        /// Duration in ms.
        ms: u32,
    },
    /// Declares the current position to be this (G92), in queue order.
    SetPosition {
        /// New position per axis.
        position: [Micrometres; AXES],
    },
    /// Decelerates to a stop along the current profile and holds (urgent).
    FeedHold,
    /// Resumes after a feed hold (urgent).
    Resume,
    /// Stops pulses at the next tick and flushes the queue (urgent).
    EmergencyStop,
    /// Asks for one [`Reply::Status`].
    QueryStatus,
    /// Enables or disables the stepper drivers (M17 / M18, M84); the host sends it when the
    /// queue is empty.
    Motors {
        /// Drivers on.
        enabled: bool,
    },
}

impl Command {
    /// Urgent commands act at once, ahead of queued motion, even when the queue is full.
    pub fn is_urgent(&self) -> bool {
        matches!(self, Self::FeedHold | Self::Resume | Self::EmergencyStop)
    }

    /// Commands that take a move-queue slot on the device (flow-controlled by the host).
    pub fn uses_queue_slot(&self) -> bool {
        matches!(
            self,
            Self::Move(_) | Self::Segment(_) | Self::Dwell { .. } | Self::SetPosition { .. }
        )
    }
}

/// Per-axis configuration.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct AxisConfig {
    /// Which axis.
    pub axis: Axis,
    /// Full steps per mm, in thousandths (80 steps/mm = 80 000).
    pub steps_per_mm_milli: u32,
    /// Microstep divisor (1, 2, 4, … 256).
    pub microstep: u16,
    /// Reverse the direction pin.
    pub invert: bool,
    /// Maximum feed, mm/min.
    pub max_feed: u32,
    /// Maximum acceleration, mm/s².
    pub max_accel: u32,
    /// Soft limits (min, max), if any.
    pub soft_limits: Option<(Micrometres, Micrometres)>,
    /// The stepper driver on this axis, which decides the microstep-select pin levels; `None`
    /// keeps the board's own (what it has fitted).
    pub driver: Option<Driver>,
}

/// A coordinated linear move: every axis follows one path profile.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LinearMove {
    /// Absolute target per axis.
    pub target: [Micrometres; AXES],
    /// Path feed rate, mm/min (≥ 1).
    pub feed: u32,
    /// Blend (ramp) fraction in 1/255 units: 51 = 0.2, 0 = use the axis acceleration limits.
    pub ramp: u8,
    /// Entry speed as a fraction of `feed` in 1/255 units (lookahead), 0 = from rest.
    pub entry: u8,
    /// Exit speed as a fraction of `feed` in 1/255 units, 0 = to rest.
    pub exit: u8,
}

impl LinearMove {
    /// The typical 4-axis move the protocol's size figure is measured on (docs/protocol.md):
    /// `X123.456 Y45.678 Z0.3 E812.5 F3000`, ramp 0.2, entering and leaving at 60 % of the feed.
    pub const EXAMPLE: Self = Self {
        target: [123_456, 45_678, 300, 812_500],
        feed: 3000,
        ramp: 51,
        entry: 153,
        exit: 153,
    };
}

/// A joint-space cubic per axis from the current state to `end` over `duration_us`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct JointSegment {
    /// Duration in microseconds (> 0).
    pub duration_us: u32,
    /// End position per axis.
    pub end: [Micrometres; AXES],
    /// End velocity per axis, µm/s.
    pub end_velocity: [i32; AXES],
}

/// Device → host.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[non_exhaustive]
pub enum Reply {
    /// Answer to [`Command::Hello`]: what the host configures its simulation from.
    Hello(DeviceInfo),
    /// The command was taken; this many move-queue slots are free now.
    Accepted {
        /// Index of the command (0 = first command of the session).
        command: u32,
        /// Free move-queue slots.
        free_slots: u16,
    },
    /// One status report.
    Status(Status),
    /// A command was refused and nothing of it executed.
    Error {
        /// Index of the command refused.
        command: u32,
        /// Why.
        code: ErrorCode,
    },
    /// Something happened on the board.
    Event(Event),
}

/// What a device tells about itself in its hello.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct DeviceInfo {
    /// Firmware version (major, minor, patch).
    pub firmware: (u8, u8, u8),
    /// The device's [`crate::PROTOCOL_VERSION`].
    pub protocol: u16,
    /// The device's [`crate::SCHEMA_FINGERPRINT`].
    pub schema: u32,
    /// Real-time interrupt rate, Hz.
    pub tick_hz: u32,
    /// Number of axes driven.
    pub axes: u8,
    /// Move-queue capacity.
    pub queue_capacity: u16,
}

/// The machine's state.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum MachineState {
    /// Nothing queued, not moving.
    Idle,
    /// Executing the queue.
    Running,
    /// Stopped by a feed hold; resumable.
    Hold,
    /// Stopped by an emergency stop; the queue was flushed.
    EStop,
    /// Stopped by an error.
    Error,
}

/// A status report.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Status {
    /// Position per axis in steps.
    pub steps: [i32; AXES],
    /// Position per axis in micrometres.
    pub position: [Micrometres; AXES],
    /// Machine state.
    pub state: MachineState,
    /// Moves waiting in the queue.
    pub queue_depth: u16,
    /// CRC-32 over every step event so far (see docs/protocol.md).
    pub trace_checksum: u32,
}

/// Why a command was refused.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[non_exhaustive]
pub enum ErrorCode {
    /// Protocol version or schema fingerprint differ.
    VersionMismatch,
    /// A value out of its range (zero feed, zero duration, …).
    OutOfRange,
    /// A target outside the axis' soft limits.
    SoftLimit,
    /// A microstep divisor that is not a power of two in 1..=256.
    InvalidMicrostep,
    /// A move-queue command sent with no free slot.
    QueueFull,
    /// Refused while in emergency stop.
    EStopActive,
    /// An axis index beyond the device's axes.
    NoSuchAxis,
    /// A microstep divisor the axis' driver cannot select (e.g. 1/32 on an A4988).
    UnsupportedMicrostep,
    /// Not run because an earlier command of this session was refused: a job stops at its
    /// first refused command (a new hello starts over).
    AfterRefusal,
}

/// Something the device reports without being asked.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Event {
    /// The command with this index finished executing.
    MoveFinished {
        /// Index of the command.
        command: u32,
    },
    /// An axis hit a limit.
    LimitReached {
        /// Which axis.
        axis: Axis,
    },
}
