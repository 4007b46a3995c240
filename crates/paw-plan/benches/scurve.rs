//! ns per S-curve solve: 3 degrees of freedom from rest to rest, and from arbitrary states
//! (position, velocity, acceleration) to arbitrary states, synchronised, from random states
//! and limits (a fixed seed, so runs compare).
//!
//! Run with `cargo bench -p paw-plan --bench scurve`.
#![allow(missing_docs)] // criterion_group! generates undocumented functions

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use paw_plan::{JerkLimits, SCurve, SCurves, State};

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

/// Arbitrary states within random limits, each within its limits and arrivable (no brake):
/// `[from, to]` and the limits per DoF.
/// One synchronised case: start states, target states, limits.
type Case = ([State<f64>; 3], [State<f64>; 3], [JerkLimits<f64>; 3]);

fn moving(n: usize) -> Vec<Case> {
    let raw = cases(n * 3);
    (0..n)
        .map(|i| {
            let k = |d: usize| raw[i * 3 + d];
            let l: [JerkLimits<f64>; 3] = core::array::from_fn(|d| {
                let [_, _, v, a, j] = k(d);
                JerkLimits::new(v[0], a[0], j[0]).unwrap()
            });
            let state = |d: usize, side: usize, ahead: f64| {
                let [q, f, _, _, _] = k(d);
                let (vm, am, jm) = (l[d].velocity, l[d].accel, l[d].jerk);
                let a = f[side] / 100.0 * am.min(0.99 * (2.0 * jm * vm).sqrt());
                let shift = ahead * a * a.abs() / (2.0 * jm);
                let (lo, hi) = ((-vm).max(-vm - shift), vm.min(vm - shift));
                State {
                    q: q[side],
                    qd: lo + (hi - lo) * (q[2] + 100.0) / 200.0,
                    qdd: a,
                    jerk: 0.0,
                }
            };
            (
                core::array::from_fn(|d| state(d, 0, 1.0)),
                core::array::from_fn(|d| state(d, 1, -1.0)),
                l,
            )
        })
        .collect()
}

fn any_state(c: &mut Criterion) {
    let cs = moving(256);
    assert!(cs
        .iter()
        .all(|(f, t, l)| SCurves::between(*f, *t, *l).is_ok()));
    let mut i = 0;
    c.bench_function("scurve/any_state_1dof", |b| {
        b.iter(|| {
            let (f, t, l) = cs[i % cs.len()];
            i += 1;
            black_box(SCurve::between(f[0], t[0], l[0]).ok())
        })
    });
    // The board's path profile: between two speeds, acceleration zero at both ends.
    c.bench_function("scurve/along_a_path_1dof", |b| {
        b.iter(|| {
            let (f, t, l) = cs[i % cs.len()];
            i += 1;
            let d = (t[0].q - f[0].q).abs() + 1.0;
            let ve = f[0]
                .qd
                .abs()
                .min(paw_plan::reach(0.0, d, l[0].accel, l[0].jerk));
            let vx = t[0]
                .qd
                .abs()
                .min(paw_plan::reach(ve, d, l[0].accel, l[0].jerk));
            black_box(SCurve::along(d, ve, vx, l[0]).ok())
        })
    });
    c.bench_function("scurve/any_state_3dof_synchronised", |b| {
        b.iter(|| {
            let (f, t, l) = cs[i % cs.len()];
            i += 1;
            black_box(SCurves::between(f, t, l).ok())
        })
    });
}

criterion_group!(scurve, benches, any_state);
criterion_main!(scurve);
