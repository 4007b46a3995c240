//! G2/G3 arcs as chords within a tolerance, helical when the third axis moves.

/// The smallest arc radius, mm: the 1 µm a board resolves.
pub const MIN_RADIUS: f64 = 0.001;
/// The most chords one arc becomes.
pub const MAX_CHORDS: usize = 10_000;

/// An arc in the selected plane: `a`, `b` are the plane's axes, `c` the one normal to it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Arc {
    /// Start point (a, b).
    pub start: [f64; 2],
    /// End point (a, b).
    pub end: [f64; 2],
    /// Centre (a, b).
    pub center: [f64; 2],
    /// Clockwise (G2) or counter-clockwise (G3), seen from the positive normal axis.
    pub clockwise: bool,
}

impl Arc {
    /// The centre of an `R`-form arc: `r > 0` takes the shorter way, `r < 0` the longer.
    pub fn center_from_radius(
        start: [f64; 2],
        end: [f64; 2],
        r: f64,
        clockwise: bool,
    ) -> Result<[f64; 2], String> {
        let (dx, dy) = (end[0] - start[0], end[1] - start[1]);
        let d = dx.hypot(dy);
        if d < 1e-9 {
            return Err("an R arc needs an end point different from its start (use I/J/K for a full circle)".into());
        }
        let h2 = r * r - d * d / 4.0;
        if h2 < -1e-9 * r * r {
            return Err(format!(
                "radius {} is too small for a chord of {d:.4}",
                r.abs()
            ));
        }
        let h = h2.max(0.0).sqrt();
        // Offset from the chord midpoint, to the right of the travel direction for CW short arcs.
        let sign = if clockwise == (r > 0.0) { 1.0 } else { -1.0 };
        let (mx, my) = (start[0] + dx / 2.0, start[1] + dy / 2.0);
        Ok([mx + sign * h * dy / d, my - sign * h * dx / d])
    }

    /// Radius from the centre to the start.
    pub fn radius(&self) -> f64 {
        (self.start[0] - self.center[0]).hypot(self.start[1] - self.center[1])
    }

    /// Signed sweep angle in radians (negative clockwise); a full circle when start = end.
    pub fn sweep(&self) -> f64 {
        let a0 = (self.start[1] - self.center[1]).atan2(self.start[0] - self.center[0]);
        let a1 = (self.end[1] - self.center[1]).atan2(self.end[0] - self.center[0]);
        let mut s = a1 - a0;
        let tau = std::f64::consts::TAU;
        if self.clockwise {
            if s >= -1e-12 {
                s -= tau;
            }
        } else if s <= 1e-12 {
            s += tau;
        }
        s
    }

    /// Checks that the end lies on the circle through the start (within 0.002 mm or 0.1 %).
    pub fn check(&self) -> Result<(), String> {
        let r0 = self.radius();
        let r1 = (self.end[0] - self.center[0]).hypot(self.end[1] - self.center[1]);
        if !(r0 >= MIN_RADIUS) {
            return Err(format!(
                "arc radius {r0:.6} mm is below the {MIN_RADIUS} mm a board can resolve"
            ));
        }
        if (r0 - r1).abs() > 0.002_f64.max(r0 * 1e-3) {
            return Err(format!(
                "arc end is not on the circle: radius {r0:.4} at the start, {r1:.4} at the end"
            ));
        }
        Ok(())
    }

    /// The chord end points (excluding the start, including the end) such that no chord strays
    /// more than `tolerance` from the arc. Each point is (a, b, fraction of the sweep). More
    /// than [`MAX_CHORDS`] chords is an error that says so (checked before any is made).
    pub fn chords(&self, tolerance: f64) -> Result<Vec<([f64; 2], f64)>, String> {
        let r = self.radius();
        if !(r >= MIN_RADIUS) || !r.is_finite() {
            return Err(format!("arc radius {r} mm is not usable"));
        }
        let sweep = self.sweep();
        let tol = tolerance.max(1e-6).min(r);
        // A chord of angle θ deviates r(1 − cos θ/2) from the arc.
        let theta = 2.0 * (1.0 - tol / r).acos();
        let needed = (sweep.abs() / theta).ceil();
        if !(needed <= MAX_CHORDS as f64) {
            return Err(format!(
                "this arc (radius {r:.3} mm) needs {needed:.0} chords at arc_tolerance {tolerance} \
                 mm; paw makes at most {MAX_CHORDS} per arc"
            ));
        }
        let n = (needed as usize).max(1);
        let a0 = (self.start[1] - self.center[1]).atan2(self.start[0] - self.center[0]);
        Ok((1..=n)
            .map(|i| {
                let f = i as f64 / n as f64;
                if i == n {
                    return (self.end, 1.0);
                }
                let a = a0 + sweep * f;
                (
                    [self.center[0] + r * a.cos(), self.center[1] + r * a.sin()],
                    f,
                )
            })
            .collect())
    }
}
