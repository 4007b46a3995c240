//! The planner's typed errors.

use core::fmt;

/// Why a profile, spline, controller or conversion could not be built.
///
/// Every variant names the quantity (or constraint) that failed, so a CLI can point at the
/// argument responsible.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub enum PlanError {
    /// An input was NaN or infinite.
    NonFinite {
        /// Which input.
        what: &'static str,
    },
    /// An input that must be strictly positive was zero or negative.
    NotPositive {
        /// Which input.
        what: &'static str,
        /// The offending value.
        value: f64,
    },
    /// The LSPB blend fraction was outside (0, 0.5].
    BlendOutOfRange {
        /// The offending fraction.
        value: f64,
    },
    /// The cruise velocity cannot cover the distance in the given duration.
    VelocityTooLow {
        /// The given velocity.
        value: f64,
        /// The velocity must exceed this (|D|/tf).
        min: f64,
    },
    /// The cruise velocity leaves no room for the blends in the given duration.
    VelocityTooHigh {
        /// The given velocity.
        value: f64,
        /// The velocity may be at most this (2|D|/tf).
        max: f64,
    },
    /// The acceleration cannot cover the distance in the given duration.
    AccelTooLow {
        /// The given acceleration.
        value: f64,
        /// The acceleration must be at least this (4|D|/tf²).
        min: f64,
    },
    /// A duration shorter than the fastest profile the limits allow.
    DurationTooShort {
        /// The given duration.
        value: f64,
        /// The shortest possible.
        min: f64,
    },
    /// A target state beyond a limit (a velocity or an acceleration the profile may not end
    /// on).
    OutsideLimits {
        /// Which quantity.
        what: &'static str,
        /// The given value.
        value: f64,
        /// Its limit.
        limit: f64,
    },
    /// No profile of the solver's families met the target (a solver defect, never expected
    /// for valid input: reported, never a panic).
    NoProfile,
    /// A spline needs at least two keypoints.
    TooFewKeypoints {
        /// How many were given.
        given: usize,
    },
    /// More keypoints than the fixed capacity.
    TooManyKeypoints {
        /// How many were given.
        given: usize,
        /// The capacity of the spline type.
        capacity: usize,
    },
    /// Keypoint times must increase strictly.
    TimesNotIncreasing {
        /// Index of the first keypoint whose time is not after its predecessor's.
        index: usize,
    },
    /// Two input arrays that must have equal lengths do not.
    LengthMismatch {
        /// Which array.
        what: &'static str,
        /// Its length.
        given: usize,
        /// The length it must have.
        expected: usize,
    },
    /// A microstep divisor that is not a power of two in 1..=256.
    InvalidMicrostep {
        /// The offending divisor.
        value: u32,
    },
    /// A position whose step count does not fit the step counter.
    StepsOutOfRange {
        /// The position in units.
        value: f64,
    },
    /// A limit pair with `min >= max`.
    EmptyRange {
        /// Which limit pair.
        what: &'static str,
    },
    /// A pose the arm cannot reach: its wrist is outside the annulus the links span.
    Unreachable {
        /// Distance of the wrist from the base.
        distance: f64,
        /// Closest reachable distance.
        min: f64,
        /// Farthest reachable distance.
        max: f64,
    },
    /// A singular pose: the Jacobian's determinant is (nearly) zero.
    Singular {
        /// The determinant.
        det: f64,
    },
    /// An iterative solver did not converge.
    NotConverged {
        /// Remaining error.
        error: f64,
    },
    /// A computed coefficient overflowed (inputs too extreme for the scalar type).
    Overflow {
        /// What overflowed.
        what: &'static str,
    },
}

impl fmt::Display for PlanError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Self::NonFinite { what } => write!(f, "{what} must be a finite number"),
            Self::NotPositive { what, value } => {
                write!(f, "{what} must be greater than zero (got {value})")
            }
            Self::BlendOutOfRange { value } => {
                write!(f, "blend fraction must be in (0, 0.5] (got {value})")
            }
            Self::VelocityTooLow { value, min } => write!(
                f,
                "velocity {value} is too low to cover the distance in time: it must exceed {min}"
            ),
            Self::VelocityTooHigh { value, max } => write!(
                f,
                "velocity {value} is too high for the duration: it may be at most {max}"
            ),
            Self::AccelTooLow { value, min } => write!(
                f,
                "acceleration {value} is too low to cover the distance in time: it must be at least {min}"
            ),
            Self::DurationTooShort { value, min } => write!(
                f,
                "duration {value} is shorter than the limits allow: it must be at least {min}"
            ),
            Self::OutsideLimits { what, value, limit } => {
                write!(f, "{what} {value} is beyond its limit {limit}")
            }
            Self::NoProfile => f.write_str("no jerk-limited profile found for these states"),
            Self::TooFewKeypoints { given } => {
                write!(f, "a spline needs at least 2 keypoints (got {given})")
            }
            Self::TooManyKeypoints { given, capacity } => {
                write!(f, "{given} keypoints exceed the capacity of {capacity}")
            }
            Self::TimesNotIncreasing { index } => write!(
                f,
                "keypoint times must increase strictly (keypoint {index} is not after keypoint {})",
                index.saturating_sub(1)
            ),
            Self::LengthMismatch {
                what,
                given,
                expected,
            } => write!(f, "{what} has {given} entries, expected {expected}"),
            Self::InvalidMicrostep { value } => write!(
                f,
                "microstep divisor {value} is not one of 1, 2, 4, 8, 16, 32, 64, 128, 256"
            ),
            Self::StepsOutOfRange { value } => {
                write!(f, "position {value} is beyond the step counter's range")
            }
            Self::EmptyRange { what } => write!(f, "{what}: the minimum must be below the maximum"),
            Self::Overflow { what } => write!(f, "{what} overflowed: inputs too extreme"),
            Self::Unreachable { distance, min, max } => write!(
                f,
                "unreachable: the wrist would be {distance:.3} from the base, the arm reaches {min:.3} to {max:.3}"
            ),
            Self::Singular { det } => write!(f, "singular pose (det J = {det:.3e})"),
            Self::NotConverged { error } => write!(f, "inverse kinematics did not converge (error {error:.3e})"),
        }
    }
}

impl core::error::Error for PlanError {}
