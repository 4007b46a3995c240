//! `paw serve --grbl | --marlin`: the front doors for the senders people already use.

use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use anyhow::{Context, Result};
use clap::Args;
use paw_door::grbl::Grbl;
use paw_door::listen::{self, Door};
use paw_door::marlin::Marlin;
use paw_door::Machine;
use paw_host::{Board, SimOptions};

use crate::config::load_config;
use crate::UsageError;
use paw_gcode::config_file::config_path;

/// Options of `paw serve`.
#[derive(Debug, Args)]
pub struct ServeArgs {
    /// Speak GRBL 1.1 (cncjs, Universal G-code Sender, bCNC, gSender).
    #[arg(long, conflicts_with = "marlin", required_unless_present = "marlin")]
    pub grbl: bool,
    /// Speak Marlin's host protocol (OctoPrint, Printrun, Pronterface).
    #[arg(long)]
    pub marlin: bool,
    /// The board's serial port (the simulated board when absent).
    #[arg(long)]
    pub port: Option<String>,
    /// The board's baud rate.
    #[arg(long, default_value_t = 115_200)]
    pub baud: u32,
    /// What to do with a job another sender left on the board (`--resume`, `--flush`).
    #[command(flatten)]
    pub takeover: crate::serve::TakeoverArgs,
    /// Machine configuration; GRBL's `$N=value` writes settings back into it.
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Where senders connect: `pty` (a new pseudo-terminal, whose path is printed) or
    /// `tcp:HOST:PORT`.
    #[arg(long, default_value = "pty")]
    pub listen: String,
    /// Run the simulated board on the wall clock (idle too), as a real board.
    #[arg(long)]
    pub realtime: bool,
    /// Write `line<TAB>text` for every line whose moves the board finished, in order.
    #[arg(long)]
    pub journal: Option<PathBuf>,
    /// At exit, write the board's final state as JSON (steps, position, trace checksum,
    /// lines, buffer overflows, resends).
    #[arg(long)]
    pub report: Option<PathBuf>,
    /// Stop after this many seconds (default: until interrupted).
    #[arg(long)]
    pub seconds: Option<f64>,
    /// Answer the sender at the pace of a real UART at this baud rate (8N1: ten bits a
    /// byte, both ways), as a board's USB-serial link would — senders that race their reader
    /// and writer threads go wrong against answers that come back at once.
    #[arg(long, value_name = "BAUD")]
    pub pace: Option<u32>,
}

/// Runs `paw serve`.
pub fn run(args: &ServeArgs) -> Result<()> {
    let cfg = load_config(args.config.as_deref())?;
    if args.pace == Some(0) {
        return Err(UsageError::arg("--pace", "a baud rate must be greater than zero").into());
    }
    if args.pace.is_some() && args.listen != "pty" {
        return Err(UsageError::arg(
            "--pace",
            "paces the pseudo-terminal's line; TCP has no baud rate",
        )
        .into());
    }
    if let Some(s) = args.seconds {
        if !(s > 0.0 && s <= 1.0e7) {
            return Err(UsageError::arg("--seconds", format!("{s} is not a time in s")).into());
        }
    }
    let tcp = match args.listen.as_str() {
        "pty" => None,
        other => Some(other.strip_prefix("tcp:").ok_or_else(|| {
            UsageError::arg("--listen", format!("{other}: use `pty` or `tcp:HOST:PORT`"))
        })?),
    };
    let pacing = SimOptions {
        realtime: args.realtime,
        baud: None,
        ..SimOptions::machine(&cfg)
    };
    let board = Board::open(args.port.as_deref(), args.baud, pacing)?;
    let journal: Option<Box<dyn std::io::Write + Send>> = match &args.journal {
        Some(p) => Some(Box::new(std::io::BufWriter::new(
            std::fs::File::create(p).with_context(|| p.display().to_string())?,
        ))),
        None => None,
    };
    let stop = Arc::new(AtomicBool::new(false));
    let flag = stop.clone();
    let _ = ctrlc::set_handler(move || flag.store(true, Ordering::Relaxed));
    let until = args
        .seconds
        .map(|s| Instant::now() + Duration::from_secs_f64(s));
    let (mut client, rest) = board.split();
    // Never serve on top of another sender's job (the door then starts a session of its own).
    client.connect(Duration::from_secs(5))?;
    args.takeover.claim(&mut client, &*stop)?;
    let mut m = Machine::start(client, &cfg, journal)?;
    let saved = config_path(args.config.as_deref());
    m.keep_offsets(saved.as_deref().map(paw_gcode::config_file::offsets_path));
    let summary = if args.grbl {
        m.grbl_dialect();
        let mut door = Grbl::new(saved);
        serve(&mut door, &mut m, (tcp, args.pace), &stop, until)?;
        (door.answered, door.overflows, 0)
    } else {
        m.set_dialect(paw_gcode::Dialect::Marlin);
        let mut door = Marlin::new();
        serve(&mut door, &mut m, (tcp, args.pace), &stop, until)?;
        (door.answered, 0, door.resends)
    };
    finish(args, &mut m, summary)?;
    drop(m);
    rest.close();
    Ok(())
}

fn serve<D: Door>(
    door: &mut D,
    m: &mut Machine<paw_host::SerialTransport>,
    (tcp, pace): (Option<&str>, Option<u32>),
    stop: &AtomicBool,
    until: Option<Instant>,
) -> Result<()> {
    match tcp {
        Some(addr) => {
            let l = std::net::TcpListener::bind(addr)
                .with_context(|| format!("--listen tcp:{addr}"))?;
            println!("tcp:{}", l.local_addr()?);
            listen::serve_tcp(door, m, &l, stop, until)?;
        }
        None => serve_pty(door, m, stop, until, pace)?,
    }
    Ok(())
}

/// Serves on a new pseudo-terminal (its path printed).
#[cfg(unix)]
fn serve_pty<D: Door>(
    door: &mut D,
    m: &mut Machine<paw_host::SerialTransport>,
    stop: &AtomicBool,
    until: Option<Instant>,
    pace: Option<u32>,
) -> Result<()> {
    let (io, slave, path) = paw_host::serial::pty_pair()?;
    println!("{path}");
    // The sender may hang up and come back: the pty stays, so does the door.
    match pace {
        Some(baud) => listen::serve(
            door,
            m,
            &mut PacedLine(paw_sim::Paced::new(io, baud)),
            stop,
            until,
        )?,
        None => listen::serve(door, m, &mut { io }, stop, until)?,
    };
    drop(slave);
    Ok(())
}

/// The door's pseudo-terminal at a UART's pace (`--pace`).
struct PacedLine(paw_sim::Paced<paw_host::SerialTransport>);

impl paw_proto::transport::Transport for PacedLine {
    fn write_all(&mut self, bytes: &[u8]) -> std::io::Result<()> {
        self.0.write_all(bytes)
    }

    fn read_available(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        self.0.read_available(buf)
    }
}

impl listen::Sender for PacedLine {
    /// Bytes on their way either side come due within a byte time or so: wait no longer
    /// than a millisecond, so none is held back longer than the line would hold it.
    fn wait(&mut self, timeout: Duration) -> std::io::Result<()> {
        std::thread::sleep(timeout.min(Duration::from_millis(1)));
        Ok(())
    }
}

#[cfg(not(unix))]
fn serve_pty<D: Door>(
    _: &mut D,
    _: &mut Machine<paw_host::SerialTransport>,
    _: &AtomicBool,
    _: Option<Instant>,
    _: Option<u32>,
) -> Result<()> {
    Err(UsageError::arg(
        "--listen",
        "pseudo-terminals are Unix-only: use tcp:HOST:PORT",
    )
    .into())
}

/// Waits for the board to settle, prints the final state and writes `--report`.
fn finish(
    args: &ServeArgs,
    m: &mut Machine<paw_host::SerialTransport>,
    counts: (usize, usize, usize),
) -> Result<()> {
    // What the sender queued runs to its end first (at most a minute).
    let s = m.settle(Duration::from_secs(60), counts)?;
    let p = s.position_mm;
    eprintln!(
        "served: {} lines answered, {} lines finished, {} buffer overflows, {} resends; board {} at X{:.3} Y{:.3} Z{:.3} E{:.3}, steps {:?}, trace {:#010x}",
        s.lines_answered, s.lines_finished, s.overflows, s.resends, s.state, p[0], p[1], p[2], p[3], s.steps, s.trace_checksum
    );
    if let Some(path) = &args.report {
        std::fs::write(path, serde_json::to_string_pretty(&s)?)
            .with_context(|| path.display().to_string())?;
    }
    Ok(())
}
