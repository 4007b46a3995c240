//! The simulated board: paw-device on a virtual tick clock with recorded pins.
//!
//! It runs the same crates as the firmware (paw-device, paw-motion, paw-proto), and calls the
//! device's main-loop work every millisecond of board time, as the firmware's loop does.
//!
//! With `realtime` its tick clock is the wall clock: it keeps ticking while idle, so a trace
//! shows every stop and every wait for the link as the bench would (pair it with
//! [`crate::Paced`] for a serial line's rate). Without it, motion runs in virtual time as fast
//! as the host computes — and waits for the host wherever the host has promised a next move
//! (the newest move may leave faster than standstill), so a fast host never sees the board
//! starve on its own latency and the result depends on the commands alone; moves are converted
//! only as the board runs, from what had arrived when it chose to run. The link's timers
//! use wall-clock milliseconds, as the host's do.

use std::io::{self, Write};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use paw_device::{Device, DeviceConfig};
use paw_hal::{
    switch, DcJoints, Driver, DriverTiming, StepDir, SwitchInputs, Tool, ToolOutputs, AXES,
    FULL_DUTY, JOINTS,
};

use crate::motor::DcMotor;
use crate::resonance::{carry, Carriage, Melt, Sample};
use paw_proto::frame::MAX_FRAME;
use paw_proto::transport::Transport;

/// How long a board in virtual time waits for a host that promised a next move and went
/// silent before it lets the move starve (a host that died): far longer than the link's
/// longest retransmit backoff (1 s) or any stall a busy test machine gives a live host (a
/// 2 s bound once starved a job on a loaded 2-core machine and changed its trace).
pub const HOST_SILENCE: Duration = Duration::from_secs(30);

/// The trace CSV's header: one that fits every row — a step (`tick,x,1`: the axis and its
/// direction), an output change (`tick,servo0,1500`) and a switch change (`tick,limit_x,1`).
pub const TRACE_HEADER: &str = "tick,channel,value";

/// The simulated board's tick rate, Hz (what the firmware runs under QEMU): the step
/// interrupt's, the profile advancing every eighth tick.
pub const SIM_TICK_HZ: u32 = 200_000;

/// The drivers the simulated board has fitted (as the STM32F405 board's firmware assumes):
/// Pololu-style A4988 carriers with MS1..MS3 wired per axis.
pub const SIM_DRIVERS: [Driver; AXES] = [Driver::A4988; AXES];

/// Pins that count and optionally record every step, and hold the levels a driver would see.
#[derive(Debug, Default)]
pub struct RecordingPins {
    /// Virtual tick now.
    pub now: u64,
    /// Step pulses per axis.
    pub pulses: [u64; AXES],
    /// Current direction pin per axis.
    pub dir: [bool; AXES],
    /// (tick, axis, positive) of every step, when recording.
    pub trace: Option<Vec<(u64, u8, bool)>>,
    /// Each axis' driver timing (the pins check the edges against it) and whether it steps
    /// on both edges; the board keeps it equal to the engine's.
    pub timing: [DriverTiming; AXES],
    /// The step pin's level, when it last changed, and when the direction pin last did (ticks).
    step_level: [bool; AXES],
    last_edge: [Option<u64>; AXES],
    last_dir: [Option<u64>; AXES],
    /// Edges that came sooner than the driver's datasheet allows (a pulse or gap shorter than
    /// `pulse_ns`, a step edge within `dir_setup_ns` of a direction change), as (tick, axis).
    pub timing_violations: Vec<(u64, u8)>,
    /// Driver enable state.
    pub enabled: bool,
    /// MS1..MS3 levels per axis (bit 0 = MS1); `None` until first driven.
    pub ms: [Option<u8>; AXES],
    /// (tick, axis, levels) of every microstep-pin change, in order.
    pub ms_changes: Vec<(u64, u8, u8)>,
    /// (tick, output, value) of every tool-output change, in order (see [`Tool`]).
    pub tool_changes: Vec<(u64, Tool, u16)>,
    /// Tool changes not yet written to the trace file.
    unwritten_tools: usize,
    /// Signed step position per axis (where the motors are).
    pub position: [i64; AXES],
    /// Where each of X, Y, Z's switches closes, in steps from power-on: at or beyond it (on
    /// its side of 0) the switch reads closed.
    pub endstop_steps: [Option<i64>; 3],
    /// Where the probe touches the work, Z steps from power-on: at or below it the probe
    /// reads closed.
    pub probe_steps: Option<i64>,
    /// Switches that read closed wherever the axes are (a jammed or shorted switch).
    pub stuck_closed: u16,
    /// The control buttons wired (`switch::CONTROLS` bits), and when each of e-stop, feed
    /// hold and cycle start is next pressed (tick; it stays closed [`PRESS_TICKS`]).
    pub buttons_wired: u16,
    /// See [`RecordingPins::buttons_wired`].
    pub presses: [Option<u64>; 3],
    /// The switches last read, and (tick, mask) of every change the engine saw, in order.
    pub switches_now: u16,
    /// See [`RecordingPins::switches_now`].
    pub switch_changes: Vec<(u64, u16)>,
    unwritten_switches: usize,
    switches_written: u16,
    /// The DC joints on the board's bridges and encoders, where fitted.
    pub motors: [Option<DcMotor>; JOINTS],
    /// Each axis' carriage on its belt, where the axis is modelled as resonant.
    pub carriages: [Option<Carriage>; AXES],
    /// E's melt, where the extruder is modelled.
    pub melt: Option<Melt>,
    /// Record [`RecordingPins::samples`].
    pub sample_motion: bool,
    /// Every [`crate::resonance::SAMPLE_TICKS`] ticks while a carriage or the melt moves: the motor and what
    /// it drives.
    pub samples: Vec<Sample>,
}

/// How long a simulated button stays pressed: 100 ms of board time.
pub const PRESS_TICKS: u64 = SIM_TICK_HZ as u64 / 10;

/// The simulated buttons, in the order of [`RecordingPins::presses`].
pub const BUTTONS: [u16; 3] = [switch::ESTOP, switch::FEED_HOLD, switch::CYCLE_START];

/// A tool output's name and value as the trace writes them: duties 0–1, coolant 0/1, servo µs.
pub fn tool_row(tool: Tool, value: u16) -> (String, String) {
    let duty = || format!("{:.4}", f64::from(value) / f64::from(FULL_DUTY));
    match tool {
        Tool::Spindle => ("spindle".into(), duty()),
        Tool::Fan => ("fan".into(), duty()),
        Tool::CoolantMist => ("coolant_mist".into(), u8::from(value != 0).to_string()),
        Tool::CoolantFlood => ("coolant_flood".into(), u8::from(value != 0).to_string()),
        Tool::Servo(n) => (format!("servo{n}"), value.to_string()),
    }
}

impl RecordingPins {
    /// Presses `button` (one of [`BUTTONS`]) at `tick`, wiring it.
    pub fn press(&mut self, button: u16, tick: u64) {
        if let Some(k) = BUTTONS.iter().position(|&b| b == button) {
            self.buttons_wired |= button;
            self.presses[k] = Some(tick);
        }
    }

    /// Pins for drivers of `timing`, their edges checked against it.
    pub fn with_timing(timing: [DriverTiming; AXES]) -> Self {
        Self {
            timing,
            ..Self::default()
        }
    }

    /// Lets `ticks` step ticks pass: the clock, the DC joints' rotors and the carriages move on.
    pub fn advance(&mut self, ticks: u64) {
        let span = (self.now, ticks);
        let rows = self.sample_motion.then_some(&mut self.samples);
        let mut rows = rows;
        for (k, c) in self.carriages.iter_mut().enumerate() {
            if let Some(c) = c {
                carry(c, k as u8, self.position[k], span, rows.as_deref_mut());
            }
        }
        if let Some(m) = &mut self.melt {
            carry(m, 3, self.position[3], span, rows);
        }
        self.now += ticks;
        let s = ticks as f64 / f64::from(SIM_TICK_HZ);
        for m in self.motors.iter_mut().flatten() {
            m.advance(s);
        }
    }

    /// Checks an edge of axis `k`'s step pin at `now` against its driver's timing.
    fn check_edge(&mut self, k: usize) {
        let ns = |ticks: u64| ticks * 1_000_000_000 / u64::from(SIM_TICK_HZ);
        let t = self.timing[k];
        let short_level =
            self.last_edge[k].is_some_and(|e| ns(self.now - e) < u64::from(t.pulse_ns));
        let step_edge = t.dual_edge || self.step_level[k];
        let short_setup = step_edge
            && self.last_dir[k].is_some_and(|d| ns(self.now - d) < u64::from(t.dir_setup_ns));
        if short_level || short_setup {
            self.timing_violations.push((self.now, k as u8));
        }
        self.last_edge[k] = Some(self.now);
    }

    /// One step pin to a level.
    fn step_pin(&mut self, axis: usize, high: bool) {
        if axis >= AXES || high == self.step_level[axis] {
            return;
        }
        self.step_level[axis] = high;
        self.check_edge(axis);
        // A rising edge steps; a dual-edge driver steps on the falling one too.
        if high || self.timing[axis].dual_edge {
            self.pulses[axis] += 1;
            let dir = self.dir[axis];
            self.position[axis] += if dir { 1 } else { -1 };
            if let Some(t) = self.trace.as_mut() {
                t.push((self.now, axis as u8, dir));
            }
        }
    }
    /// One direction pin.
    fn dir_pin(&mut self, axis: usize, positive: bool) {
        if axis < AXES && positive != self.dir[axis] {
            self.dir[axis] = positive;
            self.last_dir[axis] = Some(self.now);
        }
    }
}

impl StepDir for RecordingPins {
    fn set_steps(&mut self, mask: u8, levels: u8) {
        for k in (0..AXES).filter(|k| mask & (1 << k) != 0) {
            self.step_pin(k, levels & (1 << k) != 0);
        }
    }
    fn set_dirs(&mut self, mask: u8, positive: u8) {
        for k in (0..AXES).filter(|k| mask & (1 << k) != 0) {
            self.dir_pin(k, positive & (1 << k) != 0);
        }
    }
    fn set_enabled(&mut self, enabled: bool) {
        self.enabled = enabled;
    }
    fn set_microstep(&mut self, axis: usize, levels: u8) {
        if axis < AXES {
            self.ms[axis] = Some(levels);
            self.ms_changes.push((self.now, axis as u8, levels));
        }
    }
}

impl ToolOutputs for RecordingPins {
    fn set_tool(&mut self, tool: Tool, value: u16) {
        self.tool_changes.push((self.now, tool, value));
    }
}

impl DcJoints for RecordingPins {
    fn set_drive(&mut self, joint: usize, duty: i32) {
        if let Some(Some(m)) = self.motors.get_mut(joint) {
            m.duty = duty;
        }
    }
    fn encoder(&mut self, joint: usize) -> u16 {
        match self.motors.get(joint) {
            Some(Some(m)) => m.count() as u16,
            _ => 0,
        }
    }
}

impl SwitchInputs for RecordingPins {
    fn switches(&mut self) -> u16 {
        let mut mask = self.stuck_closed;
        for (k, at) in self.endstop_steps.iter().enumerate() {
            let Some(at) = *at else { continue };
            let p = self.position[k];
            if (at <= 0 && p <= at) || (at > 0 && p >= at) {
                mask |= switch::limit(k);
            }
        }
        if self.probe_steps.is_some_and(|at| self.position[2] <= at) {
            mask |= switch::PROBE;
        }
        for (at, bit) in self.presses.iter().zip(BUTTONS) {
            if at.is_some_and(|t| self.now >= t && self.now < t + PRESS_TICKS) {
                mask |= bit;
            }
        }
        if mask != self.switches_now {
            self.switches_now = mask;
            self.switch_changes.push((self.now, mask));
        }
        mask
    }
    fn wired(&self) -> u16 {
        self.buttons_wired
    }
}

/// A simulated board.
pub struct SimBoard {
    /// The device core, exactly as in the firmware.
    pub device: Device,
    /// Its pins.
    pub pins: RecordingPins,
    /// Pace motion like a real board instead of running as fast as possible.
    pub realtime: bool,
    start: Instant,
    /// When a byte last arrived (virtual time stops waiting for a host that went quiet).
    last_rx: Instant,
    /// The machine around the board: where X, Y, Z's switches close, mm from where the board
    /// powered on (`[sim] endstops` of the machine config).
    pub endstops_mm: [Option<f64>; 3],
    /// The work surface the probe touches, Z mm from where the board powered on (`[sim]
    /// probe_z`).
    pub probe_z_mm: Option<f64>,
    /// Where the board publishes its tick after every round (for a test that must know the
    /// board's own time of an instant: on a loaded machine it lags the wall clock).
    pub clock: Option<std::sync::Arc<std::sync::atomic::AtomicU64>>,
}

/// Board ticks between two rounds of the device's main-loop work (1 ms).
const SERVICE_TICKS: u64 = SIM_TICK_HZ as u64 / 1000;

impl SimBoard {
    /// A board at the simulated tick rate with default driver timing.
    pub fn new() -> Self {
        let cfg = DeviceConfig {
            tick_hz: SIM_TICK_HZ,
            firmware: (0, 1, 0),
            drivers: SIM_DRIVERS,
        };
        let device = Device::new(cfg);
        let mut pins = RecordingPins::with_timing(SIM_DRIVERS.map(Driver::timing));
        // As the firmware does at boot: microstep pins at the default divisor before any step.
        device.init_outputs(&mut pins);
        Self {
            device,
            pins,
            realtime: false,
            start: Instant::now(),
            last_rx: Instant::now(),
            endstops_mm: [None; 3],
            probe_z_mm: None,
            clock: None,
        }
    }

    fn now_ms(&self) -> u64 {
        self.start.elapsed().as_millis() as u64
    }

    /// One round: read, execute, answer, run motion — on the wall clock, motion first, up to
    /// now, so a command that arrived meanwhile acts at a tick no earlier than it arrived, as
    /// on a board whose main loop takes it as it comes. Returns whether anything happened.
    pub fn step<T: Transport>(&mut self, io: &mut T) -> io::Result<bool> {
        // In virtual time moves are converted only as the board runs, from what had arrived
        // when it chose to run: never from half the host's latest bytes.
        self.device.feed_only_in_service(!self.realtime);
        if self.realtime {
            let moved = self.advance();
            Ok(self.exchange(io)? | moved)
        } else {
            let talked = self.exchange(io)?;
            Ok(self.advance() | talked)
        }
    }

    /// Reads and executes what arrived, and writes what the device has to send.
    fn exchange<T: Transport>(&mut self, io: &mut T) -> io::Result<bool> {
        let mut busy = false;
        let mut buf = [0u8; 512];
        loop {
            let n = io.read_available(&mut buf)?;
            if n == 0 {
                break;
            }
            busy = true;
            self.last_rx = Instant::now();
            let now = self.now_ms();
            self.device.receive(&buf[..n], now, &mut self.pins);
        }
        // Commands left waiting for room in the outbox.
        let now = self.now_ms();
        self.device.receive(&[], now, &mut self.pins);
        let mut frame = [0u8; MAX_FRAME];
        while let Some(len) = self.device.poll_transmit(self.now_ms(), &mut frame) {
            io.write_all(&frame[..len])?;
            busy = true;
        }
        Ok(busy)
    }

    /// Runs motion: on the wall clock every tick up to now, in virtual time a slice (none
    /// while idle or waiting for the host). Whether the board had motion to run.
    fn advance(&mut self) -> bool {
        self.place_switches();
        let budget = if self.realtime {
            // The wall clock: every tick up to now, idle or not — at most 10 ms of them a
            // round, so a board that fell behind (a loaded machine) still reads its link every
            // 10 ms of its time, as a board's main loop does, instead of catching up blind.
            let due = self.start.elapsed().as_secs_f64() * f64::from(SIM_TICK_HZ);
            (due as u64)
                .saturating_sub(self.pins.now)
                .min(10 * SERVICE_TICKS)
        } else if self.device.is_idle() || self.waits_for_host() {
            0
        } else {
            20_000
        };
        let busy = budget > 0 && !self.device.is_idle();
        self.pins.timing = self.device.driver_timing();
        let mut done = 0;
        while done < budget {
            // Up to the next round of main-loop work or the joints' next update, whichever is
            // first; ticks where nothing happens are skipped.
            let control = self
                .device
                .next_control_tick()
                .map_or(u64::MAX, |t| t.saturating_sub(self.pins.now).max(1));
            let n = (SERVICE_TICKS - self.pins.now % SERVICE_TICKS)
                .min(budget - done)
                .min(control);
            self.device.run(&mut self.pins, n, |p, k| p.advance(k));
            done += n;
            self.device.control(&mut self.pins);
            if self.pins.now.is_multiple_of(SERVICE_TICKS) {
                self.device.service();
                if !self.realtime && (self.device.is_idle() || self.waits_for_host()) {
                    break;
                }
            }
        }
        if let Some(c) = &self.clock {
            c.store(self.pins.now, Ordering::Relaxed);
        }
        busy
    }

    /// The switches' and the probe's places in steps, at the axes' current resolution.
    fn place_switches(&mut self) {
        let steps = |k: usize, mm: f64| {
            let um = paw_proto::units::Micrometres::from_mm(mm).0;
            self.device
                .axis(k)
                .and_then(|a| a.to_steps(um))
                .map(i64::from)
        };
        self.pins.endstop_steps =
            core::array::from_fn(|k| self.endstops_mm[k].and_then(|mm| steps(k, mm)));
        self.pins.probe_steps = self.probe_z_mm.and_then(|mm| steps(2, mm));
    }

    /// Virtual time only: the host promised a next move and has room to send it, and spoke
    /// within the last [`HOST_SILENCE`] — so wait for it rather than starve on the host's
    /// latency, a lost frame or a machine too busy to run the host for a while.
    fn waits_for_host(&mut self) -> bool {
        self.device.promised() && self.last_rx.elapsed() < HOST_SILENCE
    }

    /// Serves the link on `io` until `stop` is set.
    pub fn run<T: Transport>(&mut self, io: &mut T, stop: &AtomicBool) -> io::Result<()> {
        while !stop.load(Ordering::Relaxed) {
            if !self.step(io)? {
                io.wait_readable(Duration::from_micros(200))?;
            }
        }
        Ok(())
    }

    /// Serves the link on `io` for `seconds` of the wall clock (forever when `None`): each
    /// button bit from `presses` is pressed as it arrives, and the trace (when recorded) goes
    /// to `trace` as it grows ([`SimBoard::drain_trace`]).
    pub fn serve_for<T: Transport>(
        &mut self,
        io: &mut T,
        seconds: Option<f64>,
        presses: &std::sync::mpsc::Receiver<u16>,
        trace: &mut Option<impl Write>,
    ) -> io::Result<()> {
        let start = Instant::now();
        while seconds.is_none_or(|s| start.elapsed().as_secs_f64() < s) {
            while let Ok(bit) = presses.try_recv() {
                let now = self.pins.now;
                self.pins.press(bit, now);
            }
            let busy = self.step(io)?;
            if let Some(w) = trace.as_mut() {
                self.drain_trace(w)?;
            }
            if !busy {
                io.wait_readable(Duration::from_micros(200))?;
            }
        }
        Ok(())
    }

    /// Writes what the pins saw since the last call as CSV rows under [`TRACE_HEADER`], in
    /// board-time order —
    /// `tick,axis,dir` for a step, `tick,output,value` for an output change, `tick,switch,level`
    /// for a switch the engine saw change — and forgets the steps.
    pub fn drain_trace(&mut self, out: &mut impl Write) -> io::Result<()> {
        let pins = &mut self.pins;
        // (tick, rank, row): at one tick an output set at a segment's start comes first, then
        // the switches read, then the steps emitted (the engine's order within a tick).
        let mut rows: Vec<(u64, u8, String)> = Vec::new();
        for &(t, tool, v) in &pins.tool_changes[pins.unwritten_tools..] {
            let (name, value) = tool_row(tool, v);
            rows.push((t, 0, format!("{t},{name},{value}")));
        }
        pins.unwritten_tools = pins.tool_changes.len();
        let mut before = pins.switches_written;
        for &(t, mask) in &pins.switch_changes[pins.unwritten_switches..] {
            for (bit, name) in switch::ALL
                .into_iter()
                .filter(|s| (mask ^ before) & s.0 != 0)
            {
                rows.push((t, 1, format!("{t},{name},{}", u8::from(mask & bit != 0))));
            }
            before = mask;
        }
        pins.switches_written = before;
        pins.unwritten_switches = pins.switch_changes.len();
        for s in pins.samples.drain(..) {
            let (t, x) = (s.tick, s.load);
            let name =
                ["carriage_x", "carriage_y", "carriage_z", "nozzle_e"][usize::from(s.axis) % AXES];
            rows.push((t, 3, format!("{t},{name},{x:.4}")));
        }
        if let Some(trace) = pins.trace.as_mut() {
            for (t, a, d) in trace.drain(..) {
                let axis = ["x", "y", "z", "e"][usize::from(a)];
                rows.push((t, 2, format!("{t},{axis},{}", if d { 1 } else { -1 })));
            }
        }
        rows.sort_by_key(|r| (r.0, r.1));
        for (_, _, row) in rows {
            writeln!(out, "{row}")?;
        }
        out.flush()
    }
}

impl Default for SimBoard {
    fn default() -> Self {
        Self::new()
    }
}
