//! paw firmware for STM32F405/407 boards: USART1 ↔ paw-device, SysTick → the step engine.
//!
//! Plain cortex-m-rt (docs/firmware.md argues the choice) over stm32f4xx-hal: the board module
//! brings the chip up and hands back paw-hal types; everything after that is paw-device's shared
//! runtime. One interrupt for the real-time tick (SysTick, 40 kHz), one for USART1 receive,
//! everything else in the main loop.
#![no_std]
#![no_main]

mod board;
#[cfg(feature = "tickcount")]
mod tickcount;

use core::cell::RefCell;
use core::sync::atomic::{AtomicU32, Ordering};

use cortex_m_rt::{entry, exception};
use critical_section::Mutex;
use heapless::Deque;
use paw_device::runtime::{self, EngineCell, PinCell, SegmentQueue, SharedOutputs, SplitMotion};
use paw_device::{Device, DeviceConfig};
use paw_hal::{ByteLink, Clock, Driver, StepTiming, TickSource, AXES};
use paw_motion::Engine;
use stm32f4xx_hal::pac::{interrupt, Interrupt, USART1};
use stm32f4xx_hal::prelude::*;
use stm32f4xx_hal::serial::{Rx, Tx};

use board::Pins;

/// The real-time interrupt rate.
pub const TICK_HZ: u32 = 40_000;

/// The drivers this board's firmware assumes until the host names others: Pololu-style A4988
/// carriers with MS1..MS3 wired (docs/firmware.md).
const DRIVERS: [Driver; AXES] = [Driver::A4988; AXES];

static ENGINE: EngineCell = Mutex::new(RefCell::new(None));
static PINS: PinCell<Pins> = Mutex::new(RefCell::new(None));
static RX_PORT: Mutex<RefCell<Option<Rx<USART1>>>> = Mutex::new(RefCell::new(None));
static RX: Mutex<RefCell<Deque<u8, 1024>>> = Mutex::new(RefCell::new(Deque::new()));
static TICKS: AtomicU32 = AtomicU32::new(0);

/// USART1 as paw-hal's byte link: received bytes from the interrupt's buffer, writes blocking.
struct UartLink {
    tx: Tx<USART1>,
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
    tickcount::run(b.tick.syst(), &mut b.pins);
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
    // Microstep pins at the boot-time divisor before the first tick can step.
    device.init_outputs(&mut out);
    critical_section::with(|cs| {
        RX_PORT.borrow_ref_mut(cs).replace(b.rx);
    });
    // SAFETY: the handlers only touch state behind critical-section mutexes.
    unsafe { cortex_m::peripheral::NVIC::unmask(Interrupt::USART1) };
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
    // Only this handler writes the counter: a load and a store need no read-modify-write.
    TICKS.store(
        TICKS.load(Ordering::Relaxed).wrapping_add(1),
        Ordering::Relaxed,
    );
    runtime::tick(&ENGINE, &PINS);
}

#[interrupt]
fn USART1() {
    critical_section::with(|cs| {
        let mut port = RX_PORT.borrow_ref_mut(cs);
        let mut q = RX.borrow_ref_mut(cs);
        if let Some(rx) = port.as_mut() {
            // Reading clears RXNE and an overrun; a full buffer drops the byte, and the link's
            // CRC and retransmit recover it.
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
