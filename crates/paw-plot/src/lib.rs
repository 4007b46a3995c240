//! # paw-plot — paw's pictures, as PNG or SVG (plotters, with an embedded font)
//!
//! - [`profile`]: a sampled trajectory's columns against time, in stacked panels;
//! - [`job`]: a job at a glance — its XY path by kind, path speed and Z against time;
//! - [`field`]: a 2-D potential-field run — contours, obstacles, the path;
//! - [`loads`]: a simulated machine's motors beside their carriages and the extruder's melt.
//!
//! The format follows the file's extension ([`check_path`]).

use std::path::Path;
use std::sync::Once;

pub mod arm_field;
pub mod field;
pub mod job;
pub mod loads;
pub mod profile;

/// Why a picture could not be drawn.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// The file's extension names no format paw writes.
    #[error("{0} must end in .png or .svg")]
    Format(String),
    /// A table lacks a column the picture needs.
    #[error("the table has no `{0}` column")]
    NoColumn(&'static str),
    /// Drawing or writing failed.
    #[error("{0}")]
    Draw(String),
}

/// The result of drawing.
pub type Result<T, E = PlotError> = std::result::Result<T, E>;

fn failed(e: impl std::fmt::Display) -> PlotError {
    PlotError::Draw(e.to_string())
}

/// Checks that `path` ends in `.png` or `.svg`, the formats paw draws.
pub fn check_path(path: &Path) -> Result<()> {
    match path.extension().and_then(|e| e.to_str()) {
        Some("png" | "svg") => Ok(()),
        _ => Err(PlotError::Format(path.display().to_string())),
    }
}

/// Registers the embedded DejaVu Sans as plotters' "sans-serif" (no system fonts needed).
fn register_font() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        // The embedded font is valid TrueType; a failure would only lose the labels.
        let _ = plotters::style::register_font(
            "sans-serif",
            plotters::style::FontStyle::Normal,
            dejavu::sans::regular(),
        );
    });
}
