//! # paw-motion — the step engine
//!
//! `#![no_std]`, no alloc. [`planner`] (main loop) turns moves into [`Segment`]s of exact
//! fixed-point forward differences; [`Engine::tick`] (the real-time interrupt) executes them
//! with integer adds and compares only, emitting step/dir pulses through [`paw_hal::StepDir`].
//! The design and its error bound are in docs/architecture.md.
#![no_std]
#![deny(missing_docs)]

pub mod engine;
mod fine;
mod floorsum;
mod jerk;
pub mod planner;
pub mod port;
mod replay;
pub mod segment;
pub mod shaper;

pub use engine::{Engine, EngineState, NoSpeed, HOLD_AHEAD, TRACE_CRC};
pub use planner::{
    plan_cubic, plan_linear, plan_stop, reference_full_rate_move, reference_move, EngineConfig,
    LinearMove, MotionError,
};
pub use port::{DiscardMotion, LocalMotion, MotionPort, QueueFull, QUEUE};
pub use segment::{
    Coef, LaserScale, MicrostepChange, Resume, Segment, SegmentSource, TimingChange, ToolSet,
    Watch, FRAC, HALF, ONE, PHASES, SUBTICKS, SUB_SHIFT,
};
