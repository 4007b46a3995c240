//! paw firmware for STM32F405/407: USART1 ↔ paw-device, SysTick → the step engine.
//!
//! Plain cortex-m-rt (docs/firmware.md argues the choice): one interrupt for the real-time tick
//! (SysTick, 40 kHz), one for USART1 receive, everything else in the main loop. Under QEMU
//! (netduinoplus2) RCC is not modelled, so the clock setup detects it and stays on the HSI.
#![no_std]
#![no_main]

mod board;
#[cfg(feature = "tickcount")]
mod tickcount;

use core::cell::RefCell;
use core::mem::MaybeUninit;
use core::sync::atomic::{AtomicBool, AtomicU32, Ordering};

use cortex_m::peripheral::syst::SystClkSource;
use cortex_m_rt::{entry, exception};
use critical_section::Mutex;
use heapless::Deque;
use paw_device::{Device, DeviceConfig};
use paw_hal::StepTiming;
use stm32f4::stm32f405::{interrupt, Interrupt};

use board::Pins;

/// The real-time interrupt rate.
pub const TICK_HZ: u32 = 40_000;
/// SysTick counts the 168 MHz core clock (also under QEMU, whatever RCC says).
const SYSTICK_HZ: u32 = 168_000_000;

/// The device, shared by the main loop and the interrupts, touched only inside critical sections.
/// Kept in `.uninit` so its ~10 KiB cost neither flash (an init image) nor boot time.
#[link_section = ".uninit.DEVICE"]
static mut DEVICE: MaybeUninit<Device> = MaybeUninit::uninit();
static DEVICE_READY: AtomicBool = AtomicBool::new(false);
static RX: Mutex<RefCell<Deque<u8, 1024>>> = Mutex::new(RefCell::new(Deque::new()));
static TICKS: AtomicU32 = AtomicU32::new(0);

#[entry]
// With the `tickcount` feature the measurement runs instead of the board and never returns.
#[cfg_attr(feature = "tickcount", allow(unreachable_code, unused_variables))]
fn main() -> ! {
    let mut cp = cortex_m::Peripherals::take().unwrap_or_else(|| board::halt());
    let emulated = board::init_clocks_and_pins();
    #[cfg(feature = "tickcount")]
    tickcount::run(&mut cp.SYST);
    let device = Device::new(DeviceConfig {
        tick_hz: TICK_HZ,
        timing: StepTiming::default(),
        firmware: (0, 1, 0),
    });
    critical_section::with(|_| {
        // SAFETY: interrupts are off inside the critical section; nothing else holds it.
        unsafe { (*core::ptr::addr_of_mut!(DEVICE)).write(device) };
        DEVICE_READY.store(true, Ordering::Release);
    });
    board::init_usart1(emulated, 115_200);
    // SAFETY: the handlers only touch state behind critical-section mutexes.
    unsafe { cortex_m::peripheral::NVIC::unmask(Interrupt::USART1) };
    cp.SYST.set_clock_source(SystClkSource::Core);
    cp.SYST.set_reload(SYSTICK_HZ / TICK_HZ - 1);
    cp.SYST.clear_current();
    cp.SYST.enable_interrupt();
    cp.SYST.enable_counter();

    let mut rx = [0u8; 64];
    let mut frame = [0u8; paw_proto_frame_size()];
    loop {
        let n = critical_section::with(|cs| {
            let mut q = RX.borrow_ref_mut(cs);
            let mut n = 0;
            while n < rx.len() {
                match q.pop_front() {
                    Some(b) => {
                        rx[n] = b;
                        n += 1;
                    }
                    None => break,
                }
            }
            n
        });
        let now_ms = u64::from(TICKS.load(Ordering::Relaxed) / (TICK_HZ / 1000));
        if n > 0 {
            with_device(|d| d.receive(&rx[..n], now_ms, &mut Pins));
        }
        // Copy each outgoing frame out of the critical section before writing it.
        loop {
            let len = with_device(|d| d.poll_transmit(now_ms, &mut frame)).flatten();
            match len {
                Some(len) => board::usart1_write(&frame[..len]),
                None => break,
            }
        }
    }
}

/// The link's largest frame (paw-proto's `MAX_FRAME`).
const fn paw_proto_frame_size() -> usize {
    64
}

#[exception]
fn SysTick() {
    TICKS.fetch_add(1, Ordering::Relaxed);
    with_device(|d| d.tick(&mut Pins));
}

/// Runs `f` on the device inside a critical section (`None` before it is set up).
fn with_device<R>(f: impl FnOnce(&mut Device) -> R) -> Option<R> {
    critical_section::with(|_| {
        if !DEVICE_READY.load(Ordering::Acquire) {
            return None;
        }
        // SAFETY: initialised (READY), and the critical section excludes every other access.
        Some(f(unsafe {
            (*core::ptr::addr_of_mut!(DEVICE)).assume_init_mut()
        }))
    })
}

#[interrupt]
fn USART1() {
    critical_section::with(|cs| {
        let mut q = RX.borrow_ref_mut(cs);
        while let Some(b) = board::usart1_read() {
            // A full buffer drops the byte; the link's CRC and retransmit recover it.
            let _ = q.push_back(b);
        }
    });
}

#[panic_handler]
fn panic(_: &core::panic::PanicInfo) -> ! {
    board::halt()
}
