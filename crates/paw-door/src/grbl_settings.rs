//! Grbl's `$$` settings over paw's machine configuration: `$N` reads a figure of it, `$N=value`
//! changes it on the board and writes it back to the configuration file (keeping the file's
//! comments and layout). Settings paw has no figure for are reported at the value paw behaves
//! as, and refuse writes.

use std::path::Path;

use paw_gcode::config::Endstop;
use paw_gcode::MachineConfig;
use toml_edit::{value, Array, DocumentMut, Item};

/// Axis tables of the configuration file, X Y Z E.
const AXES: [&str; 4] = ["x", "y", "z", "e"];

/// One key to write into the file: its table path, the key, the new value (`None`: remove).
pub struct Edit {
    path: Vec<&'static str>,
    key: &'static str,
    item: Option<Item>,
}

fn edit(path: &[&'static str], key: &'static str, item: Option<Item>) -> Edit {
    Edit {
        path: path.to_vec(),
        key,
        item,
    }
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

/// Changes setting `n` to `v` in `cfg` (which then must still validate): the file edits that
/// keep it, or why it cannot be written.
pub fn write(cfg: &mut MachineConfig, n: u32, v: f64) -> Result<Vec<Edit>, String> {
    if !v.is_finite() {
        return Err(format!("${n}: {v} is not a number"));
    }
    let flag = v != 0.0;
    let bits = v as u32;
    let mut edits = Vec::new();
    match n {
        0 => {
            // Every axis' shortest step pulse, as Grbl's one setting is.
            let ns = (v * 1000.0).round();
            if !(1.0..=100_000.0).contains(&ns) {
                return Err(format!("$0: {v} µs is outside 0.001…100 µs"));
            }
            for (k, &name) in AXES.iter().enumerate() {
                cfg.axes[k].step_pulse_ns = Some(ns as u32);
                edits.push(edit(
                    &["axis", name],
                    "step_pulse_ns",
                    Some(value(ns as i64)),
                ));
            }
        }
        3 => {
            for (k, &name) in AXES[..3].iter().enumerate() {
                cfg.axes[k].invert = bits & (1 << k) != 0;
                edits.push(edit(
                    &["axis", name],
                    "invert",
                    Some(value(cfg.axes[k].invert)),
                ));
            }
        }
        11 => {
            cfg.junction_deviation = v;
            edits.push(edit(&[], "junction_deviation", Some(value(v))));
        }
        12 => {
            cfg.arc_tolerance = v;
            edits.push(edit(&[], "arc_tolerance", Some(value(v))));
        }
        20 => {
            for (k, &name) in AXES[..3].iter().enumerate() {
                let a = &mut cfg.axes[k];
                a.soft_limits = flag.then_some((0.0, a.travel));
                let item = a.soft_limits.map(|(lo, hi)| {
                    let mut arr = Array::new();
                    arr.push(lo);
                    arr.push(hi);
                    value(arr)
                });
                edits.push(edit(&["axis", name], "soft_limits", item));
            }
        }
        21 => {
            cfg.hard_limits = flag;
            edits.push(edit(&[], "hard_limits", Some(value(flag))));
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
            for (k, &name) in AXES[..3].iter().enumerate() {
                let end =
                    if toward_min & (1 << k) != 0 || (n == 22 && cfg.axes[k].endstop.is_none()) {
                        Endstop::Min
                    } else {
                        Endstop::Max
                    };
                cfg.axes[k].endstop = homing.then_some(end);
                let item = homing.then(|| value(if end == Endstop::Min { "min" } else { "max" }));
                edits.push(edit(&["axis", name], "endstop", item));
            }
        }
        24 | 25 | 27 => {
            let key = match n {
                24 => "homing_feed",
                25 => "homing_seek",
                _ => "pull_off",
            };
            for (k, &name) in AXES[..3].iter().enumerate() {
                let a = &mut cfg.axes[k];
                *match n {
                    24 => &mut a.homing_feed,
                    25 => &mut a.homing_seek,
                    _ => &mut a.pull_off,
                } = v;
                edits.push(edit(&["axis", name], key, Some(value(v))));
            }
        }
        30 => {
            cfg.spindle_max_s = v;
            edits.push(edit(&["spindle"], "max_s", Some(value(v))));
        }
        100..=133 if (n % 10) < 4 => {
            let k = (n % 10) as usize;
            let a = &mut cfg.axes[k];
            let (field, key) = match n / 10 {
                10 => (&mut a.steps_per_mm, "steps_per_mm"),
                11 => (&mut a.max_feed, "max_feed"),
                12 => (&mut a.max_accel, "max_accel"),
                _ => (&mut a.travel, "travel"),
            };
            *field = v;
            edits.push(edit(&["axis", AXES[k]], key, Some(value(v))));
        }
        _ if read(cfg, n).is_some() => {
            return Err(format!("${n} is fixed on a paw board (docs/frontends.md)"))
        }
        _ => return Err(format!("${n} is not a setting")),
    }
    cfg.validate()?;
    Ok(edits)
}

/// Applies `edits` to the configuration file at `path` (created when missing), keeping the
/// rest of it as it was.
pub fn save(path: &Path, edits: Vec<Edit>) -> Result<(), String> {
    let text = match std::fs::read_to_string(path) {
        Ok(t) => t,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => String::new(),
        Err(e) => return Err(format!("{}: {e}", path.display())),
    };
    let mut doc: DocumentMut = text
        .parse()
        .map_err(|e| format!("{}: {e}", path.display()))?;
    for e in edits {
        let mut table = doc.as_table_mut();
        for part in &e.path {
            let entry = table.entry(part).or_insert(toml_edit::table());
            if let Some(t) = entry.as_table_mut() {
                t.set_implicit(true);
            }
            table = entry
                .as_table_mut()
                .ok_or_else(|| format!("{}: `{part}` is not a table", path.display()))?;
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
    std::fs::write(path, doc.to_string()).map_err(|e| format!("{}: {e}", path.display()))
}
