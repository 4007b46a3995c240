//! The BTT SKR Pico (RP2040): clocks, pins and UART0 through rp2040-hal, handed back as
//! paw-hal types (pin table in docs/firmware.md). Nothing outside this module touches the chip.

use paw_cortex_m::SysTickSource;
use paw_hal::{AxisPins, PinAxes};
use rp2040_hal::clocks::{init_clocks_and_plls, Clock};
use rp2040_hal::fugit::RateExtU32;
use rp2040_hal::gpio::bank0::{Gpio0, Gpio1};
use rp2040_hal::gpio::{DynPinId, FunctionSioOutput, FunctionUart, PullDown, PullNone};
use rp2040_hal::pac::{self, UART0};
use rp2040_hal::uart::{DataBits, Reader, StopBits, UartConfig, UartPeripheral, Writer};
use rp2040_hal::{Sio, Watchdog};

/// The SKR Pico's crystal.
const XOSC_HZ: u32 = 12_000_000;

/// A push-pull output with its number erased, so one type serves every axis.
pub type Pin = rp2040_hal::gpio::Pin<DynPinId, FunctionSioOutput, PullDown>;

/// The step/dir/enable outputs as paw-hal drives them (the TMC2209s' MS1/MS2 are their UART
/// address straps on this board: no microstep pins).
pub type Pins = PinAxes<Pin>;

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
    let pins = PinAxes {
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

/// Disables every driver without going through anything that may be borrowed (the panic
/// handler's path): sets the four active-low enables (GPIO12, 7, 2, 15) high through SIO's
/// atomic set register.
pub fn disable_drivers() {
    // SAFETY: one write to SIO's GPIO_OUT_SET, which only raises the named outputs.
    let sio = unsafe { &*pac::SIO::ptr() };
    sio.gpio_out_set()
        .write(|w| unsafe { w.bits((1 << 12) | (1 << 7) | (1 << 2) | (1 << 15)) });
}
