//! # paw-plan — the trajectory math of paw
//!
//! `#![no_std]`, no allocator, generic over `f32` (firmware) and `f64` (host) through [`Real`].
//! Every constructor validates its input and returns a typed [`PlanError`]; nothing here panics
//! on any input, finite or not.
//!
//! - [`Cubic`] and [`Quintic`] polynomial segments solved in local time `τ = t − t0`.
//! - [`Lspb`]: linear segments with parabolic blends in every parametrisation (see [`LspbSpec`]).
//! - [`KeypointSpline`] / [`JointSpline`]: keypoint splines, C¹ Hermite or C² clamped.
//! - [`ViaStreamer`]: real-time via-point streaming (the seed's joystick example).
//! - [`Sampler`]: walks any [`Trajectory`] at a controller rate (300 Hz by default).
//! - [`Pid`]: a joint PID with output clamp and anti-windup.
//! - [`path_limits`]: a coordinated move's path length and per-axis speed and acceleration caps.
//! - [`Microstep`], [`StepScale`], [`StepTracker`]: units to steps without drift.
//!
//! The derivations, and what was corrected from the seed notes, are in `docs/math.md`.
//!
//! ```
//! use paw_plan::{Lspb, Sampler, Trajectory};
//!
//! // The seed's worked example, corrected: 20 → 80 in 2 s with 25 % blends.
//! let p = Lspb::with_duration_blend(20.0, 80.0, 2.0, 0.25)?;
//! assert_eq!((p.velocity(), p.acceleration(), p.blend_time()), (40.0, 80.0, 0.5));
//! assert_eq!(p.at(1.0).q, 50.0);
//!
//! // Sampled at the default 300 Hz, the last sample is exactly the end.
//! let last = Sampler::new(&p, 300.0)?.last().unwrap();
//! assert_eq!((last.0, last.1.q), (2.0, 80.0));
//! # Ok::<(), paw_plan::PlanError>(())
//! ```
#![no_std]
#![deny(missing_docs)]

mod error;
pub mod kin;
mod lspb;
pub mod path;
mod pid;
mod poly;
mod real;
mod sample;
mod scurve;
mod spline;
mod stepper;
mod trapezoid;
mod via;

pub use error::PlanError;
pub use lspb::{Lspb, LspbSpec};
pub use path::{path_limits, ramp_accel, PathLimits};
pub use pid::{Pid, PidGains, Rotor};
pub use poly::{Cubic, Polynomial, Quintic};
pub use real::Real;
pub use sample::{Sampler, State, Trajectory, DEFAULT_RATE_HZ};
pub use scurve::{path_jerk, reach, JerkLimits, SCurve, SCurves};
pub use spline::{JointSpline, KeypointSpline, SplineKind};
pub use stepper::{LengthUnit, Microstep, StepScale, StepTracker};
pub use trapezoid::Trapezoid;
pub use via::ViaStreamer;
