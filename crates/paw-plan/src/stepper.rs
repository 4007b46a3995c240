//! Units to steps: microstepping, steps per unit, mm/inch, and drift-free incremental steps.

use crate::real::{finite, positive, Real};
use crate::PlanError;

/// A microstep divisor: a power of two from 1 (full step) to 256.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct Microstep(u16);

impl Microstep {
    /// Full stepping.
    pub const FULL: Self = Self(1);

    /// Validates a divisor; anything but 1, 2, 4, …, 256 is an error.
    pub fn new(divisor: u32) -> Result<Self, PlanError> {
        if divisor.is_power_of_two() && divisor <= 256 {
            Ok(Self(divisor as u16))
        } else {
            Err(PlanError::InvalidMicrostep { value: divisor })
        }
    }

    /// The divisor (microsteps per full step).
    pub fn divisor(self) -> u32 {
        u32::from(self.0)
    }

    /// log2 of the divisor: 0 for full step … 8 for 1/256 (the index a driver's MSx table uses).
    pub fn log2(self) -> u32 {
        self.0.trailing_zeros()
    }
}

/// The unit a length is written in; the planner works in millimetres.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum LengthUnit {
    /// Millimetres (G21).
    #[default]
    Millimetre,
    /// Inches (G20), 25.4 mm each.
    Inch,
}

impl LengthUnit {
    /// Millimetres per one of this unit.
    pub fn mm_per_unit<T: Real>(self) -> T {
        match self {
            Self::Millimetre => T::one(),
            Self::Inch => T::lit(25.4),
        }
    }

    /// Converts `x` of this unit to millimetres.
    pub fn to_mm<T: Real>(self, x: T) -> T {
        x * self.mm_per_unit()
    }
}

/// Steps per unit of one axis, microstepping included.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepScale<T> {
    steps_per_unit: T,
}

impl<T: Real> StepScale<T> {
    /// The common stepper's full-step angle, 1.8° (200 steps per revolution).
    pub const DEFAULT_DEGREES_PER_STEP: f64 = 1.8;

    /// A linear axis: `full_steps_per_unit` full steps per unit (mm), times the microstep divisor.
    pub fn linear(full_steps_per_unit: T, microstep: Microstep) -> Result<Self, PlanError> {
        let s = positive("steps per unit", full_steps_per_unit)?;
        Self::from_steps_per_unit(s * T::lit(f64::from(microstep.divisor())))
    }

    /// A rotary joint measured in degrees: `degrees_per_step` full-step angle, microstep divisor,
    /// and `gear_ratio` motor turns per joint turn.
    pub fn rotary(
        degrees_per_step: T,
        microstep: Microstep,
        gear_ratio: T,
    ) -> Result<Self, PlanError> {
        let deg = positive("degrees per step", degrees_per_step)?;
        let gear = positive("gear ratio", gear_ratio)?;
        Self::from_steps_per_unit(T::lit(f64::from(microstep.divisor())) * gear / deg)
    }

    /// A scale of exactly `steps_per_unit` (microsteps per unit).
    pub fn from_steps_per_unit(steps_per_unit: T) -> Result<Self, PlanError> {
        let steps_per_unit = positive("steps per unit", steps_per_unit)?;
        Ok(Self { steps_per_unit })
    }

    /// Microsteps per unit.
    pub fn steps_per_unit(&self) -> T {
        self.steps_per_unit
    }

    /// The step nearest to position `x` (units), `S = round(x · steps_per_unit)`.
    pub fn to_steps(&self, x: T) -> Result<i32, PlanError> {
        let x = finite("position", x)?;
        let s = (x * self.steps_per_unit).round();
        // i32::MAX is not exact in f32, so compare against 2^31 which is.
        let limit = T::lit(2_147_483_648.0);
        if s >= -limit && s < limit {
            s.to_i32()
                .ok_or(PlanError::StepsOutOfRange { value: x.wide() })
        } else {
            Err(PlanError::StepsOutOfRange { value: x.wide() })
        }
    }

    /// The position (units) of step `s`.
    pub fn to_units(&self, s: i32) -> T {
        T::lit(f64::from(s)) / self.steps_per_unit
    }
}

/// The seed's incremental stepping, `ds = S − S_current; S_current = S`, without drift.
///
/// Every update rounds the *absolute* position to a step, so the sum of all increments is always
/// exactly the step of the latest position, however many updates there were.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepTracker<T> {
    scale: StepScale<T>,
    current: i32,
}

impl<T: Real> StepTracker<T> {
    /// A tracker at step 0 (0 steps = position 0, as in the seed).
    pub fn new(scale: StepScale<T>) -> Self {
        Self { scale, current: 0 }
    }

    /// Steps to send for the axis to be at `position` now (negative: reverse). An invalid
    /// position is an error and changes nothing.
    pub fn update(&mut self, position: T) -> Result<i32, PlanError> {
        let s = self.scale.to_steps(position)?;
        let ds = s
            .checked_sub(self.current)
            .ok_or(PlanError::StepsOutOfRange {
                value: position.wide(),
            })?;
        self.current = s;
        Ok(ds)
    }

    /// The step the axis is at.
    pub fn current(&self) -> i32 {
        self.current
    }
}
