//! Keypoint splines: piecewise cubics through keypoints, for one joint or `N` joints.

use heapless::Vec;

use crate::poly::Cubic;
use crate::real::{finite, Real};
use crate::sample::{State, Trajectory};
use crate::PlanError;

/// How the keypoint velocities are chosen.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SplineKind {
    /// Cubic Hermite: every keypoint velocity is given (the seed's example). C¹ only: the
    /// acceleration may jump at interior keypoints.
    Hermite,
    /// Clamped C² cubic spline: end velocities given, interior velocities solved so the
    /// acceleration is continuous (finite jerk, as the seed asks for).
    C2,
}

/// A piecewise cubic through at most `M` keypoints of one joint.
#[derive(Debug, Clone)]
pub struct KeypointSpline<T, const M: usize> {
    times: Vec<T, M>,
    segments: Vec<Cubic<T>, M>,
}

fn check_len(what: &'static str, given: usize, expected: usize) -> Result<(), PlanError> {
    if given == expected {
        Ok(())
    } else {
        Err(PlanError::LengthMismatch {
            what,
            given,
            expected,
        })
    }
}

impl<T: Real, const M: usize> KeypointSpline<T, M> {
    /// Builds the spline through `(times[i], q[i])`.
    ///
    /// `v` has one velocity per keypoint: all are used for [`SplineKind::Hermite`]; for
    /// [`SplineKind::C2`] only the first and last (the clamped end velocities) are.
    pub fn new(kind: SplineKind, times: &[T], q: &[T], v: &[T]) -> Result<Self, PlanError> {
        let m = times.len();
        if m < 2 {
            return Err(PlanError::TooFewKeypoints { given: m });
        }
        if m > M {
            return Err(PlanError::TooManyKeypoints {
                given: m,
                capacity: M,
            });
        }
        check_len("positions", q.len(), m)?;
        check_len("velocities", v.len(), m)?;
        for i in 0..m {
            finite("keypoint time", times[i])?;
            finite("keypoint position", q[i])?;
            finite("keypoint velocity", v[i])?;
            if i > 0 && times[i] <= times[i - 1] {
                return Err(PlanError::TimesNotIncreasing { index: i });
            }
        }
        let mut vel = [T::zero(); M];
        vel[..m].copy_from_slice(v);
        if kind == SplineKind::C2 {
            let mut scratch = [T::zero(); M];
            let mut rhs = [T::zero(); M];
            solve_c2_velocities(times, q, &mut vel[..m], &mut scratch[..m], &mut rhs[..m])?;
        }
        let mut spline = Self {
            times: Vec::new(),
            segments: Vec::new(),
        };
        for i in 0..m {
            // Capacity was checked above: m <= M.
            let _ = spline.times.push(times[i]);
            if i + 1 < m {
                let seg = Cubic::new(times[i], times[i + 1], q[i], q[i + 1], vel[i], vel[i + 1])?;
                let _ = spline.segments.push(seg);
            }
        }
        Ok(spline)
    }

    /// The keypoint times.
    pub fn times(&self) -> &[T] {
        &self.times
    }

    /// The `m − 1` cubic segments; their global coefficients form one layer of the seed's `A_kp`.
    pub fn segments(&self) -> &[Cubic<T>] {
        &self.segments
    }

    fn segment_at(&self, t: T) -> &Cubic<T> {
        let n = self.segments.len();
        let interior = &self.times[1..n];
        let i = interior.partition_point(|&k| k <= t);
        &self.segments[i.min(n - 1)]
    }
}

/// Solves the tridiagonal system for interior velocities that make `q̈` continuous
/// (docs/math.md, "C² keypoint spline"), by the Thomas algorithm. `v[0]` and `v[m−1]` are kept.
/// `c_prime` and `d_prime` are scratch of the same length as `v`.
fn solve_c2_velocities<T: Real>(
    times: &[T],
    q: &[T],
    v: &mut [T],
    c_prime: &mut [T],
    d_prime: &mut [T],
) -> Result<(), PlanError> {
    let m = v.len();
    if m < 3 || c_prime.len() < m || d_prime.len() < m {
        return Ok(());
    }
    let three = T::lit(3.0);
    let two = T::lit(2.0);
    for i in 1..m - 1 {
        let h0 = times[i] - times[i - 1];
        let h1 = times[i + 1] - times[i];
        let (lower, diag, upper) = (h1, two * (h0 + h1), h0);
        let mut rhs = three * (h1 * (q[i] - q[i - 1]) / h0 + h0 * (q[i + 1] - q[i]) / h1);
        if i == 1 {
            rhs = rhs - lower * v[0];
        }
        if i == m - 2 {
            rhs = rhs - upper * v[m - 1];
        }
        let (cp, dp) = if i == 1 {
            (upper / diag, rhs / diag)
        } else {
            let denom = diag - lower * c_prime[i - 1];
            (upper / denom, (rhs - lower * d_prime[i - 1]) / denom)
        };
        c_prime[i] = cp;
        d_prime[i] = dp;
    }
    // Back substitution.
    v[m - 2] = d_prime[m - 2];
    for i in (1..m - 2).rev() {
        v[i] = d_prime[i] - c_prime[i] * v[i + 1];
    }
    if v.iter().all(|x| x.is_finite()) {
        Ok(())
    } else {
        Err(PlanError::Overflow {
            what: "spline velocities",
        })
    }
}

impl<T: Real, const M: usize> Trajectory<T> for KeypointSpline<T, M> {
    type Point = State<T>;
    fn start_time(&self) -> T {
        self.times[0]
    }
    fn end_time(&self) -> T {
        self.times[self.times.len() - 1]
    }
    fn at(&self, t: T) -> State<T> {
        let t = t.max(self.start_time()).min(self.end_time());
        self.segment_at(t).eval(t)
    }
}

/// `N` joints sharing keypoint times, at most `M` keypoints: the seed's `A_kp`
/// (4 coefficients × (m−1) segments × n joints).
#[derive(Debug, Clone)]
pub struct JointSpline<T, const N: usize, const M: usize> {
    joints: [KeypointSpline<T, M>; N],
}

impl<T: Real, const N: usize, const M: usize> JointSpline<T, N, M> {
    /// Builds one spline per joint; `q[i]` and `v[i]` are the joint vectors at keypoint `i`.
    pub fn new(
        kind: SplineKind,
        times: &[T],
        q: &[[T; N]],
        v: &[[T; N]],
    ) -> Result<Self, PlanError> {
        check_len("positions", q.len(), times.len())?;
        check_len("velocities", v.len(), times.len())?;
        if times.len() > M {
            return Err(PlanError::TooManyKeypoints {
                given: times.len(),
                capacity: M,
            });
        }
        let mut joints = core::array::from_fn(|_| KeypointSpline {
            times: Vec::new(),
            segments: Vec::new(),
        });
        for (j, joint) in joints.iter_mut().enumerate() {
            let mut qj = [T::zero(); M];
            let mut vj = [T::zero(); M];
            for i in 0..times.len() {
                qj[i] = q[i][j];
                vj[i] = v[i][j];
            }
            let m = times.len();
            *joint = KeypointSpline::new(kind, times, &qj[..m], &vj[..m])?;
        }
        Ok(Self { joints })
    }

    /// The spline of joint `j`, if `j < N`.
    pub fn joint(&self, j: usize) -> Option<&KeypointSpline<T, M>> {
        self.joints.get(j)
    }
}

impl<T: Real, const N: usize, const M: usize> Trajectory<T> for JointSpline<T, N, M> {
    type Point = [State<T>; N];
    fn start_time(&self) -> T {
        self.joints.first().map_or(T::zero(), |s| s.start_time())
    }
    fn end_time(&self) -> T {
        self.joints.first().map_or(T::zero(), |s| s.end_time())
    }
    fn at(&self, t: T) -> [State<T>; N] {
        core::array::from_fn(|j| self.joints[j].at(t))
    }
}
