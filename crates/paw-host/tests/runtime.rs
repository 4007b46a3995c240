//! The firmware's runtime (engine in the interrupt behind a critical-section cell, device in the
//! main loop, segments through the spsc queue, pins shared) gives exactly the host
//! simulation's steps and trace: the split changes nothing.

mod common;

use std::cell::RefCell;
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::thread;
use std::time::{Duration, Instant};

use common::load_program;
use critical_section::Mutex;
use paw_device::runtime::{
    tick, EngineCell, MainIo, PinCell, SegmentQueue, SharedOutputs, SplitMotion,
};
use paw_device::{Device, DeviceConfig};
use paw_gcode::{job, MachineConfig};
use paw_host::{simulate, stream, Client, Silent, SIM_TICK_HZ};
use paw_motion::shaper::Shaping;
use paw_motion::Engine;
use paw_proto::frame::MAX_FRAME;
use paw_proto::transport::{memory_pair, Transport};
use paw_sim::{RecordingPins, SIM_DRIVERS};

/// The host's stand-in for a board's safe stop: the runtime never calls it (the test fails if it
/// does).
fn halted() -> ! {
    panic!("the runtime halted the board: a cell was borrowed twice or used before set-up")
}

/// A board as the firmware builds it, on the host: statics leaked instead of declared.
fn serve_split<T: Transport + Send + 'static>(
    io: T,
    stop: Arc<AtomicBool>,
) -> thread::JoinHandle<RecordingPins> {
    serve_split_at(io, stop, SIM_TICK_HZ)
}

/// [`serve_split`] for a board ticking at `tick_hz`.
fn serve_split_at<T: Transport + Send + 'static>(
    mut io: T,
    stop: Arc<AtomicBool>,
    tick_hz: u32,
) -> thread::JoinHandle<RecordingPins> {
    thread::spawn(move || {
        let engine: &'static EngineCell = Box::leak(Box::new(Mutex::new(RefCell::new(None))));
        let pins: &'static PinCell<RecordingPins> =
            Box::leak(Box::new(Mutex::new(RefCell::new(None))));
        let queue: &'static mut SegmentQueue = Box::leak(Box::new(SegmentQueue::new()));
        let cfg = DeviceConfig {
            tick_hz,
            firmware: (0, 1, 0),
            drivers: SIM_DRIVERS,
        };
        let shaping: &'static mut Shaping = Box::leak(Box::new(Shaping::new()));
        let motion = SplitMotion::new(
            Engine::with_timing(cfg.timing()),
            (queue, shaping),
            engine,
            halted,
        );
        let mut device = Device::with_motion(cfg, motion);
        // The interrupt's pins in their cell, the DC joints (none here) the main loop's own.
        let mut out = MainIo {
            pins: SharedOutputs::new(RecordingPins::default(), pins, halted),
            joints: paw_hal::NoPins,
        };
        device.init_outputs(&mut out);
        let start = Instant::now();
        let mut buf = [0u8; 512];
        let mut frame = [0u8; MAX_FRAME];
        while !stop.load(Ordering::Relaxed) {
            let now = start.elapsed().as_millis() as u64;
            let n = io.read_available(&mut buf).unwrap();
            device.receive(&buf[..n], now, &mut out);
            while let Some(len) = device.poll_transmit(now, &mut frame) {
                io.write_all(&frame[..len]).unwrap();
            }
            // Virtual time, as the simulated board keeps it: the main loop's work every
            // millisecond of ticks, and a wait for the host where it promised a next move.
            for i in 0..20_000 {
                if device.is_idle() || device.promised() {
                    break;
                }
                if i % 40 == 39 {
                    device.service();
                }
                critical_section::with(|cs| {
                    if let Some(p) = pins.borrow_ref_mut(cs).as_mut() {
                        p.now += 1;
                    }
                });
                tick(engine, pins, halted);
            }
            if n == 0 {
                thread::sleep(Duration::from_micros(200));
            }
        }
        critical_section::with(|cs| pins.borrow_ref_mut(cs).take()).unwrap()
    })
}

#[test]
fn the_split_runtime_steps_the_weld_example_exactly_as_the_host_simulation() {
    let cfg = MachineConfig::default();
    let file = format!("{}/../../examples/weld.gcode", env!("CARGO_MANIFEST_DIR"));
    let prog = load_program(Path::new(&file), &cfg, false).unwrap();
    let job = job::build(&prog, &cfg, SIM_TICK_HZ);
    let want = simulate(&job).unwrap();

    let (host, dev) = memory_pair();
    let stop = Arc::new(AtomicBool::new(false));
    let h = serve_split(dev, stop.clone());
    let mut client = Client::new(host);
    client.connect(Duration::from_secs(10)).unwrap();
    let (got, interrupted) = stream(&mut client, &job, &Silent, &AtomicBool::new(false)).unwrap();
    stop.store(true, Ordering::Relaxed);
    let pins = h.join().unwrap();
    assert!(!interrupted && client.errors.is_empty());
    assert_eq!(
        (got.steps, got.trace_checksum),
        (want.steps, want.trace_checksum)
    );
    // Through the shared-pins seam: microstep pins driven at boot, every step on a pin.
    assert_eq!(pins.ms, [Some(0b111); 4]);
    for k in 0..4 {
        assert!(
            pins.pulses[k] >= u64::from(got.steps[k].unsigned_abs()),
            "axis {k}"
        );
    }
    assert!(pins.pulses[0] > 0 && pins.pulses[1] > 0);
}

#[test]
fn a_tick_before_the_runtime_is_set_up_calls_the_boards_halt_instead_of_skipping() {
    let engine: &'static EngineCell = Box::leak(Box::new(Mutex::new(RefCell::new(None))));
    let pins: &'static PinCell<RecordingPins> = Box::leak(Box::new(Mutex::new(RefCell::new(None))));
    let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| tick(engine, pins, halted)));
    let why = r.expect_err("an empty cell must halt the board");
    let msg = why.downcast_ref::<&str>().copied().unwrap_or_default();
    assert!(msg.contains("halted the board"), "{msg}");
}

#[test]
fn a_board_ticking_at_the_rp2040s_100_khz_takes_the_shaping_worked_out_for_its_rate_only() {
    // 2-hump EI on X and Y, pressure advance on E: the host works the fixed point out at the
    // board's own profile rate (12.5 kHz here), and a board refuses one counted at another.
    let cfg = MachineConfig::from_toml(
        "m.toml",
        "pressure_advance = 0.04\n[axis.x]\nshaper = \"2hump_ei\"\nshaper_freq_hz = 42.0\n\
         [axis.y]\nshaper = \"2hump_ei\"\nshaper_freq_hz = 42.0\n",
    )
    .unwrap();
    let prog = paw_gcode::parse_program("t.gcode", "M83\nG1 X10 Y5 E1 F3000\nG1 X0 E1\n", &cfg);
    let run = |built_for: u32| {
        let job = job::build(&prog, &cfg, built_for);
        let (host, dev) = memory_pair();
        let stop = Arc::new(AtomicBool::new(false));
        let h = serve_split_at(dev, stop.clone(), 100_000);
        let mut client = Client::new(host);
        client.connect(Duration::from_secs(10)).unwrap();
        let r = stream(&mut client, &job, &Silent, &AtomicBool::new(false));
        stop.store(true, Ordering::Relaxed);
        (r, h.join().unwrap())
    };
    let (r, pins) = run(100_000);
    let (s, _) = r.unwrap();
    // X back to 0, Y at 5 mm (80 steps/mm): every step on the pins, none refused.
    assert_eq!(s.steps[..2], [0, 400]);
    assert_eq!(pins.position[..2], [0, 400]);
    match run(SIM_TICK_HZ).0 {
        Err(paw_host::SessionError::Refused { code, .. }) => {
            assert_eq!(code, paw_proto::msg::ErrorCode::OutOfRange);
        }
        other => panic!("a 200 kHz board's shaping on a 100 kHz board: {other:?}"),
    }
}
