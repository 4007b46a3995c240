//! ns per `Engine::tick()` with four axes moving (`cargo bench -p paw-motion`).
#![allow(missing_docs)] // criterion_group! generates undocumented functions

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use heapless::Deque;
use paw_hal::{StepOutputs, StepTiming};
use paw_motion::{reference_move, Engine, EngineConfig, Segment};

/// Pins that go nowhere, as cheap as a GPIO write.
struct Null;
impl StepOutputs for Null {
    fn set_step(&mut self, _: usize, _: bool) {}
    fn set_dir(&mut self, _: usize, _: bool) {}
    fn set_enabled(&mut self, _: bool) {}
}

fn four_axis_move() -> (EngineConfig, Segment) {
    let cfg = EngineConfig::uniform(200_000, StepTiming::default());
    let seg = reference_move(&cfg).unwrap();
    (cfg, seg)
}

fn benches(c: &mut Criterion) {
    let (cfg, seg) = four_axis_move();
    let mut g = c.benchmark_group("engine");
    g.throughput(Throughput::Elements(1000));
    g.bench_function("tick_4_axes_x1000", |b| {
        b.iter_batched(
            || {
                let mut e = Engine::new(cfg.timing);
                let mut q: Deque<Segment, 2> = Deque::new();
                let _ = q.push_back(seg);
                // Start mid-move so all four axes are stepping at cruise.
                for _ in 0..100_000 {
                    e.tick(&mut Null, &mut q);
                }
                (e, q)
            },
            |(mut e, mut q)| {
                for _ in 0..1000 {
                    e.tick(&mut Null, &mut q);
                }
                e
            },
            criterion::BatchSize::SmallInput,
        )
    });
    g.finish();
}

criterion_group!(tick, benches);
criterion_main!(tick);
