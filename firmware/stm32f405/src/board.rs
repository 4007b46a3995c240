//! The STM32F405 board: clocks, pins and USART1 through stm32f4xx-hal, handed back as paw-hal
//! types (pin table in docs/firmware.md). Nothing outside this module touches the chip.

use paw_cortex_m::SysTickSource;
use paw_hal::{AxisPins, PinAxes};
use stm32f4xx_hal::gpio::{AnyPin, Output};
use stm32f4xx_hal::pac::{self, USART1};
use stm32f4xx_hal::prelude::*;
use stm32f4xx_hal::rcc::Config;
use stm32f4xx_hal::serial::{Rx, Serial, Tx};

/// A push-pull output with its port and number erased, so one type serves every axis.
pub type Pin = AnyPin<Output>;

/// The step/dir/enable/MSx outputs as paw-hal drives them.
pub type Pins = PinAxes<Pin>;

/// The core clock SysTick counts: 168 MHz on silicon after the PLL, and 168 MHz under QEMU
/// whatever RCC says (docs/firmware.md).
pub const CORE_HZ: u32 = 168_000_000;

/// What [`init`] hands the application.
pub struct Board {
    /// Step, direction, enable and microstep-select pins of X, Y, Z, E.
    pub pins: Pins,
    /// USART1 transmit half (PA9).
    pub tx: Tx<USART1>,
    /// USART1 receive half (PA10), receive interrupt enabled.
    pub rx: Rx<USART1>,
    /// The real-time tick.
    pub tick: SysTickSource,
}

/// Brings the board up: clocks (HSE 8 MHz → PLL 168 MHz on silicon; the HSI under QEMU, which
/// models no RCC and is recognised by HSIRDY reading clear, where silicon resets with it set),
/// every driver output low and disabled, USART1 at `baud`. `None` if called twice.
pub fn init(tick_hz: u32, baud: u32) -> Option<Board> {
    let dp = pac::Peripherals::take()?;
    let cp = cortex_m::Peripherals::take()?;
    let emulated = dp.RCC.cr().read().hsirdy().bit_is_clear();
    let clocks = if emulated {
        Config::hsi()
    } else {
        Config::hse(8.MHz())
            .sysclk(168.MHz())
            .pclk1(42.MHz())
            .pclk2(84.MHz())
    };
    let mut rcc = dp.RCC.freeze(clocks);
    let gpioa = dp.GPIOA.split(&mut rcc);
    let gpiob = dp.GPIOB.split(&mut rcc);
    let gpioc = dp.GPIOC.split(&mut rcc);
    // Drivers disabled (active-low enable high) until the host turns them on.
    let mut enable = gpioc.pc8.into_push_pull_output().erase();
    enable.set_high();
    let [s0, s1, s2, s3] = [
        gpioc.pc0.into_push_pull_output().erase(),
        gpioc.pc2.into_push_pull_output().erase(),
        gpioc.pc4.into_push_pull_output().erase(),
        gpioc.pc6.into_push_pull_output().erase(),
    ];
    let [d0, d1, d2, d3] = [
        gpioc.pc1.into_push_pull_output().erase(),
        gpioc.pc3.into_push_pull_output().erase(),
        gpioc.pc5.into_push_pull_output().erase(),
        gpioc.pc7.into_push_pull_output().erase(),
    ];
    let ms = |a: Pin, b: Pin, c: Pin| [Some(a), Some(b), Some(c)];
    let pins = PinAxes {
        axes: [
            axis(
                s0,
                d0,
                Some(enable),
                ms(
                    gpiob.pb0.into_push_pull_output().erase(),
                    gpiob.pb1.into_push_pull_output().erase(),
                    gpiob.pb5.into_push_pull_output().erase(),
                ),
            ),
            axis(
                s1,
                d1,
                None,
                ms(
                    gpiob.pb6.into_push_pull_output().erase(),
                    gpiob.pb7.into_push_pull_output().erase(),
                    gpiob.pb8.into_push_pull_output().erase(),
                ),
            ),
            axis(
                s2,
                d2,
                None,
                ms(
                    gpiob.pb9.into_push_pull_output().erase(),
                    gpiob.pb10.into_push_pull_output().erase(),
                    gpiob.pb11.into_push_pull_output().erase(),
                ),
            ),
            axis(
                s3,
                d3,
                None,
                ms(
                    gpiob.pb12.into_push_pull_output().erase(),
                    gpiob.pb13.into_push_pull_output().erase(),
                    gpiob.pb14.into_push_pull_output().erase(),
                ),
            ),
        ],
    };
    let serial: Serial<USART1> = dp
        .USART1
        .serial((gpioa.pa9, gpioa.pa10), baud.bps(), &mut rcc)
        .ok()?;
    let (tx, mut rx) = serial.split();
    rx.listen();
    Some(Board {
        pins,
        tx,
        rx,
        tick: SysTickSource::new(cp.SYST, CORE_HZ, tick_hz),
    })
}

fn axis(step: Pin, dir: Pin, enable: Option<Pin>, ms: [Option<Pin>; 3]) -> AxisPins<Pin> {
    AxisPins {
        step,
        dir,
        enable,
        ms,
        invert_dir: false,
    }
}

/// Disables the drivers without going through anything that may be borrowed (the panic
/// handler's path): steals GPIOC and sets PC8, the active-low enable, high.
pub fn disable_drivers() {
    // SAFETY: a single atomic BSRR write to a pin the board owns as an output.
    let gpioc = unsafe { &*pac::GPIOC::ptr() };
    gpioc.bsrr().write(|w| w.bs8().set_bit());
}
