//! Time-optimality of paw's S-curves against an independent solver: Ruckig (installed from
//! PyPI by the test into target/clients/ruckig; its Python module computes the reference).
//! On random states within the limits, paw's duration must equal Ruckig's to 1e-9 relative:
//! not longer (paw would not be time-optimal), not shorter (paw would break a limit).

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

use paw_plan::{JerkLimits, SCurve, State, Trajectory};

const RUCKIG: &str = "ruckig==0.19.4";

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// Ruckig installed under target/clients/ruckig (once): the PYTHONPATH.
fn ruckig() -> PathBuf {
    let dir = root().join("target/clients/ruckig");
    if !dir.join("ruckig").exists() {
        let out = Command::new("python3")
            .args(["-m", "pip", "install", "--no-deps", "--target"])
            .arg(&dir)
            .arg(RUCKIG)
            .output()
            .expect("python3 runs");
        assert!(
            out.status.success(),
            "pip could not install {RUCKIG} (is PyPI reachable?): {}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
    dir
}

/// Ruckig's durations for `cases` (p0 v0 a0 pf vf af vmax amax jmax each).
fn reference(cases: &[[f64; 9]]) -> Vec<Option<f64>> {
    let mut child = Command::new("python3")
        .arg(root().join("tests/ruckig_durations.py"))
        .env("PYTHONPATH", ruckig())
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .spawn()
        .expect("python3 runs");
    let mut input = String::new();
    for c in cases {
        let row: Vec<String> = c.iter().map(|x| format!("{x:e}")).collect();
        input += &row.join(" ");
        input.push('\n');
    }
    // Written from a thread: the answers fill their pipe while the questions are written.
    let mut stdin = child.stdin.take().unwrap();
    let writer = std::thread::spawn(move || stdin.write_all(input.as_bytes()));
    let out = child.wait_with_output().unwrap();
    writer
        .join()
        .unwrap()
        .expect("the Ruckig driver read every case");
    assert!(out.status.success(), "the Ruckig driver failed");
    String::from_utf8(out.stdout)
        .unwrap()
        .lines()
        .map(|l| l.trim().parse().ok())
        .collect()
}

/// A reproducible uniform generator (xorshift64*), so a failure names a case that reruns.
struct Rng(u64);

impl Rng {
    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        let u = (self.0.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 11) as f64 / (1u64 << 53) as f64;
        lo + (hi - lo) * u
    }
}

/// Random states within the limits: a start that needs no brake (Ruckig brakes otherwise
/// differently from paw), any target velocity and acceleration within the limits.
fn cases(n: usize, seed: u64, zero_accel: bool) -> Vec<[f64; 9]> {
    let mut r = Rng(seed);
    let mut out = Vec::new();
    while out.len() < n {
        let (vm, am, jm) = (
            r.uniform(0.2, 3.0),
            r.uniform(0.2, 3.0),
            r.uniform(0.2, 6.0),
        );
        let pick = |r: &mut Rng, lim: f64| {
            if zero_accel {
                0.0
            } else {
                r.uniform(-lim, lim)
            }
        };
        let (v0, vf) = (r.uniform(-vm, vm), r.uniform(-vm, vm));
        let (a0, af) = (pick(&mut r, am), pick(&mut r, am));
        let coast = v0 + a0 * a0.abs() / (2.0 * jm);
        let arrival = vf - af * af.abs() / (2.0 * jm);
        if coast.abs() > vm || arrival.abs() > vm {
            continue;
        }
        let (p0, pf) = (r.uniform(-4.0, 4.0), r.uniform(-4.0, 4.0));
        out.push([p0, v0, a0, pf, vf, af, vm, am, jm]);
    }
    out
}

/// paw's time-optimal duration for case `c` (p0 v0 a0 pf vf af vmax amax jmax).
fn duration(c: &[f64; 9]) -> Result<f64, paw_plan::PlanError> {
    let st = |q, qd, qdd| State {
        q,
        qd,
        qdd,
        jerk: 0.0,
    };
    let l = JerkLimits::new(c[6], c[7], c[8])?;
    SCurve::between(st(c[0], c[1], c[2]), st(c[3], c[4], c[5]), l).map(|p| p.end_time())
}

/// How many random cases a comparison takes: `default`, or `CASES=n` (a million of each
/// passed on 2026-12-22; before the quartic cases' roots were found without a scan, one in
/// 300 000 was missed).
fn count(default: usize) -> usize {
    std::env::var("CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

fn compare(cases: &[[f64; 9]]) {
    let want = reference(cases);
    assert_eq!(want.len(), cases.len(), "Ruckig answered every case");
    let mut bad = Vec::new();
    for (c, w) in cases.iter().zip(&want) {
        match (duration(c), w) {
            (Ok(t), Some(w)) if ((t - w) / w).abs() <= 1e-9 => {}
            (got, w) => bad.push(format!("{c:?}: paw {got:?}, Ruckig {w:?}")),
        }
    }
    assert!(
        bad.is_empty(),
        "{} of {} cases differ from Ruckig:\n{}",
        bad.len(),
        cases.len(),
        bad[..bad.len().min(20)].join("\n")
    );
}

#[test]
fn s_curves_between_moving_states_are_as_fast_as_ruckigs() {
    compare(&cases(count(2000), 0x5eed_0017, false));
}

/// A case the eight-part scan missed (one of 300 000): the peak held at the acceleration limit
/// and two roots of its quartic 0.07 apart between two samples, the one between them Ruckig's
/// 1.308 s profile (paw took 1.969 s).
#[test]
fn two_close_roots_of_a_held_peaks_equation_are_both_found() {
    compare(&[[
        -1.710003145161303,
        1.344044264579639,
        -1.0382850375375956,
        -1.0404525111548475,
        -0.19223252882950081,
        -0.739592384610621,
        1.798546262600145,
        1.3584057887858765,
        1.7370743999198288,
    ]]);
}

#[test]
fn s_curves_between_states_without_acceleration_are_as_fast_as_ruckigs() {
    compare(&cases(count(1000), 0x0017_5eed, true));
}

/// Random starts beyond the limits: a velocity above V, an acceleration above A, or one that
/// will carry the velocity above V before the jerk can take it back (what a feed override
/// cut, a lowered limit or a hand-over from another planner leaves); targets within them.
fn beyond_cases(n: usize, seed: u64) -> Vec<[f64; 9]> {
    let mut r = Rng(seed);
    let mut out = Vec::new();
    while out.len() < n {
        let (vm, am, jm) = (
            r.uniform(0.2, 3.0),
            r.uniform(0.2, 3.5),
            r.uniform(0.2, 6.0),
        );
        let (v0, a0) = (
            r.uniform(-2.0 * vm, 2.0 * vm),
            r.uniform(-1.5 * am, 1.5 * am),
        );
        let coast = v0 + a0 * a0.abs() / (2.0 * jm);
        if v0.abs() <= vm && a0.abs() <= am && coast.abs() <= vm {
            continue; // within the limits: the other tests' cases
        }
        let (vf, af) = (r.uniform(-vm, vm), r.uniform(-am, am));
        if (vf - af * af.abs() / (2.0 * jm)).abs() > vm {
            continue;
        }
        let (p0, pf) = (r.uniform(-5.0, 5.0), r.uniform(-5.0, 5.0));
        out.push([p0, v0, a0, pf, vf, af, vm, am, jm]);
    }
    out
}

#[test]
fn from_states_beyond_the_limits_s_curves_are_never_slower_than_ruckigs() {
    let cases = beyond_cases(1000, 0xb00c_0033);
    let want = reference(&cases);
    let (mut slower, mut faster, mut equal) = (Vec::new(), 0, 0);
    for (c, w) in cases.iter().zip(&want) {
        match (duration(c), w) {
            (Ok(t), Some(w)) if t <= w * (1.0 + 1e-9) => {
                if t < w * (1.0 - 1e-9) {
                    faster += 1
                } else {
                    equal += 1
                }
            }
            (got, w) => slower.push(format!("{c:?}: paw {got:?}, Ruckig {w:?}")),
        }
    }
    eprintln!("faster {faster}, equal {equal}, slower {}", slower.len());
    assert!(
        slower.is_empty(),
        "{} of {} slower than Ruckig:\n{}",
        slower.len(),
        cases.len(),
        slower[..slower.len().min(20)].join("\n")
    );
}
