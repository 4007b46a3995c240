//! The machine configuration for a command: `--config FILE` or the search path
//! ([`paw_gcode::config_file`]), its problems as usage errors.

use std::path::Path;

use paw_gcode::MachineConfig;

use crate::UsageError;

/// Loads `--config FILE`, or the first file on the search path, or the defaults. An axis
/// whose `driver` the file leaves to the board is held to the board's driver (the simulated
/// board's A4988, what `paw_host::prepare::drivers` assumes): a microstep it cannot select is
/// an error naming the key, the driver and its divisors, not a refusal by the board later.
pub fn load_config(explicit: Option<&Path>) -> Result<MachineConfig, UsageError> {
    let cfg = paw_gcode::config_file::load(explicit).map_err(UsageError::new)?;
    let drivers = paw_host::prepare::drivers(&cfg);
    for (k, name) in ["x", "y", "z", "e"].iter().enumerate() {
        let a = &cfg.axes[k];
        if a.driver.is_none() {
            paw_gcode::config::check_microstep(Some(drivers[k]), a.microstep).map_err(|e| {
                let file = paw_gcode::config_file::config_path(explicit)
                    .map_or("the default config".into(), |p| p.display().to_string());
                UsageError::new(format!(
                    "{file}: axis.{name}.microstep: {e} (no `driver` is set, so the board's)"
                ))
            })?;
        }
    }
    Ok(cfg)
}
