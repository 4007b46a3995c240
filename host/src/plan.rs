//! `paw plan`: build a profile from arguments (or a spline file), then print or plot it.

use std::path::PathBuf;

use anyhow::Result;
use clap::{Args, Subcommand};
use paw_plan::{Cubic, Lspb, LspbSpec, PlanError, Quintic, Trajectory};

use crate::arm_cli::ArmArgs;
use crate::output::check_plot_path;
use crate::output::{read, Format};
use crate::UsageError;
use paw_arm::spline_file::splines_from_toml;
use paw_arm::table::{tabulate, Joint, Table, Times};
use paw_plot::profile::plot as plot_profile;

/// [`tabulate`] at the times the flags chose: its errors about the rate or the times are named
/// by the flag that gave them (`--rate`, `--at`; the library says `rate`, `at`).
pub fn sample(joints: &[Joint<'_>], times: &Times) -> Result<Table, UsageError> {
    tabulate(joints, times).map_err(|e| match e.key() {
        Some(k @ ("rate" | "at")) => UsageError::arg(&format!("--{k}"), e.why()),
        _ => e,
    })
}

/// Output options common to every `paw plan` profile.
#[derive(Debug, Args, Clone)]
pub struct Output {
    /// Sample rate in Hz (samples from the start every 1/rate, plus the end time).
    #[arg(long, default_value_t = paw_plan::DEFAULT_RATE_HZ, allow_negative_numbers = true)]
    pub rate: f64,
    /// Evaluate at these times instead (comma-separated; negative times allowed: `--at -1,2`).
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true)]
    pub at: Option<Vec<f64>>,
    /// Output format.
    #[arg(long, value_enum, default_value_t = Format::Csv)]
    pub format: Format,
    /// Also draw q, q̇, q̈ to this .png or .svg file.
    #[arg(long)]
    pub plot: Option<PathBuf>,
}

/// The profiles `paw plan` can build.
#[derive(Debug, Subcommand)]
pub enum PlanCommand {
    /// Linear segments with parabolic blends; give two of --duration/--velocity/--accel, or one
    /// of them with --blend. Starts at t = 0.
    Lspb {
        /// Start position q0.
        #[arg(long = "from", allow_negative_numbers = true)]
        from: f64,
        /// End position qf.
        #[arg(long = "to", allow_negative_numbers = true)]
        to: f64,
        /// Total duration tf (s).
        #[arg(long, allow_negative_numbers = true)]
        duration: Option<f64>,
        /// Cruise velocity V (magnitude).
        #[arg(long, allow_negative_numbers = true)]
        velocity: Option<f64>,
        /// Blend fraction p in (0, 0.5]: tb = p·tf.
        #[arg(long, allow_negative_numbers = true)]
        blend: Option<f64>,
        /// Blend acceleration a (magnitude).
        #[arg(long, allow_negative_numbers = true)]
        accel: Option<f64>,
        /// Output options.
        #[command(flatten)]
        out: Output,
    },
    /// Cubic from position and velocity at both ends.
    Cubic {
        /// Segment end conditions.
        #[command(flatten)]
        ends: Ends,
        /// Output options.
        #[command(flatten)]
        out: Output,
    },
    /// Quintic from position, velocity and acceleration at both ends.
    Quintic {
        /// Segment end conditions.
        #[command(flatten)]
        ends: Ends,
        /// Start acceleration.
        #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
        a0: f64,
        /// End acceleration.
        #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
        a1: f64,
        /// Output options.
        #[command(flatten)]
        out: Output,
    },
    /// The robot-arm pipeline from a TOML file: task keypoints → IK → joint splines → samples
    /// (degrees), optionally closed-loop on simulated joints or streamed to a board.
    Arm(ArmArgs),
    /// Potential-field path planning from a TOML file: prints `i,x,y[,z]`; exit 0 reached,
    /// 3 stuck in a local minimum, 4 out of iterations.
    Field {
        /// The field file.
        file: PathBuf,
        /// Draw the path over the obstacles and the potential (2-D) to .png or .svg.
        #[arg(long)]
        plot: Option<PathBuf>,
        /// Run the field in the joint space of this arm (its first and last keypoints are start
        /// and goal; `step` and `tolerance` are radians) and hand the path to the arm pipeline.
        #[arg(long)]
        arm: Option<PathBuf>,
    },
    /// Time-optimal jerk-limited S-curves from any state (position, velocity, acceleration) to
    /// any state, one or more degrees of freedom ending together: comma-separated lists, one
    /// value per degree of freedom (one value serves all). CSV `t,q,qd,qdd` (one DoF) or
    /// `t,q1..qN,qd1..qdN,qdd1..qddN`.
    Scurve(crate::plan_scurve::ScurveArgs),
    /// Keypoint spline from a TOML file (docs/math.md shows the format).
    Spline {
        /// The spline file.
        file: PathBuf,
        /// Output options.
        #[command(flatten)]
        out: Output,
    },
}

/// Times, positions and velocities at the two ends of a polynomial segment.
#[derive(Debug, Args, Clone)]
pub struct Ends {
    /// Start time.
    #[arg(long, allow_negative_numbers = true)]
    pub t0: f64,
    /// End time.
    #[arg(long, allow_negative_numbers = true)]
    pub t1: f64,
    /// Start position.
    #[arg(long = "from", allow_negative_numbers = true)]
    pub from: f64,
    /// End position.
    #[arg(long = "to", allow_negative_numbers = true)]
    pub to: f64,
    /// Start velocity.
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    pub v0: f64,
    /// End velocity.
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    pub v1: f64,
}

/// The command-line argument a planner error is about.
fn arg_of(e: &PlanError) -> &'static str {
    match e {
        PlanError::NonFinite { what } | PlanError::NotPositive { what, .. } => match *what {
            "q0" => "--from",
            "qf" | "q1" | "distance qf - q0" => "--to",
            "duration" => "--duration",
            "velocity" => "--velocity",
            "accel" => "--accel",
            "blend" => "--blend",
            "t0" => "--t0",
            "t1" | "duration t1 - t0" => "--t1",
            "v0" => "--v0",
            "v1" => "--v1",
            "a0" => "--a0",
            "a1" => "--a1",
            _ => "arguments",
        },
        PlanError::BlendOutOfRange { .. } => "--blend",
        PlanError::VelocityTooLow { .. } | PlanError::VelocityTooHigh { .. } => "--velocity",
        PlanError::AccelTooLow { .. } => "--accel",
        _ => "arguments",
    }
}

fn usage(e: PlanError) -> UsageError {
    UsageError::arg(arg_of(&e), e)
}

/// Chooses the LSPB parametrisation from which options were given.
pub fn lspb_spec(
    duration: Option<f64>,
    velocity: Option<f64>,
    accel: Option<f64>,
    blend: Option<f64>,
) -> Result<LspbSpec<f64>, UsageError> {
    Ok(match (duration, velocity, accel, blend) {
        (Some(duration), None, None, Some(blend)) => LspbSpec::DurationBlend { duration, blend },
        (None, Some(velocity), None, Some(blend)) => LspbSpec::VelocityBlend { velocity, blend },
        (None, None, Some(accel), Some(blend)) => LspbSpec::AccelBlend { accel, blend },
        (Some(duration), Some(velocity), None, None) => {
            LspbSpec::DurationVelocity { duration, velocity }
        }
        (None, Some(velocity), Some(accel), None) => LspbSpec::VelocityAccel { velocity, accel },
        (Some(duration), None, Some(accel), None) => LspbSpec::DurationAccel { duration, accel },
        _ => {
            return Err(UsageError::new(
                "lspb: give --duration --blend, --velocity --blend, --accel --blend, \
                 --duration --velocity, --velocity --accel, or --duration --accel",
            ))
        }
    })
}

/// Runs one `paw plan` command, printing the table to stdout.
pub fn run(cmd: &PlanCommand) -> Result<()> {
    match cmd {
        PlanCommand::Arm(a) => return crate::arm_cli::run(a),
        PlanCommand::Scurve(a) => return crate::plan_scurve::run(a),
        PlanCommand::Field { file, plot, arm } => {
            return crate::arm_cli::field(file, plot.as_deref(), arm.as_deref())
        }
        _ => {}
    }
    let (table, title, out) = build(cmd)?;
    match out.format {
        Format::Csv => crate::output::emit(&table.to_csv())?,
        Format::Json => crate::output::emit(&format!("{}\n", table.to_json()))?,
    }
    if let Some(path) = &out.plot {
        plot_profile(&table, &title, path)?;
    }
    Ok(())
}

/// Builds and tabulates the profile of `cmd`; returns the table, a plot title and the options.
pub fn build(cmd: &PlanCommand) -> Result<(Table, String, &Output)> {
    let out = match cmd {
        PlanCommand::Lspb { out, .. }
        | PlanCommand::Cubic { out, .. }
        | PlanCommand::Quintic { out, .. }
        | PlanCommand::Spline { out, .. } => out,
        PlanCommand::Arm(_) | PlanCommand::Field { .. } | PlanCommand::Scurve(_) => {
            return Err(UsageError::new("arm, field and scurve are not tabulated here").into())
        }
    };
    if let Some(p) = &out.plot {
        check_plot_path(p)?;
    }
    let times = match &out.at {
        Some(list) => Times::At(list.clone()),
        None => Times::Rate(out.rate),
    };
    let (table, title) = match cmd {
        PlanCommand::Lspb {
            from,
            to,
            duration,
            velocity,
            blend,
            accel,
            ..
        } => {
            let spec = lspb_spec(*duration, *velocity, *accel, *blend)?;
            let p = Lspb::new(*from, *to, spec).map_err(usage)?;
            let title = format!(
                "LSPB {from} → {to}: tf = {:.4} s, tb = {:.4} s, V = {:.4}, a = {:.4}",
                p.duration(),
                p.blend_time(),
                p.velocity(),
                p.acceleration()
            );
            (sample(&[&p], &times)?, title)
        }
        PlanCommand::Cubic { ends: e, .. } => {
            let c = Cubic::new(e.t0, e.t1, e.from, e.to, e.v0, e.v1).map_err(usage)?;
            (
                sample(&[&c], &times)?,
                format!("cubic {} → {}", e.from, e.to),
            )
        }
        PlanCommand::Quintic {
            ends: e, a0, a1, ..
        } => {
            let q =
                Quintic::new(e.t0, e.t1, (e.from, e.v0, *a0), (e.to, e.v1, *a1)).map_err(usage)?;
            (
                sample(&[&q], &times)?,
                format!("quintic {} → {}", e.from, e.to),
            )
        }
        PlanCommand::Arm(_) | PlanCommand::Field { .. } | PlanCommand::Scurve(_) => {
            unreachable_usage()?
        }
        PlanCommand::Spline { file, .. } => {
            let text = read(file)?;
            let splines = splines_from_toml(&file.display().to_string(), &text)?;
            let joints: Vec<Joint<'_>> = splines.iter().map(|s| s as Joint<'_>).collect();
            (
                sample(&joints, &times)?,
                format!("spline {}", file.display()),
            )
        }
    };
    Ok((table, title, out))
}

fn unreachable_usage() -> Result<(Table, String), UsageError> {
    Err(UsageError::new("arm and field are not tabulated here"))
}
