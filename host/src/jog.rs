//! `paw jog`: keyboard jogging through the via-point streamer (the seed's joystick example).
//!
//! Every `T_nav` the jogger takes the keys held now as a via point: the target moves by the jog
//! speed × `T_nav` in the held directions, and paw-plan's [`ViaStreamer`] starts a cubic from
//! the current desired position and velocity to it. Each cubic goes to the board as a
//! joint-space segment; the board runs them back to back, so the tool lags the keys by at most
//! `T_nav`, with position and velocity continuous.

use std::time::Duration;

use anyhow::Result;
use paw_plan::ViaStreamer;
use paw_proto::msg::{Command, JointSegment};

/// Jog directions held during one navigation period: −1, 0 or +1 per axis (X, Y, Z).
pub type Held = [i8; 3];

/// Turns held keys into via points and joint segments.
#[derive(Debug, Clone)]
pub struct Jogger {
    via: ViaStreamer<f64, 3>,
    target: [f64; 3],
    moving: bool,
    t: f64,
    /// Navigation period, s.
    pub t_nav: f64,
    /// Jog speed, mm/s.
    pub speed: f64,
}

impl Jogger {
    /// A jogger at `start` (mm).
    pub fn new(start: [f64; 3], t_nav: f64, speed: f64) -> Result<Self> {
        Ok(Self {
            via: ViaStreamer::new(0.0, start)?,
            target: start,
            moving: false,
            t: 0.0,
            t_nav,
            speed,
        })
    }

    /// The segment for the next navigation period, given the keys held now; `None` when
    /// nothing is held and the tool is already at rest.
    pub fn step(&mut self, held: Held) -> Result<Option<Command>> {
        if held == [0; 3] && !self.moving {
            return Ok(None);
        }
        self.moving = held != [0; 3];
        let step = self.speed * self.t_nav;
        let mut v_end = [0.0; 3];
        for k in 0..3 {
            self.target[k] += f64::from(held[k]) * step;
            // Still moving at the end if the key is held: aim to arrive at jog speed.
            v_end[k] = f64::from(held[k]) * self.speed;
        }
        self.via.push(self.t, self.target, v_end, self.t_nav)?;
        self.t += self.t_nav;
        let um = |mm: f64| (mm * 1000.0).round() as i32;
        Ok(Some(Command::Segment(JointSegment {
            duration_us: (self.t_nav * 1e6).round() as u32,
            end: [
                um(self.target[0]),
                um(self.target[1]),
                um(self.target[2]),
                0,
            ],
            end_velocity: [um(v_end[0]), um(v_end[1]), um(v_end[2]), 0],
        })))
    }

    /// Where the jog has gone (mm).
    pub fn target(&self) -> [f64; 3] {
        self.target
    }
}

/// `paw jog --port PATH`: arrows move X/Y, PageUp/PageDown Z, `+`/`-` change the speed, `q` quits.
pub fn run(port: &str, baud: u32) -> Result<()> {
    use crossterm::event::{poll, read, Event, KeyCode, KeyEventKind};
    use crossterm::terminal::{disable_raw_mode, enable_raw_mode};

    let mut client = crate::client::Client::new(crate::serial::SerialTransport::open(port, baud)?);
    let t = Duration::from_secs(3);
    client.connect(t)?;
    for c in crate::job::configure(&crate::config::MachineConfig::default()) {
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
