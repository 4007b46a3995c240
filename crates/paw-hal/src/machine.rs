//! A whole board's machine I/O as one [`StepOutputs`]: the stepper pins, the tool outputs and
//! the switch inputs, each over embedded-hal, so a board's firmware builds it from its HAL's
//! pins and hands it to the engine.

use embedded_hal::digital::{InputPin, OutputPin};
use embedded_hal::pwm::SetDutyCycle;

use crate::switch::{SwitchInput, ALL};
use crate::{PinAxes, StepOutputs, Tool, ToolPins};

/// Stepper outputs `O`, tool outputs (PWM channels `P`, digital outputs `D`, `N` servos) and
/// switch inputs `I`.
#[derive(Debug)]
pub struct MachinePins<O, P, D, I, const N: usize> {
    /// Step, direction, enable and microstep-select pins.
    pub axes: PinAxes<O>,
    /// Spindle or laser, fan, coolant, servos.
    pub tools: ToolPins<P, D, N>,
    /// Switch inputs in the order of [`crate::switch::ALL`] (limit X, Y, Z, probe); `None`
    /// where the board wires none (or cannot read them: under emulation).
    pub switches: [Option<SwitchInput<I>>; 4],
}

impl<O, P, D, I, const N: usize> StepOutputs for MachinePins<O, P, D, I, N>
where
    O: OutputPin,
    P: SetDutyCycle,
    D: OutputPin,
    I: InputPin,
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
    fn switches(&mut self) -> u16 {
        let mut mask = 0;
        for (input, (bit, _)) in self.switches.iter_mut().zip(ALL) {
            if input.as_mut().is_some_and(|s| s.read()) {
                mask |= bit;
            }
        }
        mask
    }
}
