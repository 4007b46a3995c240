//! # paw-host — the host end of paw
//!
//! - [`arm`]: an arm's joints on the board — steppers, RC servos and DC joints from one joint
//!   trajectory, checked against every joint's range before anything moves;
//! - [`arm_jog`]: live task-space targets for an arm through IK and via points;
//! - [`arm_drive`]: the arm's jog loop — lines and sticks to paced via points, lags measured;
//! - [`claim`]: taking over a board that runs or holds another sender's job;
//! - [`client`]: the link session with a board (handshake, flow control, replies, status);
//! - [`serial`]: serial ports and pseudo-terminals as a link transport, and the port list;
//! - [`session`]: streaming a job, the host's own simulation, and the simulated board behind a
//!   pseudo-terminal when no port is named;
//! - [`steps`]: where a stream's steps come from (a job in memory, a file as it is read);
//! - [`watch`]: telling a live board from a dead one (how long every wait may last);
//! - [`pack`]: runs of moves packed into batches of deltas, one frame each;
//! - [`pass`]: a program checked whole as it is read (bounded memory);
//! - [`feed`]: a program sent as it is read, a file again after its check, a pipe a window ahead;
//! - [`prepare`]: the checks a job passes before the machine moves;
//! - [`program`]: reading a program within the size limit, its warnings grouped;
//! - [`report`]: the summary of a streamed job (`paw send`'s line and `--report`);
//! - [`jog`]: jogging by via points (keys or a joystick → joint segments);
//! - [`jog_lines`]: jogging by distance (`X 1`, `stop`), within the soft limits;
//!
//! No argument parsing and no printing: the `paw` CLI does that.

pub mod arm;
pub mod arm_drive;
pub mod arm_jog;
pub mod arm_run;
pub mod claim;
pub mod client;
pub mod cycles;
pub mod feed;
pub mod gamepad;
pub mod jog;
pub mod jog_lines;
pub mod mdi;
pub mod operator;
pub mod pack;
pub mod pass;
pub mod pendant;
pub mod prepare;
pub mod program;
pub mod read_ahead;
pub mod report;
pub mod serial;
pub mod session;
pub mod steps;
pub mod watch;

pub use client::{path_speed, to_mm, Client, ClientError};
pub use paw_sim::SIM_TICK_HZ;
pub use serial::SerialTransport;
pub use session::{
    simulate, stream, stream_replanned, stream_steps, validate, Board, Done, Progress, Replan,
    ReplanError, SessionError, Silent, SimHandle, SimOptions,
};
pub use steps::{JobSteps, StepSource};
