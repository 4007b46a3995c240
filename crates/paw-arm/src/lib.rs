//! # paw-arm — planning off the board, from files to sampled tables
//!
//! - [`arm`]: the robot-arm pipeline — task-space keypoints → IK → joint states → joint
//!   splines → samples at the controller rate → a joint PID on a simulated joint;
//! - [`field`]: potential-field path planning from a field file;
//! - [`joints`]: what drives each joint of an arm file (stepper, RC servo, DC joint);
//! - [`spline_file`]: the keypoint spline file of `paw plan spline`;
//! - [`table`]: sampled trajectories as named columns, printed as CSV or JSON.
//!
//! Pure computation over [`paw_plan`]; reading files and printing are the caller's.

pub mod arm;
pub mod field;
pub mod joints;
pub mod spline_file;
pub mod table;

/// Input that cannot be planned: a bad value in a file or an argument, with where it came from.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{0}")]
pub struct InputError(pub String);

impl InputError {
    /// An error about one argument or key, e.g. `--rate: must be greater than zero`.
    pub fn arg(arg: &str, why: impl std::fmt::Display) -> Self {
        Self(format!("{arg}: {why}"))
    }
}
