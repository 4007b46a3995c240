//! `paw`: plan, plot and stream motion. Run `paw --help` for the commands.
//!
//! This crate is the command line only: argument parsing, printing and plots, each command a
//! thin call into the libraries (paw-gcode, paw-host, paw-sim, paw-arm, paw-plan).

use std::process::ExitCode;

use clap::{Parser, Subcommand};

mod arm_cli;
mod arm_send;
mod config;
mod console;
mod door;
mod flash;
mod jog;
mod jog_arm;
mod keys;
mod output;
mod plan;
mod plan_scurve;
mod program;
mod progress;
mod send;
mod serve;

/// A mistake in what the user asked for: the CLI prints it and exits with status 2. The same
/// type as the planning libraries' input error, so theirs exit 2 as well.
pub use paw_arm::InputError as UsageError;

/// Ends the CLI with a particular exit status and message (e.g. 3 for a field stuck in a local
/// minimum).
#[derive(Debug, thiserror::Error)]
#[error("{1}")]
pub struct ExitWith(pub u8, pub String);

/// paw — motion from intent to step pulses.
#[derive(Debug, Parser)]
#[command(name = "paw", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Plan a profile and print it as CSV or JSON (optionally plot it).
    Plan {
        #[command(subcommand)]
        what: plan::PlanCommand,
    },
    /// Stream a G-code file to a board (the simulated one when no --port is given).
    Send(send::SendArgs),
    /// Parse and plan a G-code file only; list every error; exit 1 if any.
    Check {
        /// The G-code file.
        file: std::path::PathBuf,
        /// Machine configuration.
        #[arg(long)]
        config: Option<std::path::PathBuf>,
        /// Also print the effective per-axis figures of the configuration used.
        #[arg(long)]
        show_config: bool,
    },
    /// Write firmware to an STM32 through its UART bootloader (AN3155).
    Flash(flash::FlashArgs),
    /// Serve the simulated board on a pseudo-terminal (prints its path) until stopped.
    Sim(serve::SimArgs),
    /// Serve a board (the simulated one when no --port is given) to GRBL or Marlin senders:
    /// cncjs, UGS, bCNC, gSender; OctoPrint, Printrun (prints where they connect).
    Serve(door::ServeArgs),
    /// Jog the board on PORT from the keyboard (through the via-point streamer), or by lines
    /// on stdin (`X 1`, `Y -0.1`, `stop`) when it is not a terminal. The board's axis settings
    /// are left as they are.
    ///
    /// With --arm ARM.toml it moves an arm's tool in x, y and φ instead (the simulated board
    /// unless --port): keys, or lines `x+ 10`, `phi- 5`, `goto 450 300 -90`, `quit` on stdin.
    Jog(jog::JogArgs),
    /// Type G-code and paw's own commands (status, unlock) at the board on PORT, one line of
    /// stdin at a time, and see the replies.
    Console {
        #[command(flatten)]
        board: serve::PortArgs,
        #[command(flatten)]
        takeover: serve::TakeoverArgs,
        /// Machine configuration (as `paw send`'s).
        #[arg(long)]
        config: Option<std::path::PathBuf>,
    },
    /// List the serial ports this machine has.
    Ports,
    /// Print one status report of the board on PORT (or keep printing with --watch).
    Status {
        #[command(flatten)]
        board: serve::PortArgs,
        /// Keep printing a line four times a second (position, state, speed, queue) until
        /// Ctrl-C, or `--count` lines.
        #[arg(long)]
        watch: bool,
        /// With --watch: stop after this many lines.
        #[arg(long, requires = "watch")]
        count: Option<u64>,
        /// Machine configuration (TOML) whose work offsets to show beside the position
        /// (default: ./paw.toml, then ~/.config/paw/config.toml).
        #[arg(long)]
        config: Option<std::path::PathBuf>,
    },
    /// Clear the board's latched emergency stop or alarm (GRBL's `$X`): check the machine first.
    Unlock {
        #[command(flatten)]
        board: serve::PortArgs,
    },
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match &cli.command {
        Command::Plan { what } => plan::run(what),
        Command::Sim(args) => serve::sim(args),
        Command::Serve(args) => door::run(args),
        Command::Send(args) => send::send(args),
        Command::Flash(args) => flash::run(args),
        Command::Check {
            file,
            config,
            show_config,
        } => send::check(file, config.as_deref(), *show_config),
        Command::Status {
            board,
            watch,
            count,
            config,
        } => {
            if *watch {
                serve::watch(board, *count)
            } else {
                serve::status(board, config.as_deref())
            }
        }
        Command::Unlock { board } => serve::unlock(board),
        Command::Jog(args) => jog::run(args),
        Command::Ports => serve::ports(),
        Command::Console {
            board,
            takeover,
            config,
        } => console::run(board, takeover, config.as_deref()),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) if e.is::<ExitWith>() => {
            let code = e.downcast_ref::<ExitWith>().map_or(1, |x| x.0);
            eprintln!("{e}");
            ExitCode::from(code)
        }
        Err(e) if e.is::<UsageError>() => {
            eprintln!("error: {e}");
            ExitCode::from(2)
        }
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::from(1)
        }
    }
}
