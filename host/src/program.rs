//! Reading a G-code program for `paw send` and `paw check`: from a file or standard input,
//! parsed from where the board stands (and after the probes already run), errors and grouped
//! warnings printed.

use std::path::Path;

use anyhow::{anyhow, Result};
use paw_gcode::{parse_bytes_probed, MachineConfig, Program, MAX_FILE_BYTES};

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
    let bytes = read_program(file)?;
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

/// Whether `file` is `-`: the program comes on standard input.
pub fn is_stdin(file: &Path) -> bool {
    file.as_os_str() == "-"
}

/// The file's name in messages (`<stdin>` for `-`).
pub fn name(file: &Path) -> String {
    if is_stdin(file) {
        "<stdin>".into()
    } else {
        file.display().to_string()
    }
}

/// The program's bytes: the file's (at most [`MAX_FILE_BYTES`]), or standard input's when the
/// file is `-` (read to its end once; a re-plan after a probe reads the same text again).
fn read_program(file: &Path) -> Result<Vec<u8>> {
    static STDIN: std::sync::OnceLock<Vec<u8>> = std::sync::OnceLock::new();
    if is_stdin(file) {
        if let Some(b) = STDIN.get() {
            return Ok(b.clone());
        }
        let mut bytes = Vec::new();
        std::io::Read::read_to_end(
            &mut std::io::Read::take(std::io::stdin(), MAX_FILE_BYTES as u64 + 1),
            &mut bytes,
        )
        .map_err(|e| UsageError(format!("<stdin>: {e}")))?;
        if bytes.len() > MAX_FILE_BYTES {
            return Err(UsageError(format!(
                "<stdin>: paw reads G-code programs of at most {MAX_FILE_BYTES} bytes (256 MiB)"
            ))
            .into());
        }
        return Ok(STDIN.get_or_init(|| bytes).clone());
    }
    let size = std::fs::metadata(file)
        .map_err(|e| UsageError(format!("{}: {e}", file.display())))?
        .len();
    if size > MAX_FILE_BYTES as u64 {
        return Err(UsageError(format!(
            "{}: {size} bytes; paw reads G-code files of at most {MAX_FILE_BYTES} bytes (256 MiB)",
            file.display()
        ))
        .into());
    }
    Ok(std::fs::read(file).map_err(|e| UsageError(format!("{}: {e}", file.display())))?)
}

/// Prints the program's warnings, each kind once: where it first occurs, and how often (a
/// slicer file's 700 skipped temperatures are one line, `×700`).
fn warnings(file: &Path, prog: &Program) {
    let mut seen: Vec<(&str, usize, usize, usize)> = Vec::new();
    for w in &prog.warnings {
        match seen.iter_mut().find(|s| s.0 == w.msg) {
            Some(s) => s.3 += 1,
            None => seen.push((&w.msg, w.line, w.col, 1)),
        }
    }
    for (msg, line, col, n) in seen {
        let times = if n > 1 {
            format!(" ×{n} (first here)")
        } else {
            String::new()
        };
        eprintln!("{}:{line}:{col}: warning: {msg}{times}", name(file));
    }
}
