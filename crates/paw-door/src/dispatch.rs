//! How a [`Machine`] feeds the board: the next ready step when there is room, the waits it
//! follows (M400, dwells read as Grbl does, cycles), what finished, what the board refused.

use std::io::Write;
use std::time::{Duration, Instant};

use paw_gcode::Step;
use paw_proto::msg::{Command, HomeOutcome, Status};
use paw_proto::transport::Transport;

use super::{mm, Happened, Machine, Then, Wait, POLL, QUIET};
use paw_host::client::ClientError;

impl<T: Transport> Machine<T> {
    /// Sends the next ready step if the board has room; false if it must wait.
    pub(super) fn send_next(&mut self) -> Result<bool, ClientError> {
        let t = Duration::from_secs(5);
        let batch = paw_proto::msg::BATCH;
        let moves = self.streamer.leading_moves(batch);
        // A board with plenty queued waits for a full batch (one frame for eight moves, as
        // `paw send` packs them) while the sender keeps the moves coming.
        let queued = self.capacity.saturating_sub(self.client.queue_free());
        let coming = self.last_input.elapsed() < QUIET && moves.len() == self.streamer.ready();
        if moves.len() < batch && usize::from(queued) >= 2 * batch && coming {
            return Ok(false);
        }
        if !moves.is_empty() {
            let mut probe = self.packer.clone();
            let Some((cmd, n)) = probe.pack(&moves) else {
                return Ok(false);
            };
            if !self.client.can_send_now(cmd.queue_slots()) {
                self.client.ask_for_room()?;
                return Ok(false);
            }
            self.packer = probe;
            let index = self.client.send(cmd, t)?;
            for k in 0..n {
                if let Some((_, line)) = self.streamer.pop() {
                    self.ran(index + k as u32, line);
                }
            }
            return Ok(true);
        }
        let Some((step, line)) = self.streamer.peek().cloned() else {
            return Ok(false);
        };
        match step {
            Step::Send(cmd, _) => {
                if !self.client.can_send_now(cmd.queue_slots()) {
                    self.client.ask_for_room()?;
                    return Ok(false);
                }
                self.packer.sent(&cmd);
                let queued = cmd.queue_slots() > 0;
                let index = self.client.send(cmd, t)?;
                // Only queued commands report finishing.
                if queued {
                    self.ran(index, line);
                }
            }
            Step::Wait => self.wait_idle(line, Then::Nothing),
            Step::Pause { .. } => self.wait_idle(line, Then::Hold),
            Step::Cycle { command, require } => self.wait_idle(line, Then::Cycle(command, require)),
            Step::EmergencyStop => {
                self.client.send(Command::EmergencyStop, t)?;
            }
            Step::Report(_) => {}
        }
        self.streamer.pop();
        Ok(true)
    }

    fn wait_idle(&mut self, line: usize, then: Then) {
        self.wait = Some(Wait::Idle { line, then });
    }

    /// Follows the wait in progress: true when it ended.
    pub(super) fn follow_wait(&mut self) -> Result<bool, ClientError> {
        if self.polled.elapsed() < POLL {
            return Ok(false);
        }
        self.polled = Instant::now();
        let s = self.query()?;
        if !self.client.settled(&s) {
            return Ok(false);
        }
        let t = Duration::from_secs(5);
        match self.wait.take() {
            Some(Wait::Idle { line, then }) => match then {
                Then::Nothing => self.events.push(Happened::Done { line }),
                Then::Hold => {
                    self.client.send(Command::FeedHold, t)?;
                    self.events.push(Happened::Done { line });
                }
                Then::Cycle(command, require) => {
                    self.packer.sent(&command);
                    let index = self.client.send(command.clone(), t)?;
                    self.ran(index, line);
                    self.wait = Some(Wait::Cycle {
                        index,
                        command,
                        require,
                        line,
                    });
                }
            },
            Some(Wait::Cycle {
                index,
                command,
                require,
                line,
            }) => self.cycle_done(index, &command, require, line, &s),
            None => {}
        }
        Ok(true)
    }

    fn cycle_done(
        &mut self,
        index: u32,
        command: &Command,
        require: bool,
        line: usize,
        s: &Status,
    ) {
        // Where the cycle left the machine is where the next line starts.
        self.interp.resync(mm(s.position));
        match command {
            Command::Home(_) => match self.client.homed {
                Some((i, HomeOutcome::Homed)) if i == index => {
                    self.events.push(Happened::Done { line });
                }
                Some((i, outcome)) if i == index => {
                    // The board's alarm is this failure's (it reported it ahead of the status).
                    self.client.alarm = None;
                    self.streamer.clear();
                    self.events.push(Happened::HomingFailed { line, outcome });
                }
                _ => self.events.push(Happened::Done { line }),
            },
            _ => {
                let result = self.client.probed.filter(|p| p.0 == index).map(|p| p.1);
                if let Some(r) = result {
                    self.probe = Some(r);
                    self.events.push(Happened::Probed(r));
                }
                if require && !result.is_some_and(|r| r.contact) {
                    self.streamer.clear();
                    self.events.push(Happened::NoContact { line });
                } else {
                    self.events.push(Happened::Done { line });
                }
            }
        }
    }

    /// Notes that command `index` of `line` went to the board.
    fn ran(&mut self, index: u32, line: usize) {
        self.sent_commands += 1;
        match self.running.back_mut() {
            Some(last) if last.1 == line => last.0 = index,
            _ => self.running.push_back((index, line)),
        }
    }

    /// Moves the lines whose commands all finished to the journal.
    pub(super) fn track(&mut self) {
        let Some(done) = self.client.last_finished else {
            return;
        };
        while self.running.front().is_some_and(|r| r.0 <= done) {
            let Some((_, line)) = self.running.pop_front() else {
                break;
            };
            self.finished_lines += 1;
            if let Some(j) = self.journal.as_mut() {
                let text = self
                    .texts
                    .iter()
                    .rfind(|t| t.0 == line)
                    .map_or("", |t| &t.1);
                let _ = writeln!(j, "{line}\t{text}");
            }
        }
        // Commands that never report finishing (settings, modes) finish with the next that does.
        if self.running.is_empty() {
            if let Some(j) = self.journal.as_mut() {
                let _ = j.flush();
            }
        }
    }

    pub(super) fn check_refusals(&mut self) -> Result<(), ClientError> {
        // A failed homing cycle leaves the board in alarm too: the cycle's result says why.
        let cycling = matches!(self.wait, Some(Wait::Cycle { .. }));
        if let Some(&(mask, _)) = self.client.alarm.as_ref().filter(|_| !cycling) {
            self.client.alarm = None;
            self.streamer.clear();
            self.wait = None;
            self.events.push(Happened::Alarm { switches: mask });
        }
        let Some(&(index, code)) = self.client.errors.get(self.refused) else {
            return Ok(());
        };
        let line = self
            .running
            .iter()
            .find(|r| r.0 >= index)
            .map_or(0, |r| r.1);
        self.events.push(Happened::Refused { line, code });
        self.reset()?;
        Ok(())
    }
}
