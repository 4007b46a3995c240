//! Drawing a 2-D potential-field run (`paw plan field --plot`).

use std::path::Path;

use paw_arm::field::FieldRun;
use plotters::prelude::*;

use crate::{failed, Result};

/// Draws a 2-D run: potential contours (as shaded cells), obstacles, path.
pub fn plot(run: &FieldRun<2>, title: &str, path: &Path) -> Result<()> {
    crate::register_font();
    let pts = run.path.iter().chain(std::iter::once(&run.field.goal));
    let (mut x0, mut x1, mut y0, mut y1) = (
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    );
    for p in pts {
        x0 = x0.min(p[0]);
        x1 = x1.max(p[0]);
        y0 = y0.min(p[1]);
        y1 = y1.max(p[1]);
    }
    for o in &run.field.obstacles {
        x0 = x0.min(o.center[0] - o.radius);
        x1 = x1.max(o.center[0] + o.radius);
        y0 = y0.min(o.center[1] - o.radius);
        y1 = y1.max(o.center[1] + o.radius);
    }
    let pad = 0.1 * (x1 - x0).max(y1 - y0).max(1.0);
    let (x0, x1, y0, y1) = (x0 - pad, x1 + pad, y0 - pad, y1 + pad);
    macro_rules! body {
        ($root:expr) => {{
            let root = $root;
            root.fill(&WHITE).map_err(failed)?;
            let mut chart = ChartBuilder::on(&root)
                .caption(title, ("sans-serif", 22))
                .margin(15)
                .x_label_area_size(35)
                .y_label_area_size(45)
                .build_cartesian_2d(x0..x1, y0..y1)
                .map_err(failed)?;
            chart
                .configure_mesh()
                .x_desc("x")
                .y_desc("y")
                .draw()
                .map_err(failed)?;
            // The potential as shaded cells (log scale), a contour map in colour bands.
            let n = 120;
            let (dx, dy) = ((x1 - x0) / n as f64, (y1 - y0) / n as f64);
            let mut cells = Vec::new();
            for i in 0..n {
                for j in 0..n {
                    let (x, y) = (x0 + (i as f64 + 0.5) * dx, y0 + (j as f64 + 0.5) * dy);
                    cells.push((x, y, run.field.potential(&[x, y]).max(1e-9).ln()));
                }
            }
            let (lo, hi) = cells
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), c| {
                    (a.min(c.2), b.max(c.2))
                });
            chart
                .draw_series(cells.iter().map(|&(x, y, u)| {
                    let band = (((u - lo) / (hi - lo).max(1e-9)) * 12.0).floor() / 12.0;
                    let c = (255.0 - band * 140.0) as u8;
                    Rectangle::new(
                        [(x - dx / 2.0, y - dy / 2.0), (x + dx / 2.0, y + dy / 2.0)],
                        RGBColor(c, c, 255).filled(),
                    )
                }))
                .map_err(failed)?;
            chart
                .draw_series(run.field.obstacles.iter().map(|o| {
                    let pts: Vec<(f64, f64)> = (0..=64)
                        .map(|k| {
                            let a = k as f64 / 64.0 * std::f64::consts::TAU;
                            (
                                o.center[0] + o.radius * a.cos(),
                                o.center[1] + o.radius * a.sin(),
                            )
                        })
                        .collect();
                    Polygon::new(pts, RGBColor(90, 90, 90).filled())
                }))
                .map_err(failed)?;
            chart
                .draw_series(LineSeries::new(
                    run.path.iter().map(|p| (p[0], p[1])),
                    RED.stroke_width(2),
                ))
                .map_err(failed)?;
            chart
                .draw_series(std::iter::once(Circle::new(
                    (run.field.goal[0], run.field.goal[1]),
                    6,
                    GREEN.filled(),
                )))
                .map_err(failed)?;
            root.present().map_err(failed)?;
        }};
    }
    if path.extension().and_then(|e| e.to_str()) == Some("svg") {
        body!(SVGBackend::new(path, (800, 800)).into_drawing_area());
    } else {
        body!(BitMapBackend::new(path, (800, 800)).into_drawing_area());
    }
    Ok(())
}
