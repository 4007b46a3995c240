//! An arm's planned commands run on a board ([`crate::arm::plan_commands`]), the operator able
//! to stop it at the acceleration limits whatever the queue holds, and where each joint ended.

use std::time::Duration;

use paw_arm::joints::Drive;
use paw_proto::msg::{Command, Status};
use paw_proto::transport::Transport;
use serde::Serialize;

use crate::arm::{ArmOutputs, JointReport};
use crate::operator::{send_queued, wait_idle, Controls};
use crate::session::SessionError;
use crate::Client;

/// Sends `cmds` in order (the queued ones as the board has room) and waits for the board to
/// stand: its status, or `Err` with where it stood when the operator stopped it.
pub fn run<T: Transport>(
    client: &mut Client<T>,
    cmds: Vec<Command>,
    controls: &dyn Controls,
) -> Result<Result<Status, Status>, SessionError> {
    let t = Duration::from_secs(30);
    for c in cmds {
        if c.queue_slots() == 0 {
            client.send(c, t)?;
        } else if let Err(s) = send_queued(client, controls, c)? {
            return Ok(Err(s));
        }
    }
    wait_idle(client, controls, Duration::from_millis(2), &mut |_| {})
}

/// Where one joint ended, as a report writes it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct JointEnd {
    /// The joint, 1-based.
    pub joint: usize,
    /// What drives it.
    pub drive: String,
    /// Its angle, degrees: a stepper's from the board's position, a servo's as last commanded,
    /// a DC joint's from its encoder.
    pub angle_deg: f64,
    /// A stepper's step counter.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub steps: Option<i32>,
    /// A servo's last pulse, µs.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub pulse_us: Option<u16>,
    /// A DC joint's largest tracking error of the run, degrees.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub peak_tracking_deg: Option<f64>,
}

impl std::fmt::Display for JointEnd {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "q{} {} {:.3}°", self.joint, self.drive, self.angle_deg)?;
        if let Some(n) = self.steps {
            write!(f, " ({n} steps)")?;
        }
        if let Some(us) = self.pulse_us {
            write!(f, " ({us} µs)")?;
        }
        if let Some(p) = self.peak_tracking_deg {
            write!(f, " (tracking error at most {p:.3}°)")?;
        }
        Ok(())
    }
}

/// Where each joint of `out` ended: the board's status `s`, the plan's last keypoint `last`
/// (degrees, for the servos) and the DC joints' loops `dc`.
pub fn joint_ends(
    out: &ArmOutputs,
    s: &Status,
    last: [f64; 3],
    dc: &[JointReport],
) -> Vec<JointEnd> {
    out.drives()
        .iter()
        .enumerate()
        .map(|(j, d)| {
            let mut end = JointEnd {
                joint: j + 1,
                drive: d.to_string(),
                angle_deg: last[j],
                steps: None,
                pulse_us: None,
                peak_tracking_deg: None,
            };
            match *d {
                Drive::Stepper(k) => {
                    end.angle_deg = paw_proto::units::Millidegrees(s.position[k]).to_deg();
                    end.steps = Some(s.steps[k]);
                }
                Drive::Servo(_) => end.pulse_us = Some(out.servo_pulse(j, last[j]).unwrap_or(0)),
                Drive::Dc(n) => {
                    let r = dc.iter().find(|r| r.joint == n);
                    end.angle_deg = r.map_or(0.0, |r| r.angle_deg);
                    end.peak_tracking_deg = Some(r.map_or(0.0, |r| r.peak_tracking_deg));
                }
            }
            end
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use paw_arm::arm::StepsSection;
    use paw_gcode::MachineConfig;
    use paw_proto::msg::MachineState;

    #[test]
    fn each_joint_ends_where_its_own_drive_says_it_stands() {
        let cfg = MachineConfig::from_toml(
            "m.toml",
            "[servo.0]\nmin_deg = -90\nmax_deg = 90\n[joint.1]\n",
        )
        .unwrap();
        let steps = StepsSection {
            degrees_per_step: 1.8,
            microstep: 16,
            gear_ratio: 1.0,
        };
        let drives = [Drive::Stepper(0), Drive::Servo(0), Drive::Dc(1)];
        let out = ArmOutputs::new(drives, steps, &cfg).unwrap();
        let s = Status {
            steps: [1600, 0, 0, 0],
            position: [90_000, 0, 0, 0],
            state: MachineState::Idle,
            queue_depth: 0,
            trace_checksum: 0,
            starved: 0,
            switches: 0,
        };
        let dc = [JointReport {
            joint: 1,
            configured: true,
            angle_deg: 44.5,
            tracking_deg: 0.1,
            peak_tracking_deg: 0.75,
            updates: 10,
        }];
        let ends = joint_ends(&out, &s, [0.0, 45.0, 45.0], &dc);
        assert_eq!((ends[0].angle_deg, ends[0].steps), (90.0, Some(1600)));
        assert_eq!(ends[1].angle_deg, 45.0);
        assert_eq!(ends[1].pulse_us, out.servo_pulse(1, 45.0));
        assert!(ends[1].pulse_us.is_some());
        assert_eq!(
            (ends[2].angle_deg, ends[2].peak_tracking_deg),
            (44.5, Some(0.75))
        );
        assert_eq!(ends[0].to_string(), "q1 stepper x 90.000° (1600 steps)");
        assert_eq!(
            ends[2].to_string(),
            "q3 dc 1 44.500° (tracking error at most 0.750°)"
        );
    }
}
