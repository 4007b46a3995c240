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
    let path = match explicit {
        Some(p) => Some(p.to_path_buf()),
        None => search_path().into_iter().find(|p| p.is_file()),
    };
    match path {
        Some(p) => {
            let text = std::fs::read_to_string(&p)
                .map_err(|e| UsageError(format!("{}: {e}", p.display())))?;
            MachineConfig::from_toml(&p.display().to_string(), &text).map_err(UsageError)
        }
        None => Ok(MachineConfig::default()),
    }
}
