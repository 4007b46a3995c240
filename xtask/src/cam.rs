//! Big generated CAM programs, for `cargo xtask bigfile` (what `paw check` and `paw send` cost
//! on them) and the tests of programs of any size.
//!
//! The pattern is what a 3-D surfacing post writes: a raster of short `G1` moves over a wavy
//! surface (Z follows it), a pair of `G2`/`G3` arcs turning round at the end of each row, the
//! same pass again one layer down. It repeats until the file has the size asked for.

use std::fmt::Write as _;
use std::io::Write as _;
use std::path::Path;

/// Rows per pass, and moves per row.
const ROWS: usize = 40;
const PER_ROW: usize = 1100;

/// One pass of the pattern: `ROWS × PER_ROW` short moves and two arcs per row. `depth`
/// lowers it.
pub fn pass(depth: f64) -> String {
    let mut s = String::with_capacity(ROWS * PER_ROW * 32);
    s.push_str("G21 G90 G17 G94\nM3 S12000\nG0 Z5\nG0 X0 Y0\nG1 Z-0.5 F600\n");
    for row in 0..ROWS {
        let y = row as f64 * 2.0;
        let forward = row % 2 == 0;
        for i in 0..PER_ROW {
            let k = if forward { i } else { PER_ROW - 1 - i };
            let x = k as f64 * 0.1;
            let z = -depth - 0.5 + 0.3 * (x * 0.05).sin() * (y * 0.07).cos();
            let _ = writeln!(s, "G1 X{x:.3} Y{y:.3} Z{z:.4} F2400");
        }
        // Turn round to the next row on two half-circles of radius 0.5.
        let x = if forward {
            (PER_ROW - 1) as f64 * 0.1
        } else {
            0.0
        };
        let g = if forward { 2 } else { 3 };
        let _ = writeln!(s, "G{g} X{x:.3} Y{:.3} I0 J0.5 F1800", y + 1.0);
        let _ = writeln!(s, "G{g} X{x:.3} Y{:.3} I0 J0.5", y + 2.0);
    }
    s.push_str("G0 Z5\nM5\n");
    s
}

/// Writes `bytes` (at least) of the pattern to `path`: passes one after another, each a layer
/// lower, then `last` (lines of the caller's, e.g. one with an error), then `M30`.
pub fn write(path: &Path, bytes: u64, last: &str) -> std::io::Result<u64> {
    let mut out = std::io::BufWriter::new(std::fs::File::create(path)?);
    let mut written = 0u64;
    let mut layer = 0usize;
    while written < bytes {
        let p = pass((layer % 20) as f64 * 0.05);
        out.write_all(p.as_bytes())?;
        written += p.len() as u64;
        layer += 1;
    }
    out.write_all(last.as_bytes())?;
    out.write_all(b"M30\n")?;
    out.flush()?;
    // On disk before anything reads it: a measurement is not to share the disk with writeback.
    out.get_ref().sync_all()?;
    Ok(written + last.len() as u64 + 4)
}

/// What one run of `paw` measured.
#[derive(Debug, Clone, Default)]
pub struct Run {
    /// Wall time, s.
    pub seconds: f64,
    /// Peak resident set of the process, bytes.
    pub peak_rss: u64,
}
