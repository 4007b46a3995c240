//! The step engine: what the real-time interrupt runs, one `tick()` at a time.
//!
//! The interrupt runs at the step rate (200 kHz on the boards). Every [`SUBTICKS`]-th tick is a
//! profile tick: it takes the next segment, reads the switches and advances every axis' exact
//! cubic by one of the planner's ticks; each tick, the profile tick's included, moves a fine
//! position by an eighth of that increment (linear interpolation, a shift) and emits the steps
//! it crossed, with the pulse and direction timing of each axis' driver.
//!
//! `tick` uses only integer adds, shifts, compares and a table CRC: no float, no division, no
//! allocation, no panic path (all arithmetic wraps), and a bounded number of operations.

use crc::{Crc, Digest, CRC_32_ISO_HDLC};
use paw_hal::{IsrIo, StepTiming, Tool, AXES, FULL_DUTY};

mod ahead;
pub use ahead::{NoSpeed, HOLD_AHEAD};

use crate::fine::{plan_all, Fine};
use crate::replay::Replay;
use crate::segment::{Coef, LaserScale, MicrostepChange, Segment, SegmentSource, PHASES, SUBTICKS};
use crate::shaper::{NoShaping, Shape};

/// The step-trace checksum's CRC (CRC-32/ISO-HDLC).
pub const TRACE_CRC: Crc<u32> = Crc::<u32>::new(&CRC_32_ISO_HDLC);

/// What the engine is doing.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EngineState {
    /// No segment, queue empty.
    Idle,
    /// Executing segments.
    Running,
    /// Decelerating to a stop for a feed hold.
    Holding,
    /// Stopped by a feed hold; takes no new segment until resumed.
    Held,
    /// Emergency stop: no pulses until cleared.
    EStop,
    /// A hard limit tripped: no pulses until the alarm is cleared (a new session does not).
    Alarm,
}

/// The running step-trace CRC (a newtype so the engine can derive `Debug`).
#[derive(Clone)]
struct Trace(Digest<'static, u32>);

impl core::fmt::Debug for Trace {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(f, "Trace({:#010x})", self.0.clone().finalize())
    }
}

/// The real-time step engine for four axes.
#[derive(Debug, Clone)]
pub struct Engine {
    /// Exact position at the end of the current profile tick, 2⁻³² steps.
    x: [i64; AXES],
    /// Each axis' step generator between profile ticks.
    fine: [Fine; AXES],
    /// Step ticks since the last profile tick (0 .. SUBTICKS), and profile ticks so far.
    sub: u32,
    profile_count: u32,
    /// A feed hold's stop or an override's new speed planned ahead, and the profile tick it
    /// starts at (`ahead.rs`); which of the two, in `pending_is_hold`.
    pending_hold: Option<(Segment, u32)>,
    /// Whether the pending swap is a hold's stop (else an override's new speed).
    pending_is_hold: bool,
    /// The step pins between profile ticks: the schedule and the pulses.
    replay: Replay,
    /// Emitted step count (the position the motors are at).
    steps: [i32; AXES],
    coef: [Coef; AXES],
    err: [u32; AXES],
    /// The jerk remainders' counters (see [`Coef`]).
    jerr: [u32; AXES],
    current: Option<Segment>,
    phase: usize,
    phase_ticks: u32,
    left: u32,
    tick_in_move: u32,
    state: EngineState,
    trace: Trace,
    finished: Option<u32>,
    completed: u32,
    ticks: u64,
    /// Laser power following the speed, while a segment with it runs, and the duty last set.
    laser: Option<LaserScale>,
    laser_duty: u16,
    /// The switches that stop all motion when they close (hard limits), the switches last
    /// read, and those that tripped the alarm.
    limit_mask: u16,
    /// The control buttons the board wires (`paw_hal::switch::CONTROLS`): read every profile
    /// tick; a closed e-stop halts the engine in that tick.
    controls: u16,
    switches: u16,
    tripped: u16,
    /// Where a watching segment's switches met their condition (steps), until the next one.
    contact: Option<[i32; AXES]>,
    /// The current segment is the stop after a contact: it ends where it stops.
    stopping: bool,
    /// An alarm raised from the main loop: the next tick halts the outputs.
    halt_due: bool,
    /// The shaping's commanded positions still move behind the planned ones (the machine
    /// runs on after the planned motion ended).
    tail: bool,
    /// The position was set from the steps (a halt): the shaping's history is reseated there
    /// at the next profile tick.
    reseat_due: bool,
}

/// Segments without ticks (tool and microstep markers) one tick may take before the next
/// moving one: enough for every marker the host sends between two moves, and a bound.
const MARKERS_PER_TICK: usize = 4;

impl Engine {
    /// An idle engine at step 0 on every axis, every driver with `timing`.
    pub fn new(timing: StepTiming) -> Self {
        Self::with_timing([timing; AXES])
    }

    /// An idle engine at step 0 on every axis, each axis' driver with its own timing.
    pub fn with_timing(timing: [StepTiming; AXES]) -> Self {
        Self {
            x: [0; AXES],
            fine: timing.map(Fine::new),
            sub: 0,
            profile_count: 0,
            pending_hold: None,
            pending_is_hold: false,
            replay: Replay::new(&timing),
            steps: [0; AXES],
            coef: [Coef::default(); AXES],
            err: [0; AXES],
            jerr: [0; AXES],
            current: None,
            phase: 0,
            phase_ticks: 0,
            left: 0,
            tick_in_move: 0,
            state: EngineState::Idle,
            trace: Trace(TRACE_CRC.digest()),
            finished: None,
            completed: 0,
            ticks: 0,
            laser: None,
            laser_duty: 0,
            limit_mask: 0,
            controls: 0,
            switches: 0,
            tripped: 0,
            contact: None,
            stopping: false,
            halt_due: false,
            tail: false,
            reseat_due: false,
        }
    }

    /// One real-time (step) tick without input shaping ([`Engine::tick_shaped`]).
    pub fn tick<O: IsrIo, S: SegmentSource>(&mut self, out: &mut O, src: &mut S) {
        self.tick_shaped(out, src, &mut NoShaping);
    }

    /// One real-time (step) tick: end pulses, on a profile tick advance the profile, shape it
    /// and plan its step ticks, then play this tick's slot.
    pub fn tick_shaped<O: IsrIo, S: SegmentSource, H: Shape>(
        &mut self,
        out: &mut O,
        src: &mut S,
        shape: &mut H,
    ) {
        self.ticks = self.ticks.wrapping_add(1);
        let now = self.ticks as u32;
        // A rising-edge driver's pulse ends after its width; it then stays low as long.
        self.replay.fall(now, out);
        if matches!(self.state, EngineState::EStop | EngineState::Alarm) {
            if self.halt_due {
                self.halt_due = false;
                self.halt(out);
            }
            return;
        }
        if self.sub == 0 {
            self.profile_tick(out, src, shape);
        }
        let slot = self.replay.plan[(self.sub & (SUBTICKS - 1)) as usize];
        self.sub = (self.sub + 1) & (SUBTICKS - 1);
        self.tick_in_move = self.tick_in_move.wrapping_add(1);
        if slot != 0 {
            let stepped = self.replay.play(slot, now, &mut self.steps, out);
            if stepped != 0 {
                // The trace: this tick in the move, the axes that stepped and their ways.
                let rec = self.tick_in_move << 8 | stepped;
                self.trace.0.update(&rec.to_le_bytes());
            }
        }
    }

    /// The profile tick: switches, the next segment, the profile advanced one planner tick, and
    /// the interpolation's increment to it (out of line: the step ticks stay short).
    #[inline(never)]
    fn profile_tick<O: IsrIo, S: SegmentSource, H: Shape>(
        &mut self,
        out: &mut O,
        src: &mut S,
        shape: &mut H,
    ) {
        self.profile_count = self.profile_count.wrapping_add(1);
        self.start_pending_hold();
        let moving = self.current.is_some();
        let watch = self.current.as_ref().and_then(|s| s.watch);
        if self.limit_mask != 0 || watch.is_some() || self.controls != 0 {
            // A hard limit that closes while the machine moves stops every pulse this tick
            // (except the switches a homing or probing segment is looking for).
            let now = out.switches();
            if now & self.controls & paw_hal::switch::ESTOP != 0 {
                // The e-stop button: no pulse after this tick, outputs off, latched.
                self.switches = now;
                self.estop(out);
                return;
            }
            let ignored = watch.map_or(0, |w| w.mask);
            let closed = now & !self.switches & self.limit_mask & !ignored;
            self.switches = now;
            if closed != 0 && self.current.is_some() {
                self.trip(closed, out);
                return;
            }
            if let Some(w) = watch {
                if self.contact.is_none() && w.met(now) {
                    self.contact = Some(self.steps);
                }
            }
        }
        if self.current.is_none() && matches!(self.state, EngineState::Idle | EngineState::Running)
        {
            // Markers take no time: the next moving segment starts in the same tick, so a
            // tool change between two moves does not stall the motion.
            for _ in 0..MARKERS_PER_TICK {
                if self.tail && src.next_is_microstep() {
                    // A new resolution rescales the steps: only once the axes stand.
                    break;
                }
                match src.next_segment() {
                    Some(seg) => self.load(seg, out),
                    None => {
                        self.state = EngineState::Idle;
                        self.set_laser(None, out);
                        break;
                    }
                }
                if self.current.is_some() {
                    break;
                }
            }
        }
        if self.current.is_some() {
            self.advance();
            self.laser_tick(out);
            if self.state == EngineState::Held {
                self.set_laser(None, out); // a hold's deceleration ended: the laser stands off
            }
        }
        if self.reseat_due {
            // After a halt or a new microstep divisor the history is of another position.
            self.reseat_due = false;
            shape.reseat(&self.x);
        }
        let commanded = shape.shape(&self.x);
        let was_tail = self.tail;
        self.tail = !shape.settled();
        let standing = !moving && self.current.is_none() && !was_tail;
        for (k, (fine, x)) in self.fine.iter_mut().zip(commanded).enumerate() {
            if standing {
                // Standing: the interpolation is within a few 2⁻²⁴ of the position: it joins.
                fine.stand(self.steps[k], x);
            } else {
                // The steps follow the exact profile from where they are: no error adds up.
                fine.aim(self.steps[k], x);
            }
        }
        self.replay.plan = plan_all(&mut self.fine, self.ticks as u32);
    }

    /// Starts or ends speed-following laser power; ending it turns the spindle output off.
    fn set_laser<O: IsrIo>(&mut self, laser: Option<LaserScale>, out: &mut O) {
        if self.laser.is_some() && laser.is_none() && self.laser_duty != 0 {
            self.laser_duty = 0;
            out.set_tool(Tool::Spindle, 0);
        }
        self.laser = laser;
    }

    /// Laser power for this tick's speed: set when it moved by 1/256 of full (or to 0 or full).
    fn laser_tick<O: IsrIo>(&mut self, out: &mut O) {
        // A segment that just ended leaves the power as it was until the next one starts.
        let (Some(l), Some(_)) = (self.laser, &self.current) else {
            return;
        };
        // Both factors clamped (increment below 2³¹, k at most 2³²): the product fits 64 bits.
        let v = self.coef[usize::from(l.axis) % AXES]
            .v
            .unsigned_abs()
            .min(1 << 31);
        let duty = ((v * l.k.min(1 << 32)) >> 32).min(u64::from(FULL_DUTY)) as u16;
        let edge = duty != self.laser_duty && (duty == 0 || duty == FULL_DUTY);
        let moved = duty.abs_diff(self.laser_duty) >= 256 || edge;
        if moved {
            self.laser_duty = duty;
            out.set_tool(Tool::Spindle, duty);
        }
    }

    fn load<O: IsrIo>(&mut self, seg: Segment, out: &mut O) {
        if let Some(ms) = seg.microstep {
            self.apply_microstep(ms, out);
        }
        if let Some(t) = seg.timing {
            let k = usize::from(t.axis);
            if k < AXES {
                self.fine[k].retime(t.timing);
                self.replay.retime(k, t.timing);
            }
        }
        if let Some(t) = seg.tool {
            if t.tool == Tool::Spindle {
                self.laser_duty = t.value;
            }
            out.set_tool(t.tool, t.value);
        }
        if seg.duration_ticks() > 0 {
            self.set_laser(seg.laser, out);
        }
        // Set each moving axis' direction now, so its first step is never delayed.
        for k in 0..AXES {
            let positive = i64::from(seg.target[k]) << 32 > self.x[k];
            let moving = i64::from(seg.target[k]) << 32 != self.x[k];
            if moving && self.fine[k].way() != Some(positive) {
                self.set_dir(k, positive, out);
            }
        }
        self.state = if self.state == EngineState::Holding {
            EngineState::Holding
        } else {
            EngineState::Running
        };
        self.start(seg);
        if let Some(w) = seg.watch {
            self.contact = None;
            self.switches = out.switches();
            if w.met(self.switches) {
                // Already there (a switch pressed before homing starts): not a step is made.
                self.contact = Some(self.steps);
                self.stopping = true;
                self.coef = [Coef::default(); AXES];
                self.finish();
                return;
            }
        }
        self.enter_phase();
    }

    /// Makes `seg` the current segment from its first phase; the trace notes its index.
    fn start(&mut self, seg: Segment) {
        self.tick_in_move = 0;
        if seg.duration_ticks() > 0 {
            self.trace.0.update(&seg.index.to_le_bytes());
        }
        self.current = Some(seg);
        self.phase = 0;
    }

    /// Enters the first phase at or after `self.phase` with ticks; ends the segment if none.
    fn enter_phase(&mut self) {
        while let Some(seg) = &self.current {
            if self.phase >= PHASES {
                self.finish();
                return;
            }
            if seg.ticks[self.phase] > 0 {
                self.left = seg.ticks[self.phase];
                self.phase_ticks = self.left;
                self.coef = seg.coef[self.phase];
                self.err = [0; AXES];
                self.jerr = [crate::segment::jerk_counter_start(self.left); AXES];
                return;
            }
            self.phase += 1;
        }
    }

    fn finish(&mut self) {
        if let Some(seg) = self.current.take() {
            self.finished = Some(seg.index);
            if self.state != EngineState::Holding {
                self.completed = self.completed.wrapping_add(1);
            }
            // The planner made the sum exact; this only removes rounding of a held segment.
            // A stop after a contact ends where it stopped, not on the segment's target.
            for k in 0..AXES {
                if self.state != EngineState::Holding && !self.stopping {
                    self.x[k] = i64::from(seg.target[k]) << 32;
                }
            }
        }
        self.stopping = false;
        self.coef = [Coef::default(); AXES];
        if self.state == EngineState::Holding {
            self.state = EngineState::Held;
        }
    }

    fn advance(&mut self) {
        let n = self.phase_ticks;
        for k in 0..AXES {
            // In locals: the compiler need not reload what a store might have changed.
            let Coef { v, a, j, rem, jrem } = self.coef[k];
            let mut x = self.x[k].wrapping_add(v);
            let mut err = self.err[k].wrapping_add(rem);
            if err >= n {
                x = x.wrapping_add(1);
                err = err.wrapping_sub(n);
            }
            let mut next_a = a.wrapping_add(j);
            let mut jerr = self.jerr[k].wrapping_add(jrem);
            if jerr >= n {
                next_a = next_a.wrapping_add(1);
                jerr = jerr.wrapping_sub(n);
            }
            self.x[k] = x;
            self.err[k] = err;
            self.jerr[k] = jerr;
            self.coef[k].v = v.wrapping_add(a);
            self.coef[k].a = next_a;
        }
        self.left = self.left.saturating_sub(1);
        if self.left == 0 {
            self.phase += 1;
            self.enter_phase();
        }
    }

    /// Rescales one axis' step counter to a new microstep divisor (a power-of-two shift), so
    /// the physical position is kept, and switches the driver's MSx pins.
    fn apply_microstep<O: IsrIo>(&mut self, ms: MicrostepChange, out: &mut O) {
        let k = usize::from(ms.axis);
        if k >= AXES {
            return;
        }
        let sh = u32::from(ms.shift.unsigned_abs()).min(8);
        if ms.shift >= 0 {
            self.steps[k] = self.steps[k].wrapping_shl(sh);
        } else {
            // Round to the nearest coarse step; the host only sends this at a coarse step.
            self.steps[k] = (self.steps[k].wrapping_add((1 << sh) >> 1)) >> sh;
        }
        self.x[k] = i64::from(self.steps[k]) << 32;
        self.fine[k].stand(self.steps[k], self.x[k]);
        self.reseat_due = true;
        if let Some(levels) = ms.levels {
            out.set_microstep(k, levels);
        }
    }

    fn set_dir<O: IsrIo>(&mut self, k: usize, positive: bool, out: &mut O) {
        out.set_dirs(1 << k, if positive { 1 << k } else { 0 });
        self.fine[k].turned(positive, self.ticks as u32);
    }
}

impl Engine {
    /// Emitted steps per axis: where the motors are.
    pub fn steps(&self) -> [i32; AXES] {
        self.steps
    }
    /// Exact planned position, 2⁻³² steps (the planner's start for the next segment).
    pub fn position(&self) -> [i64; AXES] {
        self.x
    }
    /// The increment each axis will move on the next tick (2⁻³² steps per tick).
    pub fn velocity(&self) -> [i64; AXES] {
        if self.current.is_some() {
            core::array::from_fn(|k| self.coef[k].v)
        } else {
            [0; AXES]
        }
    }
    /// Each axis' current change of increment per tick (2⁻³² steps per tick²): the
    /// acceleration a jerk-limited hold starts from.
    pub fn acceleration(&self) -> [i64; AXES] {
        if self.current.is_some() {
            core::array::from_fn(|k| self.coef[k].a)
        } else {
            [0; AXES]
        }
    }
    /// The engine's state, as the machine moves: the planned motion that ended while the
    /// shaping's tail still runs reads as running (or holding).
    pub fn state(&self) -> EngineState {
        match self.state {
            EngineState::Idle if self.tail => EngineState::Running,
            EngineState::Held if self.tail => EngineState::Holding,
            s => s,
        }
    }

    /// Whether the shaping still moves the axes after the planned motion.
    pub fn shaping_tail(&self) -> bool {
        self.tail
    }
    /// The segment being executed.
    pub fn current(&self) -> Option<&Segment> {
        self.current.as_ref()
    }
    /// The switches closed when the engine last read them (a `paw_hal::switch` mask): it reads
    /// them every tick while hard limits are armed or a homing or probing move watches one.
    pub fn switches(&self) -> u16 {
        self.switches
    }
    /// CRC-32 over every step event so far: (command index u32 LE, tick within the segment
    /// u32 LE, axis u8, direction u8 with 1 = positive), in emission order.
    pub fn trace_checksum(&self) -> u32 {
        self.trace.0.clone().finalize()
    }
    /// The index of the segment that finished last, if one finished since the last call.
    pub fn take_finished(&mut self) -> Option<u32> {
        self.finished.take()
    }
    /// Segments completed so far (wrapping; a hold's deceleration does not count, the resumed
    /// remainder completes the move). The main loop compares it with what it has reported.
    pub fn completed(&self) -> u32 {
        self.completed
    }
    /// Ticks the current segment still runs (0 without one).
    pub fn ticks_left(&self) -> u64 {
        match &self.current {
            Some(seg) => {
                let later: u64 = seg.ticks[(self.phase + 1).min(PHASES)..]
                    .iter()
                    .map(|&t| u64::from(t))
                    .sum();
                u64::from(self.left) + later
            }
            None => 0,
        }
    }
    /// Step ticks since start.
    pub fn ticks(&self) -> u64 {
        self.ticks
    }

    /// How many step ticks from now [`Engine::tick`] would change no output, read no switch
    /// and take no segment (`queue_empty`: the source has none to give): a simulation skips
    /// them with [`Engine::skip`]. Divides: for hosts, never for the interrupt.
    pub fn quiet_ticks(&self, queue_empty: bool) -> u64 {
        if self.halt_due {
            return 0;
        }
        if matches!(self.state, EngineState::EStop | EngineState::Alarm) {
            return u64::MAX; // halted: no pulse pending, nothing runs
        }
        let standing = self.current.is_none()
            && !self.tail
            && !self.reseat_due
            && self.laser.is_none()
            && self.limit_mask == 0
            && self.controls == 0
            && self.replay.at_rest()
            && (0..AXES).all(|k| self.fine[k].stands_at(self.steps[k], self.x[k]))
            && match self.state {
                EngineState::Idle => queue_empty,
                EngineState::Held => true,
                _ => false,
            };
        if standing {
            return u64::MAX;
        }
        if self.sub == 0 {
            return 0; // the next tick is a profile tick
        }
        self.replay.quiet(self.sub as usize, self.ticks as u32)
    }

    /// Runs `n` quiet step ticks at once (at most [`Engine::quiet_ticks`]): the same state as
    /// `n` calls of [`Engine::tick`].
    pub fn skip(&mut self, n: u64) {
        let now = self.ticks as u32;
        self.ticks = self.ticks.wrapping_add(n);
        for f in &mut self.fine {
            f.skip(n, now);
        }
        if matches!(self.state, EngineState::EStop | EngineState::Alarm) {
            return; // halted: at rest, nothing moves
        }
        self.sub = ((u64::from(self.sub) + n) & u64::from(SUBTICKS - 1)) as u32;
        self.tick_in_move = self.tick_in_move.wrapping_add(n as u32);
    }

    /// Feed hold: replaces the current segment by `decel` (planned from [`Engine::velocity`] to
    /// a stop) and takes no new segment until [`Engine::resume`]. Returns the interrupted one.
    pub fn begin_hold(&mut self, decel: Option<Segment>) -> Option<Segment> {
        let interrupted = self.current.take();
        self.pending_hold = None;
        self.state = EngineState::Holding;
        match decel {
            Some(seg) => {
                self.start(seg);
                self.enter_phase();
            }
            None => self.state = EngineState::Held,
        }
        interrupted
    }

    /// Ends a hold: `rest` (the remainder of the interrupted move, if any) runs first, then the
    /// queue continues.
    pub fn resume(&mut self, rest: Option<Segment>) {
        if self.state != EngineState::Held {
            return;
        }
        self.state = EngineState::Running;
        self.current = None;
        if let Some(seg) = rest {
            self.start(seg);
            self.enter_phase();
        }
    }

    /// Emergency stop: no pulse after this call, the current segment is dropped, the position
    /// becomes the steps emitted. The caller flushes the queue.
    pub fn estop<O: IsrIo>(&mut self, out: &mut O) {
        self.halt(out);
        if self.state != EngineState::Alarm {
            self.state = EngineState::EStop; // an alarm stays: only clearing it ends it
        }
        out.set_enabled(false);
    }

    /// Stops dead, for an e-stop or a hard limit: the current segment is dropped (the caller
    /// flushes the queue), no pulse after this call, the position becomes the steps emitted,
    /// and the spindle or laser, the coolant and the fan go off (servos hold where they are).
    fn halt<O: IsrIo>(&mut self, out: &mut O) {
        self.current = None;
        self.pending_hold = None;
        self.stopping = false;
        self.coef = [Coef::default(); AXES];
        self.replay.halt(out);
        for k in 0..AXES {
            self.x[k] = i64::from(self.steps[k]) << 32;
            self.fine[k].stand(self.steps[k], self.x[k]);
        }
        // Shaping stops with the pulses: its history starts again where the axes stand.
        self.tail = false;
        self.reseat_due = true;
        self.laser = None;
        self.laser_duty = 0;
        for tool in [
            Tool::Spindle,
            Tool::CoolantMist,
            Tool::CoolantFlood,
            Tool::Fan,
        ] {
            out.set_tool(tool, 0);
        }
    }

    /// The control buttons the board wires (a `paw_hal::switch` mask; only
    /// [`paw_hal::switch::CONTROLS`] count): read every profile tick from now on.
    pub fn set_controls(&mut self, mask: u16) {
        self.controls = mask & paw_hal::switch::CONTROLS;
    }

    /// The switches that are hard limits (a `paw_hal::switch` mask; 0: none).
    pub fn set_limits(&mut self, mask: u16) {
        self.limit_mask = mask;
    }

    /// Where the last watching segment's switches met their condition, in steps (`None` while
    /// it runs without contact, or when it ended without one).
    pub fn contact(&self) -> Option<[i32; AXES]> {
        self.contact
    }

    /// Whether the current segment watches switches and has seen its contact: the main loop
    /// then replaces it by [`Engine::stop_at_contact`].
    pub fn needs_stop(&self) -> bool {
        self.contact.is_some() && self.current.as_ref().is_some_and(|s| s.watch.is_some())
    }

    /// Replaces the watching segment, after its contact, by `decel` (planned from
    /// [`Engine::velocity`] to a stop, as a feed hold's): the segment then ends where the
    /// deceleration stops, and counts as completed once.
    pub fn stop_at_contact(&mut self, decel: Segment) {
        if !self.needs_stop() {
            return;
        }
        self.start(decel);
        self.stopping = true;
        self.enter_phase();
    }

    /// The switches that tripped the alarm (0 without one).
    pub fn tripped(&self) -> u16 {
        self.tripped
    }

    /// Raises the alarm for the main loop (a homing cycle that failed, on `switches`): as a
    /// tripped hard limit, no motion until unlocked; the next tick halts the outputs
    /// (`Engine::halt`: the main loop has no pins).
    pub fn raise_alarm(&mut self, switches: u16) {
        self.current = None;
        self.state = EngineState::Alarm;
        self.tripped = switches;
        self.halt_due = true;
    }

    /// A hard limit closed: [`Engine::halt`] in this tick, and the alarm.
    fn trip<O: IsrIo>(&mut self, closed: u16, out: &mut O) {
        self.halt(out);
        self.state = EngineState::Alarm;
        self.tripped = closed;
    }

    /// Leaves a latched emergency stop (drivers on again) or alarm: idle, at the known
    /// position.
    pub fn unlock<O: IsrIo>(&mut self, out: &mut O) {
        match self.state {
            EngineState::EStop => out.set_enabled(true),
            EngineState::Alarm => self.tripped = 0,
            _ => return,
        }
        self.state = EngineState::Idle;
    }

    /// Ends a feed hold without resuming: the held machine stands idle where it stopped (the
    /// caller drops the queue and the held remainder).
    pub fn flush_held(&mut self) {
        if self.state == EngineState::Held {
            self.current = None;
            self.coef = [Coef::default(); AXES];
            self.state = EngineState::Idle;
        }
    }
}
