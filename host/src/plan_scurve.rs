//! `paw plan scurve`: time-optimal jerk-limited profiles for one or more degrees of freedom
//! from any state to any state, synchronised to end together.

use anyhow::Result;
use clap::Args;
use paw_arm::scurves::{synchronised, Sync, MAX_DOF};
use paw_arm::table::{Joint, Table, Times};
use paw_plan::{JerkLimits, PlanError, SCurve, State, Trajectory};

use crate::output::check_plot_path;
use crate::output::Format;
use crate::plan::{sample, Output};
use crate::UsageError;
use paw_plot::profile::panels as plot_panels;

/// `paw plan scurve` arguments: each a comma-separated list, one value per degree of freedom
/// (a single value serves every one).
#[derive(Debug, Args, Clone)]
pub struct ScurveArgs {
    /// Start positions.
    #[arg(
        long = "from",
        value_delimiter = ',',
        allow_hyphen_values = true,
        required = true
    )]
    pub from: Vec<f64>,
    /// Target positions.
    #[arg(
        long = "to",
        value_delimiter = ',',
        allow_hyphen_values = true,
        required = true
    )]
    pub to: Vec<f64>,
    /// Start velocities.
    #[arg(
        long,
        value_delimiter = ',',
        allow_hyphen_values = true,
        default_value = "0"
    )]
    pub v0: Vec<f64>,
    /// Start accelerations.
    #[arg(
        long,
        value_delimiter = ',',
        allow_hyphen_values = true,
        default_value = "0"
    )]
    pub a0: Vec<f64>,
    /// Target velocities.
    #[arg(
        long,
        value_delimiter = ',',
        allow_hyphen_values = true,
        default_value = "0"
    )]
    pub vf: Vec<f64>,
    /// Target accelerations.
    #[arg(
        long,
        value_delimiter = ',',
        allow_hyphen_values = true,
        default_value = "0"
    )]
    pub af: Vec<f64>,
    /// Velocity limits (> 0).
    #[arg(
        long,
        value_delimiter = ',',
        allow_hyphen_values = true,
        required = true
    )]
    pub vmax: Vec<f64>,
    /// Acceleration limits (> 0).
    #[arg(
        long,
        value_delimiter = ',',
        allow_hyphen_values = true,
        required = true
    )]
    pub amax: Vec<f64>,
    /// Jerk limits (> 0).
    #[arg(
        long,
        value_delimiter = ',',
        allow_hyphen_values = true,
        required = true
    )]
    pub jmax: Vec<f64>,
    /// With `--plot` (one degree of freedom, starting and ending without acceleration, moving
    /// one way): also draw the trapezoid of the same velocity and acceleration limits, whose
    /// acceleration jumps where the S-curve's ramps.
    #[arg(long)]
    pub compare: bool,
    /// How the degrees of freedom are synchronised: `time` (all end together, each on its own
    /// profile shape) or `phase` (all follow one normalised profile, so a straight line stays
    /// straight; where the start's or target's velocity or acceleration does not lie along the
    /// line from start to target, time, and a note says so).
    #[arg(long, value_enum, default_value = "time")]
    pub sync: SyncArg,
    /// Output options.
    #[command(flatten)]
    pub out: Output,
}

/// `--sync`'s values.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum SyncArg {
    /// All end together.
    Time,
    /// All follow one normalised profile.
    Phase,
}

/// The argument lists, checked and spread to one value per degree of freedom.
struct Dofs {
    start: Vec<State<f64>>,
    target: Vec<State<f64>>,
    limits: Vec<JerkLimits<f64>>,
}

fn spread(a: &ScurveArgs) -> Result<Dofs, UsageError> {
    let lists: [(&str, &Vec<f64>); 9] = [
        ("--from", &a.from),
        ("--to", &a.to),
        ("--v0", &a.v0),
        ("--a0", &a.a0),
        ("--vf", &a.vf),
        ("--af", &a.af),
        ("--vmax", &a.vmax),
        ("--amax", &a.amax),
        ("--jmax", &a.jmax),
    ];
    let n = lists.iter().map(|(_, l)| l.len()).max().unwrap_or(1);
    if n > MAX_DOF {
        return Err(UsageError::new(format!(
            "at most {MAX_DOF} degrees of freedom (got {n})"
        )));
    }
    let mut cols = Vec::new();
    for (name, l) in lists {
        if l.len() != 1 && l.len() != n {
            return Err(UsageError::arg(
                name,
                format!(
                    "{} values for {n} degrees of freedom: give one, or one each",
                    l.len()
                ),
            ));
        }
        if let Some(x) = l.iter().find(|x| !x.is_finite()) {
            return Err(UsageError::arg(name, format!("{x} is not a finite number")));
        }
        cols.push((0..n).map(|k| l[k.min(l.len() - 1)]).collect::<Vec<f64>>());
    }
    let state = |q: &[f64], v: &[f64], acc: &[f64], k: usize| State {
        q: q[k],
        qd: v[k],
        qdd: acc[k],
        jerk: 0.0,
    };
    let limits = (0..n)
        .map(|k| JerkLimits::new(cols[6][k], cols[7][k], cols[8][k]))
        .collect::<Result<Vec<_>, _>>()
        .map_err(|e| UsageError::arg(arg_of(&e), e))?;
    Ok(Dofs {
        start: (0..n)
            .map(|k| state(&cols[0], &cols[2], &cols[3], k))
            .collect(),
        target: (0..n)
            .map(|k| state(&cols[1], &cols[4], &cols[5], k))
            .collect(),
        limits,
    })
}

/// The argument a solver error is about.
fn arg_of(e: &PlanError) -> &'static str {
    match e {
        PlanError::OutsideLimits { what, .. } if what.contains("velocity") => "--vf",
        PlanError::OutsideLimits { .. } => "--af",
        PlanError::NotPositive {
            what: "velocity", ..
        } => "--vmax",
        PlanError::NotPositive { what: "accel", .. } => "--amax",
        PlanError::NotPositive { what: "jerk", .. } => "--jmax",
        _ => "arguments",
    }
}

/// Plans, prints and plots `paw plan scurve`.
pub fn run(a: &ScurveArgs) -> Result<()> {
    if let Some(p) = &a.out.plot {
        check_plot_path(p)?;
    }
    let d = spread(a)?;
    if a.compare {
        if a.out.plot.is_none() {
            return Err(UsageError::arg("--compare", "draws on the --plot: give one").into());
        }
        trapezoid(&d, d.start.len())?;
    }
    let sync = match a.sync {
        SyncArg::Time => Sync::Time,
        SyncArg::Phase => Sync::Phase,
    };
    let (profiles, phased) = synchronised(&d.start, &d.target, &d.limits, sync)
        .map_err(|e| UsageError::arg(arg_of(&e), e))?;
    if sync == Sync::Phase && !phased {
        eprintln!(
            "note: --sync phase: the start's or target's velocity or acceleration does not lie along the line from start to target; the degrees of freedom are time-synchronised"
        );
    }
    let joints: Vec<Joint<'_>> = profiles.iter().map(|p| p as Joint<'_>).collect();
    let times = match &a.out.at {
        Some(list) => Times::At(list.clone()),
        None => Times::Rate(a.out.rate),
    };
    let table = sample(&joints, &times)?;
    let duration = profiles.iter().map(|p| p.end_time()).fold(0.0, f64::max);
    match a.out.format {
        Format::Csv => crate::output::emit(&table.to_csv())?,
        Format::Json => {
            crate::output::emit(&format!("{}\n", json(&table, duration, profiles.len())))?
        }
    }
    if let Some(path) = &a.out.plot {
        plot(a, &d, &profiles, &table, path)?;
    }
    Ok(())
}

/// Draws q, q̇, q̈ and the jerk of every DoF (and with `--compare` the trapezoid's too).
fn plot(
    a: &ScurveArgs,
    d: &Dofs,
    profiles: &[SCurve<f64>],
    table: &Table,
    path: &std::path::Path,
) -> Result<()> {
    let n = profiles.len();
    let name = |p: &str, k: usize| {
        if n == 1 {
            p.to_string()
        } else {
            format!("{p}{k}")
        }
    };
    let t = table.column("t").unwrap_or_default();
    let mut table = table.clone();
    for k in 1..=n {
        table.columns.push(name("jerk", k));
    }
    for (row, &ti) in table.rows.iter_mut().zip(&t) {
        row.extend(profiles.iter().map(|p| p.at(ti).jerk));
    }
    let duration = profiles.iter().map(|p| p.end_time()).fold(0.0, f64::max);
    let mut title = format!("S-curve, {n} DoF: {duration:.4} s");
    let mut extra: [Vec<String>; 4] = Default::default();
    if a.compare {
        let trap = trapezoid(d, n)?;
        title = format!(
            "S-curve {duration:.4} s against the trapezoid {:.4} s",
            trap.end_time()
        );
        let (from, sign) = (d.start[0].q, (d.target[0].q - d.start[0].q).signum());
        table.columns.extend(
            [
                "q trapezoid",
                "qd trapezoid",
                "qdd trapezoid",
                "jerk trapezoid",
            ]
            .map(String::from),
        );
        for (row, &ti) in table.rows.iter_mut().zip(&t) {
            let s = trap.at(ti);
            // At rest after its end (its last phase's deceleration ends there).
            let qdd = if ti < trap.end_time() { s.qdd } else { 0.0 };
            // The trapezoid's jerk: infinite at its jumps, zero between; drawn as zero.
            row.extend([from + sign * s.q, sign * s.qd, sign * qdd, 0.0]);
        }
        for (i, c) in [
            "q trapezoid",
            "qd trapezoid",
            "qdd trapezoid",
            "jerk trapezoid",
        ]
        .iter()
        .enumerate()
        {
            extra[i].push(c.to_string());
        }
    }
    let panels: Vec<(&str, Vec<String>)> = ["q", "qd", "qdd", "jerk"]
        .iter()
        .zip([
            "position q",
            "velocity dq/dt",
            "acceleration d²q/dt²",
            "jerk d³q/dt³",
        ])
        .zip(extra)
        .map(|((p, label), more)| {
            let mut cols: Vec<String> = (1..=n).map(|k| name(p, k)).collect();
            cols.extend(more);
            (label, cols)
        })
        .collect();
    Ok(plot_panels(&table, &title, path, &panels)?)
}

/// The trapezoid of the same limits for `--compare`, as a distance from the start.
fn trapezoid(d: &Dofs, n: usize) -> Result<paw_plan::Trapezoid<f64>, UsageError> {
    let (s, f, l) = (d.start[0], d.target[0], d.limits[0]);
    let sign = (f.q - s.q).signum();
    if n != 1 || s.qdd != 0.0 || f.qdd != 0.0 || s.qd * sign < 0.0 || f.qd * sign < 0.0 {
        return Err(UsageError::arg(
            "--compare",
            "needs one degree of freedom without start or target acceleration, moving one way",
        ));
    }
    paw_plan::Trapezoid::new(
        (f.q - s.q).abs(),
        s.qd.abs(),
        f.qd.abs(),
        l.velocity,
        l.accel,
    )
    .map_err(|e| UsageError::arg("--compare", e))
}

/// `{"duration", "t", "q": [[…] per DoF], "qd", "qdd"}`.
fn json(table: &Table, duration: f64, n: usize) -> serde_json::Value {
    let per_dof = |name: &str| -> Vec<Vec<f64>> {
        (1..=n)
            .map(|k| {
                let col = if n == 1 {
                    name.to_string()
                } else {
                    format!("{name}{k}")
                };
                table.column(&col).unwrap_or_default()
            })
            .collect()
    };
    serde_json::json!({
        "duration": duration,
        "t": table.column("t").unwrap_or_default(),
        "q": per_dof("q"),
        "qd": per_dof("qd"),
        "qdd": per_dof("qdd"),
    })
}
