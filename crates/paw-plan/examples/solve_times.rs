//! Per-solve times of paw's S-curves, for `cargo xtask ruckig-times` (which times Ruckig on the
//! same states in the same run and prints both).
//!
//! `solve_times cases KIND DOFS N SEED` prints N random cases, one per line:
//! `p0… v0… a0… pf… vf… af… vmax… amax… jmax…` (DOFS values each). KIND `rest` (at rest at
//! both ends), `any` (moving states within the limits, as the criterion bench) or `beyond`
//! (starts beyond the limits). `solve_times time DOFS` reads such lines and prints the median
//! over the cases of each case's fastest of five solves, in ns (a single solve each time: the
//! same measure as Ruckig's `calculation_duration`, code and data warm).

use std::io::BufRead;
use std::time::Instant;

use paw_plan::{JerkLimits, SCurve, SCurves, State};

/// A small LCG: the same cases for the same seed.
struct Lcg(u64);

impl Lcg {
    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        lo + (hi - lo) * ((self.0 >> 11) as f64 / (1u64 << 53) as f64)
    }
}

fn case(r: &mut Lcg, kind: &str, dofs: usize) -> Vec<[f64; 9]> {
    (0..dofs)
        .map(|_| loop {
            let (vm, am, jm) = (
                r.uniform(10.0, 300.0),
                r.uniform(100.0, 3000.0),
                r.uniform(1e3, 1e5),
            );
            let (p0, pf) = (r.uniform(-100.0, 100.0), r.uniform(-100.0, 100.0));
            if kind == "rest" {
                break [p0, 0.0, 0.0, pf, 0.0, 0.0, vm, am, jm];
            }
            let a_cap = am.min(0.99 * (2.0 * jm * vm).sqrt());
            let (a0, af) = (r.uniform(-a_cap, a_cap), r.uniform(-a_cap, a_cap));
            let (v0, vf) = if kind == "beyond" {
                (r.uniform(-2.0 * vm, 2.0 * vm), r.uniform(-vm, vm))
            } else {
                (r.uniform(-vm, vm), r.uniform(-vm, vm))
            };
            let coast = v0 + a0 * a0.abs() / (2.0 * jm);
            let arrival = vf - af * af.abs() / (2.0 * jm);
            let within = coast.abs() <= vm && v0.abs() <= vm;
            if arrival.abs() > vm || (kind == "beyond") == within {
                continue;
            }
            break [p0, v0, a0, pf, vf, af, vm, am, jm];
        })
        .collect()
}

fn st(q: f64, qd: f64, qdd: f64) -> State<f64> {
    State {
        q,
        qd,
        qdd,
        jerk: 0.0,
    }
}

/// One solve of `c` (DOFS rows of 9), its time in ns.
fn solve(c: &[[f64; 9]]) -> Option<u128> {
    let from = |k: usize| st(c[k][0], c[k][1], c[k][2]);
    let to = |k: usize| st(c[k][3], c[k][4], c[k][5]);
    let lim = |k: usize| JerkLimits::new(c[k][6], c[k][7], c[k][8]).ok();
    let began = Instant::now();
    let ok = match c.len() {
        1 => SCurve::between(from(0), to(0), lim(0)?).is_ok(),
        3 => {
            let l = [lim(0)?, lim(1)?, lim(2)?];
            SCurves::between([from(0), from(1), from(2)], [to(0), to(1), to(2)], l).is_ok()
        }
        _ => return None,
    };
    let ns = began.elapsed().as_nanos();
    ok.then_some(ns)
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match args
        .iter()
        .map(String::as_str)
        .collect::<Vec<_>>()
        .as_slice()
    {
        ["cases", kind, dofs, n, seed] => {
            let (dofs, n, seed): (usize, usize, u64) = (
                dofs.parse().expect("DOFS"),
                n.parse().expect("N"),
                seed.parse().expect("SEED"),
            );
            let mut r = Lcg(seed);
            for _ in 0..n {
                let c = case(&mut r, kind, dofs);
                let col = |i: usize| c.iter().map(move |row| row[i]);
                let line: Vec<String> = (0..9).flat_map(col).map(|x| format!("{x:e}")).collect();
                println!("{}", line.join(" "));
            }
        }
        ["time", dofs] => {
            let dofs: usize = dofs.parse().expect("DOFS");
            let cases: Vec<Vec<[f64; 9]>> = std::io::stdin()
                .lock()
                .lines()
                .map_while(Result::ok)
                .map(|l| {
                    let x: Vec<f64> = l.split_whitespace().map(|v| v.parse().unwrap()).collect();
                    (0..dofs)
                        .map(|k| core::array::from_fn(|i| x[i * dofs + k]))
                        .collect()
                })
                .collect();
            let mut best = vec![u128::MAX; cases.len()];
            for _ in 0..5 {
                for (b, c) in best.iter_mut().zip(&cases) {
                    if let Some(ns) = solve(c) {
                        *b = (*b).min(ns);
                    }
                }
            }
            let mut ok: Vec<u128> = best.into_iter().filter(|&b| b != u128::MAX).collect();
            ok.sort_unstable();
            let median = ok.get(ok.len() / 2).copied().unwrap_or(0);
            println!("{median} {} {}", ok.len(), cases.len());
        }
        _ => {
            eprintln!(
                "usage: solve_times cases rest|any|beyond DOFS N SEED | solve_times time DOFS"
            );
            std::process::exit(2);
        }
    }
}
