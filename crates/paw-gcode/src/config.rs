//! The machine configuration (TOML text) and its defaults (docs/gcode.md lists them). Finding
//! and reading the file is the caller's job.

use serde::Deserialize;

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
    /// Soft limits (min, max) in mm; none unless set.
    pub soft_limits: Option<(f64, f64)>,
    /// Reverse the direction pin.
    pub invert: bool,
    /// The stepper driver (`a4988`, `drv8825`, `tmc2209-standalone`, `fixed`), which decides
    /// the microstep-select pin levels and the divisors there are; unset keeps the board's own.
    pub driver: Option<paw_hal::Driver>,
}

impl AxisConfig {
    fn with(steps_per_mm: f64, max_feed: f64, max_accel: f64) -> Self {
        Self {
            steps_per_mm,
            microstep: 16,
            max_feed,
            max_accel,
            soft_limits: None,
            invert: false,
            driver: None,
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
    soft_limits: Option<(f64, f64)>,
    invert: Option<bool>,
    driver: Option<paw_hal::Driver>,
}

impl AxisFile {
    fn over(self, d: AxisConfig) -> AxisConfig {
        AxisConfig {
            steps_per_mm: self.steps_per_mm.unwrap_or(d.steps_per_mm),
            microstep: self.microstep.unwrap_or(d.microstep),
            max_feed: self.max_feed.unwrap_or(d.max_feed),
            max_accel: self.max_accel.unwrap_or(d.max_accel),
            soft_limits: self.soft_limits.or(d.soft_limits),
            invert: self.invert.unwrap_or(d.invert),
            driver: self.driver.or(d.driver),
        }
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
}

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
}

impl Default for MachineConfig {
    fn default() -> Self {
        Self {
            axes: [x_default(), x_default(), z_default(), e_default()],
            ramp: 0.0,
            junction_deviation: 0.02,
            arc_tolerance: 0.01,
            port: None,
            baud: 115_200,
        }
    }
}

impl MachineConfig {
    /// Parses a configuration file's text; `name` is used in messages.
    pub fn from_toml(name: &str, text: &str) -> Result<Self, String> {
        let f: File = toml::from_str(text).map_err(|e| format!("{name}: {e}"))?;
        let d = Self::default();
        let [dx, dy, dz, de] = d.axes.clone();
        let a = f.axis.unwrap_or_default();
        let axes = [a.x.over(dx), a.y.over(dy), a.z.over(dz), a.e.over(de)];
        let cfg = Self {
            axes,
            ramp: f.ramp.unwrap_or(d.ramp),
            junction_deviation: f.junction_deviation.unwrap_or(d.junction_deviation),
            arc_tolerance: f.arc_tolerance.unwrap_or(d.arc_tolerance),
            port: f.port,
            baud: f.baud.unwrap_or(d.baud),
        };
        cfg.validate().map_err(|e| format!("{name}: {e}"))?;
        Ok(cfg)
    }

    /// Checks every value is in range.
    pub fn validate(&self) -> Result<(), String> {
        for (a, name) in self.axes.iter().zip(["x", "y", "z", "e"]) {
            let pos = |v: f64| v.is_finite() && v > 0.0;
            if !pos(a.steps_per_mm) || !pos(a.max_feed) || !pos(a.max_accel) {
                return Err(format!(
                    "axis.{name}: steps_per_mm, max_feed and max_accel must be greater than zero"
                ));
            }
            // What the board can be told: whole thousandths of a step per mm, whole mm/min and
            // mm/s² (docs/protocol.md), and a step rate that stays finite.
            if !(a.steps_per_mm >= MIN_STEPS_PER_MM && a.steps_per_mm <= MAX_STEPS_PER_MM) {
                return Err(format!(
                    "axis.{name}.steps_per_mm: {} is outside {MIN_STEPS_PER_MM}…{MAX_STEPS_PER_MM} steps per mm",
                    a.steps_per_mm
                ));
            }
            if !(a.max_feed >= 1.0 && a.max_feed <= 1.0e6) {
                return Err(format!(
                    "axis.{name}.max_feed: {} is outside 1…1000000 mm/min",
                    a.max_feed
                ));
            }
            if !(a.max_accel >= 1.0 && a.max_accel <= 1.0e6) {
                return Err(format!(
                    "axis.{name}.max_accel: {} is outside 1…1000000 mm/s²",
                    a.max_accel
                ));
            }
            if paw_plan::Microstep::new(a.microstep).is_err() {
                return Err(format!(
                    "axis.{name}.microstep: {} is not one of 1, 2, 4, … 256",
                    a.microstep
                ));
            }
            check_microstep(a.driver, a.microstep)
                .map_err(|e| format!("axis.{name}.microstep: {e}"))?;
            if let Some((lo, hi)) = a.soft_limits {
                if !(lo < hi) {
                    return Err(format!(
                        "axis.{name}.soft_limits: the minimum must be below the maximum"
                    ));
                }
            }
        }
        if !(0.0..=0.5).contains(&self.ramp) {
            return Err("ramp must be in [0, 0.5]".into());
        }
        if !(self.junction_deviation > 0.0) || !(self.arc_tolerance > 0.0) {
            return Err("junction_deviation and arc_tolerance must be greater than zero".into());
        }
        Ok(())
    }

    /// Steps (as the driver counts them) per mm of axis `k`.
    pub fn steps_per_mm(&self, k: usize) -> f64 {
        self.axes[k].steps_per_mm
    }

    /// Checks the configuration against a board that steps at most `max_step_rate` steps/s per
    /// axis: an axis whose `max_feed` needs more is refused, naming the key and the figures.
    pub fn check_step_rate(&self, max_step_rate: f64) -> Result<(), String> {
        for (k, name) in ["x", "y", "z", "e"].iter().enumerate() {
            let a = &self.axes[k];
            let rate = a.max_feed / 60.0 * a.steps_per_mm;
            if rate > max_step_rate * (1.0 + 1e-9) {
                return Err(format!(
                    "axis.{name}.max_feed: {} mm/min at {} steps/mm is {rate:.0} steps/s; the board steps at most {max_step_rate:.0} steps/s per axis (at most {:.0} mm/min here)",
                    a.max_feed,
                    a.steps_per_mm,
                    max_step_rate / a.steps_per_mm * 60.0
                ));
            }
        }
        Ok(())
    }
}

/// The fewest steps per mm a board takes (its unit is a thousandth of a step per mm).
pub const MIN_STEPS_PER_MM: f64 = 0.01;
/// The most steps per mm (so that steps × µm stay inside the board's arithmetic, and an axis
/// still has ±1 m of travel in the step counter's ±2³⁰ steps).
pub const MAX_STEPS_PER_MM: f64 = 1_000_000.0;

/// Whether `driver` (when named) can select a divisor of `microstep`: the message says which
/// divisors it has.
pub fn check_microstep(driver: Option<paw_hal::Driver>, microstep: u32) -> Result<(), String> {
    let Some(d) = driver else {
        return Ok(());
    };
    let log2 = microstep.trailing_zeros();
    if microstep.is_power_of_two() && d.supports(log2) {
        return Ok(());
    }
    let list: Vec<String> = d.divisors().map(|v| v.to_string()).collect();
    Err(format!(
        "{microstep} is not a divisor the {} driver can select ({})",
        d.name(),
        list.join(", ")
    ))
}
