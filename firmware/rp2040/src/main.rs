//! paw firmware for RP2040 boards (the BTT SKR Pico): UART0 ↔ paw-device, SysTick → the step
//! engine, through rp2040-hal and paw-hal; the same runtime as the STM32F405 firmware.
//!
//! Builds for thumbv6m-none-eabi (Cortex-M0+, no FPU: the planner's floats are software).
//! No emulator for the RP2040 runs here, so it is built, linted and size-checked, not run.
#![no_std]
#![no_main]

mod board;

use core::cell::RefCell;
use core::sync::atomic::{AtomicU32, Ordering};

use cortex_m_rt::exception;
use critical_section::Mutex;
use embedded_hal_nb::serial::{Read, Write};
use heapless::Deque;
use paw_device::runtime::{self, EngineCell, PinCell, SegmentQueue, SharedOutputs, SplitMotion};
use paw_device::{Device, DeviceConfig};
use paw_hal::{ByteLink, Clock, Driver, StepTiming, TickSource, AXES};
use paw_motion::Engine;
use rp2040_hal::pac::{interrupt, Interrupt};

use board::{Pins, Rx, Tx};

/// The second-stage bootloader for the board's W25Q16 QSPI flash.
#[link_section = ".boot2"]
#[used]
pub static BOOT2: [u8; 256] = rp2040_boot2::BOOT_LOADER_W25Q080;

/// The real-time interrupt rate.
pub const TICK_HZ: u32 = 40_000;

/// The TMC2209s are set over their UART (MS1/MS2 are address straps): no pins to drive, the
/// divisor is whatever the machine configuration says (docs/firmware.md).
const DRIVERS: [Driver; AXES] = [Driver::Fixed; AXES];

static ENGINE: EngineCell = Mutex::new(RefCell::new(None));
static PINS: PinCell<Pins> = Mutex::new(RefCell::new(None));
static RX_PORT: Mutex<RefCell<Option<Rx>>> = Mutex::new(RefCell::new(None));
static RX: Mutex<RefCell<Deque<u8, 1024>>> = Mutex::new(RefCell::new(Deque::new()));
static TICKS: AtomicU32 = AtomicU32::new(0);

/// UART0 as paw-hal's byte link: received bytes from the interrupt's buffer, writes blocking.
struct UartLink {
    tx: Tx,
}

impl ByteLink for UartLink {
    fn read(&mut self, buf: &mut [u8]) -> usize {
        critical_section::with(|cs| {
            let mut q = RX.borrow_ref_mut(cs);
            let mut n = 0;
            while n < buf.len() {
                match q.pop_front() {
                    Some(b) => {
                        buf[n] = b;
                        n += 1;
                    }
                    None => break,
                }
            }
            n
        })
    }
    fn write(&mut self, bytes: &[u8]) -> usize {
        for &b in bytes {
            let _ = nb::block!(self.tx.write(b));
        }
        bytes.len()
    }
}

/// Milliseconds from the tick count.
struct TickClock;

impl Clock for TickClock {
    fn now_ms(&self) -> u64 {
        u64::from(TICKS.load(Ordering::Relaxed) / (TICK_HZ / 1000))
    }
}

#[rp2040_hal::entry]
fn main() -> ! {
    let Some(mut b) = board::init(TICK_HZ, 115_200) else {
        halt()
    };
    let cfg = DeviceConfig {
        tick_hz: TICK_HZ,
        timing: StepTiming::default(),
        firmware: (0, 1, 0),
        drivers: DRIVERS,
    };
    let Some(queue) = cortex_m::singleton!(: SegmentQueue = SegmentQueue::new()) else {
        halt()
    };
    let motion = SplitMotion::new(Engine::new(cfg.timing), queue, &ENGINE);
    let mut device = Device::with_motion(cfg, motion);
    let mut out = SharedOutputs::new(b.pins, &PINS);
    device.init_outputs(&mut out);
    critical_section::with(|cs| {
        RX_PORT.borrow_ref_mut(cs).replace(b.rx);
    });
    // SAFETY: the handlers only touch state behind critical-section mutexes.
    unsafe { cortex_m::peripheral::NVIC::unmask(Interrupt::UART0_IRQ) };
    b.tick.start();
    runtime::serve(
        &mut device,
        &mut UartLink { tx: b.tx },
        &TickClock,
        &mut out,
    )
}

#[exception]
fn SysTick() {
    // Only this handler writes the counter (the M0+ has no atomic read-modify-write).
    TICKS.store(
        TICKS.load(Ordering::Relaxed).wrapping_add(1),
        Ordering::Relaxed,
    );
    runtime::tick(&ENGINE, &PINS);
}

#[interrupt]
fn UART0_IRQ() {
    critical_section::with(|cs| {
        let mut port = RX_PORT.borrow_ref_mut(cs);
        let mut q = RX.borrow_ref_mut(cs);
        if let Some(rx) = port.as_mut() {
            // A full buffer drops the byte; the link's CRC and retransmit recover it.
            while let Ok(b) = rx.read() {
                let _ = q.push_back(b);
            }
        }
    });
}

/// Stops everything safely: drivers disabled, no more ticks. Used by the panic handler.
pub fn halt() -> ! {
    board::disable_drivers();
    // SAFETY: stopping SysTick; nothing else will run.
    unsafe {
        let syst = &*cortex_m::peripheral::SYST::PTR;
        syst.csr.modify(|v| v & !1);
    }
    loop {
        cortex_m::asm::wfi();
    }
}

#[panic_handler]
fn panic(_: &core::panic::PanicInfo) -> ! {
    halt()
}
