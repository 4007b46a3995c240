//! Jogging through the via-point streamer (the joystick example of the lecture notes paw grew
//! from, docs/math.md).
//!
//! Every `T_nav` the jogger takes the keys held now as a via point: the target moves by the jog
//! speed × `T_nav` in the held directions, and paw-plan's [`ViaStreamer`] starts a cubic from
//! the current desired position and velocity to it. Each cubic goes to the board as a
//! joint-space segment; the board runs them back to back, with position and velocity continuous,
//! and [`Pacer`] sends each only when at most one waits on the board, so the tool lags the keys
//! by at most `T_nav` and one segment.

use paw_plan::{PlanError, ViaStreamer};
use paw_proto::msg::{Command, JointSegment};
use paw_proto::units::Micrometres;

/// Jog directions held during one navigation period: −1, 0 or +1 per axis (X, Y, Z).
pub type Held = [i8; 3];

/// Turns held keys into via points and joint segments.
#[derive(Debug, Clone)]
pub struct Jogger {
    via: ViaStreamer<f64, 3>,
    target: [f64; 3],
    moving: bool,
    t: f64,
    /// Where E stays during the jog, µm (the board's E when the jog began).
    e: i32,
    /// Navigation period, s.
    pub t_nav: f64,
    /// Jog speed, mm/s.
    pub speed: f64,
}

impl Jogger {
    /// A jogger at `start` (mm).
    pub fn new(start: [f64; 3], t_nav: f64, speed: f64) -> Result<Self, PlanError> {
        Ok(Self {
            via: ViaStreamer::new(0.0, start)?,
            target: start,
            moving: false,
            e: 0,
            t: 0.0,
            t_nav,
            speed,
        })
    }

    /// Keeps E at `um` (the board's E position) in every segment: a jog never moves E.
    pub fn hold_e(&mut self, um: i32) {
        self.e = um;
    }

    /// The segment for the next navigation period, given the keys held now; `None` when
    /// nothing is held and the tool is already at rest.
    pub fn step(&mut self, held: Held) -> Result<Option<Command>, PlanError> {
        if held == [0; 3] && !self.moving {
            return Ok(None);
        }
        self.moving = held != [0; 3];
        let step = self.speed * self.t_nav;
        let mut v_end = [0.0; 3];
        for k in 0..3 {
            self.target[k] += f64::from(held[k]) * step;
            // Still moving at the end if the key is held: aim to arrive at jog speed.
            v_end[k] = f64::from(held[k]) * self.speed;
        }
        self.via.push(self.t, self.target, v_end, self.t_nav)?;
        self.t += self.t_nav;
        let um = |mm: f64| Micrometres::from_mm(mm).0;
        Ok(Some(Command::Segment(JointSegment {
            duration_us: (self.t_nav * 1e6).round() as u32,
            end: [
                um(self.target[0]),
                um(self.target[1]),
                um(self.target[2]),
                self.e,
            ],
            end_velocity: [um(v_end[0]), um(v_end[1]), um(v_end[2]), 0],
        })))
    }

    /// Where the jog has gone (mm).
    pub fn target(&self) -> [f64; 3] {
        self.target
    }
}

/// Sends jog segments so that at most one waits behind the one the board runs: each new
/// segment goes out only once the board has finished all but the last one sent, so the tool
/// lags the keys by at most `T_nav` and one segment, however late the board started or how
/// slowly the link carried them (a queue of segments would be a lag of that many `T_nav`).
#[derive(Debug, Default)]
pub struct Pacer {
    sent: std::collections::VecDeque<u32>,
}

impl Pacer {
    /// A pacer with nothing sent.
    pub fn new() -> Self {
        Self::default()
    }

    /// Sends `cmd` (a jog segment), first waiting for the board to finish the segment before
    /// the last one sent (as long as it answers and moves: [`crate::Client::alive`]); the
    /// command's index.
    pub fn send<T: paw_proto::transport::Transport>(
        &mut self,
        client: &mut crate::Client<T>,
        cmd: Command,
        timeout: std::time::Duration,
    ) -> Result<u32, crate::ClientError> {
        if self.sent.len() >= 2 {
            let oldest = self.sent.pop_front().unwrap_or(0);
            let done = |c: &crate::Client<T>| {
                c.last_finished
                    .is_some_and(|f| f.wrapping_sub(oldest) as i32 >= 0)
            };
            while !done(client) {
                if !client.watch_board("the board to finish a jog segment")? {
                    std::thread::sleep(std::time::Duration::from_millis(1));
                }
            }
        }
        let index = client.send(cmd, timeout)?;
        self.sent.push_back(index);
        Ok(index)
    }
}
