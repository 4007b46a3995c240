//! The `dc-joints` build's three DC joints (docs/firmware.md): each a 20 kHz PWM channel and a
//! direction pin for its H-bridge (sign–magnitude) and a timer in encoder mode (×4, both edges
//! of both channels) for its encoder. The device reads the counters and sets the duties from the
//! main loop at each joint's control rate; the interrupt never touches them.

use stm32f4xx_hal::gpio::{Input, PA15, PB14, PB3, PB6, PB7, PB8, PB9, PC6, PC7};
use stm32f4xx_hal::hal_02::Qei as _;
use stm32f4xx_hal::pac::{self, TIM10, TIM11, TIM12, TIM2, TIM4, TIM8};
use stm32f4xx_hal::prelude::*;
use stm32f4xx_hal::qei::Qei;
use stm32f4xx_hal::rcc::Rcc;
use stm32f4xx_hal::timer::ErasedChannel;

use paw_hal::{DcJointPins, HBridge, JointPins, QuadratureCounter};

use crate::board::{Channel, Pin};

/// The bridges' PWM frequency: above hearing, within what hobby H-bridges switch.
const BRIDGE_PWM_HZ: u32 = 20_000;

/// One bridge's PWM channel: TIM10, TIM11 or TIM12 channel 1.
pub enum BridgePwm {
    /// Joint 0, PB8.
    T10(ErasedChannel<TIM10>),
    /// Joint 1, PB9.
    T11(ErasedChannel<TIM11>),
    /// Joint 2, PB14.
    T12(ErasedChannel<TIM12>),
}

impl BridgePwm {
    /// The channel's full duty.
    pub fn max_duty(&self) -> u16 {
        match self {
            Self::T10(c) => c.get_max_duty(),
            Self::T11(c) => c.get_max_duty(),
            Self::T12(c) => c.get_max_duty(),
        }
    }
    /// Sets the duty.
    pub fn set_duty(&mut self, duty: u16) {
        match self {
            Self::T10(c) => c.set_duty(duty),
            Self::T11(c) => c.set_duty(duty),
            Self::T12(c) => c.set_duty(duty),
        }
    }
}

/// One encoder's timer: TIM4, TIM8 (16-bit) or TIM2 (32-bit, read as its low 16 bits).
pub enum Encoder {
    /// Joint 0, PB6/PB7.
    T4(Qei<TIM4>),
    /// Joint 1, PC6/PC7.
    T8(Qei<TIM8>),
    /// Joint 2, PA15/PB3.
    T2(Qei<TIM2>),
}

impl QuadratureCounter for Encoder {
    fn count(&mut self) -> u16 {
        match self {
            Self::T4(q) => q.count(),
            Self::T8(q) => q.count(),
            Self::T2(q) => q.count() as u16,
        }
    }
}

/// The timers the joints take.
pub struct JointPeripherals {
    /// Joint 2's encoder.
    pub tim2: TIM2,
    /// Joint 0's encoder.
    pub tim4: TIM4,
    /// Joint 1's encoder.
    pub tim8: TIM8,
    /// Joint 0's bridge.
    pub tim10: TIM10,
    /// Joint 1's bridge.
    pub tim11: TIM11,
    /// Joint 2's bridge.
    pub tim12: TIM12,
}

/// The pins the joints take.
pub struct JointGpio {
    /// Joint 0's encoder A/B.
    pub enc0: (PB6, PB7),
    /// Joint 1's encoder A/B.
    pub enc1: (PC6, PC7),
    /// Joint 2's encoder A/B.
    pub enc2: (PA15<Input>, PB3<Input>),
    /// The bridges' PWM pins, joints 0, 1, 2.
    pub pwm: (PB8, PB9, PB14),
    /// The bridges' direction pins, joints 0, 1, 2.
    pub dir: [Pin; 3],
}

/// Sets up the three joints, bridges off.
pub fn joints(
    p: JointPeripherals,
    g: JointGpio,
    rcc: &mut Rcc,
) -> JointPins<Channel, Pin, Encoder, { crate::board::DC_JOINTS }> {
    let (_, (b0,)) = p.tim10.pwm_hz(BRIDGE_PWM_HZ.Hz(), rcc);
    let (_, (b1,)) = p.tim11.pwm_hz(BRIDGE_PWM_HZ.Hz(), rcc);
    let (_, (b2, _)) = p.tim12.pwm_hz(BRIDGE_PWM_HZ.Hz(), rcc);
    let mut b0 = b0.with(g.pwm.0).erase();
    let mut b1 = b1.with(g.pwm.1).erase();
    let mut b2 = b2.with(g.pwm.2).erase();
    b0.set_duty(0);
    b1.set_duty(0);
    b2.set_duty(0);
    b0.enable();
    b1.enable();
    b2.enable();
    let [d0, d1, d2] = g.dir;
    let joint = |pwm: BridgePwm, dir: Pin, encoder: Encoder| {
        Some(DcJointPins {
            bridge: HBridge::new(Channel::Bridge(pwm), dir, false),
            encoder,
        })
    };
    JointPins {
        joints: [
            joint(BridgePwm::T10(b0), d0, Encoder::T4(p.tim4.qei(g.enc0, rcc))),
            joint(BridgePwm::T11(b1), d1, Encoder::T8(p.tim8.qei(g.enc1, rcc))),
            joint(BridgePwm::T12(b2), d2, Encoder::T2(p.tim2.qei(g.enc2, rcc))),
        ],
    }
}

/// Every bridge's duty to 0 without going through anything that may be borrowed (the panic
/// handler's path).
pub fn stop_bridges() {
    // SAFETY: single writes to the compare registers of the bridges' channels, which the board
    // owns.
    unsafe {
        (*pac::TIM10::ptr()).ccr1().write(|w| w.ccr().set(0));
        (*pac::TIM11::ptr()).ccr1().write(|w| w.ccr().set(0));
        (*pac::TIM12::ptr()).ccr1().write(|w| w.ccr().set(0));
    }
}
