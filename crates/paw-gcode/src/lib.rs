//! # paw-gcode — the G-code dialect, from text to the commands a board runs
//!
//! Pure computation, no I/O (docs/gcode.md is the dialect):
//! - [`lex`] splits lines into words; [`interp`] runs the modal machine and turns a program
//!   into [`Op`]s in machine millimetres, with [`arc`]s linearised;
//! - [`Interpreter`] runs the same modal machine a line at a time, for streaming senders;
//! - [`config`] is the machine configuration (TOML text → [`MachineConfig`]);
//! - [`lookahead`] plans junction speeds over a run of moves;
//! - [`job`] turns a program into the link's commands, in order; [`stream`] does it as
//!   operations arrive, with the lookahead over a window of moves; [`timeline`] lays a job out
//!   over its planned time (what a plot of it draws).

pub mod arc;
mod block;
pub mod config;
pub mod config_edit;
pub mod config_file;
mod cycles;
mod dc;
pub mod drill;
pub mod interp;
pub mod job;
pub mod lex;
mod line;
mod live;
pub mod lookahead;
pub mod resume;
pub mod shaping;
pub mod source;
pub mod stream;
pub mod timeline;
mod tools;
pub mod wcs;
pub mod wire;

pub use config::MachineConfig;
pub use interp::{
    parse_bytes, parse_bytes_from, parse_bytes_probed, parse_program, Dialect, Move, Op, Program,
    Warning, MAX_DWELL_S, MAX_FEED, MAX_FILE_BYTES, MAX_LINE_BYTES, MAX_MOVE_S, MAX_OPS_PER_LINE,
    MAX_POSITION_MM, MAX_STEPS, MIN_FEED,
};
pub use job::{Job, Step};
pub use lex::{GcodeError, Word};
pub use live::{Interpreter, Modes};
pub use source::{Event, LineReader, Planner, ReadError};
pub use stream::Streamer;
