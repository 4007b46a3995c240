//! What the `paw plan` commands share: the output format, and reading an input file.

use std::io::Write;
use std::path::Path;

use clap::ValueEnum;

use crate::UsageError;

/// How `paw plan` prints its table.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Format {
    /// Comma-separated values with a header line.
    Csv,
    /// One JSON object, one array per column.
    Json,
}

/// Reads a file, naming it in the error.
pub fn read(path: &Path) -> Result<String, UsageError> {
    std::fs::read_to_string(path).map_err(|e| UsageError::new(format!("{}: {e}", path.display())))
}

/// Writes `text` to standard output. A reader that went away (`paw plan … | head`) ends the
/// output quietly: what it did not read is not an error.
pub fn emit(text: &str) -> std::io::Result<()> {
    let mut out = std::io::stdout().lock();
    match out.write_all(text.as_bytes()).and_then(|()| out.flush()) {
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Ok(()),
        other => other,
    }
}

/// Checks a `--plot` file's name before anything runs (paw draws .png and .svg).
pub fn check_plot_path(path: &std::path::Path) -> Result<(), crate::UsageError> {
    paw_plot::check_path(path).map_err(|e| crate::UsageError::arg("--plot", e))?;
    // Before anything is computed: a folder that does not exist fails now, in words.
    paw_host::report::check_writable(path).map_err(|e| crate::UsageError::arg("--plot", e))
}
