//! The scalar type the planner is generic over.

use core::fmt::Debug;
use num_traits::Float;

/// A floating-point scalar: `f32` on the MCU, `f64` on the host.
///
/// `num_traits::Float` (backed by `libm` in `no_std`) supplies the arithmetic; this trait adds
/// lossless-enough conversion from `f64` literals and back, for constants and error reports.
pub trait Real: Float + Debug + Default + 'static {
    /// Converts an `f64` constant to this type (rounding to nearest for `f32`).
    fn lit(x: f64) -> Self;
    /// Widens this value to `f64` (exact for both implementations).
    fn wide(self) -> f64;
}

impl Real for f32 {
    #[inline]
    fn lit(x: f64) -> Self {
        x as f32
    }
    #[inline]
    fn wide(self) -> f64 {
        f64::from(self)
    }
}

impl Real for f64 {
    #[inline]
    fn lit(x: f64) -> Self {
        x
    }
    #[inline]
    fn wide(self) -> f64 {
        self
    }
}

/// Returns `Err(PlanError::NonFinite)` naming `what` unless `x` is finite.
pub(crate) fn finite<T: Real>(what: &'static str, x: T) -> Result<T, crate::PlanError> {
    if x.is_finite() {
        Ok(x)
    } else {
        Err(crate::PlanError::NonFinite { what })
    }
}

/// Returns `x` if it is finite and strictly positive, else the matching error naming `what`.
pub(crate) fn positive<T: Real>(what: &'static str, x: T) -> Result<T, crate::PlanError> {
    let x = finite(what, x)?;
    if x > T::zero() {
        Ok(x)
    } else {
        Err(crate::PlanError::NotPositive {
            what,
            value: x.wide(),
        })
    }
}
