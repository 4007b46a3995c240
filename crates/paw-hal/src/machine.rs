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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::switch::{LIMIT_Y, PROBE};
    use crate::{AxisPins, PwmTool};
    use core::cell::Cell;
    use core::convert::Infallible;

    /// A pin that remembers its level; reads return it.
    struct Pin<'a>(&'a Cell<bool>);
    impl embedded_hal::digital::ErrorType for Pin<'_> {
        type Error = Infallible;
    }
    impl OutputPin for Pin<'_> {
        fn set_low(&mut self) -> Result<(), Infallible> {
            self.0.set(false);
            Ok(())
        }
        fn set_high(&mut self) -> Result<(), Infallible> {
            self.0.set(true);
            Ok(())
        }
    }
    impl InputPin for Pin<'_> {
        fn is_high(&mut self) -> Result<bool, Infallible> {
            Ok(self.0.get())
        }
        fn is_low(&mut self) -> Result<bool, Infallible> {
            Ok(!self.0.get())
        }
    }
    struct Pwm<'a>(&'a Cell<u16>);
    impl embedded_hal::pwm::ErrorType for Pwm<'_> {
        type Error = Infallible;
    }
    impl SetDutyCycle for Pwm<'_> {
        fn max_duty_cycle(&self) -> u16 {
            1000
        }
        fn set_duty_cycle(&mut self, d: u16) -> Result<(), Infallible> {
            self.0.set(d);
            Ok(())
        }
    }

    #[test]
    fn one_board_drives_steps_tools_and_reads_active_low_switches_into_the_mask() {
        let levels: [Cell<bool>; 16] = Default::default();
        let duty = Cell::new(0);
        let [s, d, y_in, probe_in, mist, ..] = &levels;
        let axis = |step, dir| AxisPins {
            step: Pin(step),
            dir: Pin(dir),
            enable: None,
            ms: [None, None, None],
            invert_dir: false,
        };
        let mut m: MachinePins<Pin, Pwm, Pin, Pin, 0> = MachinePins {
            axes: PinAxes {
                axes: [axis(s, d), axis(s, d), axis(s, d), axis(s, d)],
            },
            tools: ToolPins {
                spindle: Some(PwmTool::new(Pwm(&duty))),
                fan: None,
                mist: Some(Pin(mist)),
                flood: None,
                servos: [],
            },
            // Pull-ups: a switch reads high while open.
            switches: [
                None,
                Some(SwitchInput::new(Pin(y_in), false, 1)),
                None,
                Some(SwitchInput::new(Pin(probe_in), false, 1)),
            ],
        };
        y_in.set(true);
        probe_in.set(true);
        assert_eq!(m.switches(), 0);
        probe_in.set(false);
        assert_eq!(m.switches(), PROBE);
        y_in.set(false);
        assert_eq!(m.switches(), PROBE | LIMIT_Y);
        m.set_step(0, true);
        m.set_tool(Tool::Spindle, crate::FULL_DUTY / 2);
        m.set_tool(Tool::CoolantMist, 1);
        assert!(s.get() && mist.get());
        assert_eq!(duty.get(), 500);
    }
}
