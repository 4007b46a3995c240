//! Axis settings and exact unit ↔ step conversion.

use paw_hal::{Driver, DriverTiming};

/// The longest step pulse or direction set-up a configuration may ask for, ns (0.1 ms).
pub const MAX_TIMING_NS: u32 = 100_000;
use paw_plan::Microstep;
use paw_proto::msg::{AxisConfig, Micrometres};

/// One axis as the device knows it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AxisSettings {
    /// Steps per mm as the driver counts them (at `microstep`) × 1000.
    pub steps_per_mm_milli: u32,
    /// Microstep divisor.
    pub microstep: Microstep,
    /// Direction inverted.
    pub invert: bool,
    /// Max feed, mm/min.
    pub max_feed: u32,
    /// Max acceleration, mm/s².
    pub max_accel: u32,
    /// Max jerk, mm/s³ (0: none).
    pub max_jerk: u32,
    /// Soft limits in µm.
    pub soft_limits: Option<(Micrometres, Micrometres)>,
    /// The driver, which decides the microstep-select levels.
    pub driver: Driver,
    /// Its step timing (the datasheet's unless configured).
    pub timing: DriverTiming,
}

impl Default for AxisSettings {
    /// 1280 steps/mm: 80 full steps/mm (a 1.8° motor on a 2.5 mm/turn drive) at 1/16
    /// microstepping, 6000 mm/min, 1000 mm/s². The host configures every axis before it moves.
    fn default() -> Self {
        Self {
            steps_per_mm_milli: 1_280_000,
            microstep: Microstep::new(16).unwrap_or(Microstep::FULL),
            invert: false,
            max_feed: 6_000,
            max_accel: 1_000,
            max_jerk: 0,
            soft_limits: None,
            driver: Driver::Fixed,
            timing: Driver::Fixed.timing(),
        }
    }
}

impl AxisSettings {
    /// Validates a configuration message; `None` when a field is out of range. An axis with no
    /// driver named keeps `driver`, the one it had.
    pub fn from_config(c: &AxisConfig, driver: Driver) -> Option<Self> {
        let microstep = Microstep::new(u32::from(c.microstep)).ok()?;
        if c.steps_per_mm_milli == 0 || c.max_feed == 0 || c.max_accel == 0 {
            return None;
        }
        if let Some((lo, hi)) = c.soft_limits {
            if lo >= hi {
                return None;
            }
        }
        let driver = c.driver.map_or(driver, crate::wire::driver);
        let or = |ns: u32, datasheet: u32| if ns == 0 { datasheet } else { ns };
        let sheet = driver.timing();
        let timing = DriverTiming {
            pulse_ns: or(c.pulse_ns, sheet.pulse_ns),
            dir_setup_ns: or(c.dir_setup_ns, sheet.dir_setup_ns),
            dual_edge: c.dual_edge,
        };
        if timing.pulse_ns > MAX_TIMING_NS || timing.dir_setup_ns > MAX_TIMING_NS {
            return None;
        }
        Some(Self {
            steps_per_mm_milli: c.steps_per_mm_milli,
            microstep,
            invert: c.invert,
            max_feed: c.max_feed,
            max_accel: c.max_accel,
            max_jerk: c.max_jerk,
            soft_limits: c.soft_limits,
            driver,
            timing,
        })
    }

    /// Steps per 10⁶ µm: steps = µm · spm_milli / 10⁶ (exact integer product, rounded to the
    /// nearest step).
    fn numerator(&self) -> i128 {
        i128::from(self.steps_per_mm_milli)
    }

    /// The step nearest to `um`, if it fits the step counter (±2³⁰).
    pub fn to_steps(&self, um: Micrometres) -> Option<i32> {
        let p = i128::from(um) * self.numerator();
        let half = p.signum() * 500_000;
        // Nearly always within 64 bits: a division by a constant there is a multiply, while a
        // 128-bit division is a long software routine (on the host and the Cortex-M alike).
        let s = match i64::try_from(p + half) {
            Ok(q) => i128::from(q / 1_000_000),
            Err(_) => (p + half) / 1_000_000,
        };
        i32::try_from(s)
            .ok()
            .filter(|s| i64::from(*s).abs() <= paw_hal::MAX_STEPS)
    }

    /// The position in µm of step `s` (rounded).
    pub fn to_um(&self, s: i32) -> Micrometres {
        let n = self.numerator().max(1);
        let p = i128::from(s) * 1_000_000;
        let um = (p + p.signum() * n / 2) / n;
        i32::try_from(um).unwrap_or(if um > 0 { i32::MAX } else { i32::MIN })
    }

    /// The microstep-select levels for the current divisor; `None` when the driver has no pins.
    pub fn pin_levels(&self) -> Option<u8> {
        self.driver.levels(self.microstep.log2())
    }

    /// Millimetres per microstep.
    pub fn mm_per_step(&self) -> f32 {
        1000.0 / self.steps_per_mm_milli as f32
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_position_rounds_to_the_nearest_step_halves_away_from_zero_at_every_resolution() {
        let reference = |um: i32, n: u32| {
            let p = i128::from(um) * i128::from(n);
            let s = (p + p.signum() * 500_000) / 1_000_000;
            i32::try_from(s)
                .ok()
                .filter(|s| i64::from(*s).abs() <= paw_hal::MAX_STEPS)
        };
        let mut seed = 0x2545_f491_4f6c_dd1du64;
        let mut next = || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            seed
        };
        let edges = [i32::MIN, i32::MIN + 1, -1, 0, 1, 12_500, -12_500, i32::MAX];
        let resolutions = [1, 80_000, 1_280_000, 3_200_000, u32::MAX];
        let random = (0..100_000).map(|_| (next() as i32, next() as u32));
        let grid = edges
            .iter()
            .flat_map(|&um| resolutions.iter().map(move |&n| (um, n)));
        for (um, n) in grid.chain(random) {
            let a = AxisSettings {
                steps_per_mm_milli: n,
                ..AxisSettings::default()
            };
            assert_eq!(a.to_steps(um), reference(um, n), "{um} µm at {n}");
        }
    }
}
