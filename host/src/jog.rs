//! `paw jog`: the keyboard loop around [`paw_host::jog::Jogger`], or jog lines from stdin.

use std::io::{BufRead, IsTerminal};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use anyhow::{anyhow, Result};
use paw_gcode::MachineConfig;
use paw_host::jog::{Held, Jogger};
use paw_host::jog_lines::{parse_jog_line, JogInput, JogLine, Jogged};
use paw_host::operator::{Controls, Operator};
use paw_host::{Client, SerialTransport};
use paw_proto::msg::Status;

use crate::config::load_config;

/// Options of `paw jog`.
#[derive(Debug, clap::Args)]
pub struct JogArgs {
    /// Serial port (or pseudo-terminal) of the board; the simulated board when
    /// absent.
    #[arg(long)]
    pub port: Option<String>,
    /// Baud rate.
    #[arg(long, default_value_t = 115_200)]
    pub baud: u32,
    /// Machine configuration (as `paw send`'s): the jog feed is kept within each axis'
    /// `max_feed`, and a jog outside the soft limits is refused; with --arm, its `[servo.N]`
    /// and `[joint.N]`.
    #[arg(long)]
    pub config: Option<std::path::PathBuf>,
    /// Jog an arm's tool (its file: links, elbow, `[joints]`, `[steps]`); it starts by moving to
    /// the file's first keypoint.
    #[arg(long)]
    pub arm: Option<std::path::PathBuf>,
    /// With --arm: the navigation period T_nav, s (each via point is reached T_nav after it is
    /// taken).
    #[arg(long, default_value_t = 0.1)]
    pub t_nav: f64,
    /// With --arm: the tool's speed along x and y, mm/s (φ turns at 30°/s).
    #[arg(long, default_value_t = 50.0)]
    pub speed: f64,
    /// With --arm: write every target, whether it was taken, its lag and where the tool got to,
    /// as JSON.
    #[arg(long)]
    pub report: Option<std::path::PathBuf>,
    /// With --arm: steer with a game controller (Linux's event interface): the left stick moves
    /// the tool in x / y, the right stick's x turns φ, Start or B ends. PATH is its
    /// /dev/input/eventN; without one, the first controller found.
    #[arg(long, value_name = "PATH", num_args = 0..=1, default_missing_value = "auto")]
    pub gamepad: Option<String>,
    /// With --arm: a controller's events from a file instead of a device, each line `MS CODE
    /// VALUE` (MS milliseconds of the jog's own time after the event before: ABS_X, ABS_Y,
    /// ABS_RX with xpad's −32768…32767, or BTN_START, BTN_EAST with 1 / 0).
    #[arg(long, value_name = "FILE")]
    pub gamepad_script: Option<std::path::PathBuf>,
    /// What to do with a job another sender left on the board (`--resume`, `--flush`).
    #[command(flatten)]
    pub takeover: crate::serve::TakeoverArgs,
}

/// `paw jog --port PATH [--config FILE]` (or `--arm`, [`crate::jog_arm`]). The board keeps the
/// axis settings it has (the last `paw send` configured them); positions travel in µm, so a jog
/// moves exactly what it prints.
pub fn run(args: &JogArgs) -> Result<()> {
    if args.arm.is_some() {
        return crate::jog_arm::run(args);
    }
    let cfg = load_config(args.config.as_deref())?;
    // No --port: the simulated board, as `paw send` starts one (on the wall clock: a jog is
    // watched as it moves).
    let sim = paw_host::SimOptions {
        realtime: true,
        ..paw_host::SimOptions::machine(&cfg)
    };
    let mut board = paw_host::Board::open(args.port.as_deref(), args.baud, sim)?;
    if board.is_simulated() {
        eprintln!("no --port: jogging the simulated board on {}", board.path);
    }
    let client = &mut board.client;
    client.connect(Duration::from_secs(3))?;
    let s = args
        .takeover
        .claim(client, &std::sync::atomic::AtomicBool::new(false))?;
    let r = if std::io::stdin().is_terminal() {
        keys(client, &cfg, &s)
    } else {
        lines(client, &cfg, std::io::BufReader::new(std::io::stdin()))
    };
    board.close();
    r
}

/// The position of `s` in mm.
fn mm(s: &Status) -> [f64; 4] {
    paw_host::to_mm(s.position)
}

fn print_position(s: &Status) {
    let p = mm(s);
    println!("at X{:.3} Y{:.3} Z{:.3} E{:.3}", p[0], p[1], p[2], p[3]);
}

/// The terminal's keys while a step jog runs: space, `q` or Ctrl-C stops it (`q` and Ctrl-C
/// then also quit); every other key waits its turn, as typed. (Not Esc: an arrow key's escape
/// sequence read in two pieces would look like one.)
#[derive(Default)]
struct StopKeys {
    later: std::cell::RefCell<std::collections::VecDeque<crossterm::event::KeyEvent>>,
}

impl StopKeys {
    /// A key typed during a jog, not yet handled.
    fn take(&self) -> Option<crossterm::event::KeyEvent> {
        self.later.borrow_mut().pop_front()
    }
}

impl Controls for StopKeys {
    fn poll(&self) -> Option<Operator> {
        use crossterm::event::{poll, read, Event, KeyCode, KeyEventKind, KeyModifiers};
        while poll(Duration::ZERO).unwrap_or(false) {
            let Ok(Event::Key(k)) = read() else { continue };
            if k.kind == KeyEventKind::Release {
                continue;
            }
            let ctrl_c =
                k.code == KeyCode::Char('c') && k.modifiers.contains(KeyModifiers::CONTROL);
            let quits = ctrl_c || k.code == KeyCode::Char('q');
            if quits || k.code != KeyCode::Char(' ') {
                self.later.borrow_mut().push_back(k);
            }
            if quits || k.code == KeyCode::Char(' ') {
                return Some(Operator::Stop);
            }
        }
        None
    }
}

/// Jog lines ([`parse_jog_line`]): `X 1` / `y -0.1` / `Z 10` move that axis by so many mm,
/// `stop` stops the motion — also while a jog runs; each jog waits for the board and prints
/// where it stands.
fn lines(
    client: &mut Client<SerialTransport>,
    cfg: &MachineConfig,
    input: impl BufRead + Send + 'static,
) -> Result<()> {
    let interrupted = std::sync::Arc::new(AtomicBool::new(false));
    let flag = interrupted.clone();
    let _ = ctrlc::set_handler(move || flag.store(true, Ordering::Relaxed));
    let input = JogInput::new(input, interrupted);
    while let Some(line) = input.next() {
        match parse_jog_line(&line).map_err(|e| anyhow!(e))? {
            None => continue,
            Some(JogLine::Stop) => {
                let s = paw_host::operator::abort(client, &AtomicBool::new(false))?;
                print_position(&s);
            }
            Some(JogLine::By(k, d)) => {
                if let Some(s) = jog_by(client, cfg, (k, d), &input)? {
                    print_position(&s);
                }
            }
        }
    }
    Ok(())
}

/// [`paw_host::jog_lines::jog_by`], saying why a jog did not run or stopped short; the
/// board's status after it (`None`: outside the soft limits, not moved).
fn jog_by(
    client: &mut Client<SerialTransport>,
    cfg: &MachineConfig,
    (k, d): (usize, f64),
    controls: &dyn Controls,
) -> Result<Option<Status>> {
    let s = match paw_host::jog_lines::jog_by(client, cfg, (k, d), controls)? {
        Jogged::Done(s) => s,
        Jogged::Stopped(s) => {
            eprintln!("stopped");
            s
        }
        Jogged::OutsideLimits {
            target,
            limits: (lo, hi),
        } => {
            eprintln!("{target:.3} is outside the soft limits [{lo}, {hi}]: not moved");
            return Ok(None);
        }
    };
    if let Some((i, code)) = client.errors.last() {
        return Err(anyhow!("the board refused the jog (command {i}: {code:?})"));
    }
    Ok(Some(s))
}

/// The axis and direction of an arrow or page key.
fn arrow(code: crossterm::event::KeyCode) -> Option<(usize, f64)> {
    use crossterm::event::KeyCode;
    Some(match code {
        KeyCode::Left => (0, -1.0),
        KeyCode::Right => (0, 1.0),
        KeyCode::Down => (1, -1.0),
        KeyCode::Up => (1, 1.0),
        KeyCode::PageDown => (2, -1.0),
        KeyCode::PageUp => (2, 1.0),
        _ => return None,
    })
}

/// Step sizes the digit keys `1`…`4` choose, mm.
const STEPS: [f64; 4] = [0.01, 0.1, 1.0, 10.0];

/// The keyboard: arrows move X/Y, PageUp/PageDown Z — continuously while held, or one step
/// per press after `1`…`4` chose 0.01/0.1/1/10 mm (`0`: continuous again); `+`/`-` change the
/// continuous speed, `q` quits.
fn keys(client: &mut Client<SerialTransport>, cfg: &MachineConfig, s: &Status) -> Result<()> {
    use crossterm::event::{poll, read, Event, KeyCode, KeyEventKind};
    use crossterm::terminal::{disable_raw_mode, enable_raw_mode};

    let t = Duration::from_secs(3);
    let start = [0, 1, 2].map(|k| paw_proto::units::Micrometres(s.position[k]).to_mm());
    // The slowest of X, Y, Z bounds the jog speed (mm/s).
    let top = cfg.axes[..3]
        .iter()
        .fold(f64::INFINITY, |m, a| m.min(a.max_feed / 60.0));
    let mut jog = Jogger::new(start, 0.1, 10.0f64.min(top))?;
    jog.hold_e(s.position[3]);
    println!(
        "paw jog: arrows X/Y, PgUp/PgDn Z, +/- speed; 1-4 steps of 0.01/0.1/1/10 mm, 0 continuous; q quits"
    );
    let mut step: Option<f64> = None;
    let mut pacer = paw_host::jog::Pacer::new();
    let typed = StopKeys::default();
    enable_raw_mode()?;
    let result = (|| -> Result<()> {
        loop {
            let mut held: Held = [0; 3];
            let deadline = std::time::Instant::now() + Duration::from_secs_f64(jog.t_nav);
            while let Some(left) = deadline.checked_duration_since(std::time::Instant::now()) {
                // Keys typed during a step jog first, in order.
                let event = match typed.take() {
                    Some(k) => Event::Key(k),
                    None if !poll(left)? => break,
                    None => read()?,
                };
                if let Event::Key(k) = event {
                    if k.kind == KeyEventKind::Release {
                        continue;
                    }
                    if let (Some(size), Some((axis, sign))) = (step, arrow(k.code)) {
                        // A step jog: exactly `size` mm from where the board stands.
                        let s = jog_by(client, cfg, (axis, sign * size), &typed)?;
                        if let Some(s) = s {
                            let p = mm(&s);
                            jog = Jogger::new([p[0], p[1], p[2]], 0.1, jog.speed)?;
                            jog.hold_e(s.position[3]);
                            print!(
                                "\rX{:.3} Y{:.3} Z{:.3}  step {size} mm   ",
                                p[0], p[1], p[2]
                            );
                            let _ = std::io::Write::flush(&mut std::io::stdout());
                        }
                        continue;
                    }
                    match k.code {
                        KeyCode::Char(c @ '1'..='4') => {
                            step = Some(STEPS[usize::from(c as u8 - b'1')]);
                        }
                        KeyCode::Char('0') => step = None,
                        KeyCode::Left => held[0] = -1,
                        KeyCode::Right => held[0] = 1,
                        KeyCode::Down => held[1] = -1,
                        KeyCode::Up => held[1] = 1,
                        KeyCode::PageDown => held[2] = -1,
                        KeyCode::PageUp => held[2] = 1,
                        KeyCode::Char('+') => jog.speed = (jog.speed * 2.0).min(top),
                        KeyCode::Char('-') => jog.speed = (jog.speed / 2.0).max(0.5),
                        KeyCode::Char('q') | KeyCode::Esc => return Ok(()),
                        _ => {}
                    }
                }
            }
            if let Some(cmd) = jog.step(held)? {
                pacer.send(client, cmd, t)?;
                let p = jog.target();
                print!(
                    "\rX{:.3} Y{:.3} Z{:.3}  {:.1} mm/s   ",
                    p[0], p[1], p[2], jog.speed
                );
                let _ = std::io::Write::flush(&mut std::io::stdout());
            }
        }
    })();
    disable_raw_mode()?;
    result?;
    let s = client.wait_idle()?;
    println!();
    print_position(&s);
    Ok(())
}
