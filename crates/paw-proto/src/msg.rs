//! Every message of the protocol: host → device [`Command`]s and device → host [`Reply`]s.
//!
//! Encodings are chosen for size: positions are exact fixed point in micrometres (`i32`, zigzag
//! varints on the wire), feeds are thousandths of mm/min (varints), fractions are one byte, and
//! streams of short moves travel as [`MoveBatch`]es of deltas.

use postcard_schema::Schema;
use serde::{Deserialize, Serialize};

/// Number of axes every position carries: X, Y, Z, E.
pub const AXES: usize = 4;

/// A position in micrometres (0.001 mm, G-code's usual three decimals), exact.
pub type Micrometres = i32;

/// An axis index: 0 = X, 1 = Y, 2 = Z, 3 = E.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Schema)]
pub struct Axis(pub u8);

/// DC joints the wire addresses (a board's `paw_hal::JOINTS`).
pub const JOINTS: usize = 4;

/// The stepper driver fitted to an axis, as the wire names it; the board reads it as its own
/// `paw_hal::Driver` (the same four, in this order).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Schema)]
pub enum Driver {
    /// Allegro A4988.
    A4988,
    /// TI DRV8825.
    Drv8825,
    /// Trinamic TMC2209 set by its MS1/MS2 pins.
    Tmc2209Standalone,
    /// Microstepping set off the board's pins: no pin driven.
    Fixed,
}

/// A machine output besides the steppers, as the wire names it; the board's `paw_hal::Tool`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Schema)]
pub enum Tool {
    /// Spindle speed or laser power (PWM): value = duty in 1/65 535 of full.
    Spindle,
    /// Mist coolant (M7): value 0 = off, anything else on.
    CoolantMist,
    /// Flood coolant (M8): value 0 = off, anything else on.
    CoolantFlood,
    /// Part-cooling fan (PWM): value = duty in 1/65 535 of full.
    Fan,
    /// RC servo `n`: value = pulse width in µs.
    Servo(u8),
}

/// Moves a [`MoveBatch`] carries at most (one frame's worth of short moves).
pub const BATCH: usize = 8;

/// Host → device. Exhaustive on purpose: a new command is a new schema (the handshake's
/// fingerprint changes), and every device must say what it does with it — a `match` without a
/// catch-all arm does not compile until it does.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Schema)]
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
    /// A joint-space cubic segment per axis (keypoint splines, streamed via points); with a
    /// [`Command::SegmentJoints`] right before it, per DC joint too.
    Segment(JointSegment),
    /// Up to [`BATCH`] linear moves, each a delta from the previous move's target.
    Moves(MoveBatch),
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
    /// Sets a tool output in queue order: between the move before it and the move after it,
    /// without stopping the motion.
    Tool(ToolChange),
    /// Which switches are hard limits (a `paw_hal::switch` mask; 0 = none): one that closes
    /// while the machine moves stops every pulse within a tick and raises the alarm.
    HardLimits {
        /// The switch mask.
        mask: u16,
    },
    /// Homes one axis on its switch (G28 with endstops): seek, pull off, approach slowly, set
    /// the position, pull off to the home position. It runs alone: when everything before it
    /// has run, and the board takes no queued command after it until it reports
    /// [`Event::Homed`] (they are refused as [`ErrorCode::Busy`]).
    Home(HomeAxis),
    /// A probing move (G38.2–G38.5): a linear move that stops, at the acceleration limit, where
    /// the probe input changes, and reports [`Event::Probed`]. It runs alone, as [`Command::Home`].
    Probe(ProbeMove),
    /// Asks for the last probe's result (a [`Reply::Probe`]).
    QueryProbe,
    /// Clears a latched emergency stop or alarm (GRBL's `$X`), leaving the board idle where it
    /// stands (urgent). A new session never clears them.
    Unlock,
    /// Stops the job (urgent): a feed hold, and once the machine stands, everything queued and
    /// the held remainder are dropped; the board is then idle at its exact position.
    Abort,
    /// Feed override (urgent): every move the board has not yet planned runs at this percentage
    /// of its feed (10…200; capped by the axes' limits), reached at the acceleration limit.
    FeedOverride {
        /// Percent of the programmed feed.
        percent: u8,
    },
    /// Rapid override (urgent): every rapid (G0) move the board has not yet planned runs at this
    /// percentage of its speed (1…100; Grbl's 25 / 50 / 100).
    RapidOverride {
        /// Percent of the rapid speed.
        percent: u8,
    },
    /// Whether the moves received from now on are rapids (G0) — the feed override leaves them
    /// alone, the rapid override scales them. Sent when the program switches; `false` after a
    /// hello.
    MotionMode {
        /// G0.
        rapid: bool,
    },
    /// Configures one DC joint's closed loop (encoder, gains, limits, rate); it takes effect
    /// at once (send it before the joint's first segment).
    ConfigureJoint(JointConfig),
    /// The DC joints' part of the [`Command::Segment`] that comes next (it must be the very
    /// next command; anything else in between drops it): a cubic per DC joint over the
    /// segment's duration. A segment without one holds the DC joints where they are.
    SegmentJoints(JointEnds),
    /// Asks for one DC joint's [`Reply::Joint`].
    QueryJoint {
        /// Which joint.
        joint: u8,
    },
    /// The link watchdog (machine config `host_timeout_ms`; 0, the default, turns it off):
    /// a board that receives no command for `ms` while it moves holds, then drops its queue
    /// once it stands (as [`Command::Abort`]), keeping its exact position. A new session turns
    /// it off until its host sends this again.
    HostTimeout {
        /// Milliseconds without a command, 0 = off.
        ms: u16,
    },
    /// One axis' input shaper (machine config `shaper`, `M593`), as fixed-point impulses the
    /// host worked out. A change is refused [`ErrorCode::Busy`] unless the machine stands
    /// idle; the same shaper again is accepted at any time and changes nothing.
    Shaper(ShaperConfig),
    /// Pressure advance on E (machine config `pressure_advance`, `M900 K`): E leads by K times
    /// the extrusion speed averaged over a window, and every axis runs half that window late.
    /// Refused and accepted as [`Command::Shaper`] is.
    PressureAdvance(AdvanceConfig),
}

/// Impulses a shaper has at most on the wire.
pub const MAX_IMPULSES: usize = 4;

/// One axis' input shaper on the wire: its impulses in the board's fixed point.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize, Schema)]
pub struct ShaperConfig {
    /// Which axis.
    pub axis: Axis,
    /// The profile rate the delays count, Hz (the board's tick rate / 8): refused
    /// ([`ErrorCode::OutOfRange`]) unless it is the board's own.
    pub profile_hz: u32,
    /// (weight in 2⁻¹⁶, delay in profile ticks) per impulse, the first at delay 0, the
    /// weights summing to exactly 2¹⁶; none: shaping off.
    pub impulses: heapless::Vec<(u32, u16), MAX_IMPULSES>,
}

/// Pressure advance on the wire, in the board's fixed point.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Schema)]
pub struct AdvanceConfig {
    /// The profile rate the window counts, Hz, as [`ShaperConfig::profile_hz`].
    pub profile_hz: u32,
    /// Half the averaging window, profile ticks.
    pub half: u16,
    /// K / window, 2⁻¹⁶ per profile tick (0: off).
    pub gain: u32,
}

/// One axis' homing cycle, in the axis' machine coordinates.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Schema)]
pub struct HomeAxis {
    /// Which axis (X, Y or Z: the ones with a switch).
    pub axis: Axis,
    /// The switch is at the axis' maximum (seek towards +); otherwise at its minimum.
    pub positive: bool,
    /// Seek feed, thousandths of mm/min.
    pub seek: u32,
    /// Approach feed (the slow second touch), thousandths of mm/min.
    pub feed: u32,
    /// How far the seek looks for the switch, µm (> 0).
    pub search: Micrometres,
    /// How far the axis backs off the switch, µm (> 0).
    pub pull_off: Micrometres,
    /// The machine position the axis ends at, µm: `pull_off` away from where the switch
    /// closes on the slow approach.
    pub home: Micrometres,
}

/// A probing move.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Schema)]
pub struct ProbeMove {
    /// Absolute target per axis: where the move ends if the probe never changes.
    pub target: [Micrometres; AXES],
    /// Feed, thousandths of mm/min.
    pub feed: u32,
    /// Away from the work (G38.4/G38.5): until the probe opens; otherwise until it closes.
    pub away: bool,
}

/// What a probing move found.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Schema)]
pub struct ProbeResult {
    /// The probe changed during the move.
    pub contact: bool,
    /// Where it changed (the step at which the board read it), µm; the move's end without a
    /// contact.
    pub position: [Micrometres; AXES],
}

/// How a homing cycle ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Schema)]
pub enum HomeOutcome {
    /// The axis stands at its home position.
    Homed,
    /// The switch did not close within the search distance.
    NotFound,
    /// The switch stayed closed after the pull-off (pressed and will not release).
    Stuck,
}

/// A tool output's new value, in queue order.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Schema)]
pub struct ToolChange {
    /// Which output.
    pub tool: Tool,
    /// Its value (see [`Tool`]: duty in 1/65 535, on/off, or servo pulse µs).
    pub value: u16,
    /// Laser mode (M4): the spindle's power follows the path speed, `value` at the feed of
    /// each move, so a laser burns evenly through accelerations and corners.
    pub laser: bool,
}

impl Command {
    /// Urgent commands act at once, ahead of queued motion, even when the queue is full.
    pub fn is_urgent(&self) -> bool {
        matches!(
            self,
            Self::FeedHold
                | Self::Resume
                | Self::EmergencyStop
                | Self::Unlock
                | Self::Abort
                | Self::FeedOverride { .. }
                | Self::RapidOverride { .. }
        )
    }

    /// Move-queue slots the command takes on the device (flow-controlled by the host).
    pub fn queue_slots(&self) -> u16 {
        match self {
            Self::Moves(b) => b.moves.len() as u16,
            Self::Move(_)
            | Self::Segment(_)
            | Self::Dwell { .. }
            | Self::SetPosition { .. }
            | Self::Tool(_)
            | Self::Home(_)
            | Self::Probe(_) => 1,
            // Acted on as they arrive (or configuring what the queued moves run with).
            Self::Hello { .. }
            | Self::QueryStatus
            | Self::QueryProbe
            | Self::QueryJoint { .. }
            | Self::Shaper(_)
            | Self::PressureAdvance(_)
            | Self::Motors { .. }
            | Self::EmergencyStop
            | Self::FeedHold
            | Self::Abort
            | Self::Resume
            | Self::Unlock
            | Self::FeedOverride { .. }
            | Self::RapidOverride { .. }
            | Self::HardLimits { .. }
            | Self::HostTimeout { .. }
            | Self::MotionMode { .. }
            | Self::ConfigureAxis(_)
            | Self::ConfigureJoint(_)
            | Self::SegmentJoints(_) => 0,
        }
    }

    /// Command indices the command takes: one per move of a batch, one for anything else (an
    /// empty batch too, so every command has an index to answer).
    pub fn indices(&self) -> u32 {
        match self {
            Self::Moves(b) => (b.moves.len() as u32).max(1),
            _ => 1,
        }
    }
}

/// Per-axis configuration.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Schema)]
pub struct AxisConfig {
    /// Which axis.
    pub axis: Axis,
    /// Steps per mm as the driver counts them (at `microstep`), in thousandths: GRBL's `$100`,
    /// Marlin's `M92` (80 steps/mm = 80 000).
    pub steps_per_mm_milli: u32,
    /// Microstep divisor (1, 2, 4, … 256).
    pub microstep: u16,
    /// Reverse the direction pin.
    pub invert: bool,
    /// Maximum feed, mm/min.
    pub max_feed: u32,
    /// Maximum acceleration, mm/s².
    pub max_accel: u32,
    /// Maximum jerk, mm/s³; 0 = none (linear moves as trapezoids). With it, every linear move
    /// that moves only axes with a jerk limit runs as a jerk-limited S-curve.
    pub max_jerk: u32,
    /// Soft limits (min, max), if any.
    pub soft_limits: Option<(Micrometres, Micrometres)>,
    /// The stepper driver on this axis, which decides the microstep-select pin levels; `None`
    /// keeps the board's own (what it has fitted).
    pub driver: Option<Driver>,
    /// Shortest step pulse (high, and as long low), ns; 0 = the driver's datasheet figure.
    pub pulse_ns: u32,
    /// Shortest direction set-up before a step edge, ns; 0 = the driver's datasheet figure.
    pub dir_setup_ns: u32,
    /// The driver steps on both edges of the step pin (TMC `dedge`).
    pub dual_edge: bool,
}

/// A coordinated linear move: every axis follows one path profile.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Schema)]
pub struct LinearMove {
    /// Absolute target per axis.
    pub target: [Micrometres; AXES],
    /// Path feed rate, thousandths of mm/min (≥ 1 = 0.001 mm/min).
    pub feed: u32,
    /// Blend (ramp) fraction in 1/255 units: 51 = 0.2, 0 = use the axis acceleration limits.
    pub ramp: u8,
    /// Highest entry speed as a fraction of `feed` in 1/255 units (the host's junction speed
    /// into this move), 0 = from rest. The device never enters faster than the previous move
    /// was planned to leave.
    pub entry: u8,
    /// Highest exit speed as a fraction of `feed` in 1/255 units (the junction into the next
    /// move), 0 = to rest. The device lowers it to what lets it stop before its queue ends.
    pub exit: u8,
}

/// Linear moves in a row, each a delta from the previous one's target, sharing feed and ramp:
/// a stream of short moves at a few bytes each.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Schema)]
pub struct MoveBatch {
    /// Feed of every move, thousandths of mm/min; `None` keeps the feed of the move before.
    pub feed: Option<u32>,
    /// Blend (ramp) fraction in 1/255 units, as [`LinearMove::ramp`].
    pub ramp: u8,
    /// The moves, in order.
    pub moves: heapless::Vec<DeltaMove, BATCH>,
}

/// One move of a [`MoveBatch`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Schema)]
pub struct DeltaMove {
    /// Target minus the previous move's target, µm per axis.
    pub delta: [Micrometres; AXES],
    /// Highest exit speed (junction into the next move) as a fraction of the feed, 1/255
    /// units; also the highest entry speed of the next move of the batch.
    pub exit: u8,
}

impl LinearMove {
    /// The typical 4-axis move the protocol's size figure is measured on (docs/protocol.md):
    /// `X123.456 Y45.678 Z0.3 E812.5 F3000`, ramp 0.2, entering and leaving at 60 % of the feed.
    pub const EXAMPLE: Self = Self {
        target: [123_456, 45_678, 300, 812_500],
        feed: 3_000_000,
        ramp: 51,
        entry: 153,
        exit: 153,
    };
}

/// A joint-space cubic per axis from the current state to `end` over `duration_us`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Schema)]
pub struct JointSegment {
    /// Duration in microseconds (> 0).
    pub duration_us: u32,
    /// End position per axis.
    pub end: [Micrometres; AXES],
    /// End velocity per axis, µm/s.
    pub end_velocity: [i32; AXES],
}

/// A DC joint's closed loop: a quadrature encoder, a PID at `rate_hz` and an H-bridge whose
/// full duty gives `torque` (docs/firmware.md).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Schema)]
pub struct JointConfig {
    /// Which DC joint (0 … [`JOINTS`] − 1).
    pub joint: u8,
    /// Encoder counts per revolution of the joint (edges of both channels, after the gearbox).
    pub counts_per_rev: u32,
    /// Proportional gain, N·m per rad.
    pub kp: f32,
    /// Integral gain, N·m per rad·s.
    pub ki: f32,
    /// Derivative gain, N·m per rad/s.
    pub kd: f32,
    /// Torque at full duty, N·m: the controller's output is clamped to ±this and sent to the
    /// bridge as a duty of output / torque.
    pub torque: f32,
    /// Control rate, Hz (300 by default in the host's config; 1 … 10 000).
    pub rate_hz: u16,
    /// Joint limits (min, max) in millidegrees: segments ending outside are refused.
    pub limits: Option<(i32, i32)>,
    /// The encoder counts down when the joint turns forward (positive duty).
    pub invert: bool,
}

/// Where a [`JointSegment`] takes the DC joints: a cubic per joint from where the previous
/// segment left it, in millidegrees and millidegrees per second.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Schema)]
pub struct JointEnds {
    /// End angle per DC joint, mdeg.
    pub end: [i32; JOINTS],
    /// End angular velocity per DC joint, mdeg/s.
    pub end_velocity: [i32; JOINTS],
}

/// Device → host.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Schema)]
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
    /// Answer to [`Command::QueryProbe`]: the last probing move's result since power-on.
    Probe(Option<ProbeResult>),
    /// Answer to [`Command::QueryJoint`]: a DC joint's part of the status (a frame has no room
    /// for every joint's in [`Status`]).
    Joint(JointStatus),
}

/// What a device tells about itself in its hello.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Schema)]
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
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Schema)]
pub enum MachineState {
    /// Nothing queued, not moving.
    Idle,
    /// Executing the queue.
    Running,
    /// Stopped by a feed hold (standing still); resumable.
    Hold,
    /// Stopped by an emergency stop; the queue was flushed. Latched: motion is refused until
    /// [`Command::Unlock`]; a new session does not clear it.
    EStop,
    /// Stopped by an error.
    Error,
    /// A hard limit tripped: motion is refused until [`Command::Unlock`]; a new session does
    /// not clear it.
    Alarm,
    /// Decelerating for a feed hold (moving still); [`MachineState::Hold`] once it stands.
    Holding,
}

impl MachineState {
    /// A feed hold, decelerating or standing.
    pub fn is_hold(self) -> bool {
        matches!(self, Self::Hold | Self::Holding)
    }
}

/// A status report.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Schema)]
pub struct Status {
    /// Position per axis in steps.
    pub steps: [i32; AXES],
    /// Position per axis in micrometres.
    pub position: [Micrometres; AXES],
    /// Machine state.
    pub state: MachineState,
    /// Commands waiting in the move queue (its capacity is [`DeviceInfo::queue_capacity`];
    /// those already handed to the step engine are not counted, `state` shows them).
    pub queue_depth: u16,
    /// CRC-32 over every step event so far (see docs/protocol.md).
    pub trace_checksum: u32,
    /// Starved stops since boot: moves the board had to end at standstill because the next
    /// one had not arrived in time (the host had promised a faster exit).
    pub starved: u32,
    /// The switches closed (a `paw_hal::switch` mask: limits X Y Z, the probe) as the step
    /// engine last read them — every tick while hard limits are armed or a homing or probing
    /// move watches one; otherwise as of the last such read.
    pub switches: u16,
}

/// One DC joint's closed loop, as of its last control update.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Schema)]
pub struct JointStatus {
    /// Which joint.
    pub joint: u8,
    /// Configured (the other fields are 0 otherwise).
    pub configured: bool,
    /// Its angle from the encoder, mdeg.
    pub angle: i32,
    /// Tracking error, reference − measured, mdeg.
    pub tracking: i32,
    /// The largest |tracking error| since the session's hello, mdeg.
    pub peak: u32,
    /// Control updates since the session's hello.
    pub updates: u32,
}

/// Why a command was refused.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Schema)]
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
    /// Refused while a hard limit's alarm stands.
    Alarm,
    /// A queued command sent while a homing or probing cycle is queued or running: the host
    /// sends the next one after the cycle's result.
    Busy,
}

/// Something the device reports without being asked.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Schema)]
pub enum Event {
    /// Queued commands finished executing, up to and including this one (one event may
    /// stand for several).
    MoveFinished {
        /// Index of the last command finished.
        command: u32,
        /// Queued commands (moves, dwells, settings changes) finished this session.
        finished: u32,
    },
    /// Move-queue slots came free (moves went to the step engine): after every command up to
    /// `command` there are `free_slots`, as an `Accepted` for that command would say.
    Room {
        /// Index of the last command received.
        command: u32,
        /// Free move-queue slots.
        free_slots: u16,
    },
    /// A hard limit tripped: the machine stopped and stands in alarm (sent once, ahead of any
    /// later status reply).
    Alarm {
        /// The switches that closed (a `paw_hal::switch` mask).
        switches: u16,
        /// The command that was executing.
        command: u32,
    },
    /// A probing move ended (after its stop).
    Probed {
        /// The probing command.
        command: u32,
        /// What it found.
        result: ProbeResult,
    },
    /// A homing cycle ended.
    Homed {
        /// The homing command.
        command: u32,
        /// How.
        outcome: HomeOutcome,
    },
    /// An axis hit a limit.
    LimitReached {
        /// Which axis.
        axis: Axis,
    },
}
