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
//! - [`Microstep`], [`StepScale`], [`StepTracker`]: units to steps without drift.
//!
//! The derivations, and what was corrected from the seed notes, are in `docs/math.md`.
#![no_std]
#![deny(missing_docs)]

mod error;
mod lspb;
mod pid;
mod poly;
mod real;
mod sample;
mod spline;
mod stepper;
mod via;

pub use error::PlanError;
pub use lspb::{Lspb, LspbSpec};
pub use pid::{Pid, PidGains};
pub use poly::{Cubic, Quintic};
pub use real::Real;
pub use sample::{Sampler, State, Trajectory, DEFAULT_RATE_HZ};
pub use spline::{JointSpline, KeypointSpline, SplineKind};
pub use stepper::{LengthUnit, Microstep, StepScale, StepTracker};
pub use via::ViaStreamer;
