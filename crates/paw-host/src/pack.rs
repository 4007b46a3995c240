//! Packing a job's moves for the wire: runs of moves with the same feed and ramp travel as
//! [`MoveBatch`]es of deltas, as many as fit one frame, the feed only when it changes.

use paw_gcode::Step;
use paw_proto::frame::MAX_BODY;
use paw_proto::msg::{Command, DeltaMove, LinearMove, MoveBatch, BATCH};

/// What the packer knows of the board's side: the target deltas add to, the feed in force.
#[derive(Debug, Default, Clone)]
pub struct Packer {
    reference: Option<[i32; 4]>,
    feed: Option<u32>,
}

impl Packer {
    /// A packer for a new session: its first move travels absolute, with its feed.
    pub fn new() -> Self {
        Self::default()
    }

    /// Follows a command sent as it is (not a move): what it changes on the board's side.
    pub fn sent(&mut self, cmd: &Command) {
        match cmd {
            Command::SetPosition { position } => self.reference = Some(*position),
            Command::Segment(s) => self.reference = Some(s.end),
            Command::Move(m) => {
                self.reference = Some(m.target);
                self.feed = Some(m.feed);
            }
            Command::Hello { .. } | Command::EmergencyStop => *self = Self::new(),
            // The board stands where the cycle left it: the next move travels absolute.
            Command::Home(_) | Command::Probe(_) => self.reference = None,
            _ => {}
        }
    }

    /// The command for the moves at the start of `steps` (which must start with a move) and
    /// how many steps it covers: a batch of up to [`BATCH`] moves that fits one frame, or the
    /// first move alone, absolute, when the board's reference is not known.
    pub fn pack<'a>(
        &mut self,
        steps: impl IntoIterator<Item = &'a Step>,
    ) -> Option<(Command, usize)> {
        let mut steps = steps.into_iter().peekable();
        let first = move_of(steps.peek()?)?;
        let Some(mut reference) = self.reference else {
            let cmd = Command::Move(first);
            self.sent(&cmd);
            return Some((cmd, 1));
        };
        let mut batch = MoveBatch {
            feed: (self.feed != Some(first.feed)).then_some(first.feed),
            ramp: first.ramp,
            moves: heapless::Vec::new(),
        };
        for step in steps.take(BATCH) {
            let Some(m) = move_of(step) else { break };
            if m.feed != first.feed || m.ramp != first.ramp {
                break;
            }
            let Some(delta) = delta(&reference, &m.target) else {
                break;
            };
            if batch
                .moves
                .push(DeltaMove {
                    delta,
                    exit: m.exit,
                })
                .is_err()
            {
                break;
            }
            if !fits(&batch) {
                batch.moves.pop();
                break;
            }
            reference = m.target;
        }
        if batch.moves.is_empty() {
            // A delta beyond i32: send it absolute.
            let cmd = Command::Move(first);
            self.sent(&cmd);
            return Some((cmd, 1));
        }
        let n = batch.moves.len();
        self.reference = Some(reference);
        self.feed = Some(first.feed);
        Some((Command::Moves(batch), n))
    }
}

fn move_of(step: &Step) -> Option<LinearMove> {
    match step {
        Step::Send(Command::Move(m), _) => Some(*m),
        _ => None,
    }
}

fn delta(from: &[i32; 4], to: &[i32; 4]) -> Option<[i32; 4]> {
    let mut d = [0; 4];
    for k in 0..4 {
        d[k] = to[k].checked_sub(from[k])?;
    }
    Some(d)
}

fn fits(batch: &MoveBatch) -> bool {
    let mut buf = [0u8; MAX_BODY];
    postcard::to_slice(&Command::Moves(batch.clone()), &mut buf).is_ok()
}
