//! Reading a G-code program from a file or standard input within paw's size limit, and its
//! warnings grouped by kind for a person to read.

use std::path::Path;

use paw_gcode::{Program, MAX_FILE_BYTES};

/// Why a program could not be read.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ProgramError {
    /// The file (or standard input) could not be read.
    #[error("{name}: {source}")]
    Read {
        /// The file's name in messages.
        name: String,
        /// What the system said.
        source: std::io::Error,
    },
    /// Larger than paw reads.
    #[error("{name}: {}paw reads G-code programs of at most {MAX_FILE_BYTES} bytes (256 MiB)", size.map(|s| format!("{s} bytes; ")).unwrap_or_default())]
    TooLarge {
        /// The file's name in messages.
        name: String,
        /// Its size, where known before reading (a regular file).
        size: Option<u64>,
    },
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
pub fn read(file: &Path) -> Result<Vec<u8>, ProgramError> {
    static STDIN: std::sync::OnceLock<Vec<u8>> = std::sync::OnceLock::new();
    let failed = |source| ProgramError::Read {
        name: name(file),
        source,
    };
    let too_large = |size| ProgramError::TooLarge {
        name: name(file),
        size,
    };
    if is_stdin(file) {
        if let Some(b) = STDIN.get() {
            return Ok(b.clone());
        }
        let mut bytes = Vec::new();
        std::io::Read::read_to_end(
            &mut std::io::Read::take(std::io::stdin(), MAX_FILE_BYTES as u64 + 1),
            &mut bytes,
        )
        .map_err(failed)?;
        if bytes.len() > MAX_FILE_BYTES {
            return Err(too_large(None));
        }
        return Ok(STDIN.get_or_init(|| bytes).clone());
    }
    let size = std::fs::metadata(file).map_err(failed)?.len();
    if size > MAX_FILE_BYTES as u64 {
        return Err(too_large(Some(size)));
    }
    std::fs::read(file).map_err(failed)
}

/// One kind of warning: its message, where it first occurs, and how often.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Grouped<'a> {
    /// The message.
    pub msg: &'a str,
    /// Line and column of its first occurrence.
    pub at: (usize, usize),
    /// How many times it occurs.
    pub count: usize,
}

/// The program's warnings, each kind once, in the order they first occur (a slicer file's 700
/// skipped temperatures are one entry, counted 700).
pub fn grouped_warnings(prog: &Program) -> Vec<Grouped<'_>> {
    let mut seen: Vec<Grouped<'_>> = Vec::new();
    for w in &prog.warnings {
        match seen.iter_mut().find(|s| s.msg == w.msg) {
            Some(s) => s.count += 1,
            None => seen.push(Grouped {
                msg: &w.msg,
                at: (w.line, w.col),
                count: 1,
            }),
        }
    }
    seen
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn warnings_of_one_kind_are_one_entry_at_their_first_line_with_their_count() {
        let cfg = paw_gcode::MachineConfig::default();
        let prog = paw_gcode::parse_program("t.gcode", "M104 S200\nG1 X1 F60\nM104 S210\n", &cfg);
        let g = grouped_warnings(&prog);
        assert_eq!(g.len(), 1, "{g:?}");
        assert_eq!((g[0].at.0, g[0].count), (1, 2));
    }

    #[test]
    fn a_missing_file_is_a_read_error_naming_it() {
        let e = read(Path::new("/nonexistent/x.gcode")).unwrap_err();
        assert!(e.to_string().starts_with("/nonexistent/x.gcode: "), "{e}");
    }
}
