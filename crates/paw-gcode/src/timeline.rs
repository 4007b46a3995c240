//! A job laid out over its planned time — what `paw send --plot` draws: the XY path by kind
//! (travel, cut, extrusion), the path speed and Z against time, and what happens when.

use paw_plan::Trajectory;
use paw_proto::msg::Command;

use crate::{Job, Step};

/// What a stretch of path does.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// G0: travel.
    Rapid,
    /// A feed move without extrusion: a cut.
    Cut,
    /// E advancing: extrusion.
    Extrude,
}

impl Kind {
    /// What it is, for a legend.
    pub fn label(self) -> &'static str {
        match self {
            Self::Rapid => "rapid / travel",
            Self::Cut => "feed move (cut, or travel without E)",
            Self::Extrude => "extrusion",
        }
    }
}

/// A job over its planned time: the XY path in pieces of one kind, the path speed and Z
/// against time (21 samples a move), and marks on the time axis (dwells, pauses, cycles, and
/// where the job was stopped).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Timeline {
    /// XY polylines, each of one kind.
    pub paths: Vec<(Kind, Vec<(f64, f64)>)>,
    /// (s, mm/s).
    pub speed: Vec<(f64, f64)>,
    /// (s, mm).
    pub z: Vec<(f64, f64)>,
    /// (s, what happens there).
    pub marks: Vec<(f64, String)>,
}

/// The timeline of `job`; `stopped_at`: the planned time it had reached when it was stopped.
pub fn timeline(job: &Job, stopped_at: Option<f64>) -> Timeline {
    let mut pic = Timeline::default();
    let mut t = 0.0;
    for step in &job.steps {
        match step {
            Step::Send(_, Some(p)) => {
                let m = &p.mv;
                let kind = if m.rapid {
                    Kind::Rapid
                } else if m.to[3] > m.from[3] {
                    Kind::Extrude
                } else {
                    Kind::Cut
                };
                match pic.paths.last_mut() {
                    Some((k, pts)) if *k == kind => pts.push((m.to[0], m.to[1])),
                    _ => pic
                        .paths
                        .push((kind, vec![(m.from[0], m.from[1]), (m.to[0], m.to[1])])),
                }
                if let Some(prof) = p.profile() {
                    let d = prof.end_time();
                    for i in 0..=20 {
                        let s = d * f64::from(i) / 20.0;
                        let f = if d > 0.0 { s / d } else { 1.0 };
                        pic.speed.push((t + s, prof.at(s).qd));
                        pic.z.push((t + s, m.from[2] + (m.to[2] - m.from[2]) * f));
                    }
                    t += d;
                }
            }
            Step::Send(Command::Dwell { ms }, None) => {
                let d = paw_proto::units::Milli(*ms).to_f64();
                pic.speed.extend([(t, 0.0), (t + d, 0.0)]);
                pic.marks.push((t, format!("dwell {d:.1} s")));
                t += d;
            }
            Step::Pause { .. } => pic.marks.push((t, "M0 pause".into())),
            Step::Cycle { command, .. } => {
                let what = match command {
                    Command::Home(_) => "homing",
                    _ => "probe",
                };
                pic.marks.push((t, what.into()));
            }
            _ => {}
        }
    }
    if let Some(at) = stopped_at {
        pic.marks.push((at, "stopped here".into()));
    }
    pic
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{job, parse_program, MachineConfig};

    #[test]
    fn a_rapid_a_cut_and_a_dwell_lie_on_the_time_axis_in_order() {
        let cfg = MachineConfig::default();
        let prog = parse_program("t.gcode", "G0 X10\nG1 X20 F600\nG4 S0.5\n", &cfg);
        let j = job::build(&prog, &cfg, 200_000);
        let t = timeline(&j, Some(0.1));
        let kinds: Vec<Kind> = t.paths.iter().map(|p| p.0).collect();
        assert_eq!(kinds, [Kind::Rapid, Kind::Cut]);
        assert_eq!(t.paths[1].1.last(), Some(&(20.0, 0.0)));
        let end = t.speed.last().unwrap().0;
        assert!((end - j.planned_duration()).abs() < 1e-9, "{end}");
        assert!(t.marks.iter().any(|m| m.1 == "dwell 0.5 s"));
        assert!(t
            .marks
            .iter()
            .any(|m| m == &(0.1, "stopped here".to_string())));
        assert!(
            t.speed.windows(2).all(|w| w[1].0 >= w[0].0),
            "time runs forward"
        );
    }

    #[test]
    fn rapids_cuts_and_extrusion_are_told_apart_and_dwells_pauses_and_the_stop_are_marked() {
        let cfg = MachineConfig::default();
        let text = "G0 X10\nG1 X20 F600\nG1 X30 E1\nG4 P500\nM0\nG1 X40\n";
        let j = job::build(&parse_program("t.gcode", text, &cfg), &cfg, 40_000);
        let pic = timeline(&j, Some(1.0));
        let kinds: Vec<Kind> = pic.paths.iter().map(|p| p.0).collect();
        assert_eq!(kinds, [Kind::Rapid, Kind::Cut, Kind::Extrude, Kind::Cut]);
        let marks: Vec<&str> = pic.marks.iter().map(|m| m.1.as_str()).collect();
        assert_eq!(marks, ["dwell 0.5 s", "M0 pause", "stopped here"]);
        // The dwell takes its time on the axis: the pause comes 0.5 s after it.
        assert!((pic.marks[1].0 - pic.marks[0].0 - 0.5).abs() < 1e-9);
    }
}
