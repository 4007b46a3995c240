//! Lookahead: junction speeds by junction deviation, then backward and forward passes, so
//! consecutive moves blend without stopping. Gives every move its entry and exit speed.

use paw_plan::{
    path_jerk, path_limits, ramp_accel, reach, JerkLimits, PathLimits, SCurve, State, Trajectory,
    Trapezoid,
};

use paw_proto::units::{floor, round};

use crate::config::MachineConfig;
use crate::Move;

/// A move with its path quantities and planned speeds (mm, mm/s, mm/s²).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Planned {
    /// The move.
    pub mv: Move,
    /// Path length.
    pub length: f64,
    /// Speed limit along the path (feed, axis maxima, the engine's step rate).
    pub v_max: f64,
    /// Acceleration along the path.
    pub accel: f64,
    /// Jerk along the path; 0: none (a trapezoid).
    pub jerk: f64,
    /// Entry speed.
    pub entry: f64,
    /// Exit speed.
    pub exit: f64,
    /// Unit direction in XYZ (zero for E-only moves).
    pub dir: [f64; 3],
    /// The axis whose step rate capped the feed below what was asked, if one did.
    pub capped: Option<usize>,
}

/// A feed the board's step rate capped: what a sender tells once per file.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepRateCap {
    /// The G-code line of the first such move.
    pub line: usize,
    /// The axis whose step rate capped it.
    pub axis: usize,
    /// The feed asked for (within the axes' `max_feed`), mm/min.
    pub feed: f64,
    /// The feed the move runs at, mm/min.
    pub capped: f64,
    /// The axis' step rate, steps/s, and its steps per mm.
    pub rate: f64,
    /// Steps per mm of the axis.
    pub steps_per_mm: f64,
}

impl core::fmt::Display for StepRateCap {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(
            f,
            "line {}: feed {:.0} mm/min capped at {:.0} mm/min by {}'s step rate ({:.0} steps/s at {} steps/mm); later moves may be capped too",
            self.line,
            self.feed,
            self.capped,
            ["X", "Y", "Z", "E"][self.axis % 4],
            self.rate,
            self.steps_per_mm
        )
    }
}

impl Planned {
    /// The step-rate cap this move ran into, if any, in the words a sender prints.
    pub fn step_rate_cap(&self, cfg: &MachineConfig, tick_hz: u32) -> Option<StepRateCap> {
        let axis = self.capped?;
        Some(StepRateCap {
            line: self.mv.line,
            axis,
            feed: self.mv.feed,
            capped: self.v_max * 60.0,
            rate: cfg.max_step_rate(axis, tick_hz),
            steps_per_mm: cfg.steps_per_mm(axis),
        })
    }
}

/// A move's speed profile along its path.
#[derive(Debug, Clone, PartialEq)]
pub enum Profile {
    /// Constant acceleration phases (no jerk limit).
    Trapezoid(Trapezoid<f64>),
    /// A jerk-limited S-curve, acceleration zero at both ends (boxed: it carries its eleven
    /// phases' states).
    SCurve(Box<SCurve<f64>>),
}

impl Trajectory<f64> for Profile {
    type Point = State<f64>;
    fn start_time(&self) -> f64 {
        0.0
    }
    fn end_time(&self) -> f64 {
        match self {
            Self::Trapezoid(p) => p.end_time(),
            Self::SCurve(p) => p.end_time(),
        }
    }
    fn at(&self, t: f64) -> State<f64> {
        match self {
            Self::Trapezoid(p) => p.at(t),
            Self::SCurve(p) => p.at(t),
        }
    }
}

impl Planned {
    /// The move's speed profile: the board's (a trapezoid, or an S-curve with a jerk limit).
    pub fn profile(&self) -> Option<Profile> {
        if self.jerk > 0.0 {
            let l = JerkLimits::new(self.v_max, self.accel, self.jerk).ok()?;
            // The board's own path profile.
            return SCurve::along(self.length, self.entry, self.exit, l)
                .ok()
                .map(|p| Profile::SCurve(Box::new(p)));
        }
        Trapezoid::new(self.length, self.entry, self.exit, self.v_max, self.accel)
            .ok()
            .map(Profile::Trapezoid)
    }
    /// Planned duration, s.
    pub fn duration(&self) -> f64 {
        self.profile().map_or(0.0, |p| p.end_time())
    }
}

/// Per-axis feed (mm/min) and acceleration limits of the config, as paw-plan's `path_limits`
/// takes them.
fn axis_limits(cfg: &MachineConfig, d: &[f64; 4]) -> PathLimits<f64, 4> {
    let feed = core::array::from_fn(|k| cfg.axes[k].max_feed);
    let accel = core::array::from_fn(|k| cfg.axes[k].max_accel);
    path_limits(d, 3, &feed, &accel)
}

/// Path length (mm) of a move by `d` (mm per axis) and the highest path feed (mm/min) that keeps
/// every moving axis within its own `max_feed` for its share of the path (GRBL's rule). The path
/// is the XYZ distance, or |E| for an E-only move.
pub fn path_speed_cap(d: &[f64; 4], cfg: &MachineConfig) -> (f64, f64) {
    let l = axis_limits(cfg, d);
    (l.length, l.speed)
}

/// Path geometry and limits of one move, the board's rules (paw-plan's `path_limits`, which the
/// board plans with too): the path is the XYZ distance (|E| for E-only moves); speed and
/// acceleration are the largest that keep every moving axis within its own limits for its share
/// of the path; a blend fraction p turns into a = V²(1 − p)/(pD); no axis may exceed
/// the step rate its driver's timing allows on a board ticking at `tick_hz` (the board's rule).
pub fn limits(mv: &Move, cfg: &MachineConfig, tick_hz: u32) -> Planned {
    limits_at(mv, cfg, &Caps::of(cfg, tick_hz))
}

/// What [`limits`] caps every move with that depends only on the configuration: a streamer
/// works it out once per configuration, not once per move.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Caps {
    /// Each axis' highest step rate on a board ticking at the rate given, steps/s.
    pub step_rate: [f64; 4],
    /// Each axis' jerk limit in whole mm/s³, as the board is told it.
    pub jerk: [f64; 4],
}

impl Caps {
    /// The caps of `cfg` on a board ticking at `tick_hz`.
    pub fn of(cfg: &MachineConfig, tick_hz: u32) -> Self {
        Self {
            step_rate: core::array::from_fn(|k| cfg.max_step_rate(k, tick_hz)),
            jerk: core::array::from_fn(|k| round(cfg.axes[k].max_jerk)),
        }
    }
}

/// [`limits`] with the configuration's [`Caps`] worked out already.
pub fn limits_at(mv: &Move, cfg: &MachineConfig, caps: &Caps) -> Planned {
    let d: [f64; 4] = core::array::from_fn(|k| mv.to[k] - mv.from[k]);
    let l = axis_limits(cfg, &d);
    let length = l.length;
    let xyz = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
    let (rate_cap, axis) = (0..4)
        .filter(|&k| l.share[k] > 0.0)
        .map(|k| {
            let cap = caps.step_rate[k] / (cfg.steps_per_mm(k) * l.share[k]);
            (cap * (1.0 - 1e-6), k)
        })
        .fold((f64::INFINITY, 0), |a, b| if b.0 < a.0 { b } else { a });
    // The wire carries thousandths of mm/min; plan with the value the device will use.
    let feed = floor(mv.feed.min(l.speed) * 1000.0).max(1.0) / 1000.0;
    let v_max = (feed / 60.0).min(rate_cap);
    // Told only where the cap takes something a user would notice (0.1 %), not the step
    // rate's own margin of a millionth: "15000 capped at 15000" says nothing.
    let capped = (rate_cap < feed / 60.0 * (1.0 - 1e-3)).then_some(axis);
    let accel = l.accel.min(1.0e6);
    // The ramp travels as a byte (1/255); plan with the value the device will use.
    let p = (ramp_byte(mv.ramp) as f64 / 255.0).min(0.5);
    let accel = if p > 0.0 && length > 0.0 {
        accel.min(ramp_accel(v_max, p, length))
    } else {
        accel
    };
    let dir = if xyz > 0.0 {
        [d[0] / xyz, d[1] / xyz, d[2] / xyz]
    } else {
        [0.0; 3]
    };
    Planned {
        mv: Move { feed, ..*mv },
        length,
        v_max,
        accel,
        // The board is told whole mm/s³: plan with what it will use.
        jerk: path_jerk(&l.share, &caps.jerk),
        entry: 0.0,
        exit: 0.0,
        dir,
        capped,
    }
}

/// The highest speed at the junction of `a` into `b` (GRBL's junction deviation `delta`).
pub fn junction_speed(a: &Planned, b: &Planned, delta: f64) -> f64 {
    let cos = -(a.dir[0] * b.dir[0] + a.dir[1] * b.dir[1] + a.dir[2] * b.dir[2]);
    let vmax = a.v_max.min(b.v_max);
    if a.dir == [0.0; 3] || b.dir == [0.0; 3] || cos > 0.999_999 {
        return 0.0; // E-only moves, or a full reversal
    }
    if cos < -0.999_999 {
        return vmax; // straight on
    }
    let sin_half = (0.5 * (1.0 - cos)).sqrt();
    let accel = a.accel.min(b.accel);
    (accel * delta * sin_half / (1.0 - sin_half))
        .sqrt()
        .min(vmax)
}

/// Plans entry and exit speeds for a run of consecutive moves (at rest before and after).
pub fn plan(run: &mut [Planned], delta: f64) {
    plan_from(run, delta, 0.0);
}

/// [`plan`] for a run entered at `entry` mm/s (the exit of the move before it, already sent)
/// and at rest after its last move.
pub fn plan_from(run: &mut [Planned], delta: f64, entry: f64) {
    plan_with(run, delta, entry, &mut Vec::new());
}

/// [`plan_from`] with the junction speeds in `junction` (a buffer kept between calls, so a
/// streaming planner does not allocate one per run).
pub fn plan_with(run: &mut [Planned], delta: f64, entry: f64, junction: &mut Vec<f64>) {
    let n = run.len();
    if n == 0 {
        return;
    }
    junction.clear();
    junction.resize(n + 1, 0.0);
    junction[0] = entry;
    for i in 1..n {
        junction[i] = junction_speed(&run[i - 1], &run[i], delta);
    }
    // Backward: every move must be able to slow to what follows it.
    let mut next_entry = 0.0f64;
    for i in (0..n).rev() {
        let m = &mut run[i];
        m.exit = next_entry.min(m.v_max);
        m.entry = junction[i]
            .min(reach(m.exit, m.length, m.accel, m.jerk))
            .min(m.v_max);
        next_entry = m.entry;
    }
    // Forward: and able to reach it from what precedes it.
    let mut prev_exit = entry;
    for m in run.iter_mut() {
        m.entry = m.entry.min(prev_exit);
        m.exit = m.exit.min(reach(m.entry, m.length, m.accel, m.jerk));
        prev_exit = m.exit;
    }
}

/// How many leading moves of a waiting run are planned for good: the plan of every move before
/// the last junction whose speed the moves after it no longer limit (the backward pass reaches
/// it at its junction or speed limit) is the one [`plan_from`] gives the whole run, however
/// the run goes on, whatever it was entered at (the first junction is never a place to cut).
pub fn settled(run: &[Planned], delta: f64) -> usize {
    let mut next_entry = 0.0f64;
    for i in (1..run.len()).rev() {
        let m = &run[i];
        let exit = next_entry.min(m.v_max);
        let cap = junction_speed(&run[i - 1], m, delta).min(m.v_max);
        let entry = cap.min(reach(exit, m.length, m.accel, m.jerk));
        if entry >= cap {
            return i;
        }
        next_entry = entry;
    }
    0
}

/// A speed as the wire's 1/255 fraction of the feed, rounded down (never above the plan).
pub fn fraction(speed: f64, feed_mm_min: f64) -> u8 {
    let f = speed / (feed_mm_min / 60.0) * 255.0;
    if f.is_finite() {
        floor(f).clamp(0.0, 255.0) as u8
    } else {
        0
    }
}

/// A blend fraction as the wire's byte.
pub fn ramp_byte(ramp: f64) -> u8 {
    round(ramp * 255.0).clamp(0.0, 255.0) as u8
}
