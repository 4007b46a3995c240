//! What the planner hands the interrupt: pre-computed fixed-point forward differences.

use paw_hal::{StepTiming, Tool, AXES};

/// Fractional bits of positions and velocities: positions are in 2⁻³² steps.
pub const FRAC: u32 = 32;
/// One step in fixed point.
pub const ONE: i64 = 1 << FRAC;
/// Half a step in fixed point: the threshold at which a step is emitted.
pub const HALF: i64 = 1 << (FRAC - 1);
/// Step ticks per profile tick, as a shift: the interrupt runs at the step rate, and every
/// `SUBTICKS`-th tick advances the profile by one of the planner's ticks; the ticks between
/// interpolate it linearly (a shift, no division).
pub const SUB_SHIFT: u32 = 3;
/// Step ticks per profile tick (8).
pub const SUBTICKS: u32 = 1 << SUB_SHIFT;
/// Phases per segment: a trapezoid uses three (accelerate, cruise, decelerate), a
/// jerk-limited S-curve up to seven (each of constant jerk).
pub const PHASES: usize = 7;

/// Forward-difference coefficients of one axis in one phase of `N` ticks.
///
/// Each tick: `x += v; v += a; a += j; err += rem; if err ≥ N { x += 1; err −= N }` and
/// `jerr += jrem; if jerr ≥ N { a += 1; jerr −= N }` (`err` starts at 0, `jerr` at `N/2`): the
/// jerk is `j + jrem/N` units, exact to the tick's rounding, however low. Over the phase the
/// axis moves exactly [`Coef::distance`], which the planner makes equal to the wanted distance.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Coef {
    /// First increment (2⁻³² steps per tick).
    pub v: i64,
    /// First change of the increment.
    pub a: i64,
    /// Change of `a` per tick (cubic segments only).
    pub j: i64,
    /// Remainder spread over the phase, `0 ≤ rem < N`.
    pub rem: u32,
    /// The jerk's remainder spread over the phase, `0 ≤ jrem < N`: `a` gains one unit
    /// `jrem` times, evenly.
    pub jrem: u32,
}

/// Where a phase of `n` ticks starts the jerk remainder's counter (half way: the gained
/// units fall evenly about the ideal acceleration) — the interrupt's start and the planner's
/// sums alike.
pub(crate) const fn jerk_counter_start(n: u32) -> u32 {
    n >> 1
}

impl Coef {
    /// Where the axis is `tau` ticks into a phase of `n` ticks (2⁻³² steps from the phase's
    /// start), exactly as the interrupt runs it, `tau ≤ n`.
    pub fn position(&self, n: u32, tau: u32) -> i128 {
        let rem = if n == 0 {
            0
        } else {
            u64::from(tau) * u64::from(self.rem) / u64::from(n)
        };
        self.differences(n, tau) + i128::from(rem)
    }

    /// [`Coef::position`] without the distance's remainder `rem` (what the forward
    /// differences and the jerk's remainder alone travel: no division).
    #[inline]
    pub(crate) fn differences(&self, n: u32, tau: u32) -> i128 {
        let t = u64::from(tau);
        let t2 = t * t.saturating_sub(1) / 2;
        let t3 = i128::from(t2 / 3) * i128::from(t.saturating_sub(2))
            + i128::from((t2 % 3) * t.saturating_sub(2) / 3);
        i128::from(self.v) * i128::from(t)
            + i128::from(self.a) * i128::from(t2)
            + i128::from(self.j) * t3
            + crate::floorsum::carried(self.jrem, jerk_counter_start(n), n, tau)
    }

    /// The exact distance the whole phase of `n` ticks travels (2⁻³² steps).
    pub fn distance(&self, n: u32) -> i128 {
        self.position(n, n)
    }

    /// The increment and its change after `tau` ticks of a phase of `n` ticks (what the next
    /// tick would add), `tau ≤ n`.
    pub fn after(&self, n: u32, tau: u32) -> (i128, i128) {
        let t = i128::from(tau);
        let (jrem, e) = (u64::from(self.jrem), u64::from(jerk_counter_start(n)));
        let gained = |k: u32| {
            if n == 0 || jrem == 0 {
                0
            } else {
                i128::from((e + u64::from(k) * jrem) / u64::from(n))
            }
        };
        let sum_gained = if tau == 0 || jrem == 0 || n == 0 {
            0
        } else {
            crate::floorsum::sums::<i128>(jrem, e, u64::from(n), u64::from(tau - 1)).0
        };
        (
            i128::from(self.v)
                + i128::from(self.a) * t
                + i128::from(self.j) * t * (t - 1) / 2
                + sum_gained,
            i128::from(self.a) + i128::from(self.j) * t + gained(tau),
        )
    }
}

/// One move (or one piece of a held/resumed move), ready for the interrupt.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Segment {
    /// Index of the command this segment executes (for the step trace and events).
    pub index: u32,
    /// Profile ticks of each phase, shared by all axes (a zero-length phase is skipped); each is
    /// [`SUBTICKS`] step ticks of the interrupt.
    pub ticks: [u32; PHASES],
    /// Coefficients per phase per axis.
    pub coef: [[Coef; AXES]; PHASES],
    /// The exact step every axis ends on.
    pub target: [i32; AXES],
    /// How to finish this move after a feed hold (the planner's inputs, not used by the tick).
    pub resume: Resume,
    /// A microstep change applied when the segment starts (in queue order).
    pub microstep: Option<MicrostepChange>,
    /// A tool output set when the segment starts (in queue order).
    pub tool: Option<ToolSet>,
    /// A new driver timing for one axis, applied when the segment starts (in queue order).
    pub timing: Option<TimingChange>,
    /// Laser power that follows the speed while the segment runs (M4).
    pub laser: Option<LaserScale>,
    /// Switches the segment watches (homing, probing): where they reach the level, the engine
    /// latches the contact position for the main loop, which then brings the motion to a stop.
    pub watch: Option<Watch>,
}

/// What a homing or probing segment waits for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Watch {
    /// The switches (a `paw_hal::switch` mask).
    pub mask: u16,
    /// `true`: until any of them is closed; `false`: until all of them are open.
    pub closed: bool,
}

impl Watch {
    /// Whether `switches` (the levels read) meet the condition.
    pub fn met(&self, switches: u16) -> bool {
        if self.closed {
            switches & self.mask != 0
        } else {
            switches & self.mask == 0
        }
    }
}

/// A tool output's new value, set by the engine when the segment carrying it starts.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ToolSet {
    /// Which output.
    pub tool: Tool,
    /// Its value (see [`Tool`]).
    pub value: u16,
}

/// Laser power proportional to the speed (GRBL's laser mode, M4): each tick the spindle duty is
/// `|increment of axis| · k >> 32`, at most full, so it is the programmed power at the move's
/// cruise speed and falls with the speed in accelerations and corners. A multiply and a shift.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct LaserScale {
    /// The axis whose increment measures the speed (the one moving most).
    pub axis: u8,
    /// Duty per increment, × 2³².
    pub k: u64,
}

/// One axis' driver timing, changed in queue order (a driver named or retimed by the host).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TimingChange {
    /// The axis.
    pub axis: u8,
    /// Its new timing.
    pub timing: StepTiming,
}

/// A change of one axis' microstep divisor, executed in queue order.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct MicrostepChange {
    /// The axis.
    pub axis: u8,
    /// log2(new divisor) − log2(old divisor): the step counter is shifted by this.
    pub shift: i8,
    /// MS1..MS3 levels for the new divisor (bit 0 = MS1); `None` when the axis has no
    /// microstep pins to drive.
    pub levels: Option<u8>,
}

impl Segment {
    /// A segment that moves nothing (a marker, e.g. for a microstep change).
    pub fn marker(index: u32, at: [i32; AXES]) -> Self {
        Self {
            index,
            ticks: [0; PHASES],
            coef: [[Coef::default(); AXES]; PHASES],
            target: at,
            resume: Resume::default(),
            microstep: None,
            tool: None,
            timing: None,
            laser: None,
            watch: None,
        }
    }
}

/// What the main loop needs to re-plan the rest of a move after a feed hold.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Resume {
    /// Path speed limit, path units (mm) per second.
    pub v_max: f32,
    /// Path acceleration.
    pub accel: f32,
    /// Path jerk, mm/s³; 0: none (the move is a trapezoid).
    pub jerk: f32,
    /// Exit speed the lookahead promised the next move.
    pub v_exit: f32,
    /// Path length contributed per step of each axis (mm per step; 0 for E unless the move is
    /// E-only), so `D = √Σ(Δsteps·path_per_step)²`.
    pub path_per_step: [f32; AXES],
}

impl Segment {
    /// Total ticks.
    pub fn duration_ticks(&self) -> u64 {
        self.ticks.iter().map(|&t| u64::from(t)).sum()
    }
}

/// Where the interrupt gets its next segment: a heapless spsc consumer on the MCU, a plain
/// queue in single-threaded hosts.
pub trait SegmentSource {
    /// The next segment, if one is ready.
    fn next_segment(&mut self) -> Option<Segment>;
    /// Whether the next segment changes a microstep divisor (the engine waits for its shaping
    /// to settle before it takes one).
    fn next_is_microstep(&self) -> bool {
        false
    }
}

impl<const N: usize> SegmentSource for heapless::spsc::Consumer<'_, Segment, N> {
    fn next_segment(&mut self) -> Option<Segment> {
        self.dequeue()
    }
    fn next_is_microstep(&self) -> bool {
        self.peek().is_some_and(|s| s.microstep.is_some())
    }
}

impl<const N: usize> SegmentSource for heapless::spsc::Queue<Segment, N> {
    fn next_segment(&mut self) -> Option<Segment> {
        self.dequeue()
    }
    fn next_is_microstep(&self) -> bool {
        self.peek().is_some_and(|s| s.microstep.is_some())
    }
}

impl<const N: usize> SegmentSource for heapless::Deque<Segment, N> {
    fn next_segment(&mut self) -> Option<Segment> {
        self.pop_front()
    }
    fn next_is_microstep(&self) -> bool {
        self.front().is_some_and(|s| s.microstep.is_some())
    }
}
