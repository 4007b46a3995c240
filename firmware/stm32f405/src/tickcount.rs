//! Instructions per engine tick on the thumb code, four axes moving, and per planned move.
//!
//! Under `qemu-system-arm -icount shift=0` virtual time advances 1 ns per instruction and SysTick
//! counts 168 per µs, so SysTick counts × 1000/168 = instructions. Runs 20 000 ticks twice (to
//! subtract the loop's own cost) and prints the result over semihosting. Then streams batches of
//! short moves into a device whose move queue is full, as a host at full line rate does, and
//! counts everything the main loop spends on them: frame decoding, per-axis limits, the
//! lookahead's backward pass over the whole queue and the step-engine planning.

use core::cell::RefCell;
use cortex_m::peripheral::syst::SystClkSource;
use cortex_m::peripheral::SYST;
use cortex_m_semihosting::{debug, hprintln};
use heapless::Deque;
use paw_device::runtime::{self, EngineCell, PinCell, SegmentQueue, SharedOutputs, SplitMotion};
use paw_device::{Device, DeviceConfig};
use paw_hal::StepTiming;
use paw_motion::shaper::{Advance, ShaperKind, Shaping, Taps};
use paw_motion::MotionPort;
use paw_motion::{reference_full_rate_move, reference_move, Engine, EngineConfig, Segment};
use paw_proto::frame::{encode, Decoder, Header, Kind, MAX_FRAME};
use paw_proto::msg::{Command, DeltaMove, LinearMove, MoveBatch, BATCH};
use paw_proto::{PROTOCOL_VERSION, SCHEMA_FINGERPRINT};

use crate::board::Pins;

const N: u32 = 20_000;

fn elapsed(syst: &mut SYST, f: impl FnOnce()) -> u32 {
    syst.set_reload(0x00FF_FFFF);
    syst.clear_current();
    syst.set_clock_source(SystClkSource::Core);
    syst.enable_counter();
    let start = SYST::get_current();
    f();
    let end = SYST::get_current();
    syst.disable_counter();
    start.wrapping_sub(end) & 0x00FF_FFFF
}

/// The interrupt's cells, for the measurement of its whole body.
static ENGINE: EngineCell = EngineCell::new(RefCell::new(None));
static PINS: PinCell<Pins> = PinCell::new(RefCell::new(None));

pub fn run(syst: &mut SYST, mut board_pins: Pins) -> ! {
    let pins = &mut board_pins;
    let cfg = EngineConfig::uniform(crate::TICK_HZ, StepTiming::default());
    let seg = match reference_move(&cfg) {
        Ok(s) => s,
        Err(_) => crate::halt(),
    };
    // Calibration: a loop of 20 000 nops is four instructions an iteration (nop, add, compare,
    // branch); SysTick's count over it says how many instructions a count is.
    let nops = elapsed(syst, || {
        for _ in 0..N {
            cortex_m::asm::nop();
        }
    });
    hprintln!(
        "calibration: {} instructions per nop-loop iteration",
        u64::from(nops) * 1000 / 168 / u64::from(N)
    );
    let (per_tick, _) = cruise(syst, pins, &cfg, seg, 100_000);
    hprintln!(
        "instructions per tick (reference move, 4 axes): {}",
        per_tick
    );
    // Every axis at its maximum rate at once, as rising-edge pulses and as dual-edge toggles.
    for (dual_edge, what) in [(false, "pulses"), (true, "dual-edge")] {
        let timing = StepTiming {
            dual_edge,
            ..StepTiming::default()
        };
        let full = EngineConfig::uniform(crate::TICK_HZ, timing);
        let seg = match reference_full_rate_move(&full, [400_000; 4]) {
            Ok(s) => s,
            Err(_) => crate::halt(),
        };
        // Past the ramp (under 0.02 s at 50 000 mm/s²): cruising at the rate.
        let (per_tick, steps) = cruise(syst, pins, &full, seg, 100_000);
        let split = by_slot(syst, pins, &full, seg);
        hprintln!(
            "  by step tick within the profile tick (0 = the profile tick): {:?}",
            split
        );
        let rate = u64::from(steps) * u64::from(crate::TICK_HZ) / u64::from(N);
        hprintln!(
            "full rate, {}: {} instructions per tick, {} steps in {} ticks ({} steps/s per axis), {} instructions per step",
            what,
            per_tick,
            steps,
            N,
            rate / 4,
            per_tick * u64::from(N) / u64::from(steps.max(1))
        );
    }
    // X alone at its maximum rate.
    let full = EngineConfig::uniform(crate::TICK_HZ, StepTiming::default());
    if let Ok(seg) = reference_full_rate_move(&full, [400_000, 0, 0, 0]) {
        let (per_tick, steps) = cruise(syst, pins, &full, seg, 100_000);
        hprintln!(
            "full rate, X alone: {} instructions per tick, {} steps/s",
            per_tick,
            u64::from(steps) * u64::from(crate::TICK_HZ) / u64::from(N)
        );
    }
    // The same 240 short moves as trapezoids, then as S-curves (jerk 50 000 mm/s³).
    for (jerk, what) in [(0.0, "short move"), (50_000.0, "short move, S-curve")] {
        let mut start = [0i64; 4];
        let mut plan_counts = 0u32;
        for i in 1..=240 {
            let mv = paw_motion::LinearMove {
                index: i,
                target: [i as i32 * 8, i as i32 * 4, 0, 0],
                limits: paw_motion::Resume {
                    v_max: 200.0,
                    accel: 2000.0,
                    jerk,
                    v_exit: 150.0,
                    path_per_step: [0.0125, 0.0125, 0.0025, 0.0],
                },
                v_entry: 150.0,
            };
            let mut seg = None;
            plan_counts += elapsed(syst, || {
                seg = paw_motion::plan_linear(&cfg, start, &mv).ok()
            });
            if let Some(s) = seg {
                start = s.target.map(|t| i64::from(t) << 32);
            }
        }
        hprintln!(
            "instructions per plan_linear ({}): {}",
            what,
            u64::from(plan_counts) * 1000 / 168 / 240
        );
    }
    // A feed hold's stop, which the device plans inside the critical section: 0.2 s into a move
    // (a trapezoid's, an S-curve's still accelerating).
    for (jerk, what) in [(0.0, "trapezoid"), (50_000.0, "S-curve")] {
        let mv = paw_motion::LinearMove {
            index: 0,
            target: [80_000, 40_000, 0, 0],
            limits: paw_motion::Resume {
                v_max: 200.0,
                accel: 2000.0,
                jerk,
                v_exit: 0.0,
                path_per_step: [0.0125, 0.0125, 0.0025, 0.0],
            },
            v_entry: 0.0,
        };
        let Ok(seg) = paw_motion::plan_linear(&cfg, [0; 4], &mv) else {
            continue;
        };
        let mut q: Deque<Segment, 2> = Deque::new();
        let _ = q.push_back(seg);
        let mut e = Engine::with_timing(cfg.timing);
        for _ in 0..crate::TICK_HZ / 5 {
            e.tick(pins, &mut q);
        }
        let mut stop = None;
        let counts = elapsed(syst, || stop = e.stop_now(&cfg));
        let instructions = u64::from(counts) * 1000 / 168;
        hprintln!(
            "instructions per feed-hold stop ({}): {} ({} step ticks at 1.25 cycles; planned: {})",
            what,
            instructions,
            instructions * 125 * u64::from(crate::TICK_HZ) / 100 / 168_000_000,
            stop.is_some()
        );
        // Planned ahead, as the device does: the two critical sections are the copy and the
        // hand-over.
        let mut copy = None;
        let take = elapsed(syst, || copy = Some(e.clone()));
        let Some((decel, at)) = copy.and_then(|c| c.plan_hold_ahead(&cfg)) else {
            continue;
        };
        let mut handed = false;
        let give = elapsed(syst, || handed = e.hold_at(decel, at));
        hprintln!(
            "  planned ahead: critical sections of {} (the copy) and {} (the hand-over) instructions; taken {}",
            u64::from(take) * 1000 / 168,
            u64::from(give) * 1000 / 168,
            handed
        );
    }
    let (moves, counts) = planning(syst, pins);
    hprintln!(
        "instructions per planned move (batches of 8, queue of {} full): {} ({} moves)",
        paw_device::PENDING,
        u64::from(counts) * 1000 / 168 / u64::from(moves.max(1)),
        moves
    );
    isr_body(syst, board_pins);
    debug::exit(debug::EXIT_SUCCESS);
    crate::halt()
}

/// The step interrupt's whole body as the firmware runs it (`runtime::tick`: the critical
/// section, the engine's and the pins' cells, the engine tick) at the full rate.
fn isr_body(syst: &mut SYST, pins: Pins) {
    let cfg = EngineConfig::uniform(crate::TICK_HZ, StepTiming::default());
    let (Ok(seg), Some(queue), Some(shaping)) = (
        reference_full_rate_move(&cfg, [400_000; 4]),
        cortex_m::singleton!(: SegmentQueue = SegmentQueue::new()),
        cortex_m::singleton!(: Shaping = Shaping::new()),
    ) else {
        return;
    };
    let mut motion = SplitMotion::new(
        Engine::with_timing(cfg.timing),
        (queue, shaping),
        &ENGINE,
        crate::halt,
    );
    let _ = motion.enqueue(seg);
    let _out = SharedOutputs::new(pins, &PINS, crate::halt);
    isr_rate(syst, "no shaping");
    // A printer's shaping: X and Y each a 2-hump EI (four impulses, the most), pressure advance
    // on E (every axis delayed half its window); then every axis shaped so.
    let profile_hz = crate::TICK_HZ >> paw_motion::SUB_SHIFT;
    let (Ok(taps), Some(adv)) = (
        Taps::for_axis(ShaperKind::TwoHumpEi, 42.0, 0.1, profile_hz),
        Advance::new(0.04, 0.02, profile_hz),
    ) else {
        return;
    };
    for (axes, what) in [
        (2, "X, Y 2-hump EI, E pressure advance"),
        (4, "every axis 2-hump EI, E pressure advance"),
    ] {
        let set = motion.shaping(|e, s| {
            let x = e.position();
            (0..axes).all(|k| s.set_taps(k, taps, &x)) && s.set_advance(adv, &x)
        });
        if set {
            isr_rate(syst, what);
        }
    }
}

/// [`runtime::tick`] on the running move: instructions per tick and the share of the CPU.
fn isr_rate(syst: &mut SYST, what: &str) {
    for _ in 0..100_000 {
        runtime::tick(&ENGINE, &PINS, crate::halt);
    }
    let ticks = elapsed(syst, || {
        for _ in 0..N {
            runtime::tick(&ENGINE, &PINS, crate::halt);
        }
    });
    let empty = elapsed(syst, || {
        for _ in 0..N {
            cortex_m::asm::nop();
        }
    });
    let per_tick = (u64::from(ticks.saturating_sub(empty)) * 1000 / 168) / u64::from(N);
    hprintln!(
        "the interrupt's body at full rate (runtime::tick: critical section, cells, engine; {}): {} instructions per tick, {}% of 168 MHz at 1.25 cycles each",
        what,
        per_tick,
        per_tick * 125 * u64::from(crate::TICK_HZ) / 168_000_000
    );
}

/// Instructions per tick of `seg` after `warm` ticks, over the next `N`, and the steps they
/// emitted on all axes together.
fn cruise(
    syst: &mut SYST,
    pins: &mut Pins,
    cfg: &EngineConfig,
    seg: Segment,
    warm: u32,
) -> (u64, u32) {
    let mut q: Deque<Segment, 2> = Deque::new();
    let _ = q.push_back(seg);
    let mut e = Engine::with_timing(cfg.timing);
    for _ in 0..warm {
        e.tick(pins, &mut q);
    }
    let before: i32 = e.steps().iter().sum();
    let ticks = elapsed(syst, || {
        for _ in 0..N {
            e.tick(pins, &mut q);
        }
    });
    let after: i32 = e.steps().iter().sum();
    let empty = elapsed(syst, || {
        for _ in 0..N {
            cortex_m::asm::nop();
        }
    });
    let per_tick = (u64::from(ticks.saturating_sub(empty)) * 1000 / 168) / u64::from(N);
    (per_tick, after.abs_diff(before))
}

/// Instructions of each of the eight step ticks of a profile tick (slot 0 runs the profile
/// tick), averaged over 2 000 profile ticks at cruise.
fn by_slot(syst: &mut SYST, pins: &mut Pins, cfg: &EngineConfig, seg: Segment) -> [u32; 8] {
    let mut q: Deque<Segment, 2> = Deque::new();
    let _ = q.push_back(seg);
    let mut e = Engine::with_timing(cfg.timing);
    for _ in 0..100_000 {
        e.tick(pins, &mut q);
    }
    let mut sums = [0u32; 8];
    let base = elapsed(syst, || {});
    for i in 0..16_000u32 {
        let c = elapsed(syst, || e.tick(pins, &mut q));
        sums[(i % 8) as usize] += c.saturating_sub(base);
    }
    sums.map(|s| s * 1000 / 168 / 2000)
}

/// The device end of a link fed by hand: frames in, its frames out and acknowledged.
struct Host {
    seq: u8,
    ack: u8,
}

impl Host {
    fn send(&mut self, dev: &mut Device, pins: &mut Pins, cmd: &Command) {
        let mut buf = [0u8; MAX_FRAME];
        let h = Header {
            kind: Kind::Data,
            seq: self.seq,
            ack: self.ack,
        };
        if let Ok(n) = encode(h, Some(cmd), &mut buf) {
            // Planning touches no DC joint: this build's cost without them.
            let mut io = paw_hal::BoardIo {
                pins: &mut *pins,
                joints: paw_hal::NoPins,
            };
            dev.receive(&buf[..n], 0, &mut io);
        }
        self.seq = (self.seq + 1) % 16;
        self.drain(dev);
    }

    /// Takes the device's frames, so its window and outbox never fill.
    fn drain(&mut self, dev: &mut Device) {
        let mut frame = [0u8; MAX_FRAME];
        while let Some(n) = dev.poll_transmit(0, &mut frame) {
            let mut d = Decoder::new();
            for &b in &frame[..n] {
                if let Some(Ok(f)) = d.push(b) {
                    if f.header.kind == Kind::Data {
                        self.ack = (f.header.seq + 1) % 16;
                    }
                }
            }
        }
    }
}

fn batch() -> Command {
    let mut moves = heapless::Vec::new();
    for _ in 0..BATCH {
        let _ = moves.push(DeltaMove {
            delta: [100, 50, 0, 0],
            exit: 255,
        });
    }
    Command::Moves(MoveBatch {
        feed: None,
        ramp: 0,
        moves,
    })
}

/// Moves planned and SysTick counts spent on them.
fn planning(syst: &mut SYST, pins: &mut Pins) -> (u32, u32) {
    let mut dev = Device::new(DeviceConfig {
        tick_hz: crate::TICK_HZ,
        firmware: (0, 1, 0),
        drivers: crate::DRIVERS,
    });
    let mut host = Host { seq: 0, ack: 0 };
    host.send(
        &mut dev,
        pins,
        &Command::Hello {
            protocol: PROTOCOL_VERSION,
            schema: SCHEMA_FINGERPRINT,
        },
    );
    let first = LinearMove {
        target: [0, 0, 0, 0],
        feed: 12_000_000,
        ramp: 0,
        entry: 0,
        exit: 255,
    };
    host.send(&mut dev, pins, &Command::Move(first));
    while dev.free_slots() >= BATCH as u16 {
        host.send(&mut dev, pins, &batch());
    }
    let (mut counts, mut moves) = (0u32, 0u32);
    for _ in 0..30 {
        while dev.free_slots() < BATCH as u16 {
            for _ in 0..40 {
                dev.tick(pins);
            }
            counts += elapsed(syst, || dev.service());
        }
        counts += elapsed(syst, || host.send(&mut dev, pins, &batch()));
        moves += BATCH as u32;
    }
    (moves, counts)
}
