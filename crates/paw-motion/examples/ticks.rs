//! Runs N engine ticks of a four-axis move, for instruction counting:
//! `valgrind --tool=callgrind target/release/examples/ticks N` for two values of N; the
//! difference of the totals divided by the difference of N is the cost of one tick.
use heapless::Deque;
use paw_hal::{StepOutputs, StepTiming};
use paw_motion::{reference_move, Engine, EngineConfig, Segment};

struct Null;
impl StepOutputs for Null {
    fn set_step(&mut self, _: usize, _: bool) {}
    fn set_dir(&mut self, _: usize, _: bool) {}
    fn set_enabled(&mut self, _: bool) {}
}

fn main() {
    let n: u64 = std::env::args()
        .nth(1)
        .and_then(|a| a.parse().ok())
        .unwrap_or(1_000_000);
    let cfg = EngineConfig {
        tick_hz: 40_000,
        timing: StepTiming::default(),
    };
    let seg = reference_move(&cfg).expect("plan");
    let mut q: Deque<Segment, 2> = Deque::new();
    let _ = q.push_back(seg);
    let mut e = Engine::new(cfg.timing);
    for _ in 0..n {
        e.tick(&mut Null, &mut q);
    }
    println!("{:?} {:#x}", e.steps(), e.trace_checksum());
}
