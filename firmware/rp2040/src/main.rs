//! paw firmware for RP2040 boards (the BTT SKR Pico): UART0 ↔ paw-device, SysTick → the step
//! engine, through rp2040-hal and paw-hal; the same runtime as the STM32F405 firmware.
//!
//! Builds for thumbv6m-none-eabi (Cortex-M0+, no FPU: the planner's floats are software).
//! No emulator for the RP2040 runs here, so it is built, linted and size-checked, not run.
#![no_std]
#![no_main]

mod board;

use cortex_m_rt::exception;
use paw_cortex_m::Shared;
use paw_device::DeviceConfig;
use paw_hal::{Driver, AXES};
use rp2040_hal::pac::{interrupt, Interrupt};

use board::{Pins, Rx};

/// The second-stage bootloader for the board's W25Q16 QSPI flash.
#[link_section = ".boot2"]
#[used]
pub static BOOT2: [u8; 256] = rp2040_boot2::BOOT_LOADER_W25Q080;

/// The real-time interrupt rate.
pub const TICK_HZ: u32 = 100_000;

/// The TMC2209s are set over their UART (MS1/MS2 are address straps): no pins to drive, the
/// divisor is whatever the machine configuration says (docs/firmware.md).
const DRIVERS: [Driver; AXES] = [Driver::Fixed; AXES];

static SHARED: Shared<Pins, Rx> = Shared::new(TICK_HZ, halt);

#[rp2040_hal::entry]
fn main() -> ! {
    let Some(mut b) = board::init(TICK_HZ, 115_200) else {
        halt()
    };
    let cfg = DeviceConfig {
        tick_hz: TICK_HZ,
        firmware: (0, 1, 0),
        drivers: DRIVERS,
    };
    let io = (b.pins, paw_hal::NoPins);
    paw_cortex_m::run(&SHARED, cfg, io, (b.rx, b.tx), &mut b.tick, || {
        // SAFETY: the handlers only touch state behind critical-section mutexes.
        unsafe { cortex_m::peripheral::NVIC::unmask(Interrupt::UART0_IRQ) };
    });
    halt()
}

#[exception]
fn SysTick() {
    SHARED.tick();
}

#[interrupt]
fn UART0_IRQ() {
    SHARED.receive();
}

/// Stops everything safely: drivers disabled, no more ticks. Used by the panic handler.
pub fn halt() -> ! {
    board::disable_drivers();
    paw_cortex_m::stop_systick();
    loop {
        cortex_m::asm::wfi();
    }
}

#[panic_handler]
fn panic(_: &core::panic::PanicInfo) -> ! {
    halt()
}
