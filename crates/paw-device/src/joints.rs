//! DC joints: the seed's step 8 ("send to the joint PID at 300 Hz") on the board.
//!
//! A DC joint is a motor on an H-bridge with a quadrature encoder. The host sends its part of a
//! joint-space segment ([`JointEnds`]) with the steppers' part; when the device converts the
//! segment for the engine it keeps the joint's cubic here, tied to that engine segment. The main
//! loop calls [`Joints::control`] every round; at each joint's rate (300 Hz by default) it reads
//! the encoder, samples the cubic at the engine's own time into the running segment — so the
//! DC joints and the steppers follow one clock — and runs paw-plan's [`Pid`], whose torque goes
//! to the bridge as a duty. Floats, in the main loop only; the interrupt never sees a joint.

use heapless::Deque;
#[allow(unused_imports)] // float methods come from here on targets whose core lacks them
use num_traits::Float;
use paw_hal::{DcJoints, FULL_DUTY, JOINTS};
use paw_motion::EngineState;
use paw_plan::{Cubic, Pid, PidGains, Trajectory};
use paw_proto::msg::{ErrorCode, JointConfig, JointEnds, JointStatus};

/// A held joint segment's rest runs at this mean speed on the DC joints, degrees/s.
const RESUME_DEG_PER_S: f32 = 30.0;
/// And takes at least this long, s.
const RESUME_MIN_S: f32 = 0.25;

/// References held: one per converted segment not yet finished (the engine's queue and the one
/// running).
const REFS: usize = paw_motion::QUEUE + 2;

/// One joint's settings, as configured.
#[derive(Debug, Clone, Copy)]
struct Settings {
    degrees_per_count: f32,
    torque: f32,
    /// Step ticks between two updates, × 2¹⁶ (a fractional period, exact on average).
    period: u64,
    limits: Option<(i32, i32)>,
    invert: bool,
}

/// A DC joint's cubic for one engine segment.
#[derive(Debug, Clone, Copy)]
struct Reference {
    /// The engine segment's index ([`paw_motion::Segment::index`]).
    seg: u32,
    /// Its profile ticks.
    ticks: u32,
    /// Angle (degrees) over time from the segment's start, per joint (`None`: it stays at
    /// `end`; finite input always has one).
    cubic: [Option<Cubic<f32>>; JOINTS],
    /// Where each joint ends, degrees.
    end: [f32; JOINTS],
}

/// Where the joints' references stand (see [`Joints::when`]).
#[derive(Debug, Clone, Copy)]
enum When {
    Held,
    Into(f32),
    /// The remainder of a held segment, resumed: this fraction of it done, of so many seconds.
    Resumed(f32, f32),
    Rest,
}

/// What the controller reads of the engine, in one critical section.
#[derive(Debug, Clone, Copy)]
pub(crate) struct EngineView {
    /// Step ticks since start.
    pub ticks: u64,
    /// The running segment's index, its profile ticks and those left, if one runs.
    pub running: Option<(u32, u64, u64)>,
    /// The engine's state.
    pub state: EngineState,
}

/// Every DC joint's loop.
#[derive(Debug)]
pub(crate) struct Joints {
    tick_hz: u32,
    profile_hz: u32,
    settings: [Option<Settings>; JOINTS],
    pid: [Option<Pid<f32>>; JOINTS],
    /// Encoder counts, extended from the counter's wrapping 16 bits.
    counts: [i32; JOINTS],
    raw: [u16; JOINTS],
    /// End (mdeg, mdeg/s) of the last received segment's joint part: where the next starts.
    received: [(i32, i32); JOINTS],
    /// End (degrees, degrees/s) of the last converted one.
    converted: [(f32, f32); JOINTS],
    refs: Deque<Reference, REFS>,
    /// Where the reference stands while no segment of it runs, degrees.
    rest: [f32; JOINTS],
    /// The reference at the last update (held through a feed hold), degrees.
    last_ref: [f32; JOINTS],
    /// The measured angle and the step tick at the last update, per joint.
    last: [(f32, u64); JOINTS],
    /// The next update's step tick × 2¹⁶, per joint.
    next: [u64; JOINTS],
    tracking: [f32; JOINTS],
    peak: [f32; JOINTS],
    updates: [u32; JOINTS],
    /// Where the joints stood when a held segment's remainder began, degrees.
    resumed_from: Option<[f32; JOINTS]>,
}

impl Joints {
    /// No joint configured; `tick_hz` and `profile_hz` are the engine's rates.
    pub(crate) fn new(tick_hz: u32, profile_hz: u32) -> Self {
        Self {
            tick_hz,
            profile_hz,
            settings: [None; JOINTS],
            pid: [None; JOINTS],
            counts: [0; JOINTS],
            raw: [0; JOINTS],
            received: [(0, 0); JOINTS],
            converted: [(0.0, 0.0); JOINTS],
            refs: Deque::new(),
            rest: [0.0; JOINTS],
            last_ref: [0.0; JOINTS],
            last: [(0.0, 0); JOINTS],
            next: [0; JOINTS],
            tracking: [0.0; JOINTS],
            peak: [0.0; JOINTS],
            updates: [0; JOINTS],
            resumed_from: None,
        }
    }

    /// Configures a joint (refused while any joint segment is queued): it holds where its
    /// encoder says it is.
    pub(crate) fn configure<O: DcJoints>(
        &mut self,
        c: &JointConfig,
        now: u64,
        out: &mut O,
    ) -> Result<(), ErrorCode> {
        let j = usize::from(c.joint);
        if j >= JOINTS {
            return Err(ErrorCode::NoSuchAxis);
        }
        let ok = |v: f32| v.is_finite() && v > 0.0;
        let limits_ok = c.limits.is_none_or(|(lo, hi)| lo < hi);
        if c.counts_per_rev == 0
            || !ok(c.torque)
            || !(1..=10_000).contains(&c.rate_hz)
            || !limits_ok
        {
            return Err(ErrorCode::OutOfRange);
        }
        let pid = Pid::new(PidGains {
            kp: c.kp,
            ki: c.ki,
            kd: c.kd,
            out_min: -c.torque,
            out_max: c.torque,
        })
        .map_err(|_| ErrorCode::OutOfRange)?;
        if !self.refs.is_empty() {
            return Err(ErrorCode::Busy);
        }
        let period = (u64::from(self.tick_hz) << 16) / u64::from(c.rate_hz);
        self.settings[j] = Some(Settings {
            degrees_per_count: 360.0 / c.counts_per_rev as f32,
            torque: c.torque,
            period,
            limits: c.limits,
            invert: c.invert,
        });
        self.pid[j] = Some(pid);
        self.raw[j] = out.encoder(j);
        let q = self.angle(j);
        self.rest[j] = q;
        self.last_ref[j] = q;
        self.converted[j] = (q, 0.0);
        self.received[j] = ((q * 1000.0).round() as i32, 0);
        self.last[j] = (q, now);
        self.next[j] = (now << 16) + period;
        Ok(())
    }

    /// Joint `j`'s angle from its encoder, degrees.
    fn angle(&self, j: usize) -> f32 {
        match self.settings[j] {
            Some(s) => {
                let c = if s.invert {
                    -self.counts[j]
                } else {
                    self.counts[j]
                };
                c as f32 * s.degrees_per_count
            }
            None => 0.0,
        }
    }

    /// Whether a segment's joint part can run: every joint it moves is configured and ends
    /// within its limits.
    pub(crate) fn check(&self, ends: Option<&JointEnds>) -> Result<(), ErrorCode> {
        let Some(e) = ends else { return Ok(()) };
        for j in 0..JOINTS {
            match self.settings[j] {
                None if e.end[j] != self.received[j].0 || e.end_velocity[j] != 0 => {
                    return Err(ErrorCode::NoSuchAxis)
                }
                Some(Settings {
                    limits: Some((lo, hi)),
                    ..
                }) if !(lo..=hi).contains(&e.end[j]) => return Err(ErrorCode::SoftLimit),
                _ => {}
            }
        }
        Ok(())
    }

    /// A segment was queued: its joint part (none: the joints stay) is where the next starts.
    pub(crate) fn received(&mut self, ends: Option<&JointEnds>) {
        for j in 0..JOINTS {
            self.received[j] = match ends {
                Some(e) => (e.end[j], e.end_velocity[j]),
                None => (self.received[j].0, 0),
            };
        }
    }

    /// Engine segment `seg` of `ticks` profile ticks was converted; `ends` is its joint part.
    pub(crate) fn converted(&mut self, seg: u32, ticks: u32, ends: Option<&JointEnds>) {
        let Some(e) = ends else {
            self.converted = self.converted.map(|(q, _)| (q, 0.0));
            return;
        };
        let duration = ticks.max(1) as f32 / self.profile_hz as f32;
        let end: [(f32, f32); JOINTS] =
            core::array::from_fn(|j| (e.end[j] as f32 / 1000.0, e.end_velocity[j] as f32 / 1000.0));
        let cubic = core::array::from_fn(|j| {
            let ((q0, v0), (q1, v1)) = (self.converted[j], end[j]);
            Cubic::new(0.0, duration, q0, q1, v0, v1).ok()
        });
        self.converted = end;
        let r = Reference {
            seg,
            ticks,
            cubic,
            end: end.map(|e| e.0),
        };
        if self.refs.push_back(r).is_err() {
            // Cannot happen (one per converted segment); never run a stale one instead.
            self.refs.clear();
        }
    }

    /// How long the DC joints need to finish engine segment `seg` from where a feed hold left
    /// them (a rest-to-rest cubic at [`RESUME_DEG_PER_S`] on average, at least
    /// [`RESUME_MIN_S`]); `None` when it carries no DC joint's part.
    pub(crate) fn resume_seconds(&self, seg: u32) -> Option<f32> {
        let r = self.refs.front().filter(|r| r.seg == seg)?;
        let far = (0..JOINTS)
            .filter(|&j| self.settings[j].is_some())
            .map(|j| (r.end[j] - self.last_ref[j]).abs())
            .fold(0.0f32, f32::max);
        Some((far / RESUME_DEG_PER_S).max(RESUME_MIN_S))
    }

    /// Engine segment `seg` finished: its references (and any before it) are done.
    pub(crate) fn finished(&mut self, seg: u32) {
        while let Some(r) = self.refs.front() {
            if (seg.wrapping_sub(r.seg) as i32) < 0 {
                break;
            }
            self.rest = r.end;
            self.refs.pop_front();
            self.resumed_from = None;
        }
    }

    /// The queue was dropped (e-stop, alarm, abort): every joint stays where its reference is.
    pub(crate) fn drop_queue(&mut self) {
        self.refs.clear();
        self.resumed_from = None;
        self.rest = self.last_ref;
        for j in 0..JOINTS {
            self.converted[j] = (self.rest[j], 0.0);
            self.received[j] = ((self.rest[j] * 1000.0).round() as i32, 0);
        }
    }

    /// The step tick of the next update due, if any joint is configured.
    pub(crate) fn next_due(&self) -> Option<u64> {
        (0..JOINTS)
            .filter(|&j| self.settings[j].is_some())
            .map(|j| self.next[j].div_ceil(1 << 16))
            .min()
    }

    /// Where the references stand at the engine's time: held (a feed hold), `t` seconds into
    /// the front reference, or at rest.
    fn when(&mut self, e: &EngineView) -> When {
        if matches!(e.state, EngineState::Holding | EngineState::Held) {
            return When::Held;
        }
        if let Some((seg, total, left)) = e.running {
            self.finished(seg.wrapping_sub(1));
            if let Some(r) = self.refs.front().filter(|r| r.seg == seg) {
                if total == u64::from(r.ticks) {
                    let done = u64::from(r.ticks).saturating_sub(left) as f32;
                    return When::Into(done / self.profile_hz as f32);
                }
                // A feed hold stopped the segment and the resume runs its remainder as a
                // move of its own: the joints go from where they were held to the end in it.
                if self.resumed_from.is_none() {
                    self.resumed_from = Some(self.last_ref);
                }
                let seconds = total.max(1) as f32 / self.profile_hz as f32;
                return When::Resumed(1.0 - left as f32 / total.max(1) as f32, seconds);
            }
        }
        When::Rest
    }

    /// Joint `j`'s reference (degrees, degrees/s) at `when`.
    fn reference(&self, j: usize, when: When) -> (f32, f32) {
        match (when, self.refs.front()) {
            (When::Held, _) => (self.last_ref[j], 0.0),
            (When::Resumed(f, seconds), Some(r)) => {
                // Rest to rest: 3f² − 2f³ of the way, its rate 6f(1 − f) / duration.
                let from = self.resumed_from.map_or(r.end[j], |q| q[j]);
                let d = r.end[j] - from;
                (
                    from + d * f * f * (3.0 - 2.0 * f),
                    d * 6.0 * f * (1.0 - f) / seconds,
                )
            }
            (When::Into(t), Some(r)) => match &r.cubic[j] {
                Some(c) => {
                    let s = c.at(t);
                    (s.q, s.qd)
                }
                None => (r.end[j], 0.0),
            },
            _ => (self.rest[j], 0.0),
        }
    }

    /// Runs every joint's update that is due at the engine's time: encoder, reference, PID,
    /// bridge. Stopped engines (e-stop, alarm) drive nothing.
    pub(crate) fn control<O: DcJoints>(&mut self, e: &EngineView, out: &mut O) {
        let due = |j: usize, next: &[u64; JOINTS]| e.ticks << 16 >= next[j];
        if !(0..JOINTS).any(|j| self.settings[j].is_some() && due(j, &self.next)) {
            return;
        }
        let when = self.when(e);
        for j in 0..JOINTS {
            if self.settings[j].is_some() && due(j, &self.next) {
                self.update(j, when, e, out);
            }
        }
    }

    /// Joint `j`'s update (one copy of the code for every joint: it is the board's largest
    /// float work, and small flash matters on a Cortex-M0+).
    #[inline(never)]
    fn update<O: DcJoints>(&mut self, j: usize, when: When, e: &EngineView, out: &mut O) {
        let Some(s) = self.settings[j] else { return };
        let (qd, vd) = self.reference(j, when);
        // The next update one period on; a main loop that fell behind by more starts over.
        self.next[j] = (self.next[j] + s.period).max((e.ticks << 16) + 1);
        let raw = out.encoder(j);
        self.counts[j] =
            self.counts[j].wrapping_add(i32::from(raw.wrapping_sub(self.raw[j]) as i16));
        self.raw[j] = raw;
        let q = self.angle(j);
        let (q_prev, t_prev) = self.last[j];
        let dt = e.ticks.wrapping_sub(t_prev) as f32 / self.tick_hz as f32;
        self.last[j] = (q, e.ticks);
        self.last_ref[j] = qd;
        self.updates[j] = self.updates[j].wrapping_add(1);
        let err = qd - q;
        self.tracking[j] = err;
        let Some(pid) = self.pid[j].as_mut() else {
            return;
        };
        if matches!(e.state, EngineState::EStop | EngineState::Alarm) || !(dt > 0.0) {
            pid.reset();
            out.set_drive(j, 0);
            return;
        }
        self.peak[j] = self.peak[j].max(err.abs());
        let v = (q - q_prev) / dt;
        let rad = core::f32::consts::PI / 180.0;
        let torque = pid
            .update((qd * rad, vd * rad), (q * rad, v * rad), dt)
            .unwrap_or(0.0);
        let duty = (torque / s.torque * f32::from(FULL_DUTY)).round() as i32;
        out.set_drive(j, duty);
    }

    /// Joint `joint`'s status (millidegrees); `None` beyond the board's joints.
    pub(crate) fn status(&self, joint: u8) -> Option<JointStatus> {
        let j = usize::from(joint);
        let mdeg = |d: f32| (d * 1000.0).round() as i32;
        let configured = self.settings.get(j)?.is_some();
        Some(JointStatus {
            joint,
            configured,
            angle: mdeg(self.angle(j)),
            tracking: mdeg(self.tracking[j]),
            peak: (self.peak[j] * 1000.0).round() as u32,
            updates: self.updates[j],
        })
    }

    /// A new session: the peak errors and update counts start over.
    pub(crate) fn new_session(&mut self) {
        self.peak = [0.0; JOINTS];
        self.updates = [0; JOINTS];
    }
}
