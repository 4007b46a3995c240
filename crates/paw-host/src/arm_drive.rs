//! The arm's jog loop (the seed's step 9, live): lines and a game controller's sticks become
//! goals for [`ArmJog`] every `T_nav`, the via points go out paced, and each target's lag —
//! from its line to the board starting towards it — is measured. `paw jog --arm` is its CLI.

use std::sync::mpsc;
use std::time::{Duration, Instant};

use paw_arm::joints::Drive;
use paw_proto::msg::{Command, Status};
use paw_proto::transport::Transport;
use paw_proto::units::Millidegrees;
use serde::Serialize;

use crate::arm_jog::{parse_line, ArmJog, ArmLine, Pad, PadEvent};
use crate::jog::Pacer;
use crate::{Client, ClientError};

/// Why the jog loop ended early.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum DriveError {
    /// The link failed.
    #[error(transparent)]
    Client(#[from] ClientError),
    /// A via point could not be planned.
    #[error(transparent)]
    Plan(#[from] crate::arm_jog::JogError),
    /// The link's transport failed.
    #[error(transparent)]
    Io(#[from] std::io::Error),
}

/// One target as `--report` writes it.
#[derive(Debug, Clone, Serialize)]
pub struct Target {
    /// The input line.
    pub line: String,
    /// The goal after it (x mm, y mm, φ degrees).
    pub goal: [f64; 3],
    /// Refused (the reason), the goal unchanged.
    pub refused: Option<String>,
    /// From reading the line to the board starting the first segment towards it, s.
    pub lag_s: Option<f64>,
    /// Where the tool stood when it next came to rest at this goal (x, y, φ).
    pub reached: Option<[f64; 3]>,
}

/// What the jog loop hears from its input thread.
pub enum Input {
    /// A line and when it arrived.
    Line(String, Instant),
    /// A game controller's event.
    Pad(PadEvent),
    /// A scripted controller event, due this long after the jog started on the jog's own
    /// clock (one `T_nav` per via point), so a script steers alike however fast the machine
    /// running it is.
    PadAt(Duration, PadEvent),
    /// The input ended.
    End,
}

/// A target's first segment: its command index and the line's arrival.
struct Pending {
    target: usize,
    index: u32,
    read: Instant,
}

/// What [`drive`] leaves: every target, where the tool stood at the end (x, y, φ), and how
/// often a game controller's steering was refused.
pub type Driven = (Vec<Target>, [f64; 3], usize);

/// The jog loop: every `T_nav` the lines that arrived become goals, and the next via point goes
/// out paced; until the input ends and the tool stands at its goal. `say` hears each refusal
/// and each goal reached, as a line for the operator.
pub fn drive<T: Transport>(
    client: &mut Client<T>,
    jog: &mut ArmJog,
    (rx, mut pad): (&mpsc::Receiver<Input>, Option<Pad>),
    drives: &[Drive; 3],
    say: &mut dyn FnMut(String),
) -> Result<Driven, DriveError> {
    let t = Duration::from_secs(10);
    let mut pacer = Pacer::new();
    let mut targets: Vec<Target> = Vec::new();
    // Targets taken since the last segment went out (their lag starts at their line).
    let mut fresh: Vec<(usize, Instant)> = Vec::new();
    let mut pending: Vec<Pending> = Vec::new();
    let mut last_sent: Option<u32> = None;
    let mut unreached: Option<usize> = None;
    let mut ended = false;
    let (mut steering, mut refusing, mut refused) = (false, false, 0);
    let mut period = Instant::now();
    // Scripted pad events by when they fall due, and the jog's clock they fall due on.
    let mut script: std::collections::VecDeque<(Duration, PadEvent)> = Default::default();
    let mut nav = Duration::ZERO;
    loop {
        // Lines that arrived: each a new goal, or refused with the goal unchanged.
        while let Ok(input) = rx.try_recv() {
            let (line, at) = match input {
                Input::Line(line, at) => (line, at),
                Input::Pad(e) => {
                    if let Some(p) = pad.as_mut() {
                        p.feed(e);
                        ended |= p.quit();
                    }
                    continue;
                }
                Input::PadAt(due, e) => {
                    script.push_back((due, e));
                    continue;
                }
                Input::End => {
                    ended = true;
                    break;
                }
            };
            let parsed = parse_line(&line);
            let result = match parsed {
                Ok(None) => continue,
                Ok(Some(ArmLine::Quit)) => {
                    ended = true;
                    break;
                }
                Ok(Some(ArmLine::Goto(g))) => jog.set_goal(g),
                Ok(Some(ArmLine::Nudge(k, d))) => jog.nudge(k, d),
                Err(e) => Err(e),
            };
            if let Err(e) = &result {
                say(format!(
                    "refused: {e}; the tool keeps its target {:?}",
                    jog.goal()
                ));
            } else {
                fresh.push((targets.len(), at));
                unreached = Some(targets.len());
            }
            targets.push(Target {
                line,
                goal: jog.goal(),
                refused: result.err().map(|e| e.to_string()),
                lag_s: None,
                reached: None,
            });
        }
        // Scripted events whose time on the jog's clock has come.
        while script.front().is_some_and(|(due, _)| *due <= nav) {
            if let (Some((_, e)), Some(p)) = (script.pop_front(), pad.as_mut()) {
                p.feed(e);
                ended |= p.quit();
            }
        }
        // A game controller steers: the goal one period ahead at the sticks' deflections.
        if let Some(p) = &pad {
            let held = if ended { [0.0; 3] } else { p.held() };
            if held != [0.0; 3] || steering {
                if let Err(e) = jog.steer(held) {
                    if !refusing {
                        say(format!(
                            "refused: {e}; the tool keeps its target {:?}",
                            jog.goal()
                        ));
                    }
                    refused += usize::from(!refusing);
                    refusing = true;
                } else {
                    refusing = false;
                }
                unreached = unreached.or(Some(usize::MAX));
            }
            steering = held != [0.0; 3];
        }
        if let Some(cmds) = jog.step().map_err(DriveError::Plan)? {
            for c in cmds {
                if matches!(c, Command::Segment(_)) {
                    let index = pacer.send(client, c, t)?;
                    stamp(client, &mut pending, &mut targets, jog.t_nav);
                    for (target, read) in fresh.drain(..) {
                        pending.push(Pending {
                            target,
                            index,
                            read,
                        });
                    }
                    last_sent = Some(index);
                } else {
                    client.send(c, t)?;
                }
            }
        }
        // Until the next period: watch the segments finish (a target's lag is when its first
        // segment started: finished minus T_nav).
        let next = period + Duration::from_secs_f64(jog.t_nav);
        loop {
            let _ = client.pump()?;
            stamp(client, &mut pending, &mut targets, jog.t_nav);
            if Instant::now() >= next {
                break;
            }
            std::thread::sleep(Duration::from_millis(1));
        }
        period = next;
        nav += Duration::from_secs_f64(jog.t_nav);
        let all_done = last_sent.is_none_or(|i| {
            client
                .last_finished
                .is_some_and(|f| f.wrapping_sub(i) as i32 >= 0)
        });
        if jog.arrived() && all_done && pending.is_empty() && !steering {
            if let Some(k) = unreached.take() {
                let s = client.status(t)?;
                let pose = jog.pose_of(angles(client, &s, drives, jog)?);
                say(format!(
                    "at ({:.3}, {:.3}, {:.3}°)",
                    pose[0], pose[1], pose[2]
                ));
                if let Some(target) = targets.get_mut(k) {
                    target.reached = Some(pose);
                }
            }
            if ended {
                let s = client.status(t)?;
                let pose = jog.pose_of(angles(client, &s, drives, jog)?);
                return Ok((targets, pose, refused));
            }
        }
    }
}

/// Each pending target whose first segment the board has finished gets its lag: from its
/// line to that segment's start (its end less `t_nav`).
fn stamp<T: Transport>(
    client: &Client<T>,
    pending: &mut Vec<Pending>,
    targets: &mut [Target],
    t_nav: f64,
) {
    let done = client.last_finished;
    pending.retain(|p| {
        let finished = done.is_some_and(|f| f.wrapping_sub(p.index) as i32 >= 0);
        if finished {
            let started = p.read.elapsed().as_secs_f64() - t_nav;
            targets[p.target].lag_s = Some(started.max(0.0));
        }
        !finished
    });
}

/// The joint angles (degrees) the board reports: steppers from their position, DC joints from
/// their encoders, servos as commanded (a servo reports nothing back).
fn angles<T: Transport>(
    client: &mut Client<T>,
    s: &Status,
    drives: &[Drive; 3],
    jog: &ArmJog,
) -> Result<[f64; 3], ClientError> {
    let mut q = jog.joints();
    for (j, d) in drives.iter().enumerate() {
        match *d {
            Drive::Stepper(k) => q[j] = Millidegrees(s.position[k]).to_deg(),
            Drive::Dc(n) => {
                q[j] = Millidegrees(client.joint(n, Duration::from_secs(5))?.angle).to_deg()
            }
            Drive::Servo(_) => {}
        }
    }
    Ok(q)
}
