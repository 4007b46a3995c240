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

/// The step, direction, enable and microstep-select outputs of all axes: what the real-time
/// interrupt drives (the main loop reaches them only through the interrupt's owner, as
/// paw-device's runtime does). Axes are given as bitmasks, bit k for axis k, so one call sets
/// every pin that changes in a tick.
///
/// Implementations must be cheap and infallible: the interrupt path ignores pin errors (a GPIO
/// write cannot fail on the chips paw supports) and never panics.
pub trait StepDir {
    /// Sets the step pins of the axes in `mask`, in axis order, each to its bit in `levels`
    /// (set: high).
    fn set_steps(&mut self, mask: u8, levels: u8);
    /// Sets the direction pins of the axes in `mask`, each to its bit in `positive` (set: the
    /// positive direction, before inversion).
    fn set_dirs(&mut self, mask: u8, positive: u8);
    /// Enables (`true`) or disables all drivers.
    fn set_enabled(&mut self, enabled: bool);
    /// Applies microstep-select levels (MS1..MS3, bit 0 = MS1) to `axis`; boards without
    /// MSx pins do nothing.
    fn set_microstep(&mut self, axis: usize, levels: u8);
}

/// The tool outputs (spindle or laser, fan, coolant, servos), set by the interrupt at a
/// segment's start and by the laser's power tracking.
pub trait ToolOutputs {
    /// Sets a tool output (see [`Tool`] for what `value` means); boards without that output
    /// do nothing.
    fn set_tool(&mut self, tool: Tool, value: u16);
}

/// The switch inputs (limits, probe, control buttons), read by the interrupt once a tick.
pub trait SwitchInputs {
    /// The switches closed now (a [`switch`] mask).
    fn switches(&mut self) -> u16;
    /// The switches this board wires (a [`switch`] mask): fixed for a board, so the main loop
    /// may ask it once.
    fn wired(&self) -> u16;
}

/// Everything the real-time interrupt drives and reads: what the step engine is generic over.
pub trait IsrIo: StepDir + ToolOutputs + SwitchInputs {}

impl<T: StepDir + ToolOutputs + SwitchInputs> IsrIo for T {}

/// The DC joints' H-bridges and encoders (see [`joint`]): driven and read from the main loop
/// only, never from the interrupt, so they need no sharing with it.
pub trait DcJoints {
    /// Drives joint `joint`'s H-bridge at `duty` / 65 535 of full voltage, forward when
    /// positive; boards without that joint do nothing.
    fn set_drive(&mut self, joint: usize, duty: i32);
    /// Joint `joint`'s encoder counter, its low 16 bits (see [`QuadratureCounter`]); 0 on
    /// boards without it.
    fn encoder(&mut self, joint: usize) -> u16;
}

impl<T: StepDir + ?Sized> StepDir for &mut T {
    fn set_steps(&mut self, mask: u8, levels: u8) {
        (**self).set_steps(mask, levels);
    }
    fn set_dirs(&mut self, mask: u8, positive: u8) {
        (**self).set_dirs(mask, positive);
    }
    fn set_enabled(&mut self, enabled: bool) {
        (**self).set_enabled(enabled);
    }
    fn set_microstep(&mut self, axis: usize, levels: u8) {
        (**self).set_microstep(axis, levels);
    }
}

impl<T: ToolOutputs + ?Sized> ToolOutputs for &mut T {
    fn set_tool(&mut self, tool: Tool, value: u16) {
        (**self).set_tool(tool, value);
    }
}

impl<T: SwitchInputs + ?Sized> SwitchInputs for &mut T {
    fn switches(&mut self) -> u16 {
        (**self).switches()
    }
    fn wired(&self) -> u16 {
        (**self).wired()
    }
}

/// A board's interrupt I/O `O` and its DC joints `J` as one value: what the main loop hands
/// the device (the firmware's `O` reaches the interrupt's pins through their cell; the joints
/// are the main loop's alone).
#[derive(Debug)]
pub struct BoardIo<O, J> {
    /// What the interrupt drives and reads.
    pub pins: O,
    /// The DC joints' bridges and encoders.
    pub joints: J,
}

impl<O: StepDir, J> StepDir for BoardIo<O, J> {
    fn set_steps(&mut self, mask: u8, levels: u8) {
        self.pins.set_steps(mask, levels);
    }
    fn set_dirs(&mut self, mask: u8, positive: u8) {
        self.pins.set_dirs(mask, positive);
    }
    fn set_enabled(&mut self, enabled: bool) {
        self.pins.set_enabled(enabled);
    }
    fn set_microstep(&mut self, axis: usize, levels: u8) {
        self.pins.set_microstep(axis, levels);
    }
}

impl<O: ToolOutputs, J> ToolOutputs for BoardIo<O, J> {
    fn set_tool(&mut self, tool: Tool, value: u16) {
        self.pins.set_tool(tool, value);
    }
}

impl<O: SwitchInputs, J> SwitchInputs for BoardIo<O, J> {
    fn switches(&mut self) -> u16 {
        self.pins.switches()
    }
    fn wired(&self) -> u16 {
        self.pins.wired()
    }
}

impl<O, J: DcJoints> DcJoints for BoardIo<O, J> {
    fn set_drive(&mut self, joint: usize, duty: i32) {
        self.joints.set_drive(joint, duty);
    }
    fn encoder(&mut self, joint: usize) -> u16 {
        self.joints.encoder(joint)
    }
}

/// Pins that go nowhere: a board without DC joints, and the outputs of a test or a benchmark
/// that only counts (no switch closed, no switch wired).
#[derive(Debug, Clone, Copy, Default)]
pub struct NoPins;

impl StepDir for NoPins {
    fn set_steps(&mut self, _mask: u8, _levels: u8) {}
    fn set_dirs(&mut self, _mask: u8, _positive: u8) {}
    fn set_enabled(&mut self, _enabled: bool) {}
    fn set_microstep(&mut self, _axis: usize, _levels: u8) {}
}

impl ToolOutputs for NoPins {
    fn set_tool(&mut self, _tool: Tool, _value: u16) {}
}

impl SwitchInputs for NoPins {
    fn switches(&mut self) -> u16 {
        0
    }
    fn wired(&self) -> u16 {
        0
    }
}

impl DcJoints for NoPins {
    fn set_drive(&mut self, _joint: usize, _duty: i32) {}
    fn encoder(&mut self, _joint: usize) -> u16 {
        0
    }
}

/// One axis' pins, any embedded-hal output pins; [`PinAxes`] combines four into [`StepDir`].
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

/// Four axes of embedded-hal pins as [`StepDir`]. Boards whose pins differ in type erase
/// them first (every HAL paw uses has an erased pin type).
#[derive(Debug)]
pub struct PinAxes<P> {
    /// X, Y, Z, E.
    pub axes: [AxisPins<P>; AXES],
}

/// The axes of `mask` (bit k: axis k), lowest first: one step per set bit, none per clear one.
#[inline(always)]
pub fn axes_in(mask: u8) -> impl Iterator<Item = usize> {
    let mut m = mask & ((1 << AXES) - 1);
    core::iter::from_fn(move || {
        (m != 0).then(|| {
            let k = m.trailing_zeros() as usize;
            m &= m - 1;
            k
        })
    })
}

impl<P: OutputPin> StepDir for PinAxes<P> {
    #[inline]
    fn set_steps(&mut self, mask: u8, levels: u8) {
        for k in axes_in(mask) {
            if let Some(a) = self.axes.get_mut(k) {
                let _ = a.step.set_state(PinState::from(levels & (1 << k) != 0));
            }
        }
    }
    #[inline]
    fn set_dirs(&mut self, mask: u8, positive: u8) {
        for k in axes_in(mask) {
            if let Some(a) = self.axes.get_mut(k) {
                let _ = a
                    .dir
                    .set_state(PinState::from((positive & (1 << k) != 0) != a.invert_dir));
            }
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
