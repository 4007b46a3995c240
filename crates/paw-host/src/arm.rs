//! An arm's joints on the board: one joint trajectory drives steppers (joint-space segments in
//! the axes' "mm", here degrees), RC servos (a pulse width per 20 ms frame, in queue order with
//! the segments) and DC joints (their part of each segment, which the board's PID follows at
//! its control rate). Every joint's range is checked at every keypoint and every sample before
//! a command is built.

use std::time::Duration;

use paw_arm::arm::{ArmPlan, StepsSection};
use paw_arm::joints::Drive;
use paw_gcode::config::{DcJointConfig, ServoConfig, MAX_JOINTS, MAX_SERVOS};
use paw_gcode::MachineConfig;
use paw_plan::Trajectory;
use paw_proto::msg::{Axis, AxisConfig, Command, JointEnds, JointSegment, Tool, ToolChange, AXES};
use paw_proto::transport::Transport;
use paw_proto::units::{Milli, Millidegrees};
use serde::Serialize;

use crate::{Client, ClientError};

/// An RC servo takes a new pulse width once per 50 Hz frame: with a servo joint, the trajectory
/// goes out in pieces no longer than this, each carrying the pulse for where the piece ends.
pub const SERVO_FRAME_S: f64 = 0.02;

/// The mean speed of a DC joint's move from power-on to the first keypoint, degrees/s.
pub const APPROACH_DEG_PER_S: f64 = 30.0;

/// Millidegrees (the board's "µm" of a rotary axis, and the DC joints' unit).
fn mdeg(deg: f64) -> i32 {
    Millidegrees::from_deg(deg).0
}

/// Why an arm's joints cannot be driven as asked.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ArmError {
    /// The `[steps]` section is unusable.
    #[error(
        "steps: degrees_per_step and gear_ratio must be > 0, microstep a power of two up to 256"
    )]
    Steps,
    /// A joint drives an output the machine configuration has no table for.
    #[error("joint q{joint}: {drive} is not configured (add a [{table}.{n}] table to the machine config)")]
    NotConfigured {
        /// The joint, 1-based.
        joint: usize,
        /// What it drives.
        drive: Drive,
        /// The table it needs (`servo`, `joint`).
        table: &'static str,
        /// The table's number.
        n: u8,
    },
    /// A joint outside its range.
    #[error("joint q{joint} ({drive}) at {deg:.3}° is outside {range}")]
    OutOfRange {
        /// The joint, 1-based.
        joint: usize,
        /// What it drives.
        drive: Drive,
        /// Where it would stand, degrees.
        deg: f64,
        /// Whose range, in words.
        range: String,
    },
    /// A joint out of range at a keypoint.
    #[error("keypoint {keypoint}: {error}")]
    AtKeypoint {
        /// The keypoint, 1-based.
        keypoint: usize,
        /// The joint's problem.
        error: Box<ArmError>,
    },
    /// A joint out of range between two keypoints.
    #[error("between keypoints {} and {} (t = {t:.3} s): {error}", .from, .from + 1)]
    Between {
        /// The first of the two keypoints, 1-based.
        from: usize,
        /// When, s.
        t: f64,
        /// The joint's problem.
        error: Box<ArmError>,
    },
}

/// What each joint of a 3-joint arm drives, with the machine's settings for it.
#[derive(Debug, Clone)]
pub struct ArmOutputs {
    drives: [Drive; 3],
    steps: StepsSection,
    servos: [Option<ServoConfig>; MAX_SERVOS],
    dc: [Option<DcJointConfig>; MAX_JOINTS],
    soft_limits: [Option<(f64, f64)>; AXES],
}

impl ArmOutputs {
    /// Joints driven as `drives`; steppers from `steps` (motor, microstep, gearbox), servos and
    /// DC joints from `cfg`'s `[servo.N]` and `[joint.N]`, which must exist.
    pub fn new(
        drives: [Drive; 3],
        steps: StepsSection,
        cfg: &MachineConfig,
    ) -> Result<Self, ArmError> {
        if paw_plan::Microstep::new(steps.microstep).is_err()
            || !(steps.degrees_per_step > 0.0 && steps.degrees_per_step.is_finite())
            || !(steps.gear_ratio > 0.0 && steps.gear_ratio.is_finite())
        {
            return Err(ArmError::Steps);
        }
        for (j, d) in drives.iter().enumerate() {
            let missing = match *d {
                Drive::Servo(n) if cfg.servos[usize::from(n)].is_none() => Some(("servo", n)),
                Drive::Dc(n) if cfg.joints[usize::from(n)].is_none() => Some(("joint", n)),
                _ => None,
            };
            if let Some((table, n)) = missing {
                return Err(ArmError::NotConfigured {
                    joint: j + 1,
                    drive: *d,
                    table,
                    n,
                });
            }
        }
        Ok(Self {
            drives,
            steps,
            servos: cfg.servos,
            dc: cfg.joints,
            soft_limits: core::array::from_fn(|k| cfg.axes[k].soft_limits),
        })
    }

    /// Each joint's drive.
    pub fn drives(&self) -> [Drive; 3] {
        self.drives
    }

    /// Steps per degree of a stepper joint, as its driver counts them.
    pub fn steps_per_degree(&self) -> f64 {
        self.steps.gear_ratio / self.steps.degrees_per_step * f64::from(self.steps.microstep)
    }

    /// Joint `j` at `deg`, or why it cannot stand there.
    pub fn check(&self, j: usize, deg: f64) -> Result<(), ArmError> {
        match self.out_of_range(j, deg) {
            Some(range) => Err(ArmError::OutOfRange {
                joint: j + 1,
                drive: self.drives[j],
                deg,
                range,
            }),
            None => Ok(()),
        }
    }

    /// Why joint `j` cannot stand at `deg` (its range, in words), if it cannot.
    pub fn out_of_range(&self, j: usize, deg: f64) -> Option<String> {
        let outside = |lo: f64, hi: f64, whose: &str| {
            (!(deg >= lo && deg <= hi)).then(|| format!("{whose} range [{lo}, {hi}]°"))
        };
        match self.drives[j] {
            Drive::Stepper(k) => {
                self.soft_limits[k].and_then(|(lo, hi)| outside(lo, hi, "the axis' soft-limit"))
            }
            Drive::Servo(n) => self.servos[usize::from(n)]
                .and_then(|s| outside(s.min_deg, s.max_deg, "the servo's")),
            Drive::Dc(n) => {
                self.dc[usize::from(n)].and_then(|c| outside(c.min_deg, c.max_deg, "the joint's"))
            }
        }
    }

    /// The servo pulse for joint `j` at `deg`, µs (`None` unless a servo in range).
    pub fn servo_pulse(&self, j: usize, deg: f64) -> Option<u16> {
        match self.drives[j] {
            Drive::Servo(n) => self.servos[usize::from(n)]?.pulse_us(deg),
            _ => None,
        }
    }

    /// Whether a joint is an RC servo (the trajectory then goes out in servo frames).
    pub fn has_servos(&self) -> bool {
        self.drives.iter().any(|d| matches!(d, Drive::Servo(_)))
    }

    /// The configuration commands: each stepper joint's axis, each DC joint's loop.
    pub fn setup(&self) -> Vec<Command> {
        let mut cmds = Vec::new();
        for d in self.drives {
            match d {
                Drive::Stepper(k) => cmds.push(Command::ConfigureAxis(AxisConfig {
                    axis: Axis(k as u8),
                    steps_per_mm_milli: Milli::from_f64(self.steps_per_degree()).0,
                    microstep: self.steps.microstep as u16,
                    invert: false,
                    max_feed: 60_000,
                    max_accel: 100_000,
                    max_jerk: 0,
                    soft_limits: self.soft_limits[k].map(|(lo, hi)| (mdeg(lo), mdeg(hi))),
                    driver: None,
                    pulse_ns: 0,
                    dir_setup_ns: 0,
                    dual_edge: false,
                })),
                Drive::Dc(n) => {
                    if let Some(c) = self.dc[usize::from(n)] {
                        cmds.push(Command::ConfigureJoint(c.to_wire(n)));
                    }
                }
                Drive::Servo(_) => {}
            }
        }
        cmds
    }

    /// One piece of joint trajectory, `duration_s` long, ending at `q` (degrees) moving at `qd`
    /// (degrees/s): each servo's pulse for `q`, the DC joints' part, the steppers' segment.
    pub fn segment(
        &self,
        duration_s: f64,
        q: [f64; 3],
        qd: [f64; 3],
    ) -> Result<Vec<Command>, ArmError> {
        let mut cmds = Vec::new();
        let mut seg = JointSegment {
            duration_us: (duration_s * 1e6).round() as u32,
            end: [0; AXES],
            end_velocity: [0; AXES],
        };
        let mut dc: Option<JointEnds> = None;
        for (j, d) in self.drives.iter().enumerate() {
            self.check(j, q[j])?;
            match *d {
                Drive::Stepper(k) => {
                    seg.end[k] = mdeg(q[j]);
                    seg.end_velocity[k] = mdeg(qd[j]);
                }
                Drive::Servo(n) => {
                    let value = self.servo_pulse(j, q[j]).unwrap_or_default();
                    cmds.push(Command::Tool(ToolChange {
                        tool: Tool::Servo(n),
                        value,
                        laser: false,
                    }));
                }
                Drive::Dc(n) => {
                    let e = dc.get_or_insert(JointEnds {
                        end: [0; MAX_JOINTS],
                        end_velocity: [0; MAX_JOINTS],
                    });
                    e.end[usize::from(n)] = mdeg(q[j]);
                    e.end_velocity[usize::from(n)] = mdeg(qd[j]);
                }
            }
        }
        cmds.extend(dc.map(Command::SegmentJoints));
        cmds.push(Command::Segment(seg));
        Ok(cmds)
    }
}

/// Every joint within its range at every keypoint, then at every sample of the controller
/// rate between them; the error names the keypoint (or the two around the sample) and the
/// joint.
pub fn check_plan(plan: &ArmPlan, out: &ArmOutputs) -> Result<(), ArmError> {
    for (i, q) in plan.q.iter().enumerate() {
        for (j, r) in q.iter().enumerate() {
            out.check(j, r.to_degrees())
                .map_err(|e| ArmError::AtKeypoint {
                    keypoint: i + 1,
                    error: Box::new(e),
                })?;
        }
    }
    let dt = 1.0 / plan.rate;
    for i in 0..plan.times.len().saturating_sub(1) {
        let (t0, t1) = (plan.times[i], plan.times[i + 1]);
        let n = ((t1 - t0) / dt).ceil().max(1.0) as usize;
        for s in 0..=n {
            let t = t0 + (t1 - t0) * s as f64 / n as f64;
            for (j, spline) in plan.splines.iter().enumerate() {
                out.check(j, spline.at(t).q.to_degrees())
                    .map_err(|e| ArmError::Between {
                        from: i + 1,
                        t,
                        error: Box::new(e),
                    })?;
            }
        }
    }
    Ok(())
}

/// The move from power-on (every joint at 0) to `start` (degrees), at rest at both ends: slow
/// enough for the steppers' rate at `tick_hz` and for a DC joint's loop (at most
/// [`APPROACH_DEG_PER_S`] on average), at least half a second.
pub fn approach(out: &ArmOutputs, start: [f64; 3], tick_hz: u32) -> Result<Vec<Command>, ArmError> {
    // A rest-to-rest cubic peaks at 1.5× its mean speed; the joints' drivers are the board's
    // own, so the slowest timing paw knows bounds their step rate.
    let rate = paw_hal::Driver::Fixed
        .timing()
        .ticks(tick_hz)
        .max_rate_hz(tick_hz);
    let max_deg_per_s = 0.8 * rate / out.steps_per_degree();
    let travel = |of: &dyn Fn(&Drive) -> bool| {
        (0..3)
            .filter(|&j| of(&out.drives[j]))
            .map(|j| start[j].abs())
            .fold(0.0, f64::max)
    };
    let steppers = travel(&|d| matches!(d, Drive::Stepper(_)));
    // A DC joint follows a cubic only as well as its loop's stiffness allows the acceleration
    // (no feed-forward).
    let dc = travel(&|d| matches!(d, Drive::Dc(_)));
    let seconds = (1.5 * steppers / max_deg_per_s)
        .max(dc / APPROACH_DEG_PER_S)
        .max(0.5);
    out.segment(seconds, start, [0.0; 3])
}

/// Everything a board needs to run `plan`: the joints' setup, a move from power-on (every
/// joint at 0) to the first keypoint slow enough for the steppers' rate at `tick_hz`, then the
/// splines — one segment per keypoint interval, or pieces of at most [`SERVO_FRAME_S`] with a
/// servo joint. Checked whole first ([`check_plan`]): an error means nothing is to be sent.
pub fn plan_commands(
    plan: &ArmPlan,
    out: &ArmOutputs,
    tick_hz: u32,
) -> Result<Vec<Command>, ArmError> {
    check_plan(plan, out)?;
    let deg = |q: [f64; 3]| q.map(f64::to_degrees);
    let mut cmds = out.setup();
    cmds.extend(approach(out, deg(plan.q[0]), tick_hz)?);
    let last = plan.times.len() - 1;
    for i in 0..last {
        let (t0, t1) = (plan.times[i], plan.times[i + 1]);
        let pieces = if out.has_servos() {
            ((t1 - t0) / SERVO_FRAME_S - 1e-9).ceil().max(1.0) as usize
        } else {
            1
        };
        for p in 1..=pieces {
            let t = t0 + (t1 - t0) * p as f64 / pieces as f64;
            let end_of_plan = i + 1 == last && p == pieces;
            let q: [f64; 3] = if p == pieces {
                deg(plan.q[i + 1])
            } else {
                core::array::from_fn(|j| plan.splines[j].at(t).q.to_degrees())
            };
            let qd: [f64; 3] = core::array::from_fn(|j| {
                if end_of_plan {
                    0.0
                } else {
                    plan.splines[j].at(t).qd.to_degrees()
                }
            });
            cmds.extend(out.segment((t1 - t0) / pieces as f64, q, qd)?);
        }
    }
    Ok(cmds)
}

/// A DC joint's loop at the end of a run, as `--report` writes it.
#[derive(Debug, Clone, Serialize)]
pub struct JointReport {
    /// Which DC joint.
    pub joint: u8,
    /// The board has it configured.
    pub configured: bool,
    /// Its angle from the encoder, degrees.
    pub angle_deg: f64,
    /// Tracking error at the last control update, degrees.
    pub tracking_deg: f64,
    /// The largest |tracking error| of the session, degrees.
    pub peak_tracking_deg: f64,
    /// Control updates of the session.
    pub updates: u32,
}

/// Each of `joints`' loops on the board.
pub fn query_joints<T: Transport>(
    client: &mut Client<T>,
    joints: impl IntoIterator<Item = u8>,
) -> Result<Vec<JointReport>, ClientError> {
    let t = Duration::from_secs(10);
    let mut out = Vec::new();
    for j in joints {
        let s = client.joint(j, t)?;
        out.push(JointReport {
            joint: j,
            configured: s.configured,
            angle_deg: Millidegrees(s.angle).to_deg(),
            tracking_deg: Millidegrees(s.tracking).to_deg(),
            peak_tracking_deg: Milli(s.peak).to_f64(),
            updates: s.updates,
        });
    }
    Ok(out)
}
