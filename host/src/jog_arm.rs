//! `paw jog --arm ARM.toml`: live task-space targets for the arm's tool (the seed's step 9)
//! through [`paw_host::arm_jog::ArmJog`], from stdin lines or the keyboard, to a board (the
//! simulated one, on the wall clock, unless `--port`).

use std::io::{BufRead, IsTerminal};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use anyhow::Result;
use paw_arm::arm::plan_arm;
use paw_host::arm::approach;
use paw_host::arm_drive::{drive, Input, Target};
use paw_host::arm_jog::{ArmJog, Pad, PadRange};
use paw_host::SimOptions;
use serde::Serialize;

use crate::jog::JogArgs;
use crate::UsageError;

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
    let mut jog = ArmJog::new(plan.arm, plan.elbow, out.clone(), start, args.t_nav)
        .map_err(UsageError::new)?;
    if !(args.speed > 0.0 && args.speed <= 1000.0) {
        return Err(UsageError::new("--speed: must be > 0 and at most 1000 mm/s").into());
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
    for c in approach(&out, jog.joints(), info.tick_hz).map_err(UsageError::new)? {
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
        let text = crate::output::read(script)?;
        let events = paw_host::gamepad::parse_script(&script.display().to_string(), &text)?;
        pad = Some(Pad::new([PadRange::XPAD_STICK; 3]));
        // All of them before the first period (the channel holds them): each applies when its
        // time on the jog's clock comes, never later because a thread was slow to hand it on.
        paw_host::gamepad::replay(events, tx);
    } else if let Some(path) = &args.gamepad {
        let (ranges, source, name) =
            paw_host::gamepad::open(path).map_err(|e| UsageError::arg("--gamepad", e))?;
        eprintln!("gamepad: {name}");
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
    let (targets, final_pose, pad_refusals) =
        drive(client, &mut jog, (&rx, pad), &drives, &mut |l| {
            println!("{l}")
        })?;
    let errors: Vec<String> = client.refusals();
    conn.close();
    let max_lag_s = targets.iter().filter_map(|t| t.lag_s).fold(0.0, f64::max);
    let (count, refused) = (
        targets.len(),
        targets.iter().filter(|t| t.refused.is_some()).count(),
    );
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
    if !errors.is_empty() {
        Err(anyhow::anyhow!("the board refused {}", errors.join(", ")))
    } else if refused > 0 {
        Err(anyhow::anyhow!(
            "{refused} of {count} targets refused (out of reach or past a joint's range): the arm did not go there"
        ))
    } else {
        Ok(())
    }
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
