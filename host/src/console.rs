//! `paw console`: type G-code (and a few of paw's own commands) at a board and see its replies
//! — the MDI line of GRBL senders.

use std::io::BufRead;
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;

use anyhow::Result;
use paw_gcode::job;
use paw_host::mdi::{Mdi, Ran};
use paw_host::Progress;
use paw_proto::msg::Command;

use crate::config::load_config;

/// Prints what a stream says, prefixed as a console reply.
struct Replies;

impl Progress for Replies {
    fn moved(&self, _: f64, _: f64) {}
    fn note(&self, line: &str) {
        println!("{line}");
    }
    fn abandoned(&self, why: &str) {
        println!("{why}");
    }
    fn finished(&self, _: f64) {}
}

const HELP: &str = "G-code lines run one at a time (modal state carries over: G91, F, G92 …); \
paw's own: status, unlock, help, quit";

/// `paw console --port PATH [--config FILE]`: one line of stdin at a time. Each G-code line is
/// interpreted after the ones before it (so modes carry over), planned, checked and run to its
/// end, then answered `ok` or with its error; nothing of a bad line runs.
pub fn run(
    board: &crate::serve::PortArgs,
    takeover: &crate::serve::TakeoverArgs,
    config: Option<&Path>,
) -> Result<()> {
    let cfg = load_config(config)?;
    let (mut client, info) = board.connect()?;
    let t = Duration::from_secs(3);
    let start = paw_host::to_mm(
        takeover
            .claim(&mut client, &AtomicBool::new(false))?
            .position,
    );
    for c in job::configure(&cfg, info.tick_hz) {
        client.send(c, t)?;
    }
    println!("paw console on {}: {HELP}", board.port);
    // The dialect a line at a time (the interpreter `paw send` runs over a file): modes,
    // position and offsets carry over; a line the board refuses leaves them as they were.
    let mut mdi = Mdi::new(&cfg, start, info.tick_hz);
    // Ctrl-C (SIGTERM, SIGHUP) while a line runs stops it at the acceleration limit and the
    // console goes on; at the prompt it ends the console.
    let stop = Arc::new(AtomicBool::new(false));
    let running = Arc::new(AtomicBool::new(false));
    let (flag, busy) = (stop.clone(), running.clone());
    let _ = ctrlc::set_handler(move || {
        if busy.load(Ordering::Relaxed) {
            flag.store(true, Ordering::Relaxed);
        } else {
            std::process::exit(130);
        }
    });
    for line in std::io::stdin().lock().lines() {
        let line = line?;
        match line.trim().to_ascii_lowercase().as_str() {
            "" => continue,
            "quit" | "exit" => break,
            "help" => println!("{HELP}"),
            "status" => {
                let s = client.status(t)?;
                let mm = paw_host::to_mm(s.position);
                println!(
                    "{:?} X{:.3} Y{:.3} Z{:.3} E{:.3} queue {}",
                    s.state, mm[0], mm[1], mm[2], mm[3], s.queue_depth
                );
            }
            "unlock" => {
                client.send(Command::Unlock, t)?;
                println!("ok");
            }
            _ => {
                let (job, warnings) = match mdi.interpret(&line) {
                    Ok(r) => r,
                    Err(e) => {
                        println!("error: {}", e.msg);
                        continue;
                    }
                };
                for w in &warnings {
                    println!("warning: {w}");
                }
                stop.store(false, Ordering::Relaxed);
                running.store(true, Ordering::Relaxed);
                let ran = mdi.run(&mut client, &job, &Replies, &*stop);
                running.store(false, Ordering::Relaxed);
                match ran {
                    Ok(Ran::Stopped(mm)) => println!(
                        "stopped at X{:.3} Y{:.3} Z{:.3} E{:.3}",
                        mm[0], mm[1], mm[2], mm[3]
                    ),
                    Ok(Ran::Done) => println!("ok"),
                    Ok(Ran::Refused(i, code)) => {
                        println!("error: the board refused command {i} ({code:?})")
                    }
                    Err(e) => println!("error: {e}"),
                }
            }
        }
    }
    Ok(())
}
