//! The embedded-hal adapter drives real pin levels the way drivers expect.

use std::cell::Cell;
use std::convert::Infallible;
use std::rc::Rc;

use embedded_hal::digital::{ErrorType, OutputPin};
use paw_hal::{AxisPins, MicrostepTable, PinAxes, StepOutputs};

#[derive(Clone, Default)]
struct Pin(Rc<Cell<bool>>);

impl ErrorType for Pin {
    type Error = Infallible;
}

impl OutputPin for Pin {
    fn set_low(&mut self) -> Result<(), Infallible> {
        self.0.set(false);
        Ok(())
    }
    fn set_high(&mut self) -> Result<(), Infallible> {
        self.0.set(true);
        Ok(())
    }
}

/// The adapter and, per axis, its step, direction and enable pins.
type Rig = (PinAxes<Pin, Pin, Pin>, Vec<Pin>, Vec<Pin>, Vec<Pin>);

fn axes() -> Rig {
    let (s, d, e): (Vec<Pin>, Vec<Pin>, Vec<Pin>) = (
        (0..4).map(|_| Pin::default()).collect(),
        (0..4).map(|_| Pin::default()).collect(),
        (0..4).map(|_| Pin::default()).collect(),
    );
    let p = PinAxes {
        axes: core::array::from_fn(|k| AxisPins {
            step: s[k].clone(),
            dir: d[k].clone(),
            enable: Some(e[k].clone()),
            invert_dir: k == 1,
        }),
    };
    (p, s, d, e)
}

#[test]
fn direction_inversion_and_active_low_enable_reach_the_pins() {
    let (mut p, s, d, e) = axes();
    p.set_dir(0, true);
    p.set_dir(1, true);
    assert!(d[0].0.get() && !d[1].0.get(), "axis 1 is inverted");
    p.set_enabled(true);
    assert!(e.iter().all(|x| !x.0.get()), "enable is active low");
    p.set_enabled(false);
    assert!(e.iter().all(|x| x.0.get()));
    p.set_step(2, true);
    assert!(s[2].0.get() && !s[0].0.get());
    p.set_step(9, true); // out of range: ignored, no panic
}

#[test]
fn microstep_tables_give_the_drivers_ms_levels_and_refuse_what_they_cannot_do() {
    assert_eq!(MicrostepTable::A4988.levels_for(4), Some(0b111)); // 1/16
    assert_eq!(MicrostepTable::A4988.levels_for(5), None); // no 1/32 on an A4988
    assert_eq!(MicrostepTable::DRV8825.levels_for(5), Some(0b101)); // 1/32
    assert_eq!(MicrostepTable::DRV8825.levels_for(12), None);
}
