//! Manual data input, as GRBL senders' MDI line and `paw console` take it: G-code one line at a
//! time, each interpreted after the ones before it (modes, position and offsets carry over),
//! planned, checked by the board and run to its end. A line the interpreter or the board
//! refuses runs nothing and leaves the modes as they were; one stopped part-way leaves the next
//! starting where the machine stands.

use paw_gcode::{job, GcodeError, Interpreter, Job, MachineConfig, Program};
use paw_proto::msg::ErrorCode;
use paw_proto::transport::Transport;

use crate::operator::Controls;
use crate::session::{stream, Progress, SessionError};
use crate::Client;

/// How a line ran.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Ran {
    /// To its end.
    Done,
    /// Stopped by the operator at this machine position, mm: the next line starts there.
    Stopped([f64; 4]),
    /// The board refused command `.0` with `.1`: nothing of the line ran.
    Refused(u32, ErrorCode),
}

/// The interpreter state between lines.
pub struct Mdi {
    interp: Interpreter,
    /// The state before the line being run: what a refusal goes back to.
    before: Option<Interpreter>,
    lines: usize,
    tick_hz: u32,
}

impl Mdi {
    /// Lines for a machine of `cfg` standing at `start` (mm), on a board ticking at `tick_hz`.
    pub fn new(cfg: &MachineConfig, start: [f64; 4], tick_hz: u32) -> Self {
        Self {
            interp: Interpreter::new("console", cfg, start),
            before: None,
            lines: 0,
            tick_hz,
        }
    }

    /// Interprets the next line: the job it is and the interpreter's warnings, or why it is
    /// wrong (the modes then stay as they were).
    pub fn interpret(&mut self, text: &str) -> Result<(Job, Vec<String>), GcodeError> {
        self.lines += 1;
        let before = self.interp.clone();
        let (ops, warnings) = self.interp.line(self.lines, Ok(text))?;
        self.interp.restart();
        let prog = Program {
            lines: vec![self.lines; ops.len()],
            ops,
            ..Program::default()
        };
        let job = job::build(&prog, before.config(), self.tick_hz);
        self.before = Some(before);
        Ok((job, warnings.into_iter().map(|w| w.msg).collect()))
    }

    /// Runs the job of the line just interpreted on the board, `controls` able to stop it.
    pub fn run<T: Transport>(
        &mut self,
        client: &mut Client<T>,
        job: &Job,
        progress: &dyn Progress,
        controls: &dyn Controls,
    ) -> Result<Ran, SessionError> {
        // Only this line's refusals count: an earlier line's were answered already.
        client.errors.clear();
        let streamed = stream(client, job, progress, controls);
        let back = |me: &mut Self| {
            if let Some(b) = me.before.take() {
                me.interp = b;
            }
        };
        match streamed {
            Ok((s, true)) => {
                let at = crate::to_mm(s.position);
                back(self);
                self.interp.resync(at);
                Ok(Ran::Stopped(at))
            }
            Ok(_) if client.errors.is_empty() => {
                self.before = None;
                Ok(Ran::Done)
            }
            Ok(_) => {
                let (i, code) = client.errors[0];
                client.errors.clear();
                back(self);
                Ok(Ran::Refused(i, code))
            }
            Err(e) => {
                back(self);
                Err(e)
            }
        }
    }
}
