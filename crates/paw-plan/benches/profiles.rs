//! ns per evaluated sample for LSPB, cubic, quintic and an 8-knot spline, in f32 and f64.
//!
//! Run with `cargo bench -p paw-plan` (or `cargo xtask bench`). Each iteration evaluates the
//! profile at 1 000 times spread over its duration; criterion reports time per element.
#![allow(missing_docs)] // criterion_group! generates undocumented functions

use criterion::{black_box, criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use paw_plan::{Cubic, KeypointSpline, Lspb, Quintic, Real, SplineKind, State, Trajectory};

const N: usize = 1000;

fn times<T: Real>(end: T) -> Vec<T> {
    (0..N)
        .map(|k| end * T::lit(k as f64 / (N - 1) as f64))
        .collect()
}

fn eval_all<T: Real, P: Trajectory<T, Point = State<T>>>(p: &P, ts: &[T]) -> T {
    ts.iter().fold(T::zero(), |acc, &t| {
        let s = p.at(black_box(t));
        acc + s.q + s.qd
    })
}

fn bench_type<T: Real>(c: &mut Criterion, name: &str) {
    let l = |x: f64| T::lit(x);
    let lspb = Lspb::with_duration_blend(l(20.0), l(80.0), l(2.0), l(0.25)).unwrap();
    let cubic = Cubic::new(l(0.0), l(2.0), l(0.0), l(1.0), l(0.5), l(-0.5)).unwrap();
    let quintic = Quintic::new(
        l(0.0),
        l(2.0),
        (l(0.0), l(0.0), l(0.0)),
        (l(1.0), l(0.0), l(0.0)),
    )
    .unwrap();
    let kt: Vec<T> = (0..8).map(|i| l(f64::from(i) * 0.25)).collect();
    let kq: Vec<T> = (0..8).map(|i| l(f64::from(i * i % 5))).collect();
    let kv = vec![T::zero(); 8];
    let spline = KeypointSpline::<T, 8>::new(SplineKind::C2, &kt, &kq, &kv).unwrap();
    let ts = times(l(2.0));
    let ts_spline = times(l(1.75));
    let mut g = c.benchmark_group(format!("sample_{name}"));
    g.throughput(Throughput::Elements(N as u64));
    g.bench_function(BenchmarkId::from_parameter("lspb"), |b| {
        b.iter(|| eval_all(&lspb, &ts))
    });
    g.bench_function(BenchmarkId::from_parameter("cubic"), |b| {
        b.iter(|| eval_all(&cubic, &ts))
    });
    g.bench_function(BenchmarkId::from_parameter("quintic"), |b| {
        b.iter(|| eval_all(&quintic, &ts))
    });
    g.bench_function(BenchmarkId::from_parameter("spline8"), |b| {
        b.iter(|| eval_all(&spline, &ts_spline))
    });
    g.finish();
}

fn benches(c: &mut Criterion) {
    bench_type::<f64>(c, "f64");
    bench_type::<f32>(c, "f32");
}

criterion_group!(profiles, benches);
criterion_main!(profiles);
