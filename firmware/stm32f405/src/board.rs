//! The STM32F405 board: clocks, pins and USART1 through stm32f4xx-hal, handed back as paw-hal
//! types (pin table in docs/firmware.md). Nothing outside this module touches the chip.

use core::convert::Infallible;

use paw_cortex_m::SysTickSource;
use paw_hal::switch::SwitchInput;
use paw_hal::{AxisPins, MachinePins, PinAxes, PwmTool, ServoTool, ToolPins};
use stm32f4xx_hal::gpio::{AnyPin, Input, Output};
#[cfg(not(feature = "dc-joints"))]
use stm32f4xx_hal::pac::TIM2;
use stm32f4xx_hal::pac::{self, TIM3, USART1};
use stm32f4xx_hal::prelude::*;
use stm32f4xx_hal::rcc::Config;
use stm32f4xx_hal::serial::{Rx, Serial, Tx};
use stm32f4xx_hal::timer::ErasedChannel;

/// A push-pull output with its port and number erased, so one type serves every axis.
pub type Pin = AnyPin<Output>;

/// Every machine output and input the step interrupt drives and reads: step/dir/enable/MSx,
/// spindle and fan PWM, coolant, four RC servos, the limit switches, the probe and the control
/// buttons (docs/firmware.md has the pin table).
pub type Pins = MachinePins<crate::steps::PortCSteps, Channel, Pin, AnyPin<Input>, 4>;

/// The DC joints, which only the main loop drives: three built with the `dc-joints` feature,
/// none otherwise.
pub type Joints = paw_hal::JointPins<Channel, Pin, Encoder, DC_JOINTS>;

/// DC joints this build drives.
#[cfg(feature = "dc-joints")]
pub const DC_JOINTS: usize = 3;
/// DC joints this build drives.
#[cfg(not(feature = "dc-joints"))]
pub const DC_JOINTS: usize = 0;

/// The encoders' counters (none in the default build).
#[cfg(not(feature = "dc-joints"))]
pub type Encoder = paw_hal::NoCounter;
#[cfg(feature = "dc-joints")]
pub use crate::dc::Encoder;

/// Switches are wired to ground with the input's pull-up (normally open): closed reads low.
/// Normally-closed switches (wire breaks read as closed) want `true` here.
const SWITCH_ACTIVE_HIGH: bool = false;

/// Agreeing reads (one per profile tick, 40 µs) before a switch change is believed.
const SWITCH_DEBOUNCE: u8 = 2;

/// Spindle/laser and fan PWM frequency (Grbl's laser default is 1 kHz).
const SPINDLE_PWM_HZ: u32 = 1_000;

/// RC servo frame: 50 Hz, 20 000 µs.
const SERVO_PERIOD_US: u32 = 20_000;

/// The timer that runs the servos' 50 Hz frames: TIM2, or TIM5 on the same pins when TIM2
/// counts an encoder.
#[cfg(not(feature = "dc-joints"))]
type ServoTimer = TIM2;
#[cfg(feature = "dc-joints")]
type ServoTimer = pac::TIM5;

/// A hardware-timer PWM channel: TIM3 (spindle, fan), the servos' timer, or (with
/// `dc-joints`) a bridge's, one type for paw-hal.
pub enum Channel {
    /// TIM3 at [`SPINDLE_PWM_HZ`].
    Tool(ErasedChannel<TIM3>),
    /// The servos' timer at 50 Hz.
    Servo(ErasedChannel<ServoTimer>),
    /// A DC joint's bridge.
    #[cfg(feature = "dc-joints")]
    Bridge(crate::dc::BridgePwm),
}

impl embedded_hal::pwm::ErrorType for Channel {
    type Error = Infallible;
}

impl embedded_hal::pwm::SetDutyCycle for Channel {
    fn max_duty_cycle(&self) -> u16 {
        match self {
            Self::Tool(c) => c.get_max_duty(),
            Self::Servo(c) => c.get_max_duty(),
            #[cfg(feature = "dc-joints")]
            Self::Bridge(b) => b.max_duty(),
        }
    }
    fn set_duty_cycle(&mut self, duty: u16) -> Result<(), Infallible> {
        match self {
            Self::Tool(c) => c.set_duty(duty),
            Self::Servo(c) => c.set_duty(duty),
            #[cfg(feature = "dc-joints")]
            Self::Bridge(b) => b.set_duty(duty),
        }
        Ok(())
    }
}

/// The core clock SysTick counts: 168 MHz on silicon after the PLL, and 168 MHz under QEMU
/// whatever RCC says (docs/firmware.md).
pub const CORE_HZ: u32 = 168_000_000;

/// What [`init`] hands the application.
pub struct Board {
    /// What the step interrupt drives and reads.
    pub pins: Pins,
    /// The DC joints' bridges and encoders (the main loop's).
    pub joints: Joints,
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
    #[cfg(not(feature = "dc-joints"))]
    let (e_step, e_dir) = (
        gpioc.pc6.into_push_pull_output().erase(),
        gpioc.pc7.into_push_pull_output().erase(),
    );
    // With DC joints, TIM8 counts joint 1's encoder on PC6/PC7: E steps on PC12/PC13.
    #[cfg(feature = "dc-joints")]
    let (e_step, e_dir) = (
        gpioc.pc12.into_push_pull_output().erase(),
        gpioc.pc13.into_push_pull_output().erase(),
    );
    let [s0, s1, s2, s3] = [
        gpioc.pc0.into_push_pull_output().erase(),
        gpioc.pc2.into_push_pull_output().erase(),
        gpioc.pc4.into_push_pull_output().erase(),
        e_step,
    ];
    let [d0, d1, d2, d3] = [
        gpioc.pc1.into_push_pull_output().erase(),
        gpioc.pc3.into_push_pull_output().erase(),
        gpioc.pc5.into_push_pull_output().erase(),
        e_dir,
    ];
    #[cfg(not(feature = "dc-joints"))]
    let ms = {
        let ms = |a: Pin, b: Pin, c: Pin| [Some(a), Some(b), Some(c)];
        [
            ms(
                gpiob.pb0.into_push_pull_output().erase(),
                gpiob.pb1.into_push_pull_output().erase(),
                gpiob.pb5.into_push_pull_output().erase(),
            ),
            ms(
                gpiob.pb6.into_push_pull_output().erase(),
                gpiob.pb7.into_push_pull_output().erase(),
                gpiob.pb8.into_push_pull_output().erase(),
            ),
            ms(
                gpiob.pb9.into_push_pull_output().erase(),
                gpiob.pb10.into_push_pull_output().erase(),
                gpiob.pb11.into_push_pull_output().erase(),
            ),
            ms(
                gpiob.pb12.into_push_pull_output().erase(),
                gpiob.pb13.into_push_pull_output().erase(),
                gpiob.pb14.into_push_pull_output().erase(),
            ),
        ]
    };
    // With DC joints, port B carries the encoders and bridges: microstepping by jumpers.
    #[cfg(feature = "dc-joints")]
    let ms: [[Option<Pin>; 3]; 4] = Default::default();
    let [m0, m1, m2, m3] = ms;
    let axes = crate::steps::PortCSteps::new(PinAxes {
        axes: [
            axis(s0, d0, Some(enable), m0),
            axis(s1, d1, None, m1),
            axis(s2, d2, None, m2),
            axis(s3, d3, None, m3),
        ],
    })?;
    // Spindle PA6 (TIM3_CH1) and fan PA7 (TIM3_CH2); servos PA0–PA3 (TIM2_CH1–4). Started at
    // duty 0: the tools are off, the servos get no pulse until the first M280.
    let (_, (t1, t2, ..)) = dp.TIM3.pwm_hz(SPINDLE_PWM_HZ.Hz(), &mut rcc);
    let tool = |c: ErasedChannel<TIM3>| {
        let mut c = Channel::Tool(c);
        if let Channel::Tool(t) = &mut c {
            t.set_duty(0);
            t.enable();
        }
        PwmTool::new(c)
    };
    let spindle = tool(t1.with(gpioa.pa6).erase());
    let fan = tool(t2.with(gpioa.pa7).erase());
    #[cfg(not(feature = "dc-joints"))]
    let servo_timer = dp.TIM2;
    #[cfg(feature = "dc-joints")]
    let servo_timer = dp.TIM5;
    let (_, (c1, c2, c3, c4)) = servo_timer.pwm_hz((1_000_000 / SERVO_PERIOD_US).Hz(), &mut rcc);
    let servo = |mut c: ErasedChannel<ServoTimer>| {
        c.set_duty(0);
        c.enable();
        Some(ServoTool::new(Channel::Servo(c), SERVO_PERIOD_US))
    };
    let servos = [
        servo(c1.with(gpioa.pa0).erase()),
        servo(c2.with(gpioa.pa1).erase()),
        servo(c3.with(gpioa.pa2).erase()),
        servo(c4.with(gpioa.pa3).erase()),
    ];
    let tools = ToolPins {
        spindle: Some(spindle),
        fan: Some(fan),
        mist: Some(gpioc.pc10.into_push_pull_output().erase()),
        flood: Some(gpioc.pc11.into_push_pull_output().erase()),
        servos,
    };
    // Limit X PA4, Y PA5, Z PA8, probe PA15, the buttons below. QEMU reads every GPIO input as 0, which would be
    // a closed switch: under emulation the board has none.
    let input = |p: AnyPin<Input>| {
        (!emulated).then(|| SwitchInput::new(p, SWITCH_ACTIVE_HIGH, SWITCH_DEBOUNCE))
    };
    #[cfg(not(feature = "dc-joints"))]
    let (probe, joints) = (
        gpioa.pa15.into_pull_up_input().erase(),
        paw_hal::JointPins::none(),
    );
    // With DC joints, TIM2 counts joint 2's encoder on PA15/PB3: the probe moves to PD2.
    #[cfg(feature = "dc-joints")]
    let (probe, joints) = {
        let gpiod = dp.GPIOD.split(&mut rcc);
        let joints = crate::dc::joints(
            crate::dc::JointPeripherals {
                tim2: dp.TIM2,
                tim4: dp.TIM4,
                tim8: dp.TIM8,
                tim10: dp.TIM10,
                tim11: dp.TIM11,
                tim12: dp.TIM12,
            },
            crate::dc::JointGpio {
                enc0: (gpiob.pb6, gpiob.pb7),
                enc1: (gpioc.pc6, gpioc.pc7),
                enc2: (gpioa.pa15.into_input(), gpiob.pb3.into_input()),
                pwm: (gpiob.pb8, gpiob.pb9, gpiob.pb14),
                dir: [
                    gpiob.pb10.into_push_pull_output().erase(),
                    gpiob.pb11.into_push_pull_output().erase(),
                    gpiob.pb12.into_push_pull_output().erase(),
                ],
            },
            &mut rcc,
        );
        (gpiod.pd2.into_pull_up_input().erase(), joints)
    };
    // The control buttons, as Grbl's control pins: e-stop PC9, feed hold PA11, cycle start
    // PA12 (both builds; PA11/PA12 are the USB pins, unused by paw).
    let switches = [
        input(gpioa.pa4.into_pull_up_input().erase()),
        input(gpioa.pa5.into_pull_up_input().erase()),
        input(gpioa.pa8.into_pull_up_input().erase()),
        input(probe),
        input(gpioc.pc9.into_pull_up_input().erase()),
        input(gpioa.pa11.into_pull_up_input().erase()),
        input(gpioa.pa12.into_pull_up_input().erase()),
    ];
    let pins = MachinePins {
        axes,
        tools,
        switches,
    };
    let serial: Serial<USART1> = dp
        .USART1
        .serial((gpioa.pa9, gpioa.pa10), baud.bps(), &mut rcc)
        .ok()?;
    let (tx, mut rx) = serial.split();
    rx.listen();
    Some(Board {
        pins,
        joints,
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

/// Disables the drivers and turns the tools off without going through anything that may be
/// borrowed (the panic handler's path): PC8, the active-low enable, high; spindle and fan duty
/// (TIM3 CCR1, CCR2) 0; coolant PC10, PC11 low.
pub fn disable_drivers() {
    // SAFETY: single register writes to outputs the board owns: atomic BSRR sets and resets,
    // and the two compare registers of the tool PWM channels.
    let gpioc = unsafe { &*pac::GPIOC::ptr() };
    gpioc
        .bsrr()
        .write(|w| w.bs8().set_bit().br10().set_bit().br11().set_bit());
    let tim3 = unsafe { &*pac::TIM3::ptr() };
    tim3.ccr1().write(|w| w.ccr().set(0));
    tim3.ccr2().write(|w| w.ccr().set(0));
    #[cfg(feature = "dc-joints")]
    crate::dc::stop_bridges();
}
