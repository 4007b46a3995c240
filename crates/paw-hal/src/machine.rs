//! A whole board's interrupt I/O as one [`IsrIo`](crate::IsrIo): the stepper pins, the tool
//! outputs and the switch inputs, each over embedded-hal, so a board's firmware builds it from
//! its HAL's pins and hands it to the engine. The DC joints, which only the main loop drives,
//! are a separate [`JointPins`](crate::JointPins).

use embedded_hal::digital::{InputPin, OutputPin};
use embedded_hal::pwm::SetDutyCycle;

use crate::switch::{SwitchInput, ALL, INPUTS};
use crate::{StepDir, SwitchInputs, Tool, ToolOutputs, ToolPins};

/// Stepper outputs `S` (a [`PinAxes`](crate::PinAxes) of embedded-hal pins, or a board's own
/// port writes), tool outputs (PWM channels `P`, digital outputs `D`, `N` servos) and switch
/// inputs `I`.
#[derive(Debug)]
pub struct MachinePins<S, P, D, I, const N: usize> {
    /// Step, direction, enable and microstep-select pins.
    pub axes: S,
    /// Spindle or laser, fan, coolant, servos.
    pub tools: ToolPins<P, D, N>,
    /// Switch inputs in the order of [`crate::switch::ALL`] (limit X, Y, Z, probe, e-stop,
    /// feed hold, cycle start); `None` where the board wires none (or cannot read them: under
    /// emulation).
    pub switches: [Option<SwitchInput<I>>; INPUTS],
}

impl<S: StepDir, P, D, I, const N: usize> StepDir for MachinePins<S, P, D, I, N> {
    #[inline(always)]
    fn set_steps(&mut self, mask: u8, levels: u8) {
        self.axes.set_steps(mask, levels);
    }
    #[inline(always)]
    fn set_dirs(&mut self, mask: u8, positive: u8) {
        self.axes.set_dirs(mask, positive);
    }
    fn set_enabled(&mut self, enabled: bool) {
        self.axes.set_enabled(enabled);
    }
    fn set_microstep(&mut self, axis: usize, levels: u8) {
        self.axes.set_microstep(axis, levels);
    }
}

impl<O, P: SetDutyCycle, D: OutputPin, I, const N: usize> ToolOutputs
    for MachinePins<O, P, D, I, N>
{
    fn set_tool(&mut self, tool: Tool, value: u16) {
        self.tools.set(tool, value);
    }
}

impl<O, P, D, I: InputPin, const N: usize> SwitchInputs for MachinePins<O, P, D, I, N> {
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
