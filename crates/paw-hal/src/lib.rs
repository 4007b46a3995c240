//! # paw-hal — the hardware paw drives, as traits
//!
//! `#![no_std]`, no chip types. The step engine and the device are generic over these traits, so
//! the same code runs on an STM32 (firmware/), on the host's simulated board, and in tests.
//! Pins are embedded-hal 1.0 [`OutputPin`]s.
#![no_std]
#![deny(missing_docs)]

use embedded_hal::digital::{OutputPin, PinState};

pub mod joint;
pub mod machine;
pub mod switch;
pub mod tool;
pub use joint::{DcJointPins, HBridge, JointPins, NoCounter, QuadratureCounter, JOINTS};
pub use machine::MachinePins;
pub use tool::{PwmTool, ServoTool, Tool, ToolPins, FULL_DUTY};

/// Number of axes paw drives: X, Y, Z, E.
pub const AXES: usize = 4;

/// The farthest step a board's step counter holds, ±2³⁰ (the engine's fixed point keeps 32
/// fractional bits in an `i64`, with headroom).
pub const MAX_STEPS: i64 = 1 << 30;

/// Timing of one axis' step/dir driver, in real-time-interrupt ticks (what the engine counts).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct StepTiming {
    /// Ticks the step pin stays at a level after an edge (≥ 1): high, then at least as long
    /// low, for a driver stepping on rising edges; either level, for a dual-edge one.
    pub pulse_ticks: u8,
    /// Ticks between a direction change and the next step edge (≥ 1).
    pub dir_setup_ticks: u8,
    /// The driver steps on both edges (TMC `dedge`): a step is one toggle of the pin, not a
    /// pulse, so it takes half the pin writes and half the time.
    pub dual_edge: bool,
}

impl Default for StepTiming {
    fn default() -> Self {
        Self {
            pulse_ticks: 1,
            dir_setup_ticks: 1,
            dual_edge: false,
        }
    }
}

impl StepTiming {
    /// Ticks from one step to the earliest next one: a pulse high and as long low, or one
    /// level for a dual-edge driver.
    pub fn period_ticks(&self) -> u32 {
        let p = u32::from(self.pulse_ticks.max(1));
        if self.dual_edge {
            p
        } else {
            2 * p
        }
    }

    /// The fastest this axis steps at a tick of `tick_hz`, steps per second.
    pub fn max_rate_hz(&self, tick_hz: u32) -> f64 {
        f64::from(tick_hz) / f64::from(self.period_ticks())
    }
}

/// A driver's timing as its datasheet gives it, in nanoseconds: the shortest step pulse (high
/// and low alike) and the direction set-up before a step edge.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct DriverTiming {
    /// Shortest step pulse, high or low, ns.
    pub pulse_ns: u32,
    /// Shortest time from a direction change to the next step edge, ns.
    pub dir_setup_ns: u32,
    /// The driver steps on both edges (TMC `dedge`).
    pub dual_edge: bool,
}

impl DriverTiming {
    /// The same timing in whole ticks of `tick_hz`, each figure rounded up (at least one tick,
    /// at most 255).
    pub fn ticks(&self, tick_hz: u32) -> StepTiming {
        let of = |ns: u32| {
            let t = (u64::from(ns) * u64::from(tick_hz)).div_ceil(1_000_000_000);
            t.clamp(1, 255) as u8
        };
        StepTiming {
            pulse_ticks: of(self.pulse_ns),
            dir_setup_ticks: of(self.dir_setup_ns),
            dual_edge: self.dual_edge,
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
    /// Sets a tool output (spindle, coolant, fan, servo; see [`Tool`] for what `value`
    /// means); boards without that output ignore it.
    fn set_tool(&mut self, tool: Tool, value: u16) {
        let _ = (tool, value);
    }
    /// The switches closed now (a [`switch`] mask; the engine reads it once per tick); boards
    /// without switch inputs report none.
    fn switches(&mut self) -> u16 {
        0
    }
    /// The switches this board wires (a [`switch`] mask): the control buttons among them are
    /// read every profile tick. Called from the main loop.
    fn wired(&self) -> u16 {
        0
    }
    /// Drives DC joint `joint`'s H-bridge at `duty` / 65 535 of full voltage, forward when
    /// positive (see [`joint`]); boards without that joint ignore it. Called from the main
    /// loop, never from the interrupt.
    fn set_drive(&mut self, joint: usize, duty: i32) {
        let _ = (joint, duty);
    }
    /// DC joint `joint`'s encoder counter, its low 16 bits (see [`QuadratureCounter`]); 0 on
    /// boards without it. Called from the main loop.
    fn encoder(&mut self, joint: usize) -> u16 {
        let _ = joint;
        0
    }
}

/// One axis' pins, any embedded-hal output pins; [`PinAxes`] combines four into [`StepOutputs`].
#[derive(Debug)]
pub struct AxisPins<P> {
    /// Step pin.
    pub step: P,
    /// Direction pin.
    pub dir: P,
    /// Enable pin (active low, as on A4988/DRV8825/TMC drivers), if wired to this axis.
    pub enable: Option<P>,
    /// Microstep-select pins MS1, MS2, MS3 of this axis' driver, where wired (many boards set
    /// microstepping by jumpers or over UART and wire none).
    pub ms: [Option<P>; 3],
    /// Reverse the direction pin.
    pub invert_dir: bool,
}

/// Four axes of embedded-hal pins as [`StepOutputs`]. Boards whose pins differ in type erase
/// them first (every HAL paw uses has an erased pin type).
#[derive(Debug)]
pub struct PinAxes<P> {
    /// X, Y, Z, E.
    pub axes: [AxisPins<P>; AXES],
}

impl<P: OutputPin> StepOutputs for PinAxes<P> {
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
    fn set_microstep(&mut self, axis: usize, levels: u8) {
        if let Some(a) = self.axes.get_mut(axis) {
            for (i, pin) in a.ms.iter_mut().enumerate() {
                if let Some(p) = pin.as_mut() {
                    let _ = p.set_state(PinState::from(levels & (1 << i) != 0));
                }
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
    /// Allegro A4988 (datasheet table 1, MS1 MS2 MS3): full 000, 1/2 100, 1/4 010, 1/8 110,
    /// 1/16 111.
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
    /// TI DRV8825 (MODE0 MODE1 MODE2): full 000, 1/2 100, 1/4 010, 1/8 110, 1/16 001,
    /// 1/32 101 (and 011, 111).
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
    /// Trinamic TMC2209 in standalone (step/dir) mode, MS1 MS2: 1/8 00, 1/16 11, 1/32 10,
    /// 1/64 01 (interpolated to 1/256 inside the driver); no full, half or quarter steps.
    pub const TMC2209_STANDALONE: Self = Self {
        levels: [
            None,
            None,
            None,
            Some(0b00),
            Some(0b11),
            Some(0b01),
            Some(0b10),
            None,
            None,
        ],
    };

    /// Pin levels for a divisor of `2^log2`, if the driver supports it.
    pub fn levels_for(&self, log2: u32) -> Option<u8> {
        self.levels.get(log2 as usize).copied().flatten()
    }
}

/// The stepper driver fitted to an axis: it decides which microstep divisors exist and which
/// MS1..MS3 levels select them. Named in the machine configuration (`driver = "a4988"`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Driver {
    /// Allegro A4988: 1, 2, 4, 8, 16.
    A4988,
    /// TI DRV8825: 1 … 32.
    Drv8825,
    /// Trinamic TMC2209 set by its MS1/MS2 pins: 8, 16, 32, 64.
    Tmc2209Standalone,
    /// Microstepping set off the board's pins (jumpers, or a driver configured over UART): any
    /// divisor is taken as given and no pin is driven.
    #[default]
    Fixed,
}

impl Driver {
    /// The driver's pin table; `None` for [`Driver::Fixed`], which has no pins to drive.
    pub fn table(self) -> Option<MicrostepTable> {
        match self {
            Self::A4988 => Some(MicrostepTable::A4988),
            Self::Drv8825 => Some(MicrostepTable::DRV8825),
            Self::Tmc2209Standalone => Some(MicrostepTable::TMC2209_STANDALONE),
            Self::Fixed => None,
        }
    }

    /// Whether the driver can do a divisor of `2^log2` (1 … 256 for a fixed setting).
    pub fn supports(self, log2: u32) -> bool {
        match self.table() {
            Some(t) => t.levels_for(log2).is_some(),
            None => log2 <= 8,
        }
    }

    /// The MS1..MS3 levels for `2^log2`: `None` when there are no pins to drive or the divisor
    /// is not the driver's.
    pub fn levels(self, log2: u32) -> Option<u8> {
        self.table().and_then(|t| t.levels_for(log2))
    }

    /// The datasheet's step timing: A4988 1 µs pulses and 200 ns direction set-up, DRV8825
    /// 1.9 µs and 650 ns, TMC2209 100 ns and 20 ns; a driver paw does not know gets the
    /// DRV8825's, the slowest of them.
    pub fn timing(self) -> DriverTiming {
        let (pulse_ns, dir_setup_ns) = match self {
            Self::A4988 => (1000, 200),
            Self::Drv8825 | Self::Fixed => (1900, 650),
            Self::Tmc2209Standalone => (100, 20),
        };
        DriverTiming {
            pulse_ns,
            dir_setup_ns,
            dual_edge: false,
        }
    }

    /// The name used in the machine configuration.
    pub fn name(self) -> &'static str {
        match self {
            Self::A4988 => "a4988",
            Self::Drv8825 => "drv8825",
            Self::Tmc2209Standalone => "tmc2209-standalone",
            Self::Fixed => "fixed",
        }
    }

    /// The divisors it supports, for messages: `1, 2, 4, 8, 16`.
    pub fn divisors(self) -> impl Iterator<Item = u32> {
        (0..=8u32)
            .filter(move |&l| self.supports(l))
            .map(|l| 1 << l)
    }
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
