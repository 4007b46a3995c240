//! A whole board's machine I/O as one [`StepOutputs`]: the stepper pins, the tool outputs and
//! the switch inputs, each over embedded-hal, so a board's firmware builds it from its HAL's
//! pins and hands it to the engine.

use embedded_hal::digital::{InputPin, OutputPin};
use embedded_hal::pwm::SetDutyCycle;

use crate::joint::{JointPins, QuadratureCounter};
use crate::switch::{SwitchInput, ALL, INPUTS};
use crate::{PinAxes, StepOutputs, Tool, ToolPins};

/// Stepper outputs `O`, tool outputs (PWM channels `P`, digital outputs `D`, `N` servos),
/// switch inputs `I`, and `J` DC joints (bridges on `P` and `D`, encoder counters `E`).
#[derive(Debug)]
pub struct MachinePins<O, P, D, I, E, const N: usize, const J: usize> {
    /// Step, direction, enable and microstep-select pins.
    pub axes: PinAxes<O>,
    /// Spindle or laser, fan, coolant, servos.
    pub tools: ToolPins<P, D, N>,
    /// Switch inputs in the order of [`crate::switch::ALL`] (limit X, Y, Z, probe, e-stop,
    /// feed hold, cycle start); `None` where the board wires none (or cannot read them: under
    /// emulation).
    pub switches: [Option<SwitchInput<I>>; INPUTS],
    /// DC joints (driven and read from the main loop).
    pub joints: JointPins<P, D, E, J>,
}

impl<O, P, D, I, E, const N: usize, const J: usize> StepOutputs for MachinePins<O, P, D, I, E, N, J>
where
    O: OutputPin,
    P: SetDutyCycle,
    D: OutputPin,
    I: InputPin,
    E: QuadratureCounter,
{
    fn set_step(&mut self, axis: usize, high: bool) {
        self.axes.set_step(axis, high);
    }
    fn set_dir(&mut self, axis: usize, positive: bool) {
        self.axes.set_dir(axis, positive);
    }
    fn set_enabled(&mut self, enabled: bool) {
        self.axes.set_enabled(enabled);
    }
    fn set_microstep(&mut self, axis: usize, levels: u8) {
        self.axes.set_microstep(axis, levels);
    }
    fn set_tool(&mut self, tool: Tool, value: u16) {
        self.tools.set(tool, value);
    }
    fn set_drive(&mut self, joint: usize, duty: i32) {
        self.joints.set(joint, duty);
    }
    fn encoder(&mut self, joint: usize) -> u16 {
        self.joints.count(joint)
    }
    fn switches(&mut self) -> u16 {
        let mut mask = 0;
        for (input, (bit, _)) in self.switches.iter_mut().zip(ALL) {
            if input.as_mut().is_some_and(|s| s.read()) {
                mask |= bit;
            }
        }
        mask
    }
    fn wired(&self) -> u16 {
        self.switches
            .iter()
            .zip(ALL)
            .filter(|(input, _)| input.is_some())
            .fold(0, |m, (_, (bit, _))| m | bit)
    }
}
