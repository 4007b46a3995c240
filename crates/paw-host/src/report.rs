//! The summary of one streamed job — what `paw send` prints and `--report` writes as JSON —
//! built from the board's final status, the link's counters and the session's own records.

use paw_proto::msg::Status;
use paw_proto::transport::Transport;
use serde::Serialize;

use crate::{to_mm, Client, Done};

/// The summary `paw send` prints and `--report` writes.
#[derive(Debug, Clone, Serialize)]
pub struct Report {
    /// Moves in the job.
    pub moves: usize,
    /// Moves the board finished (fewer than `moves` when the job stopped early).
    pub moves_finished: usize,
    /// Final machine position, mm.
    pub final_position_mm: Axes<f64>,
    /// Final position in steps.
    pub final_position_steps: Axes<i32>,
    /// The board's step-trace checksum.
    pub trace_checksum: u32,
    /// Planned duration of motion and dwells, s.
    pub planned_duration_s: f64,
    /// Wall time of the stream, s.
    pub elapsed_s: f64,
    /// Moves handed to the link per second, from the first to the last (what the line and
    /// the board's queue let through); absent for fewer than two moves.
    pub send_rate_moves_per_s: Option<f64>,
    /// Frames retransmitted by the host.
    pub retransmits: u64,
    /// Frames the host received with a bad CRC.
    pub crc_errors: u64,
    /// Other framing errors the host saw.
    pub frame_errors: u64,
    /// Commands the board refused: "command N: Code".
    pub errors: Vec<String>,
    /// Where the board stood when the job started, mm (the job was planned from there).
    pub start_position_mm: Axes<f64>,
    /// Starved stops during the job: moves the board had to end at standstill because the
    /// next one had not arrived in time (decelerated at the axis limits, never a dead stop).
    pub starved: u32,
    /// Whether the stream was stopped early (Ctrl-C or M112).
    pub interrupted: bool,
    /// The last probing move's contact (where the probe changed), mm; absent when the job
    /// probed nothing or the probe never changed.
    pub probe_mm: Option<Axes<f64>>,
    /// The check of the whole file before anything was sent: how long it took, s (absent for
    /// a program read once, checked as it streams).
    pub check_s: Option<f64>,
    /// Lines the check went through per second.
    pub check_lines_per_s: Option<f64>,
    /// From the end of the check to the first move handed to the link, s.
    pub first_move_s: Option<f64>,
    /// The most memory the process held (its peak resident set, bytes), where the system says.
    pub peak_rss_bytes: Option<u64>,
    /// The work offsets the program left in force (none for a program read once).
    pub work_offsets: Option<WorkOffsets>,
}

/// The work offsets at a job's end: the work position is the machine's less `total_mm`.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct WorkOffsets {
    /// The active coordinate system (`G54` …).
    pub system: String,
    /// Machine = work + this (the system, G92 and the tool length): Grbl's `WCO`.
    pub total_mm: Axes<f64>,
    /// The G92 offset.
    pub g92_mm: Axes<f64>,
    /// The tool length offset (G43.1), mm.
    pub tool_length_mm: f64,
    /// Every system's origin, machine mm (X, Y, Z), by name.
    pub systems_mm: std::collections::BTreeMap<String, [f64; 3]>,
}

impl WorkOffsets {
    /// Of an interpreter's offsets.
    pub fn of(o: &paw_gcode::wcs::Offsets) -> Self {
        let axes = |v: [f64; 4]| Axes {
            x: v[0],
            y: v[1],
            z: v[2],
            e: v[3],
        };
        Self {
            system: o.active_name().into(),
            total_mm: axes(o.total()),
            g92_mm: axes(o.g92),
            tool_length_mm: o.tool_length,
            systems_mm: paw_gcode::wcs::SYSTEMS
                .iter()
                .map(|n| n.to_string())
                .zip(o.stored.systems)
                .collect(),
        }
    }
}

/// The process' peak resident set so far, bytes (Linux: `VmHWM` of /proc/self/status).
pub fn peak_rss_bytes() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let kb = status.lines().find_map(|l| l.strip_prefix("VmHWM:"))?;
    kb.trim()
        .strip_suffix("kB")?
        .trim()
        .parse::<u64>()
        .ok()
        .map(|k| k * 1024)
}

/// One value per axis, named.
#[derive(Debug, Clone, Copy, Serialize, PartialEq)]
pub struct Axes<T> {
    /// X.
    pub x: T,
    /// Y.
    pub y: T,
    /// Z.
    pub z: T,
    /// E.
    pub e: T,
}

impl<T: Copy> Axes<T> {
    /// The four values, X, Y, Z, E.
    pub fn of(v: [T; 4]) -> Self {
        Self {
            x: v[0],
            y: v[1],
            z: v[2],
            e: v[3],
        }
    }
}

/// What the stream itself measured, beside the board's status.
#[derive(Debug, Clone, Copy)]
pub struct Streamed {
    /// What the board finished (moves, planned time).
    pub done: Done,
    /// Wall time of the stream, s.
    pub elapsed_s: f64,
    /// Moves handed to the link per second, when measured.
    pub send_rate_moves_per_s: Option<f64>,
    /// Whether it was stopped early.
    pub interrupted: bool,
    /// Moves in the job, and its planned time, s.
    pub planned: (usize, f64),
    /// The check before the send: its time, s, and lines per second.
    pub check: Option<(f64, f64)>,
    /// From the end of the check to the first move sent, s.
    pub first_move_s: Option<f64>,
}

impl Report {
    /// The report of a job streamed through `client`: the board stood at `before` when it
    /// started (the job planned from there) and reports `after` at the end.
    pub fn new<T: Transport>(
        client: &Client<T>,
        (before, after): (&Status, &Status),
        streamed: Streamed,
    ) -> Self {
        let stats = client.link_stats();
        Self {
            moves: streamed.planned.0,
            moves_finished: streamed.done.moves,
            final_position_mm: Axes::of(to_mm(after.position)),
            final_position_steps: Axes::of(after.steps),
            trace_checksum: after.trace_checksum,
            planned_duration_s: streamed.planned.1,
            elapsed_s: streamed.elapsed_s,
            send_rate_moves_per_s: streamed.send_rate_moves_per_s,
            retransmits: stats.retransmits,
            crc_errors: stats.crc_errors,
            frame_errors: stats.frame_errors,
            errors: client.refusals(),
            interrupted: streamed.interrupted,
            start_position_mm: Axes::of(to_mm(before.position)),
            starved: after.starved.wrapping_sub(before.starved),
            probe_mm: client
                .probed
                .filter(|p| p.1.contact)
                .map(|p| Axes::of(to_mm(p.1.position))),
            check_s: streamed.check.map(|c| c.0),
            check_lines_per_s: streamed.check.map(|c| c.1),
            first_move_s: streamed.first_move_s,
            peak_rss_bytes: peak_rss_bytes(),
            work_offsets: None,
        }
    }
}

/// A file that could not be written when the run is done, and why.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{}: {why}", .path.display())]
pub struct NotWritable {
    /// The file.
    pub path: std::path::PathBuf,
    /// What stands in the way.
    pub why: String,
}

/// Whether a file can be written later (a report or a plot at the end of a run), checked
/// before anything runs: an existing file opens for appending, a new one's folder is writable.
/// Nothing is created now.
pub fn check_writable(path: &std::path::Path) -> Result<(), NotWritable> {
    let bad = |why: String| NotWritable {
        path: path.to_path_buf(),
        why,
    };
    if path.exists() {
        return std::fs::OpenOptions::new()
            .append(true)
            .open(path)
            .map(|_| ())
            .map_err(|e| bad(e.to_string()));
    }
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => std::path::Path::new("."),
    };
    match std::fs::metadata(dir) {
        Ok(m) if m.is_dir() && !m.permissions().readonly() => Ok(()),
        Ok(_) => Err(bad(format!("{} is not a writable folder", dir.display()))),
        Err(e) => Err(bad(format!("{}: {e}", dir.display()))),
    }
}

#[cfg(test)]
mod writable_tests {
    use super::*;

    #[test]
    fn a_file_in_a_missing_folder_is_not_writable_and_the_reason_names_the_folder() {
        let dir = std::env::temp_dir().join(format!("paw-writable-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        assert_eq!(check_writable(&dir.join("r.json")), Ok(()));
        let e = check_writable(&dir.join("no/such/r.json")).unwrap_err();
        assert!(e.why.contains("no/such"), "{e}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
