//! The trajectory abstraction and the controller-rate sampler.

use crate::real::{positive, Real};
use crate::PlanError;

/// The controller update rate proposed by the seed notes, in Hz.
pub const DEFAULT_RATE_HZ: f64 = 300.0;

/// Position and its first three time derivatives at one instant.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct State<T> {
    /// Position `q`.
    pub q: T,
    /// Velocity `q̇`.
    pub qd: T,
    /// Acceleration `q̈`.
    pub qdd: T,
    /// Jerk `q⃛` (zero for piecewise-constant acceleration).
    pub jerk: T,
}

impl<T: Real> State<T> {
    /// A state at rest at position `q`.
    pub fn rest(q: T) -> Self {
        Self {
            q,
            qd: T::zero(),
            qdd: T::zero(),
            jerk: T::zero(),
        }
    }
}

/// Anything that has a start time, an end time and a state at every time in between.
///
/// `at` accepts any `t`: before the start it returns the start state, after the end the end
/// state (a trajectory holds its end points; it never extrapolates a polynomial).
pub trait Trajectory<T: Real> {
    /// What one evaluation yields: a [`State`] for one joint, an array for several.
    type Point: Copy;
    /// The first time of the trajectory.
    fn start_time(&self) -> T;
    /// The last time of the trajectory.
    fn end_time(&self) -> T;
    /// The state at `t`, clamped into `[start_time, end_time]`.
    fn at(&self, t: T) -> Self::Point;
    /// The duration `end_time − start_time`.
    fn duration(&self) -> T {
        self.end_time() - self.start_time()
    }
}

/// Walks a trajectory at a fixed rate: `t_k = t_start + k / rate` for every `t_k` before the end,
/// then the end time exactly.
///
/// Times are computed from the sample index, never accumulated, so they do not drift.
#[derive(Debug, Clone)]
pub struct Sampler<'a, T: Real, P: Trajectory<T> + ?Sized> {
    traj: &'a P,
    dt: T,
    k: u64,
    done: bool,
}

impl<'a, T: Real, P: Trajectory<T> + ?Sized> Sampler<'a, T, P> {
    /// Samples `traj` at `rate_hz` samples per second.
    pub fn new(traj: &'a P, rate_hz: T) -> Result<Self, PlanError> {
        let rate = positive("rate", rate_hz)?;
        let dt = T::one() / rate;
        if !dt.is_finite() || dt <= T::zero() {
            return Err(PlanError::Overflow {
                what: "sample period",
            });
        }
        Ok(Self {
            traj,
            dt,
            k: 0,
            done: false,
        })
    }

    /// The sample period `1 / rate`.
    pub fn period(&self) -> T {
        self.dt
    }
}

impl<T: Real, P: Trajectory<T> + ?Sized> Iterator for Sampler<'_, T, P> {
    type Item = (T, P::Point);

    fn next(&mut self) -> Option<Self::Item> {
        if self.done {
            return None;
        }
        let (t0, t1) = (self.traj.start_time(), self.traj.end_time());
        // The start always comes first, however short the motion (a move of 1e-150 s still
        // has its t = t0 row, then its end).
        if self.k == 0 {
            self.k = 1;
            self.done = !(t1 > t0);
            return Some((t0, self.traj.at(t0)));
        }
        // A tolerance of a millionth of a period keeps a sample that lands on the end time (up to
        // rounding) from appearing twice.
        let t = t0 + T::lit(self.k as f64) * self.dt;
        let t = if t < t1 - self.dt * T::lit(1e-6) && t.is_finite() {
            self.k += 1;
            t
        } else {
            self.done = true;
            t1
        };
        Some((t, self.traj.at(t)))
    }
}
