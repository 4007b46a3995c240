//! Potential-field path planning from a field file (TOML, docs/math.md): the descent and its
//! path.

use paw_plan::kin::field::{Field, Obstacle, Outcome};
use serde::Deserialize;

use crate::InputError;

/// The field file.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FieldFile {
    /// Start point (2 or 3 coordinates).
    pub start: Vec<f64>,
    /// Goal point.
    pub goal: Vec<f64>,
    /// Attractive gain ζ.
    pub zeta: f64,
    /// Quadratic-to-conic switch distance d*.
    pub d_star: f64,
    /// Repulsive gain η.
    pub eta: f64,
    /// Obstacle influence distance ρ0.
    pub rho0: f64,
    /// Step length α.
    pub step: f64,
    /// Reached when closer to the goal than this.
    pub tolerance: f64,
    /// Iteration limit.
    pub max_iterations: usize,
    /// Obstacles.
    #[serde(default)]
    pub obstacle: Vec<ObstacleEntry>,
}

/// The largest coordinate a field file may give (its units): beyond, squared distances and
/// gains overflow.
pub const MAX_COORDINATE: f64 = 1e9;

/// `[[obstacle]]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObstacleEntry {
    /// Centre.
    pub center: Vec<f64>,
    /// Radius.
    pub radius: f64,
}

/// The result of a descent: the path and how it ended.
pub struct FieldRun<const D: usize> {
    /// The field.
    pub field: Field<D>,
    /// Every point.
    pub path: Vec<[f64; D]>,
    /// How it ended.
    pub outcome: Outcome<D>,
}

/// The most descent steps a field run takes (each one a point of the path).
pub const MAX_ITERATIONS: usize = 1_000_000;

fn arr<const D: usize>(name: &str, what: &str, v: &[f64]) -> Result<[f64; D], InputError> {
    if let Some(bad) = v.iter().find(|x| !x.is_finite()) {
        return Err(InputError::new(format!(
            "{name}: {what}: {bad} is not a finite number"
        )));
    }
    <[f64; D]>::try_from(v).map_err(|_| {
        InputError::new(format!(
            "{name}: {what} has {} coordinates, expected {D}",
            v.len()
        ))
    })
}

/// Parses and runs a field of dimension `D`.
pub fn run<const D: usize>(name: &str, f: &FieldFile) -> Result<FieldRun<D>, InputError> {
    for (k, v) in [
        ("zeta", f.zeta),
        ("d_star", f.d_star),
        ("eta", f.eta),
        ("rho0", f.rho0),
        ("step", f.step),
        ("tolerance", f.tolerance),
    ] {
        if !(v.is_finite() && v > 0.0) {
            return Err(InputError::new(format!(
                "{name}: {k} must be greater than zero"
            )));
        }
    }
    let mut field = Field {
        goal: arr(name, "goal", &f.goal)?,
        zeta: f.zeta,
        d_star: f.d_star,
        eta: f.eta,
        rho0: f.rho0,
        obstacles: heapless::Vec::new(),
    };
    for (i, o) in f.obstacle.iter().enumerate() {
        if !(o.radius > 0.0) {
            return Err(InputError::new(format!(
                "{name}: obstacle {}: radius must be greater than zero",
                i + 1
            )));
        }
        let center = arr(name, &format!("obstacle {} center", i + 1), &o.center)?;
        field
            .obstacles
            .push(Obstacle {
                center,
                radius: o.radius,
            })
            .map_err(|_| InputError::new(format!("{name}: too many obstacles")))?;
    }
    let start = arr(name, "start", &f.start)?;
    if f.max_iterations > MAX_ITERATIONS {
        return Err(InputError::new(format!(
            "{name}: max_iterations {} is above the {MAX_ITERATIONS} paw runs",
            f.max_iterations
        )));
    }
    // Far enough out, the squared distances overflow f64 and the forces become infinite or
    // NaN: a goal of 1e300 would look like a local minimum at the start.
    for (what, p) in [("start", &start), ("goal", &field.goal)] {
        if let Some(x) = p.iter().find(|x| !(x.abs() <= MAX_COORDINATE)) {
            return Err(InputError::new(format!(
                "{name}: {what} coordinate {x:e} is beyond the ±{MAX_COORDINATE:e} a field is computed over"
            )));
        }
    }
    // The obstacle's own surface is where the repulsion is infinite: starting or ending on or
    // inside it has no meaningful descent.
    for (i, o) in field.obstacles.iter().enumerate() {
        for (what, p) in [("start", &start), ("goal", &field.goal)] {
            let d: f64 = (0..D)
                .map(|k| (p[k] - o.center[k]).powi(2))
                .sum::<f64>()
                .sqrt();
            if d <= o.radius {
                return Err(InputError::new(format!(
                    "{name}: {what} is inside obstacle {} (distance {d:.4} from its centre, radius {})",
                    i + 1,
                    o.radius
                )));
            }
        }
    }
    let mut path = Vec::new();
    let outcome = field.descend(start, f.step, f.tolerance, f.max_iterations, |_, q| {
        path.push(*q)
    });
    Ok(FieldRun {
        field,
        path,
        outcome,
    })
}
