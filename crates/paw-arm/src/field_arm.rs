//! A potential field in an arm's joint space: the descent's path from the arm file's first
//! keypoint to its last becomes the keypoints of a C² joint spline ending on the goal, sampled
//! at the arm's controller rate (`paw plan field --arm`). And how a descent ended, in words.

use paw_plan::kin::field::{Descent, Outcome};
use paw_plan::{KeypointSpline, SplineKind};

use crate::arm::ArmPlan;
use crate::field::{self, FieldFile};
use crate::spline_file::MAX_KEYPOINTS;
use crate::table::{tabulate, Joint, Table, Times};
use crate::InputError;

/// How a descent ended, whatever its dimension.
#[derive(Debug, Clone, PartialEq)]
pub enum Ended {
    /// At the goal after this many steps.
    Reached(usize),
    /// In a local minimum at this point.
    Stuck(Vec<f64>),
    /// Out of iterations.
    OutOfIterations,
}

impl<const D: usize> From<Outcome<D>> for Ended {
    fn from(o: Outcome<D>) -> Self {
        match o {
            Outcome::Reached(n) => Self::Reached(n),
            Outcome::Stuck(p) => Self::Stuck(p.to_vec()),
            Outcome::OutOfIterations => Self::OutOfIterations,
        }
    }
}

impl std::fmt::Display for Ended {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Reached(n) => write!(f, "reached the goal in {n} steps"),
            Self::Stuck(p) => {
                let p: Vec<String> = p.iter().map(|v| format!("{v:.4}")).collect();
                write!(f, "stuck in a local minimum at ({})", p.join(", "))
            }
            Self::OutOfIterations => f.write_str("out of iterations before reaching the goal"),
        }
    }
}

/// A descent's path as CSV: `i,x,y` (or `i,x,y,z`), one row per step.
pub fn path_csv(path: &[Vec<f64>]) -> String {
    let dims = path.first().map_or(2, Vec::len);
    let mut out = String::from(if dims == 3 { "i,x,y,z\n" } else { "i,x,y\n" });
    for (i, p) in path.iter().enumerate() {
        let cells: Vec<String> = p.iter().map(|v| v.to_string()).collect();
        out.push_str(&format!("{i},{}\n", cells.join(",")));
    }
    out
}

/// The most keypoints a joint-space descent hands to the spline.
pub const FIELD_KEYPOINTS: usize = 12;

/// How far the arm at joints `q_deg` (degrees) keeps its link ends outside `obstacles`: the
/// least distance from a link end to an obstacle's surface (negative: inside one).
pub fn clearance(
    arm: &paw_plan::kin::planar::PlanarArm<3>,
    q_deg: &[f64; 3],
    obstacles: &[paw_plan::kin::field::Obstacle<2>],
) -> f64 {
    let q = q_deg.map(f64::to_radians);
    arm.link_ends(&q)
        .iter()
        .flat_map(|p| {
            obstacles
                .iter()
                .map(move |o| (p[0] - o.center[0]).hypot(p[1] - o.center[1]) - o.radius)
        })
        .fold(f64::INFINITY, f64::min)
}

/// The field `f` (named `name`) in `plan`'s joint space, from its first keypoint to its last:
/// how the descent ended and, when it reached the goal, the joint trajectory (degrees, at the
/// plan's rate) and the keypoints it took.
pub fn joint_space(
    plan: &ArmPlan,
    name: &str,
    f: &FieldFile,
) -> Result<(Ended, Option<(Table, usize)>), InputError> {
    // Validates gains and obstacles (its task-space path is unused).
    let run = field::run::<2>(name, f)?;
    let (q0, q1) = (plan.q[0], plan.q[plan.q.len() - 1]);
    let mut path = Vec::new();
    let descent = Descent {
        step: f.step,
        tolerance: f.tolerance,
        max_iterations: f.max_iterations,
    };
    let ended: Ended = run
        .field
        .descend_arm(&plan.arm, (q0, q1), descent, |_, q| path.push(*q))
        .into();
    if !matches!(ended, Ended::Reached(_)) {
        return Ok((ended, None));
    }
    // The descent stops within its tolerance of the goal: the trajectory ends on the goal.
    if path.len() > 1 {
        let n = path.len();
        path[n - 1] = q1;
    } else {
        path.push(q1);
    }
    // Keypoints spread along the path, over the arm file's duration.
    let m = path.len().clamp(2, FIELD_KEYPOINTS);
    let total = plan.times[plan.times.len() - 1] - plan.times[0];
    let idx: Vec<usize> = (0..m).map(|k| k * (path.len() - 1) / (m - 1)).collect();
    let times: Vec<f64> = (0..m)
        .map(|k| plan.times[0] + total * k as f64 / (m - 1) as f64)
        .collect();
    let splines = (0..3)
        .map(|j| {
            let q: Vec<f64> = idx.iter().map(|&i| path[i][j]).collect();
            KeypointSpline::<f64, MAX_KEYPOINTS>::new(SplineKind::C2, &times, &q, &vec![0.0; m])
                .map_err(|e| InputError::arg(&format!("joint {}", j + 1), e))
        })
        .collect::<Result<Vec<_>, _>>()?;
    let joints: Vec<Joint<'_>> = splines.iter().map(|s| s as Joint<'_>).collect();
    let mut table = tabulate(&joints, &Times::Rate(plan.rate))?;
    for row in &mut table.rows {
        for v in row.iter_mut().skip(1) {
            *v = v.to_degrees();
        }
    }
    Ok((ended, Some((table, m))))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_descent_says_how_it_ended_and_its_path_is_one_row_a_step() {
        assert_eq!(Ended::Reached(7).to_string(), "reached the goal in 7 steps");
        assert_eq!(
            Ended::Stuck(vec![1.0, -0.5]).to_string(),
            "stuck in a local minimum at (1.0000, -0.5000)"
        );
        assert_eq!(
            Ended::from(Outcome::<2>::OutOfIterations),
            Ended::OutOfIterations
        );
        let csv = path_csv(&[vec![0.0, 0.0], vec![0.5, 1.0]]);
        assert_eq!(csv, "i,x,y\n0,0,0\n1,0.5,1\n");
        assert!(path_csv(&[vec![0.0; 3]]).starts_with("i,x,y,z\n"));
    }
}
