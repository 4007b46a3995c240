//! The board runtime every firmware shares: the step engine in the real-time interrupt, the
//! device in the main loop, and the seams between them, all over paw-hal traits.
//!
//! Each piece of state has one owner. A board declares three statics (it owns the types, so
//! nothing here is chip-specific): an [`EngineCell`] for the interrupt's engine and the
//! consumer end of the segment queue, a [`PinCell`] for the pins the interrupt drives and
//! reads ([`paw_hal::IsrIo`]: steps, directions, enables, microstep selects, tools, switches),
//! and the segment [`SegmentQueue`]. The main loop reaches the engine through [`SplitMotion`]
//! (short critical sections, the lock-free spsc producer for segments) and the pins through
//! [`SharedOutputs`]; the DC joints ([`paw_hal::DcJoints`]) it owns outright beside them, in
//! [`MainIo`],
//! since the interrupt never touches them. The tick interrupt calls [`tick`].
//!
//! A cell's borrow cannot fail: the main loop borrows only inside a critical section, which
//! the interrupt cannot preempt, each handle's borrow ends with its call, and the two cells
//! are separate so a device call that touches both (an e-stop disables the drivers from inside
//! the engine's critical section) never borrows one twice. Should it fail anyway (a board
//! calling [`tick`] before [`SplitMotion::new`], or a bug), nothing runs on a stand-in: the
//! board's own [`Halt`] runs — the firmware's disables the drivers and the tools and stops the
//! tick — and the host, hearing nothing more, reports the board silent.

use core::cell::RefCell;

use critical_section::Mutex;
use heapless::spsc::{Consumer, Producer, Queue};
use paw_hal::{
    BoardIo, ByteLink, Clock, DcJoints, IsrIo, StepDir, SwitchInputs, Tool, ToolOutputs,
};
use paw_motion::shaper::Shaping;
use paw_motion::{Engine, MotionPort, QueueFull, Segment, SegmentSource, QUEUE};
use paw_proto::frame::MAX_FRAME;

use crate::Device;

/// The segment queue between main loop and interrupt (an spsc queue of N holds N − 1).
pub type SegmentQueue = Queue<Segment, { QUEUE + 1 }>;

/// The interrupt's side: the engine and the consumer end of the segment queue.
pub struct IsrMotion {
    /// The step engine.
    pub engine: Engine,
    /// Where it takes its segments from.
    pub segments: Consumer<'static, Segment, { QUEUE + 1 }>,
    /// The axes' input shaping and its history (10 KiB: a board keeps it in a static of its
    /// own, zeroed memory, so the cell that holds this stays small).
    pub shaping: &'static mut Shaping,
}

/// Where a board keeps [`IsrMotion`]: `static ENGINE: EngineCell = EngineCell::new(RefCell::new(None));`
pub type EngineCell = Mutex<RefCell<Option<IsrMotion>>>;

/// Where a board keeps the pins its interrupt drives and reads.
pub type PinCell<O> = Mutex<RefCell<Option<O>>>;

/// The main loop's handle on the engine: the producer end, and critical sections for the rest.
pub struct SplitMotion {
    segments: Producer<'static, Segment, { QUEUE + 1 }>,
    cell: &'static EngineCell,
    halt: Halt,
}

/// The board's safe stop, for good: drivers and tools off, no more ticks. The runtime calls it
/// only if a cell's borrow failed or a cell was empty, which the module's design rules out.
pub type Halt = fn() -> !;

impl SplitMotion {
    /// Splits `queue` and puts the engine with the consumer end and `shaping` into `cell`; call
    /// once, before the tick interrupt starts. `halt` is the board's safe stop.
    pub fn new(
        engine: Engine,
        (queue, shaping): (&'static mut SegmentQueue, &'static mut Shaping),
        cell: &'static EngineCell,
        halt: Halt,
    ) -> Self {
        let (producer, consumer) = queue.split();
        critical_section::with(|cs| {
            cell.borrow_ref_mut(cs).replace(IsrMotion {
                engine,
                segments: consumer,
                shaping,
            });
        });
        Self {
            segments: producer,
            cell,
            halt,
        }
    }
}

impl MotionPort for SplitMotion {
    fn engine<R>(&mut self, f: impl FnOnce(&mut Engine, &mut dyn SegmentSource) -> R) -> R {
        let halt = self.halt;
        critical_section::with(|cs| match self.cell.borrow(cs).try_borrow_mut() {
            Ok(mut side) => match side.as_mut() {
                Some(side) => f(&mut side.engine, &mut side.segments),
                None => halt(),
            },
            Err(_) => halt(),
        })
    }
    fn shaping<R>(&mut self, f: impl FnOnce(&mut Engine, &mut Shaping) -> R) -> R {
        let halt = self.halt;
        critical_section::with(|cs| match self.cell.borrow(cs).try_borrow_mut() {
            Ok(mut side) => match side.as_mut() {
                Some(side) => f(&mut side.engine, side.shaping),
                None => halt(),
            },
            Err(_) => halt(),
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

/// The main loop's view of the pins the interrupt drives: each call a short critical section.
pub struct SharedOutputs<O: 'static> {
    cell: &'static PinCell<O>,
    halt: Halt,
}

impl<O: IsrIo> SharedOutputs<O> {
    /// Puts `pins` into `cell` and returns the main loop's handle on them; `halt` is the
    /// board's safe stop.
    pub fn new(pins: O, cell: &'static PinCell<O>, halt: Halt) -> Self {
        critical_section::with(|cs| {
            cell.borrow_ref_mut(cs).replace(pins);
        });
        Self { cell, halt }
    }

    fn with<R>(&mut self, f: impl FnOnce(&mut O) -> R) -> R {
        let halt = self.halt;
        critical_section::with(|cs| match self.cell.borrow(cs).try_borrow_mut() {
            Ok(mut p) => match p.as_mut() {
                Some(p) => f(p),
                None => halt(),
            },
            Err(_) => halt(),
        })
    }
}

impl<O: IsrIo> StepDir for SharedOutputs<O> {
    fn set_steps(&mut self, mask: u8, levels: u8) {
        self.with(|p| p.set_steps(mask, levels));
    }
    fn set_dirs(&mut self, mask: u8, positive: u8) {
        self.with(|p| p.set_dirs(mask, positive));
    }
    fn set_enabled(&mut self, enabled: bool) {
        self.with(|p| p.set_enabled(enabled));
    }
    fn set_microstep(&mut self, axis: usize, levels: u8) {
        self.with(|p| p.set_microstep(axis, levels));
    }
}

impl<O: IsrIo> ToolOutputs for SharedOutputs<O> {
    fn set_tool(&mut self, tool: Tool, value: u16) {
        self.with(|p| p.set_tool(tool, value));
    }
}

impl<O: IsrIo> SwitchInputs for SharedOutputs<O> {
    fn switches(&mut self) -> u16 {
        self.with(|p| p.switches())
    }
    fn wired(&self) -> u16 {
        let halt = self.halt;
        critical_section::with(|cs| match self.cell.borrow(cs).try_borrow() {
            Ok(p) => p.as_ref().map_or_else(|| halt(), |p| p.wired()),
            Err(_) => halt(),
        })
    }
}

/// Everything the main loop drives: the interrupt's pins through their cell, and the DC
/// joints `J`, which it alone owns.
pub type MainIo<O, J> = BoardIo<SharedOutputs<O>, J>;

/// The real-time interrupt's whole body: one engine tick on the pins. No float, no division,
/// no allocation, no panic. A failed borrow calls the board's [`Halt`]: it cannot happen, as
/// the main loop only borrows inside critical sections, which this interrupt cannot preempt.
pub fn tick<O: IsrIo>(engine: &EngineCell, pins: &PinCell<O>, halt: Halt) {
    critical_section::with(|cs| {
        let (Ok(mut side), Ok(mut out)) = (
            engine.borrow(cs).try_borrow_mut(),
            pins.borrow(cs).try_borrow_mut(),
        ) else {
            halt()
        };
        let (Some(side), Some(out)) = (side.as_mut(), out.as_mut()) else {
            halt()
        };
        side.engine
            .tick_shaped(out, &mut side.segments, side.shaping);
    });
}

/// The main loop: bytes from `link` into the device, its frames back out, forever. The board
/// has set up the tick interrupt and the link's interrupt before calling this.
pub fn serve<L: ByteLink, C: Clock, O: IsrIo + DcJoints>(
    device: &mut Device<SplitMotion>,
    link: &mut L,
    clock: &C,
    out: &mut O,
) -> ! {
    let mut rx = [0u8; 64];
    let mut frame = [0u8; MAX_FRAME];
    loop {
        let now_ms = clock.now_ms();
        let n = link.read(&mut rx);
        device.receive(&rx[..n], now_ms, out);
        device.control(out);
        while let Some(len) = device.poll_transmit(now_ms, &mut frame) {
            let mut sent = 0;
            while sent < len {
                sent += link.write(&frame[sent..len]);
            }
        }
    }
}
