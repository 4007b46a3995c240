//! Live task-space targets for an arm (the seed's step 9): every new target for the tool goes
//! through the inverse kinematics and the seed's via-point scheme.
//!
//! The jogger keeps a *goal* (the last target accepted) and a *set-point* that moves towards it
//! in a straight line in task space at the jog speed. Every `T_nav` the set-point's joint angles
//! (IK, each joint turned the short way from where it was) become the next via point: paw-plan's
//! [`ViaStreamer`] starts a cubic from the current desired joint state to it, which goes to the
//! board as one joint-space segment (steppers, servos and DC joints alike, [`ArmOutputs`]). A
//! target that cannot be reached — out of the arm's reach anywhere on the way, or a joint out
//! of its range — is refused whole, and the arm keeps its last good goal. With
//! [`crate::jog::Pacer`] sending the segments, the tool lags a new target by at most `T_nav`
//! and one segment.

use nalgebra::Vector3;
use paw_plan::kin::planar::{Elbow, PlanarArm};
use paw_plan::kin::unwrap_angles;
use paw_plan::{PlanError, ViaStreamer};
use paw_proto::msg::Command;

use crate::arm::{ArmError, ArmOutputs};

/// Why a jog target or a jog line is refused (the arm keeps its last good goal).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum JogError {
    /// The navigation period is out of range.
    #[error("T_nav {0} s: must be > 0 and at most 10 s")]
    Period(f64),
    /// A target with a coordinate that is not a finite number.
    #[error("the target must be finite numbers")]
    NotFinite,
    /// No task axis of that number.
    #[error("the axis is x, y or φ")]
    NoSuchAxis,
    /// A pose the arm cannot take.
    #[error("({:.3}, {:.3}, {:.3}°) is {why}", .pose[0], .pose[1], .pose[2])]
    Unreachable {
        /// The pose: x mm, y mm, φ degrees.
        pose: [f64; 3],
        /// The inverse kinematics' reason.
        why: PlanError,
    },
    /// A pose that needs a joint out of its range.
    #[error("({:.3}, {:.3}, {:.3}°) needs {error}", .pose[0], .pose[1], .pose[2])]
    Joint {
        /// The pose.
        pose: [f64; 3],
        /// The joint's problem.
        error: ArmError,
    },
    /// A problem on the straight way to a target.
    #[error("on the way to ({:.3}, {:.3}, {:.3}°), {error}", .goal[0], .goal[1], .goal[2])]
    OnTheWay {
        /// The target.
        goal: [f64; 3],
        /// The problem where it was met.
        error: Box<JogError>,
    },
    /// The via point could not be planned.
    #[error(transparent)]
    Plan(#[from] PlanError),
    /// The segment could not be built.
    #[error(transparent)]
    Arm(#[from] ArmError),
    /// A line of input that is not a jog.
    #[error("`{line}`: {why}")]
    Line {
        /// The line.
        line: String,
        /// What a jog line is.
        why: String,
    },
}

/// Task-space steps at which a new target's way is checked: mm, degrees.
const CHECK_MM: f64 = 1.0;
const CHECK_DEG: f64 = 1.0;

/// A planar 3R arm's tool, jogged in x, y and φ.
#[derive(Debug, Clone)]
pub struct ArmJog {
    arm: PlanarArm<3>,
    elbow: Elbow,
    out: ArmOutputs,
    via: ViaStreamer<f64, 3>,
    t: f64,
    /// Navigation period, s.
    pub t_nav: f64,
    /// Jog speed along x and y, mm/s.
    pub speed: f64,
    /// Jog speed of φ, degrees/s.
    pub turn: f64,
    goal: [f64; 3],
    setpoint: [f64; 3],
    q: [f64; 3],
    moving: bool,
}

impl ArmJog {
    /// A jogger with the tool at `pose` (x mm, y mm, φ degrees), the joints there at rest.
    pub fn new(
        arm: PlanarArm<3>,
        elbow: Elbow,
        out: ArmOutputs,
        pose: [f64; 3],
        t_nav: f64,
    ) -> Result<Self, JogError> {
        if !(t_nav > 0.0 && t_nav <= 10.0) {
            return Err(JogError::Period(t_nav));
        }
        let mut me = Self {
            arm,
            elbow,
            out,
            via: ViaStreamer::new(0.0, [0.0; 3])?,
            t: 0.0,
            t_nav,
            speed: 50.0,
            turn: 30.0,
            goal: pose,
            setpoint: pose,
            q: [0.0; 3],
            moving: false,
        };
        me.q = me.joints_at(pose, None)?;
        me.via = ViaStreamer::new(0.0, me.q)?;
        Ok(me)
    }

    /// The joints (degrees) that put the tool at `pose`, each within half a turn of `near`
    /// (when given), every one within its range.
    fn joints_at(&self, pose: [f64; 3], near: Option<[f64; 3]>) -> Result<[f64; 3], JogError> {
        let p = Vector3::new(pose[0], pose[1], pose[2].to_radians());
        let q = self
            .arm
            .inverse(&p, self.elbow)
            .map_err(|why| JogError::Unreachable { pose, why })?;
        let mut q = q.map(f64::to_degrees);
        if let Some(near) = near {
            for j in 0..3 {
                let mut pair = [near[j].to_radians(), q[j].to_radians()];
                unwrap_angles(&mut pair);
                q[j] = pair[1].to_degrees();
            }
        }
        for (j, deg) in q.iter().enumerate() {
            self.out
                .check(j, *deg)
                .map_err(|error| JogError::Joint { pose, error })?;
        }
        Ok(q)
    }

    /// Accepts `goal` (x mm, y mm, φ degrees) if the tool can get there along the straight
    /// line from its set-point; otherwise changes nothing and says why.
    pub fn set_goal(&mut self, goal: [f64; 3]) -> Result<(), JogError> {
        if !goal.iter().all(|v| v.is_finite()) {
            return Err(JogError::NotFinite);
        }
        let d = [0, 1, 2].map(|k| goal[k] - self.setpoint[k]);
        let n = (d[0].hypot(d[1]) / CHECK_MM)
            .max(d[2].abs() / CHECK_DEG)
            .ceil()
            .clamp(1.0, 1e6) as usize;
        let mut near = self.q;
        for i in 1..=n {
            let f = i as f64 / n as f64;
            let p = [0, 1, 2].map(|k| self.setpoint[k] + f * d[k]);
            near = self.joints_at(p, Some(near)).map_err(|e| {
                if i == n {
                    e
                } else {
                    JogError::OnTheWay {
                        goal,
                        error: Box::new(e),
                    }
                }
            })?;
        }
        self.goal = goal;
        Ok(())
    }

    /// Moves the goal by `delta` along task axis `k` (0 = x, 1 = y, 2 = φ).
    pub fn nudge(&mut self, k: usize, delta: f64) -> Result<(), JogError> {
        let mut g = self.goal;
        *g.get_mut(k).ok_or(JogError::NoSuchAxis)? += delta;
        self.set_goal(g)
    }

    /// The commands for the next navigation period (servo pulses, the DC joints' part, the
    /// segment); `None` when the tool is at its goal and at rest.
    pub fn step(&mut self) -> Result<Option<Vec<Command>>, JogError> {
        let d = [0, 1, 2].map(|k| self.goal[k] - self.setpoint[k]);
        let dist = d[0].hypot(d[1]);
        if dist == 0.0 && d[2] == 0.0 && !self.moving {
            return Ok(None);
        }
        let mut f = 1.0f64;
        if dist > 0.0 {
            f = f.min(self.speed * self.t_nav / dist);
        }
        if d[2] != 0.0 {
            f = f.min(self.turn * self.t_nav / d[2].abs());
        }
        let arrived = f >= 1.0;
        let next = if arrived {
            self.goal
        } else {
            [0, 1, 2].map(|k| self.setpoint[k] + f * d[k])
        };
        let q = self.joints_at(next, Some(self.q))?;
        // Still on the way at the end of the period: arrive moving as the set-point does.
        let v_end = if arrived {
            [0.0; 3]
        } else {
            [0, 1, 2].map(|j| (q[j] - self.q[j]) / self.t_nav)
        };
        self.via.push(self.t, q, v_end, self.t_nav)?;
        self.t += self.t_nav;
        self.setpoint = next;
        self.q = q;
        self.moving = !arrived;
        Ok(Some(self.out.segment(self.t_nav, q, v_end)?))
    }

    /// The goal: the last target accepted (x mm, y mm, φ degrees).
    pub fn goal(&self) -> [f64; 3] {
        self.goal
    }

    /// The joint angles of the last via point, degrees.
    pub fn joints(&self) -> [f64; 3] {
        self.q
    }

    /// The tool pose (x mm, y mm, φ degrees) for joint angles in degrees.
    pub fn pose_of(&self, q: [f64; 3]) -> [f64; 3] {
        let p = self.arm.forward(&q.map(f64::to_radians));
        [p.x, p.y, p.z.to_degrees()]
    }

    /// Whether the set-point has reached the goal (the last segment for it may still run).
    pub fn arrived(&self) -> bool {
        !self.moving && self.setpoint == self.goal
    }
}

/// One line of `paw jog --arm`'s input: `x+ 10`, `y- 2.5`, `phi+ 15` (mm, degrees), `goto X Y
/// PHI`, or `quit`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ArmLine {
    /// Move the goal along a task axis (0 = x, 1 = y, 2 = φ).
    Nudge(usize, f64),
    /// A new goal.
    Goto([f64; 3]),
    /// End the jog (at the goal).
    Quit,
}

/// Parses one input line; `Ok(None)` for a blank one.
pub fn parse_line(line: &str) -> Result<Option<ArmLine>, JogError> {
    let words: Vec<&str> = line.split_whitespace().collect();
    let bad = |why: String| JogError::Line {
        line: line.into(),
        why,
    };
    let num = |w: &str| {
        w.parse::<f64>()
            .ok()
            .filter(|v| v.is_finite() && v.abs() <= 1e6)
            .ok_or_else(|| bad(format!("`{w}` is not a number")))
    };
    match words.as_slice() {
        [] => Ok(None),
        ["quit"] | ["q"] => Ok(Some(ArmLine::Quit)),
        ["goto", x, y, phi] => Ok(Some(ArmLine::Goto([num(x)?, num(y)?, num(phi)?]))),
        [axis, d] => {
            let (name, sign) = match axis.strip_suffix('+') {
                Some(a) => (a, 1.0),
                None => match axis.strip_suffix('-') {
                    Some(a) => (a, -1.0),
                    None => (*axis, 0.0),
                },
            };
            let k = match name.to_ascii_lowercase().as_str() {
                "x" => 0,
                "y" => 1,
                "phi" | "φ" | "a" => 2,
                "z" => return Err(bad("this arm is planar (x, y, φ): no z".into())),
                _ => return Err(bad("the axis is x, y or phi".into())),
            };
            if sign == 0.0 {
                return Err(bad(format!(
                    "say the direction: `{name}+ D` or `{name}- D`"
                )));
            }
            Ok(Some(ArmLine::Nudge(k, sign * num(d)?)))
        }
        _ => Err(bad(
            "a jog is `x+ 10`, `y- 2.5`, `phi+ 15`, `goto X Y PHI` or `quit`".into(),
        )),
    }
}

/// One event of a game controller, as the kernel's event interface reports it (`EV_ABS` and
/// `EV_KEY` codes of `linux/input-event-codes.h`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PadEvent {
    /// An absolute axis moved to `value`.
    Axis {
        /// `ABS_*` code.
        code: u16,
        /// Its new value.
        value: i32,
    },
    /// A button went down (or up).
    Button {
        /// `BTN_*` code.
        code: u16,
        /// Pressed.
        pressed: bool,
    },
}

/// `ABS_X`, `ABS_Y`, `ABS_RX`: the left stick moves the tool in x and y, the right stick's
/// x turns φ.
pub const PAD_AXES: [u16; 3] = [0x00, 0x01, 0x03];
/// `BTN_START` and `BTN_EAST` (B): end the jog.
pub const PAD_QUIT: [u16; 2] = [0x13b, 0x131];

/// An axis' range as the controller reports it (`EVIOCGABS`): minimum, maximum, and the flat
/// (dead) zone around the centre.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PadRange {
    /// Lowest value.
    pub min: i32,
    /// Highest value.
    pub max: i32,
    /// Values this close to the centre read as centred.
    pub flat: i32,
}

impl PadRange {
    /// What xpad (Xbox and most other pads) reports for a stick.
    pub const XPAD_STICK: Self = Self {
        min: -32768,
        max: 32767,
        flat: 128,
    };
}

/// A controller's sticks as the jogger's deflections, −1 … 1 per task axis (x, y, φ).
#[derive(Debug, Clone)]
pub struct Pad {
    ranges: [PadRange; 3],
    held: [f64; 3],
    quit: bool,
}

impl Pad {
    /// A controller whose three sticks' axes have these ranges, centred.
    pub fn new(ranges: [PadRange; 3]) -> Self {
        Self {
            ranges,
            held: [0.0; 3],
            quit: false,
        }
    }

    /// Takes one event: a stick's deflection (a tenth of its travel around the centre is the
    /// dead zone, or the controller's flat if larger; the y stick reads up as +y), or a quit
    /// button.
    pub fn feed(&mut self, e: PadEvent) {
        match e {
            PadEvent::Axis { code, value } => {
                let Some(k) = PAD_AXES.iter().position(|&c| c == code) else {
                    return;
                };
                let r = self.ranges[k];
                let centre = (f64::from(r.min) + f64::from(r.max)) / 2.0;
                let half = (f64::from(r.max) - f64::from(r.min)) / 2.0;
                if !(half > 0.0) {
                    return;
                }
                let dead = (f64::from(r.flat) / half).clamp(0.1, 0.9);
                let raw = ((f64::from(value) - centre) / half).clamp(-1.0, 1.0);
                let d = if raw.abs() <= dead {
                    0.0
                } else {
                    raw.signum() * (raw.abs() - dead) / (1.0 - dead)
                };
                self.held[k] = if k == 1 { -d } else { d };
            }
            PadEvent::Button { code, pressed } => {
                if pressed && PAD_QUIT.contains(&code) {
                    self.quit = true;
                }
            }
        }
    }

    /// The sticks' deflections now (x, y, φ).
    pub fn held(&self) -> [f64; 3] {
        self.held
    }

    /// A quit button was pressed.
    pub fn quit(&self) -> bool {
        self.quit
    }
}

impl ArmJog {
    /// Steers with held deflections (x, y, φ in −1 … 1): the goal goes where the set-point
    /// gets in one period at that fraction of the jog speeds; centred sticks stop the tool
    /// where it is. A way out of reach is refused (the goal stays).
    pub fn steer(&mut self, held: [f64; 3]) -> Result<(), JogError> {
        let rate = [self.speed, self.speed, self.turn];
        let goal =
            [0, 1, 2].map(|k| self.setpoint[k] + held[k].clamp(-1.0, 1.0) * rate[k] * self.t_nav);
        if goal == self.goal {
            return Ok(());
        }
        self.set_goal(goal)
    }
}
