//! Where a stream's steps come from: a [`Job`] planned in memory, or a program planned as it
//! is read ([`crate::feed::FileSteps`]). The stream asks for one step at a time and says
//! where each probing move stopped, so the rest can be planned from there.

use std::borrow::Cow;

use paw_gcode::{Job, Step};
use paw_proto::msg::Command;

use crate::session::{Replan, SessionError};

/// The steps of a stream, in order.
pub trait StepSource {
    /// The next step and its G-code line; `Ok(None)` at the end. An error ends the stream
    /// before the step it stands for (what came before has run).
    fn next_step(&mut self) -> Result<Option<(Step, usize)>, SessionError>;
    /// The probing moves so far stopped at `probes` (machine mm, in order; the last is new):
    /// what follows is planned from the last.
    fn probed(&mut self, probes: &[[f64; 4]]) -> Result<(), SessionError>;
    /// The planned time of the whole program, s (for progress).
    fn planned_s(&self) -> f64;
    /// Whether [`StepSource::next_step`] would answer now rather than wait (for a program
    /// read once from a pipe that has stalled): the stream keeps the operator's controls
    /// alive meanwhile.
    fn ready(&mut self) -> bool {
        true
    }
}

/// A job's steps, re-planned after each probe by `replan` when there is one.
pub struct JobSteps<'a> {
    job: Cow<'a, Job>,
    next: usize,
    replan: Option<Replan<'a>>,
    planned_s: f64,
}

impl<'a> JobSteps<'a> {
    /// The steps of `job`, re-planned with `replan` after each probe.
    pub fn new(job: &'a Job, replan: Option<Replan<'a>>) -> Self {
        Self {
            planned_s: job.planned_duration(),
            job: Cow::Borrowed(job),
            next: 0,
            replan,
        }
    }
}

impl StepSource for JobSteps<'_> {
    fn next_step(&mut self) -> Result<Option<(Step, usize)>, SessionError> {
        let i = self.next;
        self.next += 1;
        Ok(self
            .job
            .steps
            .get(i)
            .map(|s| (s.clone(), self.job.lines[i])))
    }

    fn probed(&mut self, probes: &[[f64; 4]]) -> Result<(), SessionError> {
        let Some(replan) = self.replan else {
            return Ok(());
        };
        let next = replan(probes).map_err(SessionError::Replan)?;
        // The program up to this probe is the same: continue after it.
        let at = next
            .steps
            .iter()
            .enumerate()
            .filter(|(_, s)| {
                matches!(
                    s,
                    Step::Cycle {
                        command: Command::Probe(_),
                        ..
                    }
                )
            })
            .nth(probes.len() - 1)
            .map(|(k, _)| k + 1)
            .ok_or_else(|| {
                SessionError::Replan("the probe is gone from the re-planned job".into())
            })?;
        self.job = Cow::Owned(next);
        self.next = at;
        Ok(())
    }

    fn planned_s(&self) -> f64 {
        self.planned_s
    }
}
