//! An arm steered by a potential field in its joint space (`paw plan field --arm … --plot`),
//! drawn where it moves: the obstacles, the tool's path, the path a plain joint-space move
//! would have taken, and the arm itself at poses along the way.

use std::path::Path;

use paw_arm::table::Table;
use paw_plan::kin::field::Obstacle;
use paw_plan::kin::planar::PlanarArm;
use plotters::coord::Shift;
use plotters::prelude::*;

use crate::profile::bounds;
use crate::{failed, PlotError, Result};

/// The arms drawn along the way.
const POSES: usize = 7;

/// Draws `table` (joint angles q1…q3 in degrees against t) of `arm` among `obstacles`, beside
/// the straight joint-space move from its first row to its last, to `path` (.png or .svg).
pub fn plot(
    arm: &PlanarArm<3>,
    table: &Table,
    obstacles: &[Obstacle<2>],
    title: &str,
    path: &Path,
) -> Result<()> {
    crate::register_font();
    let size = (900, 900);
    if path.extension().and_then(|e| e.to_str()) == Some("svg") {
        let root = SVGBackend::new(path, size).into_drawing_area();
        draw(&root, arm, table, obstacles, title)?;
        root.present().map_err(failed)?;
    } else {
        let root = BitMapBackend::new(path, size).into_drawing_area();
        draw(&root, arm, table, obstacles, title)?;
        root.present().map_err(failed)?;
    }
    Ok(())
}

/// The joint angles (radians) of every row.
fn joints(table: &Table) -> Result<Vec<[f64; 3]>> {
    let cols: Vec<Vec<f64>> = ["q1", "q2", "q3"]
        .iter()
        .map(|c| table.column(c).ok_or(PlotError::NoColumn(c)))
        .collect::<Result<_>>()?;
    Ok((0..cols[0].len())
        .map(|i| [cols[0][i], cols[1][i], cols[2][i]].map(f64::to_radians))
        .collect())
}

fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    arm: &PlanarArm<3>,
    table: &Table,
    obstacles: &[Obstacle<2>],
    title: &str,
) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let e = |e: DrawingAreaErrorKind<DB::ErrorType>| failed(e);
    let q = joints(table)?;
    let (Some(first), Some(last)) = (q.first().copied(), q.last().copied()) else {
        return Err(PlotError::NoColumn("q1"));
    };
    let tool = |q: &[f64; 3]| arm.link_ends(q)[2];
    let plain: Vec<[f64; 3]> = (0..=100)
        .map(|k| {
            let s = k as f64 / 100.0;
            core::array::from_fn(|j| first[j] + (last[j] - first[j]) * s)
        })
        .collect();
    // Everything drawn, the base included, at equal scales.
    let pts: Vec<[f64; 2]> = q
        .iter()
        .chain(&plain)
        .flat_map(|q| arm.link_ends(q))
        .chain([[0.0, 0.0]])
        .chain(obstacles.iter().flat_map(|o| {
            [
                [o.center[0] - o.radius, o.center[1] - o.radius],
                [o.center[0] + o.radius, o.center[1] + o.radius],
            ]
        }))
        .collect();
    let (x0, x1) = bounds(pts.iter().map(|p| p[0]));
    let (y0, y1) = bounds(pts.iter().map(|p| p[1]));
    let span = (x1 - x0).max(y1 - y0);
    let (cx, cy) = ((x0 + x1) / 2.0, (y0 + y1) / 2.0);
    root.fill(&WHITE).map_err(e)?;
    let mut chart = ChartBuilder::on(root)
        .caption(title, ("sans-serif", 22))
        .margin(15)
        .x_label_area_size(35)
        .y_label_area_size(50)
        .build_cartesian_2d(
            cx - span / 2.0..cx + span / 2.0,
            cy - span / 2.0..cy + span / 2.0,
        )
        .map_err(e)?;
    chart
        .configure_mesh()
        .x_desc("x (mm)")
        .y_desc("y (mm)")
        .draw()
        .map_err(e)?;
    chart
        .draw_series(obstacles.iter().map(|o| {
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
        .map_err(e)?
        .label("obstacle")
        .legend(|(x, y)| {
            Rectangle::new([(x, y - 5), (x + 20, y + 5)], RGBColor(90, 90, 90).filled())
        });
    // The arm at poses along the way, pale, each from the base through its link ends.
    let arm_colour = RGBColor(60, 120, 200).mix(0.45);
    for i in 0..POSES {
        let k = i * (q.len() - 1) / (POSES - 1).max(1);
        let ends = arm.link_ends(&q[k]);
        let line: Vec<(f64, f64)> = std::iter::once((0.0, 0.0))
            .chain(ends.iter().map(|p| (p[0], p[1])))
            .collect();
        let s = chart
            .draw_series(LineSeries::new(line, arm_colour.stroke_width(4)))
            .map_err(e)?;
        if i == 0 {
            s.label("the arm along the way").legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], arm_colour.stroke_width(4))
            });
        }
    }
    // Where the plain move comes closest to (or into) an obstacle: that pose, in orange.
    let worst = plain
        .iter()
        .min_by(|a, b| {
            let c = |q: &[f64; 3]| {
                paw_arm::field_arm::clearance(arm, &q.map(f64::to_degrees), obstacles)
            };
            c(a).total_cmp(&c(b))
        })
        .copied()
        .unwrap_or(first);
    let orange = RGBColor(200, 120, 0);
    let line: Vec<(f64, f64)> = std::iter::once((0.0, 0.0))
        .chain(arm.link_ends(&worst).iter().map(|p| (p[0], p[1])))
        .collect();
    chart
        .draw_series(LineSeries::new(line, orange.stroke_width(2)))
        .map_err(e)?
        .label("plain move, nearest the obstacle")
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], orange.stroke_width(2)));
    for (pts, colour, width, label) in [
        (
            &plain,
            RGBColor(200, 120, 0),
            1,
            "tool, plain joint-space move",
        ),
        (&q, RED, 3, "tool, steered by the field"),
    ] {
        chart
            .draw_series(LineSeries::new(
                pts.iter().map(|q| (tool(q)[0], tool(q)[1])),
                colour.stroke_width(width),
            ))
            .map_err(e)?
            .label(label)
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2))
            });
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::LowerLeft)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()
        .map_err(e)?;
    Ok(())
}
