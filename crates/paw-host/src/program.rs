//! Opening a G-code program to be read a line at a time (a file, or standard input within
//! paw's size limit), and its warnings grouped by kind for a person to read.

use std::path::Path;

use std::io::BufRead;

use paw_gcode::{LineReader, Program};

/// Why a program could not be opened.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ProgramError {
    /// The file could not be opened.
    #[error("{name}: {source}")]
    Read {
        /// The file's name in messages.
        name: String,
        /// What the system said.
        source: std::io::Error,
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

/// A program's lines, as paw reads them.
pub type Lines = LineReader<Box<dyn BufRead + Send>>;

/// Opens `file` (`-`: standard input) to be read a line at a time: a regular file with no
/// limit on its size, anything else within [`paw_gcode::MAX_FILE_BYTES`]. Returns its lines and its size
/// when known.
pub fn open(file: &Path) -> Result<(Lines, Option<u64>), ProgramError> {
    let n = name(file);
    if is_stdin(file) {
        let r: Box<dyn BufRead + Send> = Box::new(std::io::BufReader::new(std::io::stdin()));
        return Ok((LineReader::stream(&n, r), None));
    }
    let failed = |source| ProgramError::Read {
        name: n.clone(),
        source,
    };
    let f = std::fs::File::open(file).map_err(failed)?;
    let meta = f.metadata().map_err(failed)?;
    if meta.is_file() {
        // Read ahead on a thread of its own: the planning thread only plans.
        let r: Box<dyn BufRead + Send> = Box::new(crate::read_ahead::ReadAhead::new(f));
        Ok((LineReader::file(&n, r), Some(meta.len())))
    } else {
        let r: Box<dyn BufRead + Send> = Box::new(std::io::BufReader::with_capacity(1 << 16, f));
        Ok((LineReader::stream(&n, r), None))
    }
}

/// One kind of warning: its message, where it first occurs, and how often.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Grouped {
    /// The message.
    pub msg: String,
    /// Line and column of its first occurrence.
    pub at: (usize, usize),
    /// How many times it occurs.
    pub count: usize,
}

/// The kinds of warning told apart; more are counted together.
pub const WARNING_KINDS: usize = 64;

/// A program's warnings as they come, each kind once in the order they first occur (a slicer
/// file's 700 skipped temperatures are one entry, counted 700), at most [`WARNING_KINDS`].
#[derive(Debug, Clone, Default)]
pub struct Warnings {
    /// The kinds, in order.
    pub kinds: Vec<Grouped>,
    /// Warnings of kinds beyond the first [`WARNING_KINDS`].
    pub others: usize,
    /// Every warning.
    pub total: usize,
}

impl Warnings {
    /// Counts one.
    pub fn add(&mut self, w: &paw_gcode::Warning) {
        self.total += 1;
        let full = self.kinds.len() >= WARNING_KINDS;
        match self.kinds.iter_mut().find(|s| s.msg == w.msg) {
            Some(s) => s.count += 1,
            None if !full => self.kinds.push(Grouped {
                msg: w.msg.clone(),
                at: (w.line, w.col),
                count: 1,
            }),
            None => self.others += 1,
        }
    }
}

/// The program's warnings, grouped (see [`Warnings`]).
pub fn grouped_warnings(prog: &Program) -> Vec<Grouped> {
    let mut w = Warnings::default();
    for x in &prog.warnings {
        w.add(x);
    }
    w.kinds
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
        let e = open(Path::new("/nonexistent/x.gcode"))
            .err()
            .expect("an error");
        assert!(e.to_string().starts_with("/nonexistent/x.gcode: "), "{e}");
    }
}
