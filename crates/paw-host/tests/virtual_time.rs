//! The simulated board in virtual time: what it runs depends on the commands alone, never on
//! how the host's bytes happened to arrive (a busy test machine once starved a job and changed
//! its trace when the board planned from half its host's latest batches).

use std::collections::VecDeque;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Arc;
use std::time::Duration;

use paw_host::{stream, Client, Silent};
use paw_proto::msg::Status;
use paw_proto::transport::{memory_pair, MemoryEnd, Transport};

/// The board's end of an in-memory link with a host late in the board's own time: it hands the
/// board the host's next frame only once the board's clock has gone `late` ticks past the
/// last one — or has stood still since the last read (the board waits for the host). A host
/// slower than the machine, as a busy test machine makes it, without a wall clock.
struct Late {
    end: MemoryEnd,
    late: u64,
    clock: Arc<AtomicU64>,
    held: VecDeque<u8>,
    /// The board's tick at the last frame handed over, and at the last read.
    last_frame: u64,
    last_read: u64,
}

impl Late {
    fn new(end: MemoryEnd, late: u64, clock: Arc<AtomicU64>) -> Self {
        Self {
            end,
            late,
            clock,
            held: VecDeque::new(),
            last_frame: 0,
            last_read: u64::MAX,
        }
    }
}

impl Transport for Late {
    fn write_all(&mut self, bytes: &[u8]) -> std::io::Result<()> {
        self.end.write_all(bytes)
    }
    fn read_available(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        let mut b = [0u8; 512];
        loop {
            let n = self.end.read_available(&mut b)?;
            if n == 0 {
                break;
            }
            self.held.extend(&b[..n]);
        }
        let now = self.clock.load(Ordering::Relaxed);
        let stood = now == self.last_read;
        self.last_read = now;
        let Some(end) = self.held.iter().position(|&x| x == 0) else {
            return Ok(0);
        };
        if !stood && now < self.last_frame + self.late {
            return Ok(0);
        }
        self.last_frame = now;
        let n = (end + 1).min(buf.len());
        for (o, x) in buf.iter_mut().zip(self.held.drain(..n)) {
            *o = x;
        }
        Ok(n)
    }
}

/// Passes of a 3-D surfacing program (as `xtask::cam` writes, smaller): short moves over a
/// wavy surface, half-circles turning round at each row's end, and between passes a retract,
/// the spindle off and on and a plunge that runs on into the first row — moves the board must
/// plan from what follows them, arriving in batches of every size.
fn program() -> String {
    let mut t = String::new();
    for pass in 0..3 {
        let depth = f64::from(pass) * 0.05;
        t.push_str("G21 G90 G17 G94\nM3 S12000\nG0 Z5\nG0 X0 Y0\nG1 Z-0.5 F600\n");
        for row in 0..4 {
            let y = f64::from(row) * 2.0;
            let forward = row % 2 == 0;
            for i in 0..40 {
                let k = if forward { i } else { 39 - i };
                let x = f64::from(k) * 0.1;
                let z = -depth - 0.5 + 0.3 * (x * 0.05).sin() * (y * 0.07).cos();
                t.push_str(&format!("G1 X{x:.3} Y{y:.3} Z{z:.4} F2400\n"));
            }
            let x = if forward { 3.9 } else { 0.0 };
            let g = if forward { 2 } else { 3 };
            t.push_str(&format!("G{g} X{x:.3} Y{:.3} I0 J0.5 F1800\n", y + 1.0));
            t.push_str(&format!("G{g} X{x:.3} Y{:.3} I0 J0.5\n", y + 2.0));
        }
        t.push_str("G0 Z5\nM5\n");
    }
    t.push_str("M30\n");
    t
}

/// The program streamed to a simulated board in virtual time whose host is `late` ticks of
/// board time behind it with each frame (never when `None`).
fn run(late: Option<u64>) -> Status {
    let cfg = paw_gcode::MachineConfig::default();
    let prog = paw_gcode::parse_bytes("surface.nc", program().as_bytes(), &cfg);
    assert!(prog.errors.is_empty(), "{:?}", prog.errors);
    let job = paw_gcode::job::build(&prog, &cfg, paw_host::SIM_TICK_HZ);
    let (host, dev) = memory_pair();
    let clock = Arc::new(AtomicU64::new(0));
    let c = clock.clone();
    let stop = Arc::new(AtomicBool::new(false));
    let flag = stop.clone();
    let handle = std::thread::spawn(move || {
        let mut board = paw_sim::SimBoard::new();
        board.clock = Some(c.clone());
        match late {
            Some(late) => board.run(&mut Late::new(dev, late, c), &flag),
            None => board.run(&mut { dev }, &flag),
        }
    });
    let mut client = Client::new(host);
    client.connect(Duration::from_secs(10)).unwrap();
    let (s, stopped) = stream(&mut client, &job, &Silent, &AtomicBool::new(false)).unwrap();
    assert!(!stopped);
    stop.store(true, Ordering::Relaxed);
    handle.join().unwrap().unwrap();
    s
}

#[test]
fn a_board_in_virtual_time_runs_the_same_steps_however_its_hosts_bytes_arrive() {
    let whole = run(None);
    assert_eq!(whole.starved, 0, "a prompt host: the board starved");
    // Hosts late by every 1 000 ticks (5 ms) up to 0.2 s: before the fix, several of these
    // found the engine within its last 20 ms of motion as the plunge's batch came, and the
    // board planned the plunge to a stop from that batch alone.
    for late in (1..=40).map(|k| k * 1_000) {
        let s = run(Some(late));
        assert_eq!(s.starved, 0, "a host {late} ticks late: the board starved");
        assert_eq!(s.steps, whole.steps, "a host {late} ticks late");
        assert_eq!(
            s.trace_checksum, whole.trace_checksum,
            "a host {late} ticks late: another step trace"
        );
    }
}
