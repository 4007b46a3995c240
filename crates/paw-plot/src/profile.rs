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
    panels(table, title, path, &columns)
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
        for (k, (name, values)) in series.iter().enumerate() {
            let color = Palette99::pick(k).to_rgba();
            chart
                .draw_series(LineSeries::new(
                    t.iter().copied().zip(values.iter().copied()),
                    color.stroke_width(2),
                ))
                .map_err(failed)?
                .label(name.clone())
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], color));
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
