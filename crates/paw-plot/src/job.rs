//! A job at a glance (`paw send --plot`) — the XY path with rapids, cuts and extrusion in their
//! own colours, and against time the path speed and Z, with dwells, pauses, cycles and where the
//! job was stopped marked.

use std::path::Path;

use paw_gcode::timeline::{Kind, Timeline};
use plotters::coord::Shift;
use plotters::prelude::*;

use crate::profile::bounds;
use crate::{failed, register_font, Result};

/// A path kind's colour.
fn color(kind: Kind) -> RGBColor {
    match kind {
        Kind::Rapid => RGBColor(170, 170, 170),
        Kind::Cut => BLUE,
        Kind::Extrude => RGBColor(230, 120, 0),
    }
}

/// The plot area's height in pixels, about (the picture's less its title, margins and labels).
const PLOT_PX: f64 = 600.0;

/// The XY chart's ranges for a path within `xs` × `ys` and a legend of `labels` lines: equal
/// scales on both axes (circles look round), and a band above the path as tall as the legend,
/// where it sits (upper right) without covering any of the path.
fn xy_ranges(
    (x0, x1): (f64, f64),
    (y0, y1): (f64, f64),
    labels: usize,
) -> (std::ops::Range<f64>, std::ops::Range<f64>) {
    let span = (x1 - x0).max(y1 - y0);
    let band = ((labels as f64 * 22.0 + 24.0) / PLOT_PX).min(0.5);
    let whole = span / (1.0 - band);
    let (cx, cy) = ((x0 + x1) / 2.0, (y0 + y1) / 2.0);
    let bottom = cy - span / 2.0;
    (cx - whole / 2.0..cx + whole / 2.0, bottom..bottom + whole)
}

/// Draws a job laid out over its planned time (`paw_gcode::timeline`, "stopped here" marked
/// where it was stopped) to `path` (.png or .svg).
pub fn plot(pic: &Timeline, title: &str, path: &Path) -> Result<()> {
    register_font();
    let size = (1500, 700);
    if path.extension().and_then(|e| e.to_str()) == Some("svg") {
        let root = SVGBackend::new(path, size).into_drawing_area();
        draw(&root, title, pic)?;
        root.present().map_err(failed)?;
    } else {
        let root = BitMapBackend::new(path, size).into_drawing_area();
        draw(&root, title, pic)?;
        root.present().map_err(failed)?;
    }
    Ok(())
}

fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
    pic: &Timeline,
) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let e = |e: DrawingAreaErrorKind<DB::ErrorType>| failed(e);
    root.fill(&WHITE).map_err(e)?;
    let root = root.titled(title, ("sans-serif", 22)).map_err(e)?;
    let (left, right) = root.split_horizontally(680);
    let pts = || pic.paths.iter().flat_map(|p| p.1.iter());
    let (x0, x1) = bounds(pts().map(|p| p.0));
    let (y0, y1) = bounds(pts().map(|p| p.1));
    let kinds = pic.paths.iter().fold(Vec::new(), |mut v, p| {
        if !v.contains(&p.0) {
            v.push(p.0);
        }
        v
    });
    let (xr, yr) = xy_ranges((x0, x1), (y0, y1), kinds.len());
    let mut xy = ChartBuilder::on(&left)
        .margin(15)
        .x_label_area_size(35)
        .y_label_area_size(50)
        .build_cartesian_2d(xr, yr)
        .map_err(e)?;
    xy.configure_mesh()
        .x_desc("X (mm)")
        .y_desc("Y (mm)")
        .draw()
        .map_err(e)?;
    let mut labelled = Vec::new();
    for (kind, pts) in &pic.paths {
        let c = color(*kind);
        let width = if *kind == Kind::Rapid { 1 } else { 2 };
        let series = xy
            .draw_series(LineSeries::new(pts.iter().copied(), c.stroke_width(width)))
            .map_err(e)?;
        if !labelled.contains(kind) {
            labelled.push(*kind);
            series.label(kind.label()).legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2))
            });
        }
    }
    xy.configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()
        .map_err(e)?;
    let (top, bottom) = right.split_vertically(400);
    let (t0, t1) = bounds(
        pic.speed
            .iter()
            .chain(&pic.z)
            .map(|p| p.0)
            .chain(pic.marks.iter().map(|m| m.0)),
    );
    for (area, series, desc, colour) in [
        (&top, &pic.speed, "path speed (mm/s)", RED),
        (&bottom, &pic.z, "Z (mm)", GREEN),
    ] {
        let (v0, v1) = bounds(series.iter().map(|p| p.1).chain([0.0]));
        let mut chart = ChartBuilder::on(area)
            .margin(15)
            .x_label_area_size(35)
            .y_label_area_size(55)
            .build_cartesian_2d(t0..t1, v0..v1)
            .map_err(e)?;
        chart
            .configure_mesh()
            .x_desc("t (s)")
            .y_desc(desc)
            .draw()
            .map_err(e)?;
        chart
            .draw_series(LineSeries::new(
                series.iter().copied(),
                colour.stroke_width(2),
            ))
            .map_err(e)?;
        for (t, what) in &pic.marks {
            let c = if what.starts_with("stopped") {
                RED
            } else {
                BLACK
            };
            chart
                .draw_series(LineSeries::new(
                    [(*t, v0), (*t, v1)],
                    c.mix(0.6).stroke_width(1),
                ))
                .map_err(e)?;
            chart
                .draw_series([Text::new(
                    what.clone(),
                    (*t, v1),
                    ("sans-serif", 13).into_font().color(&c),
                )])
                .map_err(e)?;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_legend_band_lies_above_the_whole_path_at_equal_scales() {
        // A wide path and a tall one, with three kinds in the legend.
        for (xs, ys) in [((0.0, 200.0), (0.0, 50.0)), ((0.0, 10.0), (-40.0, 40.0))] {
            let (xr, yr) = xy_ranges(xs, ys, 3);
            assert!(
                (xr.end - xr.start - (yr.end - yr.start)).abs() < 1e-9,
                "equal scales"
            );
            let legend_px = 3.0 * 22.0 + 24.0;
            let legend_bottom = yr.end - (yr.end - yr.start) * legend_px / PLOT_PX;
            assert!(
                ys.1 <= legend_bottom + 1e-9,
                "{ys:?} reaches into the legend"
            );
            assert!(xr.start <= xs.0 && xs.1 <= xr.end && yr.start <= ys.0);
        }
    }
}
