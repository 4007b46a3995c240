//! The machine configuration (TOML text) and its defaults (docs/gcode.md lists them). Finding
//! and reading the file is the caller's job.

use serde::Deserialize;

pub use crate::dc::{DcJointConfig, MAX_JOINTS};

/// One axis.
#[derive(Debug, Clone, PartialEq)]
pub struct AxisConfig {
    /// Steps per mm as the driver counts them, at `microstep` (GRBL's `$100`, Marlin's `M92`):
    /// a GT2 belt on a 20-tooth pulley with a 1.8° motor at 1/16 is 80.
    pub steps_per_mm: f64,
    /// Microstep divisor (1, 2, 4, … 256).
    pub microstep: u32,
    /// Maximum feed, mm/min (also the G0 speed).
    pub max_feed: f64,
    /// Maximum acceleration, mm/s².
    pub max_accel: f64,
    /// Maximum jerk, mm/s³ (`M871`); 0, the default, is none: linear moves are trapezoids.
    /// With it on every axis a move uses, the move is a jerk-limited S-curve.
    pub max_jerk: f64,
    /// Soft limits (min, max) in mm; none unless set.
    pub soft_limits: Option<(f64, f64)>,
    /// Reverse the direction pin.
    pub invert: bool,
    /// The stepper driver (`a4988`, `drv8825`, `tmc2209-standalone`, `fixed`), which decides
    /// the microstep-select pin levels and the divisors there are; unset keeps the board's own.
    pub driver: Option<paw_hal::Driver>,
    /// Shortest step pulse (high, and as long low), ns; unset: the driver's datasheet figure.
    pub step_pulse_ns: Option<u32>,
    /// Shortest direction set-up before a step edge, ns; unset: the driver's datasheet figure.
    pub dir_setup_ns: Option<u32>,
    /// The driver steps on both edges of the step pin (TMC `dedge`): one toggle per step.
    pub dual_edge: bool,
    /// The axis' limit switch, at its minimum or its maximum end; none unless set.
    pub endstop: Option<Endstop>,
    /// Homing: the seek feed towards the switch, mm/min (GRBL's `$25`).
    pub homing_seek: f64,
    /// Homing: the slow approach's feed, mm/min (GRBL's `$24`).
    pub homing_feed: f64,
    /// Homing: how far the axis backs off the switch, mm (GRBL's `$27`).
    pub pull_off: f64,
    /// Homing: the machine position the axis ends at, `pull_off` from the switch, mm.
    pub home_position: f64,
    /// The axis' travel, mm (GRBL's `$130`): homing looks for the switch over 1.5 × this.
    pub travel: f64,
    /// Input shaping against the axis' frame resonance (`shaper`, `shaper_freq_hz`,
    /// `shaper_damping`; `M593`); none unless set.
    pub shaper: Option<crate::shaping::AxisShaper>,
}

/// Which end of its travel an axis' switch sits at.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Endstop {
    /// At the minimum (the usual: homing moves towards −).
    Min,
    /// At the maximum.
    Max,
}

impl AxisConfig {
    fn with(steps_per_mm: f64, max_feed: f64, max_accel: f64) -> Self {
        Self {
            steps_per_mm,
            microstep: 16,
            max_feed,
            max_accel,
            max_jerk: 0.0,
            soft_limits: None,
            invert: false,
            driver: None,
            step_pulse_ns: None,
            dir_setup_ns: None,
            dual_edge: false,
            endstop: None,
            homing_seek: max_feed.min(500.0),
            homing_feed: max_feed.min(50.0),
            pull_off: 1.0,
            home_position: 0.0,
            travel: 200.0,
            shaper: None,
        }
    }
}

impl Default for AxisConfig {
    fn default() -> Self {
        x_default()
    }
}

/// One axis as a file gives it: every key optional, the rest from that axis' defaults.
#[derive(Debug, Clone, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
struct AxisFile {
    steps_per_mm: Option<f64>,
    microstep: Option<u32>,
    max_feed: Option<f64>,
    max_accel: Option<f64>,
    max_jerk: Option<f64>,
    #[serde(default, deserialize_with = "two_values")]
    soft_limits: Option<(f64, f64)>,
    invert: Option<bool>,
    driver: Option<paw_hal::Driver>,
    step_pulse_ns: Option<u32>,
    dir_setup_ns: Option<u32>,
    dual_edge: Option<bool>,
    endstop: Option<Endstop>,
    homing_seek: Option<f64>,
    homing_feed: Option<f64>,
    pull_off: Option<f64>,
    home_position: Option<f64>,
    travel: Option<f64>,
    shaper: Option<String>,
    shaper_freq_hz: Option<f64>,
    shaper_damping: Option<f64>,
}

/// `[min, max]`: exactly two numbers (a third is refused, not dropped).
fn two_values<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Option<(f64, f64)>, D::Error> {
    let v = Vec::<f64>::deserialize(d)?;
    match v[..] {
        [lo, hi] => Ok(Some((lo, hi))),
        _ => Err(serde::de::Error::custom(format!(
            "soft_limits takes two values, [min, max]; this gives {}",
            v.len()
        ))),
    }
}

impl AxisFile {
    fn over(self, d: AxisConfig, name: &str) -> Result<AxisConfig, ConfigError> {
        let max_feed = self.max_feed.unwrap_or(d.max_feed);
        let kind = match &self.shaper {
            Some(s) => Some(crate::shaping::kind_of(s, name)?),
            None => None,
        };
        let shaper = crate::shaping::from_keys(
            name,
            kind,
            self.shaper_freq_hz,
            self.shaper_damping,
            d.shaper,
        )?;
        Ok(AxisConfig {
            steps_per_mm: self.steps_per_mm.unwrap_or(d.steps_per_mm),
            microstep: self.microstep.unwrap_or(d.microstep),
            max_feed,
            max_accel: self.max_accel.unwrap_or(d.max_accel),
            max_jerk: self.max_jerk.unwrap_or(d.max_jerk),
            soft_limits: self.soft_limits.or(d.soft_limits),
            invert: self.invert.unwrap_or(d.invert),
            driver: self.driver.or(d.driver),
            step_pulse_ns: self.step_pulse_ns.or(d.step_pulse_ns),
            dir_setup_ns: self.dir_setup_ns.or(d.dir_setup_ns),
            dual_edge: self.dual_edge.unwrap_or(d.dual_edge),
            endstop: self.endstop.or(d.endstop),
            // The default homing speeds never exceed the axis' own feed.
            homing_seek: self.homing_seek.unwrap_or(d.homing_seek.min(max_feed)),
            homing_feed: self.homing_feed.unwrap_or(d.homing_feed.min(max_feed)),
            pull_off: self.pull_off.unwrap_or(d.pull_off),
            home_position: self.home_position.unwrap_or(d.home_position),
            travel: self.travel.unwrap_or(d.travel),
            shaper,
        })
    }
}

/// The axes by name.
#[derive(Debug, Clone, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
struct AxesFile {
    #[serde(default)]
    x: AxisFile,
    #[serde(default)]
    y: AxisFile,
    #[serde(default)]
    z: AxisFile,
    #[serde(default)]
    e: AxisFile,
}

fn x_default() -> AxisConfig {
    // GT2 belt on a 20-tooth pulley, 1.8° motor at 1/16: 3200 steps / 40 mm.
    AxisConfig::with(80.0, 12_000.0, 2000.0)
}
fn z_default() -> AxisConfig {
    // 8 mm lead screw, 1.8° motor at 1/16: 3200 steps / 8 mm.
    AxisConfig::with(400.0, 600.0, 100.0)
}
fn e_default() -> AxisConfig {
    AxisConfig::with(100.0, 3000.0, 1000.0)
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct File {
    port: Option<String>,
    baud: Option<u32>,
    ramp: Option<f64>,
    junction_deviation: Option<f64>,
    arc_tolerance: Option<f64>,
    axis: Option<AxesFile>,
    spindle: Option<SpindleFile>,
    servo: Option<std::collections::BTreeMap<String, ServoConfig>>,
    joint: Option<std::collections::BTreeMap<String, DcJointConfig>>,
    hard_limits: Option<bool>,
    homing_order: Option<Vec<String>>,
    host_timeout_ms: Option<u16>,
    pressure_advance: Option<f64>,
    pressure_advance_smooth_s: Option<f64>,
    sim: Option<SimConfig>,
}

/// The machine the simulated board pretends to be part of (`[sim]`): where its switches sit.
#[derive(Debug, Clone, Copy, PartialEq, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SimConfig {
    /// Where X, Y and Z's switches close, mm from where the board powered on (at or beyond it,
    /// on its side of 0); none unless set.
    #[serde(default)]
    pub endstops: SimEndstops,
    /// The work surface under the probe, Z mm from where the board powered on: the probe
    /// reads closed at or below it; none unless set.
    pub probe_z: Option<f64>,
    /// When the board's control buttons are pressed, s of board time from power-on (each
    /// stays closed 100 ms); none wired unless set.
    #[serde(default)]
    pub buttons: SimButtons,
    /// The axes' carriages on springs; none unless set.
    #[serde(default)]
    pub resonance: crate::shaping::SimResonance,
    /// The extruder's melt lags the filament pushed by this, s (first order); none unless set.
    pub melt_lag_s: Option<f64>,
}

/// `[sim] buttons = { hold = 1.5, start = 3.0, estop = 9.0 }`.
#[derive(Debug, Clone, Copy, PartialEq, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SimButtons {
    /// The e-stop button, s.
    pub estop: Option<f64>,
    /// The feed-hold button, s.
    pub hold: Option<f64>,
    /// The cycle-start button, s.
    pub start: Option<f64>,
}

impl SimButtons {
    /// E-stop, feed hold, cycle start in order.
    pub fn seconds(&self) -> [Option<f64>; 3] {
        [self.estop, self.hold, self.start]
    }
}

/// `[sim] endstops = { x = -12.5, y = -3.0, z = 7.5 }`.
#[derive(Debug, Clone, Copy, PartialEq, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SimEndstops {
    /// X's switch, mm.
    pub x: Option<f64>,
    /// Y's switch, mm.
    pub y: Option<f64>,
    /// Z's switch, mm.
    pub z: Option<f64>,
}

impl SimEndstops {
    /// X, Y, Z in order.
    pub fn mm(&self) -> [Option<f64>; 3] {
        [self.x, self.y, self.z]
    }
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct SpindleFile {
    max_s: Option<f64>,
}

/// One RC servo output (`[servo.N]`): the pulse widths of its end angles (50 Hz frames).
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ServoConfig {
    /// Pulse width at `min_deg`, µs.
    pub min_us: f64,
    /// Pulse width at `max_deg`, µs.
    pub max_us: f64,
    /// The smallest angle it is sent, degrees.
    pub min_deg: f64,
    /// The largest angle it is sent, degrees.
    pub max_deg: f64,
}

impl Default for ServoConfig {
    /// The common hobby servo: 1000–2000 µs over 0–180°.
    fn default() -> Self {
        Self {
            min_us: 1000.0,
            max_us: 2000.0,
            min_deg: 0.0,
            max_deg: 180.0,
        }
    }
}

impl ServoConfig {
    /// The pulse width for `deg`, to the nearest µs; `None` outside [min_deg, max_deg].
    pub fn pulse_us(&self, deg: f64) -> Option<u16> {
        if !(deg >= self.min_deg && deg <= self.max_deg) {
            return None;
        }
        let f = (deg - self.min_deg) / (self.max_deg - self.min_deg);
        Some((self.min_us + f * (self.max_us - self.min_us)).round() as u16)
    }
}

/// The most RC servos a configuration names (`[servo.0]` … `[servo.3]`), as boards have.
pub const MAX_SERVOS: usize = 4;

/// Everything paw knows about the machine.
#[derive(Debug, Clone, PartialEq)]
pub struct MachineConfig {
    /// X, Y, Z, E.
    pub axes: [AxisConfig; 4],
    /// Default blend fraction (0 = acceleration-limited moves).
    pub ramp: f64,
    /// Junction deviation for cornering speed, mm.
    pub junction_deviation: f64,
    /// Largest distance a chord may stray from a G2/G3 arc, mm.
    pub arc_tolerance: f64,
    /// Serial port of the board, if any.
    pub port: Option<String>,
    /// Baud rate.
    pub baud: u32,
    /// The S value of full spindle (or laser) power (`[spindle] max_s`).
    pub spindle_max_s: f64,
    /// RC servos by number (`[servo.N]`); `None` where not configured.
    pub servos: [Option<ServoConfig>; MAX_SERVOS],
    /// DC joints by number (`[joint.N]`); `None` where not configured.
    pub joints: [Option<DcJointConfig>; MAX_JOINTS],
    /// Whether the axes' switches are hard limits: one closing during motion stops the machine
    /// and raises the board's alarm (GRBL's `$21`).
    pub hard_limits: bool,
    /// The order G28 homes the axes that have a switch (`homing_order`, Z first by default:
    /// the tool rises clear before X and Y move).
    pub homing_order: Vec<usize>,
    /// The board's link watchdog, ms (`host_timeout_ms`; 0, the default, is off): a board
    /// moving a job that hears nothing from its host for this long holds and drops the job.
    pub host_timeout_ms: u16,
    /// Pressure advance on E, s (`pressure_advance`, `M900 K`; 0, the default, is off): E
    /// leads by this times the extrusion speed.
    pub pressure_advance: f64,
    /// The window the extrusion speed is averaged over for it, s
    /// (`pressure_advance_smooth_s`); every axis runs half of it late while it is on.
    pub pressure_advance_smooth_s: f64,
    /// The simulated board's machine (`[sim]`).
    pub sim: SimConfig,
    /// The work offsets kept across restarts (G54–G59.3, G28.1, G30.1): not in the config's
    /// text but in the state file beside it ([`crate::config_file::offsets_path`]).
    pub offsets: crate::wcs::Stored,
}

/// The driver paw assumes an axis has when the config leaves it to the board: the A4988 the
/// simulated board and the STM32F405 firmware fit (`paw_sim::SIM_DRIVERS`). The host plans
/// step rates and checks microsteps with its datasheet figures, as the board times its pulses.
pub const BOARD_DRIVER: paw_hal::Driver = paw_hal::Driver::A4988;

/// The chord tolerances an arc may have, mm: the range Grbl's `$12` is used in, widened.
pub const ARC_TOLERANCE: core::ops::RangeInclusive<f64> = 0.000_001..=1.0;
/// The largest junction deviation, mm (Grbl's `$11` is 0.01 by default; 5 mm is no corner).
pub const MAX_JUNCTION_DEVIATION: f64 = 5.0;

impl Default for MachineConfig {
    fn default() -> Self {
        Self {
            axes: [x_default(), x_default(), z_default(), e_default()],
            ramp: 0.0,
            junction_deviation: 0.02,
            arc_tolerance: 0.01,
            port: None,
            baud: 115_200,
            spindle_max_s: 1000.0,
            servos: [None; MAX_SERVOS],
            joints: [None; MAX_JOINTS],
            hard_limits: false,
            homing_order: vec![2, 0, 1],
            host_timeout_ms: 0,
            pressure_advance: 0.0,
            pressure_advance_smooth_s: crate::shaping::DEFAULT_SMOOTH_S,
            sim: SimConfig::default(),
            offsets: crate::wcs::Stored::default(),
        }
    }
}

/// What is wrong with a machine configuration.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ConfigError {
    /// The text is not TOML of the configuration's shape.
    #[error("{file}: {message}")]
    Syntax {
        /// The file's name, as the caller gave it.
        file: String,
        /// The TOML reader's message.
        message: String,
    },
    /// A value out of its range or at odds with another: the key it sits at (`axis.x.microstep`,
    /// `ramp`) and why.
    #[error("{key}: {why}")]
    Value {
        /// The value's key, dotted from the file's root.
        key: String,
        /// What is wrong with it.
        why: String,
    },
    /// A problem found in a named file.
    #[error("{file}: {error}")]
    In {
        /// The file's name.
        file: String,
        /// The problem.
        error: Box<ConfigError>,
    },
}

impl ConfigError {
    /// A value at `key` that is wrong for reason `why`.
    pub fn value(key: impl Into<String>, why: impl Into<String>) -> Self {
        Self::Value {
            key: key.into(),
            why: why.into(),
        }
    }

    /// The key of the value at fault, when the error is about one (`axis.z.pull_off`).
    pub fn key(&self) -> Option<&str> {
        match self {
            Self::Value { key, .. } => Some(key),
            Self::In { error, .. } => error.key(),
            Self::Syntax { .. } => None,
        }
    }

    /// The same error with its key under `table` (`microstep` under `axis.x`).
    fn under(self, table: &str) -> Self {
        match self {
            Self::Value { key, why } => Self::value(format!("{table}.{key}"), why),
            other => other,
        }
    }

    /// The same error, said to be in `file`.
    pub(crate) fn in_file(self, file: &str) -> Self {
        Self::In {
            file: file.into(),
            error: Box::new(self),
        }
    }
}

impl MachineConfig {
    /// Parses a configuration file's text; `name` is used in messages.
    pub fn from_toml(name: &str, text: &str) -> Result<Self, ConfigError> {
        let f: File = toml::from_str(text).map_err(|e| ConfigError::Syntax {
            file: name.into(),
            message: e.to_string(),
        })?;
        let d = Self::default();
        let [dx, dy, dz, de] = d.axes.clone();
        let a = f.axis.unwrap_or_default();
        let axes = [
            a.x.over(dx, "x"),
            a.y.over(dy, "y"),
            a.z.over(dz, "z"),
            a.e.over(de, "e"),
        ];
        let [x, y, z, e] = axes;
        let in_file = |e: ConfigError| e.in_file(name);
        let axes = [
            x.map_err(in_file)?,
            y.map_err(in_file)?,
            z.map_err(in_file)?,
            e.map_err(in_file)?,
        ];
        let cfg = Self {
            axes,
            ramp: f.ramp.unwrap_or(d.ramp),
            junction_deviation: f.junction_deviation.unwrap_or(d.junction_deviation),
            arc_tolerance: f.arc_tolerance.unwrap_or(d.arc_tolerance),
            port: f.port,
            baud: f.baud.unwrap_or(d.baud),
            spindle_max_s: f.spindle.and_then(|s| s.max_s).unwrap_or(d.spindle_max_s),
            servos: numbered(f.servo.unwrap_or_default(), "servo", "servo outputs")
                .map_err(|e| e.in_file(name))?,
            joints: numbered(f.joint.unwrap_or_default(), "joint", "DC joints")
                .map_err(|e| e.in_file(name))?,
            hard_limits: f.hard_limits.unwrap_or(d.hard_limits),
            homing_order: match f.homing_order {
                Some(v) => homing_order(&v).map_err(|e| e.in_file(name))?,
                None => d.homing_order,
            },
            host_timeout_ms: f.host_timeout_ms.unwrap_or(d.host_timeout_ms),
            pressure_advance: f.pressure_advance.unwrap_or(d.pressure_advance),
            pressure_advance_smooth_s: f
                .pressure_advance_smooth_s
                .unwrap_or(d.pressure_advance_smooth_s),
            sim: f.sim.unwrap_or_default(),
            offsets: d.offsets,
        };
        cfg.validate().map_err(|e| e.in_file(name))?;
        Ok(cfg)
    }

    /// Checks every value is in range.
    pub fn validate(&self) -> Result<(), ConfigError> {
        for (a, name) in self.axes.iter().zip(["x", "y", "z", "e"]) {
            let pos = |v: f64| v.is_finite() && v > 0.0;
            if !pos(a.steps_per_mm) || !pos(a.max_feed) || !pos(a.max_accel) {
                return Err(ConfigError::value(
                    format!("axis.{name}"),
                    "steps_per_mm, max_feed and max_accel must be greater than zero",
                ));
            }
            // What the board can be told: whole thousandths of a step per mm, whole mm/min and
            // mm/s² (docs/protocol.md), and a step rate that stays finite.
            if !(a.steps_per_mm >= MIN_STEPS_PER_MM && a.steps_per_mm <= MAX_STEPS_PER_MM) {
                return Err(ConfigError::value(
                    format!("axis.{name}.steps_per_mm"),
                    format!(
                        "{} is outside {MIN_STEPS_PER_MM}…{MAX_STEPS_PER_MM} steps per mm",
                        a.steps_per_mm
                    ),
                ));
            }
            if !(a.max_feed >= 1.0 && a.max_feed <= 1.0e6) {
                return Err(ConfigError::value(
                    format!("axis.{name}.max_feed"),
                    format!("{} is outside 1…1000000 mm/min", a.max_feed),
                ));
            }
            if !(a.max_accel >= 1.0 && a.max_accel <= 1.0e6) {
                return Err(ConfigError::value(
                    format!("axis.{name}.max_accel"),
                    format!("{} is outside 1…1000000 mm/s²", a.max_accel),
                ));
            }
            if !(a.max_jerk == 0.0 || (a.max_jerk >= 10.0 && a.max_jerk <= 1.0e9)) {
                return Err(ConfigError::value(
                    format!("axis.{name}.max_jerk"),
                    format!("{} is outside 10…1000000000 mm/s³ (0: none)", a.max_jerk),
                ));
            }
            if let Some(s) = &a.shaper {
                crate::shaping::check(name, s)?;
            }
            if paw_plan::Microstep::new(a.microstep).is_err() {
                return Err(ConfigError::value(
                    format!("axis.{name}.microstep"),
                    format!("{} is not one of 1, 2, 4, … 256", a.microstep),
                ));
            }
            check_microstep(a.driver, a.microstep)
                .map_err(|e| ConfigError::value(format!("axis.{name}.microstep"), e.to_string()))?;
            for (key, ns) in [
                ("step_pulse_ns", a.step_pulse_ns),
                ("dir_setup_ns", a.dir_setup_ns),
            ] {
                if ns.is_some_and(|ns| !(1..=100_000).contains(&ns)) {
                    return Err(ConfigError::value(
                        format!("axis.{name}.{key}"),
                        format!("{} is outside 1…100000 ns", ns.unwrap_or(0)),
                    ));
                }
            }
            if let Some((lo, hi)) = a.soft_limits {
                if !(lo.is_finite() && hi.is_finite()) {
                    return Err(ConfigError::value(
                        format!("axis.{name}.soft_limits"),
                        "the limits must be finite numbers",
                    ));
                }
                if !(lo < hi) {
                    return Err(ConfigError::value(
                        format!("axis.{name}.soft_limits"),
                        "the minimum must be below the maximum",
                    ));
                }
            }
            if a.endstop.is_some() {
                check_homing(a).map_err(|e| e.under(&format!("axis.{name}")))?;
            }
        }
        for k in (0..3).filter(|&k| self.axes[k].endstop.is_some()) {
            if !self.homing_order.contains(&k) {
                return Err(ConfigError::value(
                    "homing_order",
                    format!(
                        "axis {} has an endstop but is not in the order",
                        ["x", "y", "z"][k]
                    ),
                ));
            }
        }
        if self.axes[3].endstop.is_some() {
            return Err(ConfigError::value(
                "axis.e.endstop",
                "the extruder has no limit switch (X, Y and Z do)",
            ));
        }
        if self.hard_limits && self.limit_mask() == 0 {
            return Err(ConfigError::value(
                "hard_limits",
                "no axis has an endstop (set [axis.N] endstop = \"min\" or \"max\")",
            ));
        }
        if self
            .sim
            .endstops
            .mm()
            .iter()
            .flatten()
            .any(|v| !v.is_finite())
        {
            return Err(ConfigError::value(
                "sim.endstops",
                "positions must be finite numbers of mm",
            ));
        }
        let names = ["estop", "hold", "start"];
        for (s, name) in self.sim.buttons.seconds().iter().zip(names) {
            if s.is_some_and(|s| !(s.is_finite() && (0.0..=1.0e6).contains(&s))) {
                return Err(ConfigError::value(
                    format!("sim.buttons.{name}"),
                    "must be a time in seconds from 0 to 1000000",
                ));
            }
        }
        self.sim.resonance.check()?;
        if self.sim.melt_lag_s.is_some_and(|s| !(s > 0.0 && s <= 1.0)) {
            return Err(ConfigError::value(
                "sim.melt_lag_s",
                "must be a time in seconds above 0 and up to 1",
            ));
        }
        crate::shaping::check_advance(self)?;
        crate::shaping::check_fit(self)?;
        if self.sim.probe_z.is_some_and(|v| !v.is_finite()) {
            return Err(ConfigError::value(
                "sim.probe_z",
                "must be a finite number of mm",
            ));
        }
        if !(self.spindle_max_s > 0.0 && self.spindle_max_s.is_finite()) {
            return Err(ConfigError::value(
                "spindle.max_s",
                "must be greater than zero",
            ));
        }
        for (n, j) in self.joints.iter().enumerate() {
            if let Some(j) = j {
                j.validate(n)?;
            }
        }
        for (n, sv) in self.servos.iter().enumerate() {
            let Some(sv) = sv else { continue };
            let us = |v: f64| (1.0..=20_000.0).contains(&v);
            if !us(sv.min_us) || !us(sv.max_us) {
                return Err(ConfigError::value(
                    format!("servo.{n}"),
                    "min_us and max_us must be pulse widths of 1…20000 µs (a 50 Hz frame)",
                ));
            }
            if !(sv.min_deg < sv.max_deg) || !sv.min_deg.is_finite() || !sv.max_deg.is_finite() {
                return Err(ConfigError::value(
                    format!("servo.{n}"),
                    "min_deg must be below max_deg",
                ));
            }
        }
        if !(0.0..=0.5).contains(&self.ramp) {
            return Err(ConfigError::value("ramp", "must be in [0, 0.5]"));
        }
        if !(self.junction_deviation > 0.0 && self.junction_deviation <= MAX_JUNCTION_DEVIATION) {
            return Err(ConfigError::value(
                "junction_deviation",
                format!(
                    "{} is outside (0, {MAX_JUNCTION_DEVIATION}] mm",
                    self.junction_deviation
                ),
            ));
        }
        if !(ARC_TOLERANCE.contains(&self.arc_tolerance)) {
            return Err(ConfigError::value(
                "arc_tolerance",
                format!(
                    "{} is outside {}…{} mm (finer is below what a step resolves; coarser is no longer the arc)",
                    self.arc_tolerance,
                    ARC_TOLERANCE.start(),
                    ARC_TOLERANCE.end()
                ),
            ));
        }
        Ok(())
    }

    /// The board's hard-limit switch mask (`paw_hal::switch`): the axes with a switch, when
    /// `hard_limits` is on.
    pub fn limit_mask(&self) -> u16 {
        if !self.hard_limits {
            return 0;
        }
        (0..3)
            .filter(|&k| self.axes[k].endstop.is_some())
            .fold(0, |m, k| m | paw_hal::switch::limit(k))
    }

    /// Steps (as the driver counts them) per mm of axis `k`.
    pub fn steps_per_mm(&self, k: usize) -> f64 {
        self.axes[k].steps_per_mm
    }

    /// Axis `k`'s driver timing: the configured figures, else its driver's datasheet ones
    /// (a driver not named gets the slowest paw knows, the DRV8825's).
    pub fn timing(&self, k: usize) -> paw_hal::DriverTiming {
        let a = &self.axes[k];
        let sheet = a.driver.unwrap_or(BOARD_DRIVER).timing();
        paw_hal::DriverTiming {
            pulse_ns: a.step_pulse_ns.unwrap_or(sheet.pulse_ns),
            dir_setup_ns: a.dir_setup_ns.unwrap_or(sheet.dir_setup_ns),
            dual_edge: a.dual_edge,
        }
    }

    /// The most steps per second axis `k` takes on a board ticking at `tick_hz`: one step per
    /// pulse period, its pulse and gap rounded up to whole ticks (the board's own rule).
    pub fn max_step_rate(&self, k: usize, tick_hz: u32) -> f64 {
        self.timing(k).ticks(tick_hz).max_rate_hz(tick_hz)
    }
}

/// How long the device's main loop may take to see a contact and start the stop, s: the
/// homing checks allow for it on top of the braking distance.
const CONTACT_LATENCY_S: f64 = 0.002;

/// An axis' homing keys: speeds within the axis' feed, and a pull-off longer than the distance
/// the seek needs to stop in (else the pull-off could not release the switch).
fn check_homing(a: &AxisConfig) -> Result<(), ConfigError> {
    for (key, v) in [
        ("homing_seek", a.homing_seek),
        ("homing_feed", a.homing_feed),
    ] {
        if !(v > 0.0 && v <= a.max_feed) {
            return Err(ConfigError::value(
                key,
                format!(
                    "{v} mm/min must be greater than zero and at most max_feed ({} mm/min)",
                    a.max_feed
                ),
            ));
        }
    }
    if !(a.travel > 0.0 && a.travel <= 1.0e6) {
        return Err(ConfigError::value(
            "travel",
            format!("{} mm must be in (0, 1000000]", a.travel),
        ));
    }
    if !a.home_position.is_finite() || a.home_position.abs() > 1.0e6 {
        return Err(ConfigError::value(
            "home_position",
            format!("{} mm is out of range", a.home_position),
        ));
    }
    let v = a.homing_seek / 60.0;
    let stop = v * v / (2.0 * a.max_accel) + v * CONTACT_LATENCY_S;
    if !(a.pull_off > stop && a.pull_off <= a.travel) {
        return Err(ConfigError::value(
            "pull_off",
            format!(
                "{} mm must be longer than the {stop:.3} mm the seek at {} mm/min needs to stop (at max_accel {} mm/s²), and at most the travel",
                a.pull_off, a.homing_seek, a.max_accel
            ),
        ));
    }
    Ok(())
}

/// `homing_order = ["z", "x", "y"]`: axis names to indices, each once.
fn homing_order(names: &[String]) -> Result<Vec<usize>, ConfigError> {
    let bad = |why: String| ConfigError::value("homing_order", why);
    let mut out = Vec::new();
    for n in names {
        let k = match n.to_ascii_lowercase().as_str() {
            "x" => 0,
            "y" => 1,
            "z" => 2,
            _ => {
                return Err(bad(format!(
                    "`{n}` is not an axis with a switch (x, y or z)"
                )))
            }
        };
        if out.contains(&k) {
            return Err(bad(format!("`{n}` is named twice")));
        }
        out.push(k);
    }
    Ok(out)
}

/// `[servo.N]` or `[joint.N]` tables by number (`what`: the table's name; `outputs`: what the
/// board calls them, for the message).
fn numbered<T: Copy, const N: usize>(
    map: std::collections::BTreeMap<String, T>,
    what: &str,
    outputs: &str,
) -> Result<[Option<T>; N], ConfigError> {
    let mut out = [None; N];
    for (key, sv) in map {
        match key.parse::<usize>() {
            Ok(n) if n < N => out[n] = Some(sv),
            _ => {
                return Err(ConfigError::value(
                    format!("{what}.{key}"),
                    format!("{what}s are numbered 0…{} (the board's {outputs})", N - 1),
                ))
            }
        }
    }
    Ok(out)
}

/// The fewest steps per mm a board takes (its unit is a thousandth of a step per mm).
pub const MIN_STEPS_PER_MM: f64 = 0.01;
/// The most steps per mm (so that steps × µm stay inside the board's arithmetic, and an axis
/// still has ±1 m of travel in the step counter's ±2³⁰ steps).
pub const MAX_STEPS_PER_MM: f64 = 1_000_000.0;

/// Whether `driver` (when named) can select a divisor of `microstep`: the message says which
/// divisors it has.
pub fn check_microstep(
    driver: Option<paw_hal::Driver>,
    microstep: u32,
) -> Result<(), MicrostepError> {
    let Some(d) = driver else {
        return Ok(());
    };
    let log2 = microstep.trailing_zeros();
    if microstep.is_power_of_two() && d.supports(log2) {
        return Ok(());
    }
    let list: Vec<String> = d.divisors().map(|v| v.to_string()).collect();
    Err(MicrostepError {
        microstep,
        driver: d.name(),
        divisors: list.join(", "),
    })
}

/// A microstep divisor the named driver cannot select.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{microstep} is not a divisor the {driver} driver can select ({divisors})")]
pub struct MicrostepError {
    /// The divisor asked for.
    pub microstep: u32,
    /// The driver's name.
    pub driver: &'static str,
    /// The divisors it has, listed.
    pub divisors: String,
}
