//! What the motors drove, from a simulated machine: each resonant axis' motor and carriage
//! (position and velocity), the extruder's filament pushed and the flow out of the nozzle.

use std::path::Path;

use paw_arm::table::Table;

use crate::Result;

/// One moment of one axis: time (s), the axis (0–3), the motor's and the load's position (mm;
/// the carriage for X, Y, Z, the filament out of the nozzle for E).
pub type Load = (f64, usize, f64, f64);

/// The most rows the picture keeps: longer runs are drawn from every n-th millisecond.
const ROWS: usize = 20_000;
/// The grid points a velocity is taken over.
const VELOCITY_ROWS: usize = 5;

/// The samples on one time grid of `dt` (s): per axis sampled, its motor and load positions
/// (a load not sampled stands on its motor) and their velocities.
fn table(samples: &[Load], dt: f64) -> (Table, Vec<usize>) {
    let mut axes: Vec<usize> = samples.iter().map(|s| s.1).collect();
    axes.sort_unstable();
    axes.dedup();
    let (t0, t1) = samples
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), s| {
            (a.min(s.0), b.max(s.0))
        });
    let n = (((t1 - t0) / dt).round() as usize + 1).max(2);
    let stride = n.div_ceil(ROWS).max(1);
    // The positions on the grid, carried forward between samples.
    let mut grid = vec![vec![(f64::NAN, f64::NAN); n]; axes.len()];
    for s in samples {
        let i = ((s.0 - t0) / dt).round() as usize;
        let a = axes.iter().position(|&a| a == s.1).unwrap_or(0);
        grid[a][i.min(n - 1)] = (s.2, s.3);
    }
    for g in &mut grid {
        let mut last = g
            .iter()
            .find(|v| v.0.is_finite())
            .copied()
            .unwrap_or((0.0, 0.0));
        for v in g.iter_mut() {
            if v.0.is_finite() {
                last = *v;
            } else {
                *v = (last.0, last.0);
            }
        }
    }
    let names = ["x", "y", "z", "e"];
    let mut columns = vec!["t".to_string()];
    for &a in &axes {
        let k = names[a % 4];
        for c in ["motor", "load", "v_motor", "v_load"] {
            columns.push(format!("{c}_{k}"));
        }
    }
    // Velocities over 5 ms (or the stride) centred on the row: a motor's steps are 1/80 mm
    // or so, which over a single millisecond reads as 12 mm/s of noise.
    let half = (stride.max(VELOCITY_ROWS) / 2).max(1);
    let rows = (0..n)
        .step_by(stride)
        .map(|i| {
            let mut row = vec![t0 + i as f64 * dt];
            let (a, b) = (i.saturating_sub(half), (i + half).min(n - 1));
            let span = (b - a) as f64 * dt;
            for g in &grid {
                let (m, l) = g[i];
                let ((m0, l0), (m1, l1)) = (g[a], g[b]);
                row.extend([m, l, (m1 - m0) / span, (l1 - l0) / span]);
            }
            row
        })
        .collect();
    (Table { columns, rows }, axes)
}

/// Draws the motors and their loads, `dt` apart (s): a position and a velocity panel per
/// resonant axis (motor and carriage), a flow panel for E (pushed and out of the nozzle).
pub fn plot(samples: &[Load], dt: f64, title: &str, path: &Path) -> Result<()> {
    let (table, axes) = table(samples, dt);
    let mut panels: Vec<(String, Vec<String>)> = Vec::new();
    for a in axes {
        let k = ["x", "y", "z", "e"][a % 4];
        let cols = |p: [&str; 2]| p.iter().map(|c| format!("{c}_{k}")).collect::<Vec<_>>();
        if a == 3 {
            panels.push((
                "E flow (mm/s): pushed, out of the nozzle".into(),
                cols(["v_motor", "v_load"]),
            ));
        } else {
            let up = k.to_uppercase();
            panels.push((
                format!("{up} (mm): motor, carriage"),
                cols(["motor", "load"]),
            ));
            panels.push((
                format!("{up} speed (mm/s): motor, carriage"),
                cols(["v_motor", "v_load"]),
            ));
        }
    }
    let panels: Vec<(&str, Vec<String>)> = panels
        .iter()
        .map(|(l, c)| (l.as_str(), c.clone()))
        .collect();
    crate::profile::panels(&table, title, path, &panels)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_load_not_sampled_stands_on_its_motor_and_velocities_are_differences() {
        // X sampled at 0 and 2 ms only: at 1 ms it stands on its motor at 0.
        let s = [(0.0, 0, 0.0, -0.5), (0.002, 0, 1.0, 1.5)];
        let (t, axes) = table(&s, 0.001);
        assert_eq!(axes, [0]);
        assert_eq!(
            t.columns,
            ["t", "motor_x", "load_x", "v_motor_x", "v_load_x"]
        );
        assert_eq!(t.rows.len(), 3);
        assert_eq!(t.rows[1][1..3], [0.0, 0.0]);
        // Velocities over the rows either side: 0 → 1 mm in 2 ms at the middle row.
        assert!((t.rows[1][3] - 500.0).abs() < 1e-9, "{:?}", t.rows[1]);
        assert!((t.rows[1][4] - 1000.0).abs() < 1e-9, "{:?}", t.rows[1]);
    }
}
