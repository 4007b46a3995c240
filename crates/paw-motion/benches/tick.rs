//! ns per `Engine::tick()` with four axes moving, on the reference move and with every axis at
//! its full step rate (`cargo bench -p paw-motion`).
#![allow(missing_docs)] // criterion_group! generates undocumented functions

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use heapless::Deque;
use paw_hal::{NoPins, StepTiming};
use paw_motion::{reference_full_rate_move, reference_move, Engine, EngineConfig, Segment};

fn benches(c: &mut Criterion) {
    let cfg = EngineConfig::uniform(200_000, StepTiming::default());
    let mut g = c.benchmark_group("engine");
    g.throughput(Throughput::Elements(1000));
    for (name, seg) in [
        ("tick_4_axes_x1000", reference_move(&cfg).unwrap()),
        (
            "tick_4_axes_full_rate_x1000",
            reference_full_rate_move(&cfg, [400_000; 4]).unwrap(),
        ),
    ] {
        g.bench_function(name, |b| {
            b.iter_batched(
                || {
                    let mut e = Engine::with_timing(cfg.timing);
                    let mut q: Deque<Segment, 2> = Deque::new();
                    let _ = q.push_back(seg);
                    // Start mid-move so all four axes are stepping at cruise.
                    for _ in 0..100_000 {
                        e.tick(&mut NoPins, &mut q);
                    }
                    (e, q)
                },
                |(mut e, mut q)| {
                    for _ in 0..1000 {
                        e.tick(&mut NoPins, &mut q);
                    }
                    e
                },
                criterion::BatchSize::SmallInput,
            )
        });
    }
    g.finish();
}

criterion_group!(tick, benches);
criterion_main!(tick);
