//! From a start beyond the limits, the brake back within them may end at any acceleration
//! from the hardest brake's to zero ([`SCurve::brake_ends`]); [`SCurve::between`] must find
//! the end that makes the whole profile fastest. Checked against brute force: a fine grid
//! over the brake's end acceleration, each profile planned by
//! [`SCurve::between_braking_to`], the best refined by golden section.

use paw_plan::{JerkLimits, SCurve, State, Trajectory};

fn st(q: f64, qd: f64, qdd: f64) -> State<f64> {
    State {
        q,
        qd,
        qdd,
        jerk: 0.0,
    }
}

/// A reproducible uniform generator (xorshift64*).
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

/// The duration of the profile whose brake ends at `a_end`, if it meets the target (to 1e-11
/// of the distance: where a case's root is about to vanish, its nearest approach misses the
/// target by about as much as it saves, and must not count as faster).
fn braking_to(from: State<f64>, to: State<f64>, l: JerkLimits<f64>, a_end: f64) -> Option<f64> {
    let p = SCurve::between_braking_to(from, to, l, a_end).ok()?;
    let end = p.end_time();
    let before = p.at(end * (1.0 - 1e-13));
    let scale = (to.q - from.q).abs() + l.velocity * l.velocity / l.accel;
    ((before.q - to.q).abs() <= 1e-11 * scale).then_some(end)
}

/// The brute-force optimum over the brake's end: 2 000 grid points, the best refined by 200
/// golden-section steps between its neighbours.
fn brute(from: State<f64>, to: State<f64>, l: JerkLimits<f64>, (lo, hi): (f64, f64)) -> f64 {
    const GRID: usize = 2000;
    let t = |a: f64| braking_to(from, to, l, a).unwrap_or(f64::INFINITY);
    let step = (hi - lo) / GRID as f64;
    let (mut best, mut at) = (f64::INFINITY, lo);
    for i in 0..=GRID {
        let a = if i == GRID { hi } else { lo + step * i as f64 };
        if t(a) < best {
            (best, at) = (t(a), a);
        }
    }
    let (mut a, mut b) = ((at - step).max(lo), (at + step).min(hi));
    let r = 0.618_033_988_749_894_8;
    for _ in 0..200 {
        let (c, d) = (b - (b - a) * r, a + (b - a) * r);
        best = best.min(t(c)).min(t(d));
        if t(c) < t(d) {
            b = d;
        } else {
            a = c;
        }
    }
    best
}

/// 400 random starts beyond the limits (`SEED=n` for another 400: twenty more seeds passed
/// when this was written).
#[test]
fn from_beyond_the_limits_the_brake_ends_where_the_whole_profile_is_fastest() {
    let mut r = Rng(std::env::var("SEED")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(0x0b0c_2026));
    let (mut n, mut inside_range) = (0, 0);
    while n < 400 {
        let (vm, am, jm) = (
            r.uniform(0.2, 3.0),
            r.uniform(0.2, 3.5),
            r.uniform(0.2, 6.0),
        );
        let from = st(
            r.uniform(-5.0, 5.0),
            r.uniform(-2.0 * vm, 2.0 * vm),
            r.uniform(-1.5 * am, 1.5 * am),
        );
        let l = JerkLimits::new(vm, am, jm).unwrap();
        let Some(ends) = SCurve::brake_ends(from, l) else {
            continue; // no velocity brake: nothing to choose
        };
        let (vf, af) = (r.uniform(-vm, vm), r.uniform(-am, am));
        if (vf - af * af.abs() / (2.0 * jm)).abs() > vm {
            continue;
        }
        let to = st(r.uniform(-5.0, 5.0), vf, af);
        n += 1;
        let got = SCurve::between(from, to, l).unwrap().end_time();
        let want = brute(from, to, l, ends);
        assert!(
            got <= want * (1.0 + 1e-9),
            "{from:?} → {to:?} under {l:?}: paw {got}, brute force {want}"
        );
        // The old brake (to the velocity limit at rest acceleration) is one of the family:
        // never faster than the best of it.
        let at_rest = braking_to(from, to, l, 0.0).unwrap_or(f64::INFINITY);
        assert!(got <= at_rest * (1.0 + 1e-12), "{got} vs {at_rest}");
        if got < at_rest * (1.0 - 1e-9) {
            inside_range += 1;
        }
    }
    // Most of the time the best brake is not the one to rest acceleration (else this test
    // would not tell the search from the old brake).
    assert!(
        inside_range > 50,
        "{inside_range} of {n} faster than the brake to rest"
    );
}

#[test]
fn the_issues_case_beyond_the_limits_no_longer_overshoots_the_target() {
    // Start moving away at −4.264 (beyond V = 2.962): Ruckig 0.19.4 takes 3.668 s; the brake
    // to (−V, 0) took 5.515 s and overshot the target to −2.973.
    let l = JerkLimits::new(2.962, 3.309, 2.174).unwrap();
    let (from, to) = (st(4.748, -4.264, 0.809), st(-2.840, -0.881, 0.0));
    let p = SCurve::between(from, to, l).unwrap();
    assert!(p.end_time() <= 3.668, "{}", p.end_time());
    let lowest = (0..=10_000)
        .map(|k| p.at(p.end_time() * f64::from(k) / 10_000.0).q)
        .fold(f64::INFINITY, f64::min);
    assert!(lowest >= -2.840 - 1e-9, "overshoots to {lowest}");
}
