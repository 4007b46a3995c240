//! Cubic and quintic polynomial segments.

use crate::real::{finite, positive, Real};
use crate::sample::{State, Trajectory};
use crate::PlanError;

/// Evaluates `Σ c[i] τ^i` and its first three derivatives by Horner's rule.
fn horner<T: Real, const K: usize>(c: &[T; K], tau: T) -> State<T> {
    // p1 = p', p2 = p''/2, p3 = p'''/6 accumulate alongside p.
    let (mut p, mut p1, mut p2, mut p3) = (T::zero(), T::zero(), T::zero(), T::zero());
    for &ci in c.iter().rev() {
        p3 = p3 * tau + p2;
        p2 = p2 * tau + p1;
        p1 = p1 * tau + p;
        p = p * tau + ci;
    }
    State {
        q: p,
        qd: p1,
        qdd: T::lit(2.0) * p2,
        jerk: T::lit(6.0) * p3,
    }
}

/// Expands local coefficients in `τ = t − t0` into global coefficients in `t`
/// (binomial expansion), the form of the seed's 4×4 and 6×6 matrix solutions.
fn to_global<T: Real, const K: usize>(c: &[T; K], t0: T) -> [T; K] {
    let mut g = [T::zero(); K];
    for (k, &ck) in c.iter().enumerate() {
        // c_k (t − t0)^k = c_k Σ_j C(k, j) t^j (−t0)^(k−j)
        let mut binom = T::one();
        for j in (0..=k).rev() {
            let pow = (-t0).powi((k - j) as i32);
            g[j] = g[j] + ck * binom * pow;
            // C(k, j−1) = C(k, j) · j / (k − j + 1)
            binom = binom * T::lit(j as f64) / T::lit((k - j + 1) as f64);
        }
    }
    g
}

fn all_finite<T: Real, const K: usize>(what: &'static str, c: &[T; K]) -> Result<(), PlanError> {
    if c.iter().all(|x| x.is_finite()) {
        Ok(())
    } else {
        Err(PlanError::Overflow { what })
    }
}

/// A polynomial `q(τ) = Σ c_k τ^k` of `K` coefficients on `[t0, t1]`, in local time
/// `τ = t − t0`. [`Cubic`] and [`Quintic`] are its two instances; they share evaluation,
/// coefficients and the [`Trajectory`] implementation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Polynomial<T, const K: usize> {
    t0: T,
    t1: T,
    c: [T; K],
}

/// A cubic on `[t0, t1]` meeting position and velocity at both ends.
pub type Cubic<T> = Polynomial<T, 4>;

/// A quintic on `[t0, t1]` meeting position, velocity and acceleration at both ends.
pub type Quintic<T> = Polynomial<T, 6>;

impl<T: Real, const K: usize> Polynomial<T, K> {
    /// The polynomial at any `t` (no clamping: outside `[t0, t1]` it extrapolates).
    pub fn eval(&self, t: T) -> State<T> {
        horner(&self.c, t - self.t0)
    }

    /// Coefficients in local time `τ = t − t0`, lowest order first.
    pub fn local_coefficients(&self) -> [T; K] {
        self.c
    }

    /// Coefficients in global time `t` — the seed's `[a0 a1 …]` from its 4×4 (cubic) or 6×6
    /// (quintic) inverse.
    pub fn global_coefficients(&self) -> [T; K] {
        to_global(&self.c, self.t0)
    }
}

impl<T: Real, const K: usize> Trajectory<T> for Polynomial<T, K> {
    type Point = State<T>;
    fn start_time(&self) -> T {
        self.t0
    }
    fn end_time(&self) -> T {
        self.t1
    }
    fn at(&self, t: T) -> State<T> {
        self.eval(t.max(self.t0).min(self.t1))
    }
}

impl<T: Real> Polynomial<T, 4> {
    /// Solves the cubic with `q(t0) = q0`, `q(t1) = q1`, `q̇(t0) = v0`, `q̇(t1) = v1`.
    pub fn new(t0: T, t1: T, q0: T, q1: T, v0: T, v1: T) -> Result<Self, PlanError> {
        let t0 = finite("t0", t0)?;
        let t1 = finite("t1", t1)?;
        let (q0, q1) = (finite("q0", q0)?, finite("q1", q1)?);
        let (v0, v1) = (finite("v0", v0)?, finite("v1", v1)?);
        let h = positive("duration t1 - t0", t1 - t0)?;
        let d = q1 - q0;
        let two = T::lit(2.0);
        let three = T::lit(3.0);
        let c = [
            q0,
            v0,
            (three * d / h - two * v0 - v1) / h,
            (v0 + v1 - two * d / h) / (h * h),
        ];
        all_finite("cubic coefficients", &c)?;
        Ok(Self { t0, t1, c })
    }
}

/// Boundary state of one end of a quintic: position, velocity, acceleration.
type Ends<T> = (T, T, T);

impl<T: Real> Polynomial<T, 6> {
    /// Solves the quintic with `(q, q̇, q̈)` equal to `start` at `t0` and `end` at `t1`.
    pub fn new(t0: T, t1: T, start: Ends<T>, end: Ends<T>) -> Result<Self, PlanError> {
        let t0 = finite("t0", t0)?;
        let t1 = finite("t1", t1)?;
        let (q0, v0, a0) = (
            finite("q0", start.0)?,
            finite("v0", start.1)?,
            finite("a0", start.2)?,
        );
        let (q1, v1, a1) = (
            finite("q1", end.0)?,
            finite("v1", end.1)?,
            finite("a1", end.2)?,
        );
        let h = positive("duration t1 - t0", t1 - t0)?;
        let d = q1 - q0;
        let n = |x: f64| T::lit(x);
        let (h2, h3) = (h * h, h * h * h);
        let c = [
            q0,
            v0,
            a0 / n(2.0),
            (n(20.0) * d - (n(8.0) * v1 + n(12.0) * v0) * h - (n(3.0) * a0 - a1) * h2)
                / (n(2.0) * h3),
            (n(-30.0) * d + (n(14.0) * v1 + n(16.0) * v0) * h + (n(3.0) * a0 - n(2.0) * a1) * h2)
                / (n(2.0) * h3 * h),
            (n(12.0) * d - n(6.0) * (v1 + v0) * h + (a1 - a0) * h2) / (n(2.0) * h3 * h2),
        ];
        all_finite("quintic coefficients", &c)?;
        Ok(Self { t0, t1, c })
    }
}
