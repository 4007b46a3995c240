//! The keypoint spline file of `paw plan spline` (TOML): one spline per joint.

use paw_plan::{KeypointSpline, SplineKind};
use serde::Deserialize;

use crate::InputError;

/// Most keypoints a spline file (or an arm file) may hold.
pub const MAX_KEYPOINTS: usize = 256;

/// The keypoint spline file of `paw plan spline`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SplineFile {
    /// Keypoint times (s), strictly increasing.
    pub times: Vec<f64>,
    /// One array of keypoint positions per joint.
    pub positions: Vec<Vec<f64>>,
    /// One array of keypoint velocities per joint; with `c2 = true` only the first and last
    /// entries (the end velocities) are used, and the whole key may be left out (rest).
    #[serde(default)]
    pub velocities: Option<Vec<Vec<f64>>>,
    /// Solve the interior velocities for a C² spline instead of using the given ones.
    #[serde(default)]
    pub c2: bool,
}

/// Builds one spline per joint from a spline file's text; `name` is used in messages.
pub fn splines_from_toml(
    name: &str,
    text: &str,
) -> Result<Vec<KeypointSpline<f64, MAX_KEYPOINTS>>, InputError> {
    let file: SplineFile =
        toml::from_str(text).map_err(|e| InputError::new(format!("{name}: {e}")))?;
    let kind = if file.c2 {
        SplineKind::C2
    } else {
        SplineKind::Hermite
    };
    if file.positions.is_empty() {
        return Err(InputError::new(format!(
            "{name}: positions: no joints given"
        )));
    }
    let m = file.times.len();
    let rest = vec![0.0; m];
    let mut joints = Vec::new();
    for (j, q) in file.positions.iter().enumerate() {
        let v = match (&file.velocities, kind) {
            (Some(v), _) => v.get(j).ok_or_else(|| {
                InputError::new(format!("{name}: velocities: no entry for joint {}", j + 1))
            })?,
            (None, SplineKind::C2) => &rest,
            (None, SplineKind::Hermite) => {
                return Err(InputError::new(format!(
                    "{name}: velocities are required unless c2 = true"
                )))
            }
        };
        let s = KeypointSpline::new(kind, &file.times, q, v)
            .map_err(|e| InputError::new(format!("{name}: joint {}: {e}", j + 1)))?;
        joints.push(s);
    }
    Ok(joints)
}
