//! The machine configuration for a command: `--config FILE` or the search path
//! ([`paw_gcode::config_file`]), its problems as usage errors.

use std::path::Path;

use paw_gcode::MachineConfig;

use crate::UsageError;

/// Loads `--config FILE`, or the first file on the search path, or the defaults.
pub fn load_config(explicit: Option<&Path>) -> Result<MachineConfig, UsageError> {
    paw_gcode::config_file::load(explicit).map_err(UsageError::new)
}
