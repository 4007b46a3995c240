//! The `paw plan arm` and `paw plan field` commands.

use std::path::{Path, PathBuf};

use anyhow::Result;
use clap::Args;
use paw_plan::kin::field::Outcome;

use paw_arm::arm::{plan_arm, simulate_pid};
use paw_arm::field::{self, FieldFile};

use crate::output::{read, Format};
use crate::{ExitWith, UsageError};

/// Options of `paw plan arm`.
#[derive(Debug, Args, Clone)]
pub struct ArmArgs {
    /// The arm file (see examples/arm-line.toml).
    pub file: PathBuf,
    /// Print the joint positions and velocities at each keypoint and the cubic coefficients per
    /// segment per joint (the A_kp array of docs/math.md) instead of samples.
    #[arg(long)]
    pub keypoints: bool,
    /// Follow the task-space line exactly: IK at every sample instead of joint-space splines.
    #[arg(long)]
    pub cartesian: bool,
    /// Close the loop on simulated joints with the file's [pid] section; report tracking errors.
    #[arg(long)]
    pub pid: bool,
    /// Stream the joint trajectory to a board as joint-space segments (the simulated board
    /// unless --port).
    #[arg(long)]
    pub send: bool,
    /// Serial port for --send.
    #[arg(long)]
    pub port: Option<String>,
    /// The machine configuration for --send: `[servo.N]` and `[joint.N]` of the joints
    /// `[joints]` names, soft limits of the stepper axes (default: ./paw.toml, then
    /// ~/.config/paw/config.toml).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// With --send: write where every joint ended and the DC joints' tracking errors as JSON.
    #[arg(long)]
    pub report: Option<PathBuf>,
    /// Evaluate at these times instead (comma-separated; negative times allowed: `--at -1,2`).
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true)]
    pub at: Option<Vec<f64>>,
    /// Output format.
    #[arg(long, value_enum, default_value_t = Format::Csv)]
    pub format: Format,
    /// Also draw the joint trajectory to this .png or .svg file.
    #[arg(long)]
    pub plot: Option<PathBuf>,
}

/// `paw plan arm FILE`.
pub fn run(a: &ArmArgs) -> Result<()> {
    if let Some(p) = &a.plot {
        crate::plot::check_plot_path(p)?;
    }
    let name = a.file.display().to_string();
    let (plan, file) = plan_arm(&name, &read(&a.file)?)?;
    if a.keypoints {
        let mut out = String::from("keypoint,t,q1,q2,q3,qd1,qd2,qd3\n");
        for (i, (q, qd)) in plan.q.iter().zip(&plan.qd).enumerate() {
            let d = |v: f64| v.to_degrees();
            out += &format!(
                "{},{},{},{},{},{},{},{}\n",
                i + 1,
                plan.times[i],
                d(q[0]),
                d(q[1]),
                d(q[2]),
                d(qd[0]),
                d(qd[1]),
                d(qd[2])
            );
        }
        out += "segment,joint,a0,a1,a2,a3\n";
        for (j, s) in plan.splines.iter().enumerate() {
            for (i, seg) in s.segments().iter().enumerate() {
                let c = seg.global_coefficients().map(f64::to_degrees);
                out += &format!("{},{},{},{},{},{}\n", i + 1, j + 1, c[0], c[1], c[2], c[3]);
            }
        }
        crate::output::emit(&out)?;
        return Ok(());
    }
    let mut table = if a.cartesian {
        plan.cartesian_table()?
    } else {
        plan.table(a.at.as_deref())?
    };
    let (dev, at) = plan.worst_deviation();
    if a.cartesian {
        eprintln!("cartesian: the tool follows the task-space path exactly (IK at every sample)");
    } else {
        eprintln!("worst deviation of the tool from the straight task-space path: {dev:.3} mm at t = {at:.3} s");
    }
    if a.pid {
        let p = file
            .pid
            .ok_or_else(|| UsageError::new("--pid needs a [pid] section in the file"))?;
        for (j, (rms, max)) in simulate_pid(&mut table, &p)?.iter().enumerate() {
            eprintln!(
                "joint {}: tracking error RMS {rms:.4}°, max {max:.4}°",
                j + 1
            );
        }
    }
    if a.send {
        return crate::arm_send::send(
            &plan,
            &file,
            a.port.as_deref(),
            a.config.as_deref(),
            a.report.as_deref(),
        );
    }
    match a.format {
        Format::Csv => crate::output::emit(&table.to_csv())?,
        Format::Json => crate::output::emit(&format!("{}\n", table.to_json()))?,
    }
    if let Some(p) = &a.plot {
        crate::plot::plot_profile(&table, &format!("arm {name} (degrees)"), p)?;
    }
    Ok(())
}

/// `paw plan field FILE [--arm ARM]`.
pub fn field(file: &Path, plot: Option<&Path>, arm: Option<&Path>) -> Result<()> {
    if let Some(p) = plot {
        crate::plot::check_plot_path(p)?;
    }
    let name = file.display().to_string();
    let f: FieldFile =
        toml::from_str(&read(file)?).map_err(|e| UsageError::new(format!("{name}: {e}")))?;
    if let Some(arm) = arm {
        return field_arm(&name, &f, arm, plot);
    }
    let (lines, outcome_text, code) = match f.start.len() {
        2 => {
            let r = field::run::<2>(&name, &f)?;
            if let Some(p) = plot {
                crate::field::plot(&r, &name, p)?;
            }
            describe(r.path.iter().map(|p| p.to_vec()).collect(), r.outcome.map())
        }
        3 => {
            if plot.is_some() {
                return Err(UsageError::new("--plot draws 2-D fields only").into());
            }
            let r = field::run::<3>(&name, &f)?;
            describe(r.path.iter().map(|p| p.to_vec()).collect(), r.outcome.map())
        }
        n => {
            return Err(UsageError::new(format!(
                "{name}: start has {n} coordinates; fields are 2-D or 3-D"
            ))
            .into())
        }
    };
    crate::output::emit(&lines)?;
    if code == 0 {
        eprintln!("{outcome_text}");
        Ok(())
    } else {
        Err(ExitWith(code, outcome_text).into())
    }
}

/// How a field run ended, without its dimension.
pub enum Ended {
    /// Reached after n steps.
    Reached(usize),
    /// Stuck at a point.
    Stuck(Vec<f64>),
    /// Out of iterations.
    OutOfIterations,
}

trait MapOutcome {
    fn map(self) -> Ended;
}

impl<const D: usize> MapOutcome for Outcome<D> {
    fn map(self) -> Ended {
        match self {
            Outcome::Reached(n) => Ended::Reached(n),
            Outcome::Stuck(p) => Ended::Stuck(p.to_vec()),
            Outcome::OutOfIterations => Ended::OutOfIterations,
        }
    }
}

fn describe(path: Vec<Vec<f64>>, outcome: Ended) -> (String, String, u8) {
    let dims = path.first().map_or(2, Vec::len);
    let mut out = String::from(if dims == 3 { "i,x,y,z\n" } else { "i,x,y\n" });
    for (i, p) in path.iter().enumerate() {
        let cells: Vec<String> = p.iter().map(|v| v.to_string()).collect();
        out.push_str(&format!("{i},{}\n", cells.join(",")));
    }
    let fmt = |p: &[f64]| {
        p.iter()
            .map(|v| format!("{v:.4}"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    match outcome {
        Ended::Reached(n) => (out, format!("reached the goal in {n} steps"), 0),
        Ended::Stuck(p) => (out, format!("stuck in a local minimum at ({})", fmt(&p)), 3),
        Ended::OutOfIterations => (out, "out of iterations before reaching the goal".into(), 4),
    }
}

/// The field in an arm's joint space; the path becomes keypoints of a C² joint spline that ends
/// on the goal; `plot` draws the joint trajectory.
fn field_arm(name: &str, f: &FieldFile, arm_file: &Path, plot: Option<&Path>) -> Result<()> {
    let arm_name = arm_file.display().to_string();
    let (plan, _) = plan_arm(&arm_name, &read(arm_file)?)?;
    let run = field::run::<2>(name, f)?; // validates gains and obstacles (its task path is unused)
    let (q0, q1) = (plan.q[0], plan.q[plan.q.len() - 1]);
    let mut path = Vec::new();
    let outcome = run.field.descend_arm(
        &plan.arm,
        (q0, q1),
        paw_plan::kin::field::Descent {
            step: f.step,
            tolerance: f.tolerance,
            max_iterations: f.max_iterations,
        },
        |_, q| path.push(*q),
    );
    let (_, text, code) = describe(path.iter().map(|p| p.to_vec()).collect(), outcome.map());
    if code != 0 {
        return Err(ExitWith(code, format!("joint-space field: {text}")).into());
    }
    // The descent stops within its tolerance of the goal: the trajectory ends on the goal.
    if path.len() > 1 {
        let n = path.len();
        path[n - 1] = q1;
    } else {
        path.push(q1);
    }
    // Keypoints: up to 12 points spread along the path, over the arm file's duration.
    let m = path.len().clamp(2, 12);
    let total = plan.times[plan.times.len() - 1] - plan.times[0];
    let idx: Vec<usize> = (0..m).map(|k| k * (path.len() - 1) / (m - 1)).collect();
    let times: Vec<f64> = (0..m)
        .map(|k| plan.times[0] + total * k as f64 / (m - 1) as f64)
        .collect();
    let splines = (0..3)
        .map(|j| {
            let q: Vec<f64> = idx.iter().map(|&i| path[i][j]).collect();
            paw_plan::KeypointSpline::<f64, { paw_arm::spline_file::MAX_KEYPOINTS }>::new(
                paw_plan::SplineKind::C2,
                &times,
                &q,
                &vec![0.0; m],
            )
            .map_err(|e| UsageError::new(format!("joint {}: {e}", j + 1)))
        })
        .collect::<Result<Vec<_>, _>>()?;
    let joints: Vec<paw_arm::table::Joint<'_>> = splines
        .iter()
        .map(|s| s as paw_arm::table::Joint<'_>)
        .collect();
    let mut table = paw_arm::table::tabulate(&joints, &paw_arm::table::Times::Rate(plan.rate))?;
    for row in &mut table.rows {
        for v in row.iter_mut().skip(1) {
            *v = v.to_degrees();
        }
    }
    crate::output::emit(&table.to_csv())?;
    if let Some(p) = plot {
        crate::plot::plot_profile(&table, &format!("joint-space field {name} (degrees)"), p)?;
    }
    eprintln!("joint-space field: {text}; {m} keypoints handed to the C² joint spline");
    Ok(())
}
