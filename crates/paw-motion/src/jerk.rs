//! Jerk-limited moves and holds: a paw-plan S-curve along the path, quantised to whole ticks
//! and turned into each axis' cubic forward differences (`a += j` every tick).
//!
//! Phase boundaries are rounded to the nearest tick; each phase starts from the continuous
//! profile's state at its rounded start, with its own jerk, so the acceleration the engine
//! runs differs from the continuous one at a boundary by at most the jerk times half a tick.
//! The jerk is a whole number of units (2⁻³² steps per tick³) and a remainder the interrupt
//! spreads over the phase (`Coef::jrem`): the acceleration stays within about a unit of the
//! continuous one and the speed within about n units at a phase's ends (n its ticks) —
//! where a whole-unit jerk alone (δj ≤ ½) was off by δj·n²/12, 0.74 mm/s at 10³ mm/s³ over
//! 15 600 ticks. A jerk-limited move's speed cap leaves room for it. Every phase's distance is
//! made exact as in a trapezoid, the remainder's sum included (`Coef::distance`).

#[allow(unused_imports)] // float methods come from here on targets whose core lacks them
use num_traits::Float;
use paw_hal::AXES;
use paw_plan::{JerkLimits, PlanError, SCurve, State};

use crate::planner::{make_exact, path_speed, whole_ticks, EngineConfig, MotionError};
use crate::segment::{Coef, Segment, ONE, PHASES};

/// Forward differences of a cubic with increment `v`, its change `a` and that change's change
/// `jt` per tick (2⁻³² steps) over `ticks`: `v + a/2 + jt/6`, `a + jt`, `jt` — the jerk as a
/// whole unit and a remainder `jrem` of `ticks`, which the interrupt spreads over the phase
/// (`a` gains one unit `jrem` times, evenly): the acceleration stays within a unit of the
/// continuous one and the speed within about `ticks` units, however low the jerk (the
/// distance is the caller's, by `make_exact`).
fn cubic(v: f32, a: f32, jt: f32, ticks: u32) -> Coef {
    let whole = jt.floor();
    let share = ((jt - whole) * ticks as f32).round();
    let (whole, jrem) = if share >= ticks as f32 {
        (whole + 1.0, 0)
    } else {
        (whole, share.max(0.0) as u32)
    };
    Coef {
        v: (v + a / 2.0 + jt / 6.0).round() as i64,
        a: (a + jt).round() as i64,
        j: whole as i64,
        rem: 0,
        jrem,
    }
}

/// The tick nearest time `t` (s).
fn nearest(t: f32, hz: u32) -> Result<u32, MotionError> {
    whole_ticks((f64::from(t) * f64::from(hz)).round())
}

/// One phase of a profile on the tick grid: start and end tick, jerk, and which phase of the
/// profile it is.
type Timed = (u32, u32, f32, usize);

/// The phases of `p` that take time, their boundaries rounded to the nearest tick (at most
/// [`PHASES`]: a segment holds no more); how many there are.
fn on_ticks(p: &SCurve<f32>, hz: u32) -> Result<([Timed; PHASES], usize), MotionError> {
    let (bounds, jerks) = (p.boundaries(), p.jerks());
    let mut phases = [(0u32, 0u32, 0.0f32, 0usize); PHASES];
    let mut n = 0;
    for k in 0..jerks.len() {
        let (t0, t1) = (bounds[k], bounds[k + 1]);
        if t1 > t0 {
            if n == PHASES {
                return Err(PlanError::NoProfile.into());
            }
            phases[n] = (nearest(t0, hz)?, nearest(t1, hz)?, jerks[k], k);
            n += 1;
        }
    }
    Ok((phases, n))
}

/// The profile's state at tick `tick` on phase `ph`'s own polynomial (so a cruise whose
/// rounded start falls in the ramp before it still cruises at its speed).
fn state_at(p: &SCurve<f32>, ph: usize, tick: u32, hz: f32) -> State<f32> {
    p.in_phase(ph, tick as f32 / hz - p.boundaries()[ph])
}

/// A jerk-limited linear move's path, for [`plan_jerk`].
pub(crate) struct Along {
    /// Its length (mm).
    pub dist: f32,
    /// The speed it is entered at (mm/s).
    pub v_entry: f32,
    /// The path speed no axis' driver rate allows beyond (mm/s).
    pub v_cap: f32,
    /// The most steps per mm of any axis.
    pub fastest: f32,
}

/// Plans `seg` (its `resume` the move's limits, its target set) as the S-curve along `path`.
/// Entered above its limit — a lower feed override that met the move running — it slows to
/// the limit at the acceleration and jerk limits where the move has room for that and the
/// slowing to its exit; else it cruises at the entry speed and slows within its own length for
/// the exit the lookahead gave it (never a speed jump).
pub(crate) fn plan_jerk(
    cfg: &EngineConfig,
    seg: &mut Segment,
    (delta, rho): (&[i128; AXES], &[f32; AXES]),
    path: Along,
) -> Result<(), MotionError> {
    let limit = seg.resume.v_max.min(path.v_cap);
    // (An entry an f32 rounding above the limit is the lookahead's own speed, not an override.)
    if path.v_entry > limit * (1.0 + 1e-4) {
        let fresh = *seg;
        if fill_along(cfg, seg, (delta, rho), &path, limit, (path.v_entry, true)).is_ok() {
            return Ok(());
        }
        *seg = fresh;
    }
    let vmax = limit.max(path.v_entry.min(path.v_cap));
    fill_along(
        cfg,
        seg,
        (delta, rho),
        &path,
        vmax,
        (path.v_entry.min(vmax), false),
    )
}

/// [`plan_jerk`] at the path speed limit `vmax` from the entry speed `ve`, which slows to the
/// limit where `slow` (else it is held to it): the exit moved to one the move reaches, the
/// limit kept below the drivers' cap by the spread jerk remainder's error.
fn fill_along(
    cfg: &EngineConfig,
    seg: &mut Segment,
    (delta, rho): (&[i128; AXES], &[f32; AXES]),
    path: &Along,
    vmax: f32,
    (ve, slow): (f32, bool),
) -> Result<(), MotionError> {
    let hz = cfg.profile_hz() as f32;
    let (accel, jerk) = (seg.resume.accel, seg.resume.jerk);
    let vx = seg.resume.v_exit.min(vmax);
    // The S-curve's own reach, with a margin for f32 rounding.
    let room = path.dist * (1.0 - 1e-5);
    let up = paw_plan::reach(ve, room, accel, jerk);
    let vx = if vx > up {
        up
    } else if paw_plan::reach(vx, room, accel, jerk) < ve {
        // The lowest exit `ve` can slow to within the move: reach(v) = ve, by bisection.
        let (mut lo, mut hi) = (vx, ve);
        for _ in 0..40 {
            let mid = (lo + hi) / 2.0;
            if paw_plan::reach(mid, room, accel, jerk) < ve {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        hi
    } else {
        vx
    };
    // Room below the engine's rate for the spread jerk remainder's speed error (a unit of
    // acceleration at most, so about n units of speed over the longest jerk phase's n ticks;
    // see the module's doc), in mm/s, and a thousandth for the f32 phase boundaries'
    // rounding spread over a short phase.
    let n = (accel / jerk).min((vmax / jerk).sqrt()) * hz;
    let room_units = 2.0 * n + 8.0;
    let vmax = vmax.min(
        (path.v_cap * (1.0 - 1e-3) - room_units / ONE as f32 * hz / path.fastest.max(1e-9))
            .max(path.v_cap / 2.0),
    );
    let limits = JerkLimits::new(vmax, accel, jerk)?;
    let ve = if slow { ve } else { ve.min(vmax) };
    fill_scurve(cfg, seg, delta, rho, path.dist, (ve, vx), limits)?;
    seg.resume.v_exit = vx;
    Ok(())
}

/// Fills `seg`'s phases with the S-curve from `ve` to `vx` (mm/s, acceleration zero at both
/// ends; `ve` may be above the limit, see [`SCurve::along`]) over `dist` mm within `limits`; axis `k` moves `rho[k]` steps per mm and ends
/// `delta[k]` (2⁻³² steps) from where it starts.
fn fill_scurve(
    cfg: &EngineConfig,
    seg: &mut Segment,
    delta: &[i128; AXES],
    rho: &[f32; AXES],
    dist: f32,
    (ve, vx): (f32, f32),
    limits: JerkLimits<f32>,
) -> Result<(), MotionError> {
    // The path profile (time-optimal between two speeds, no case enumeration: cheap).
    let p = SCurve::along(dist, ve, vx, limits)?;
    let hz = cfg.profile_hz() as f32;
    let (mut phases, mut n) = on_ticks(&p, cfg.profile_hz())?;
    for (i, &(a, b, _, _)) in phases[..n].iter().enumerate() {
        seg.ticks[i] = b - a;
    }
    if seg.ticks.iter().all(|&t| t == 0) {
        seg.ticks[0] = 1;
        phases[0] = (0, 1, 0.0, p.jerks().len() - 1);
        n = n.max(1);
    }
    let last = (0..n).rev().find(|&i| seg.ticks[i] > 0).unwrap_or(0);
    // An axis that does not move keeps its zero coefficients (what the sums below give it).
    for k in (0..AXES).filter(|&k| delta[k] != 0) {
        let mut done: i128 = 0;
        for (i, &(start, end_tick, j, ph)) in phases[..n].iter().enumerate() {
            let ticks = seg.ticks[i];
            if ticks == 0 {
                continue;
            }
            let s = state_at(&p, ph, start, hz);
            let end = if i == last {
                delta[k]
            } else {
                let frac = f64::from(state_at(&p, ph, end_tick, hz).q / dist);
                i128::from((crate::planner::coarse(delta[k]) as f64 * frac) as i64)
                    << crate::planner::COARSE
            };
            // Steps per tick (and its derivatives) in fixed point, then forward differences.
            let scale = rho[k] * ONE as f32;
            let (v, a, jt) = (
                s.qd * scale / hz,
                s.qdd * scale / (hz * hz),
                j * scale / (hz * hz * hz),
            );
            let c = &mut seg.coef[i][k];
            *c = cubic(v, a, jt, ticks);
            make_exact(c, ticks, end - done)?;
            done = end;
        }
    }
    Ok(())
}

/// The path speed (mm/s) and the acceleration along the motion (mm/s², zero at rest) of the
/// engine's increments `velocity` and their change `acceleration` (2⁻³² steps per tick, per
/// tick²), `path_per_step` mm per step of each axis, `hz` profile ticks per second.
pub(crate) fn path_motion(
    velocity: [i64; AXES],
    acceleration: [i64; AXES],
    path_per_step: &[f32; AXES],
    hz: f32,
) -> (f32, f32) {
    let speed = path_speed(&velocity, path_per_step, hz);
    if !(speed > 0.0) {
        return (0.0, 0.0);
    }
    let mm = |x: i64, k: usize, per: f32| x as f32 / ONE as f32 * per * path_per_step[k];
    let along: f32 = (0..AXES)
        .map(|k| mm(velocity[k], k, hz) * mm(acceleration[k], k, hz * hz))
        .sum::<f32>()
        / speed;
    (speed, along)
}

/// The fastest jerk-limited stop from the engine's increments `velocity` and their change
/// `acceleration` (2⁻³² steps per tick, per tick²) along the path of `current`: the path
/// speed and acceleration fall to zero under the segment's acceleration and jerk, each axis
/// keeping its share. `None` where the path has no jerk limit or the stop cannot be planned.
pub(crate) fn scurve_stop(
    cfg: &EngineConfig,
    velocity: [i64; AXES],
    acceleration: [i64; AXES],
    current: &Segment,
) -> Option<Segment> {
    let r = current.resume;
    if !(r.jerk > 0.0 && r.accel > 0.0) {
        return None;
    }
    let hz = cfg.profile_hz() as f32;
    let (speed, along) = path_motion(velocity, acceleration, &r.path_per_step, hz);
    if !(speed > 0.0) {
        return None;
    }
    let limits = JerkLimits::new(r.v_max.max(speed), r.accel, r.jerk).ok()?;
    let from = State {
        qd: speed,
        qdd: along,
        ..State::rest(0.0)
    };
    let p = SCurve::stop(from, limits).ok()?;
    let mut seg = Segment::marker(current.index, current.target);
    seg.resume = r;
    let (phases, n) = on_ticks(&p, cfg.profile_hz()).ok()?;
    let mut i = 0;
    for &(a, b, j, ph) in phases[..n].iter().filter(|ph| ph.1 > ph.0) {
        seg.ticks[i] = b - a;
        let s = state_at(&p, ph, a, hz);
        for (ax, c) in seg.coef[i].iter_mut().enumerate() {
            // Each axis' increment is its share of the path speed.
            let ratio = velocity[ax] as f32 / (speed / hz);
            let (v, acc, jt) = (
                s.qd / hz * ratio,
                s.qdd / (hz * hz) * ratio,
                j / (hz * hz * hz) * ratio,
            );
            *c = cubic(v, acc, jt, b - a);
        }
        i += 1;
    }
    (i > 0).then_some(seg)
}
