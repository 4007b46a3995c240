//! The simulated board for tests: a client connected through an in-memory link to a
//! `paw_sim::SimBoard` serving in a thread (on the wall clock or its own, recorded or not, in a
//! machine's switches), streaming through a paced line, and the step-trace measures that tell
//! a speed jump from a smooth change. Shared by paw-host's tests and the `paw` binary's.
#![allow(dead_code)] // each test file uses its own part

/// Reads and parses a G-code file, failing the test on any error in it.
pub fn load_program(
    path: &std::path::Path,
    cfg: &paw_gcode::MachineConfig,
    _lenient: bool,
) -> Option<paw_gcode::Program> {
    let text = std::fs::read_to_string(path).ok()?;
    let prog = paw_gcode::parse_program(&path.display().to_string(), &text, cfg);
    prog.errors.is_empty().then_some(prog)
}

/// A connected client and a simulated board serving it in a thread (`realtime` paces it like a
/// real board; `record` keeps the step trace); stopping the flag and joining gives the board back.
pub fn sim_board(
    realtime: bool,
    record: bool,
) -> (
    paw_host::Client<paw_proto::transport::MemoryEnd>,
    std::sync::Arc<std::sync::atomic::AtomicBool>,
    std::thread::JoinHandle<paw_sim::SimBoard>,
) {
    paced_sim_board(realtime, record, None)
}

/// [`sim_board`] whose link runs like a UART at `baud` (8N1, both ways) when given; a paced
/// board always runs on the wall clock.
pub fn paced_sim_board(
    realtime: bool,
    record: bool,
    baud: Option<u32>,
) -> (
    paw_host::Client<paw_proto::transport::MemoryEnd>,
    std::sync::Arc<std::sync::atomic::AtomicBool>,
    std::thread::JoinHandle<paw_sim::SimBoard>,
) {
    machine_sim_board(realtime, record, baud, [None; 3])
}

/// [`paced_sim_board`] with X, Y, Z switches that close at these positions (mm from power-on).
pub fn machine_sim_board(
    realtime: bool,
    record: bool,
    baud: Option<u32>,
    endstops_mm: [Option<f64>; 3],
) -> (
    paw_host::Client<paw_proto::transport::MemoryEnd>,
    std::sync::Arc<std::sync::atomic::AtomicBool>,
    std::thread::JoinHandle<paw_sim::SimBoard>,
) {
    let sim = paw_gcode::config::SimConfig {
        endstops: paw_gcode::config::SimEndstops {
            x: endstops_mm[0],
            y: endstops_mm[1],
            z: endstops_mm[2],
        },
        probe_z: None,
        buttons: Default::default(),
        resonance: Default::default(),
        melt_lag_s: None,
    };
    sim_machine(realtime, record, baud, sim)
}

/// A simulated board (stepping recorded or not) in the machine of a config's `[sim]` table.
pub fn sim_machine(
    realtime: bool,
    record: bool,
    baud: Option<u32>,
    sim: paw_gcode::config::SimConfig,
) -> (
    paw_host::Client<paw_proto::transport::MemoryEnd>,
    std::sync::Arc<std::sync::atomic::AtomicBool>,
    std::thread::JoinHandle<paw_sim::SimBoard>,
) {
    sim_machine_with(realtime, record, baud, sim, |_| {})
}

/// [`sim_machine`], with `setup` applied to the board before it serves.
pub fn sim_machine_with(
    realtime: bool,
    record: bool,
    baud: Option<u32>,
    sim: paw_gcode::config::SimConfig,
    setup: impl FnOnce(&mut paw_sim::SimBoard) + Send + 'static,
) -> (
    paw_host::Client<paw_proto::transport::MemoryEnd>,
    std::sync::Arc<std::sync::atomic::AtomicBool>,
    std::thread::JoinHandle<paw_sim::SimBoard>,
) {
    let endstops_mm = sim.endstops.mm();
    let (host, dev) = paw_proto::transport::memory_pair();
    let stop = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    let flag = stop.clone();
    let h = std::thread::spawn(move || {
        let mut b = paw_sim::SimBoard::new();
        b.realtime = realtime || baud.is_some();
        b.endstops_mm = endstops_mm;
        b.probe_z_mm = sim.probe_z;
        setup(&mut b);
        if record {
            b.pins.trace = Some(Vec::new());
        }
        match baud {
            Some(baud) => b.run(&mut paw_sim::Paced::new(dev, baud), &flag).unwrap(),
            None => b.run(&mut { dev }, &flag).unwrap(),
        }
        b
    });
    let mut client = paw_host::Client::new(host);
    client.connect(std::time::Duration::from_secs(60)).unwrap();
    (client, stop, h)
}

/// Steps emitted on `axis` by each tick, from a board's (tick, axis, positive) trace.
pub fn position_per_tick(trace: &[(u64, u8, bool)], axis: u8, ticks: u64) -> Vec<i64> {
    let mut p = vec![0i64; ticks as usize + 1];
    for &(t, a, up) in trace {
        if a == axis {
            p[t as usize] += if up { 1 } else { -1 };
        }
    }
    for i in 1..p.len() {
        p[i] += p[i - 1];
    }
    p
}

/// The largest second difference |p(t + 2T) − 2p(t + T) + p(t)| over every t: a profile whose
/// acceleration never exceeds `a` gives at most a·T², plus the steps' quantisation (each sample
/// within a step of the ideal position).
pub fn largest_second_difference(p: &[i64], window: usize) -> i64 {
    (0..p.len().saturating_sub(2 * window))
        .map(|t| (p[t + 2 * window] - 2 * p[t + window] + p[t]).abs())
        .max()
        .unwrap_or(0)
}

/// The largest third difference |p(t+3T) − 3p(t+2T) + 3p(t+T) − p(t)| over every t: a profile
/// whose jerk never exceeds `j` gives at most j·T³, plus 8 for the steps' quantisation (each of
/// the four samples within a step of the ideal position, weighted 1, 3, 3, 1).
pub fn largest_third_difference(p: &[i64], window: usize) -> i64 {
    (0..p.len().saturating_sub(3 * window))
        .map(|t| (p[t + 3 * window] - 3 * p[t + 2 * window] + 3 * p[t + window] - p[t]).abs())
        .max()
        .unwrap_or(0)
}

/// Streams `text` (planned with `cfg`) through a 115 200-baud line to a simulated board on the
/// wall clock that records its step trace; the final status and the board. Fails the test on
/// a parse error, an interruption or a refused command.
pub fn run_paced(
    text: &str,
    cfg: &paw_gcode::MachineConfig,
) -> (paw_proto::msg::Status, paw_sim::SimBoard) {
    use std::sync::atomic::{AtomicBool, Ordering};
    let prog = paw_gcode::parse_program("paced.gcode", text, cfg);
    assert!(prog.errors.is_empty(), "{:?}", prog.errors);
    let job = paw_gcode::job::build(&prog, cfg, paw_host::SIM_TICK_HZ);
    let (mut client, stop, h) = paced_sim_board(true, true, Some(115_200));
    let (status, interrupted) = paw_host::stream(
        &mut client,
        &job,
        &paw_host::Silent,
        &AtomicBool::new(false),
    )
    .unwrap();
    stop.store(true, Ordering::Relaxed);
    let board = h.join().unwrap();
    assert!(
        !interrupted && client.errors.is_empty(),
        "{:?}",
        client.errors
    );
    (status, board)
}
