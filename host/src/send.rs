//! `paw send` and `paw check`: parse, plan, stream, report.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use anyhow::{anyhow, Context, Result};
use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use paw_gcode::{job, Job, MachineConfig, Program};
use paw_host::operator::OperatorInput;
use paw_host::prepare;
use paw_host::report::{Report, Streamed};
use paw_host::{stream_replanned, Board, Done, SessionError, SimOptions};
use paw_sim::SIM_TICK_HZ;
use std::cell::Cell;
use std::io::IsTerminal;

use crate::config::load_config;
use crate::program::{is_stdin, load, load_from, load_probed, name};
use crate::progress::Bar;
use crate::UsageError;

/// Options of `paw send`.
#[derive(Debug, Args)]
pub struct SendArgs {
    /// The G-code file.
    pub file: PathBuf,
    /// Serial port of the board; without it paw starts the simulated board on a pseudo-terminal.
    #[arg(long)]
    pub port: Option<String>,
    /// Baud rate (default: the config's, 115200).
    #[arg(long)]
    pub baud: Option<u32>,
    /// Machine configuration (default search path: ./paw.toml, ~/.config/paw/config.toml).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Draw the XY path and the speed profile to this .png or .svg.
    #[arg(long)]
    pub plot: Option<PathBuf>,
    /// Write the summary as JSON to this file.
    #[arg(long)]
    pub report: Option<PathBuf>,
    /// Skip bad lines with a warning instead of refusing the file.
    #[arg(long)]
    pub lenient: bool,
    /// Pace the simulated board like a real one: its clock runs on the wall clock, idle too.
    #[arg(long)]
    pub realtime: bool,
    /// Pace the simulated board's link like a UART at this baud, 8N1, both ways (implies
    /// --realtime; only without --port).
    #[arg(long, value_name = "BAUD")]
    pub pace: Option<u32>,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
    /// Start at this line: the configuration and tool outputs in force there are replayed, the
    /// machine goes to where the line starts (up in Z first, across, down), and the job
    /// continues from it.
    #[arg(long, value_name = "N")]
    pub from_line: Option<usize>,
    /// Pause at `M1` too (optional stops), as at `M0`.
    #[arg(long)]
    pub optional_stop: bool,
    /// What to do with a job another sender left on the board (`--resume`, `--flush`).
    #[command(flatten)]
    pub takeover: crate::serve::TakeoverArgs,
}

/// Says, once per file, that a feed was capped by the board's step rate (with the first line,
/// the axis and the figures).
fn say_step_rate_cap(job: &Job) {
    if let Some(cap) = job.step_rate_cap {
        eprintln!("note: {cap}");
    }
}

/// The board's own rules over every command of the job (paw-device, moving nothing): the
/// first it would refuse is an error naming the file and line. The drivers are the config's,
/// or the simulated board's where it names none.
fn board_rules(file: &Path, job: &Job, tick_hz: u32, cfg: &MachineConfig) -> Result<()> {
    match prepare::board_rules(job, tick_hz, cfg) {
        Ok(()) => Ok(()),
        Err(SessionError::Refused { line, code }) => Err(anyhow!(
            "{}:{line}: the board would refuse this line ({code:?}): nothing sent",
            name(file)
        )),
        Err(e) => Err(e.into()),
    }
}

/// Fails unless `path` can be written when the job is done (the error names `flag`).
pub(crate) fn writable(path: &Path, flag: &str) -> Result<(), UsageError> {
    paw_host::report::check_writable(path).map_err(|e| UsageError::arg(flag, e))
}

/// `paw check FILE`: parse and plan only; says which configuration it used (and with
/// `show_config` its effective figures).
pub fn check(file: &Path, config: Option<&Path>, show_config: bool) -> Result<()> {
    let cfg = load_config(config)?;
    match paw_gcode::config_file::config_path(config) {
        Some(p) => eprintln!("config: {}", p.display()),
        None => {
            eprintln!("config: none found (./paw.toml, ~/.config/paw/config.toml): the defaults")
        }
    }
    if show_config {
        print!("{}", paw_gcode::config_file::describe(&cfg, SIM_TICK_HZ));
    }
    let prog = load(file, &cfg, false)?;
    let job = job::build(&prog, &cfg, SIM_TICK_HZ);
    board_rules(file, &job, SIM_TICK_HZ, &cfg)?;
    say_step_rate_cap(&job);
    println!(
        "{}: ok — {} moves, {} warnings, planned {:.1} s",
        name(file),
        job.moves().count(),
        prog.warnings.len(),
        job.planned_duration()
    );
    Ok(())
}

/// Refuses to start on a board in e-stop or alarm (they stay until `paw unlock`), and on a
/// running or held job of another sender's unless `--resume` (finish it) or `--flush` (drop it)
/// says what to do with it.
fn latched(
    client: &mut paw_host::Client<paw_host::SerialTransport>,
    path: &str,
    args: &SendArgs,
    stop: &AtomicBool,
) -> Result<()> {
    let s = args.takeover.claim(client, stop)?;
    match prepare::latched(s.state) {
        None => Ok(()),
        Some(why) => Err(anyhow!(
            "the board {why}: nothing sent. Check the machine, then run `paw unlock --port {path}`"
        )),
    }
}

/// Refuses a program that pauses (`M0`, or `M1` with `--optional-stop`) where nothing could
/// resume it: the program itself is standard input, so no control line can follow.
fn resumable(args: &SendArgs, job: &Job) -> Result<()> {
    if !is_stdin(&args.file) {
        return Ok(());
    }
    match prepare::first_pause(job, args.optional_stop) {
        Some(line) => Err(UsageError::new(format!(
            "{}:{line}: M0 pauses until `resume`, which needs a terminal or control lines on stdin; the program is stdin here: nothing sent",
            name(&args.file)
        ))
        .into()),
        None => Ok(()),
    }
}

/// The program from line `n` (`--from-line`) for a board at `at`; the whole program without.
fn from_line(
    prog: Program,
    cfg: &MachineConfig,
    n: Option<usize>,
    at: [f64; 4],
) -> Result<Program> {
    match n {
        None => Ok(prog),
        Some(n) => paw_gcode::resume::from_line(&prog, cfg, n, at)
            .map(|(p, _)| p)
            .map_err(|e| UsageError::arg("--from-line", e).into()),
    }
}

/// `paw send`.
pub fn send(args: &SendArgs) -> Result<()> {
    let cfg = load_config(args.config.as_deref())?;
    // Everything that can fail is checked before the machine moves.
    if let Some(p) = &args.plot {
        crate::output::check_plot_path(p)?;
        writable(p, "--plot")?;
    }
    if let Some(p) = &args.report {
        writable(p, "--report")?;
    }
    if args.pace.is_some() && (args.port.is_some() || cfg.port.is_some()) {
        return Err(UsageError::arg(
            "--pace",
            "paces the simulated board's link; a real board's port has its own rate",
        )
        .into());
    }
    if args.pace == Some(0) {
        return Err(UsageError::arg("--pace", "a baud rate must be greater than zero").into());
    }
    let prog = load(&args.file, &cfg, args.lenient)?;
    board_rules(
        &args.file,
        &job::build(&prog, &cfg, SIM_TICK_HZ),
        SIM_TICK_HZ,
        &cfg,
    )?;
    resumable(args, &job::build(&prog, &cfg, SIM_TICK_HZ))?;
    let stop = Arc::new(AtomicBool::new(false));
    let flag = stop.clone();
    // Ctrl-C, SIGTERM and SIGHUP alike (ctrlc's `termination`).
    let _ = ctrlc::set_handler(move || flag.store(true, Ordering::Relaxed));
    let port = args.port.clone().or(cfg.port.clone());
    let baud = args.baud.unwrap_or(cfg.baud);
    let pacing = SimOptions {
        realtime: args.realtime,
        baud: args.pace,
        ..SimOptions::machine(&cfg)
    };
    let mut board = Board::open(port.as_deref(), baud, pacing)?;
    if board.is_simulated() {
        eprintln!(
            "no --port: streaming to the simulated board on {}",
            board.path
        );
    }
    let client = &mut board.client;
    let info = client.connect(Duration::from_secs(5))?;
    latched(client, &board.path, args, &stop)?;
    // Plan from where the board stands (a job that left it at X10 continues from X10).
    let before = client.status(Duration::from_secs(5))?;
    let origin = paw_host::to_mm(before.position);
    let prog = if origin == [0.0; 4] {
        prog
    } else {
        load_from(&args.file, &cfg, args.lenient, origin, false)?
    };
    let prog = from_line(prog, &cfg, args.from_line, origin)?;
    let mut job = job::build(&prog, &cfg, info.tick_hz);
    board_rules(&args.file, &job, info.tick_hz, &cfg)?;
    if !args.optional_stop {
        job.drop_optional_stops();
    }
    say_step_rate_cap(&job);
    let moves = job.moves().count();
    let bar = if args.quiet {
        ProgressBar::hidden()
    } else {
        ProgressBar::new(moves as u64)
    };
    bar.set_style(
        ProgressStyle::with_template(
            "{bar:40} {pos}/{len} moves finished  {msg}  [{elapsed_precise}]",
        )
        .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let start = Instant::now();
    let plain = (!args.quiet && !std::io::stderr().is_terminal()).then(|| Cell::new(start));
    let bar = Bar {
        bar,
        sent: Cell::new(None),
        done: Cell::new(Done::default()),
        total: job.planned_duration(),
        moves,
        plain,
    };
    // After a probe, the rest of the file is planned again from where the machine stopped.
    let replan = |probes: &[[f64; 4]]| -> Result<Job, paw_host::ReplanError> {
        let start = (origin, probes);
        let prog = load_probed(&args.file, &cfg, args.lenient, start, false)?;
        let prog = from_line(prog, &cfg, args.from_line, origin)?;
        let job = job::build(&prog, &cfg, info.tick_hz);
        board_rules(&args.file, &job, info.tick_hz, &cfg)?;
        Ok(job)
    };
    // The operator (or a script) drives the job with lines on stdin: hold, resume, stop —
    // unless stdin was the program (`paw send -`): then Ctrl-C alone.
    // On a terminal, keys (space, +/-, Esc); raw mode ends when `raw` goes, after the stream.
    let (controls, raw) = if is_stdin(&args.file) {
        (OperatorInput::new(stop.clone()), None)
    } else if std::io::stdin().is_terminal() && std::io::stderr().is_terminal() {
        let (c, raw) = crate::keys::controls(stop.clone())?;
        bar.say("keys: space hold/resume · +/- feed override · r rapid override · Esc stop · Esc Esc e-stop");
        (c, Some(raw))
    } else {
        let lines = std::io::BufReader::new(std::io::stdin());
        (OperatorInput::with_lines(stop.clone(), lines), None)
    };
    let streamed = stream_replanned(client, &job, &bar, &controls, Some(&replan));
    drop(raw);
    let (status, interrupted) = streamed.map_err(|e| match e {
        SessionError::Alarm { line, switches } => anyhow!(
            "{}:{line}: the board stopped at a hard limit ({switches}) while running this line; it is in alarm and refuses motion until the alarm is cleared",
            name(&args.file)
        ),
        e @ (SessionError::Homing { .. } | SessionError::NoContact { .. }) => {
            anyhow!("{}: {e}", name(&args.file))
        }
        other => other.into(),
    })?;
    let streamed = Streamed {
        done: bar.done.get(),
        elapsed_s: start.elapsed().as_secs_f64(),
        send_rate_moves_per_s: bar.send_rate(moves),
        interrupted,
    };
    let report = Report::new(&job, client, (&before, &status), streamed);
    let stats = client.link_stats();
    board.close();
    println!(
        "{} of {} moves finished, planned {:.2} s, streamed in {:.2} s; final X{:.3} Y{:.3} Z{:.3} E{:.3} mm; trace {:#010x}; starved stops {}; frames {} retransmits {} crc errors {}",
        report.moves_finished,
        report.moves,
        report.planned_duration_s,
        report.elapsed_s,
        report.final_position_mm.x,
        report.final_position_mm.y,
        report.final_position_mm.z,
        report.final_position_mm.e,
        report.trace_checksum,
        report.starved,
        stats.frames_sent,
        report.retransmits,
        report.crc_errors
    );
    for e in &report.errors {
        eprintln!("board refused {e}");
    }
    if let Some(p) = &args.report {
        std::fs::write(p, serde_json::to_string_pretty(&report)? + "\n")
            .with_context(|| p.display().to_string())?;
    }
    if let Some(p) = &args.plot {
        let stopped_at = interrupted.then(|| bar.done.get().planned_s);
        paw_plot::job::plot(&job, &name(&args.file), p, stopped_at)?;
    }
    if interrupted {
        return Err(anyhow!("stream stopped before the end"));
    }
    if !report.errors.is_empty() {
        return Err(anyhow!(
            "the board refused {} command(s)",
            report.errors.len()
        ));
    }
    Ok(())
}
