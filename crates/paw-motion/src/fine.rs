//! The step schedule of one profile tick: which of its [`SUBTICKS`] step ticks each axis steps
//! in (and which way), and where a direction pin turns — worked out at the profile tick from the
//! interpolated position, so the step ticks between only replay it.
//!
//! Per axis the position is interpolated linearly towards the profile's exact position at the
//! next profile tick, in 24 fractional bits (a tick moves at most one step, and every profile
//! tick aims again from the exact 2⁻³² position, so the rounding never adds up). A step is due
//! where the interpolation crosses a half step; it is emitted in that tick unless the driver's
//! pulse period or direction set-up still runs, then in the first tick they allow.

use paw_hal::{StepTiming, AXES};

use crate::segment::{SUBTICKS, SUB_SHIFT};

/// Fractional bits of the interpolated position.
const BITS: u32 = 24;
/// One step, and half a step, in them.
const ONE: i32 = 1 << BITS;
const HALF: i32 = 1 << (BITS - 1);
/// Bits dropped from the engine's 2⁻³² positions.
const DROP: u32 = 32 - BITS;

/// One step tick of the schedule, a bit per axis in each nibble: bits 0–3 the axes that step,
/// 4–7 their direction (1 = positive), 8–11 the axes whose direction pin turns, 12–15 the way
/// it turns to.
pub(crate) type Slot = u16;

/// Bit of axis `k` in nibble `n` of a [`Slot`].
pub(crate) const fn bit(k: usize, n: u32) -> Slot {
    1 << (k as u32 + 4 * n)
}

/// One axis' interpolation and step timing.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Fine {
    /// Interpolated position − steps planned + half a step, 2⁻²⁴ steps: in `[0, ONE)` no step
    /// is due, at `ONE` or above one forward, below 0 one backward.
    frac: i32,
    /// The change of `frac` per step tick.
    rate: i32,
    /// The direction pin: +1 positive, −1 negative, 0 never driven (unknown after reset).
    way: i8,
    /// The first tick a step edge may come at (the pulse period, the direction set-up), in the
    /// engine's tick counter's low 32 bits (compared wrapping).
    free_at: u32,
    /// Ticks from one step to the next (a pulse high and as long low, or one level of a
    /// dual-edge driver), and the direction set-up.
    period: u8,
    setup: u8,
}

impl Fine {
    /// An axis at rest on a step, its direction unknown, for a driver of timing `t`.
    pub(crate) fn new(t: StepTiming) -> Self {
        let mut f = Self {
            frac: HALF,
            rate: 0,
            way: 0,
            free_at: 0,
            period: 1,
            setup: 1,
        };
        f.retime(t);
        f
    }

    /// A new driver timing.
    pub(crate) fn retime(&mut self, t: StepTiming) {
        self.period = t.period_ticks().min(255) as u8;
        self.setup = t.dir_setup_ticks.max(1);
    }

    /// The interpolated position (2⁻³² steps) of an axis that has emitted `steps`.
    pub(crate) fn position(&self, steps: i32) -> i64 {
        (i64::from(steps) << 32).wrapping_add(i64::from(self.frac - HALF) << DROP)
    }

    /// Heads for the exact position `x` over the next profile tick's step ticks.
    pub(crate) fn aim(&mut self, steps: i32, x: i64) {
        let d = x.wrapping_sub(self.position(steps)) >> (DROP + SUB_SHIFT);
        self.rate = d.clamp(-i64::from(ONE), i64::from(ONE)) as i32;
    }

    /// The `frac` of an axis standing at `x` having emitted `steps`.
    fn frac_at(steps: i32, x: i64) -> i32 {
        let d = x.wrapping_sub(i64::from(steps) << 32) >> DROP;
        (d.clamp(-i64::from(ONE), i64::from(ONE)) as i32) + HALF
    }

    /// Stands at `x` at once (the interpolation is within a few 2⁻²⁴ of it, or the position
    /// was set).
    pub(crate) fn stand(&mut self, steps: i32, x: i64) {
        self.frac = Self::frac_at(steps, x);
        self.rate = 0;
    }

    /// Whether it stands (no rate) at `x`.
    pub(crate) fn stands_at(&self, steps: i32, x: i64) -> bool {
        self.rate == 0 && self.frac == Self::frac_at(steps, x)
    }

    /// The direction pin's way, if it was ever driven.
    pub(crate) fn way(&self) -> Option<bool> {
        match self.way {
            0 => None,
            w => Some(w > 0),
        }
    }

    /// The direction pin turned at tick `now`: no step edge before the set-up has passed.
    pub(crate) fn turned(&mut self, positive: bool, now: u32) {
        self.way = if positive { 1 } else { -1 };
        let ready = now.wrapping_add(u32::from(self.setup));
        if ready.wrapping_sub(self.free_at) as i32 > 0 {
            self.free_at = ready;
        }
    }

    /// Brings a step period long past up to tick `now`, so the wrapping compare never ages out.
    fn refresh(&mut self, now: u32) {
        if (now.wrapping_sub(self.free_at) as i32) > 0 {
            self.free_at = now;
        }
    }

    /// Plans axis `k`'s steps and turns for the step ticks `start`, `start + 1`, … into
    /// `plan` (one slot per tick).
    pub(crate) fn plan(&mut self, k: usize, start: u32, plan: &mut [Slot; SUBTICKS as usize]) {
        self.refresh(start);
        if self.rate == 0 && self.frac >> BITS == 0 {
            return; // standing between two half steps: nothing in this profile tick
        }
        // In locals: the loop keeps them in registers.
        let (mut frac, rate, mut free_at, period) =
            (self.frac, self.rate, self.free_at, self.period);
        let mut now = start;
        for slot in plan.iter_mut() {
            frac = frac.wrapping_add(rate);
            let due = frac >> BITS;
            if due != 0 {
                let forward = due > 0;
                if self.way != if forward { 1 } else { -1 } {
                    self.free_at = free_at;
                    self.turned(forward, now);
                    free_at = self.free_at;
                    *slot |= bit(k, 2) | if forward { bit(k, 3) } else { 0 };
                } else if now.wrapping_sub(free_at) as i32 >= 0 {
                    frac = frac.wrapping_sub(if forward { ONE } else { -ONE });
                    free_at = now.wrapping_add(u32::from(period));
                    *slot |= bit(k, 0) | if forward { bit(k, 1) } else { 0 };
                }
            }
            now = now.wrapping_add(1);
        }
        (self.frac, self.free_at) = (frac, free_at);
    }

    /// `n` ticks at rest from tick `now` (a simulation skipping them).
    pub(crate) fn skip(&mut self, n: u64, now: u32) {
        let wait = (self.free_at.wrapping_sub(now) as i32).max(0);
        if u64::from(wait.unsigned_abs()) <= n {
            self.free_at = now.wrapping_add(n as u32);
        }
    }
}

/// The schedule of the axes for one profile tick.
pub(crate) fn plan_all(fine: &mut [Fine; AXES], start: u32) -> [Slot; SUBTICKS as usize] {
    let mut plan = [0; SUBTICKS as usize];
    for (k, f) in fine.iter_mut().enumerate() {
        f.plan(k, start, &mut plan);
    }
    plan
}
