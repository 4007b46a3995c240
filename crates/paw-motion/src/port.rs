//! How the main loop reaches the step engine and its queue: directly (one thread: the host's
//! simulated board, tests) or across the interrupt boundary (the firmware: a heapless spsc
//! producer in the main loop, the engine and the consumer in the interrupt).

use heapless::Deque;
use paw_hal::IsrIo;

use crate::engine::Engine;
use crate::segment::{Segment, SegmentSource};
use crate::shaper::Shaping;

/// Segments the engine's queue holds (the device keeps its lookahead in its own, longer queue
/// of moves not yet converted).
pub const QUEUE: usize = 8;

/// The segment queue had no room.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct QueueFull;

/// The engine and its segment queue, as the planner (main loop) sees them.
pub trait MotionPort {
    /// Runs `f` with the engine and the queue's consumer end — on an MCU inside a short critical
    /// section, so keep `f` small (no planning in it).
    fn engine<R>(&mut self, f: impl FnOnce(&mut Engine, &mut dyn SegmentSource) -> R) -> R;
    /// Runs `f` with the engine and the axes' input shaping (a short critical section on an
    /// MCU: setting taps reseats the history, 10 KiB of stores).
    fn shaping<R>(&mut self, f: impl FnOnce(&mut Engine, &mut Shaping) -> R) -> R;
    /// Queues a segment for the interrupt.
    fn enqueue(&mut self, seg: Segment) -> Result<(), QueueFull>;
    /// Segments waiting.
    fn queued(&self) -> usize;
    /// Queue capacity.
    fn capacity(&self) -> usize;
}

/// Engine and queue in one place, for a single thread (the simulated board, tests).
#[derive(Debug)]
pub struct LocalMotion {
    engine: Engine,
    queue: Deque<Segment, QUEUE>,
    shaping: Shaping,
}

impl LocalMotion {
    /// An idle engine with an empty queue.
    pub fn new(engine: Engine) -> Self {
        Self {
            engine,
            queue: Deque::new(),
            shaping: Shaping::new(),
        }
    }

    /// One real-time tick.
    pub fn tick<O: IsrIo>(&mut self, out: &mut O) {
        self.engine
            .tick_shaped(out, &mut self.queue, &mut self.shaping);
    }

    /// Ticks from now in which nothing would happen ([`Engine::quiet_ticks`]).
    pub fn quiet_ticks(&self) -> u64 {
        self.engine.quiet_ticks(self.queue.is_empty())
    }

    /// Runs `n` ticks: the quiet ones skipped at once, the others one by one; `clock` is told
    /// how many ticks pass before each skip or tick (a simulated board's pins keep the time).
    pub fn run<O: IsrIo>(&mut self, out: &mut O, n: u64, mut clock: impl FnMut(&mut O, u64)) {
        let mut done = 0;
        while done < n {
            let quiet = self.quiet_ticks().min(n - done);
            if quiet > 0 {
                clock(out, quiet);
                self.engine.skip(quiet);
                done += quiet;
            } else {
                clock(out, 1);
                self.tick(out);
                done += 1;
            }
        }
    }
}

impl MotionPort for LocalMotion {
    fn engine<R>(&mut self, f: impl FnOnce(&mut Engine, &mut dyn SegmentSource) -> R) -> R {
        f(&mut self.engine, &mut self.queue)
    }
    fn shaping<R>(&mut self, f: impl FnOnce(&mut Engine, &mut Shaping) -> R) -> R {
        f(&mut self.engine, &mut self.shaping)
    }
    fn enqueue(&mut self, seg: Segment) -> Result<(), QueueFull> {
        self.queue.push_back(seg).map_err(|_| QueueFull)
    }
    fn queued(&self) -> usize {
        self.queue.len()
    }
    fn capacity(&self) -> usize {
        self.queue.capacity()
    }
}

/// A port that plans and drops: every segment is accepted and discarded, the engine stays idle.
/// With it a device validates and plans commands exactly as it would on a board, moving nothing
/// (the host's `paw check` runs the board's own rules this way).
#[derive(Debug)]
pub struct DiscardMotion {
    engine: Engine,
    shaping: Shaping,
}

impl DiscardMotion {
    /// An idle engine that never receives a segment.
    pub fn new(engine: Engine) -> Self {
        Self {
            engine,
            shaping: Shaping::new(),
        }
    }
}

struct Nothing;

impl SegmentSource for Nothing {
    fn next_segment(&mut self) -> Option<Segment> {
        None
    }
}

impl MotionPort for DiscardMotion {
    fn engine<R>(&mut self, f: impl FnOnce(&mut Engine, &mut dyn SegmentSource) -> R) -> R {
        f(&mut self.engine, &mut Nothing)
    }
    fn shaping<R>(&mut self, f: impl FnOnce(&mut Engine, &mut Shaping) -> R) -> R {
        f(&mut self.engine, &mut self.shaping)
    }
    fn enqueue(&mut self, _: Segment) -> Result<(), QueueFull> {
        Ok(())
    }
    fn queued(&self) -> usize {
        0
    }
    fn capacity(&self) -> usize {
        QUEUE
    }
}

impl SegmentSource for &mut dyn SegmentSource {
    fn next_segment(&mut self) -> Option<Segment> {
        (**self).next_segment()
    }
    fn next_is_microstep(&self) -> bool {
        (**self).next_is_microstep()
    }
}
