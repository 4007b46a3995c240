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
    let mut b = TimelineBuilder::default();
    for step in &job.steps {
        b.push(step);
    }
    b.finish(stopped_at)
}

/// The most points a picture's path keeps, and each of its time series: beyond it, points
/// closer than a growing distance (time span) are merged — far below what 1 500 pixels show.
pub const MAX_POINTS: usize = 20_000;
/// The most marks on the time axis.
pub const MAX_MARKS: usize = 500;

/// A [`Timeline`] built a step at a time as a job streams, reduced as it grows so that it
/// stays within [`MAX_POINTS`] whatever the job's length.
#[derive(Debug, Clone, Default)]
pub struct TimelineBuilder {
    pic: Timeline,
    t: f64,
    /// Path points closer than this to the last one kept are dropped, mm.
    tolerance: f64,
    path_points: usize,
    /// Time series keep their lowest and highest value per span of this length, s.
    span: f64,
    marks_dropped: usize,
}

impl TimelineBuilder {
    /// Lays out one more step.
    pub fn push(&mut self, step: &Step) {
        let t = self.t;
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
                let (from, to) = ((m.from[0], m.from[1]), (m.to[0], m.to[1]));
                match self.pic.paths.last_mut() {
                    Some((k, pts)) if *k == kind => {
                        if pts.len() < 2 || far(pts[pts.len() - 2], to, self.tolerance) {
                            pts.push(to);
                            self.path_points += 1;
                        } else if let Some(last) = pts.last_mut() {
                            *last = to;
                        }
                    }
                    _ => {
                        self.pic.paths.push((kind, vec![from, to]));
                        self.path_points += 2;
                    }
                }
                if let Some(prof) = p.profile() {
                    let d = prof.end_time();
                    for i in 0..=20 {
                        let s = d * f64::from(i) / 20.0;
                        let f = if d > 0.0 { s / d } else { 1.0 };
                        self.pic.speed.push((t + s, prof.at(s).qd));
                        self.pic
                            .z
                            .push((t + s, m.from[2] + (m.to[2] - m.from[2]) * f));
                    }
                    self.t += d;
                }
            }
            Step::Send(Command::Dwell { ms }, None) => {
                let d = paw_proto::units::Milli(*ms).to_f64();
                self.pic.speed.extend([(t, 0.0), (t + d, 0.0)]);
                self.mark(t, format!("dwell {} s", seconds(d)));
                self.t += d;
            }
            Step::Pause { .. } => self.mark(t, "M0 pause".into()),
            Step::Cycle { command, .. } => {
                let what = match command {
                    Command::Home(_) => "homing",
                    _ => "probe",
                };
                self.mark(t, what.into());
            }
            _ => {}
        }
        self.reduce();
    }

    /// The timeline, with where the job was stopped (planned time) when it was.
    pub fn finish(mut self, stopped_at: Option<f64>) -> Timeline {
        if self.marks_dropped > 0 {
            let n = self.marks_dropped;
            self.pic.marks.push((self.t, format!("… {n} more marks")));
        }
        if let Some(at) = stopped_at {
            self.pic.marks.push((at, "stopped here".into()));
        }
        self.pic
    }

    fn mark(&mut self, t: f64, what: String) {
        if self.pic.marks.len() < MAX_MARKS {
            self.pic.marks.push((t, what));
        } else {
            self.marks_dropped += 1;
        }
    }

    /// Keeps the path and the series within [`MAX_POINTS`].
    fn reduce(&mut self) {
        if self.path_points > MAX_POINTS {
            let (x0, x1, y0, y1) = self
                .pic
                .paths
                .iter()
                .flat_map(|p| &p.1)
                .fold((f64::MAX, f64::MIN, f64::MAX, f64::MIN), |b, p| {
                    (b.0.min(p.0), b.1.max(p.0), b.2.min(p.1), b.3.max(p.1))
                });
            let size = (x1 - x0).max(y1 - y0).max(1e-9);
            self.tolerance = (self.tolerance * 2.0).max(size / MAX_POINTS as f64);
            let tol = self.tolerance;
            for (_, pts) in &mut self.pic.paths {
                *pts = thin(pts, tol);
            }
            // Whole stretches shorter than the tolerance cannot be seen.
            let n = self.pic.paths.len();
            let mut i = 0;
            self.pic.paths.retain(|(_, pts)| {
                i += 1;
                i == n || pts.len() > 2 || far(pts[0], pts[pts.len() - 1], tol)
            });
            self.path_points = self.pic.paths.iter().map(|p| p.1.len()).sum();
        }
        if self.pic.speed.len() > MAX_POINTS || self.pic.z.len() > MAX_POINTS {
            let t0 = self.pic.speed.first().map_or(0.0, |p| p.0);
            let spread = (self.t - t0).max(1e-9);
            self.span = (self.span * 2.0).max(4.0 * spread / MAX_POINTS as f64);
            self.pic.speed = extremes(&self.pic.speed, self.span);
            self.pic.z = extremes(&self.pic.z, self.span);
        }
    }
}

fn far(a: (f64, f64), b: (f64, f64), tol: f64) -> bool {
    (a.0 - b.0).abs() > tol || (a.1 - b.1).abs() > tol
}

/// A polyline without the points closer than `tol` to the last one kept (the ends stay).
fn thin(pts: &[(f64, f64)], tol: f64) -> Vec<(f64, f64)> {
    let mut out: Vec<(f64, f64)> = Vec::with_capacity(pts.len() / 2 + 2);
    for (i, &p) in pts.iter().enumerate() {
        if i == 0 || i == pts.len() - 1 || far(out[out.len() - 1], p, tol) {
            out.push(p);
        }
    }
    out
}

/// A time series as its lowest and highest value in each span of `span` seconds, in time
/// order (peaks survive; the line drawn through them is what the pixels would show).
fn extremes(series: &[(f64, f64)], span: f64) -> Vec<(f64, f64)> {
    let mut out = Vec::with_capacity(series.len() / 2 + 2);
    let mut i = 0;
    while i < series.len() {
        let bucket = (series[i].0 / span).floor();
        let mut j = i;
        let (mut lo, mut hi) = (i, i);
        while j < series.len() && (series[j].0 / span).floor() == bucket {
            if series[j].1 < series[lo].1 {
                lo = j;
            }
            if series[j].1 > series[hi].1 {
                hi = j;
            }
            j += 1;
        }
        let (a, b) = (lo.min(hi), lo.max(hi));
        out.push(series[a]);
        if b != a {
            out.push(series[b]);
        }
        i = j;
    }
    out
}

/// A duration as a label gives it: to the millisecond, without trailing zeros (a 250 ms dwell
/// is "0.25", not "0.2").
fn seconds(d: f64) -> String {
    let s = format!("{d:.3}");
    s.trim_end_matches('0').trim_end_matches('.').to_string()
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
        assert_eq!(
            seconds(0.25),
            "0.25",
            "weld.gcode's dwells were labelled 0.2 s"
        );
        assert_eq!(seconds(2.0), "2");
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

    #[test]
    fn a_long_job_stays_within_the_point_limit_and_keeps_its_extent_and_its_top_speed() {
        let cfg = MachineConfig::default();
        let mut text = String::from("G1 F6000\n");
        for i in 0..30_000 {
            let x = (i % 500) as f64 * 0.2;
            let y = (i / 500) as f64 * 0.5;
            text.push_str(&format!("G1 X{x:.1} Y{y:.1}\n"));
        }
        let j = job::build(&parse_program("t.gcode", &text, &cfg), &cfg, 200_000);
        let whole_top = j.moves().map(|p| p.v_max).fold(0.0, f64::max);
        let pic = timeline(&j, None);
        let pts: usize = pic.paths.iter().map(|p| p.1.len()).sum();
        assert!(
            pts <= MAX_POINTS && pic.speed.len() <= MAX_POINTS,
            "{pts} {}",
            pic.speed.len()
        );
        let xs = pic.paths.iter().flat_map(|p| &p.1).map(|p| p.0);
        assert_eq!(xs.fold(0.0, f64::max), 99.8, "the far edge stays");
        let top = pic.speed.iter().map(|p| p.1).fold(0.0, f64::max);
        assert!(
            (top - whole_top).abs() < 1e-6 * whole_top,
            "{top} {whole_top}"
        );
        let end = pic.speed.last().unwrap().0;
        assert!(
            (end - j.planned_duration()).abs() < 1e-6,
            "the last sample stays"
        );
    }
}
