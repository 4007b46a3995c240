//! # paw-sim — models of the hardware paw drives
//!
//! - [`board`]: the simulated board — the same paw-device, paw-motion and paw-proto code as the
//!   firmware, on a virtual tick clock, with pins that record every step and every level;
//! - [`bootloader`]: the STM32F405's system-memory bootloader (ST AN3155) and its flash, so
//!   that `paw flash` and `stm32flash` can be tested with no chip;
//! - [`motor`]: its DC joints — a rotor on an H-bridge and a quadrature encoder, the plant the
//!   device's joint loops close on;
//! - [`uart`]: a serial line's rate, so a simulated board receives and answers no faster than
//!   its UART at a given baud would.
//!
//! Both serve any [`paw_proto::transport::Transport`]: an in-memory pair in unit tests, a
//! pseudo-terminal in the loopback tests and `paw sim`.

pub mod board;
pub mod bootloader;
pub mod motor;
pub mod resonance;
pub mod uart;

pub use board::{tool_row, RecordingPins, SimBoard, SIM_DRIVERS, SIM_TICK_HZ, TRACE_HEADER};
pub use bootloader::{Bootloader, Faults, Flash};
pub use motor::DcMotor;
pub use resonance::{Carriage, Melt, Sample, SAMPLE_TICKS};
pub use uart::Paced;
