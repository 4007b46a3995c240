//! The step ticks' part of the engine: replays the profile tick's schedule on the pins, and ends
//! each step pulse after the driver's width. What the interrupt runs between profile ticks: a
//! table read, the pin writes, and a compare per high pulse.

use paw_hal::{StepOutputs, StepTiming, AXES};

use crate::fine::{bit, Slot};
use crate::segment::SUBTICKS;

/// The step pins between profile ticks.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Replay {
    /// This profile tick's schedule, one slot per step tick.
    pub(crate) plan: [Slot; SUBTICKS as usize],
    /// The step pins' levels and the rising-edge pulses waiting to fall (bit k: axis k).
    level: u8,
    high: u8,
    /// The tick each high pulse falls at.
    fall_at: [u32; AXES],
    /// Each driver's pulse width, ticks, and the dual-edge drivers (bit k: axis k).
    width: [u8; AXES],
    dual: u8,
}

impl Replay {
    /// Pins low, nothing planned, for drivers of `timing`.
    pub(crate) fn new(timing: &[StepTiming; AXES]) -> Self {
        let mut r = Self {
            plan: [0; SUBTICKS as usize],
            level: 0,
            high: 0,
            fall_at: [0; AXES],
            width: [1; AXES],
            dual: 0,
        };
        for (k, t) in timing.iter().enumerate() {
            r.retime(k, *t);
        }
        r
    }

    /// Axis `k`'s new driver timing.
    pub(crate) fn retime(&mut self, k: usize, t: StepTiming) {
        if k < AXES {
            self.width[k] = t.pulse_ticks.max(1);
            let b = 1 << k;
            self.dual = if t.dual_edge {
                self.dual | b
            } else {
                self.dual & !b
            };
        }
    }

    /// Ends the pulses due to fall at tick `now`.
    #[inline(always)]
    pub(crate) fn fall<O: StepOutputs>(&mut self, now: u32, out: &mut O) {
        if self.high == 0 {
            return;
        }
        for k in 0..AXES {
            let b = 1 << k;
            if self.high & b != 0 && self.fall_at[k] == now {
                out.set_step(k, false);
                self.high &= !b;
                self.level &= !b;
            }
        }
    }

    /// Plays one slot at tick `now`: direction pins, then step edges; `steps` counts them.
    /// Returns the slot's step bits for the trace (steps, and their directions above).
    #[inline(always)]
    pub(crate) fn play<O: StepOutputs>(
        &mut self,
        slot: Slot,
        now: u32,
        steps: &mut [i32; AXES],
        out: &mut O,
    ) -> u32 {
        if slot >> 8 != 0 {
            for k in 0..AXES {
                if slot & bit(k, 2) != 0 {
                    out.set_dir(k, slot & bit(k, 3) != 0);
                }
            }
        }
        for (k, count) in steps.iter_mut().enumerate() {
            if slot & bit(k, 0) == 0 {
                continue;
            }
            let b = 1 << k;
            let high = if self.dual & b != 0 {
                self.level ^= b; // a dual-edge driver steps on every edge
                self.level & b != 0
            } else {
                self.level |= b;
                self.high |= b;
                self.fall_at[k] = now.wrapping_add(u32::from(self.width[k]));
                true
            };
            out.set_step(k, high);
            *count = count.wrapping_add(if slot & bit(k, 1) != 0 { 1 } else { -1 });
        }
        u32::from(slot & 0xFF)
    }

    /// Stops dead: nothing more planned, rising-edge pins low now (a dual-edge driver's pin
    /// stays where it is: a falling edge would step it).
    pub(crate) fn halt<O: StepOutputs>(&mut self, out: &mut O) {
        self.plan = [0; SUBTICKS as usize];
        self.high = 0;
        for k in 0..AXES {
            if self.dual & (1 << k) == 0 {
                out.set_step(k, false);
            }
        }
        self.level &= self.dual;
    }

    /// Whether nothing is planned and no pulse is high.
    pub(crate) fn at_rest(&self) -> bool {
        self.high == 0 && self.plan == [0; SUBTICKS as usize]
    }

    /// Step ticks after tick `now` (the next one playing slot `sub`) in which no pin changes,
    /// up to the profile tick. Divides nothing, but scans: for hosts.
    pub(crate) fn quiet(&self, sub: usize, now: u32) -> u64 {
        let mut quiet = self.plan[sub.min(self.plan.len())..]
            .iter()
            .position(|&s| s != 0)
            .unwrap_or(self.plan.len() - sub.min(self.plan.len())) as u64;
        for k in 0..AXES {
            if self.high & (1 << k) != 0 {
                quiet = quiet.min(u64::from(self.fall_at[k].wrapping_sub(now)).saturating_sub(1));
            }
        }
        quiet
    }
}
