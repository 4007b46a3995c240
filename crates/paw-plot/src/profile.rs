//! Plots of q, q̇ and q̈ (or any columns) of a sampled table against time.

use std::path::Path;

use paw_arm::table::Table;
use plotters::coord::Shift;
use plotters::prelude::*;

use crate::{failed, PlotError, Result};

/// Draws the table's q, q̇ and q̈ columns in three stacked panels.
pub fn plot(table: &Table, title: &str, path: &Path) -> Result<()> {
    let columns: Vec<(&str, Vec<String>)> = [
        ("q", "position q"),
        ("qd", "velocity dq/dt"),
        ("qdd", "acceleration d²q/dt²"),
    ]
    .into_iter()
    .map(|(prefix, label)| {
        let cols = table
            .columns
            .iter()
            .filter(|c| {
                // Also the actual positions qa1… of a closed-loop run, beside the desired q.
                let actual = prefix.eq("q") && c.starts_with("qa");
                actual
                    || c.strip_prefix(prefix)
                        .is_some_and(|rest| rest.chars().all(|ch| ch.is_ascii_digit()))
            })
            .cloned()
            .collect();
        (label, cols)
    })
    .collect();
    match tracking(table) {
        // A closed-loop run: the tracking error of each joint on a panel of its own.
        Some((with_errors, names)) => {
            let mut columns = columns;
            columns.insert(1, ("tracking error qa − q", names));
            panels(&with_errors, title, path, &columns)
        }
        None => panels(table, title, path, &columns),
    }
}

/// For a table with actual positions `qa1…` beside the desired `q1…`: the table with the
/// tracking errors `e1… = qa − q` added, and their names.
fn tracking(table: &Table) -> Option<(Table, Vec<String>)> {
    let pairs: Vec<(usize, usize, String)> = table
        .columns
        .iter()
        .enumerate()
        .filter_map(|(i, c)| {
            let j = c.strip_prefix("qa")?;
            let q = table.columns.iter().position(|d| *d == format!("q{j}"))?;
            Some((q, i, format!("e{j}")))
        })
        .collect();
    if pairs.is_empty() {
        return None;
    }
    let mut t = table.clone();
    t.columns.extend(pairs.iter().map(|p| p.2.clone()));
    for row in &mut t.rows {
        let errors: Vec<f64> = pairs.iter().map(|&(q, qa, _)| row[qa] - row[q]).collect();
        row.extend(errors);
    }
    Some((t, pairs.into_iter().map(|p| p.2).collect()))
}

/// A series' colour and width: a joint's desired `qN` and actual `qaN` share a hue, the actual
/// drawn wide and pale beneath the desired, so neither hides the other.
fn style(name: &str, k: usize) -> (RGBAColor, u32) {
    let joint = name
        .trim_start_matches(|c: char| !c.is_ascii_digit())
        .parse::<usize>()
        .ok();
    match (name.strip_prefix("qa"), joint) {
        (Some(_), Some(j)) => (Palette99::pick(j - 1).mix(0.35), 6),
        (None, Some(j)) if name.starts_with('q') || name.starts_with('e') => {
            (Palette99::pick(j - 1).to_rgba(), 2)
        }
        _ => (Palette99::pick(k).to_rgba(), 2),
    }
}

/// Draws stacked panels, each `(y label, the columns it shows)`, against the `t` column.
pub fn panels(
    table: &Table,
    title: &str,
    path: &Path,
    panels: &[(&str, Vec<String>)],
) -> Result<()> {
    crate::register_font();
    let size = (900, 300 * panels.len() as u32);
    if path.extension().and_then(|e| e.to_str()) == Some("svg") {
        let root = SVGBackend::new(path, size).into_drawing_area();
        draw(table, title, &root, panels)?;
        root.present().map_err(failed)?;
    } else {
        let root = BitMapBackend::new(path, size).into_drawing_area();
        draw(table, title, &root, panels)?;
        root.present().map_err(failed)?;
    }
    Ok(())
}

fn draw<DB: DrawingBackend>(
    table: &Table,
    title: &str,
    root: &DrawingArea<DB, Shift>,
    panels: &[(&str, Vec<String>)],
) -> Result<()>
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE).map_err(failed)?;
    let root = root.titled(title, ("sans-serif", 24)).map_err(failed)?;
    let t = table.column("t").ok_or(PlotError::NoColumn("t"))?;
    let areas = root.split_evenly((panels.len(), 1));
    for (panel, (label, cols)) in areas.iter().zip(panels) {
        let series: Vec<(String, Vec<f64>)> = cols
            .iter()
            .filter_map(|c| table.column(c).map(|v| (c.clone(), v)))
            .collect();
        let (lo, hi) = bounds(series.iter().flat_map(|(_, v)| v.iter().copied()));
        let (t0, t1) = bounds(t.iter().copied());
        let mut chart = ChartBuilder::on(panel)
            .margin(10)
            .x_label_area_size(35)
            .y_label_area_size(60)
            .build_cartesian_2d(t0..t1, lo..hi)
            .map_err(failed)?;
        chart
            .configure_mesh()
            .x_desc("t (s)")
            .y_desc(*label)
            .draw()
            .map_err(failed)?;
        // The actual positions first: the desired ones are drawn over them.
        let mut order: Vec<usize> = (0..series.len()).collect();
        order.sort_by_key(|&k| !series[k].0.starts_with("qa"));
        for k in order {
            let (name, values) = &series[k];
            let (color, width) = style(name, k);
            chart
                .draw_series(LineSeries::new(
                    t.iter().copied().zip(values.iter().copied()),
                    color.stroke_width(width),
                ))
                .map_err(failed)?
                .label(name.clone())
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(width))
                });
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .draw()
            .map_err(failed)?;
    }
    Ok(())
}

/// The range of the values, widened a little (and made non-empty) for an axis.
pub(crate) fn bounds(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        });
    if !lo.is_finite() {
        return (-1.0, 1.0);
    }
    let pad = ((hi - lo) * 0.05).max(1e-9 * lo.abs().max(1.0));
    (lo - pad, hi + pad)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_closed_loop_table_gets_its_tracking_errors_as_columns() {
        let table = Table {
            columns: ["t", "q1", "q2", "qa1", "qa2"].map(String::from).to_vec(),
            rows: vec![vec![0.0, 1.0, 2.0, 1.5, 1.0]],
        };
        let (t, names) = tracking(&table).unwrap();
        assert_eq!(names, ["e1", "e2"]);
        assert_eq!(t.rows[0][5..], [0.5, -1.0]);
        let open = Table {
            columns: ["t", "q"].map(String::from).to_vec(),
            rows: vec![vec![0.0, 1.0]],
        };
        assert!(tracking(&open).is_none());
        // A joint's desired and actual share a hue; the actual is the wide one.
        assert_eq!(style("qa2", 4).0.rgb(), Palette99::pick(1).rgb());
        assert!(style("qa2", 4).1 > style("q2", 1).1);
    }
}
