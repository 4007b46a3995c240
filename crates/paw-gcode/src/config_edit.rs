//! A machine configuration writing its own changes back to its file: [`MachineConfig::edits`]
//! turns a changed figure into the keys that hold it (named here, beside the file's shape in
//! `config.rs`, and nowhere else), and [`save`] applies them to the file with `toml_edit`,
//! keeping its comments and layout.

use std::path::Path;

use toml_edit::{value, Array, DocumentMut, Item};

use crate::config::{ConfigError, Endstop, MachineConfig};
use crate::config_file::FileError;

/// Axis tables of the configuration file, X Y Z E.
const AXES: [&str; 4] = ["x", "y", "z", "e"];

/// A figure of the configuration that can be written back to its file.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Setting {
    /// Every axis' `step_pulse_ns`.
    StepPulse,
    /// X, Y and Z's `invert`.
    Invert,
    /// `junction_deviation`.
    JunctionDeviation,
    /// `arc_tolerance`.
    ArcTolerance,
    /// X, Y and Z's `soft_limits`.
    SoftLimits,
    /// `hard_limits`.
    HardLimits,
    /// X, Y and Z's `endstop`.
    Endstops,
    /// X, Y and Z's `homing_feed`.
    HomingFeed,
    /// X, Y and Z's `homing_seek`.
    HomingSeek,
    /// X, Y and Z's `pull_off`.
    PullOff,
    /// `[spindle] max_s`.
    SpindleMaxS,
    /// Axis k's `steps_per_mm`.
    StepsPerMm(usize),
    /// Axis k's `max_feed`.
    MaxFeed(usize),
    /// Axis k's `max_accel`.
    MaxAccel(usize),
    /// Axis k's `travel`.
    Travel(usize),
}

/// One key to write into the file: its table path, the key, the new value (`None`: remove).
#[derive(Debug, Clone)]
pub struct Edit {
    path: Vec<&'static str>,
    key: &'static str,
    item: Option<Item>,
}

impl Edit {
    /// The key's dotted path from the file's root (`axis.x.steps_per_mm`).
    pub fn key(&self) -> String {
        let mut parts = self.path.clone();
        parts.push(self.key);
        parts.join(".")
    }
}

fn at(path: &[&'static str], key: &'static str, item: Option<Item>) -> Edit {
    Edit {
        path: path.to_vec(),
        key,
        item,
    }
}

impl MachineConfig {
    /// The file edits that write this configuration's value of `setting` back (an axis index
    /// past E writes nothing).
    pub fn edits(&self, setting: Setting) -> Vec<Edit> {
        let xyz = || self.axes[..3].iter().zip(AXES);
        match setting {
            Setting::StepPulse => self
                .axes
                .iter()
                .zip(AXES)
                .map(|(a, name)| {
                    let item = a.step_pulse_ns.map(|ns| value(i64::from(ns)));
                    at(&["axis", name], "step_pulse_ns", item)
                })
                .collect(),
            Setting::Invert => xyz()
                .map(|(a, name)| at(&["axis", name], "invert", Some(value(a.invert))))
                .collect(),
            Setting::JunctionDeviation => {
                vec![at(
                    &[],
                    "junction_deviation",
                    Some(value(self.junction_deviation)),
                )]
            }
            Setting::ArcTolerance => {
                vec![at(&[], "arc_tolerance", Some(value(self.arc_tolerance)))]
            }
            Setting::SoftLimits => xyz()
                .map(|(a, name)| {
                    let item = a.soft_limits.map(|(lo, hi)| {
                        let mut arr = Array::new();
                        arr.push(lo);
                        arr.push(hi);
                        value(arr)
                    });
                    at(&["axis", name], "soft_limits", item)
                })
                .collect(),
            Setting::HardLimits => vec![at(&[], "hard_limits", Some(value(self.hard_limits)))],
            Setting::Endstops => xyz()
                .map(|(a, name)| {
                    let item = a
                        .endstop
                        .map(|e| value(if e == Endstop::Min { "min" } else { "max" }));
                    at(&["axis", name], "endstop", item)
                })
                .collect(),
            Setting::HomingFeed => xyz()
                .map(|(a, name)| at(&["axis", name], "homing_feed", Some(value(a.homing_feed))))
                .collect(),
            Setting::HomingSeek => xyz()
                .map(|(a, name)| at(&["axis", name], "homing_seek", Some(value(a.homing_seek))))
                .collect(),
            Setting::PullOff => xyz()
                .map(|(a, name)| at(&["axis", name], "pull_off", Some(value(a.pull_off))))
                .collect(),
            Setting::SpindleMaxS => {
                vec![at(&["spindle"], "max_s", Some(value(self.spindle_max_s)))]
            }
            Setting::StepsPerMm(k)
            | Setting::MaxFeed(k)
            | Setting::MaxAccel(k)
            | Setting::Travel(k) => {
                let (Some(a), Some(&name)) = (self.axes.get(k), AXES.get(k)) else {
                    return Vec::new();
                };
                let (key, v) = match setting {
                    Setting::StepsPerMm(_) => ("steps_per_mm", a.steps_per_mm),
                    Setting::MaxFeed(_) => ("max_feed", a.max_feed),
                    Setting::MaxAccel(_) => ("max_accel", a.max_accel),
                    _ => ("travel", a.travel),
                };
                vec![at(&["axis", name], key, Some(value(v)))]
            }
        }
    }
}

/// Applies `edits` to the configuration file at `path` (created when missing), keeping the
/// rest of it as it was.
pub fn save(path: &Path, edits: Vec<Edit>) -> Result<(), FileError> {
    let file = path.display().to_string();
    let io = |error| FileError::Io {
        file: file.clone(),
        error,
    };
    let text = match std::fs::read_to_string(path) {
        Ok(t) => t,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => String::new(),
        Err(e) => return Err(io(e)),
    };
    let mut doc: DocumentMut =
        text.parse()
            .map_err(|e: toml_edit::TomlError| ConfigError::Syntax {
                file: file.clone(),
                message: e.to_string(),
            })?;
    for e in edits {
        let mut table = doc.as_table_mut();
        for part in &e.path {
            let entry = table.entry(part).or_insert(toml_edit::table());
            if let Some(t) = entry.as_table_mut() {
                t.set_implicit(true);
            }
            table = entry.as_table_mut().ok_or_else(|| {
                ConfigError::value(*part, "is a value in the file, not a table").in_file(&file)
            })?;
        }
        match e.item {
            Some(item) => {
                table.insert(e.key, item);
            }
            None => {
                table.remove(e.key);
            }
        }
    }
    std::fs::write(path, doc.to_string()).map_err(io)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn written_edits_read_back_as_the_same_configuration_and_keep_the_files_comments() {
        let dir = std::env::temp_dir().join(format!("paw-config-edit-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("paw.toml");
        std::fs::write(&path, "# my machine\n[axis.x]\nsteps_per_mm = 80 # belt\n").unwrap();
        let mut cfg =
            MachineConfig::from_toml("paw.toml", &std::fs::read_to_string(&path).unwrap()).unwrap();
        cfg.axes[1].max_feed = 1234.0;
        cfg.hard_limits = false;
        cfg.axes[2].soft_limits = Some((0.0, 50.0));
        let mut edits = cfg.edits(Setting::MaxFeed(1));
        edits.extend(cfg.edits(Setting::HardLimits));
        edits.extend(cfg.edits(Setting::SoftLimits));
        assert_eq!(edits[0].key(), "axis.y.max_feed");
        save(&path, edits).unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        assert!(
            text.contains("# my machine") && text.contains("# belt"),
            "{text}"
        );
        let back = MachineConfig::from_toml("paw.toml", &text).unwrap();
        assert_eq!(back.axes[1].max_feed, 1234.0);
        assert!(!back.hard_limits);
        assert_eq!(back.axes[2].soft_limits, Some((0.0, 50.0)));
        assert_eq!(
            back.axes[0].soft_limits, None,
            "a limit not set stays absent"
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn every_setting_names_keys_the_file_reader_knows() {
        let cfg = MachineConfig::default();
        let all = [
            Setting::StepPulse,
            Setting::Invert,
            Setting::JunctionDeviation,
            Setting::ArcTolerance,
            Setting::SoftLimits,
            Setting::HardLimits,
            Setting::Endstops,
            Setting::HomingFeed,
            Setting::HomingSeek,
            Setting::PullOff,
            Setting::SpindleMaxS,
            Setting::StepsPerMm(3),
            Setting::MaxFeed(0),
            Setting::MaxAccel(1),
            Setting::Travel(2),
        ];
        for s in all {
            let mut doc = DocumentMut::new();
            for e in cfg.edits(s) {
                let mut table = doc.as_table_mut();
                for part in &e.path {
                    table = table
                        .entry(part)
                        .or_insert(toml_edit::table())
                        .as_table_mut()
                        .unwrap();
                }
                // A removed key is written with a value, to check its name.
                table.insert(e.key, e.item.unwrap_or_else(|| value(1.0)));
            }
            // The reader refuses unknown keys: each edit's key is one it reads.
            let text = doc.to_string();
            let parsed: Result<toml::Value, _> = toml::from_str(&text);
            assert!(parsed.is_ok(), "{s:?}: {text}");
            if let Err(e) = MachineConfig::from_toml("t.toml", &text) {
                assert!(
                    !e.to_string().contains("unknown field"),
                    "{s:?} writes a key the reader does not know: {e}"
                );
            }
        }
        assert!(cfg.edits(Setting::Travel(9)).is_empty());
    }
}
