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
    ) -> Result<[f64; 2], ArcError> {
        let (dx, dy) = (end[0] - start[0], end[1] - start[1]);
        let d = dx.hypot(dy);
        if d < 1e-9 {
            return Err(ArcError::RInPlace);
        }
        let h2 = r * r - d * d / 4.0;
        if h2 < -1e-9 * r * r {
            return Err(ArcError::RadiusTooSmall {
                radius: r.abs(),
                chord: d,
            });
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
    pub fn check(&self) -> Result<(), ArcError> {
        let r0 = self.radius();
        let r1 = (self.end[0] - self.center[0]).hypot(self.end[1] - self.center[1]);
        if !(r0 >= MIN_RADIUS) {
            return Err(ArcError::TooSmall { radius: r0 });
        }
        if (r0 - r1).abs() > 0.002_f64.max(r0 * 1e-3) {
            return Err(ArcError::OffCircle { start: r0, end: r1 });
        }
        Ok(())
    }

    /// The chord end points (excluding the start, including the end) such that no chord strays
    /// more than `tolerance` from the arc. Each point is (a, b, fraction of the sweep). More
    /// than [`MAX_CHORDS`] chords is an error that says so (checked before any is made).
    pub fn chords(&self, tolerance: f64) -> Result<Vec<([f64; 2], f64)>, ArcError> {
        Ok(self.chord_points(tolerance)?.collect())
    }

    /// [`Arc::chords`] one at a time, made as they are asked for.
    pub fn chord_points(&self, tolerance: f64) -> Result<Chords, ArcError> {
        let r = self.radius();
        if !(r >= MIN_RADIUS) || !r.is_finite() {
            return Err(ArcError::Unusable { radius: r });
        }
        let sweep = self.sweep();
        // The config refuses tolerances outside its range; a caller's own is held to it too.
        let tol = tolerance
            .clamp(
                *crate::config::ARC_TOLERANCE.start(),
                *crate::config::ARC_TOLERANCE.end(),
            )
            .min(r);
        // A chord of angle θ deviates r(1 − cos θ/2) from the arc.
        let theta = 2.0 * (1.0 - tol / r).acos();
        let needed = (sweep.abs() / theta).ceil();
        if !(needed <= MAX_CHORDS as f64) {
            return Err(ArcError::TooManyChords {
                radius: r,
                needed,
                tolerance,
            });
        }
        Ok(Chords {
            arc: *self,
            r,
            a0: (self.start[1] - self.center[1]).atan2(self.start[0] - self.center[0]),
            sweep,
            n: (needed as usize).max(1),
            i: 0,
        })
    }
}

/// An arc's chord end points, one at a time ([`Arc::chord_points`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Chords {
    arc: Arc,
    r: f64,
    a0: f64,
    sweep: f64,
    n: usize,
    i: usize,
}

impl Iterator for Chords {
    type Item = ([f64; 2], f64);

    fn next(&mut self) -> Option<Self::Item> {
        if self.i >= self.n {
            return None;
        }
        self.i += 1;
        let (i, n) = (self.i, self.n);
        if i == n {
            return Some((self.arc.end, 1.0));
        }
        let f = i as f64 / n as f64;
        let a = self.a0 + self.sweep * f;
        let c = self.arc.center;
        Some(([c[0] + self.r * a.cos(), c[1] + self.r * a.sin()], f))
    }
}

/// Why an arc cannot be made into chords.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum ArcError {
    /// An `R` arc that ends where it starts: no one circle through the two.
    #[error("an R arc needs an end point different from its start (use I/J/K for a full circle)")]
    RInPlace,
    /// An `R` arc whose radius cannot span its chord.
    #[error("radius {radius} is too small for a chord of {chord:.4}")]
    RadiusTooSmall {
        /// The radius, mm.
        radius: f64,
        /// The chord from start to end, mm.
        chord: f64,
    },
    /// Its radius is below what a board resolves.
    #[error("arc radius {radius:.6} mm is below the {MIN_RADIUS} mm a board can resolve")]
    TooSmall {
        /// The radius at the start, mm.
        radius: f64,
    },
    /// Its end is not on the circle through its start.
    #[error("arc end is not on the circle: radius {start:.4} at the start, {end:.4} at the end")]
    OffCircle {
        /// The radius at the start, mm.
        start: f64,
        /// The end's distance from the centre, mm.
        end: f64,
    },
    /// Its radius is not a usable number.
    #[error("arc radius {radius} mm is not usable")]
    Unusable {
        /// The radius, mm.
        radius: f64,
    },
    /// It would take more chords than paw makes of one arc.
    #[error(
        "this arc (radius {radius:.3} mm) needs {needed:.0} chords at arc_tolerance {tolerance} mm; \
         paw makes at most {MAX_CHORDS} per arc"
    )]
    TooManyChords {
        /// The radius, mm.
        radius: f64,
        /// The chords it needs.
        needed: f64,
        /// The arc tolerance asked for, mm.
        tolerance: f64,
    },
}
