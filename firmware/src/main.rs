//! paw firmware for STM32F405/407: USART1 ↔ paw-device, SysTick → the step engine.
//!
//! Plain cortex-m-rt (docs/firmware.md argues the choice): one interrupt for the real-time tick
//! (SysTick, 40 kHz), one for USART1 receive, everything else in the main loop. The engine and
//! the consumer end of the segment queue belong to the interrupt; the device and the planner to
//! the main loop. Under QEMU
//! (netduinoplus2) RCC is not modelled, so the clock setup detects it and stays on the HSI.
#![no_std]
#![no_main]

mod board;
#[cfg(feature = "tickcount")]
mod tickcount;

use core::cell::RefCell;
use core::sync::atomic::{AtomicU32, Ordering};

use cortex_m::peripheral::syst::SystClkSource;
use cortex_m_rt::{entry, exception};
use critical_section::Mutex;
use heapless::spsc::{Consumer, Producer, Queue};
use heapless::Deque;
use paw_device::{Device, DeviceConfig, MotionPort};
use paw_hal::StepTiming;
use paw_motion::{Engine, QueueFull, Segment, SegmentSource};
use stm32f4::stm32f405::{interrupt, Interrupt};

use board::Pins;

/// The real-time interrupt rate.
pub const TICK_HZ: u32 = 40_000;
/// SysTick counts the 168 MHz core clock (also under QEMU, whatever RCC says).
const SYSTICK_HZ: u32 = 168_000_000;

/// The interrupt's side: the step engine and the consumer end of the segment queue. The main
/// loop reaches it only for short reads and swaps (status, hold, e-stop) inside a critical
/// section; planning happens outside, and segments cross through the lock-free spsc queue.
struct IsrSide {
    engine: Engine,
    segments: Consumer<'static, Segment, { paw_motion::QUEUE + 1 }>,
}

static ISR_SIDE: Mutex<RefCell<Option<IsrSide>>> = Mutex::new(RefCell::new(None));
/// The segment queue (an spsc queue of N holds N − 1).
static mut SEGMENTS: Queue<Segment, { paw_motion::QUEUE + 1 }> = Queue::new();

/// The main loop's handle on the engine: the producer end, and critical sections for the rest.
struct SplitMotion {
    segments: Producer<'static, Segment, { paw_motion::QUEUE + 1 }>,
}

impl MotionPort for SplitMotion {
    fn engine<R>(&mut self, f: impl FnOnce(&mut Engine, &mut dyn SegmentSource) -> R) -> R {
        critical_section::with(|cs| match ISR_SIDE.borrow_ref_mut(cs).as_mut() {
            Some(side) => f(&mut side.engine, &mut side.segments),
            // Set up before the device exists; unreachable.
            None => board::halt(),
        })
    }
    fn enqueue(&mut self, seg: Segment) -> Result<(), QueueFull> {
        self.segments.enqueue(seg).map_err(|_| QueueFull)
    }
    fn queued(&self) -> usize {
        self.segments.len()
    }
    fn capacity(&self) -> usize {
        self.segments.capacity()
    }
}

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
    let cfg = DeviceConfig {
        tick_hz: TICK_HZ,
        timing: StepTiming::default(),
        firmware: (0, 1, 0),
    };
    // SAFETY: the queue is split once, here, before any interrupt can run.
    let (producer, consumer) = unsafe { (*core::ptr::addr_of_mut!(SEGMENTS)).split() };
    critical_section::with(|cs| {
        ISR_SIDE.borrow_ref_mut(cs).replace(IsrSide {
            engine: Engine::new(cfg.timing),
            segments: consumer,
        });
    });
    // The device lives in the main loop alone.
    let mut device = Device::with_motion(cfg, SplitMotion { segments: producer });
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
            device.receive(&rx[..n], now_ms, &mut Pins);
        }
        while let Some(len) = device.poll_transmit(now_ms, &mut frame) {
            board::usart1_write(&frame[..len]);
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
    critical_section::with(|cs| {
        if let Some(side) = ISR_SIDE.borrow_ref_mut(cs).as_mut() {
            side.engine.tick(&mut Pins, &mut side.segments);
        }
    });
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
