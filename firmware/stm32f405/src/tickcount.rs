//! Instructions per engine tick on the thumb code, four axes moving.
//!
//! Under `qemu-system-arm -icount shift=0` virtual time advances 1 ns per instruction and SysTick
//! counts 168 per µs, so SysTick counts × 1000/168 = instructions. Runs 20 000 ticks twice (to
//! subtract the loop's own cost) and prints the result over semihosting.

use cortex_m::peripheral::syst::SystClkSource;
use cortex_m::peripheral::SYST;
use cortex_m_semihosting::{debug, hprintln};
use heapless::Deque;
use paw_hal::StepTiming;
use paw_motion::{reference_move, Engine, EngineConfig, Segment};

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

pub fn run(syst: &mut SYST, pins: &mut Pins) -> ! {
    let cfg = EngineConfig {
        tick_hz: crate::TICK_HZ,
        timing: StepTiming::default(),
    };
    let seg = match reference_move(&cfg) {
        Ok(s) => s,
        Err(_) => crate::halt(),
    };
    let mut q: Deque<Segment, 2> = Deque::new();
    let _ = q.push_back(seg);
    let mut e = Engine::new(cfg.timing);
    // Get to cruise: all four axes stepping.
    for _ in 0..100_000 {
        e.tick(pins, &mut q);
    }
    let ticks = elapsed(syst, || {
        for _ in 0..N {
            e.tick(pins, &mut q);
        }
    });
    let empty = elapsed(syst, || {
        for _ in 0..N {
            cortex_m::asm::nop();
        }
    });
    let per_tick = (u64::from(ticks.saturating_sub(empty)) * 1000 / 168) / u64::from(N);
    hprintln!(
        "instructions per tick (4 axes): {} (steps {:?})",
        per_tick,
        e.steps()
    );
    debug::exit(debug::EXIT_SUCCESS);
    crate::halt()
}
