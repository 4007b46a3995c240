//! # paw-hal — the hardware paw drives, as traits
//!
//! `#![no_std]`, no chip types. The step engine and the device are generic over these traits, so
//! the same code runs on an STM32 (firmware/), on the host's simulated board, and in tests.
//! Pins are embedded-hal 1.0 [`OutputPin`]s.
#![no_std]
#![deny(missing_docs)]

use embedded_hal::digital::{OutputPin, PinState};

/// Number of axes paw drives: X, Y, Z, E.
pub const AXES: usize = 4;

/// Timing of a step/dir driver, in real-time-interrupt ticks.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct StepTiming {
    /// Ticks the step pin stays high (≥ 1); the pin then stays low at least as long.
    pub pulse_ticks: u8,
    /// Ticks between a direction change and the next step edge (≥ 1).
    pub dir_setup_ticks: u8,
}

impl Default for StepTiming {
    fn default() -> Self {
        Self {
            pulse_ticks: 1,
            dir_setup_ticks: 1,
        }
    }
}

/// The step/dir outputs of all axes, as the real-time interrupt drives them.
///
/// Implementations must be cheap and infallible: the interrupt path ignores pin errors (a GPIO
/// write cannot fail on the chips paw supports) and never panics.
pub trait StepOutputs {
    /// Sets the step pin of `axis` high or low.
    fn set_step(&mut self, axis: usize, high: bool);
    /// Sets the direction pin of `axis`: `true` is the positive direction (before inversion).
    fn set_dir(&mut self, axis: usize, positive: bool);
    /// Enables (`true`) or disables all drivers.
    fn set_enabled(&mut self, enabled: bool);
    /// Applies microstep-select levels (MS1..MS3, bit 0 = MS1) to `axis`; boards without
    /// MSx pins ignore it.
    fn set_microstep(&mut self, axis: usize, levels: u8) {
        let _ = (axis, levels);
    }
}

/// One axis' pins, any embedded-hal output pins; [`PinAxes`] combines four into [`StepOutputs`].
#[derive(Debug)]
pub struct AxisPins<S, D, E> {
    /// Step pin.
    pub step: S,
    /// Direction pin.
    pub dir: D,
    /// Enable pin (active low, as on A4988/DRV8825/TMC drivers), if wired.
    pub enable: Option<E>,
    /// Reverse the direction pin.
    pub invert_dir: bool,
}

/// Four axes of embedded-hal pins as [`StepOutputs`].
#[derive(Debug)]
pub struct PinAxes<S, D, E> {
    /// X, Y, Z, E.
    pub axes: [AxisPins<S, D, E>; AXES],
}

impl<S: OutputPin, D: OutputPin, E: OutputPin> StepOutputs for PinAxes<S, D, E> {
    fn set_step(&mut self, axis: usize, high: bool) {
        if let Some(a) = self.axes.get_mut(axis) {
            let _ = a.step.set_state(PinState::from(high));
        }
    }
    fn set_dir(&mut self, axis: usize, positive: bool) {
        if let Some(a) = self.axes.get_mut(axis) {
            let _ = a.dir.set_state(PinState::from(positive != a.invert_dir));
        }
    }
    fn set_enabled(&mut self, enabled: bool) {
        for a in &mut self.axes {
            if let Some(e) = a.enable.as_mut() {
                let _ = e.set_state(PinState::from(!enabled));
            }
        }
    }
}

/// A microstep-select table: pin levels for each divisor (1, 2, 4, … 256 by log2 index).
///
/// `None` marks a divisor the driver cannot do.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct MicrostepTable {
    /// Levels of MS1, MS2, MS3 (bit 0 = MS1) for divisor 2^i at index i.
    pub levels: [Option<u8>; 9],
}

impl MicrostepTable {
    /// Allegro A4988: full, 1/2, 1/4, 1/8, 1/16 (the seed's PTP bits).
    pub const A4988: Self = Self {
        levels: [
            Some(0b000),
            Some(0b001),
            Some(0b010),
            Some(0b011),
            Some(0b111),
            None,
            None,
            None,
            None,
        ],
    };
    /// TI DRV8825: full to 1/32.
    pub const DRV8825: Self = Self {
        levels: [
            Some(0b000),
            Some(0b001),
            Some(0b010),
            Some(0b011),
            Some(0b100),
            Some(0b101),
            None,
            None,
            None,
        ],
    };

    /// Pin levels for a divisor of `2^log2`, if the driver supports it.
    pub fn levels_for(&self, log2: u32) -> Option<u8> {
        self.levels.get(log2 as usize).copied().flatten()
    }
}

/// Microstep-select pins of the drivers.
pub trait MicrostepSelect {
    /// Applies MS1..MS3 levels (bit 0 = MS1) to `axis`.
    fn select(&mut self, axis: usize, levels: u8);
}

/// The periodic real-time interrupt: SysTick under QEMU, SysTick or a TIMx on hardware.
pub trait TickSource {
    /// The tick rate in Hz.
    fn rate_hz(&self) -> u32;
    /// Starts the periodic interrupt.
    fn start(&mut self);
    /// Stops it.
    fn stop(&mut self);
}

/// A non-blocking byte link (a UART, a pseudo-terminal).
pub trait ByteLink {
    /// Copies received bytes into `buf`; returns how many (0 when none are waiting).
    fn read(&mut self, buf: &mut [u8]) -> usize;
    /// Queues bytes for sending; returns how many were taken (fewer when the buffer is full).
    fn write(&mut self, bytes: &[u8]) -> usize;
}

/// A millisecond clock for link timers.
pub trait Clock {
    /// Milliseconds since an arbitrary start; never decreases.
    fn now_ms(&self) -> u64;
}
