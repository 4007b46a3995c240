//! ns per S-curve solve: 3 degrees of freedom from rest to rest, synchronised, from random
//! targets and limits (a fixed seed, so runs compare).
//!
//! Run with `cargo bench -p paw-plan --bench scurve`.
#![allow(missing_docs)] // criterion_group! generates undocumented functions

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use paw_plan::{SCurve, SCurves};

/// A small LCG: the same cases every run.
fn cases(n: usize) -> Vec<[[f64; 3]; 5]> {
    let mut s = 0x5eed_u64;
    let mut r = move |lo: f64, hi: f64| {
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        lo + (hi - lo) * ((s >> 11) as f64 / (1u64 << 53) as f64)
    };
    (0..n)
        .map(|_| {
            let ranges = [
                (-100.0, 100.0),
                (-100.0, 100.0),
                (10.0, 300.0),
                (100.0, 3000.0),
                (1e3, 1e5),
            ];
            ranges.map(|(lo, hi)| [r(lo, hi), r(lo, hi), r(lo, hi)])
        })
        .collect()
}

fn benches(c: &mut Criterion) {
    let cs = cases(256);
    let mut i = 0;
    c.bench_function("scurve/rest_to_rest_1dof", |b| {
        b.iter(|| {
            let [q0, qf, v, a, j] = cs[i % cs.len()];
            i += 1;
            black_box(SCurve::rest_to_rest(q0[0], qf[0], v[0], a[0], j[0]).ok())
        })
    });
    c.bench_function("scurve/rest_to_rest_3dof_synchronised", |b| {
        b.iter(|| {
            let [q0, qf, v, a, j] = cs[i % cs.len()];
            i += 1;
            black_box(SCurves::rest_to_rest(q0, qf, v, a, j).ok())
        })
    });
}

criterion_group!(scurve, benches);
criterion_main!(scurve);
