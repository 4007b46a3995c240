//! `paw sim` and `paw status`: serve the simulated board on a pseudo-terminal, ask a board.

use std::io::Write;
use std::path::PathBuf;
use std::time::Duration;

use anyhow::{Context, Result};
use clap::Args;
use paw_hal::switch::CONTROLS;
use paw_host::{Client, SerialTransport};
use paw_proto::transport::{Faulty, Transport};
use paw_sim::{Paced, SimBoard};

use crate::UsageError;

/// Options of `paw sim`.
#[derive(Debug, Args)]
pub struct SimArgs {
    /// Record every step, output change and switch change to this CSV file, written as the board
    /// runs: `tick,channel,value` — an axis (`x` … `e`) and its direction (1/-1), an output
    /// (`spindle`, `fan`, `servo0` …) and its value, or a switch (`limit_x` …) and its level.
    #[arg(long)]
    pub trace: Option<PathBuf>,
    /// Corrupt the board's link at this rate per byte (flips, drops, duplicates, garbage), both ways.
    #[arg(long, default_value_t = 0.0)]
    pub faults: f64,
    /// Pace motion like a real board instead of as fast as possible.
    #[arg(long)]
    pub realtime: bool,
    /// Machine configuration whose `[sim]` table places the switches the board sees, and whose
    /// `[joint.N]` tables fit its DC joints' rotors.
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Stop after this many seconds (default: run until interrupted).
    #[arg(long)]
    pub seconds: Option<f64>,
    /// Serve a simulated STM32 UART bootloader (AN3155) instead of the board.
    #[arg(long)]
    pub bootloader: bool,
    /// Product ID the simulated bootloader reports (default 0x413, STM32F405/407).
    #[arg(long, value_parser = parse_hex)]
    pub chip_id: Option<u16>,
    /// Pace the link like a serial line at this baud, both ways: 8N1 for the board (which then
    /// runs on the wall clock, as with --realtime), 8E1 for --bootloader.
    #[arg(long, value_name = "BAUD")]
    pub pace: Option<u32>,
    /// When the bootloader stops, write its whole flash (1 MiB) to this file.
    #[arg(long)]
    pub dump: Option<PathBuf>,
    /// Bootloader fault: answer the N-th Write Memory (0-based) with a NACK.
    #[arg(long, value_name = "N")]
    pub nack_write: Option<usize>,
    /// Bootloader fault: stop answering after N Write Memory commands (a dropped connection).
    #[arg(long, value_name = "N")]
    pub drop_after_writes: Option<usize>,
}

/// The longest `--seconds`: about 115 days.
const MAX_SECONDS: f64 = 1.0e7;

fn parse_hex(s: &str) -> Result<u16, String> {
    u16::from_str_radix(s.trim_start_matches("0x"), 16).map_err(|e| format!("{s}: {e}"))
}

/// Runs `paw sim`: prints the pseudo-terminal's path, then serves until stopped.
pub fn sim(args: &SimArgs) -> Result<()> {
    if !(0.0..=1.0).contains(&args.faults) {
        return Err(UsageError::arg("--faults", "must be between 0 and 1").into());
    }
    if let Some(s) = args.seconds {
        if !(s > 0.0 && s <= MAX_SECONDS) {
            return Err(UsageError::arg(
                "--seconds",
                format!("{s} is not a time between 0 and {MAX_SECONDS} s"),
            )
            .into());
        }
    }
    if !args.bootloader && (args.nack_write.is_some() || args.drop_after_writes.is_some()) {
        return Err(UsageError::new(
            "--nack-write and --drop-after-writes are bootloader faults: add --bootloader",
        )
        .into());
    }
    if args.bootloader && (args.trace.is_some() || args.realtime) {
        return Err(
            UsageError::new("--trace and --realtime are for the board, not --bootloader").into(),
        );
    }
    let (io, slave, path) = open_pty()?;
    if args.bootloader {
        // Ctrl-C, SIGTERM and SIGHUP end the session as `--seconds` does, the dump written:
        // caught before the path is printed, so a client that reads it and signals is heard.
        let stop = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
        let on_signal = stop.clone();
        let _ =
            ctrlc::set_handler(move || on_signal.store(true, std::sync::atomic::Ordering::Relaxed));
        println!("{path}");
        return bootloader(args, io, slave, stop);
    }
    println!("{path}");
    if args.pace == Some(0) {
        return Err(UsageError::arg("--pace", "a baud rate must be greater than zero").into());
    }
    let mut board = SimBoard::new();
    board.realtime = args.realtime || args.pace.is_some();
    if let Some(p) = &args.config {
        paw_host::SimOptions::machine(&crate::config::load_config(Some(p))?).place(&mut board);
    }
    if args.trace.is_some() {
        board.pins.trace = Some(Vec::new());
        board.pins.sample_motion = true;
    }
    let mut trace = match &args.trace {
        Some(path) => {
            let f = std::fs::File::create(path).with_context(|| format!("{}", path.display()))?;
            let mut w = std::io::BufWriter::new(f);
            writeln!(w, "{}", paw_sim::TRACE_HEADER)?;
            Some(w)
        }
        None => None,
    };
    match (args.faults > 0.0, args.pace) {
        (true, Some(baud)) => {
            let mut io = Paced::new(Faulty::new(io, args.faults, 0x5eed), baud);
            serve_loop(&mut board, &mut io, args.seconds, &mut trace)?;
        }
        (true, None) => {
            let mut io = Faulty::new(io, args.faults, 0x5eed);
            serve_loop(&mut board, &mut io, args.seconds, &mut trace)?;
        }
        (false, Some(baud)) => {
            serve_loop(
                &mut board,
                &mut Paced::new(io, baud),
                args.seconds,
                &mut trace,
            )?;
        }
        (false, None) => serve_loop(&mut board, &mut { io }, args.seconds, &mut trace)?,
    }
    drop(slave);
    Ok(())
}

/// `paw sim --bootloader`: the simulated AN3155 bootloader on the pseudo-terminal.
fn bootloader(
    args: &SimArgs,
    mut io: SerialTransport,
    slave: impl Sized,
    stop: std::sync::Arc<std::sync::atomic::AtomicBool>,
) -> Result<()> {
    use std::sync::atomic::Ordering;
    let mut bl = paw_sim::Bootloader {
        baud: args.pace,
        ..Default::default()
    };
    if let Some(id) = args.chip_id {
        bl.chip_id = id;
    }
    bl.faults = paw_sim::Faults {
        nack_write: args.nack_write,
        drop_after_writes: args.drop_after_writes,
    };
    let flag = stop.clone();
    let seconds = args.seconds;
    let timer = std::thread::spawn(move || {
        if let Some(s) = seconds {
            std::thread::sleep(Duration::from_secs_f64(s));
            flag.store(true, Ordering::Relaxed);
        }
    });
    if args.faults > 0.0 {
        // Line noise on the bootloader's line too: the client must notice (checksums, NACKs).
        bl.serve(&mut Faulty::new(io, args.faults, 0x5eed), &stop)?;
    } else {
        bl.serve(&mut io, &stop)?;
    }
    drop(timer);
    drop(slave);
    if let Some(go) = bl.go {
        let (sp, reset) = bl.vectors();
        println!("go {go:#010x}: initial SP {sp:#010x}, reset vector {reset:#010x}");
    }
    if let Some(p) = &args.dump {
        std::fs::write(p, &bl.flash.mem).with_context(|| p.display().to_string())?;
    }
    Ok(())
}

/// Runs `paw ports`: one line per serial port, path then what it is.
pub fn ports() -> Result<()> {
    let list = paw_host::serial::ports()?;
    if list.is_empty() {
        eprintln!(
            "no serial ports found (with no board attached, `paw send` uses the simulated one)"
        );
    }
    for (path, what) in list {
        println!("{path}\t{what}");
    }
    Ok(())
}

/// The board a command talks to: `--port PATH [--baud N]`.
#[derive(Debug, Args)]
pub struct PortArgs {
    /// Serial port (or pseudo-terminal) of the board.
    #[arg(long)]
    pub port: String,
    /// Baud rate.
    #[arg(long, default_value_t = 115_200)]
    pub baud: u32,
}

/// What to do with a job another sender left running or held on the board.
#[derive(Debug, Args, Clone, Copy, Default)]
pub struct TakeoverArgs {
    /// The board runs or holds a job from another sender: wait for it to finish (resuming a
    /// held one) first.
    #[arg(long, conflicts_with = "flush")]
    pub resume: bool,
    /// The board runs or holds a job from another sender: stop it at the acceleration limit
    /// and drop its queue first, then start from where it stands.
    #[arg(long)]
    pub flush: bool,
}

impl TakeoverArgs {
    /// The board idle for this command (or the refusal, naming these flags), acting on
    /// `controls` (Ctrl-C) while it waits; its status.
    pub fn claim<T: paw_proto::transport::Transport>(
        &self,
        client: &mut Client<T>,
        controls: &dyn paw_host::operator::Controls,
    ) -> Result<paw_proto::msg::Status> {
        let leftover = if self.resume {
            paw_host::claim::Leftover::Resume
        } else if self.flush {
            paw_host::claim::Leftover::Flush
        } else {
            paw_host::claim::Leftover::Refuse
        };
        paw_host::claim::claim(client, leftover, controls).map_err(|e| match e {
            e @ paw_host::SessionError::Busy { .. } => anyhow::anyhow!(
                "{e}. `--resume` waits for it to finish first, `--flush` stops it at the acceleration limit and drops its queue"
            ),
            e => e.into(),
        })
    }
}

impl PortArgs {
    /// Opens the port and shakes hands: the client and the board's hello.
    pub fn connect(&self) -> Result<(Client<SerialTransport>, paw_proto::msg::DeviceInfo)> {
        let mut client = Client::new(SerialTransport::open(&self.port, self.baud)?);
        let info = client.connect(Duration::from_secs(3))?;
        Ok((client, info))
    }
}

/// Runs `paw status --port PATH`: one status report, as text, with the work offsets kept
/// beside the machine config (`config`, or the search path's).
pub fn status(board: &PortArgs, config: Option<&std::path::Path>) -> Result<()> {
    let cfg = crate::config::load_config(config)?;
    let (mut client, info) = board.connect()?;
    let t = Duration::from_secs(3);
    let s = client.status(t)?;
    println!(
        "firmware {}.{}.{}  protocol {}  tick {} Hz  queue {}",
        info.firmware.0,
        info.firmware.1,
        info.firmware.2,
        info.protocol,
        info.tick_hz,
        info.queue_capacity
    );
    let mm = |um: i32| paw_proto::units::Micrometres(um).to_mm();
    println!(
        "state {:?}  X {:.3} Y {:.3} Z {:.3} E {:.3} mm  steps {:?}  queue {}  trace {:#010x}  starved stops {}",
        s.state,
        mm(s.position[0]),
        mm(s.position[1]),
        mm(s.position[2]),
        mm(s.position[3]),
        s.steps,
        s.queue_depth,
        s.trace_checksum,
        s.starved
    );
    println!("{}", work_line(&cfg.offsets, paw_host::to_mm(s.position)));
    if s.switches != 0 {
        let closed: Vec<&str> = paw_hal::switch::names(s.switches).collect();
        println!("switches closed: {}", closed.join(", "));
    }
    if let Some(p) = client.last_probe(t)? {
        println!("{}", paw_host::cycles::probe_line(&p));
    }
    // The DC joints' loops (a board that has none answers each as not configured).
    for j in paw_host::arm::query_joints(&mut client, 0..paw_hal::JOINTS as u8)? {
        if j.configured {
            println!(
                "dc joint {}: {:.3}°  tracking error {:.3}° (peak {:.3}°)  {} updates",
                j.joint, j.angle_deg, j.tracking_deg, j.peak_tracking_deg, j.updates
            );
        }
    }
    Ok(())
}

/// The work position in G54 and every system whose origin is set, as `paw status` prints it.
fn work_line(kept: &paw_gcode::wcs::Stored, machine: [f64; 4]) -> String {
    let w = kept.systems[0];
    let mut out = format!(
        "work G54  X {:.3} Y {:.3} Z {:.3} mm",
        machine[0] - w[0],
        machine[1] - w[1],
        machine[2] - w[2]
    );
    let set: Vec<String> = paw_gcode::wcs::SYSTEMS
        .iter()
        .zip(kept.systems)
        .filter(|(_, v)| *v != [0.0; 3])
        .map(|(n, v)| format!("{n} {:.3},{:.3},{:.3}", v[0], v[1], v[2]))
        .collect();
    out += &match set.is_empty() {
        true => "  offsets: none set".to_string(),
        false => format!("  offsets (machine mm): {}", set.join("  ")),
    };
    for (n, v) in [("G28", kept.g28), ("G30", kept.g30)] {
        if v != [0.0; 3] {
            out += &format!("  {n} {:.3},{:.3},{:.3}", v[0], v[1], v[2]);
        }
    }
    out
}

/// Runs `paw status --port PATH --watch`: a line every 250 ms — state, position, path speed
/// (from the last two reports), queue depth — until Ctrl-C or `count` lines.
pub fn watch(board: &PortArgs, count: Option<u64>) -> Result<()> {
    let (mut client, _) = board.connect()?;
    let t = Duration::from_secs(3);
    let mut last: Option<(std::time::Instant, [i32; 4])> = None;
    let mut n = 0u64;
    while count.is_none_or(|c| n < c) {
        let s = client.status(t)?;
        let now = std::time::Instant::now();
        let mm = paw_host::to_mm(s.position);
        let speed = last.map_or(0.0, |(at, p)| {
            paw_host::path_speed(p, s.position, now.duration_since(at).as_secs_f64())
        });
        println!(
            "{:?}  X {:.3} Y {:.3} Z {:.3} E {:.3} mm  {speed:.0} mm/min  queue {}",
            s.state, mm[0], mm[1], mm[2], mm[3], s.queue_depth
        );
        last = Some((now, s.position));
        n += 1;
        std::thread::sleep(Duration::from_millis(250));
    }
    Ok(())
}

/// Runs `paw unlock --port PATH`: clears a latched e-stop or alarm and says what the board is.
pub fn unlock(board: &PortArgs) -> Result<()> {
    let (mut client, _) = board.connect()?;
    let t = Duration::from_secs(3);
    let before = client.status(t)?.state;
    client.send(paw_proto::msg::Command::Unlock, t)?;
    let after = client.status(t)?;
    println!("was {before:?}, now {:?}", after.state);
    Ok(())
}

/// Serves `board` on `io` for `seconds` (forever when `None`), streaming the step trace; the
/// buttons named on stdin are pressed as they come.
fn serve_loop<T: Transport>(
    board: &mut SimBoard,
    io: &mut T,
    seconds: Option<f64>,
    trace: &mut Option<impl Write>,
) -> Result<()> {
    Ok(board.serve_for(io, seconds, &button_lines(), trace)?)
}

/// The board's buttons as lines on stdin (`estop`, `hold`, `start`), read in a thread.
fn button_lines() -> std::sync::mpsc::Receiver<u16> {
    use std::io::BufRead;
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        for line in std::io::stdin().lock().lines() {
            let Ok(line) = line else { break };
            let name = line.trim();
            if name.is_empty() {
                continue;
            }
            let Some(bit) = paw_hal::switch::named(name).filter(|b| b & CONTROLS != 0) else {
                eprintln!("paw sim: `{name}` is not a button (estop, hold, start)");
                continue;
            };
            if tx.send(bit).is_err() {
                break;
            }
        }
    });
    rx
}

/// A pseudo-terminal for `paw sim`: the transport the board serves, the slave end to keep open,
/// and the path for the host to open.
#[cfg(unix)]
fn open_pty() -> Result<(SerialTransport, impl Sized, String)> {
    Ok(paw_host::serial::pty_pair()?)
}

#[cfg(not(unix))]
fn open_pty() -> Result<(SerialTransport, Box<()>, String)> {
    anyhow::bail!("paw sim serves on a pseudo-terminal, which this system does not have")
}
