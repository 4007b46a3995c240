//! A scripted operator: actions at set times from the first poll, each one's firing instant
//! recorded, and a clocked realtime board whose tick of any instant is known.

use std::cell::RefCell;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use paw_host::operator::{Controls, Operator};

/// Operator actions at set times (ms from the first poll); when each fired.
pub struct Script {
    start: RefCell<Option<Instant>>,
    events: RefCell<Vec<(Duration, Operator)>>,
    /// Each action and the instant it was handed to the host.
    pub fired: RefCell<Vec<(Operator, Instant)>>,
    /// A board's published tick, and its value when each action fired.
    clock: Option<Arc<AtomicU64>>,
    /// See [`Script::clock`].
    pub fired_ticks: RefCell<Vec<u64>>,
}

impl Script {
    /// The actions `events` (ms from the first poll, action).
    pub fn new(events: &[(u64, Operator)]) -> Self {
        Self {
            start: RefCell::new(None),
            events: RefCell::new(
                events
                    .iter()
                    .rev()
                    .map(|&(ms, op)| (Duration::from_millis(ms), op))
                    .collect(),
            ),
            fired: RefCell::new(Vec::new()),
            clock: None,
            fired_ticks: RefCell::new(Vec::new()),
        }
    }

    /// [`Script::new`], noting `board`'s own tick when each action fires.
    pub fn on_board(events: &[(u64, Operator)], board: &Clocked) -> Self {
        Self {
            clock: Some(board.clock.clone()),
            ..Self::new(events)
        }
    }

    /// When the first action fired.
    pub fn first_fired(&self) -> Instant {
        self.fired.borrow().first().expect("the script fired").1
    }
}

impl Controls for Script {
    fn poll(&self) -> Option<Operator> {
        let start = *self.start.borrow_mut().get_or_insert_with(Instant::now);
        let mut ev = self.events.borrow_mut();
        match ev.last() {
            Some(&(at, op)) if start.elapsed() >= at => {
                ev.pop();
                self.fired.borrow_mut().push((op, Instant::now()));
                if let Some(c) = &self.clock {
                    self.fired_ticks
                        .borrow_mut()
                        .push(c.load(Ordering::Relaxed));
                }
                Some(op)
            }
            _ => None,
        }
    }

    fn can_resume(&self) -> bool {
        !self.events.borrow().is_empty()
    }
}

/// A realtime simulated board recording its trace, and the instant its tick 0 stands for: its
/// tick clock is the wall clock from then (`paw_sim::SimBoard::realtime`).
pub struct Clocked {
    /// The connected client.
    pub client: paw_host::Client<paw_proto::transport::MemoryEnd>,
    stop: Arc<std::sync::atomic::AtomicBool>,
    handle: std::thread::JoinHandle<paw_sim::SimBoard>,
    zero: Instant,
    /// The board's tick, as it publishes it every round.
    clock: Arc<AtomicU64>,
}

impl Clocked {
    /// A realtime board in the default machine, recording its step trace.
    pub fn start() -> Self {
        Self::with(|_| {})
    }

    /// [`Clocked::start`], with `setup` applied to the board before it serves (its buttons'
    /// presses, say).
    pub fn with(setup: impl FnOnce(&mut paw_sim::SimBoard) + Send + 'static) -> Self {
        Self::in_machine(paw_gcode::config::SimConfig::default(), setup)
    }

    /// [`Clocked::with`] in the machine of a config's `[sim]` table (its switches).
    pub fn in_machine(
        sim: paw_gcode::config::SimConfig,
        setup: impl FnOnce(&mut paw_sim::SimBoard) + Send + 'static,
    ) -> Self {
        let zero = Arc::new(Mutex::new(None));
        let z = zero.clone();
        let clock = Arc::new(AtomicU64::new(0));
        let c = clock.clone();
        let (client, stop, handle) = super::sim_machine_with(true, true, None, sim, move |b| {
            setup(b);
            b.clock = Some(c);
            *z.lock().unwrap() = Some(Instant::now());
        });
        let zero = zero.lock().unwrap().expect("the board started");
        Self {
            client,
            stop,
            handle,
            zero,
            clock,
        }
    }

    /// The board tick of instant `t` (the board's clock started at or just before `zero`).
    pub fn tick_of(&self, t: Instant) -> u64 {
        let s = t.saturating_duration_since(self.zero).as_secs_f64();
        (s * f64::from(paw_host::SIM_TICK_HZ)) as u64
    }

    /// Stops the board and hands it back.
    pub fn finish(self) -> paw_sim::SimBoard {
        self.stop.store(true, Ordering::Relaxed);
        self.handle.join().unwrap()
    }
}
