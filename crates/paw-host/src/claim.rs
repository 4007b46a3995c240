//! Taking over a board: a job another sender left running or held is never planned from (its
//! position is still changing); the new sender says whether to wait for it or to drop it.

use paw_proto::msg::{Command, MachineState, Status};
use paw_proto::transport::Transport;

use crate::client::Client;
use crate::operator::{self, Controls};
use crate::session::SessionError;
use crate::watch::SILENCE;

/// What to do with a job another sender left on the board.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Leftover {
    /// Refuse to start: say what the board is doing.
    #[default]
    Refuse,
    /// Wait for it to finish (a held job is resumed first), then start.
    Resume,
    /// Stop it at the acceleration limit and drop its queue, then start from where it stood.
    Flush,
}

/// Makes sure the board stands idle for a new job: a running or held job from another sender
/// is refused ([`SessionError::Busy`]), waited for or flushed, as `leftover` says — acting on
/// `controls` while it waits (a stop then ends it: [`SessionError::Stopped`]). The board's
/// status once it stands.
pub fn claim<T: Transport>(
    client: &mut Client<T>,
    leftover: Leftover,
    controls: &dyn Controls,
) -> Result<Status, SessionError> {
    let s = client.status(SILENCE)?;
    if !(s.state == MachineState::Running || s.state.is_hold()) {
        return Ok(s);
    }
    match leftover {
        Leftover::Refuse => Err(SessionError::Busy {
            state: s.state,
            queued: s.queue_depth,
            at: crate::to_mm(s.position),
        }),
        Leftover::Resume => {
            if s.state.is_hold() {
                client.send(Command::Resume, SILENCE)?;
            }
            let every = std::time::Duration::from_millis(2);
            operator::wait_idle(client, controls, every, &mut |_| {})?
                .map_err(|_| SessionError::Stopped)
        }
        Leftover::Flush => operator::abort(client, controls),
    }
}
