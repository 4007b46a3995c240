//! # paw-device — the board application
//!
//! `#![no_std]`, generic over paw-hal, so it runs unchanged inside the firmware and inside the
//! host's simulated board. Bytes in → [`paw_proto::Link`] → validated commands → units to steps
//! (exact integers) → [`paw_motion`] planner → the move queue the interrupt drains; acks with free
//! slots, status, errors and events back. An invalid command executes nothing.
#![no_std]
#![deny(missing_docs)]

mod axes;
mod device;
mod joints;
mod queue;
pub mod runtime;
pub mod wire;

pub use axes::AxisSettings;
pub use device::{Device, DeviceConfig};
pub use paw_motion::{LocalMotion, MotionPort, QUEUE};
pub use queue::{LEAD_MS, PENDING, START_WAIT_MS};

/// RC servo outputs a board may have (`Tool::Servo(0)` … `Tool::Servo(SERVOS − 1)`).
pub const SERVOS: usize = 4;
