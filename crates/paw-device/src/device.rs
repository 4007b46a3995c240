//! The device core.

use heapless::Deque;
#[allow(unused_imports)] // float methods come from here on targets whose core lacks them
use num_traits::Float;
use paw_hal::{StepOutputs, StepTiming, AXES};
use paw_motion::{
    plan_cubic, plan_linear, plan_stop, DiscardMotion, Engine, EngineConfig, EngineState,
    LinearMove, LocalMotion, MicrostepChange, MotionPort, Resume, Segment, ONE,
};
use paw_proto::frame::MAX_FRAME;
use paw_proto::msg::{
    Command, DeviceInfo, ErrorCode, Event, JointSegment, LinearMove as WireMove, MachineState,
    Reply, Status,
};
use paw_proto::{check_handshake, Link, LinkConfig, PROTOCOL_VERSION, SCHEMA_FINGERPRINT};

use crate::axes::AxisSettings;

/// Replies and events waiting for room in the link window.
const OUTBOX: usize = 24;

/// What a board tells the device about itself.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct DeviceConfig {
    /// Real-time interrupt rate, Hz.
    pub tick_hz: u32,
    /// Driver timing.
    pub timing: StepTiming,
    /// Firmware version.
    pub firmware: (u8, u8, u8),
    /// The drivers the board has fitted, per axis: what microstep pins mean until the host
    /// names another driver.
    pub drivers: [paw_hal::Driver; AXES],
}

/// The board application: owns the link, the axis settings, the planner state, the move queue
/// and the step engine.
///
/// The main loop calls [`Device::receive`], [`Device::service`] and [`Device::poll_transmit`];
/// the real-time interrupt calls [`Device::tick`].
pub struct Device<M: MotionPort = LocalMotion> {
    cfg: DeviceConfig,
    link: Link<Reply, Command, 8, 8>,
    axes: [AxisSettings; AXES],
    motion: M,
    /// Exact position after the last queued segment (2⁻³² steps): where the next one starts.
    planned: [i64; AXES],
    /// Axis velocity at the end of the last queued segment (2⁻³² steps per tick).
    planned_velocity: [i64; AXES],
    /// G92 offset: machine µm = logical µm + offset.
    offset: [i64; AXES],
    next_command: u32,
    outbox: Deque<Reply, OUTBOX>,
    held: Option<Segment>,
    handshake_ok: bool,
    /// Indices of the queued segments not yet reported finished, in order.
    in_queue: Deque<u32, { paw_motion::QUEUE + 2 }>,
    /// Engine completions already reported.
    reported: u32,
    /// Segments queued so far: the move index of the step trace, which must not depend on how
    /// many status queries the host interleaved.
    queued: u32,
    /// A command of this session was refused: every later one that would change the motion or
    /// the settings is refused too, until a new hello.
    refused: bool,
}

impl<M: MotionPort> core::fmt::Debug for Device<M> {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("Device")
            .field("next_command", &self.next_command)
            .finish()
    }
}

impl Device<LocalMotion> {
    /// A device with default axis settings, idle at step 0, engine and queue in this thread.
    pub fn new(cfg: DeviceConfig) -> Self {
        Self::with_motion(cfg, LocalMotion::new(Engine::new(cfg.timing)))
    }

    /// The interrupt's work: one engine tick (single-threaded hosts; the firmware ticks its
    /// engine in the interrupt itself).
    pub fn tick<O: StepOutputs>(&mut self, out: &mut O) {
        self.motion.tick(out);
    }
}

impl Device<DiscardMotion> {
    /// A device that validates and plans every command as a board with `cfg` would, and moves
    /// nothing: the one set of rules the host's `paw check` runs before anything is sent.
    pub fn checker(cfg: DeviceConfig) -> Self {
        Self::with_motion(cfg, DiscardMotion::new(Engine::new(cfg.timing)))
    }

    /// What the board would answer to `cmd` after the commands checked before it: `Err` with
    /// the code it would refuse it with.
    pub fn check(&mut self, cmd: Command) -> Result<(), ErrorCode> {
        let index = self.next_command;
        self.next_command = self.next_command.wrapping_add(1);
        self.execute(index, cmd, &mut NoOutputs).map(|_| ())
    }
}

/// Outputs that go nowhere (for [`Device::check`]).
struct NoOutputs;

impl StepOutputs for NoOutputs {
    fn set_step(&mut self, _: usize, _: bool) {}
    fn set_dir(&mut self, _: usize, _: bool) {}
    fn set_enabled(&mut self, _: bool) {}
}

impl<M: MotionPort> Device<M> {
    /// A device driving `motion` (an idle engine and an empty queue).
    pub fn with_motion(cfg: DeviceConfig, motion: M) -> Self {
        Self {
            cfg,
            link: Link::new(LinkConfig::default()),
            axes: core::array::from_fn(|k| AxisSettings {
                driver: cfg.drivers[k],
                ..AxisSettings::default()
            }),
            motion,
            planned: [0; AXES],
            planned_velocity: [0; AXES],
            offset: [0; AXES],
            next_command: 0,
            outbox: Deque::new(),
            held: None,
            handshake_ok: false,
            in_queue: Deque::new(),
            reported: 0,
            queued: 0,
            refused: false,
        }
    }

    /// Drives every axis' microstep-select pins to its divisor: the board calls this once at
    /// boot, before the first step (later changes travel in queue order with the moves).
    pub fn init_outputs<O: StepOutputs>(&self, out: &mut O) {
        for (k, a) in self.axes.iter().enumerate() {
            if let Some(levels) = a.pin_levels() {
                out.set_microstep(k, levels);
            }
        }
    }

    /// The settings of axis `k` (X, Y, Z, E), as the last configuration left them.
    pub fn axis(&self, k: usize) -> Option<&AxisSettings> {
        self.axes.get(k)
    }

    fn engine_cfg(&self) -> EngineConfig {
        EngineConfig {
            tick_hz: self.cfg.tick_hz,
            timing: self.cfg.timing,
        }
    }

    /// Feeds received bytes and executes every command they complete.
    pub fn receive<O: StepOutputs>(&mut self, bytes: &[u8], now_ms: u64, out: &mut O) {
        self.link.handle_bytes(bytes, now_ms);
        if self.link.take_reset() {
            // A new host session: its commands are numbered from 0 again; replies meant for the
            // previous host are dropped. Motion, position and the step trace carry on.
            self.next_command = 0;
            self.outbox.clear();
            self.handshake_ok = false;
        }
        while let Some(cmd) = self.link.recv() {
            let index = self.next_command;
            self.next_command = self.next_command.wrapping_add(1);
            let gated =
                !matches!(cmd, Command::Hello { .. } | Command::QueryStatus) && !cmd.is_urgent();
            let result = if self.refused && gated {
                Err(ErrorCode::AfterRefusal)
            } else {
                self.execute(index, cmd, out)
            };
            if result.is_err() && gated {
                self.refused = true;
            }
            let reply = match result {
                Ok(Some(r)) => r,
                Ok(None) => Reply::Accepted {
                    command: index,
                    free_slots: self.free_slots(),
                },
                Err(code) => Reply::Error {
                    command: index,
                    code,
                },
            };
            self.reply(reply);
        }
    }

    /// Main-loop housekeeping: reports finished moves, pushes queued replies into the link.
    pub fn service(&mut self) {
        // Events may fill the outbox only up to the room kept for replies: the host has at most
        // a link window (8) of commands in flight, each owed exactly one reply.
        let completed = self.motion.engine(|e, _| e.completed());
        while self.reported != completed && self.outbox.len() < OUTBOX - 8 {
            self.reported = self.reported.wrapping_add(1);
            if let Some(index) = self.in_queue.pop_front() {
                let _ = self
                    .outbox
                    .push_back(Reply::Event(Event::MoveFinished { command: index }));
            }
        }
        while self.link.can_send() {
            match self.outbox.pop_front() {
                Some(r) => {
                    let _ = self.link.send(r);
                }
                None => break,
            }
        }
    }

    /// The next frame to write to the host.
    pub fn poll_transmit(&mut self, now_ms: u64, buf: &mut [u8; MAX_FRAME]) -> Option<usize> {
        self.service();
        self.link.poll_transmit(now_ms, buf)
    }

    fn reply(&mut self, r: Reply) {
        // Each command gets one reply and the host keeps at most the link window in flight,
        // so with the room `service` keeps free the outbox cannot overflow with replies.
        let _ = self.outbox.push_back(r);
        self.service();
    }

    /// Free move-queue slots.
    pub fn free_slots(&self) -> u16 {
        (self.motion.capacity() - self.motion.queued()) as u16
    }

    /// The status report.
    pub fn status(&mut self) -> Status {
        let (steps, engine_state, trace_checksum) = self
            .motion
            .engine(|e, _| (e.steps(), e.state(), e.trace_checksum()));
        let queued = self.motion.queued();
        let position = core::array::from_fn(|k| {
            let um = i64::from(self.axes[k].to_um(steps[k])) - self.offset[k];
            um.clamp(i64::from(i32::MIN), i64::from(i32::MAX)) as i32
        });
        let state = match engine_state {
            EngineState::Idle if queued == 0 => MachineState::Idle,
            EngineState::Idle | EngineState::Running => MachineState::Running,
            EngineState::Holding | EngineState::Held => MachineState::Hold,
            EngineState::EStop => MachineState::EStop,
        };
        Status {
            steps,
            position,
            state,
            queue_depth: queued as u16,
            trace_checksum,
        }
    }

    /// The hello reply.
    pub fn info(&self) -> DeviceInfo {
        DeviceInfo {
            firmware: self.cfg.firmware,
            protocol: PROTOCOL_VERSION,
            schema: SCHEMA_FINGERPRINT,
            tick_hz: self.cfg.tick_hz,
            axes: AXES as u8,
            queue_capacity: self.motion.capacity() as u16,
        }
    }

    /// Whether the engine and the queue are both idle.
    pub fn is_idle(&mut self) -> bool {
        let state = self.motion.engine(|e, _| e.state());
        self.motion.queued() == 0
            && matches!(
                state,
                EngineState::Idle | EngineState::EStop | EngineState::Held
            )
    }

    /// The link's counters.
    pub fn link_stats(&self) -> paw_proto::LinkStats {
        self.link.stats()
    }

    fn execute<O: StepOutputs>(
        &mut self,
        index: u32,
        cmd: Command,
        out: &mut O,
    ) -> Result<Option<Reply>, ErrorCode> {
        match cmd {
            Command::Hello { protocol, schema } => {
                check_handshake(protocol, schema).map_err(|_| ErrorCode::VersionMismatch)?;
                self.handshake_ok = true;
                self.refused = false;
                self.motion.engine(|e, _| e.clear_estop(out));
                Ok(Some(Reply::Hello(self.info())))
            }
            Command::QueryStatus => Ok(Some(Reply::Status(self.status()))),
            Command::Motors { enabled } => {
                out.set_enabled(enabled);
                Ok(None)
            }
            Command::EmergencyStop => {
                let (completed, position) = self.motion.engine(|e, queue| {
                    e.estop(out);
                    while queue.next_segment().is_some() {}
                    (e.completed(), e.position())
                });
                self.in_queue.clear();
                self.reported = completed;
                self.held = None;
                self.planned = position;
                self.planned_velocity = [0; AXES];
                Ok(None)
            }
            Command::FeedHold => {
                self.hold();
                Ok(None)
            }
            Command::Resume => {
                self.resume();
                Ok(None)
            }
            _ if self.motion.engine(|e, _| e.state()) == EngineState::EStop => {
                Err(ErrorCode::EStopActive)
            }
            Command::ConfigureAxis(c) => self.configure(index, &c).map(|()| None),
            Command::Move(m) => self.linear(index, &m).map(|()| None),
            Command::Segment(s) => self.joint(index, &s).map(|()| None),
            Command::Dwell { ms } => {
                let ticks = u64::from(ms) * u64::from(self.cfg.tick_hz) / 1000;
                let mut seg = Segment::marker(self.queued, self.planned_steps());
                seg.ticks[1] = u32::try_from(ticks).map_err(|_| ErrorCode::OutOfRange)?;
                self.enqueue(index, seg).map(|()| None)
            }
            Command::SetPosition { position } => {
                // In queue order: the offset applies to the moves planned after it.
                let at = self.planned_steps();
                for k in 0..AXES {
                    self.offset[k] = i64::from(self.axes[k].to_um(at[k])) - i64::from(position[k]);
                }
                Ok(None)
            }
            _ => Err(ErrorCode::OutOfRange),
        }
    }

    fn planned_steps(&self) -> [i32; AXES] {
        core::array::from_fn(|k| ((self.planned[k] + ONE / 2) >> 32) as i32)
    }

    /// Queues `seg` (whose `index` is the move ordinal) for command `command`.
    fn enqueue(&mut self, command: u32, seg: Segment) -> Result<(), ErrorCode> {
        self.motion.enqueue(seg).map_err(|_| ErrorCode::QueueFull)?;
        let _ = self.in_queue.push_back(command);
        self.queued = self.queued.wrapping_add(1);
        self.planned = core::array::from_fn(|k| i64::from(seg.target[k]) << 32);
        Ok(())
    }

    fn configure(&mut self, index: u32, c: &paw_proto::msg::AxisConfig) -> Result<(), ErrorCode> {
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
        if new.microstep != old.microstep || new.driver != old.driver {
            if self.motion.queued() >= self.motion.capacity() {
                return Err(ErrorCode::QueueFull);
            }
            let shift = new.microstep.log2() as i8 - old.microstep.log2() as i8;
            let mut at = self.planned_steps();
            let mut seg = Segment::marker(self.queued, at);
            seg.microstep = Some(MicrostepChange {
                axis: k as u8,
                shift,
                levels: new.pin_levels(),
            });
            // The marker's own target is the rescaled position, so planning continues from it.
            at[k] = if shift >= 0 {
                at[k] << shift
            } else {
                (at[k] + ((1 << -shift) >> 1)) >> -shift
            };
            seg.target = at;
            self.enqueue(index, seg)?;
        }
        self.axes[k] = new;
        Ok(())
    }

    fn targets(&self, um: &[i32; AXES]) -> Result<[i32; AXES], ErrorCode> {
        let mut steps = [0; AXES];
        for k in 0..AXES {
            let machine = i64::from(um[k]) + self.offset[k];
            let machine = i32::try_from(machine).map_err(|_| ErrorCode::OutOfRange)?;
            if let Some((lo, hi)) = self.axes[k].soft_limits {
                if machine < lo || machine > hi {
                    return Err(ErrorCode::SoftLimit);
                }
            }
            steps[k] = self.axes[k]
                .to_steps(machine)
                .ok_or(ErrorCode::OutOfRange)?;
        }
        Ok(steps)
    }

    fn path_per_step(&self, target: &[i32; AXES]) -> [f32; AXES] {
        let start = self.planned_steps();
        let xyz_moves = (0..3).any(|k| target[k] != start[k]);
        core::array::from_fn(|k| {
            if k < 3 || !xyz_moves {
                self.axes[k].mm_per_step()
            } else {
                0.0
            }
        })
    }

    fn linear(&mut self, index: u32, m: &WireMove) -> Result<(), ErrorCode> {
        if m.feed == 0 {
            return Err(ErrorCode::OutOfRange);
        }
        let target = self.targets(&m.target)?;
        let pps = self.path_per_step(&target);
        let start = self.planned_steps();
        // The slowest limit of the axes that move.
        let moving = (0..AXES).filter(|&k| target[k] != start[k]);
        let (mut max_feed, mut max_accel) = (u32::MAX, u32::MAX);
        for k in moving {
            max_feed = max_feed.min(self.axes[k].max_feed);
            max_accel = max_accel.min(self.axes[k].max_accel);
        }
        let feed = m.feed.min(max_feed) as f32 / 60.0;
        let mut accel = max_accel.min(1_000_000) as f32;
        let dist = {
            let d2: f32 = (0..AXES)
                .map(|k| ((target[k] - start[k]) as f32 * pps[k]).powi(2))
                .sum();
            d2.sqrt()
        };
        if m.ramp > 0 && dist > 0.0 {
            // The seed's ramp: blends of p·tf at cruise V, a = V²(1 − p)/(p D), within the limit.
            let p = (f32::from(m.ramp) / 255.0).min(0.5);
            accel = accel.min(feed * feed * (1.0 - p) / (p * dist));
        }
        let frac = |x: u8| feed * f32::from(x) / 255.0;
        let limits = Resume {
            v_max: feed,
            accel,
            v_exit: frac(m.exit),
            path_per_step: pps,
        };
        let mv = LinearMove {
            index: self.queued,
            target,
            limits,
            v_entry: frac(m.entry),
        };
        if self.motion.queued() >= self.motion.capacity() {
            return Err(ErrorCode::QueueFull);
        }
        let seg = plan_linear(&self.engine_cfg(), self.planned, &mv)
            .map_err(|_| ErrorCode::OutOfRange)?;
        self.enqueue(index, seg)?;
        self.planned_velocity = [0; AXES];
        Ok(())
    }

    fn joint(&mut self, index: u32, s: &JointSegment) -> Result<(), ErrorCode> {
        if s.duration_us == 0 {
            return Err(ErrorCode::OutOfRange);
        }
        let target = self.targets(&s.end)?;
        let v_end: [f32; AXES] = core::array::from_fn(|k| {
            s.end_velocity[k] as f32 / 1000.0 / self.axes[k].mm_per_step()
        });
        if self.motion.queued() >= self.motion.capacity() {
            return Err(ErrorCode::QueueFull);
        }
        let cfg = self.engine_cfg();
        let seg = plan_cubic(
            &cfg,
            self.queued,
            self.planned,
            self.planned_velocity,
            target,
            v_end,
            s.duration_us as f32 / 1e6,
        )
        .map_err(|_| ErrorCode::OutOfRange)?;
        self.enqueue(index, seg)?;
        self.planned_velocity =
            core::array::from_fn(|k| (v_end[k] / cfg.tick_hz as f32 * ONE as f32) as i64);
        Ok(())
    }

    fn hold(&mut self) {
        let cfg = self.engine_cfg();
        // One short critical section: read the motion and swap in its deceleration together.
        let held = self.motion.engine(|e, _| {
            if matches!(
                e.state(),
                EngineState::Holding | EngineState::Held | EngineState::EStop
            ) {
                return None;
            }
            let v = e.velocity();
            let decel = e.current().map(|cur| plan_stop(&cfg, v, cur));
            Some(e.begin_hold(decel))
        });
        if let Some(interrupted) = held {
            self.held = interrupted;
        }
    }

    fn resume(&mut self) {
        // Held means still: the position read here stays valid while the rest is planned
        // outside the critical section.
        let (state, position) = self.motion.engine(|e, _| (e.state(), e.position()));
        if state != EngineState::Held {
            return;
        }
        let rest = self.held.take().and_then(|seg| {
            let mut limits = seg.resume;
            if limits.accel <= 0.0 || limits.v_max <= 0.0 {
                // A joint segment or dwell: finish its position as a plain linear move.
                limits = Resume {
                    v_max: self.axes[0].max_feed as f32 / 60.0,
                    accel: self.axes[0].max_accel as f32,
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
            plan_linear(&self.engine_cfg(), position, &mv).ok()
        });
        self.motion.engine(|e, _| e.resume(rest));
    }
}
