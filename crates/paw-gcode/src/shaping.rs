//! Input shaping in the machine configuration and in G-code: `shaper`, `shaper_freq_hz` and
//! `shaper_damping` per axis, `M593` (docs/gcode.md), and the `Command::Shaper` each axis is
//! sent. The board turns them into its fixed-point impulses (paw-motion's `shaper`).

use paw_motion::shaper::{Advance, ShaperKind, Taps, MAX_DELAY};
use paw_proto::msg::{AdvanceConfig, Axis, Command, ShaperConfig};

use crate::config::{ConfigError, MachineConfig};

/// The damping ratio assumed when the configuration names none (a belt-driven frame's usual).
pub const DEFAULT_DAMPING: f64 = 0.1;

/// The pressure advance's smoothing window unless the configuration names one, s.
pub const DEFAULT_SMOOTH_S: f64 = 0.02;

/// The largest pressure advance, s, and the window's range, s (one sample of the board's
/// history to most of it: paw-motion's `shaper::Advance`).
pub const MAX_ADVANCE_S: f64 = 1.0;
/// See [`MAX_ADVANCE_S`].
pub const SMOOTH_S: core::ops::RangeInclusive<f64> = 0.001..=0.08;

/// `pressure_advance` and its window within what the board takes.
pub(crate) fn check_advance(cfg: &MachineConfig) -> Result<(), ConfigError> {
    if !(0.0..=MAX_ADVANCE_S).contains(&cfg.pressure_advance) {
        return Err(ConfigError::value(
            "pressure_advance",
            format!("{} is outside 0…{MAX_ADVANCE_S} s", cfg.pressure_advance),
        ));
    }
    if !SMOOTH_S.contains(&cfg.pressure_advance_smooth_s) {
        return Err(ConfigError::value(
            "pressure_advance_smooth_s",
            format!(
                "{} is outside {}…{} s",
                cfg.pressure_advance_smooth_s,
                SMOOTH_S.start(),
                SMOOTH_S.end()
            ),
        ));
    }
    Ok(())
}

/// One axis' input shaper.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AxisShaper {
    /// Which shaper.
    pub kind: ShaperKind,
    /// The resonance's natural frequency, Hz.
    pub freq_hz: f64,
    /// Its damping ratio, in [0, 1).
    pub damping: f64,
}

/// The shapers in `M593 P`'s numbering (1 …), and 0 for none.
pub const BY_NUMBER: [ShaperKind; 5] = ShaperKind::ALL;

/// The shaper a configuration names (`zv`, `mzv`, `zvd`, `ei`, `2hump_ei`).
pub(crate) fn kind_of(name: &str, axis: &str) -> Result<ShaperKind, ConfigError> {
    ShaperKind::from_name(name).ok_or_else(|| {
        ConfigError::value(
            format!("axis.{axis}.shaper"),
            format!("`{name}` is not one of zv, mzv, zvd, ei, 2hump_ei"),
        )
    })
}

/// An axis' shaper keys as the file gives them: the shaper, its frequency, its damping.
pub(crate) fn from_keys(
    name: &str,
    kind: Option<ShaperKind>,
    freq_hz: Option<f64>,
    damping: Option<f64>,
    old: Option<AxisShaper>,
) -> Result<Option<AxisShaper>, ConfigError> {
    let kind = kind.or(old.map(|s| s.kind));
    let Some(kind) = kind else {
        if freq_hz.is_some() || damping.is_some() {
            return Err(ConfigError::value(
                format!("axis.{name}.shaper"),
                "shaper_freq_hz and shaper_damping need a shaper (zv, mzv, zvd, ei, 2hump_ei)",
            ));
        }
        return Ok(None);
    };
    let freq_hz = freq_hz.or(old.map(|s| s.freq_hz)).ok_or_else(|| {
        ConfigError::value(
            format!("axis.{name}.shaper_freq_hz"),
            "a shaper needs the resonance's frequency, Hz",
        )
    })?;
    let damping = damping
        .or(old.map(|s| s.damping))
        .unwrap_or(DEFAULT_DAMPING);
    let s = AxisShaper {
        kind,
        freq_hz,
        damping,
    };
    check(name, &s)?;
    Ok(Some(s))
}

/// The profile rate a configuration's shapers and pressure advance are checked at: the
/// fastest board's (200 kHz ticks, an eighth of them), whose history is the shortest in time —
/// a board ticking slower holds longer delays. The commands are worked out at each board's own.
pub const BOARD_PROFILE_HZ: u32 = 25_000;

/// Every axis' shaper and the pressure advance together within the board's history (its
/// last impulse after the advance's delay).
pub(crate) fn check_fit(cfg: &MachineConfig) -> Result<(), ConfigError> {
    let hz = BOARD_PROFILE_HZ;
    let delay = Advance::new(cfg.pressure_advance, cfg.pressure_advance_smooth_s, hz)
        .map_or(0, |a| a.delay());
    for (a, name) in cfg.axes.iter().zip(["x", "y", "z", "e"]) {
        let Some(s) = a.shaper else { continue };
        let taps = Taps::for_axis(s.kind, s.freq_hz, s.damping, hz).map_err(|e| {
            ConfigError::value(format!("axis.{name}.shaper_freq_hz"), e.to_string())
        })?;
        if taps.span() + delay > MAX_DELAY {
            let ms = |ticks: u32| f64::from(ticks) * 1000.0 / f64::from(hz);
            return Err(ConfigError::value(
                format!("axis.{name}.shaper_freq_hz"),
                format!(
                    "the shaper's last impulse ({:.1} ms) after pressure advance's {:.1} ms is beyond \
                     the board's {:.1} ms history: raise the frequency or shorten \
                     pressure_advance_smooth_s",
                    ms(taps.span()),
                    ms(delay),
                    ms(MAX_DELAY)
                ),
            ));
        }
    }
    Ok(())
}

/// A shaper's frequency and damping as the board takes them.
pub(crate) fn check(name: &str, s: &AxisShaper) -> Result<(), ConfigError> {
    if !(s.freq_hz.is_finite() && s.freq_hz >= 1.0 && s.freq_hz <= 1000.0) {
        return Err(ConfigError::value(
            format!("axis.{name}.shaper_freq_hz"),
            format!("{} is outside 1…1000 Hz", s.freq_hz),
        ));
    }
    if !(0.0..1.0).contains(&s.damping) {
        return Err(ConfigError::value(
            format!("axis.{name}.shaper_damping"),
            format!("{} is outside [0, 1)", s.damping),
        ));
    }
    Ok(())
}

/// The pressure advance's `Command::PressureAdvance`, then each axis' `Command::Shaper`, for a
/// configuration (shaping off where it has none), in the fixed point of a board ticking at
/// `tick_hz` (its profile rate an eighth of it).
pub fn commands(cfg: &MachineConfig, tick_hz: u32) -> impl Iterator<Item = Command> + '_ {
    let hz = tick_hz >> paw_motion::SUB_SHIFT;
    let (half, gain) = Advance::new(cfg.pressure_advance, cfg.pressure_advance_smooth_s, hz)
        .unwrap_or(Advance::OFF)
        .parts();
    let advance = Command::PressureAdvance(AdvanceConfig {
        profile_hz: hz,
        half,
        gain,
    });
    std::iter::once(advance).chain(cfg.axes.iter().enumerate().map(move |(k, a)| {
        let taps = a
            .shaper
            .and_then(|s| Taps::for_axis(s.kind, s.freq_hz, s.damping, hz).ok())
            .filter(|t| t.shapes());
        let impulses = taps
            .map(|t| {
                t.weights()
                    .iter()
                    .copied()
                    .zip(t.delays().iter().copied())
                    .collect()
            })
            .unwrap_or_default();
        Command::Shaper(ShaperConfig {
            axis: Axis(k as u8),
            profile_hz: hz,
            impulses,
        })
    }))
}

/// `M900 K`: the pressure advance, s (0 turns it off). Returns the error's column and message.
pub(crate) fn m900(
    cfg: &mut MachineConfig,
    k: Option<(f64, usize)>,
    col: usize,
) -> Result<(), (usize, String)> {
    let (v, c) = k.ok_or((
        col,
        "M900 needs K, the pressure advance in s (0 = off)".into(),
    ))?;
    if !(0.0..=MAX_ADVANCE_S).contains(&v) {
        return Err((
            c,
            format!("pressure advance K{v} is outside 0…{MAX_ADVANCE_S} s"),
        ));
    }
    cfg.pressure_advance = v;
    Ok(())
}

/// `M593`: axis letters choose the axes (none: X and Y), `F` the frequency (0 turns shaping
/// off), `D` the damping ratio, `P` the shaper (0 none, 1 zv, 2 mzv, 3 zvd, 4 ei, 5 2hump_ei;
/// unset: the axis' own, or zv). Returns the error's column and message.
pub(crate) fn m593(
    cfg: &mut MachineConfig,
    axes: &[(usize, usize)],
    f: Option<(f64, usize)>,
    d: Option<(f64, usize)>,
    p: Option<(f64, usize)>,
    col: usize,
) -> Result<(), (usize, String)> {
    let chosen: Vec<usize> = if axes.is_empty() {
        vec![0, 1]
    } else {
        axes.iter().map(|a| a.0).collect()
    };
    let kind = match p {
        None => None,
        Some((0.0, _)) => Some(None),
        Some((v, c)) => {
            let n = v as usize;
            if v.fract() != 0.0 || !(1..=BY_NUMBER.len()).contains(&n) {
                return Err((c, format!("M593 P{v}: the shaper is 0 (none) or 1 … 5")));
            }
            Some(Some(BY_NUMBER[n - 1]))
        }
    };
    if f.is_none() && d.is_none() && kind.is_none() {
        return Err((
            col,
            "M593 needs F (the resonance, Hz; 0 = off), D (damping) or P (the shaper)".into(),
        ));
    }
    for k in chosen {
        let name = ["x", "y", "z", "e"][k];
        let ax = &mut cfg.axes[k];
        let off = f.is_some_and(|f| f.0 == 0.0) || kind == Some(None);
        if off {
            ax.shaper = None;
            continue;
        }
        let kind = kind
            .flatten()
            .or(ax.shaper.map(|s| s.kind))
            .unwrap_or(ShaperKind::Zv);
        let at = f.or(d).or(p).map_or(col, |v| v.1);
        ax.shaper = from_keys(name, Some(kind), f.map(|v| v.0), d.map(|v| v.0), ax.shaper)
            .map_err(|e| (at, e.to_string()))?;
    }
    Ok(())
}

/// `[sim] resonance = { x = { freq_hz = 42.0, damping = 0.08 } }`: the simulated board's
/// axes modelled as a carriage on a spring behind the motor (paw-sim's `Carriage`).
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SimResonance {
    /// X's carriage.
    pub x: Option<SimMode>,
    /// Y's.
    pub y: Option<SimMode>,
    /// Z's.
    pub z: Option<SimMode>,
}

/// One simulated resonance.
#[derive(Debug, Clone, Copy, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SimMode {
    /// Natural frequency, Hz.
    pub freq_hz: f64,
    /// Damping ratio, in (0, 1).
    pub damping: f64,
}

impl SimResonance {
    /// X, Y, Z in order.
    pub fn modes(&self) -> [Option<SimMode>; 3] {
        [self.x, self.y, self.z]
    }

    /// Each mode's frequency within 1…1000 Hz and damping within (0, 1).
    pub(crate) fn check(&self) -> Result<(), ConfigError> {
        for (m, name) in self.modes().iter().zip(["x", "y", "z"]) {
            let Some(m) = m else { continue };
            if !(m.freq_hz.is_finite() && (1.0..=1000.0).contains(&m.freq_hz)) {
                return Err(ConfigError::value(
                    format!("sim.resonance.{name}.freq_hz"),
                    format!("{} is outside 1…1000 Hz", m.freq_hz),
                ));
            }
            if !(m.damping > 0.0 && m.damping < 1.0) {
                return Err(ConfigError::value(
                    format!("sim.resonance.{name}.damping"),
                    format!("{} is outside (0, 1)", m.damping),
                ));
            }
        }
        Ok(())
    }
}
