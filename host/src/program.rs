//! Loading a G-code program for `paw send` and `paw check` (read by [`paw_host::program`]):
//! parsed from where the board stands (and after the probes already run), errors and grouped
//! warnings printed.

use std::path::Path;

use anyhow::{anyhow, Result};
use paw_gcode::{parse_bytes_probed, MachineConfig, Program};
use paw_host::program::{grouped_warnings, read};
pub use paw_host::program::{is_stdin, name};

use crate::UsageError;

/// Reads, parses and reports a file; errors (all of them) make it unusable unless `lenient`.
pub fn load(file: &Path, cfg: &MachineConfig, lenient: bool) -> Result<Program> {
    load_from(file, cfg, lenient, [0.0; 4], true)
}

/// Where a program starts: the board's position, and where it stood after each probing move
/// of the file already run (machine mm).
pub type Start<'a> = ([f64; 4], &'a [[f64; 4]]);

/// [`load`] for a machine standing at `start` (mm); `warn` prints the warnings (a second
/// parse of the same file does not repeat them).
pub fn load_from(
    file: &Path,
    cfg: &MachineConfig,
    lenient: bool,
    start: [f64; 4],
    warn: bool,
) -> Result<Program> {
    load_probed(file, cfg, lenient, (start, &[]), warn)
}

/// [`load_from`] after probing moves ran (see [`Start`]).
pub fn load_probed(
    file: &Path,
    cfg: &MachineConfig,
    lenient: bool,
    (start, probes): Start<'_>,
    warn: bool,
) -> Result<Program> {
    let bytes = read(file).map_err(|e| UsageError::new(e.to_string()))?;
    let prog = parse_bytes_probed(&name(file), &bytes, cfg, start, probes);
    if warn {
        warnings(file, &prog);
    }
    for e in &prog.errors {
        if lenient {
            eprintln!("{e} (line skipped: --lenient)");
        } else {
            eprintln!("{e}");
        }
    }
    if !prog.errors.is_empty() && !lenient {
        return Err(anyhow!(
            "{} error(s) in {}: nothing sent",
            prog.errors.len(),
            name(file)
        ));
    }
    Ok(prog)
}

/// Prints the program's warnings, each kind once: where it first occurs, and how often.
fn warnings(file: &Path, prog: &Program) {
    for g in grouped_warnings(prog) {
        let times = if g.count > 1 {
            format!(" ×{} (first here)", g.count)
        } else {
            String::new()
        };
        let (line, col) = g.at;
        eprintln!("{}:{line}:{col}: warning: {}{times}", name(file), g.msg);
    }
}
