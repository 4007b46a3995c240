//! Running a homing or probing cycle from a stream: it starts on an idle board, and the stream
//! waits for its result before anything after it is sent (the board refuses queued commands
//! meanwhile).

use std::time::Duration;

use paw_proto::msg::{Command, HomeOutcome, ProbeResult, Status};
use paw_proto::transport::Transport;

use crate::client::Client;
use crate::operator::{self, Controls};
use crate::session::SessionError;

/// How often the host asks how a running cycle is doing: 50 status replies a second are about
/// a fifth of a 115 200-baud line.
const CYCLE_POLL: Duration = Duration::from_millis(20);

/// What a cycle left: the board's status after it, and a probe's result.
#[derive(Debug, Clone, Copy)]
pub struct CycleDone {
    /// The board's index of the cycle command.
    pub index: u32,
    /// The board after the cycle (idle, where it stopped).
    pub status: Status,
    /// A probing move's result.
    pub probe: Option<ProbeResult>,
}

/// Sends `command` (a `Home` or a `Probe`) once the board is idle and waits for its result.
/// `require`: a homing cycle that does not home, or a G38.2/G38.4 without contact, is an error
/// naming `line`. `Ok(Ok(None))`: the board refused the command (the caller reports it);
/// `Ok(Err(status))`: the operator stopped the job meanwhile (the board stands idle).
pub fn run_cycle<T: Transport>(
    client: &mut Client<T>,
    controls: &dyn Controls,
    command: &Command,
    require: bool,
    line: usize,
) -> Result<Result<Option<CycleDone>, Status>, SessionError> {
    let refused = client.errors.len();
    let every = Duration::from_millis(2);
    if let Err(s) = operator::wait_idle(client, controls, every, &mut |_| {})? {
        return Ok(Err(s));
    }
    if client.errors.len() > refused {
        return Ok(Ok(None));
    }
    let index = match operator::send_queued(client, controls, command.clone())? {
        Ok(index) => index,
        Err(s) => return Ok(Err(s)),
    };
    let status = match operator::wait_idle(client, controls, CYCLE_POLL, &mut |_| {})? {
        Ok(s) => s,
        Err(s) => return Ok(Err(s)),
    };
    if client.errors.iter().skip(refused).any(|e| e.0 == index) {
        return Ok(Ok(None));
    }
    match command {
        Command::Home(h) => {
            let axis = ["X", "Y", "Z", "E"][usize::from(h.axis.0).min(3)];
            let outcome = match client.homed {
                Some((i, o)) if i == index => o,
                _ => return Err(SessionError::CycleLost { line }),
            };
            if outcome != HomeOutcome::Homed && require {
                return Err(SessionError::Homing {
                    line,
                    axis,
                    outcome,
                });
            }
            Ok(Ok(Some(CycleDone {
                index,
                status,
                probe: None,
            })))
        }
        _ => {
            let result = match client.probed {
                Some((i, r)) if i == index => r,
                _ => return Err(SessionError::CycleLost { line }),
            };
            if !result.contact && require {
                return Err(SessionError::NoContact { line });
            }
            Ok(Ok(Some(CycleDone {
                index,
                status,
                probe: Some(result),
            })))
        }
    }
}

/// A probe's result as a report line: `PRB X… Y… Z…` and whether it touched.
pub fn probe_line(r: &ProbeResult) -> String {
    let mm = crate::to_mm(r.position);
    format!(
        "probe: X{:.3} Y{:.3} Z{:.3} ({})",
        mm[0],
        mm[1],
        mm[2],
        if r.contact { "contact" } else { "no contact" }
    )
}
