//! The end of a door's session: what the sender queued run to its end, and the summary a
//! front-end prints and writes as its report.

use std::time::{Duration, Instant};

use paw_proto::transport::Transport;
use serde::Serialize;

use crate::Machine;
use paw_host::client::{to_mm, ClientError};

/// A door session's summary, as `paw serve --report` writes it.
#[derive(Debug, Clone, Serialize)]
pub struct Summary {
    /// The board's state at the end.
    pub state: String,
    /// Its step counters.
    pub steps: [i32; 4],
    /// Where it stands, mm.
    pub position_mm: [f64; 4],
    /// Its step trace's checksum.
    pub trace_checksum: u32,
    /// Lines the door answered (GRBL's character counting).
    pub lines_answered: usize,
    /// Lines whose motion finished.
    pub lines_finished: usize,
    /// Lines that overflowed GRBL's receive buffer.
    pub overflows: usize,
    /// Resend requests (Marlin).
    pub resends: usize,
    /// Starved stops on the board.
    pub starved: u32,
    /// The work offsets in force at the end.
    pub work_offsets: paw_host::report::WorkOffsets,
}

impl<T: Transport> Machine<T> {
    /// Lets what the sender queued run to its end (for at most `within`), then waits for the
    /// board to stand and sums the session up; `(answered, overflows, resends)` are the door's
    /// own counts.
    pub fn settle(
        &mut self,
        within: Duration,
        (answered, overflows, resends): (usize, usize, usize),
    ) -> Result<Summary, ClientError> {
        let end = Instant::now() + within;
        while !self.is_idle() && Instant::now() < end {
            self.pump()?;
            std::thread::sleep(Duration::from_millis(2));
        }
        let s = self.client.wait_idle()?;
        self.query()?;
        Ok(Summary {
            state: format!("{:?}", s.state),
            steps: s.steps,
            position_mm: to_mm(s.position),
            trace_checksum: s.trace_checksum,
            lines_answered: answered,
            lines_finished: self.finished_lines,
            overflows,
            resends,
            starved: s.starved,
            work_offsets: paw_host::report::WorkOffsets::of(&self.interp.offsets()),
        })
    }
}
