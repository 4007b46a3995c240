//! `paw`: plan, plot and stream motion. Run `paw --help` for the commands.

use std::process::ExitCode;

use clap::{Parser, Subcommand};
use paw::{flash, jog, plan, send, serve, ExitWith, UsageError};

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
    },
    /// Write firmware to an STM32 through its UART bootloader (AN3155).
    Flash(flash::FlashArgs),
    /// Serve the simulated board on a pseudo-terminal (prints its path) until stopped.
    Sim(serve::SimArgs),
    /// Jog the board on PORT from the keyboard, through the via-point streamer.
    Jog {
        /// Serial port (or pseudo-terminal) of the board.
        #[arg(long)]
        port: String,
        /// Baud rate.
        #[arg(long, default_value_t = 115_200)]
        baud: u32,
    },
    /// Print one status report of the board on PORT.
    Status {
        /// Serial port (or pseudo-terminal) of the board.
        #[arg(long)]
        port: String,
        /// Baud rate.
        #[arg(long, default_value_t = 115_200)]
        baud: u32,
    },
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match &cli.command {
        Command::Plan { what } => plan::run(what),
        Command::Sim(args) => serve::sim(args),
        Command::Send(args) => send::send(args),
        Command::Flash(args) => flash::run(args),
        Command::Check { file, config } => send::check(file, config.as_deref()),
        Command::Status { port, baud } => serve::status(port, *baud),
        Command::Jog { port, baud } => jog::run(port, *baud),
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
