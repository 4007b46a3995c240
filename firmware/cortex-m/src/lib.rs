//! # paw-cortex-m — what every Cortex-M board of paw shares
//!
//! A board crate (firmware/stm32f405, firmware/rp2040) brings its chip up through its HAL and
//! then needs the same few pieces, all chip-independent on a Cortex-M core:
//! - [`SysTickSource`]: SysTick as paw-hal's [`TickSource`];
//! - [`RxBuffer`] + [`UartLink`]: the bytes the UART receive interrupt collected, and a blocking
//!   writer over any embedded-hal-nb serial `Write`, as paw-hal's [`ByteLink`];
//! - [`TickClock`]: milliseconds from the tick count, as paw-hal's [`Clock`];
//! - [`Shared`]: the statics a board declares once (engine cell, pin cell, receive buffer,
//!   clock), with the interrupt bodies ([`Shared::tick`], [`Shared::receive`]);
//! - [`run`]: paw-device's split runtime put together and served — engine into its cell, pins
//!   into theirs, microstep pins driven before the first tick, the tick started, the main loop.
#![no_std]
#![deny(missing_docs)]

use core::cell::RefCell;
use core::sync::atomic::{AtomicU32, Ordering};

use cortex_m::peripheral::syst::SystClkSource;
use cortex_m::peripheral::SYST;
use critical_section::Mutex;
use heapless::Deque;
use paw_device::runtime::{
    self, EngineCell, MainIo, PinCell, SegmentQueue, SharedOutputs, SplitMotion,
};
use paw_device::{Device, DeviceConfig};
use paw_hal::{ByteLink, Clock, DcJoints, IsrIo, TickSource};
use paw_motion::shaper::Shaping;
use paw_motion::Engine;

/// SysTick counting the core clock, as paw-hal's tick source.
pub struct SysTickSource {
    syst: SYST,
    core_hz: u32,
    rate_hz: u32,
}

impl SysTickSource {
    /// SysTick at `rate_hz` interrupts per second of a `core_hz` core clock.
    pub fn new(syst: SYST, core_hz: u32, rate_hz: u32) -> Self {
        Self {
            syst,
            core_hz,
            rate_hz,
        }
    }

    /// The SysTick peripheral itself (a measurement build times with it).
    pub fn syst(&mut self) -> &mut SYST {
        &mut self.syst
    }
}

impl TickSource for SysTickSource {
    fn rate_hz(&self) -> u32 {
        self.rate_hz
    }
    fn start(&mut self) {
        self.syst.set_clock_source(SystClkSource::Core);
        self.syst.set_reload(self.core_hz / self.rate_hz.max(1) - 1);
        self.syst.clear_current();
        self.syst.enable_interrupt();
        self.syst.enable_counter();
    }
    fn stop(&mut self) {
        self.syst.disable_interrupt();
        self.syst.disable_counter();
    }
}

/// Stops SysTick from anywhere (the panic path), without its owner.
pub fn stop_systick() {
    // SAFETY: clearing SysTick's enable bit; used only when nothing else will run.
    unsafe {
        let syst = &*SYST::PTR;
        syst.csr.modify(|v| v & !1);
    }
}

/// The UART receive interrupt's buffer: `static RX: RxBuffer = RxBuffer::new();`
pub struct RxBuffer(Mutex<RefCell<Deque<u8, 1024>>>);

impl RxBuffer {
    /// An empty buffer.
    pub const fn new() -> Self {
        Self(Mutex::new(RefCell::new(Deque::new())))
    }

    /// Moves every byte `rx` has into the buffer (the receive interrupt's body). A full buffer
    /// drops the byte; the link's CRC and retransmit recover it.
    pub fn fill<R: embedded_hal_nb::serial::Read<u8>>(&self, rx: &mut R) {
        critical_section::with(|cs| {
            let mut q = self.0.borrow_ref_mut(cs);
            while let Ok(b) = rx.read() {
                let _ = q.push_back(b);
            }
        });
    }

    /// Copies buffered bytes into `buf`; how many.
    pub fn drain(&self, buf: &mut [u8]) -> usize {
        critical_section::with(|cs| {
            let mut q = self.0.borrow_ref_mut(cs);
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
}

impl Default for RxBuffer {
    fn default() -> Self {
        Self::new()
    }
}

/// A UART as paw-hal's byte link: reads from the interrupt's [`RxBuffer`], writes blocking.
pub struct UartLink<T> {
    rx: &'static RxBuffer,
    tx: T,
}

impl<T: embedded_hal_nb::serial::Write<u8>> UartLink<T> {
    /// The link over `rx` (filled by the receive interrupt) and the transmit half `tx`.
    pub fn new(rx: &'static RxBuffer, tx: T) -> Self {
        Self { rx, tx }
    }
}

impl<T: embedded_hal_nb::serial::Write<u8>> ByteLink for UartLink<T> {
    fn read(&mut self, buf: &mut [u8]) -> usize {
        self.rx.drain(buf)
    }
    fn write(&mut self, bytes: &[u8]) -> usize {
        for &b in bytes {
            let _ = nb::block!(self.tx.write(b));
        }
        bytes.len()
    }
}

/// The tick count as a millisecond clock: `static TICKS: TickClock = TickClock::new(40_000);`
pub struct TickClock {
    ticks: AtomicU32,
    tick_hz: u32,
}

impl TickClock {
    /// A clock counting `tick_hz` ticks per second (a multiple of 1000).
    pub const fn new(tick_hz: u32) -> Self {
        Self {
            ticks: AtomicU32::new(0),
            tick_hz,
        }
    }

    /// One tick: called by the tick interrupt only, so a load and a store suffice (the M0+ has
    /// no atomic read-modify-write).
    pub fn count(&self) {
        let t = self.ticks.load(Ordering::Relaxed);
        self.ticks.store(t.wrapping_add(1), Ordering::Relaxed);
    }
}

impl Clock for TickClock {
    fn now_ms(&self) -> u64 {
        let per_ms = (self.tick_hz / 1000).max(1);
        u64::from(self.ticks.load(Ordering::Relaxed) / per_ms)
    }
}

/// Everything a board shares between its interrupts and its main loop, for step outputs `O`
/// and a UART receive half `R`: `static SHARED: Shared<Pins, Rx> = Shared::new(TICK_HZ, halt);`
pub struct Shared<O: 'static, R: 'static> {
    engine: EngineCell,
    pins: PinCell<O>,
    port: Mutex<RefCell<Option<R>>>,
    rx: RxBuffer,
    clock: TickClock,
    halt: runtime::Halt,
}

impl<O: IsrIo, R: embedded_hal_nb::serial::Read<u8>> Shared<O, R> {
    /// Empty cells, for a tick of `tick_hz`; `halt` is the board's safe stop (drivers and tools
    /// off, the tick stopped), what the runtime calls should a cell ever be borrowed twice.
    pub const fn new(tick_hz: u32, halt: runtime::Halt) -> Self {
        Self {
            engine: Mutex::new(RefCell::new(None)),
            pins: Mutex::new(RefCell::new(None)),
            port: Mutex::new(RefCell::new(None)),
            rx: RxBuffer::new(),
            clock: TickClock::new(tick_hz),
            halt,
        }
    }

    /// The tick interrupt's body: count the tick, run one engine tick on the pins.
    pub fn tick(&self) {
        self.clock.count();
        runtime::tick(&self.engine, &self.pins, self.halt);
    }

    /// The UART receive interrupt's body: move every received byte into the buffer.
    pub fn receive(&self) {
        critical_section::with(|cs| {
            if let Ok(mut port) = self.port.borrow(cs).try_borrow_mut() {
                if let Some(rx) = port.as_mut() {
                    self.rx.fill(rx);
                }
            }
        });
    }
}

/// paw-device's split runtime, put together and served: the engine and the queue's consumer
/// into their cell, `pins` and the UART's `rx` into theirs, every axis' microstep pins driven
/// to the boot divisor, then `enable_interrupts` (the board unmasks its UART interrupt), the
/// tick started, and the main loop forever. Returns only if called twice (the queue is a
/// singleton).
pub fn run<O, J, R, T, S>(
    shared: &'static Shared<O, R>,
    cfg: DeviceConfig,
    (pins, joints): (O, J),
    (rx, tx): (R, T),
    tick: &mut S,
    enable_interrupts: impl FnOnce(),
) where
    O: IsrIo + 'static,
    J: DcJoints,
    R: embedded_hal_nb::serial::Read<u8> + 'static,
    T: embedded_hal_nb::serial::Write<u8>,
    S: TickSource,
{
    let (Some(queue), Some(shaping)) = (
        cortex_m::singleton!(: SegmentQueue = SegmentQueue::new()),
        cortex_m::singleton!(: Shaping = Shaping::new()),
    ) else {
        return;
    };
    let motion = SplitMotion::new(
        Engine::with_timing(cfg.timing()),
        (queue, shaping),
        &shared.engine,
        shared.halt,
    );
    let mut device: Device<SplitMotion> = Device::with_motion(cfg, motion);
    let mut out = MainIo {
        pins: SharedOutputs::new(pins, &shared.pins, shared.halt),
        joints,
    };
    device.init_outputs(&mut out);
    critical_section::with(|cs| {
        shared.port.borrow_ref_mut(cs).replace(rx);
    });
    enable_interrupts();
    tick.start();
    let mut link = UartLink::new(&shared.rx, tx);
    runtime::serve(&mut device, &mut link, &shared.clock, &mut out)
}
