//! The arm pipeline of `paw plan arm`, the nine steps of the lecture notes paw grew from
//! (docs/math.md): task-space keypoints → IK → joint positions
//! and velocities (q̇ = J⁻¹v) → joint splines → samples at the controller rate → a joint PID.

use std::f64::consts::PI;

use nalgebra::Vector3;
use paw_plan::kin::planar::{Elbow, PlanarArm};
use paw_plan::kin::unwrap_angles;
use paw_plan::Rotor;
use paw_plan::{KeypointSpline, Pid, PidGains, Sampler, SplineKind, Trajectory};
use serde::Deserialize;

use crate::spline_file::MAX_KEYPOINTS;
use crate::table::Table;
use crate::InputError;

/// The largest magnitude of a keypoint coordinate (mm, degrees) or velocity (mm/s, °/s).
pub const MAX_KEYPOINT_VALUE: f64 = 1.0e6;

/// The arm file (see examples/arm-line.toml).
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ArmFile {
    /// The arm.
    pub arm: ArmSection,
    /// Timing.
    pub trajectory: TrajectorySection,
    /// Keypoints, one per time.
    pub keypoint: Vec<Keypoint>,
    /// PID gains and the simulated joint, for `--pid`.
    #[serde(default)]
    pub pid: Option<PidSection>,
    /// Step conversion, for `--send`.
    #[serde(default)]
    pub steps: Option<StepsSection>,
    /// What drives each joint, for `--send` (steppers on X, Y, Z without it).
    #[serde(default)]
    pub joints: Option<crate::joints::JointsSection>,
}

impl ArmFile {
    /// What drives each joint: `[joints]`, or steppers on X, Y, Z without it.
    pub fn drives(&self) -> Result<[crate::joints::Drive; 3], InputError> {
        match &self.joints {
            Some(j) => j.drives(),
            None => Ok(crate::joints::STEPPERS_XYZ),
        }
    }

    /// The stepper joints' motors: `[steps]`, or 1.8° motors at 1/16 on no gearbox.
    pub fn steps(&self) -> StepsSection {
        self.steps.unwrap_or(StepsSection {
            degrees_per_step: 1.8,
            microstep: 16,
            gear_ratio: 1.0,
        })
    }
}

/// `[arm]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ArmSection {
    /// Link lengths, mm (planar 3R).
    pub links: [f64; 3],
    /// "down" (q2 ≥ 0) or "up".
    #[serde(default = "down")]
    pub elbow: String,
}

fn down() -> String {
    "down".into()
}

/// `[trajectory]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrajectorySection {
    /// Keypoint times, s.
    pub times: Vec<f64>,
    /// "hermite" (keypoint velocities as given) or "c2".
    #[serde(default = "hermite")]
    pub spline: String,
    /// Controller rate, Hz.
    #[serde(default = "rate")]
    pub rate: f64,
}

fn hermite() -> String {
    "hermite".into()
}
fn rate() -> f64 {
    paw_plan::DEFAULT_RATE_HZ
}

/// `[[keypoint]]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Keypoint {
    /// x mm, y mm, φ degrees.
    pub pose: [f64; 3],
    /// ẋ mm/s, ẏ mm/s, φ̇ deg/s.
    #[serde(default)]
    pub velocity: [f64; 3],
}

/// `[pid]`: gains and the simulated joint `I q̈ = τ − b q̇`, |τ| ≤ limit (SI-ish: rad, N·m).
#[derive(Debug, Deserialize, Clone, Copy)]
#[serde(deny_unknown_fields)]
pub struct PidSection {
    /// Proportional gain, N·m/rad.
    pub kp: f64,
    /// Integral gain, N·m/(rad·s).
    pub ki: f64,
    /// Derivative gain, N·m·s/rad.
    pub kd: f64,
    /// Joint inertia, kg·m².
    pub inertia: f64,
    /// Viscous friction, N·m·s/rad.
    pub friction: f64,
    /// Torque limit, N·m.
    pub torque_limit: f64,
}

/// `[steps]`: joint angles to steps for `--send`.
#[derive(Debug, Deserialize, Clone, Copy)]
#[serde(deny_unknown_fields)]
pub struct StepsSection {
    /// Full-step angle, degrees (1.8 for 200-step motors).
    #[serde(default = "deg_per_step")]
    pub degrees_per_step: f64,
    /// Microstep divisor.
    #[serde(default = "microstep")]
    pub microstep: u32,
    /// Motor turns per joint turn.
    #[serde(default = "one")]
    pub gear_ratio: f64,
}

fn deg_per_step() -> f64 {
    1.8
}
fn microstep() -> u32 {
    16
}
fn one() -> f64 {
    1.0
}

/// The planned joint trajectory.
pub struct ArmPlan {
    /// The arm.
    pub arm: PlanarArm<3>,
    /// Its elbow solution (`[arm] elbow`).
    pub elbow: Elbow,
    /// Keypoint times.
    pub times: Vec<f64>,
    /// Joint angles at the keypoints (rad), unwrapped.
    pub q: Vec<[f64; 3]>,
    /// Joint velocities at the keypoints as the splines run them (rad/s): J⁻¹v of the
    /// keypoint's tool velocity for `hermite`, the spline's own at the inner keypoints for `c2`
    /// (which keeps only the end velocities).
    pub qd: Vec<[f64; 3]>,
    /// One spline per joint (rad).
    pub splines: Vec<KeypointSpline<f64, MAX_KEYPOINTS>>,
    /// Keypoint poses (x, y, φ rad).
    pub poses: Vec<Vector3<f64>>,
    /// Keypoint tool velocities (mm/s, rad/s).
    pub pose_velocities: Vec<Vector3<f64>>,
    /// Controller rate.
    pub rate: f64,
}

/// Parses and plans an arm file; every error names the key or keypoint.
pub fn plan_arm(name: &str, text: &str) -> Result<(ArmPlan, ArmFile), InputError> {
    let f: ArmFile = toml::from_str(text).map_err(|e| InputError::new(format!("{name}: {e}")))?;
    let arm = PlanarArm::new(f.arm.links)
        .map_err(|e| InputError::new(format!("{name}: arm.links: {e}")))?;
    let elbow = match f.arm.elbow.as_str() {
        "down" => Elbow::Down,
        "up" => Elbow::Up,
        other => {
            return Err(InputError::new(format!(
                "{name}: arm.elbow: `{other}` is neither \"down\" nor \"up\""
            )))
        }
    };
    let kind = match f.trajectory.spline.as_str() {
        "hermite" => SplineKind::Hermite,
        "c2" => SplineKind::C2,
        other => {
            return Err(InputError::new(format!(
                "{name}: trajectory.spline: `{other}` is neither \"hermite\" nor \"c2\""
            )))
        }
    };
    if f.keypoint.len() != f.trajectory.times.len() {
        return Err(InputError::new(format!(
            "{name}: {} keypoints but {} times",
            f.keypoint.len(),
            f.trajectory.times.len()
        )));
    }
    let rad = PI / 180.0;
    let mut q = Vec::new();
    let mut qd = Vec::new();
    let mut poses = Vec::new();
    let mut vels = Vec::new();
    if let (Some(t0), Some(t1)) = (f.trajectory.times.first(), f.trajectory.times.last()) {
        crate::table::check_samples(
            t1 - t0,
            f.trajectory.rate,
            &format!("{name}: trajectory.rate"),
        )?;
    }
    for (i, k) in f.keypoint.iter().enumerate() {
        let bounded = |v: &[f64; 3]| {
            v.iter()
                .all(|x| x.is_finite() && x.abs() <= MAX_KEYPOINT_VALUE)
        };
        if !bounded(&k.pose) || !bounded(&k.velocity) {
            return Err(InputError::new(format!(
                "{name}: keypoint {}: pose and velocity must be finite and within ±{MAX_KEYPOINT_VALUE}",
                i + 1
            )));
        }
        let pose = Vector3::new(k.pose[0], k.pose[1], k.pose[2] * rad);
        let v = Vector3::new(k.velocity[0], k.velocity[1], k.velocity[2] * rad);
        let qi = arm
            .inverse(&pose, elbow)
            .map_err(|e| InputError::new(format!("{name}: keypoint {}: {e}", i + 1)))?;
        poses.push(pose);
        vels.push(v);
        q.push(qi);
    }
    // Unwrap each joint along the keypoints so no segment turns the long way round.
    for j in 0..3 {
        let mut col: Vec<f64> = q.iter().map(|x| x[j]).collect();
        unwrap_angles(&mut col);
        for (x, c) in q.iter_mut().zip(col) {
            x[j] = c;
        }
    }
    for (i, (qi, v)) in q.iter().zip(&vels).enumerate() {
        let d = arm
            .joint_velocity(qi, v)
            .map_err(|e| InputError::new(format!("{name}: keypoint {}: {e}", i + 1)))?;
        qd.push(d);
    }
    let mut splines = Vec::new();
    for j in 0..3 {
        let qj: Vec<f64> = q.iter().map(|x| x[j]).collect();
        let vj: Vec<f64> = qd.iter().map(|x| x[j]).collect();
        let s = KeypointSpline::new(kind, &f.trajectory.times, &qj, &vj)
            .map_err(|e| InputError::new(format!("{name}: trajectory: joint {}: {e}", j + 1)))?;
        splines.push(s);
    }
    // What the joints run, not what was asked of them (c2 sets its own inner velocities).
    for (i, &t) in f.trajectory.times.iter().enumerate() {
        for (j, s) in splines.iter().enumerate() {
            qd[i][j] = s.at(t).qd;
        }
    }
    let plan = ArmPlan {
        arm,
        elbow,
        times: f.trajectory.times.clone(),
        q,
        qd,
        splines,
        poses,
        pose_velocities: vels,
        rate: f.trajectory.rate,
    };
    Ok((plan, f))
}

impl ArmPlan {
    /// Joint samples at the controller rate (or at `at`), in degrees.
    pub fn table(&self, at: Option<&[f64]>) -> Result<Table, InputError> {
        let joints: Vec<crate::table::Joint<'_>> = self
            .splines
            .iter()
            .map(|s| s as crate::table::Joint<'_>)
            .collect();
        let times = match at {
            Some(t) => crate::table::Times::At(t.to_vec()),
            None => crate::table::Times::Rate(self.rate),
        };
        let mut t = crate::table::tabulate(&joints, &times)?;
        for row in &mut t.rows {
            for v in row.iter_mut().skip(1) {
                *v = v.to_degrees();
            }
        }
        Ok(t)
    }

    /// The same samples, but following the task-space path exactly: a cubic Hermite per task
    /// coordinate through the keypoint poses and velocities, IK at every sample — at the rate,
    /// or at `at` (each row's acceleration the backward difference over one sample period, as
    /// the sampled rows have it).
    pub fn cartesian_table(&self, at: Option<&[f64]>) -> Result<Table, InputError> {
        let kind = SplineKind::Hermite;
        let mut task = Vec::new();
        for c in 0..3 {
            let p: Vec<f64> = self.poses.iter().map(|x| x[c]).collect();
            let v: Vec<f64> = self.pose_velocities.iter().map(|x| x[c]).collect();
            task.push(
                KeypointSpline::<f64, MAX_KEYPOINTS>::new(kind, &self.times, &p, &v)
                    .map_err(|e| InputError::new(e.to_string()))?,
            );
        }
        let sampler = Sampler::new(&task[0], self.rate).map_err(|e| InputError::arg("rate", e))?;
        let dt = sampler.period();
        let times: Vec<f64> = match at {
            Some(t) => t.to_vec(),
            None => {
                crate::table::check_samples(
                    task[0].end_time() - task[0].start_time(),
                    self.rate,
                    "rate",
                )?;
                sampler.map(|(t, _)| t).collect()
            }
        };
        // The joints and their velocities where the tool is at `t`, each angle on the branch
        // nearest `near` (no jump of 360°).
        let ik = |t: f64, near: [f64; 3]| -> Result<([f64; 3], [f64; 3]), InputError> {
            let pose = Vector3::new(task[0].at(t).q, task[1].at(t).q, task[2].at(t).q);
            let vel = Vector3::new(task[0].at(t).qd, task[1].at(t).qd, task[2].at(t).qd);
            let mut q = self
                .arm
                .inverse(&pose, self.elbow)
                .map_err(|e| InputError::new(format!("t = {t:.4}: {e}")))?;
            for j in 0..3 {
                let mut pair = [near[j], q[j]];
                unwrap_angles(&mut pair);
                q[j] = pair[1];
            }
            let qd = self
                .arm
                .joint_velocity(&q, &vel)
                .map_err(|e| InputError::new(format!("t = {t:.4}: {e}")))?;
            Ok((q, qd))
        };
        let t0 = task[0].start_time();
        let mut rows = Vec::new();
        let mut prev: Option<(f64, [f64; 3])> = None;
        let mut qprev = self.q[0];
        for t in times {
            let (q, qd) = ik(t, qprev)?;
            qprev = q;
            // The sampled rows difference against the sample before; a row at a given time
            // against the point one period earlier, as it would have been sampled.
            let before = match (at, prev) {
                (None, Some(p)) => Some(p),
                (Some(_), _) if t - dt >= t0 => Some((t - dt, ik(t - dt, q)?.1)),
                _ => None,
            };
            let qdd = match before {
                Some((tp, qdp)) if t > tp => core::array::from_fn(|j| (qd[j] - qdp[j]) / (t - tp)),
                _ => [0.0; 3],
            };
            prev = Some((t, qd));
            let mut row = vec![t];
            row.extend(q.iter().chain(&qd).chain(&qdd).map(|v| v.to_degrees()));
            rows.push(row);
        }
        Ok(Table {
            columns: crate::table::column_names(3),
            rows,
        })
    }

    /// The worst distance of the tool from the straight task-space line between the keypoints
    /// (joint-space interpolation bows), and when (mm, s).
    pub fn worst_deviation(&self) -> (f64, f64) {
        let mut worst = (0.0, 0.0);
        let Ok(sampler) = Sampler::new(&self.splines[0], self.rate * 4.0) else {
            return worst;
        };
        for (t, _) in sampler {
            let q = [
                self.splines[0].at(t).q,
                self.splines[1].at(t).q,
                self.splines[2].at(t).q,
            ];
            let p = self.arm.forward(&q);
            let i = self
                .times
                .partition_point(|&k| k <= t)
                .clamp(1, self.times.len() - 1)
                - 1;
            let (a, b) = (self.poses[i], self.poses[i + 1]);
            let d = distance_to_segment([p.x, p.y], [a.x, a.y], [b.x, b.y]);
            if d > worst.0 {
                worst = (d, t);
            }
        }
        worst
    }
}

fn distance_to_segment(p: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let len2 = dx * dx + dy * dy;
    let s = if len2 > 0.0 {
        (((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (p[0] - a[0] - s * dx).hypot(p[1] - a[1] - s * dy)
}

#[allow(clippy::needless_range_loop)] // joint- and row-indexed columns of one table
/// Closes the loop on a simulated joint per axis at the controller rate: adds actual-position
/// columns `qa1..qa3` to `table` and returns per-joint (RMS, max) tracking error in degrees.
pub fn simulate_pid(table: &mut Table, p: &PidSection) -> Result<Vec<(f64, f64)>, InputError> {
    let gains = PidGains {
        kp: p.kp,
        ki: p.ki,
        kd: p.kd,
        out_min: -p.torque_limit,
        out_max: p.torque_limit,
    };
    if !(p.inertia > 0.0) || !(p.friction >= 0.0) {
        return Err(InputError::new("pid: inertia must be > 0 and friction ≥ 0"));
    }
    let mut stats = Vec::new();
    let rows = table.rows.len();
    let mut actual = vec![[0.0f64; 3]; rows];
    for j in 0..3 {
        let mut pid = Pid::new(gains).map_err(|e| InputError::new(format!("pid: {e}")))?;
        let (qc, vc) = (1 + j, 4 + j);
        let rad = PI / 180.0;
        let mut rotor = Rotor {
            inertia: p.inertia,
            friction: p.friction,
            angle: table.rows[0][qc] * rad,
            velocity: table.rows[0][vc] * rad,
        };
        let (mut sum, mut max) = (0.0f64, 0.0f64);
        for r in 0..rows {
            let (qd, vd) = (table.rows[r][qc] * rad, table.rows[r][vc] * rad);
            let (q, v) = (rotor.angle, rotor.velocity);
            let e = (qd - q).to_degrees();
            sum += e * e;
            max = max.max(e.abs());
            actual[r][j] = q.to_degrees();
            if r + 1 == rows {
                break;
            }
            let dt = table.rows[r + 1][0] - table.rows[r][0];
            if !(dt > 0.0) {
                continue;
            }
            let tau = pid
                .update((qd, vd), (q, v), dt)
                .map_err(|e| InputError::new(format!("pid: {e}")))?;
            // The plant, in 10 semi-implicit Euler substeps with τ held.
            rotor.advance(tau, dt, 10);
        }
        stats.push(((sum / rows as f64).sqrt(), max));
    }
    for j in 0..3 {
        table.columns.push(format!("qa{}", j + 1));
    }
    for (row, a) in table.rows.iter_mut().zip(actual) {
        row.extend(a);
    }
    Ok(stats)
}
