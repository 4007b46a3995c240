//! The BTT SKR Pico (RP2040): clocks, pins and UART0 through rp2040-hal, handed back as
//! paw-hal types (pin table in docs/firmware.md). Nothing outside this module touches the chip.

use core::convert::Infallible;

use embedded_hal::pwm::SetDutyCycle;
use paw_cortex_m::SysTickSource;
use paw_hal::switch::SwitchInput;
use paw_hal::{AxisPins, MachinePins, PinAxes, PwmTool, ServoTool, ToolPins};
use rp2040_hal::clocks::{init_clocks_and_plls, Clock};
use rp2040_hal::fugit::RateExtU32;
use rp2040_hal::gpio::bank0::{Gpio0, Gpio1};
use rp2040_hal::gpio::{
    DynPinId, FunctionSioInput, FunctionSioOutput, FunctionUart, PullDown, PullNone, PullUp,
};
use rp2040_hal::pac::{self, UART0};
use rp2040_hal::pwm::{FreeRunning, Pwm0, Pwm3, Pwm6, Slice, B};
use rp2040_hal::uart::{DataBits, Reader, StopBits, UartConfig, UartPeripheral, Writer};
use rp2040_hal::{Sio, Watchdog};

/// The SKR Pico's crystal.
const XOSC_HZ: u32 = 12_000_000;

/// A push-pull output with its number erased, so one type serves every axis.
pub type Pin = rp2040_hal::gpio::Pin<DynPinId, FunctionSioOutput, PullDown>;

/// A switch input (pull-up) with its number erased.
pub type Input = rp2040_hal::gpio::Pin<DynPinId, FunctionSioInput, PullUp>;

/// Every machine output and input as paw-hal drives them: step/dir/enable (the TMC2209s'
/// MS1/MS2 are their UART address straps on this board: no microstep pins), spindle and fan
/// PWM, coolant, one RC servo, the endstops and the probe.
pub type Pins = MachinePins<PinAxes<Pin>, Channel, Pin, Input, 1>;

/// One PWM slice channel: spindle (HE0, GPIO23, slice 3 B), fan (FAN1, GPIO17, slice 0 B),
/// servo (the BLTouch header's control pin, GPIO29, slice 6 B), one type for paw-hal.
pub enum Channel {
    /// Slice 3, channel B, 1 kHz.
    Spindle(rp2040_hal::pwm::Channel<Slice<Pwm3, FreeRunning>, B>),
    /// Slice 0, channel B, 1 kHz.
    Fan(rp2040_hal::pwm::Channel<Slice<Pwm0, FreeRunning>, B>),
    /// Slice 6, channel B, 50 Hz.
    Servo(rp2040_hal::pwm::Channel<Slice<Pwm6, FreeRunning>, B>),
}

impl embedded_hal::pwm::ErrorType for Channel {
    type Error = Infallible;
}

impl SetDutyCycle for Channel {
    fn max_duty_cycle(&self) -> u16 {
        match self {
            Self::Spindle(c) => c.max_duty_cycle(),
            Self::Fan(c) => c.max_duty_cycle(),
            Self::Servo(c) => c.max_duty_cycle(),
        }
    }
    fn set_duty_cycle(&mut self, duty: u16) -> Result<(), Infallible> {
        match self {
            Self::Spindle(c) => c.set_duty_cycle(duty),
            Self::Fan(c) => c.set_duty_cycle(duty),
            Self::Servo(c) => c.set_duty_cycle(duty),
        }
    }
}

/// PWM counter top: 62 500 counts per period.
const PWM_TOP: u16 = 62_499;
/// Clock dividers of 125 MHz for 1 kHz (spindle, fan) and 50 Hz (servo) at [`PWM_TOP`].
const TOOL_DIV: u8 = 2;
const SERVO_DIV: u8 = 40;
/// The endstop headers have pull-ups and switches to ground: closed reads low.
const SWITCH_ACTIVE_HIGH: bool = false;
/// Agreeing reads (one per engine tick) before a switch change is believed.
const SWITCH_DEBOUNCE: u8 = 2;

/// UART0's pins: GPIO0 TX, GPIO1 RX (the board's Raspberry Pi header).
type UartPins = (
    rp2040_hal::gpio::Pin<Gpio0, FunctionUart, PullNone>,
    rp2040_hal::gpio::Pin<Gpio1, FunctionUart, PullNone>,
);

/// UART0 receive half.
pub type Rx = Reader<UART0, UartPins>;
/// UART0 transmit half.
pub type Tx = Writer<UART0, UartPins>;

/// What [`init`] hands the application.
pub struct Board {
    /// Step, direction and enable pins of X, Y, Z, E.
    pub pins: Pins,
    /// UART0 transmit half.
    pub tx: Tx,
    /// UART0 receive half, receive interrupt enabled.
    pub rx: Rx,
    /// The real-time tick.
    pub tick: SysTickSource,
}

/// Brings the board up: 12 MHz crystal → PLL 125 MHz, every driver disabled, UART0 at `baud`.
/// `None` if called twice or a clock does not start.
pub fn init(tick_hz: u32, baud: u32) -> Option<Board> {
    let mut pac = pac::Peripherals::take()?;
    let core = pac::CorePeripherals::take()?;
    let mut watchdog = Watchdog::new(pac.WATCHDOG);
    let clocks = init_clocks_and_plls(
        XOSC_HZ,
        pac.XOSC,
        pac.CLOCKS,
        pac.PLL_SYS,
        pac.PLL_USB,
        &mut pac.RESETS,
        &mut watchdog,
    )
    .ok()?;
    let sio = Sio::new(pac.SIO);
    let gp = rp2040_hal::gpio::Pins::new(
        pac.IO_BANK0,
        pac.PADS_BANK0,
        sio.gpio_bank0,
        &mut pac.RESETS,
    );
    // Active-low enables high first: drivers off until the host turns them on.
    let en = |mut p: Pin| {
        let _ = embedded_hal::digital::OutputPin::set_high(&mut p);
        p
    };
    let axes = PinAxes {
        axes: [
            axis(
                gp.gpio11.into_push_pull_output().into_dyn_pin(),
                gp.gpio10.into_push_pull_output().into_dyn_pin(),
                en(gp.gpio12.into_push_pull_output().into_dyn_pin()),
            ),
            axis(
                gp.gpio6.into_push_pull_output().into_dyn_pin(),
                gp.gpio5.into_push_pull_output().into_dyn_pin(),
                en(gp.gpio7.into_push_pull_output().into_dyn_pin()),
            ),
            axis(
                gp.gpio19.into_push_pull_output().into_dyn_pin(),
                gp.gpio28.into_push_pull_output().into_dyn_pin(),
                en(gp.gpio2.into_push_pull_output().into_dyn_pin()),
            ),
            axis(
                gp.gpio14.into_push_pull_output().into_dyn_pin(),
                gp.gpio13.into_push_pull_output().into_dyn_pin(),
                en(gp.gpio15.into_push_pull_output().into_dyn_pin()),
            ),
        ],
    };
    let slices = rp2040_hal::pwm::Slices::new(pac.PWM, &mut pac.RESETS);
    let (mut s3, mut s0, mut s6) = (slices.pwm3, slices.pwm0, slices.pwm6);
    s3.set_top(PWM_TOP);
    s3.set_div_int(TOOL_DIV);
    s0.set_top(PWM_TOP);
    s0.set_div_int(TOOL_DIV);
    s6.set_top(PWM_TOP);
    s6.set_div_int(SERVO_DIV);
    let _ = s3.channel_b.set_duty_cycle(0);
    let _ = s0.channel_b.set_duty_cycle(0);
    let _ = s6.channel_b.set_duty_cycle(0);
    s3.channel_b.output_to(gp.gpio23);
    s0.channel_b.output_to(gp.gpio17);
    s6.channel_b.output_to(gp.gpio29);
    s3.enable();
    s0.enable();
    s6.enable();
    let tools = ToolPins {
        spindle: Some(PwmTool::new(Channel::Spindle(s3.channel_b))),
        fan: Some(PwmTool::new(Channel::Fan(s0.channel_b))),
        // FAN2 and FAN3's MOSFETs switch the coolant pumps or valves.
        mist: Some(gp.gpio18.into_push_pull_output().into_dyn_pin()),
        flood: Some(gp.gpio20.into_push_pull_output().into_dyn_pin()),
        servos: [Some(ServoTool::new(Channel::Servo(s6.channel_b), 20_000))],
    };
    let input = |p: Input| Some(SwitchInput::new(p, SWITCH_ACTIVE_HIGH, SWITCH_DEBOUNCE));
    let switches = [
        input(gp.gpio4.into_pull_up_input().into_dyn_pin()),
        input(gp.gpio3.into_pull_up_input().into_dyn_pin()),
        input(gp.gpio25.into_pull_up_input().into_dyn_pin()),
        input(gp.gpio22.into_pull_up_input().into_dyn_pin()),
        // The control buttons: e-stop on the E0-STOP header (GPIO16), feed hold and cycle
        // start on the THB and TH0 thermistor headers (GPIO26, GPIO27: a button to ground
        // there reads low through the header's pull-up).
        input(gp.gpio16.into_pull_up_input().into_dyn_pin()),
        input(gp.gpio26.into_pull_up_input().into_dyn_pin()),
        input(gp.gpio27.into_pull_up_input().into_dyn_pin()),
    ];
    // No DC joints on this board (the SKR Pico has no encoder inputs): main.rs hands the
    // device `paw_hal::NoPins` for them, so its loops build and run and have nothing to drive.
    let pins = MachinePins {
        axes,
        tools,
        switches,
    };
    let uart_pins: UartPins = (gp.gpio0.reconfigure(), gp.gpio1.reconfigure());
    let mut uart = UartPeripheral::new(pac.UART0, uart_pins, &mut pac.RESETS)
        .enable(
            UartConfig::new(baud.Hz(), DataBits::Eight, None, StopBits::One),
            clocks.peripheral_clock.freq(),
        )
        .ok()?;
    uart.enable_rx_interrupt();
    let (rx, tx) = uart.split();
    Some(Board {
        pins,
        tx,
        rx,
        tick: SysTickSource::new(core.SYST, clocks.system_clock.freq().to_Hz(), tick_hz),
    })
}

fn axis(step: Pin, dir: Pin, enable: Pin) -> AxisPins<Pin> {
    AxisPins {
        step,
        dir,
        enable: Some(enable),
        ms: [None, None, None],
        invert_dir: false,
    }
}

/// Disables every driver and turns the tools off without going through anything that may be
/// borrowed (the panic handler's path): the four active-low enables (GPIO12, 7, 2, 15) high and
/// the coolant outputs (GPIO18, 20) low through SIO's atomic set and clear registers, and the
/// spindle and fan duty (slices 3 and 0, channel B) 0.
pub fn disable_drivers() {
    // SAFETY: writes to SIO's GPIO_OUT_SET / GPIO_OUT_CLR, which only change the named outputs,
    // and to the compare registers of the two tool PWM slices.
    let sio = unsafe { &*pac::SIO::ptr() };
    sio.gpio_out_set()
        .write(|w| unsafe { w.bits((1 << 12) | (1 << 7) | (1 << 2) | (1 << 15)) });
    sio.gpio_out_clr()
        .write(|w| unsafe { w.bits((1 << 18) | (1 << 20)) });
    let pwm = unsafe { &*pac::PWM::ptr() };
    for slice in [3, 0] {
        pwm.ch(slice).cc().modify(|_, w| unsafe { w.b().bits(0) });
    }
}
