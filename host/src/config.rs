//! Finding and reading the machine configuration file (its contents: [`paw_gcode::config`]).

use std::path::{Path, PathBuf};

use paw_gcode::MachineConfig;

use crate::UsageError;

/// The default search path: `./paw.toml`, then `$XDG_CONFIG_HOME/paw/config.toml`
/// (or `~/.config/paw/config.toml`).
pub fn search_path() -> Vec<PathBuf> {
    let mut v = vec![PathBuf::from("paw.toml")];
    if let Some(x) = std::env::var_os("XDG_CONFIG_HOME") {
        v.push(Path::new(&x).join("paw/config.toml"));
    } else if let Some(h) = std::env::var_os("HOME") {
        v.push(Path::new(&h).join(".config/paw/config.toml"));
    }
    v
}

/// Loads `--config FILE`, or the first file on the search path, or the defaults.
pub fn load_config(explicit: Option<&Path>) -> Result<MachineConfig, UsageError> {
    load_config_from(config_path(explicit).as_deref())
}

/// The configuration file `load_config` reads: `--config FILE`, or the first on the search
/// path; `None` means the defaults.
pub fn config_path(explicit: Option<&Path>) -> Option<PathBuf> {
    match explicit {
        Some(p) => Some(p.to_path_buf()),
        None => search_path().into_iter().find(|p| p.is_file()),
    }
}

/// The effective per-axis figures of `cfg`, as `paw check --show-config` prints them; the step
/// rates are those of a board ticking at `tick_hz`.
pub fn describe(cfg: &MachineConfig, tick_hz: u32) -> String {
    let mut out = String::from(
        "axis  steps/mm  microstep  max_feed mm/min  max_accel mm/s²  max_jerk mm/s³  soft limits mm  endstop  driver  pulse/set-up ns  steps/s\n",
    );
    for (k, (a, name)) in cfg.axes.iter().zip(["x", "y", "z", "e"]).enumerate() {
        let limits = a
            .soft_limits
            .map_or("-".into(), |(lo, hi)| format!("[{lo}, {hi}]"));
        let endstop = a
            .endstop
            .map_or("-".into(), |e| format!("{e:?}").to_lowercase());
        let driver = a.driver.map_or("board's".into(), |d| d.name().to_string());
        let jerk = if a.max_jerk > 0.0 {
            a.max_jerk.to_string()
        } else {
            "-".into()
        };
        let t = cfg.timing(k);
        let timing = format!(
            "{}/{}{}",
            t.pulse_ns,
            t.dir_setup_ns,
            if t.dual_edge { ",dual-edge" } else { "" }
        );
        out += &format!(
            "{name:<5} {:<9} {:<10} {:<16} {:<16} {jerk:<15} {limits:<15} {endstop:<8} {driver:<7} {timing:<16} {:.0}\n",
            a.steps_per_mm,
            a.microstep,
            a.max_feed,
            a.max_accel,
            cfg.max_step_rate(k, tick_hz)
        );
    }
    out += &format!(
        "junction_deviation {} mm, arc_tolerance {} mm, ramp {}, hard_limits {}, spindle max_s {}\n",
        cfg.junction_deviation, cfg.arc_tolerance, cfg.ramp, cfg.hard_limits, cfg.spindle_max_s
    );
    out
}

fn load_config_from(path: Option<&Path>) -> Result<MachineConfig, UsageError> {
    match path {
        Some(p) => {
            let text = std::fs::read_to_string(p)
                .map_err(|e| UsageError::new(format!("{}: {e}", p.display())))?;
            MachineConfig::from_toml(&p.display().to_string(), &text).map_err(UsageError::new)
        }
        None => Ok(MachineConfig::default()),
    }
}
