//! The library behind the `paw` command-line tool.
//!
//! - [`plan`]: `paw plan` — build profiles from arguments or files, tabulate, plot.
//! - [`table`]: sampled columns as CSV or JSON.
//! - [`plot`]: q, q̇, q̈ against time as PNG or SVG (plotters).
//! - [`sim`]: the simulated board; [`client`]: the host end of the link; [`serial`]: ports.

pub mod arm;
pub mod arm_cli;
pub mod bootloader;
pub mod client;
pub mod config;
pub mod field;
pub mod flash;
pub mod gcode;
pub mod job;
pub mod jog;
pub mod lookahead;
pub mod plan;
pub mod plot;
pub mod qemu;
pub mod send;
pub mod serial;
pub mod serve;
pub mod sim;
pub mod table;

/// A mistake in what the user asked for: the CLI prints it and exits with status 2.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct UsageError(pub String);

/// Ends the CLI with a particular exit status and message (e.g. 3 for a field stuck in a local
/// minimum).
#[derive(Debug, thiserror::Error)]
#[error("{1}")]
pub struct ExitWith(pub u8, pub String);

impl UsageError {
    /// An error about one argument, e.g. `--velocity: must be greater than zero`.
    pub fn arg(arg: &str, why: impl std::fmt::Display) -> Self {
        Self(format!("{arg}: {why}"))
    }
}
