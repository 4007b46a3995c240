//! Real-time via-point streaming: the seed's joystick scheme.

use crate::poly::Cubic;
use crate::real::{finite, positive, Real};
use crate::sample::{State, Trajectory};
use crate::PlanError;

/// Follows via points that arrive in real time (e.g. from a joystick), for `N` axes.
///
/// Each new via point `(target, T_nav)` starts a cubic from the *current* desired position and
/// velocity to the target, reached `T_nav` later: the lag behind the input is at most `T_nav`,
/// and position and velocity stay continuous whenever a point arrives. Between points the
/// controller samples [`ViaStreamer::sample`] every `T_RTC`. After the last segment ends the
/// streamer holds the target at rest.
#[derive(Debug, Clone)]
pub struct ViaStreamer<T, const N: usize> {
    segments: Option<[Cubic<T>; N]>,
    hold: [T; N],
    end: T,
}

impl<T: Real, const N: usize> ViaStreamer<T, N> {
    /// A streamer at rest at `q0` from time `t0`.
    pub fn new(t0: T, q0: [T; N]) -> Result<Self, PlanError> {
        finite("t0", t0)?;
        for q in q0 {
            finite("q0", q)?;
        }
        Ok(Self {
            segments: None,
            hold: q0,
            end: t0,
        })
    }

    /// The desired state of every axis at `t`.
    pub fn sample(&self, t: T) -> [State<T>; N] {
        core::array::from_fn(|j| match &self.segments {
            Some(segs) if t < self.end => segs[j].eval(t.max(segs[j].start_time())),
            _ => State::rest(self.hold[j]),
        })
    }

    /// Accepts a via point at time `now`: reach `target` with velocity `end_velocity` at
    /// `now + t_nav`. Pass zero end velocities unless more points are expected soon: the
    /// streamer comes to rest at the end of a segment that no new point replaces.
    pub fn push(
        &mut self,
        now: T,
        target: [T; N],
        end_velocity: [T; N],
        t_nav: T,
    ) -> Result<(), PlanError> {
        let now = finite("now", now)?;
        let t_nav = positive("T_nav", t_nav)?;
        let current = self.sample(now);
        // Solve every axis before committing any: a bad point changes nothing.
        let mut next =
            [Cubic::new(now, now + t_nav, T::zero(), T::zero(), T::zero(), T::zero())?; N];
        for (j, seg) in next.iter_mut().enumerate() {
            *seg = Cubic::new(
                now,
                now + t_nav,
                current[j].q,
                target[j],
                current[j].qd,
                end_velocity[j],
            )?;
        }
        self.segments = Some(next);
        self.hold = target;
        self.end = now + t_nav;
        Ok(())
    }

    /// The time at which the current segment reaches its via point.
    pub fn segment_end(&self) -> T {
        self.end
    }
}
