//! `paw jog --arm ARM.toml`: live task-space targets for the arm's tool (the seed's step 9)
//! through [`paw_host::arm_jog::ArmJog`], from stdin lines or the keyboard, to a board (the
//! simulated one, on the wall clock, unless `--port`).

use std::io::{BufRead, IsTerminal};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use anyhow::Result;
use paw_arm::arm::plan_arm;
use paw_arm::joints::Drive;
use paw_host::arm::approach;
use paw_host::arm_jog::{parse_line, ArmJog, ArmLine, Pad, PadEvent, PadRange};
use paw_host::jog::Pacer;
use paw_host::{Client, SimOptions};
use paw_proto::msg::{Command, Status};
use paw_proto::transport::Transport;
use serde::Serialize;

use crate::jog::JogArgs;
use crate::UsageError;

/// One target as `--report` writes it.
#[derive(Debug, Clone, Serialize)]
struct Target {
    /// The input line.
    line: String,
    /// The goal after it (x mm, y mm, φ degrees).
    goal: [f64; 3],
    /// Refused (the reason), the goal unchanged.
    refused: Option<String>,
    /// From reading the line to the board starting the first segment towards it, s.
    lag_s: Option<f64>,
    /// Where the tool stood when it next came to rest at this goal (x, y, φ).
    reached: Option<[f64; 3]>,
}

/// What `--report` writes.
#[derive(Debug, Clone, Serialize)]
struct Report {
    t_nav_s: f64,
    targets: Vec<Target>,
    /// The largest lag of all targets, s.
    max_lag_s: f64,
    /// Where the tool stood at the end (x, y, φ).
    final_pose: [f64; 3],
    /// Steering by a game controller refused for leaving the reach or a joint's range.
    pad_refusals: usize,
    /// Commands the board refused.
    errors: Vec<String>,
}

/// What the jog loop hears from its input thread.
pub enum Input {
    /// A line and when it arrived.
    Line(String, Instant),
    /// A game controller's event.
    Pad(PadEvent),
    /// The input ended.
    End,
}

/// `paw jog --arm ARM.toml [--port P] [--config F] [--t-nav S] [--speed V] [--report R]`.
pub fn run(args: &JogArgs) -> Result<()> {
    let Some(path) = &args.arm else {
        return Ok(());
    };
    if let Some(p) = &args.report {
        crate::send::writable(p, "--report")?;
    }
    let cfg = crate::config::load_config(args.config.as_deref())?;
    let name = path.display().to_string();
    let (plan, file) = plan_arm(&name, &crate::output::read(path)?)?;
    let out = crate::arm_send::outputs(&file, &cfg)?;
    let drives = out.drives();
    let p0 = plan.poses[0];
    let start = [p0.x, p0.y, p0.z.to_degrees()];
    let mut jog =
        ArmJog::new(plan.arm, plan.elbow, out.clone(), start, args.t_nav).map_err(UsageError)?;
    if !(args.speed > 0.0 && args.speed <= 1000.0) {
        return Err(UsageError("--speed: must be > 0 and at most 1000 mm/s".into()).into());
    }
    jog.speed = args.speed;
    let t = Duration::from_secs(10);
    let sim = SimOptions {
        realtime: true,
        ..SimOptions::machine(&cfg)
    };
    let mut conn = paw_host::Board::open(args.port.as_deref(), args.baud, sim)?;
    let client = &mut conn.client;
    let info = client.connect(t)?;
    for c in out.setup() {
        client.send(c, t)?;
    }
    for c in approach(&out, jog.joints(), info.tick_hz).map_err(UsageError)? {
        client.send(c, t)?;
    }
    client.wait_idle()?;
    println!(
        "paw jog --arm: tool at ({:.3}, {:.3}, {:.3}°); x+/x-/y+/y- D mm, phi+/phi- D deg, goto X Y PHI, quit",
        start[0], start[1], start[2]
    );
    let (tx, rx) = mpsc::channel::<Input>();
    let mut pad = None;
    if let Some(script) = &args.gamepad_script {
        let events = crate::gamepad::read_script(script)?;
        pad = Some(Pad::new([PadRange::XPAD_STICK; 3]));
        std::thread::spawn(move || crate::gamepad::replay(events, tx));
    } else if let Some(path) = &args.gamepad {
        let (ranges, source) = crate::gamepad::open(path)?;
        pad = Some(Pad::new(ranges));
        std::thread::spawn(move || source.run(tx));
    } else if std::io::stdin().is_terminal() {
        std::thread::spawn(move || keys(tx));
    } else {
        std::thread::spawn(move || {
            for line in std::io::stdin().lock().lines() {
                let Ok(line) = line else { break };
                if tx.send(Input::Line(line, Instant::now())).is_err() {
                    return;
                }
            }
            let _ = tx.send(Input::End);
        });
    }
    let (targets, final_pose, pad_refusals) = drive(client, &mut jog, &rx, &drives, pad)?;
    let errors: Vec<String> = client
        .errors
        .iter()
        .map(|(i, c)| format!("command {i}: {c:?}"))
        .collect();
    conn.close();
    let max_lag_s = targets.iter().filter_map(|t| t.lag_s).fold(0.0, f64::max);
    println!(
        "{} targets, {} refused; lag at most {:.3} s (T_nav {} s)",
        targets.len(),
        targets.iter().filter(|t| t.refused.is_some()).count(),
        max_lag_s,
        args.t_nav
    );
    if let Some(p) = &args.report {
        let r = Report {
            t_nav_s: args.t_nav,
            targets,
            max_lag_s,
            final_pose,
            pad_refusals,
            errors: errors.clone(),
        };
        std::fs::write(p, serde_json::to_string_pretty(&r)? + "\n")?;
    }
    if errors.is_empty() {
        Ok(())
    } else {
        Err(anyhow::anyhow!("the board refused {}", errors.join(", ")))
    }
}

/// A target's first segment: its command index and the line's arrival.
struct Pending {
    target: usize,
    index: u32,
    read: Instant,
}

/// The jog loop: every `T_nav` the lines that arrived become goals, and the next via point goes
/// out paced; until the input ends and the tool stands at its goal.
fn drive<T: Transport>(
    client: &mut Client<T>,
    jog: &mut ArmJog,
    rx: &mpsc::Receiver<Input>,
    drives: &[Drive; 3],
    mut pad: Option<Pad>,
) -> Result<(Vec<Target>, [f64; 3], usize)> {
    let t = Duration::from_secs(10);
    let mut pacer = Pacer::new();
    let mut targets: Vec<Target> = Vec::new();
    // Targets taken since the last segment went out (their lag starts at their line).
    let mut fresh: Vec<(usize, Instant)> = Vec::new();
    let mut pending: Vec<Pending> = Vec::new();
    let mut last_sent: Option<u32> = None;
    let mut unreached: Option<usize> = None;
    let mut ended = false;
    let (mut steering, mut refusing, mut refused) = (false, false, 0);
    let mut period = Instant::now();
    loop {
        // Lines that arrived: each a new goal, or refused with the goal unchanged.
        while let Ok(input) = rx.try_recv() {
            let (line, at) = match input {
                Input::Line(line, at) => (line, at),
                Input::Pad(e) => {
                    if let Some(p) = pad.as_mut() {
                        p.feed(e);
                        ended |= p.quit();
                    }
                    continue;
                }
                Input::End => {
                    ended = true;
                    break;
                }
            };
            let parsed = parse_line(&line);
            let result = match parsed {
                Ok(None) => continue,
                Ok(Some(ArmLine::Quit)) => {
                    ended = true;
                    break;
                }
                Ok(Some(ArmLine::Goto(g))) => jog.set_goal(g),
                Ok(Some(ArmLine::Nudge(k, d))) => jog.nudge(k, d),
                Err(e) => Err(e),
            };
            if let Err(e) = &result {
                eprintln!("refused: {e}; the tool keeps its target {:?}", jog.goal());
            } else {
                fresh.push((targets.len(), at));
                unreached = Some(targets.len());
            }
            targets.push(Target {
                line,
                goal: jog.goal(),
                refused: result.err(),
                lag_s: None,
                reached: None,
            });
        }
        // A game controller steers: the goal one period ahead at the sticks' deflections.
        if let Some(p) = &pad {
            let held = if ended { [0.0; 3] } else { p.held() };
            if held != [0.0; 3] || steering {
                if let Err(e) = jog.steer(held) {
                    if !refusing {
                        eprintln!("refused: {e}; the tool keeps its target {:?}", jog.goal());
                    }
                    refused += usize::from(!refusing);
                    refusing = true;
                } else {
                    refusing = false;
                }
                unreached = unreached.or(Some(usize::MAX));
            }
            steering = held != [0.0; 3];
        }
        if let Some(cmds) = jog.step().map_err(UsageError)? {
            for c in cmds {
                if matches!(c, Command::Segment(_)) {
                    let index = pacer.send(client, c, t)?;
                    stamp(client, &mut pending, &mut targets, jog.t_nav);
                    for (target, read) in fresh.drain(..) {
                        pending.push(Pending {
                            target,
                            index,
                            read,
                        });
                    }
                    last_sent = Some(index);
                } else {
                    client.send(c, t)?;
                }
            }
        }
        // Until the next period: watch the segments finish (a target's lag is when its first
        // segment started: finished minus T_nav).
        let next = period + Duration::from_secs_f64(jog.t_nav);
        loop {
            let _ = client.pump()?;
            stamp(client, &mut pending, &mut targets, jog.t_nav);
            if Instant::now() >= next {
                break;
            }
            std::thread::sleep(Duration::from_millis(1));
        }
        period = next;
        let all_done = last_sent.is_none_or(|i| {
            client
                .last_finished
                .is_some_and(|f| f.wrapping_sub(i) as i32 >= 0)
        });
        if jog.arrived() && all_done && pending.is_empty() && !steering {
            if let Some(k) = unreached.take() {
                let s = client.status(t)?;
                let pose = jog.pose_of(angles(client, &s, drives, jog)?);
                println!("at ({:.3}, {:.3}, {:.3}°)", pose[0], pose[1], pose[2]);
                if let Some(target) = targets.get_mut(k) {
                    target.reached = Some(pose);
                }
            }
            if ended {
                let s = client.status(t)?;
                let pose = jog.pose_of(angles(client, &s, drives, jog)?);
                return Ok((targets, pose, refused));
            }
        }
    }
}

/// Each pending target whose first segment the board has finished gets its lag: from its
/// line to that segment's start (its end less `t_nav`).
fn stamp<T: Transport>(
    client: &Client<T>,
    pending: &mut Vec<Pending>,
    targets: &mut [Target],
    t_nav: f64,
) {
    let done = client.last_finished;
    pending.retain(|p| {
        let finished = done.is_some_and(|f| f.wrapping_sub(p.index) as i32 >= 0);
        if finished {
            let started = p.read.elapsed().as_secs_f64() - t_nav;
            targets[p.target].lag_s = Some(started.max(0.0));
        }
        !finished
    });
}

/// The joint angles (degrees) the board reports: steppers from their position, DC joints from
/// their encoders, servos as commanded (a servo reports nothing back).
fn angles<T: Transport>(
    client: &mut Client<T>,
    s: &Status,
    drives: &[Drive; 3],
    jog: &ArmJog,
) -> Result<[f64; 3]> {
    let mut q = jog.joints();
    for (j, d) in drives.iter().enumerate() {
        match *d {
            Drive::Stepper(k) => q[j] = f64::from(s.position[k]) / 1000.0,
            Drive::Dc(n) => {
                q[j] = f64::from(client.joint(n, Duration::from_secs(5))?.angle) / 1000.0
            }
            Drive::Servo(_) => {}
        }
    }
    Ok(q)
}

/// The keyboard: arrows move the goal 1 mm in x / y per press (held: repeated), PageUp /
/// PageDown turn φ 1°, `q` quits.
fn keys(tx: mpsc::Sender<Input>) {
    use crossterm::event::{read, Event, KeyCode, KeyEventKind};
    if crossterm::terminal::enable_raw_mode().is_err() {
        let _ = tx.send(Input::End);
        return;
    }
    loop {
        let Ok(Event::Key(k)) = read() else { continue };
        if k.kind == KeyEventKind::Release {
            continue;
        }
        let line = match k.code {
            KeyCode::Left => "x- 1",
            KeyCode::Right => "x+ 1",
            KeyCode::Down => "y- 1",
            KeyCode::Up => "y+ 1",
            KeyCode::PageDown => "phi- 1",
            KeyCode::PageUp => "phi+ 1",
            KeyCode::Char('q') | KeyCode::Esc => "quit",
            _ => continue,
        };
        if tx.send(Input::Line(line.into(), Instant::now())).is_err() || line == "quit" {
            break;
        }
    }
    let _ = crossterm::terminal::disable_raw_mode();
}
