//! The embedded-hal adapter drives real pin levels the way drivers expect.

use std::cell::Cell;
use std::convert::Infallible;
use std::rc::Rc;

use embedded_hal::digital::{ErrorType, InputPin, OutputPin};
use embedded_hal::pwm::SetDutyCycle;
use paw_hal::switch::{SwitchInput, LIMIT_Y, PROBE};
use paw_hal::{
    AxisPins, DcJointPins, DcJoints, Driver, HBridge, JointPins, MachinePins, MicrostepTable,
    PinAxes, PwmTool, QuadratureCounter, StepDir, SwitchInputs, Tool, ToolOutputs, ToolPins,
    FULL_DUTY,
};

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

impl InputPin for Pin {
    fn is_high(&mut self) -> Result<bool, Infallible> {
        Ok(self.0.get())
    }
    fn is_low(&mut self) -> Result<bool, Infallible> {
        Ok(!self.0.get())
    }
}

/// A PWM channel of 1000 counts that remembers its duty.
#[derive(Clone, Default)]
struct Pwm(Rc<Cell<u16>>);

impl embedded_hal::pwm::ErrorType for Pwm {
    type Error = Infallible;
}

impl SetDutyCycle for Pwm {
    fn max_duty_cycle(&self) -> u16 {
        1000
    }
    fn set_duty_cycle(&mut self, d: u16) -> Result<(), Infallible> {
        self.0.set(d);
        Ok(())
    }
}

/// The adapter and, per axis, its step, direction, enable and MS1..MS3 pins.
type Rig = (PinAxes<Pin>, Vec<Pin>, Vec<Pin>, Vec<Pin>, Vec<[Pin; 3]>);

fn axes() -> Rig {
    let pins = || (0..4).map(|_| Pin::default()).collect::<Vec<_>>();
    let (s, d, e) = (pins(), pins(), pins());
    let ms: Vec<[Pin; 3]> = (0..4).map(|_| Default::default()).collect();
    let p = PinAxes {
        axes: core::array::from_fn(|k| AxisPins {
            step: s[k].clone(),
            dir: d[k].clone(),
            enable: Some(e[k].clone()),
            ms: [0, 1, 2].map(|i| Some(ms[k][i].clone())),
            invert_dir: k == 1,
        }),
    };
    (p, s, d, e, ms)
}

/// MS1, MS2, MS3 as the pins show them.
fn levels(ms: &[Pin; 3]) -> [bool; 3] {
    [0, 1, 2].map(|i| ms[i].0.get())
}

/// The datasheets' tables as printed there (MS1 MS2 MS3, 1 = high), divisor by divisor.
const A4988: &[(u32, [u8; 3])] = &[
    (1, [0, 0, 0]),
    (2, [1, 0, 0]),
    (4, [0, 1, 0]),
    (8, [1, 1, 0]),
    (16, [1, 1, 1]),
];
const DRV8825: &[(u32, [u8; 3])] = &[
    (1, [0, 0, 0]),
    (2, [1, 0, 0]),
    (4, [0, 1, 0]),
    (8, [1, 1, 0]),
    (16, [0, 0, 1]),
    (32, [1, 0, 1]),
];
/// TMC2209 standalone: MS1 MS2 (no MS3).
const TMC2209: &[(u32, [u8; 3])] = &[
    (8, [0, 0, 0]),
    (16, [1, 1, 0]),
    (32, [1, 0, 0]),
    (64, [0, 1, 0]),
];

#[test]
fn every_driver_and_divisor_puts_the_datasheet_levels_on_that_axis_pins_only() {
    for (driver, table) in [
        (Driver::A4988, A4988),
        (Driver::Drv8825, DRV8825),
        (Driver::Tmc2209Standalone, TMC2209),
    ] {
        for &(divisor, want) in table {
            let (mut p, _, _, _, ms) = axes();
            let l = driver.levels(divisor.trailing_zeros()).unwrap();
            p.set_microstep(2, l);
            assert_eq!(
                levels(&ms[2]),
                want.map(|b| b == 1),
                "{driver:?} 1/{divisor}"
            );
            for k in [0, 1, 3] {
                assert_eq!(levels(&ms[k]), [false; 3], "{driver:?}: axis {k} untouched");
            }
        }
        let supported: Vec<u32> = driver.divisors().collect();
        let listed: Vec<u32> = table.iter().map(|t| t.0).collect();
        assert_eq!(
            supported, listed,
            "{driver:?} offers exactly the datasheet's divisors"
        );
    }
    assert_eq!(Driver::Fixed.levels(4), None, "fixed: no pins to drive");
    assert!(Driver::Fixed.supports(8) && !Driver::Fixed.supports(9));
}

#[test]
fn direction_inversion_and_active_low_enable_reach_the_pins() {
    let (mut p, s, d, e, _) = axes();
    p.set_dirs(0b0011, 0b0011);
    assert!(d[0].0.get() && !d[1].0.get(), "axis 1 is inverted");
    p.set_enabled(true);
    assert!(e.iter().all(|x| !x.0.get()), "enable is active low");
    p.set_enabled(false);
    assert!(e.iter().all(|x| x.0.get()));
    p.set_steps(0b0100, 0b1111); // only the masked pin moves, whatever the levels say
    assert!(s[2].0.get() && !s[0].0.get() && !s[3].0.get());
    p.set_steps(0b0101, 0b0001); // one call, one pin up and one down
    assert!(s[0].0.get() && !s[2].0.get());
    p.set_steps(0xF0, 0xF0); // bits past the fourth axis: ignored, no panic
    assert!(!s[1].0.get() && !s[3].0.get());
}

#[test]
fn microstep_tables_give_the_drivers_ms_levels_and_refuse_what_they_cannot_do() {
    assert_eq!(MicrostepTable::A4988.levels_for(4), Some(0b111)); // 1/16
    assert_eq!(MicrostepTable::A4988.levels_for(5), None); // no 1/32 on an A4988
    assert_eq!(MicrostepTable::DRV8825.levels_for(5), Some(0b101)); // 1/32
    assert_eq!(MicrostepTable::DRV8825.levels_for(12), None);
}

#[test]
fn one_board_drives_steps_tools_and_reads_active_low_switches_into_the_mask() {
    let (axes, steps, ..) = axes();
    let (duty, mist, y_in, probe_in) = (
        Pwm::default(),
        Pin::default(),
        Pin::default(),
        Pin::default(),
    );
    let mut m: MachinePins<PinAxes<Pin>, Pwm, Pin, Pin, 0> = MachinePins {
        axes,
        tools: ToolPins {
            spindle: Some(PwmTool::new(duty.clone())),
            fan: None,
            mist: Some(mist.clone()),
            flood: None,
            servos: [],
        },
        // Pull-ups: a switch reads high while open.
        switches: [
            None,
            Some(SwitchInput::new(y_in.clone(), false, 1)),
            None,
            Some(SwitchInput::new(probe_in.clone(), false, 1)),
            None,
            None,
            None,
        ],
    };
    assert_eq!(m.wired(), PROBE | LIMIT_Y, "the inputs it has");
    y_in.0.set(true);
    probe_in.0.set(true);
    assert_eq!(m.switches(), 0);
    probe_in.0.set(false);
    assert_eq!(m.switches(), PROBE);
    y_in.0.set(false);
    assert_eq!(m.switches(), PROBE | LIMIT_Y);
    m.set_steps(1, 1);
    m.set_tool(Tool::Spindle, paw_hal::FULL_DUTY / 2);
    m.set_tool(Tool::CoolantMist, 1);
    assert!(steps[0].0.get() && mist.0.get());
    assert_eq!(duty.0.get(), 500);
}

/// A counter a test sets.
#[derive(Clone, Default)]
struct Counter(Rc<Cell<u16>>);

impl QuadratureCounter for Counter {
    fn count(&mut self) -> u16 {
        self.0.get()
    }
}

#[test]
fn a_dc_joints_bridge_takes_sign_as_direction_and_magnitude_as_duty_and_its_counter_reads_through()
{
    let (pwm, dir, counter) = (Pwm::default(), Pin::default(), Counter::default());
    let mut j: JointPins<Pwm, Pin, Counter, 2> = JointPins::none();
    j.joints[1] = Some(DcJointPins {
        bridge: HBridge::new(pwm.clone(), dir.clone(), false),
        encoder: counter.clone(),
    });
    j.set_drive(1, i32::from(FULL_DUTY) / 2);
    assert!(dir.0.get());
    assert_eq!(pwm.0.get(), 500);
    j.set_drive(1, -i32::from(FULL_DUTY));
    assert!(!dir.0.get());
    assert_eq!(pwm.0.get(), 1000);
    // Beyond full: clamped, never wrapped.
    j.set_drive(1, i32::MIN);
    assert_eq!(pwm.0.get(), 1000);
    counter.0.set(65_530);
    assert_eq!(j.encoder(1), 65_530);
    // Joints the board does not fit ignore the drive and read 0.
    j.set_drive(0, 1000);
    j.set_drive(7, 1000);
    assert_eq!((j.encoder(0), j.encoder(7)), (0, 0));
    // An inverted bridge swaps the direction pin's meaning.
    let mut inv = HBridge::new(pwm.clone(), dir.clone(), true);
    inv.set(100);
    assert!(!dir.0.get());
}

#[test]
fn every_switch_is_found_by_the_name_the_trace_writes_and_no_other_name_is() {
    for (bit, name) in paw_hal::switch::ALL {
        assert_eq!(paw_hal::switch::named(name), Some(bit));
        assert_eq!(paw_hal::switch::names(bit).collect::<Vec<_>>(), [name]);
    }
    assert_eq!(paw_hal::switch::named("Estop"), None);
    assert_eq!(paw_hal::switch::named(""), None);
}
