//! The board runtime every firmware shares: the step engine in the real-time interrupt, the
//! device in the main loop, and the seams between them, all over paw-hal traits.
//!
//! A board declares three statics (it owns the types, so nothing here is chip-specific):
//! an [`EngineCell`] for the interrupt's engine and the consumer end of the segment queue, a
//! [`PinCell`] for its step/dir/enable/microstep outputs, and the segment [`SegmentQueue`]. The
//! main loop reaches the engine through [`SplitMotion`] (short critical sections, the lock-free
//! spsc producer for segments) and the pins through [`SharedOutputs`]; the tick interrupt calls
//! [`tick`]. Two cells, not one, so a device call that touches both (an e-stop disables the
//! drivers from inside the engine's critical section) never borrows one twice.

use core::cell::RefCell;

use critical_section::Mutex;
use heapless::spsc::{Consumer, Producer, Queue};
use paw_hal::{ByteLink, Clock, StepOutputs};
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
}

/// Where a board keeps [`IsrMotion`]: `static ENGINE: EngineCell = EngineCell::new(RefCell::new(None));`
pub type EngineCell = Mutex<RefCell<Option<IsrMotion>>>;

/// Where a board keeps its step outputs.
pub type PinCell<O> = Mutex<RefCell<Option<O>>>;

/// The main loop's handle on the engine: the producer end, and critical sections for the rest.
pub struct SplitMotion {
    segments: Producer<'static, Segment, { QUEUE + 1 }>,
    cell: &'static EngineCell,
    /// Stands in for the engine when the cell is empty or busy (never, once set up): the
    /// device then sees an idle engine instead of a panic.
    idle: Engine,
}

struct NoSegments;

impl SegmentSource for NoSegments {
    fn next_segment(&mut self) -> Option<Segment> {
        None
    }
}

impl SplitMotion {
    /// Splits `queue` and puts the engine with the consumer end into `cell`; call once, before
    /// the tick interrupt starts.
    pub fn new(
        engine: Engine,
        queue: &'static mut SegmentQueue,
        cell: &'static EngineCell,
    ) -> Self {
        let (producer, consumer) = queue.split();
        critical_section::with(|cs| {
            cell.borrow_ref_mut(cs).replace(IsrMotion {
                engine,
                segments: consumer,
            });
        });
        Self {
            segments: producer,
            cell,
            idle: Engine::new(paw_hal::StepTiming::default()),
        }
    }
}

impl MotionPort for SplitMotion {
    fn engine<R>(&mut self, f: impl FnOnce(&mut Engine, &mut dyn SegmentSource) -> R) -> R {
        critical_section::with(|cs| {
            if let Ok(mut side) = self.cell.borrow(cs).try_borrow_mut() {
                if let Some(side) = side.as_mut() {
                    return f(&mut side.engine, &mut side.segments);
                }
            }
            f(&mut self.idle, &mut NoSegments)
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
}

impl<O: StepOutputs> SharedOutputs<O> {
    /// Puts `pins` into `cell` and returns the main loop's handle on them.
    pub fn new(pins: O, cell: &'static PinCell<O>) -> Self {
        critical_section::with(|cs| {
            cell.borrow_ref_mut(cs).replace(pins);
        });
        Self { cell }
    }

    fn with(&mut self, f: impl FnOnce(&mut O)) {
        critical_section::with(|cs| {
            if let Ok(mut p) = self.cell.borrow(cs).try_borrow_mut() {
                if let Some(p) = p.as_mut() {
                    f(p);
                }
            }
        });
    }
}

impl<O: StepOutputs> StepOutputs for SharedOutputs<O> {
    fn set_step(&mut self, axis: usize, high: bool) {
        self.with(|p| p.set_step(axis, high));
    }
    fn set_dir(&mut self, axis: usize, positive: bool) {
        self.with(|p| p.set_dir(axis, positive));
    }
    fn set_enabled(&mut self, enabled: bool) {
        self.with(|p| p.set_enabled(enabled));
    }
    fn set_microstep(&mut self, axis: usize, levels: u8) {
        self.with(|p| p.set_microstep(axis, levels));
    }
    fn set_tool(&mut self, tool: paw_hal::Tool, value: u16) {
        self.with(|p| p.set_tool(tool, value));
    }
    fn set_drive(&mut self, joint: usize, duty: i32) {
        self.with(|p| p.set_drive(joint, duty));
    }
    fn encoder(&mut self, joint: usize) -> u16 {
        let mut count = 0;
        self.with(|p| count = p.encoder(joint));
        count
    }
}

/// The real-time interrupt's whole body: one engine tick on the pins. No float, no division,
/// no allocation, no panic (a busy cell skips the tick, which cannot happen: the main loop only
/// borrows inside critical sections, which this interrupt cannot preempt).
pub fn tick<O: StepOutputs>(engine: &EngineCell, pins: &PinCell<O>) {
    critical_section::with(|cs| {
        let (Ok(mut side), Ok(mut out)) = (
            engine.borrow(cs).try_borrow_mut(),
            pins.borrow(cs).try_borrow_mut(),
        ) else {
            return;
        };
        if let (Some(side), Some(out)) = (side.as_mut(), out.as_mut()) {
            side.engine.tick(out, &mut side.segments);
        }
    });
}

/// The main loop: bytes from `link` into the device, its frames back out, forever. The board
/// has set up the tick interrupt and the link's interrupt before calling this.
pub fn serve<L: ByteLink, C: Clock, O: StepOutputs>(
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
