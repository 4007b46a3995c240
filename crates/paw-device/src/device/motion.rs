//! The device's motion half: received moves → per-axis limits → the pending queue → engine
//! segments, at the last moment (see `crate::queue`); feed hold and resume.

#[allow(unused_imports)] // float methods come from here on targets whose core lacks them
use num_traits::Float;
use paw_hal::Tool;
use paw_hal::AXES;
use paw_motion::{
    plan_cubic, plan_linear, Engine, EngineState, LaserScale, LinearMove, MicrostepChange,
    MotionPort, Resume, Segment, TimingChange, ToolSet, ONE,
};
use paw_proto::msg::{
    AxisConfig, ErrorCode, JointSegment, LinearMove as WireMove, Micrometres, MoveBatch, ToolChange,
};

use super::Device;
use crate::axes::AxisSettings;
use crate::queue::{head_exit, successor_arrived, Entry, Item, LEAD_MS, START_WAIT_MS};

/// The longest move the tick counter can time (2³¹ ticks), in ticks.
const MAX_TICKS: f32 = 2_147_483_648.0;

impl<M: MotionPort> Device<M> {
    pub(super) fn planned_steps(&self) -> [i32; AXES] {
        core::array::from_fn(|k| ((self.lookahead.planned[k] + ONE / 2) >> 32) as i32)
    }

    /// Logical µm (after the G92 offset) of step position `steps`.
    pub(super) fn logical_um(&self, steps: [i32; AXES]) -> [Micrometres; AXES] {
        core::array::from_fn(|k| {
            let um = i64::from(self.axes[k].to_um(steps[k]))
                - self.lookahead.origin[k]
                - self.lookahead.offset[k];
            um.clamp(i64::from(i32::MIN), i64::from(i32::MAX)) as i32
        })
    }

    /// Appends `item` (ending at `at` steps) to the pending queue for command `command`.
    pub(super) fn push(
        &mut self,
        command: u32,
        item: Item,
        at: [i32; AXES],
    ) -> Result<(), ErrorCode> {
        self.lookahead
            .pending
            .push_back(Entry { command, item })
            .map_err(|_| ErrorCode::QueueFull)?;
        self.accounting.queued = self.accounting.queued.wrapping_add(1);
        self.lookahead.tail = at;
        Ok(())
    }

    /// Queues a dwell (or a bare microstep change) of `ticks`.
    pub(super) fn wait(
        &mut self,
        command: u32,
        ticks: u32,
        microstep: Option<(MicrostepChange, [i32; AXES])>,
        timing: Option<TimingChange>,
    ) -> Result<(), ErrorCode> {
        let at = microstep.map_or(self.lookahead.tail, |m| m.1);
        let item = Item::Wait {
            index: self.accounting.queued,
            at,
            ticks,
            microstep: microstep.map(|m| m.0),
            timing,
        };
        self.lookahead.last_exit_cap = 0.0;
        self.push(command, item, at)
    }

    /// Converts the oldest pending command into an engine segment; false when there was none
    /// or the engine's queue is full.
    pub(super) fn convert_head(&mut self) -> bool {
        if self.lookahead.pending.is_empty()
            || self.cycles.active.is_some()
            || self.motion.queued() >= self.motion.capacity()
        {
            return false;
        }
        if let Some(Item::Cycle { index, cycle }) = self.lookahead.pending.front().map(|e| e.item) {
            // A cycle runs alone: once everything before it has run and been accounted for
            // (the queue read before the engine: see `run_cycle`).
            let queued = self.motion.queued();
            let running = self.motion.engine(|e, _| e.current().is_some());
            if running || queued > 0 || !self.accounting.in_queue.is_empty() {
                return false;
            }
            if let Some(entry) = self.lookahead.pending.pop_front() {
                self.start_cycle(entry.command, index, cycle);
            }
            return true;
        }
        let exit = head_exit(&self.lookahead.pending);
        let successor_arrived_after_head = successor_arrived(&self.lookahead.pending);
        let Some(entry) = self.lookahead.pending.pop_front() else {
            return false;
        };
        let cfg = self.engine_cfg();
        let seg = match entry.item {
            Item::Linear {
                mut mv,
                length,
                laser,
                feed,
                cap,
                rapid,
            } => {
                self.converted_speed(mv.index, feed, cap, rapid);
                if !successor_arrived_after_head && mv.limits.v_exit > 0.0 {
                    // The host said more follows, and it has not arrived: stop in time.
                    self.accounting.starved = self.accounting.starved.wrapping_add(1);
                }
                mv.limits.v_exit = exit;
                mv.v_entry = mv.v_entry.min(self.lookahead.planned_exit);
                let seg = plan_linear(&cfg, self.lookahead.planned, &mv).or_else(|_| {
                    // Checked when received, so this does not happen; still, never run on
                    // from a speed it cannot stop from.
                    mv.limits.v_exit = 0.0;
                    plan_linear(&cfg, self.lookahead.planned, &mv)
                });
                self.lookahead.planned_velocity = [0; AXES];
                match seg {
                    Ok(mut s) => {
                        self.lookahead.planned_exit = s.resume.v_exit;
                        s.laser = laser.map(|duty| {
                            laser_scale(duty, &mv, length, self.lookahead.planned, &cfg)
                        });
                        s
                    }
                    Err(_) => {
                        self.lookahead.planned_exit = 0.0;
                        Segment::marker(mv.index, mv.target)
                    }
                }
            }
            Item::Joint {
                index,
                target,
                v_end,
                duration_s,
                ..
            } => {
                let seg = plan_cubic(
                    &cfg,
                    index,
                    self.lookahead.planned,
                    self.lookahead.planned_velocity,
                    target,
                    v_end,
                    duration_s,
                )
                .unwrap_or_else(|_| Segment::marker(index, target));
                self.lookahead.planned_velocity = per_tick(&v_end, cfg.profile_hz());
                self.lookahead.planned_exit = 0.0;
                seg
            }
            Item::Tool { index, at, set } => {
                let mut seg = Segment::marker(index, at);
                seg.tool = Some(set);
                seg
            }
            Item::Cycle { index, .. } => Segment::marker(index, self.lookahead.tail),
            Item::Wait {
                index,
                at,
                ticks,
                microstep,
                timing,
            } => {
                let mut seg = Segment::marker(index, at);
                seg.timing = timing;
                seg.ticks[1] = ticks;
                seg.microstep = microstep;
                self.lookahead.planned_velocity = [0; AXES];
                self.lookahead.planned_exit = 0.0;
                seg
            }
        };
        if self.motion.enqueue(seg).is_err() {
            return false; // cannot happen: room was checked above
        }
        let ticks = seg.ticks.iter().fold(0u32, |a, &t| a.saturating_add(t));
        let _ = self
            .accounting
            .in_queue
            .push_back((entry.command, ticks, seg.index));
        match entry.item {
            // A tool marker takes no time: the DC joints run on through it.
            Item::Tool { .. } => {}
            Item::Joint { dc, .. } => self.joints.converted(seg.index, ticks, dc.as_ref()),
            _ => self.joints.converted(seg.index, ticks, None),
        }
        self.lookahead.planned = core::array::from_fn(|k| i64::from(seg.target[k]) << 32);
        true
    }

    /// Ticks of motion converted and not yet run.
    fn buffered_ticks(&mut self) -> u64 {
        let (left, running) = self
            .motion
            .engine(|e, _| (e.ticks_left(), e.current().is_some()));
        let queued: u64 = self
            .accounting
            .in_queue
            .iter()
            .skip(usize::from(running))
            .map(|&(_, t, _)| u64::from(t))
            .sum();
        left + queued
    }

    /// Keeps the engine supplied: converts pending commands while it has less than
    /// [`LEAD_MS`] of motion left (not while a hold is in progress).
    pub(super) fn feed(&mut self) {
        let state = self.motion.engine(|e, _| e.state());
        if !matches!(state, EngineState::Idle | EngineState::Running) {
            return;
        }
        let lead = u64::from(self.engine_cfg().profile_hz()) * u64::from(LEAD_MS) / 1000;
        while !self.lookahead.pending.is_empty() && self.buffered_ticks() < lead {
            if self.waits_to_start() {
                break;
            }
            if !self.convert_head() {
                break;
            }
        }
    }

    /// A machine at rest does not start a move whose successor was promised and has not come,
    /// for up to [`START_WAIT_MS`]: the move then runs into the next one instead of stopping
    /// at its end. (Once moving, the queue's own lead covers the link's gaps.)
    fn waits_to_start(&mut self) -> bool {
        let promised = self
            .lookahead
            .pending
            .front()
            .is_some_and(|e| e.item.promises_successor());
        if !promised
            || successor_arrived(&self.lookahead.pending)
            || self.lookahead.planned_exit > 0.0
        {
            self.start_wait = None;
            return false;
        }
        // At rest: nothing converted is left to run (markers take no time).
        if self.buffered_ticks() > 0 {
            return false;
        }
        let since = *self.start_wait.get_or_insert(self.now_ms);
        self.now_ms.saturating_sub(since) < u64::from(START_WAIT_MS)
    }

    pub(super) fn configure(&mut self, index: u32, c: &AxisConfig) -> Result<(), ErrorCode> {
        let k = usize::from(c.axis.0);
        if k >= AXES {
            return Err(ErrorCode::NoSuchAxis);
        }
        if paw_plan::Microstep::new(u32::from(c.microstep)).is_err() {
            return Err(ErrorCode::InvalidMicrostep);
        }
        let old = self.axes[k];
        let new = AxisSettings::from_config(c, old.driver).ok_or(ErrorCode::OutOfRange)?;
        if !new.driver.supports(new.microstep.log2()) {
            return Err(ErrorCode::UnsupportedMicrostep);
        }
        let ticks = |a: &AxisSettings| a.timing.ticks(self.cfg.tick_hz);
        let timing = (ticks(&new) != ticks(&old)).then(|| TimingChange {
            axis: k as u8,
            timing: ticks(&new),
        });
        let microstep = new.microstep != old.microstep || new.driver != old.driver;
        if microstep || timing.is_some() {
            if self.lookahead.pending.is_full() {
                return Err(ErrorCode::QueueFull);
            }
            let shift = new.microstep.log2() as i8 - old.microstep.log2() as i8;
            let mut at = self.lookahead.tail;
            // The marker ends on the rescaled position, so planning continues from it.
            at[k] = if shift >= 0 {
                at[k] << shift
            } else {
                (at[k] + ((1 << -shift) >> 1)) >> -shift
            };
            let change = MicrostepChange {
                axis: k as u8,
                shift,
                levels: new.pin_levels(),
            };
            self.wait(index, 0, microstep.then_some((change, at)), timing)?;
        }
        self.axes[k] = new;
        self.engine = super::engine_of(self.cfg.tick_hz, &self.axes);
        Ok(())
    }

    pub(super) fn targets(&self, um: &[i32; AXES]) -> Result<[i32; AXES], ErrorCode> {
        let mut steps = [0; AXES];
        for k in 0..AXES {
            let machine = i64::from(um[k]) + self.lookahead.offset[k];
            let machine = i32::try_from(machine).map_err(|_| ErrorCode::OutOfRange)?;
            if let Some((lo, hi)) = self.axes[k].soft_limits {
                if machine < lo || machine > hi {
                    return Err(ErrorCode::SoftLimit);
                }
            }
            // Machine coordinates count from the homed origin (power-on until homed).
            let counted = i64::from(machine) + self.lookahead.origin[k];
            let counted = i32::try_from(counted).map_err(|_| ErrorCode::OutOfRange)?;
            steps[k] = self.axes[k]
                .to_steps(counted)
                .ok_or(ErrorCode::OutOfRange)?;
        }
        Ok(steps)
    }

    /// An absolute move (`Command::Move`).
    pub(super) fn absolute(&mut self, index: u32, m: &WireMove) -> Result<(), ErrorCode> {
        let entry = f32::from(m.entry) / 255.0 * m.feed as f32 / 60_000.0;
        self.linear(index, m.target, m.feed, m.ramp, entry, m.exit)
    }

    /// A batch of delta moves (`Command::Moves`): each its own command index, in order; the
    /// first refused one ends the batch.
    pub(super) fn batch(&mut self, index: u32, b: &MoveBatch) -> Result<(), ErrorCode> {
        if b.moves.is_empty() {
            return Err(ErrorCode::OutOfRange);
        }
        if self.lookahead.pending.capacity() - self.lookahead.pending.len() < b.moves.len() {
            return Err(ErrorCode::QueueFull);
        }
        let feed = b.feed.unwrap_or(self.lookahead.feed);
        for (i, m) in b.moves.iter().enumerate() {
            let mut target = self.lookahead.reference;
            self.session.refused_index = index.wrapping_add(i as u32);
            for (t, d) in target.iter_mut().zip(m.delta) {
                *t = t.checked_add(d).ok_or(ErrorCode::OutOfRange)?;
            }
            let entry = self.lookahead.last_exit_cap;
            self.linear(
                index.wrapping_add(i as u32),
                target,
                feed,
                b.ramp,
                entry,
                m.exit,
            )?;
        }
        Ok(())
    }

    /// Resolves one linear move's limits and queues it. `entry` is the cap on its entry speed
    /// (mm/s), `exit` the junction cap into the next as a 1/255 fraction of `feed`.
    fn linear(
        &mut self,
        index: u32,
        target_um: [Micrometres; AXES],
        feed_milli: u32,
        ramp: u8,
        entry: f32,
        exit: u8,
    ) -> Result<(), ErrorCode> {
        if feed_milli == 0 {
            return Err(ErrorCode::OutOfRange);
        }
        let target = self.targets(&target_um)?;
        let (mut limits, length, cap) =
            self.limits(self.lookahead.tail, target, feed_milli, ramp)?;
        let feed = feed_milli as f32 / 60_000.0;
        let rapid = self.lookahead.rapid_mode;
        limits.v_max = overridden(feed, cap, self.lookahead.override_pct(rapid));
        let exit_cap = (feed * f32::from(exit) / 255.0).min(limits.v_max);
        let mv = LinearMove {
            index: self.accounting.queued,
            target,
            limits: Resume {
                v_exit: exit_cap,
                ..limits
            },
            v_entry: entry.min(limits.v_max),
        };
        let laser = self.lookahead.laser;
        let item = Item::Linear {
            mv,
            length,
            laser,
            feed,
            cap,
            rapid,
        };
        self.push(index, item, target)?;
        self.lookahead.reference = target_um;
        self.lookahead.feed = feed_milli;
        self.lookahead.last_exit_cap = exit_cap;
        Ok(())
    }

    /// A linear move's path limits from `start` to `target` (steps): per-axis feeds and
    /// accelerations, the ramp, the engine's step rate; the path length (mm) and the axes' cap
    /// on the path speed (mm/s), whatever the feed. Refused when the move could not be timed.
    pub(super) fn limits(
        &self,
        start: [i32; AXES],
        target: [i32; AXES],
        feed_milli: u32,
        ramp: u8,
    ) -> Result<(Resume, f32, f32), ErrorCode> {
        if feed_milli == 0 {
            return Err(ErrorCode::OutOfRange);
        }
        let steps: [f32; AXES] = core::array::from_fn(|k| (target[k] - start[k]) as f32);
        let mm: [f32; AXES] = core::array::from_fn(|k| steps[k] * self.axes[k].mm_per_step());
        // Per-axis limits: each moving axis keeps within its own feed and acceleration, for
        // its share of the path (GRBL's rule; paw-plan's, which the host plans with too).
        let max_speed = core::array::from_fn(|k| self.axes[k].max_feed as f32 / 60.0);
        let max_accel = core::array::from_fn(|k| self.axes[k].max_accel as f32);
        let path = paw_plan::path_limits(&mm, 3, &max_speed, &max_accel);
        let max_jerk = core::array::from_fn(|k| self.axes[k].max_jerk as f32);
        let jerk = paw_plan::path_jerk(&path.share, &max_jerk);
        let length = path.length;
        // The path is XYZ; E rides along, unless it moves alone.
        let xyz_moves = mm[..3].iter().any(|&d| d != 0.0);
        let pps: [f32; AXES] = core::array::from_fn(|k| {
            if k < 3 || !xyz_moves {
                self.axes[k].mm_per_step()
            } else {
                0.0
            }
        });
        let v_max = (feed_milli as f32 / 60_000.0).min(path.speed);
        let accel = path.accel.min(1.0e6);
        let accel = if ramp > 0 && length > 0.0 {
            // The seed's ramp: blends of p·tf at cruise V, within the limit.
            let p = (f32::from(ramp) / 255.0).min(0.5);
            accel.min(paw_plan::ramp_accel(v_max, p, length))
        } else {
            accel
        };
        // The longest this move can take (from rest to rest at the engine's step rate).
        let cfg = self.engine_cfg();
        let v = (0..AXES)
            .filter(|&k| steps[k] != 0.0 && length > 0.0)
            .map(|k| cfg.max_step_rate(k) as f32 * length / steps[k].abs())
            .fold(v_max, f32::min);
        let worst = (length / v + v / accel) * cfg.profile_hz() as f32 + 4.0;
        if !(worst < MAX_TICKS) || !(accel > 0.0) {
            return Err(ErrorCode::OutOfRange);
        }
        let limits = Resume {
            v_max,
            accel,
            jerk,
            v_exit: 0.0,
            path_per_step: pps,
        };
        Ok((limits, length, path.speed))
    }

    /// Sets the feed or the rapid override ([`Lookahead::set_override`](super::parts::Lookahead::set_override)):
    /// the moves not yet planned take it at once, the running move within a few profile ticks
    /// (`device/speed.rs`).
    pub(super) fn set_override(&mut self, feed: bool, percent: u8) -> Result<(), ErrorCode> {
        self.lookahead.set_override(feed, percent)
    }

    /// A tool output change in queue order (`Command::Tool`). In laser mode the spindle stays
    /// off at standstill and each move after it carries the power, scaled by its speed.
    pub(super) fn tool(&mut self, index: u32, t: &ToolChange) -> Result<(), ErrorCode> {
        let tool = crate::wire::tool(t.tool);
        if let Tool::Servo(n) = tool {
            if usize::from(n) >= crate::SERVOS {
                return Err(ErrorCode::OutOfRange);
            }
        }
        if t.laser && tool != Tool::Spindle {
            return Err(ErrorCode::OutOfRange);
        }
        let value = if t.laser { 0 } else { t.value };
        let item = Item::Tool {
            index: self.accounting.queued,
            at: self.lookahead.tail,
            set: ToolSet { tool, value },
        };
        self.push(index, item, self.lookahead.tail)?;
        if tool == Tool::Spindle {
            self.lookahead.laser = (t.laser && t.value > 0).then_some(t.value);
        }
        Ok(())
    }

    pub(super) fn joint(&mut self, index: u32, s: &JointSegment) -> Result<(), ErrorCode> {
        if s.duration_us == 0 {
            return Err(ErrorCode::OutOfRange);
        }
        let target = self.targets(&s.end)?;
        let v_end: [f32; AXES] = core::array::from_fn(|k| {
            s.end_velocity[k] as f32 / 1000.0 / self.axes[k].mm_per_step()
        });
        if self.lookahead.pending.is_full() {
            return Err(ErrorCode::QueueFull);
        }
        // Plan it now from where the queue will be, to refuse what cannot run; the segment is
        // planned again, identically, when the engine needs it.
        let cfg = self.engine_cfg();
        let duration_s = s.duration_us as f32 / 1e6;
        let start = core::array::from_fn(|k| i64::from(self.lookahead.tail[k]) << 32);
        let v0 = self.tail_velocity();
        plan_cubic(
            &cfg,
            self.accounting.queued,
            start,
            v0,
            target,
            v_end,
            duration_s,
        )
        .map_err(|_| ErrorCode::OutOfRange)?;
        // Its DC part, when the command right before it carried one.
        let dc = self
            .lookahead
            .segment_joints
            .take()
            .filter(|(i, _)| *i == index.wrapping_sub(1))
            .map(|(_, ends)| ends);
        self.joints.check(dc.as_ref())?;
        let item = Item::Joint {
            index: self.accounting.queued,
            target,
            v_end,
            duration_s,
            dc,
        };
        self.push(index, item, target)?;
        self.joints.received(dc.as_ref());
        self.lookahead.last_exit_cap = 0.0;
        self.lookahead.reference = s.end;
        Ok(())
    }

    /// Axis velocities (2⁻³² steps per tick) at the end of the last received command.
    fn tail_velocity(&self) -> [i64; AXES] {
        // A tool output between two segments does not stop them.
        let last = self
            .lookahead
            .pending
            .iter()
            .rev()
            .find(|e| !matches!(e.item, Item::Tool { .. }));
        match last.map(|e| e.item) {
            Some(Item::Joint { v_end, .. }) => per_tick(&v_end, self.engine_cfg().profile_hz()),
            Some(_) => [0; AXES],
            None => self.lookahead.planned_velocity,
        }
    }

    pub(super) fn hold(&mut self) {
        let cfg = self.engine_cfg();
        let holds = |e: &Engine| {
            !e.hold_pending()
                && !matches!(
                    e.state(),
                    EngineState::Holding
                        | EngineState::Held
                        | EngineState::EStop
                        | EngineState::Alarm
                )
        };
        // A trapezoid's stop is quick to plan (about 1 000 instructions): planned and swapped in
        // one short critical section. A jerk-limited one (about 10 000) from a copy taken in
        // one, its profile run on and the stop planned from there outside any (paw-motion's
        // `engine/ahead.rs`).
        let copy = self.motion.engine(|e, _| {
            if !holds(e) {
                return None;
            }
            if e.current().is_some_and(|c| c.resume.jerk > 0.0) {
                return Some(Ok(e.clone()));
            }
            Some(Err(e.begin_hold(e.stop_now(&cfg))))
        });
        let ahead = match copy {
            None => return,
            Some(Err(interrupted)) => {
                self.held = interrupted;
                return;
            }
            Some(Ok(copy)) => copy,
        };
        let planned = ahead.plan_hold_ahead(&cfg);
        // Handed over in a second one; when the engine no longer fits the copy (the segment
        // ended, a homing move), the stop is planned there from what it has now.
        let held = self.motion.engine(|e, _| {
            if !holds(e) {
                return None;
            }
            if let Some((decel, at)) = planned {
                let interrupted = e.current().copied();
                if e.hold_at(decel, at) {
                    return Some(interrupted);
                }
            }
            let decel = e.stop_now(&cfg);
            Some(e.begin_hold(decel))
        });
        if let Some(interrupted) = held {
            self.held = interrupted;
        }
    }

    pub(super) fn resume(&mut self) {
        // Held means still: the position read here stays valid while the rest is planned
        // outside the critical section.
        let (state, position) = self.motion.engine(|e, _| (e.state(), e.position()));
        if state != EngineState::Held {
            return;
        }
        let rest = self.held.take().and_then(|seg| {
            // A DC joint still on its way: the rest of the segment becomes a rest-to-rest cubic
            // long enough for the DC joints (the steppers' part with it, so they stay together).
            if let Some(seconds) = self.joints.resume_seconds(seg.index) {
                let cfg = self.engine_cfg();
                let cubic = plan_cubic(
                    &cfg,
                    seg.index,
                    position,
                    [0; AXES],
                    seg.target,
                    [0.0; AXES],
                    seconds,
                );
                if let Ok(s) = cubic {
                    return Some(s);
                }
            }
            let mut limits = seg.resume;
            if limits.accel <= 0.0 || limits.v_max <= 0.0 {
                // A joint segment or dwell: finish its position as a plain linear move.
                limits = Resume {
                    v_max: self.axes[0].max_feed as f32 / 60.0,
                    accel: self.axes[0].max_accel as f32,
                    jerk: 0.0,
                    v_exit: 0.0,
                    path_per_step: core::array::from_fn(|k| self.axes[k].mm_per_step()),
                };
            }
            let mv = LinearMove {
                index: seg.index,
                target: seg.target,
                limits,
                v_entry: 0.0,
            };
            // A homing or probing move keeps watching its switches.
            plan_linear(&self.engine_cfg(), position, &mv)
                .ok()
                .map(|s| Segment {
                    watch: seg.watch,
                    ..s
                })
        });
        self.motion.engine(|e, _| e.resume(rest));
    }
}

/// A move's speed limit under an override: its feed (mm/s) at `pct` percent, within the axes'
/// cap on its path speed.
pub(crate) fn overridden(feed: f32, cap: f32, pct: u8) -> f32 {
    (feed * f32::from(pct) / 100.0).min(cap)
}

/// Axis velocities in steps/s as the engine's fixed-point increments (2⁻³² steps per tick).
fn per_tick(v: &[f32; AXES], tick_hz: u32) -> [i64; AXES] {
    core::array::from_fn(|k| (v[k] / tick_hz as f32 * ONE as f32) as i64)
}

/// The speed-following laser power of a planned move: `duty` at its cruise speed. The axis that
/// moves most measures the speed; `k` = duty / (its increment at cruise) × 2³².
fn laser_scale(
    duty: u16,
    mv: &LinearMove,
    length: f32,
    start: [i64; AXES],
    cfg: &paw_motion::EngineConfig,
) -> LaserScale {
    let steps: [f32; AXES] =
        core::array::from_fn(|k| ((i64::from(mv.target[k]) << 32) - start[k]) as f32 / ONE as f32);
    let (axis, most) =
        steps.iter().enumerate().fold(
            (0, 0.0f32),
            |(a, m), (k, s)| if s.abs() > m { (k, s.abs()) } else { (a, m) },
        );
    let per_mm = if length > 0.0 { most / length } else { most };
    // The cruise speed as `plan_linear` plans it: never below the entry.
    let v = mv.limits.v_max.max(mv.v_entry);
    let cruise = v * per_mm / cfg.profile_hz() as f32 * ONE as f32;
    let k = if cruise > 0.0 {
        (f32::from(duty) / cruise * 4_294_967_296.0).min(4_294_967_296.0)
    } else {
        0.0
    };
    LaserScale {
        axis: axis as u8,
        k: k as u64,
    }
}
