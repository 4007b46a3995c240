//! The planner: turns a move into a [`Segment`] of exact fixed-point forward differences.
//!
//! Runs in the main loop (floats and division allowed), never in the interrupt. The continuous
//! profile comes from paw-plan ([`Trapezoid`] for linear moves, a cubic for joint segments); it
//! is quantised to whole ticks, and every axis' distance is made exact with a remainder that the
//! tick spreads Bresenham-style. So a move ends exactly on its target step on every axis.

#[allow(unused_imports)] // float methods come from here on targets whose core lacks them
use num_traits::Float;
use paw_hal::{StepTiming, AXES};
use paw_plan::{PlanError, Trapezoid};

use crate::segment::{Coef, Resume, Segment, FRAC, ONE, PHASES, SUB_SHIFT};

/// Why a move could not be planned.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub enum MotionError {
    /// The profile was infeasible or its inputs invalid.
    Plan(PlanError),
    /// The move would take longer than the tick counter allows (2³¹ ticks).
    TooLong,
    /// A joint segment would step an axis faster than the engine's maximum.
    TooFast {
        /// The axis.
        axis: usize,
    },
    /// A target beyond the step counter's range (±2³⁰ steps).
    OutOfRange,
}

impl From<PlanError> for MotionError {
    fn from(e: PlanError) -> Self {
        Self::Plan(e)
    }
}

impl core::fmt::Display for MotionError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Self::Plan(e) => write!(f, "{e}"),
            Self::TooLong => f.write_str("move too long for the tick counter"),
            Self::TooFast { axis } => {
                write!(f, "axis {axis} would step faster than the engine's maximum")
            }
            Self::OutOfRange => f.write_str("target beyond the step counter's range"),
        }
    }
}

/// Tick rate and driver timing the planner plans for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct EngineConfig {
    /// Real-time (step) interrupt rate, Hz; the profile advances at
    /// [`EngineConfig::profile_hz`], and a segment's ticks are profile ticks.
    pub tick_hz: u32,
    /// Each axis' driver pulse and direction-setup times, in step ticks.
    pub timing: [StepTiming; AXES],
}

impl EngineConfig {
    /// The same timing on every axis.
    pub fn uniform(tick_hz: u32, timing: StepTiming) -> Self {
        Self {
            tick_hz,
            timing: [timing; AXES],
        }
    }

    /// The profile's rate: the planner's ticks per second ([`crate::SUBTICKS`] step ticks each).
    pub fn profile_hz(&self) -> u32 {
        self.tick_hz >> SUB_SHIFT
    }

    /// Axis `k`'s maximum step rate in fixed point, steps per profile tick: one step per
    /// pulse period (pulse high and as long low, or one level of a dual-edge driver).
    pub fn max_increment(&self, k: usize) -> i64 {
        (ONE << SUB_SHIFT) / i64::from(self.timing[k % AXES].period_ticks())
    }

    /// Axis `k`'s maximum in steps per second.
    pub fn max_step_rate(&self, k: usize) -> f64 {
        self.timing[k % AXES].max_rate_hz(self.tick_hz)
    }

    /// Each axis' maximum, steps per second.
    pub fn max_step_rates(&self) -> [f64; AXES] {
        core::array::from_fn(|k| self.max_step_rate(k))
    }
}

/// A coordinated linear move in the planner's terms.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinearMove {
    /// Command index.
    pub index: u32,
    /// Exact target step per axis.
    pub target: [i32; AXES],
    /// Resume data: speeds (mm/s, mm/s²) and each axis' path length per step.
    pub limits: Resume,
    /// Entry speed along the path, mm/s.
    pub v_entry: f32,
}

/// Fractional bits dropped before a distance becomes a float: i64 holds it then (a distance is
/// below 2⁶³ · 2⁻³²… steps), and the float conversion is a cheap 64-bit one.
pub(crate) const COARSE: u32 = 16;
const COARSE_ONE: i64 = 1 << (FRAC - COARSE);

/// A fixed-point distance (2⁻³² steps) in units of 2⁻¹⁶ steps.
pub(crate) fn coarse(d: i128) -> i64 {
    (d >> COARSE) as i64
}

fn ticks_of(t: f64, hz: u32) -> Result<u32, MotionError> {
    whole_ticks((t * f64::from(hz)).ceil())
}

/// A whole number of ticks as the tick counter takes it (below 2³¹), or `TooLong`.
pub(crate) fn whole_ticks(n: f64) -> Result<u32, MotionError> {
    if n.is_finite() && (0.0..2_147_483_648.0).contains(&n) {
        Ok(n as u32)
    } else {
        Err(MotionError::TooLong)
    }
}

/// The path speed (mm/s) of the engine's increments `v` (2⁻³² steps per tick) at `hz`, each
/// axis contributing `path_per_step[k]` mm per step (a linear move's path, as planned).
pub(crate) fn path_speed(v: &[i64; AXES], path_per_step: &[f32; AXES], hz: f32) -> f32 {
    (0..AXES)
        .map(|k| (v[k] as f32 / ONE as f32 * hz * path_per_step[k]).powi(2))
        .sum::<f32>()
        .sqrt()
}

/// Exact distance the forward differences travel in `n` ticks (without the remainder `rem`,
/// with the jerk's).
fn travelled(c: &Coef, n: u32) -> i128 {
    c.differences(n, n)
}

/// Sets `c.v` and `c.rem` so that `n` ticks travel exactly `distance`.
pub(crate) fn make_exact(c: &mut Coef, n: u32, distance: i128) -> Result<(), MotionError> {
    let r = distance - travelled(c, n);
    // One division, in 64 bits when the residual fits (it nearly always does): 128-bit
    // division is a long software routine on a Cortex-M.
    let (q, rem) = match i64::try_from(r) {
        Ok(r64) => {
            let q = r64.div_euclid(i64::from(n));
            (i128::from(q), i128::from(r64 - q * i64::from(n)))
        }
        Err(_) => {
            let q = r.div_euclid(i128::from(n));
            (q, r - q * i128::from(n))
        }
    };
    c.v = i64::try_from(i128::from(c.v) + q).map_err(|_| MotionError::OutOfRange)?;
    c.rem = u32::try_from(rem).map_err(|_| MotionError::OutOfRange)?;
    Ok(())
}

/// Largest |increment| a phase produces (its ends, and the turning point of a cubic's): the
/// jerk's remainder counted as its share of a unit per tick, and the unit its spreading
/// rounds `a` by at most as a unit of increment per tick more.
fn peak_increment(c: &Coef, n: u32) -> i64 {
    let share = if n == 0 {
        0.0
    } else {
        c.jrem as f32 / n as f32
    };
    let at = |k: f32| {
        let (v, a, j) = (c.v as f32, c.a as f32, c.j as f32 + share);
        (v + a * k + j * k * (k - 1.0) / 2.0).abs()
            + if c.rem > 0 { 1.0 } else { 0.0 }
            + if c.jrem > 0 { k } else { 0.0 }
    };
    let last = n.saturating_sub(1) as f32;
    let mut peak = at(0.0).max(at(last));
    if c.j != 0 || c.jrem != 0 {
        let k = 0.5 - c.a as f32 / (c.j as f32 + share);
        if k > 0.0 && k < last {
            peak = peak.max(at(k));
        }
    }
    peak as i64
}

/// Plans a linear move from the exact fixed-point position `start` (2⁻³² steps). The
/// segment's `resume.v_exit` is the exit speed actually planned (mm/s), which the next move's
/// entry must not exceed.
pub fn plan_linear(
    cfg: &EngineConfig,
    start: [i64; AXES],
    mv: &LinearMove,
) -> Result<Segment, MotionError> {
    // The profile in f32 (the Cortex-M4's FPU; f64 is a software routine there); positions stay
    // exact integers, and only the split of the distance between phases rounds.
    let hz = cfg.profile_hz() as f32;
    let mut delta = [0i128; AXES];
    let mut steps = [0.0f32; AXES];
    let mut dist2 = 0.0f32;
    for k in 0..AXES {
        if i64::from(mv.target[k]).abs() > paw_hal::MAX_STEPS {
            return Err(MotionError::OutOfRange);
        }
        delta[k] = (i128::from(mv.target[k]) << FRAC) - i128::from(start[k]);
        steps[k] = coarse(delta[k]) as f32 / COARSE_ONE as f32;
        let d = steps[k] * mv.limits.path_per_step[k];
        dist2 += d * d;
    }
    let dist = dist2.sqrt();
    let mut seg = Segment {
        index: mv.index,
        ticks: [0; PHASES],
        coef: [[Coef::default(); AXES]; PHASES],
        target: mv.target,
        resume: mv.limits,
        microstep: None,
        tool: None,
        timing: None,
        laser: None,
        watch: None,
    };
    if delta.iter().all(|&d| d == 0) {
        return Ok(seg);
    }
    // Axis steps per path unit; a move with no path length (all path_per_step zero on the
    // moving axes) is planned as if one step were one unit.
    let rho: [f32; AXES] = core::array::from_fn(|k| {
        if dist > 0.0 {
            steps[k] / dist
        } else {
            steps[k]
        }
    });
    let dist = if dist > 0.0 { dist } else { 1.0 };
    let fastest = rho.iter().fold(0.0f32, |m, r| m.max(r.abs()));
    // Cap the path speed so no axis exceeds its driver's rate (a hundred-thousandth of margin).
    let v_cap = (0..AXES)
        .filter(|&k| rho[k] != 0.0)
        .map(|k| cfg.max_step_rate(k) as f32 / rho[k].abs())
        .fold(f32::INFINITY, f32::min)
        * (1.0 - 1e-5);
    // The entry is the speed the move before leaves at: never cut (a speed jump). A jerk-limited
    // move whose limit fell below it since (a lower feed override) cruises at the entry speed
    // and slows within its own length for the exit the lookahead gave it; a trapezoid slows to
    // its new limit at the acceleration limit first (`slowing`).
    let vmax = mv.limits.v_max.max(mv.v_entry).min(v_cap);
    let ve = mv.v_entry.min(vmax);
    let vx = mv.limits.v_exit.min(vmax);
    let accel = mv.limits.accel;
    if mv.limits.jerk == 0.0 && ve > mv.limits.v_max.min(v_cap) {
        let vc = mv.limits.v_max.min(v_cap);
        let profile = slowing(dist, (ve, vc, mv.limits.v_exit), accel, hz)?;
        fill_three(cfg, &mut seg, &delta, &rho, profile)?;
        check_speed(cfg, &mut seg)?;
        return Ok(seg);
    }
    if mv.limits.jerk > 0.0 {
        let along = crate::jerk::Along {
            dist,
            v_entry: mv.v_entry,
            v_cap,
            fastest,
        };
        crate::jerk::plan_jerk(cfg, &mut seg, (&delta, &rho), along)?;
        check_speed(cfg, &mut seg)?;
        return Ok(seg);
    }
    // An exit speed the distance cannot reach (from this entry speed) is moved to the nearest
    // one it can, with a margin for f32 rounding; the lookahead normally never asks for one.
    let reach = 2.0 * accel * dist * (1.0 - 1e-5);
    let vx = if vx * vx > ve * ve + reach {
        (ve * ve + reach).sqrt()
    } else if ve * ve > vx * vx + reach {
        (ve * ve - reach).sqrt()
    } else {
        vx
    };
    let trap = Trapezoid::new(dist, ve, vx.min(vmax), vmax, accel)?;
    let [t1, _, t3] = trap.phase_times();
    let speeds = (ve, trap.peak_velocity(), trap.exit_velocity());
    fill_three(
        cfg,
        &mut seg,
        &delta,
        &rho,
        three(dist, speeds, (t1, t3), hz),
    )?;
    check_speed(cfg, &mut seg)?;
    Ok(seg)
}

/// A three-phase profile of constant accelerations: each phase's duration (s), its speeds at
/// both ends (mm/s) and the fraction of the distance done at its end.
#[derive(Debug, Clone, Copy)]
struct Three {
    times: [f32; 3],
    speeds: [(f32, f32); 3],
    bound: [f64; 3],
}

/// The profile of a trapezoid entered above its limit (a lower feed override met it moving):
/// down from `ve` to `vc` at `accel`, a cruise at `vc`, down to `vx` (at most `vc`) at the end.
/// Slowing from `ve` to `vx` takes `(ve² − vx²)/2a` whatever `vc` is, so the cruise always
/// fits once `vx` is one the distance can slow to (the nearest is taken, as for any exit).
fn slowing(
    dist: f32,
    (ve, vc, vx): (f32, f32, f32),
    accel: f32,
    hz: f32,
) -> Result<Three, MotionError> {
    if !(accel > 0.0) || !(vc > 0.0) || !(dist > 0.0) {
        return Err(MotionError::OutOfRange);
    }
    let reach = 2.0 * accel * dist * (1.0 - 1e-5);
    let mut vx = vx.min(vc).max(0.0);
    if ve * ve - vx * vx > reach {
        vx = (ve * ve - reach).sqrt();
    }
    let vc = vc.max(vx);
    let ramps = ((ve - vc) / accel, (vc - vx) / accel);
    Ok(three(dist, (ve, vc, vx), ramps, hz))
}

/// Three phases over `dist`: `ve` to `vp` in `t1`, a cruise at `vp`, `vp` to `vx` in `t3`. The
/// ramps are whole profile ticks (rounded up: never steeper than planned) and the distance
/// fractions are what they run at those lengths; the cruise takes the rest. So the increments
/// sum to each phase's distance as planned, and no ramp starts with a jump in speed (the
/// rounding of a ramp to whole ticks, spread as a constant over it, would be one).
fn three(dist: f32, (ve, vp, vx): (f32, f32, f32), (t1, t3): (f32, f32), hz: f32) -> Three {
    let whole = |t: f32| (t.max(0.0) * hz).ceil();
    let (n1, n3) = (whole(t1), whole(t3));
    let d1 = (ve + vp) / 2.0 * n1 / hz;
    let d3 = (vp + vx) / 2.0 * n3 / hz;
    let d2 = (dist - d1 - d3).max(0.0);
    let b1 = f64::from(d1 / dist).clamp(0.0, 1.0);
    let b2 = f64::from((d1 + d2) / dist).clamp(b1, 1.0);
    // A time a quarter tick short of the whole ticks: `ticks_of` rounds it up to exactly them
    // (n / hz itself may round to n + 1 in f32).
    let short = |n: f32| ((n - 0.25) / hz).max(0.0);
    let cruise = if vp > 0.0 { d2 / vp } else { 0.0 };
    Three {
        times: [short(n1), cruise, short(n3)],
        speeds: [(ve, vp), (vp, vp), (vp, vx)],
        bound: [b1, b2, 1.0],
    }
}

/// Fills `seg`'s first three phases with `p`, each axis' sum exact; its exit speed is `p`'s.
fn fill_three(
    cfg: &EngineConfig,
    seg: &mut Segment,
    delta: &[i128; AXES],
    rho: &[f32; AXES],
    p: Three,
) -> Result<(), MotionError> {
    let hz = cfg.profile_hz() as f32;
    for (i, t) in p.times.iter().enumerate() {
        seg.ticks[i] = ticks_of(f64::from(*t), cfg.profile_hz())?;
    }
    if seg.ticks.iter().all(|&t| t == 0) {
        seg.ticks[1] = 1;
    }
    let last = (0..PHASES).rev().find(|&i| seg.ticks[i] > 0).unwrap_or(1);
    // An axis that does not move keeps its zero coefficients (what the sums below give it).
    for k in (0..AXES).filter(|&k| delta[k] != 0) {
        let mut done: i128 = 0;
        for i in 0..3 {
            let n = seg.ticks[i];
            if n == 0 {
                continue;
            }
            let end = if i == last {
                delta[k]
            } else {
                i128::from((coarse(delta[k]) as f64 * p.bound[i]) as i64) << COARSE
            };
            let to_fixed = |v: f32| v * rho[k] / hz * ONE as f32;
            let (u0, u1) = (to_fixed(p.speeds[i].0), to_fixed(p.speeds[i].1));
            let acc = (u1 - u0) / n as f32;
            let c = &mut seg.coef[i][k];
            c.a = acc as i64;
            c.v = (u0 + acc / 2.0) as i64;
            make_exact(c, n, end - done)?;
            done = end;
        }
    }
    seg.resume.v_exit = p.speeds[2].1;
    Ok(())
}

/// Verifies no axis exceeds the engine's step rate; lengthening cannot be done after the fact,
/// so a violation (possible only through rounding at extreme inputs) is an error.
fn check_speed(cfg: &EngineConfig, seg: &mut Segment) -> Result<(), MotionError> {
    let max: [i64; AXES] = core::array::from_fn(|k| cfg.max_increment(k));
    for i in (0..PHASES).filter(|&i| seg.ticks[i] > 0) {
        for (k, &max) in max.iter().enumerate() {
            let c = &seg.coef[i][k];
            if *c != Coef::default() && peak_increment(c, seg.ticks[i]) > max {
                return Err(MotionError::TooFast { axis: k });
            }
        }
    }
    Ok(())
}

/// Plans a joint-space cubic per axis from `start` (position, 2⁻³² steps) and `start_velocity`
/// (2⁻³² steps per tick) to `target` steps with `end_velocity` steps/s, over `duration_s`.
pub fn plan_cubic(
    cfg: &EngineConfig,
    index: u32,
    start: [i64; AXES],
    start_velocity: [i64; AXES],
    target: [i32; AXES],
    end_velocity: [f32; AXES],
    duration_s: f32,
) -> Result<Segment, MotionError> {
    let n = ticks_of(f64::from(duration_s), cfg.profile_hz())?;
    if n == 0 || duration_s.is_nan() || duration_s <= 0.0 {
        return Err(PlanError::NotPositive {
            what: "duration",
            value: f64::from(duration_s),
        }
        .into());
    }
    // Seven phases, each its own cubic through the exact curve's points: the jerk's fixed
    // point (2⁻³² steps per tick³) cannot hold a slow cubic's (a 2 s, 160-step move's is 0.07
    // of a unit), and what it drops the phase makes up linearly — a deviation that grows with
    // the phase's length cubed, 343 times smaller in a seventh.
    let parts = (PHASES as u32).min(n);
    let ticks: [u32; PHASES] = core::array::from_fn(|p| {
        let p = p as u32;
        if p < parts {
            n / parts + u32::from(p < n % parts)
        } else {
            0
        }
    });
    let mut seg = Segment {
        index,
        ticks,
        coef: [[Coef::default(); AXES]; PHASES],
        target,
        resume: Resume::default(),
        microstep: None,
        tool: None,
        timing: None,
        laser: None,
        watch: None,
    };
    let h = f64::from(n);
    for k in 0..AXES {
        if i64::from(target[k]).abs() > paw_hal::MAX_STEPS || !end_velocity[k].is_finite() {
            return Err(MotionError::OutOfRange);
        }
        let d = (i128::from(target[k]) << FRAC) - i128::from(start[k]);
        let df = d as f64;
        let v0 = start_velocity[k] as f64;
        let v1 = f64::from(end_velocity[k]) / f64::from(cfg.profile_hz()) * ONE as f64;
        // X(τ) = v0 τ + c2 τ² + c3 τ³ on τ ∈ [0, h] ticks (a paw-plan cubic in tick units).
        let c2 = (3.0 * df / h - 2.0 * v0 - v1) / h;
        let c3 = (v0 + v1 - 2.0 * df / h) / (h * h);
        let at = |t: f64| v0 * t + c2 * t * t + c3 * t * t * t;
        let (mut t0, mut from) = (0u32, 0i128);
        for p in 0..parts as usize {
            let m = seg.ticks[p];
            let t1 = t0 + m;
            // The phase's own cubic in its ticks u: X(t0 + u) − X(t0) = V u + C2 u² + c3 u³.
            let t = f64::from(t0);
            let vv = v0 + 2.0 * c2 * t + 3.0 * c3 * t * t;
            let cc2 = c2 + 3.0 * c3 * t;
            let to = if t1 == n {
                d
            } else {
                at(f64::from(t1)).round() as i128
            };
            let c = &mut seg.coef[p][k];
            c.v = (vv + cc2 + c3).round() as i64;
            c.a = (2.0 * cc2 + 6.0 * c3).round() as i64;
            c.j = (6.0 * c3).round() as i64;
            make_exact(c, m, to - from)?;
            (t0, from) = (t1, to);
        }
    }
    check_speed(cfg, &mut seg)?;
    Ok(seg)
}

/// Plans a feed hold: every axis' current increment `velocity` (from `Engine::velocity`) falls
/// linearly to zero, so the tool stops on its path, decelerating at the interrupted segment's
/// path acceleration (1000 mm/s² for segments without one, such as joint cubics).
///
/// With a jerk limit on the path the stop is the fastest jerk-limited one from the current
/// speed and `acceleration` (each axis' increment change per tick, from
/// `Engine::acceleration`), so the hold does not jump the acceleration either.
pub fn plan_stop(
    cfg: &EngineConfig,
    velocity: [i64; AXES],
    acceleration: [i64; AXES],
    current: &Segment,
) -> Segment {
    if let Some(seg) = crate::jerk::scurve_stop(cfg, velocity, acceleration, current) {
        return seg;
    }
    let hz = cfg.profile_hz() as f32;
    let speed = path_speed(&velocity, &current.resume.path_per_step, hz);
    let accel = if current.resume.accel > 0.0 {
        current.resume.accel
    } else {
        1000.0
    };
    let n = ((speed / accel * hz).ceil() as u32).max(1);
    let mut seg = Segment::marker(current.index, current.target);
    seg.ticks = [0, n, 0, 0, 0, 0, 0];
    for (c, &vk) in seg.coef[1].iter_mut().zip(&velocity) {
        *c = Coef {
            v: vk,
            a: -vk / i64::from(n),
            j: 0,
            rem: 0,
            jrem: 0,
        };
    }
    seg.resume = current.resume;
    seg
}

/// The reference move of the engine's measurements (criterion bench, callgrind example, the
/// firmware's instruction count): all four axes moving — 800 000 / 600 000 / 200 000 / 100 000
/// steps at up to 150 mm/s and 3000 mm/s², 80 steps/mm on X and Y, 400 on Z, E not in the path.
pub fn reference_move(cfg: &EngineConfig) -> Result<Segment, MotionError> {
    let pps = [0.0125, 0.0125, 0.0025, 0.0];
    from_rest(
        cfg,
        [800_000, 600_000, 200_000, 100_000],
        150.0,
        3000.0,
        pps,
    )
}

/// The full-rate reference move: `target` (steps; `[400_000; AXES]`: all four axes at once) at
/// 400 steps/mm (X, Y, Z in the path, E alongside), planned above the cap so every moving axis
/// cruises at its driver's maximum (100 000 steps/s with one-tick pulses at 200 kHz). The
/// firmware's instruction count measures the step interrupt on it.
pub fn reference_full_rate_move(
    cfg: &EngineConfig,
    target: [i32; AXES],
) -> Result<Segment, MotionError> {
    from_rest(
        cfg,
        target,
        10_000.0,
        50_000.0,
        [0.0025, 0.0025, 0.0025, 0.0],
    )
}

/// A linear trapezoid move from step 0 to `target`, at rest at both ends.
fn from_rest(
    cfg: &EngineConfig,
    target: [i32; AXES],
    v_max: f32,
    accel: f32,
    path_per_step: [f32; AXES],
) -> Result<Segment, MotionError> {
    let limits = Resume {
        v_max,
        accel,
        jerk: 0.0,
        v_exit: 0.0,
        path_per_step,
    };
    let mv = LinearMove {
        index: 0,
        target,
        limits,
        v_entry: 0.0,
    };
    plan_linear(cfg, [0; AXES], &mv)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_distance_travelled_equals_the_sums_of_the_forward_differences_for_every_length() {
        let naive = |c: &Coef, n: u32| {
            let n = i128::from(n);
            i128::from(c.v) * n
                + i128::from(c.a) * (n * (n - 1) / 2)
                + i128::from(c.j) * (n * (n - 1) * (n - 2) / 6)
        };
        let c = Coef {
            v: -123_456_789_012,
            a: 987_654_321,
            j: -3_210_987,
            rem: 0,
            jrem: 0,
        };
        let mut x = 0x9e37_79b9_7f4a_7c15u64;
        let lengths = (0..=10)
            .chain([u32::MAX, u32::MAX - 1, 1 << 31])
            .chain((0..10_000).map(|_| {
                x ^= x << 13;
                x ^= x >> 7;
                x ^= x << 17;
                (x >> 32) as u32 >> (x % 32)
            }));
        for n in lengths {
            assert_eq!(travelled(&c, n), naive(&c, n), "n = {n}");
        }
    }
}
