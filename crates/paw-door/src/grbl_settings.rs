//! Grbl's `$$` settings over paw's machine configuration: `$N` reads a figure of it, `$N=value`
//! changes it on the board and writes it back to the configuration file (keeping the file's
//! comments and layout). Settings paw has no figure for are reported at the value paw behaves
//! as, and refuse writes.

use paw_gcode::config::{ConfigError, Endstop};
use paw_gcode::config_edit::{Edit, Setting};
use paw_gcode::MachineConfig;

/// Why a `$N=value` is refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SettingError {
    /// The value is not a finite number.
    #[error("${0}: {1} is not a number")]
    NotANumber(u32, f64),
    /// `$0` outside what a driver's pulse can be.
    #[error("$0: {0} µs is outside 0.001…100 µs")]
    PulseRange(f64),
    /// A mask setting ($3, $23) that is not a whole number of the axes' bits.
    #[error("${0}: {1} is not an axis mask (a whole number 0…7: 1 X, 2 Y, 4 Z)")]
    Mask(u32, f64),
    /// A switch setting ($20, $21, $22) that is neither 0 nor 1.
    #[error("${0}: {1} is not 0 (off) or 1 (on)")]
    Flag(u32, f64),
    /// A value that must be greater than zero.
    #[error("${0}: {1} must be greater than zero")]
    NotPositive(u32, f64),
    /// A homing setting on a machine with no homing switch: it would do nothing.
    #[error("${0} sets homing, and no axis has an endstop: it would do nothing (set one in the machine config, or $22=1)")]
    NoHoming(u32),
    /// A travel ($130…) of an axis with no endstop: soft limits need a homed origin.
    #[error("${0} is the travel soft limits measure from home, and {1} has no endstop: it would do nothing")]
    NoEndstop(u32, char),
    /// A setting Grbl has and paw keeps fixed.
    #[error("${0} is fixed on a paw board (docs/frontends.md)")]
    Fixed(u32),
    /// A setting Grbl does not have.
    #[error("${0} is not a setting")]
    Unknown(u32),
    /// The configuration with the new value does not validate.
    #[error(transparent)]
    Config(#[from] ConfigError),
}

/// Every setting `$$` lists, in order, with its value.
pub fn list(cfg: &MachineConfig) -> Vec<(u32, f64)> {
    let mut v: Vec<(u32, f64)> = [0, 1, 2, 3, 4, 5, 6, 10, 11, 12, 13, 20, 21, 22, 23, 24, 25]
        .into_iter()
        .chain([26, 27, 30, 31, 32])
        .map(|n| (n, read(cfg, n).unwrap_or(0.0)))
        .collect();
    for base in [100, 110, 120, 130] {
        for k in 0..4 {
            v.push((base + k, read(cfg, base + k).unwrap_or(0.0)));
        }
    }
    v
}

fn mask(cfg: &MachineConfig, f: impl Fn(&paw_gcode::config::AxisConfig) -> bool) -> f64 {
    (0..3)
        .filter(|&k| f(&cfg.axes[k]))
        .map(|k| 1u32 << k)
        .sum::<u32>()
        .into()
}

/// The value of setting `n`; `None` for a setting Grbl does not have.
pub fn read(cfg: &MachineConfig, n: u32) -> Option<f64> {
    let x = &cfg.axes[0];
    Some(match n {
        // X's shortest step pulse, µs (its driver's datasheet figure unless configured); the
        // board rounds it up to whole 5 µs ticks. Drivers always on.
        0 => f64::from(cfg.timing(0).pulse_ns) / 1000.0,
        1 => 255.0,
        2 | 4..=6 | 13 | 31 | 32 => 0.0,
        3 => mask(cfg, |a| a.invert),
        10 => 3.0,
        11 => cfg.junction_deviation,
        12 => cfg.arc_tolerance,
        20 => f64::from(u8::from(
            cfg.axes[..3].iter().any(|a| a.soft_limits.is_some()),
        )),
        21 => f64::from(u8::from(cfg.hard_limits)),
        22 => f64::from(u8::from(cfg.axes[..3].iter().any(|a| a.endstop.is_some()))),
        // Grbl homes towards + unless the axis' bit is set.
        23 => mask(cfg, |a| a.endstop == Some(Endstop::Min)),
        24 => x.homing_feed,
        25 => x.homing_seek,
        26 => 0.0,
        27 => x.pull_off,
        30 => cfg.spindle_max_s,
        100..=103 => cfg.axes[(n - 100) as usize].steps_per_mm,
        110..=113 => cfg.axes[(n - 110) as usize].max_feed,
        120..=123 => cfg.axes[(n - 120) as usize].max_accel,
        130..=133 => cfg.axes[(n - 130) as usize].travel,
        _ => return None,
    })
}

/// Refuses a value of the wrong kind for setting `n`, and settings of what the machine lacks.
fn check_kind(cfg: &MachineConfig, n: u32, v: f64) -> Result<(), SettingError> {
    let homing = cfg.axes[..3].iter().any(|a| a.endstop.is_some());
    match n {
        3 | 23 if !(v.fract() == 0.0 && (0.0..=7.0).contains(&v)) => Err(SettingError::Mask(n, v)),
        20..=22 if v != 0.0 && v != 1.0 => Err(SettingError::Flag(n, v)),
        23..=27 if !homing => Err(SettingError::NoHoming(n)),
        11 | 12 | 24 | 25 | 27 | 30 | 100..=133 if !(v > 0.0) => {
            Err(SettingError::NotPositive(n, v))
        }
        130..=132 if cfg.axes[(n - 130) as usize].endstop.is_none() => Err(
            SettingError::NoEndstop(n, ['X', 'Y', 'Z'][(n - 130) as usize]),
        ),
        _ => Ok(()),
    }
}

/// Changes setting `n` to `v` in `cfg` (which then must still validate): the file edits that
/// keep it ([`MachineConfig::edits`]), or why it cannot be written.
pub fn write(cfg: &mut MachineConfig, n: u32, v: f64) -> Result<Vec<Edit>, SettingError> {
    if !v.is_finite() {
        return Err(SettingError::NotANumber(n, v));
    }
    check_kind(cfg, n, v)?;
    let flag = v != 0.0;
    let bits = v as u32;
    let setting = match n {
        0 => {
            // Every axis' shortest step pulse, as Grbl's one setting is.
            let ns = (v * 1000.0).round();
            if !(1.0..=100_000.0).contains(&ns) {
                return Err(SettingError::PulseRange(v));
            }
            for a in &mut cfg.axes {
                a.step_pulse_ns = Some(ns as u32);
            }
            Setting::StepPulse
        }
        3 => {
            for (k, a) in cfg.axes[..3].iter_mut().enumerate() {
                a.invert = bits & (1 << k) != 0;
            }
            Setting::Invert
        }
        11 => {
            cfg.junction_deviation = v;
            Setting::JunctionDeviation
        }
        12 => {
            cfg.arc_tolerance = v;
            Setting::ArcTolerance
        }
        20 => {
            for a in &mut cfg.axes[..3] {
                a.soft_limits = flag.then_some((0.0, a.travel));
            }
            Setting::SoftLimits
        }
        21 => {
            cfg.hard_limits = flag;
            Setting::HardLimits
        }
        22 | 23 => {
            let homing = if n == 22 {
                flag
            } else {
                read(cfg, 22) == Some(1.0)
            };
            let toward_min = if n == 23 {
                bits
            } else {
                read(cfg, 23).unwrap_or(7.0) as u32
            };
            for (k, a) in cfg.axes[..3].iter_mut().enumerate() {
                let end = if toward_min & (1 << k) != 0 || (n == 22 && a.endstop.is_none()) {
                    Endstop::Min
                } else {
                    Endstop::Max
                };
                a.endstop = homing.then_some(end);
            }
            Setting::Endstops
        }
        24 | 25 | 27 => {
            for a in &mut cfg.axes[..3] {
                *match n {
                    24 => &mut a.homing_feed,
                    25 => &mut a.homing_seek,
                    _ => &mut a.pull_off,
                } = v;
            }
            match n {
                24 => Setting::HomingFeed,
                25 => Setting::HomingSeek,
                _ => Setting::PullOff,
            }
        }
        30 => {
            cfg.spindle_max_s = v;
            Setting::SpindleMaxS
        }
        100..=133 if (n % 10) < 4 => {
            let k = (n % 10) as usize;
            let a = &mut cfg.axes[k];
            let (field, setting) = match n / 10 {
                10 => (&mut a.steps_per_mm, Setting::StepsPerMm(k)),
                11 => (&mut a.max_feed, Setting::MaxFeed(k)),
                12 => (&mut a.max_accel, Setting::MaxAccel(k)),
                _ => (&mut a.travel, Setting::Travel(k)),
            };
            *field = v;
            setting
        }
        _ if read(cfg, n).is_some() => return Err(SettingError::Fixed(n)),
        _ => return Err(SettingError::Unknown(n)),
    };
    cfg.validate()?;
    Ok(cfg.edits(setting))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn values_of_the_wrong_kind_are_refused_not_truncated() {
        let mut cfg = MachineConfig::default();
        cfg.axes[0].endstop = Some(Endstop::Min);
        for (n, v) in [(3, -1.0), (3, 1.5), (23, 99.0), (21, 2.0), (110, 0.0)] {
            let before = cfg.clone();
            assert!(write(&mut cfg, n, v).is_err(), "${n}={v}");
            assert_eq!(cfg, before, "${n}={v} changed nothing");
        }
        assert!(write(&mut cfg, 3, 5.0).is_ok());
        assert!(cfg.axes[0].invert && !cfg.axes[1].invert && cfg.axes[2].invert);
    }

    #[test]
    fn homing_settings_of_a_machine_without_switches_say_they_would_do_nothing() {
        let mut cfg = MachineConfig::default();
        for n in [24, 25, 27, 130] {
            let e = write(&mut cfg, n, 100.0).unwrap_err();
            assert!(e.to_string().contains("would do nothing"), "${n}: {e}");
        }
        cfg.axes[0].endstop = Some(Endstop::Min);
        assert!(write(&mut cfg, 24, 100.0).is_ok());
        assert!(write(&mut cfg, 130, 250.0).is_ok());
        assert!(write(&mut cfg, 131, 250.0).is_err(), "Y has no endstop");
    }
}
