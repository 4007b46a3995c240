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
pub mod field_arm;
pub mod joints;
pub mod scurves;
pub mod spline_file;
pub mod table;

/// Input that cannot be planned: a bad value in a file or an argument, and the key it was
/// given under when one names it (`rate`, `at`, `keypoint 2`): the library's words, never a
/// command-line flag — a command that took the value from a flag says so ([`InputError::key`]).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct InputError {
    key: Option<String>,
    why: String,
}

impl InputError {
    /// An error that names no key.
    pub fn new(why: impl std::fmt::Display) -> Self {
        Self {
            key: None,
            why: why.to_string(),
        }
    }

    /// An error about the value of one key, e.g. `rate: must be greater than zero`.
    pub fn arg(key: &str, why: impl std::fmt::Display) -> Self {
        Self {
            key: Some(key.into()),
            why: why.to_string(),
        }
    }

    /// The key the value was given under, if the error names one.
    pub fn key(&self) -> Option<&str> {
        self.key.as_deref()
    }

    /// What is wrong, without the key.
    pub fn why(&self) -> &str {
        &self.why
    }
}

impl std::fmt::Display for InputError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match &self.key {
            Some(k) => write!(f, "{k}: {}", self.why),
            None => f.write_str(&self.why),
        }
    }
}

impl std::error::Error for InputError {}
