//! The `paw plan arm` and `paw plan field` commands.

use std::path::{Path, PathBuf};

use anyhow::Result;
use clap::Args;

use paw_arm::arm::{plan_arm, simulate_pid};
use paw_arm::field::{self, FieldFile};
use paw_arm::field_arm::{joint_space, path_csv, Ended};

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

/// `--keypoints`: the joints at each keypoint and the cubic coefficients per segment per joint
/// (degrees) — as JSON, one object with both lists; as CSV, two tables parted by an empty line.
fn print_keypoints(plan: &paw_arm::arm::ArmPlan, format: Format) -> Result<()> {
    let d = |v: &[f64; 3]| v.map(f64::to_degrees);
    let keypoints: Vec<serde_json::Value> = plan
        .q
        .iter()
        .zip(&plan.qd)
        .enumerate()
        .map(|(i, (q, qd))| {
            serde_json::json!({ "keypoint": i + 1, "t": plan.times[i], "q": d(q), "qd": d(qd) })
        })
        .collect();
    let mut segments = Vec::new();
    for (j, s) in plan.splines.iter().enumerate() {
        for (i, seg) in s.segments().iter().enumerate() {
            let c = seg.global_coefficients().map(f64::to_degrees);
            segments.push((i + 1, j + 1, c));
        }
    }
    let out = match format {
        Format::Json => {
            let segs: Vec<serde_json::Value> = segments
                .iter()
                .map(|(i, j, c)| serde_json::json!({ "segment": i, "joint": j, "a": c }))
                .collect();
            serde_json::json!({ "keypoints": keypoints, "segments": segs }).to_string() + "\n"
        }
        Format::Csv => {
            let mut out = String::from("keypoint,t,q1,q2,q3,qd1,qd2,qd3\n");
            for (i, (q, qd)) in plan.q.iter().zip(&plan.qd).enumerate() {
                let (q, qd) = (d(q), d(qd));
                out += &format!(
                    "{},{},{},{},{},{},{},{}\n",
                    i + 1,
                    plan.times[i],
                    q[0],
                    q[1],
                    q[2],
                    qd[0],
                    qd[1],
                    qd[2]
                );
            }
            out += "\nsegment,joint,a0,a1,a2,a3\n";
            for (i, j, c) in &segments {
                out += &format!("{i},{j},{},{},{},{}\n", c[0], c[1], c[2], c[3]);
            }
            out
        }
    };
    crate::output::emit(&out)?;
    Ok(())
}

/// `paw plan arm FILE`.
pub fn run(a: &ArmArgs) -> Result<()> {
    if let Some(p) = &a.plot {
        crate::output::check_plot_path(p)?;
    }
    let name = a.file.display().to_string();
    let (plan, file) = plan_arm(&name, &read(&a.file)?)?;
    if a.keypoints {
        return print_keypoints(&plan, a.format);
    }
    let mut table = if a.cartesian {
        plan.cartesian_table(a.at.as_deref())?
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
        paw_plot::profile::plot(&table, &format!("arm {name} (degrees)"), p)?;
    }
    Ok(())
}

/// `paw plan field FILE [--arm ARM]`.
pub fn field(file: &Path, plot: Option<&Path>, arm: Option<&Path>) -> Result<()> {
    if let Some(p) = plot {
        crate::output::check_plot_path(p)?;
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
                paw_plot::field::plot(&r, &name, p)?;
            }
            describe(
                r.path.iter().map(|p| p.to_vec()).collect(),
                r.outcome.into(),
            )
        }
        3 => {
            if plot.is_some() {
                return Err(UsageError::new("--plot draws 2-D fields only").into());
            }
            let r = field::run::<3>(&name, &f)?;
            describe(
                r.path.iter().map(|p| p.to_vec()).collect(),
                r.outcome.into(),
            )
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

/// A descent's path as CSV, the words for how it ended, and the exit status they mean (3:
/// stuck in a local minimum, 4: out of iterations).
fn describe(path: Vec<Vec<f64>>, ended: Ended) -> (String, String, u8) {
    let code = match ended {
        Ended::Reached(_) => 0,
        Ended::Stuck(_) => 3,
        Ended::OutOfIterations => 4,
    };
    (path_csv(&path), ended.to_string(), code)
}

/// The field in an arm's joint space ([`paw_arm::field_arm::joint_space`]); `plot` draws the
/// joint trajectory.
fn field_arm(name: &str, f: &FieldFile, arm_file: &Path, plot: Option<&Path>) -> Result<()> {
    let arm_name = arm_file.display().to_string();
    let (plan, _) = plan_arm(&arm_name, &read(arm_file)?)?;
    let (ended, run) = joint_space(&plan, name, f)?;
    let Some((table, m)) = run else {
        let code = describe(Vec::new(), ended.clone()).2;
        return Err(ExitWith(code, format!("joint-space field: {ended}")).into());
    };
    crate::output::emit(&table.to_csv())?;
    if let Some(p) = plot {
        let obstacles = field::run::<2>(name, f)?.field.obstacles;
        paw_plot::arm_field::plot(
            &plan.arm,
            &table,
            &obstacles,
            &format!("joint-space field {name} on {arm_name}"),
            p,
        )?;
    }
    eprintln!("joint-space field: {ended}; {m} keypoints handed to the C² joint spline");
    Ok(())
}
