//! Finding and reading the machine configuration file (its contents: [`crate::config`]), and
//! the table of its effective figures that `paw check --show-config` prints.

use std::path::{Path, PathBuf};

use crate::config::ConfigError;
use crate::MachineConfig;

/// Why a configuration file could not be read or written.
#[derive(Debug, thiserror::Error)]
pub enum FileError {
    /// The file could not be read or written.
    #[error("{file}: {error}")]
    Io {
        /// The file.
        file: String,
        /// What failed.
        error: std::io::Error,
    },
    /// Its contents are wrong (or, when writing, a key's table is a value in it).
    #[error(transparent)]
    Config(#[from] ConfigError),
}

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

/// The configuration file [`load`] reads: `explicit`, or the first on the search path; `None`
/// means the defaults.
pub fn config_path(explicit: Option<&Path>) -> Option<PathBuf> {
    match explicit {
        Some(p) => Some(p.to_path_buf()),
        None => search_path().into_iter().find(|p| p.is_file()),
    }
}

/// Loads `explicit`, or the first file on the search path, or the defaults; with the work
/// offsets of the state file beside it ([`offsets_path`]) when there is one.
pub fn load(explicit: Option<&Path>) -> Result<MachineConfig, FileError> {
    match config_path(explicit) {
        Some(p) => {
            let file = p.display().to_string();
            let text = std::fs::read_to_string(&p).map_err(|error| FileError::Io {
                file: file.clone(),
                error,
            })?;
            let mut cfg = MachineConfig::from_toml(&file, &text)?;
            cfg.offsets = load_offsets(&offsets_path(&p))?;
            Ok(cfg)
        }
        None => Ok(MachineConfig::default()),
    }
}

/// The state file that keeps a machine config's work offsets: `paw.toml` → `paw.offsets.toml`
/// beside it. A file of its own, not the config: the config is the user's text (comments,
/// version control, perhaps read-only), while the offsets change whenever a sender's "zero"
/// button is pressed — as Grbl keeps its coordinate data apart from its `$` settings.
pub fn offsets_path(config: &Path) -> PathBuf {
    let stem = config
        .file_stem()
        .map_or("paw".into(), |s| s.to_string_lossy().into_owned());
    config.with_file_name(format!("{stem}.offsets.toml"))
}

/// The offsets kept in `path`; none (all zero) when it does not exist.
pub fn load_offsets(path: &Path) -> Result<crate::wcs::Stored, FileError> {
    let file = path.display().to_string();
    match std::fs::read_to_string(path) {
        Ok(text) => toml::from_str(&text).map_err(|e| {
            FileError::Config(ConfigError::Syntax {
                file,
                message: e.to_string(),
            })
        }),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(Default::default()),
        Err(error) => Err(FileError::Io { file, error }),
    }
}

/// Writes `stored` to `path` whole or not at all (a new file renamed over the old one): a
/// power cut mid-write leaves the old offsets, never half of the new.
pub fn save_offsets(path: &Path, stored: &crate::wcs::Stored) -> Result<(), FileError> {
    let io = |error| FileError::Io {
        file: path.display().to_string(),
        error,
    };
    let tmp = path.with_extension("toml.new");
    std::fs::write(&tmp, stored.to_toml()).map_err(io)?;
    std::fs::rename(&tmp, path).map_err(io)
}

/// The effective per-axis figures of `cfg`, a line per axis; the step rates are those of a
/// board ticking at `tick_hz`.
pub fn describe(cfg: &MachineConfig, tick_hz: u32) -> String {
    let mut out = String::from(
        "axis  steps/mm  microstep  max_feed mm/min  max_accel mm/s²  max_jerk mm/s³  soft limits mm  endstop  driver           pulse/set-up ns  steps/s\n",
    );
    for (k, (a, name)) in cfg.axes.iter().zip(["x", "y", "z", "e"]).enumerate() {
        let limits = a
            .soft_limits
            .map_or("-".into(), |(lo, hi)| format!("[{lo}, {hi}]"));
        let endstop = a
            .endstop
            .map_or("-".into(), |e| format!("{e:?}").to_lowercase());
        let driver = a.driver.map_or_else(
            || format!("board's ({})", crate::config::BOARD_DRIVER.name()),
            |d| d.name().to_string(),
        );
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
            "{name:<5} {:<9} {:<10} {:<16} {:<16} {jerk:<15} {limits:<15} {endstop:<8} {driver:<16} {timing:<16} {:.0}\n",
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_named_file_is_read_and_a_missing_one_is_an_error_naming_it() {
        let dir = std::env::temp_dir().join(format!("paw-config-file-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("m.toml");
        std::fs::write(&path, "[axis.x]\nsteps_per_mm = 123\n").unwrap();
        assert_eq!(load(Some(&path)).unwrap().axes[0].steps_per_mm, 123.0);
        let missing = dir.join("none.toml");
        let e = load(Some(&missing)).unwrap_err();
        assert!(
            matches!(e, FileError::Io { .. }) && e.to_string().contains("none.toml"),
            "{e}"
        );
        std::fs::write(&path, "ramp = 2\n").unwrap();
        let e = load(Some(&path)).unwrap_err();
        assert!(
            matches!(&e, FileError::Config(c) if c.key() == Some("ramp")),
            "{e}"
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn offsets_saved_beside_a_config_are_loaded_with_it() {
        let dir = std::env::temp_dir().join(format!("paw-offsets-file-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("mill.toml");
        std::fs::write(&path, "").unwrap();
        let state = offsets_path(&path);
        assert_eq!(state, dir.join("mill.offsets.toml"));
        assert_eq!(load(Some(&path)).unwrap().offsets, Default::default());
        let mut s = crate::wcs::Stored::default();
        s.systems[1] = [1.0, 2.0, -3.5];
        s.g30 = [4.0, 5.0, 6.0];
        save_offsets(&state, &s).unwrap();
        assert_eq!(load(Some(&path)).unwrap().offsets, s);
        std::fs::write(&state, "G54 = 1\n").unwrap();
        let e = load(Some(&path)).unwrap_err();
        assert!(e.to_string().contains("mill.offsets.toml"), "{e}");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn the_description_has_a_line_per_axis_with_its_step_rate() {
        let text = describe(&MachineConfig::default(), 200_000);
        assert_eq!(text.lines().count(), 6, "{text}");
        assert!(text.lines().nth(1).unwrap().starts_with("x "), "{text}");
    }
}
