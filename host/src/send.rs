//! `paw send` and `paw check`: parse, plan, stream, report.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use anyhow::{anyhow, Context, Result};
use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use paw_gcode::MachineConfig;
use paw_host::feed::{FileSteps, SendMode};
use paw_host::operator::OperatorInput;
use paw_host::pass::{read_once, Outline, Plan};
use paw_host::prepare;
use paw_host::report::{Report, Streamed};
use paw_host::{stream_steps, Board, Done, SessionError, SimOptions};
use paw_sim::SIM_TICK_HZ;
use std::cell::Cell;
use std::io::IsTerminal;

use crate::config::load_config;
use crate::program::{is_stdin, name, CheckMode};
use crate::progress::Bar;
use crate::UsageError;

/// Options of `paw send`.
#[derive(Debug, Args)]
pub struct SendArgs {
    /// The G-code file, checked whole before anything moves (a file with any error sends
    /// nothing), then read again as the job runs. `-` reads standard input (a pipe, FIFO or
    /// device likewise): read once, it is checked a window ahead — the first 4096 steps before
    /// anything moves, then each line as it is read — so an error far down the stream stops the
    /// job before that line, after everything before it has run.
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
fn say_step_rate_cap(o: &Outline) {
    if let Some(cap) = o.step_rate_cap {
        eprintln!("note: {cap}");
    }
}

/// Fails unless `path` can be written when the job is done (the error names `flag`).
pub(crate) fn writable(path: &Path, flag: &str) -> Result<(), UsageError> {
    paw_host::report::check_writable(path).map_err(|e| UsageError::arg(flag, e))
}

/// How `file` is planned for a board of `tick_hz` standing at `start`, from the machine's
/// configuration.
fn plan(file: &Path, cfg: &MachineConfig, tick_hz: u32, start: [f64; 4]) -> Plan {
    Plan {
        file: file.to_path_buf(),
        cfg: cfg.clone(),
        tick_hz,
        drivers: prepare::drivers(cfg),
        start,
        from_line: None,
    }
}

/// `paw check FILE`: the whole file through the interpreter, the lookahead and the board's
/// rules, read a line at a time; says which configuration it used (and with `show_config` its
/// effective figures).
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
    let mode = CheckMode {
        warn: true,
        ..CheckMode::default()
    };
    let o = crate::program::check(&plan(file, &cfg, SIM_TICK_HZ, [0.0; 4]), mode)?;
    say_step_rate_cap(&o);
    println!(
        "{}: ok — {} moves, {} warnings, planned {:.2} s",
        name(file),
        o.moves,
        o.warnings.total,
        o.planned_s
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
    let once = read_once(&args.file);
    if once && args.from_line.is_some() {
        return Err(UsageError::arg(
            "--from-line",
            "needs a file paw can read twice (standard input, a pipe or a FIFO is read once)",
        )
        .into());
    }
    // Everything the file holds is checked before the machine moves (a file read once: as it
    // streams, a window ahead of the board).
    let mut mode = CheckMode {
        lenient: args.lenient,
        warn: true,
        timeline: args.plot.is_some(),
        quiet: args.quiet,
        sending: true,
    };
    let mut outline = match once {
        true => None,
        false => Some(crate::program::check(
            &plan(&args.file, &cfg, SIM_TICK_HZ, [0.0; 4]),
            mode,
        )?),
    };
    let stop = Arc::new(AtomicBool::new(false));
    let flag = stop.clone();
    // Ctrl-C, SIGTERM and SIGHUP alike (ctrlc's `termination`).
    let _ = ctrlc::set_handler(move || flag.store(true, Ordering::Relaxed));
    let port = args.port.clone().or(cfg.port.clone());
    let baud = args.baud.unwrap_or(cfg.baud);
    let machine = SimOptions::machine(&cfg);
    let pacing = SimOptions {
        realtime: args.realtime,
        baud: args.pace,
        // With a plot, what the motors drove too, where the machine models it.
        sample_motion: args.plot.is_some()
            && (machine.resonance.iter().any(Option::is_some) || machine.melt_lag_s.is_some()),
        ..machine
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
    let plan = Plan {
        from_line: args.from_line,
        ..plan(&args.file, &cfg, info.tick_hz, origin)
    };
    if outline.is_some()
        && (origin != [0.0; 4] || args.from_line.is_some() || info.tick_hz != SIM_TICK_HZ)
    {
        mode.warn = false;
        outline = Some(crate::program::check(&plan, mode)?);
    }
    if let Some(o) = &outline {
        say_step_rate_cap(o);
    }
    let checked = Instant::now();
    let moves = outline.as_ref().map(|o| o.moves);
    let bar = match (args.quiet, moves) {
        (true, _) => ProgressBar::hidden(),
        (false, Some(n)) => ProgressBar::new(n as u64),
        (false, None) => ProgressBar::no_length(),
    };
    bar.set_style(
        ProgressStyle::with_template(
            "{bar:40} {pos}/{len} moves finished  {msg}  [{elapsed_precise}]",
        )
        .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let start = Instant::now();
    let plain = (!args.quiet && !std::io::stderr().is_terminal()).then(|| Cell::new(start));
    let planned_s = outline.as_ref().map_or(0.0, |o| o.planned_s);
    let bar = Bar {
        bar,
        sent: Cell::new(None),
        sent_moves: Cell::new(0),
        done: Cell::new(Done::default()),
        total: planned_s,
        moves: moves.unwrap_or(0),
        plain,
    };
    let send_mode = SendMode {
        lenient: args.lenient,
        optional_stop: args.optional_stop,
    };
    let say = |line: &str| bar.say(line);
    let mut steps = FileSteps::open(&plan, send_mode, planned_s, &say)
        .map_err(|e| UsageError::new(e.to_string()))?;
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
    let streamed = stream_steps(client, &mut steps, &bar, &controls);
    drop(raw);
    if let Err(SessionError::Program(e)) = &streamed {
        // The board has finished what it was sent: say where it stands.
        let at = match client.status(Duration::from_secs(5)) {
            Ok(s) => {
                let mm = paw_host::to_mm(s.position);
                format!(
                    "; the board stands at X{:.3} Y{:.3} Z{:.3} E{:.3}",
                    mm[0], mm[1], mm[2], mm[3]
                )
            }
            Err(_) => String::new(),
        };
        return Err(anyhow!("{e}{at}"));
    }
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
    let (moves, planned_s) = match &outline {
        Some(o) => (o.moves, o.planned_s),
        None => steps.seen(),
    };
    let streamed = Streamed {
        done: bar.done.get(),
        elapsed_s: start.elapsed().as_secs_f64(),
        send_rate_moves_per_s: bar.send_rate(),
        interrupted,
        planned: (moves, planned_s),
        check: outline.as_ref().map(|o| (o.seconds, o.lines_per_s())),
        first_move_s: bar.sent.get().map(|(a, _)| (a - checked).as_secs_f64()),
    };
    let kept = outline.as_ref().map(|o| o.offsets.stored);
    let mut report = Report::new(client, (&before, &status), streamed);
    report.work_offsets = outline
        .as_ref()
        .map(|o| paw_host::report::WorkOffsets::of(&o.offsets));
    let stats = client.link_stats();
    let samples = board.close();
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
        let pic = match outline.and_then(|o| o.timeline) {
            Some(mut pic) => {
                if let Some(at) = stopped_at {
                    pic.marks.push((at, "stopped here".into()));
                }
                pic
            }
            None => steps.timeline(stopped_at),
        };
        paw_plot::job::plot(&pic, &name(&args.file), p)?;
        if !samples.is_empty() {
            let machine = machine_plot_path(p);
            let loads: Vec<paw_plot::loads::Load> = samples
                .iter()
                .map(|s| {
                    let k = usize::from(s.axis);
                    let mm = |steps: f64| steps / cfg.steps_per_mm(k);
                    let t = s.tick as f64 / f64::from(paw_sim::SIM_TICK_HZ);
                    (t, k, mm(s.motor as f64), mm(s.load))
                })
                .collect();
            let dt = paw_sim::SAMPLE_TICKS as f64 / f64::from(paw_sim::SIM_TICK_HZ);
            paw_plot::loads::plot(&loads, dt, &name(&args.file), &machine)?;
            eprintln!(
                "the simulated machine's motors and carriages: {}",
                machine.display()
            );
        }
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
    if let Some(now) = kept {
        keep_offsets(args.config.as_deref(), &cfg, &now)?;
    }
    Ok(())
}

/// A job that ran to its end keeps the offsets its G10, G28.1 and G30.1 lines set, beside the
/// machine config, as Grbl keeps them (a stopped job keeps none of them: which of its lines
/// ran is the board's, not the program's, to say).
fn keep_offsets(
    config: Option<&std::path::Path>,
    cfg: &paw_gcode::MachineConfig,
    now: &paw_gcode::wcs::Stored,
) -> Result<()> {
    if *now == cfg.offsets {
        return Ok(());
    }
    match paw_gcode::config_file::config_path(config) {
        Some(c) => {
            let file = paw_gcode::config_file::offsets_path(&c);
            paw_gcode::config_file::save_offsets(&file, now)?;
            eprintln!("work offsets kept in {}", file.display());
        }
        None => eprintln!(
            "the work offsets the program set are not kept: no machine config file to keep them beside"
        ),
    }
    Ok(())
}

/// Where `--plot PATH` puts the simulated machine's picture: `PATH` with `-machine` before its
/// extension.
fn machine_plot_path(plot: &std::path::Path) -> std::path::PathBuf {
    let stem = plot.file_stem().unwrap_or_default().to_string_lossy();
    let ext = plot.extension().unwrap_or_default().to_string_lossy();
    plot.with_file_name(format!("{stem}-machine.{ext}"))
}
