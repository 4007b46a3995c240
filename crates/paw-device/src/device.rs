//! The device core: the link, the commands, the status. The motion half (limits, the pending
//! queue, conversion to engine segments, hold and resume) is in `motion`.

mod buttons;
mod cycle;
mod dc;
mod motion;
mod parts;
mod shaping;
mod speed;
mod watchdog;

pub(crate) use cycle::Cycle;

#[allow(unused_imports)] // float methods come from here on targets whose core lacks them
use num_traits::Float;
use paw_hal::{DcJoints, IsrIo, NoPins, StepTiming, AXES};
use paw_motion::{
    DiscardMotion, Engine, EngineConfig, EngineState, LocalMotion, MotionPort, Segment,
};
use paw_proto::frame::MAX_FRAME;
use paw_proto::msg::{Command, DeviceInfo, ErrorCode, Event, MachineState, Reply, Status};
use paw_proto::{check_handshake, PROTOCOL_VERSION, SCHEMA_FINGERPRINT};

use crate::axes::AxisSettings;
use crate::queue::PENDING;

use parts::{Accounting, Cycles, Lookahead, Session};

/// What a board tells the device about itself.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct DeviceConfig {
    /// Real-time (step) interrupt rate, Hz.
    pub tick_hz: u32,
    /// Firmware version.
    pub firmware: (u8, u8, u8),
    /// The drivers the board has fitted, per axis: what microstep pins mean until the host
    /// names another driver.
    pub drivers: [paw_hal::Driver; AXES],
}

impl DeviceConfig {
    /// The fitted drivers' datasheet timing in ticks: what the engine starts with.
    pub fn timing(&self) -> [StepTiming; AXES] {
        core::array::from_fn(|k| self.drivers[k].timing().ticks(self.tick_hz))
    }
}

/// The board application: owns the link, the axis settings, the planner state, the move queue
/// and the step engine.
///
/// The main loop calls [`Device::receive`], [`Device::service`] and [`Device::poll_transmit`];
/// the real-time interrupt calls [`Device::tick`].
pub struct Device<M: MotionPort = LocalMotion> {
    cfg: DeviceConfig,
    axes: [AxisSettings; AXES],
    /// The engine's configuration from the axes' driver timing, kept as the axes change (it is
    /// asked for several times a move).
    engine: EngineConfig,
    motion: M,
    /// The host session: link, outbox, numbering, refusals (`device/parts.rs`).
    session: Session,
    /// The lookahead queue: pending moves, planned pose and speed, overrides, offsets.
    lookahead: Lookahead,
    /// The homing and probing cycles.
    cycles: Cycles,
    /// What was queued and what finished; the starved stops.
    accounting: Accounting,
    /// A hard limit's alarm: the switches that tripped it and the command then executing.
    alarm: Option<(u16, u32)>,
    /// The alarm event is still to be sent.
    alarm_due: bool,
    /// The main loop's clock (from `receive`), ms.
    now_ms: u64,
    /// Since when a move at rest waits for its promised successor.
    start_wait: Option<u64>,
    /// An abort waits for the machine to stand before it drops the queue.
    aborting: bool,
    held: Option<Segment>,
    /// The control buttons the board wires, and those closed at the last look.
    buttons_wired: u16,
    buttons_closed: u16,
    /// The DC joints' loops.
    joints: crate::joints::Joints,
    /// Pending moves are converted only in the main loop's own [`Device::service`] calls,
    /// not in those `receive` and `poll_transmit` make ([`Device::feed_only_in_service`]).
    feed_in_service_only: bool,
}

impl<M: MotionPort> core::fmt::Debug for Device<M> {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("Device")
            .field("next_command", &self.session.next_command)
            .finish()
    }
}

impl Device<LocalMotion> {
    /// A device with default axis settings, idle at step 0, engine and queue in this thread.
    pub fn new(cfg: DeviceConfig) -> Self {
        Self::with_motion(cfg, LocalMotion::new(Engine::with_timing(cfg.timing())))
    }

    /// The interrupt's work: one engine tick (single-threaded hosts; the firmware ticks its
    /// engine in the interrupt itself).
    pub fn tick<O: IsrIo>(&mut self, out: &mut O) {
        self.motion.tick(out);
    }

    /// `n` engine ticks, those where nothing happens skipped at once ([`LocalMotion::run`]);
    /// `clock` is told how many ticks pass before each skip or tick.
    pub fn run<O: IsrIo>(&mut self, out: &mut O, n: u64, clock: impl FnMut(&mut O, u64)) {
        self.motion.run(out, n, clock);
    }
}

impl Device<DiscardMotion> {
    /// A device that validates and plans every command as a board with `cfg` would, and moves
    /// nothing: the one set of rules the host's `paw check` runs before anything is sent.
    pub fn checker(cfg: DeviceConfig) -> Self {
        Self::with_motion(cfg, DiscardMotion::new(Engine::with_timing(cfg.timing())))
    }

    /// What the board would answer to `cmd` after the commands checked before it: `Err` with
    /// the code it would refuse it with.
    pub fn check(&mut self, cmd: Command) -> Result<(), ErrorCode> {
        let index = self.session.next_command;
        self.session.next_command = self.session.next_command.wrapping_add(cmd.indices());
        let r = self.execute(index, cmd, &mut NoPins).map(|_| ());
        // Plan every pending move now, as the board will (with the exit speeds of a board that
        // received nothing more: the slowest it may run them); a cycle ends where it aims.
        while self.convert_head() {
            self.assume_cycle_done();
        }
        self.accounting.in_queue.clear();
        self.lookahead.speeds.clear();
        r
    }
}

/// The engine's configuration on a board ticking at `tick_hz` with these axes.
pub(crate) fn engine_of(tick_hz: u32, axes: &[AxisSettings; AXES]) -> EngineConfig {
    EngineConfig {
        tick_hz,
        timing: core::array::from_fn(|k| axes[k].timing.ticks(tick_hz)),
    }
}

impl<M: MotionPort> Device<M> {
    /// A device driving `motion` (an idle engine and an empty queue).
    pub fn with_motion(cfg: DeviceConfig, motion: M) -> Self {
        let axes = core::array::from_fn(|k| AxisSettings {
            driver: cfg.drivers[k],
            timing: cfg.drivers[k].timing(),
            ..AxisSettings::default()
        });
        Self {
            cfg,
            engine: engine_of(cfg.tick_hz, &axes),
            axes,
            motion,
            session: Session::new(),
            lookahead: Lookahead::new(),
            cycles: Cycles::new(),
            accounting: Accounting::new(),
            alarm: None,
            alarm_due: false,
            now_ms: 0,
            start_wait: None,
            aborting: false,
            held: None,
            buttons_wired: 0,
            buttons_closed: 0,
            joints: crate::joints::Joints::new(cfg.tick_hz, cfg.tick_hz >> paw_motion::SUB_SHIFT),
            feed_in_service_only: false,
        }
    }

    /// Drives every axis' microstep-select pins to its divisor: the board calls this once at
    /// boot, before the first step (later changes travel in queue order with the moves).
    pub fn init_outputs<O: IsrIo>(&self, out: &mut O) {
        for (k, a) in self.axes.iter().enumerate() {
            if let Some(levels) = a.pin_levels() {
                out.set_microstep(k, levels);
            }
        }
    }

    /// Each axis' driver timing as configured (the datasheet's unless the host set it).
    pub fn driver_timing(&self) -> [paw_hal::DriverTiming; AXES] {
        core::array::from_fn(|k| self.axes[k].timing)
    }

    /// The settings of axis `k` (X, Y, Z, E), as the last configuration left them.
    pub fn axis(&self, k: usize) -> Option<&AxisSettings> {
        self.axes.get(k)
    }

    fn engine_cfg(&self) -> EngineConfig {
        self.engine
    }

    /// Feeds received bytes (none is fine: the main loop calls it every round) and executes
    /// the commands they complete, as far as their replies have room.
    #[inline(never)]
    pub fn receive<O: IsrIo + DcJoints>(&mut self, bytes: &[u8], now_ms: u64, out: &mut O) {
        self.now_ms = now_ms;
        self.session.link.handle_bytes(bytes, now_ms);
        if self.session.link.take_reset() {
            // A new host session: its commands are numbered from 0 again; replies meant for the
            // previous host are dropped. Motion, position and the step trace carry on.
            self.session.restart();
            self.accounting.restart();
        }
        // A command is taken from the link only when its reply (and the alarm and finished
        // events a status reply may need ahead of it) has room: the rest wait in
        // the link's inbox, which stops acknowledging when full, so the host slows down and
        // no reply is ever dropped.
        while self.session.has_room() {
            let Some(cmd) = self.session.link.recv() else {
                break;
            };
            self.heard_host();
            let (index, last) = self.session.number(cmd.indices());
            let gated = !matches!(
                cmd,
                Command::Hello { .. }
                    | Command::QueryStatus
                    | Command::QueryProbe
                    | Command::QueryJoint { .. }
            ) && !cmd.is_urgent();
            self.session.refused_index = index;
            let result = if self.session.refused && gated {
                Err(ErrorCode::AfterRefusal)
            } else {
                self.execute(index, cmd, out)
            };
            if result.is_err() && gated {
                self.session.refused = true;
            }
            let reply = match result {
                Ok(Some(r)) => r,
                Ok(None) => {
                    self.session.advertised = self.free_slots();
                    Reply::Accepted {
                        command: last,
                        free_slots: self.session.advertised,
                    }
                }
                Err(code) => Reply::Error {
                    command: self.session.refused_index,
                    code,
                },
            };
            self.reply(reply);
        }
    }

    /// Main-loop housekeeping: feeds the engine from the pending queue, reports finished
    /// moves, pushes queued replies into the link.
    pub fn service(&mut self) {
        self.housekeep(true);
    }

    /// Whether only the main loop's own [`Device::service`] calls convert pending moves into
    /// segments — not the housekeeping `receive` and `poll_transmit` do as bytes come and go.
    /// A board in virtual time sets it: a move's exit speed depends on the moves queued behind
    /// it when it is converted, and that then depends on the commands alone, not on how far
    /// the host's bytes had arrived when the board answered.
    pub fn feed_only_in_service(&mut self, yes: bool) {
        self.feed_in_service_only = yes;
    }

    /// [`Device::service`], from inside `receive` and `poll_transmit`.
    fn service_link(&mut self) {
        self.housekeep(!self.feed_in_service_only);
    }

    fn housekeep(&mut self, feed: bool) {
        self.account_finished();
        self.check_alarm();
        self.finish_abort();
        self.run_cycle();
        if feed {
            self.feed();
        }
        self.follow_override();
        self.watchdog();
        while self.session.link.can_send() {
            let r = match self.session.outbox.pop_front() {
                Some(r) => r,
                None if self.alarm_due => {
                    self.alarm_due = false;
                    self.alarm_event()
                }
                None if self.cycles.event.is_some() => match self.cycles.event.take() {
                    Some(e) => Reply::Event(e),
                    None => break,
                },
                // One event stands for every command finished since the last: the link never
                // carries more of them than it has room for.
                None => match self.accounting.finished_event().or_else(|| self.room()) {
                    Some(r) => r,
                    None => break,
                },
            };
            let _ = self.session.link.send(r);
        }
    }

    /// A `Room` event when a batch's worth of slots (or the whole queue) has come free since
    /// the host was last told: a streaming host need not ask.
    fn room(&mut self) -> Option<Reply> {
        let free = self.free_slots();
        let grown = free
            >= self
                .session
                .advertised
                .saturating_add(paw_proto::msg::BATCH as u16)
            || (self.lookahead.pending.is_empty() && free > self.session.advertised);
        if !self.session.handshake_ok || !grown || !self.session.outbox.is_empty() {
            return None;
        }
        self.session.advertised = free;
        Some(Reply::Event(Event::Room {
            command: self.session.last_numbered(),
            free_slots: free,
        }))
    }

    fn alarm_event(&self) -> Reply {
        let (switches, command) = self.alarm.unwrap_or((0, 0));
        Reply::Event(Event::Alarm { switches, command })
    }

    /// When the engine tripped a hard limit: note the switches and the command it was
    /// executing, and drop everything queued (nothing of it may run).
    fn check_alarm(&mut self) {
        if self.alarm.is_some() {
            return;
        }
        let (tripped, position) = self.motion.engine(|e, queue| {
            if e.state() != EngineState::Alarm {
                return (0, [0; AXES]);
            }
            while queue.next_segment().is_some() {}
            (e.tripped(), e.position())
        });
        if tripped == 0 {
            return;
        }
        let command = self.accounting.in_queue.front().map_or(0, |c| c.0);
        self.alarm = Some((tripped, command));
        self.alarm_due = true;
        let completed = self.motion.engine(|e, _| e.completed());
        self.drop_queue(completed, position);
    }

    /// Forgets every queued command after the engine dropped its own (e-stop, alarm): planning
    /// starts again from `position`, the engine's exact one, at rest.
    fn drop_queue(&mut self, completed: u32, position: [i64; AXES]) {
        self.accounting.in_queue.clear();
        self.lookahead.speeds.clear();
        self.lookahead.pending.clear();
        self.accounting.reported = completed;
        self.held = None;
        self.cycles.active = None;
        self.joints.drop_queue();
        self.resync(position);
    }

    /// An abort's second half: once the hold has brought the machine to a stand, everything
    /// queued and the held remainder go, and the board is idle where it stands.
    fn finish_abort(&mut self) {
        if !self.aborting {
            return;
        }
        let done = self.motion.engine(|e, queue| {
            let standing = matches!(
                e.state(),
                EngineState::Held | EngineState::EStop | EngineState::Alarm
            );
            if !standing {
                return None;
            }
            e.flush_held();
            while queue.next_segment().is_some() {}
            Some((e.completed(), e.position()))
        });
        if let Some((completed, position)) = done {
            self.aborting = false;
            self.drop_queue(completed, position);
        }
    }

    /// Planning continues from `position` (the engine's exact one), at rest.
    fn resync(&mut self, position: [i64; AXES]) {
        self.lookahead.planned = position;
        self.lookahead.planned_velocity = [0; AXES];
        self.lookahead.planned_exit = 0.0;
        self.lookahead.tail = self.planned_steps();
        self.lookahead.reference = self.logical_um(self.lookahead.tail);
        self.lookahead.last_exit_cap = 0.0;
    }

    /// Moves the engine's completions from `in_queue` to the finished report.
    fn account_finished(&mut self) {
        let completed = self.motion.engine(|e, _| e.completed());
        if self.cycles.active.is_some() {
            // A cycle's moves finish as one command, when it reports.
            self.accounting.reported = completed;
            return;
        }
        while self.accounting.reported != completed {
            self.accounting.reported = self.accounting.reported.wrapping_add(1);
            if let Some(seg) = self.accounting.finish_head() {
                self.joints.finished(seg);
                self.speed_finished(seg);
            }
        }
    }

    /// The next frame to write to the host.
    pub fn poll_transmit(&mut self, now_ms: u64, buf: &mut [u8; MAX_FRAME]) -> Option<usize> {
        self.service_link();
        self.session.link.poll_transmit(now_ms, buf)
    }

    fn reply(&mut self, r: Reply) {
        // Each command gets one reply, and `receive` takes a command only when the outbox has
        // room for it. A status reply says what has finished: the event telling the host so
        // goes first, so a host that sees the board idle has heard of every finished move.
        if matches!(r, Reply::Status(_)) {
            self.check_alarm();
            if self.alarm_due {
                self.alarm_due = false;
                let _ = self.session.outbox.push_back(self.alarm_event());
            }
            if let Some(e) = self.cycles.event.take() {
                let _ = self.session.outbox.push_back(Reply::Event(e));
            }
            self.account_finished();
            if let Some(e) = self.accounting.finished_event() {
                let _ = self.session.outbox.push_back(e);
            }
        }
        let _ = self.session.outbox.push_back(r);
        self.service_link();
    }

    /// Free move-queue slots (the pending queue's: the engine's own is filled from it).
    pub fn free_slots(&self) -> u16 {
        (PENDING - self.lookahead.pending.len()) as u16
    }

    /// The status report.
    pub fn status(&mut self) -> Status {
        // The queue before the engine: a segment the interrupt takes in between then shows as
        // running, never as gone.
        let queued = self.motion.queued() + self.lookahead.pending.len();
        let (steps, engine_state, trace_checksum, switches) = self
            .motion
            .engine(|e, _| (e.steps(), e.state(), e.trace_checksum(), e.switches()));
        let depth = self.lookahead.pending.len();
        let position = self.logical_um(steps);
        let state = match engine_state {
            EngineState::Idle if queued == 0 && self.cycles.active.is_none() => MachineState::Idle,
            EngineState::Idle | EngineState::Running => MachineState::Running,
            EngineState::Holding => MachineState::Holding,
            EngineState::Held => MachineState::Hold,
            EngineState::EStop => MachineState::EStop,
            EngineState::Alarm => MachineState::Alarm,
        };
        Status {
            steps,
            position,
            state,
            queue_depth: depth as u16,
            trace_checksum,
            starved: self.accounting.starved,
            switches,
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
            queue_capacity: PENDING as u16,
        }
    }

    /// Whether the engine and the queue are both idle.
    pub fn is_idle(&mut self) -> bool {
        let queued = self.motion.queued();
        let state = self.motion.engine(|e, _| e.state());
        queued == 0
            && self.lookahead.pending.is_empty()
            && self.cycles.active.is_none()
            && matches!(
                state,
                EngineState::Idle | EngineState::EStop | EngineState::Held | EngineState::Alarm
            )
    }

    /// Whether the newest received move was promised a successor (its exit may be above
    /// standstill) and the pending queue has room for a whole batch more: a board in virtual
    /// time waits for the host then — unless it is holding or aborting, which needs no more
    /// moves and which the host waits for (a stop on Ctrl-C).
    pub fn promised(&mut self) -> bool {
        use crate::queue::Item;
        let state = self.motion.engine(|e, _| e.state());
        if self.aborting || matches!(state, EngineState::Holding | EngineState::Held) {
            return false;
        }
        let newest = self
            .lookahead
            .pending
            .iter()
            .rev()
            .find(|e| !matches!(e.item, Item::Tool { .. }));
        self.lookahead.pending.len() + paw_proto::msg::BATCH <= PENDING
            && newest.is_some_and(|e| e.item.promises_successor())
    }

    /// Starved stops since boot (see [`paw_proto::msg::Status::starved`]).
    pub fn starved(&self) -> u32 {
        self.accounting.starved
    }

    /// The link's counters.
    pub fn link_stats(&self) -> paw_proto::LinkStats {
        self.session.link.stats()
    }

    fn execute<O: IsrIo + DcJoints>(
        &mut self,
        index: u32,
        cmd: Command,
        out: &mut O,
    ) -> Result<Option<Reply>, ErrorCode> {
        match cmd {
            Command::Hello { protocol, schema } => {
                check_handshake(protocol, schema).map_err(|_| ErrorCode::VersionMismatch)?;
                self.session.handshake_ok = true;
                self.session.refused = false;
                self.joints.new_session();
                self.lookahead.feed = 0;
                self.lookahead.rapid_mode = false;
                self.lookahead.reference = self.logical_um(self.lookahead.tail);
                self.session.advertised = self.free_slots();
                // An e-stop or an alarm stays latched across sessions: only `Unlock` ends it.
                Ok(Some(Reply::Hello(self.info())))
            }
            Command::QueryStatus => Ok(Some(Reply::Status(self.status()))),
            Command::QueryProbe => Ok(Some(Reply::Probe(self.cycles.last_probe))),
            Command::QueryJoint { joint } => match self.joints.status(joint) {
                Some(s) => Ok(Some(Reply::Joint(s))),
                None => Err(ErrorCode::NoSuchAxis),
            },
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
                self.drop_queue(completed, position);
                Ok(None)
            }
            Command::FeedHold => {
                self.hold();
                Ok(None)
            }
            Command::Abort => {
                self.aborting = true;
                self.hold();
                self.finish_abort();
                Ok(None)
            }
            Command::FeedOverride { percent } => self.set_override(true, percent).map(|()| None),
            Command::RapidOverride { percent } => self.set_override(false, percent).map(|()| None),
            Command::Unlock => {
                self.motion.engine(|e, _| e.unlock(out));
                self.alarm = None;
                self.alarm_due = false;
                self.session.refused = false;
                Ok(None)
            }
            Command::Resume => {
                self.resume();
                Ok(None)
            }
            Command::HardLimits { mask } => {
                self.motion.engine(|e, _| e.set_limits(mask));
                Ok(None)
            }
            _ if self.alarm.is_some()
                || self.motion.engine(|e, _| e.state()) == EngineState::Alarm =>
            {
                Err(ErrorCode::Alarm)
            }
            _ if self.motion.engine(|e, _| e.state()) == EngineState::EStop => {
                Err(ErrorCode::EStopActive)
            }
            _ if self.cycle_busy() => Err(ErrorCode::Busy),
            Command::Home(h) => self.home(index, &h).map(|()| None),
            Command::MotionMode { rapid } => {
                self.lookahead.rapid_mode = rapid;
                Ok(None)
            }
            Command::HostTimeout { ms } => {
                self.session.host_timeout_ms = ms;
                self.session.last_command_ms = self.now_ms;
                Ok(None)
            }
            Command::Probe(p) => self.probe(index, &p).map(|()| None),
            Command::ConfigureAxis(c) => self.configure(index, &c).map(|()| None),
            Command::Shaper(ref c) => self.set_shaper(c).map(|()| None),
            Command::PressureAdvance(c) => self.set_advance(&c).map(|()| None),
            Command::SegmentJoints(ends) => {
                self.joints.check(Some(&ends))?;
                self.lookahead.segment_joints = Some((index, ends));
                Ok(None)
            }
            Command::ConfigureJoint(c) => {
                let now = self.motion.engine(|e, _| e.ticks());
                self.joints.configure(&c, now, out).map(|()| None)
            }
            Command::Move(m) => self.absolute(index, &m).map(|()| None),
            Command::Moves(b) => self.batch(index, &b).map(|()| None),
            Command::Tool(t) => self.tool(index, &t).map(|()| None),
            Command::Segment(s) => self.joint(index, &s).map(|()| None),
            Command::Dwell { ms } => {
                let ticks = u64::from(ms) * u64::from(self.engine_cfg().profile_hz()) / 1000;
                let ticks = u32::try_from(ticks).map_err(|_| ErrorCode::OutOfRange)?;
                self.wait(index, ticks, None, None).map(|()| None)
            }
            Command::SetPosition { position } => {
                // In queue order: the offset applies to the moves received after it.
                for (k, p) in position.iter().enumerate() {
                    let machine = i64::from(self.axes[k].to_um(self.lookahead.tail[k]))
                        - self.lookahead.origin[k];
                    self.lookahead.offset[k] = machine - i64::from(*p);
                }
                self.lookahead.reference = position;
                Ok(None)
            }
        }
    }
}
