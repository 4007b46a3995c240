//! Sampled trajectories as a table of named columns, printed as CSV or JSON.

use paw_plan::{Sampler, State, Trajectory};

use crate::InputError;

/// A trajectory of one joint, as the tabulator sees it.
pub type Joint<'a> = &'a dyn Trajectory<f64, Point = State<f64>>;

/// Named columns of equal length.
#[derive(Debug, Clone, PartialEq)]
pub struct Table {
    /// Column names: `t,q,qd,qdd` for one joint; `t,q1..qn,qd1..qdn,qdd1..qddn` for n.
    pub columns: Vec<String>,
    /// One row per sample.
    pub rows: Vec<Vec<f64>>,
}

/// When to evaluate: every `1/rate` from the start plus the end time, or at given times.
#[derive(Debug, Clone, PartialEq)]
pub enum Times {
    /// Samples at this rate (Hz).
    Rate(f64),
    /// Exactly these times.
    At(Vec<f64>),
}

/// The column names for `n` joints.
pub fn column_names(n: usize) -> Vec<String> {
    let mut cols = vec!["t".to_string()];
    for name in ["q", "qd", "qdd"] {
        if n == 1 {
            cols.push(name.to_string());
        } else {
            cols.extend((1..=n).map(|j| format!("{name}{j}")));
        }
    }
    cols
}

/// The most samples a table holds (rate × duration), checked before any is made.
pub const MAX_SAMPLES: usize = 1_000_000;

/// Checks that sampling `duration` seconds at `rate` Hz stays within [`MAX_SAMPLES`]; `what`
/// names the inputs in the error (`--rate`, `rate`).
pub fn check_samples(duration: f64, rate: f64, what: &str) -> Result<usize, InputError> {
    let n = duration * rate + 2.0;
    if !(n.is_finite() && n <= MAX_SAMPLES as f64) {
        return Err(InputError::arg(
            what,
            format!(
                "{} Hz over {} s is {n:.3e} samples; paw tabulates at most {MAX_SAMPLES} \
                 (lower the rate or shorten the motion)",
                short(rate),
                short(duration)
            ),
        ));
    }
    Ok(n as usize)
}

/// A number for a message: plain when it is of everyday size, in exponent form otherwise (a
/// duration of 2e300 s is not printed as 301 digits).
pub fn short(x: f64) -> String {
    if x != 0.0 && !(1e-3..1e7).contains(&x.abs()) {
        format!("{x:.3e}")
    } else {
        format!("{x}")
    }
}

/// Evaluates every joint at the chosen times (the joints share the first joint's time span).
pub fn tabulate(joints: &[Joint<'_>], times: &Times) -> Result<Table, InputError> {
    let first = joints
        .first()
        .ok_or_else(|| InputError::new("nothing to tabulate: no joints"))?;
    let ts: Vec<f64> = match times {
        Times::Rate(rate) => {
            let sampler = Sampler::new(*first, *rate).map_err(|e| InputError::arg("rate", e))?;
            check_samples(first.end_time() - first.start_time(), *rate, "rate")?;
            sampler.map(|(t, _)| t).collect()
        }
        Times::At(list) => {
            if list.len() > MAX_SAMPLES {
                return Err(InputError::arg(
                    "at",
                    format!("at most {MAX_SAMPLES} times"),
                ));
            }
            if let Some(bad) = list.iter().find(|t| !t.is_finite()) {
                return Err(InputError::arg("at", format!("{bad} is not a finite time")));
            }
            list.clone()
        }
    };
    let rows = ts
        .iter()
        .map(|&t| {
            let states: Vec<State<f64>> = joints.iter().map(|j| j.at(t)).collect();
            let mut row = vec![t];
            row.extend(states.iter().map(|s| s.q));
            row.extend(states.iter().map(|s| s.qd));
            row.extend(states.iter().map(|s| s.qdd));
            row
        })
        .collect();
    Ok(Table {
        columns: column_names(joints.len()),
        rows,
    })
}

impl Table {
    /// CSV with a header line; numbers in Rust's shortest round-trip form.
    pub fn to_csv(&self) -> String {
        let mut out = self.columns.join(",");
        out.push('\n');
        for row in &self.rows {
            let cells: Vec<String> = row.iter().map(|x| x.to_string()).collect();
            out.push_str(&cells.join(","));
            out.push('\n');
        }
        out
    }

    /// A JSON object with one array per column, keyed by column name.
    pub fn to_json(&self) -> serde_json::Value {
        let mut obj = serde_json::Map::new();
        for (i, name) in self.columns.iter().enumerate() {
            let col: Vec<f64> = self.rows.iter().map(|r| r[i]).collect();
            obj.insert(name.clone(), serde_json::json!(col));
        }
        serde_json::Value::Object(obj)
    }

    /// The values of column `name`, if it exists.
    pub fn column(&self, name: &str) -> Option<Vec<f64>> {
        let i = self.columns.iter().position(|c| c == name)?;
        Some(self.rows.iter().map(|r| r[i]).collect())
    }
}
