//! The step ticks' part of the engine: replays the profile tick's schedule on the pins, and ends
//! each step pulse after the driver's width. What the interrupt runs between profile ticks: a
//! table read, the pin writes, and a compare per high pulse.

use paw_hal::{IsrIo, StepTiming, AXES};

use crate::fine::Slot;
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
    pub(crate) fn fall<O: IsrIo>(&mut self, now: u32, out: &mut O) {
        if self.high == 0 {
            return;
        }
        let mut falls = 0;
        for (k, at) in self.fall_at.iter().enumerate() {
            falls |= u8::from(*at == now) << k;
        }
        falls &= self.high;
        if falls != 0 {
            self.high &= !falls;
            self.level &= !falls;
            out.set_steps(falls, 0);
        }
    }

    /// Plays one slot at tick `now`: direction pins, then step edges; `steps` counts them.
    /// Returns the slot's step bits for the trace (steps, and their directions above).
    #[inline(always)]
    pub(crate) fn play<O: IsrIo>(
        &mut self,
        slot: Slot,
        now: u32,
        steps: &mut [i32; AXES],
        out: &mut O,
    ) -> u32 {
        // A slot's nibbles are masks already: steps, their ways, direction changes, new ways.
        let nibble = |n: u32| ((slot >> (4 * n)) & 0xF) as u8;
        if slot >> 8 != 0 {
            out.set_dirs(nibble(2), nibble(3));
        }
        let stepped = nibble(0);
        if stepped == 0 {
            return 0;
        }
        // A dual-edge driver steps on every edge; a rising-edge one's pulse falls after its width.
        let rising = stepped & !self.dual;
        self.level ^= stepped & self.dual;
        self.level |= rising;
        self.high |= rising;
        let forward = nibble(1);
        for (k, count) in steps.iter_mut().enumerate() {
            let b = 1 << k;
            if stepped & b == 0 {
                continue;
            }
            if rising & b != 0 {
                self.fall_at[k] = now.wrapping_add(u32::from(self.width[k]));
            }
            *count = count.wrapping_add(2 * i32::from((forward >> k) & 1) - 1);
        }
        out.set_steps(stepped, self.level);
        u32::from(slot & 0xFF)
    }

    /// Stops dead: nothing more planned, rising-edge pins low now (a dual-edge driver's pin
    /// stays where it is: a falling edge would step it).
    pub(crate) fn halt<O: IsrIo>(&mut self, out: &mut O) {
        self.plan = [0; SUBTICKS as usize];
        self.high = 0;
        out.set_steps(!self.dual & ((1 << AXES) - 1), 0);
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
