//! paw firmware for STM32F405/407 boards: USART1 ↔ paw-device, SysTick → the step engine.
//!
//! Plain cortex-m-rt (docs/firmware.md argues the choice) over stm32f4xx-hal: the board module
//! brings the chip up and hands back paw-hal types; everything after that is paw-device's shared
//! runtime. One interrupt for the real-time tick (SysTick, 200 kHz), one for USART1 receive,
//! everything else in the main loop.
#![no_std]
#![no_main]

mod board;
#[cfg(feature = "dc-joints")]
mod dc;
mod steps;
#[cfg(feature = "tickcount")]
mod tickcount;

use cortex_m_rt::{entry, exception};
use paw_cortex_m::Shared;
use paw_device::DeviceConfig;
use paw_hal::{Driver, AXES};
use stm32f4xx_hal::pac::{interrupt, Interrupt, USART1};
use stm32f4xx_hal::serial::Rx;

use board::Pins;

/// The real-time interrupt rate.
pub const TICK_HZ: u32 = 200_000;

/// The drivers this board's firmware assumes until the host names others: Pololu-style A4988
/// carriers with MS1..MS3 wired (docs/firmware.md).
const DRIVERS: [Driver; AXES] = [Driver::A4988; AXES];

static SHARED: Shared<Pins, Rx<USART1>> = Shared::new(TICK_HZ, halt);

#[entry]
// With the `tickcount` feature the measurement runs instead of the board and never returns.
#[cfg_attr(
    feature = "tickcount",
    allow(unreachable_code, unused_variables, unused_mut)
)]
fn main() -> ! {
    let Some(mut b) = board::init(TICK_HZ, 115_200) else {
        halt()
    };
    #[cfg(feature = "tickcount")]
    tickcount::run(b.tick.syst(), b.pins);
    let cfg = DeviceConfig {
        tick_hz: TICK_HZ,
        firmware: (0, 1, 0),
        drivers: DRIVERS,
    };
    paw_cortex_m::run(
        &SHARED,
        cfg,
        (b.pins, b.joints),
        (b.rx, b.tx),
        &mut b.tick,
        || {
            // SAFETY: the handlers only touch state behind critical-section mutexes.
            unsafe { cortex_m::peripheral::NVIC::unmask(Interrupt::USART1) };
        },
    );
    halt()
}

#[exception]
fn SysTick() {
    SHARED.tick();
}

#[interrupt]
fn USART1() {
    SHARED.receive();
}

/// Stops everything safely: drivers disabled, no more ticks. Used by the panic handler.
pub fn halt() -> ! {
    board::disable_drivers();
    paw_cortex_m::stop_systick();
    #[cfg(feature = "semihosting")]
    cortex_m_semihosting::debug::exit(cortex_m_semihosting::debug::EXIT_FAILURE);
    loop {
        cortex_m::asm::wfi();
    }
}

#[panic_handler]
fn panic(_: &core::panic::PanicInfo) -> ! {
    halt()
}
