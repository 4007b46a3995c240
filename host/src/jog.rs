//! `paw jog`: the keyboard loop around [`paw_host::jog::Jogger`].

use std::time::Duration;

use anyhow::Result;
use paw_host::jog::{Held, Jogger};

/// `paw jog --port PATH`: arrows move X/Y, PageUp/PageDown Z, `+`/`-` change the speed, `q` quits.
pub fn run(port: &str, baud: u32) -> Result<()> {
    use crossterm::event::{poll, read, Event, KeyCode, KeyEventKind};
    use crossterm::terminal::{disable_raw_mode, enable_raw_mode};

    let mut client = paw_host::Client::new(paw_host::SerialTransport::open(port, baud)?);
    let t = Duration::from_secs(3);
    client.connect(t)?;
    for c in paw_gcode::job::configure(&paw_gcode::MachineConfig::default()) {
        client.send(c, t)?;
    }
    let s = client.status(t)?;
    let start = [0, 1, 2].map(|k| f64::from(s.position[k]) / 1000.0);
    let mut jog = Jogger::new(start, 0.1, 10.0)?;
    println!("paw jog: arrows X/Y, PgUp/PgDn Z, +/- speed, q quits");
    enable_raw_mode()?;
    let result = (|| -> Result<()> {
        loop {
            let mut held: Held = [0; 3];
            let deadline = std::time::Instant::now() + Duration::from_secs_f64(jog.t_nav);
            while let Some(left) = deadline.checked_duration_since(std::time::Instant::now()) {
                if !poll(left)? {
                    break;
                }
                if let Event::Key(k) = read()? {
                    if k.kind == KeyEventKind::Release {
                        continue;
                    }
                    match k.code {
                        KeyCode::Left => held[0] = -1,
                        KeyCode::Right => held[0] = 1,
                        KeyCode::Down => held[1] = -1,
                        KeyCode::Up => held[1] = 1,
                        KeyCode::PageDown => held[2] = -1,
                        KeyCode::PageUp => held[2] = 1,
                        KeyCode::Char('+') => jog.speed = (jog.speed * 2.0).min(100.0),
                        KeyCode::Char('-') => jog.speed = (jog.speed / 2.0).max(0.5),
                        KeyCode::Char('q') | KeyCode::Esc => return Ok(()),
                        _ => {}
                    }
                }
            }
            if let Some(cmd) = jog.step(held)? {
                client.send(cmd, t)?;
            }
        }
    })();
    disable_raw_mode()?;
    result?;
    let s = client.wait_idle(Duration::from_secs(30))?;
    println!(
        "at X{:.3} Y{:.3} Z{:.3}",
        f64::from(s.position[0]) / 1000.0,
        f64::from(s.position[1]) / 1000.0,
        f64::from(s.position[2]) / 1000.0
    );
    Ok(())
}
