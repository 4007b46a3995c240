//! The board: clocks, pins, USART1. Register-level (the PAC), no HAL: the firmware needs few
//! peripherals and must boot both on silicon and under QEMU. Pin table in docs/firmware.md.

use paw_hal::StepOutputs;
use stm32f4::stm32f405 as pac;

/// Step/dir pins on GPIOC: axis k steps on PC(2k) and sets direction on PC(2k+1);
/// PC8 is the shared active-low driver enable; MS1..MS3 on PB0..PB2.
pub struct Pins;

fn gpioc() -> &'static pac::gpioc::RegisterBlock {
    // SAFETY: BSRR writes are atomic set/reset operations; reading the block pointer is sound.
    unsafe { &*pac::GPIOC::ptr() }
}

fn gpiob() -> &'static pac::gpiob::RegisterBlock {
    // SAFETY: as above.
    unsafe { &*pac::GPIOB::ptr() }
}

fn set(pin: u32, high: bool) {
    let bit = if high { 1 << pin } else { 1 << (pin + 16) };
    // SAFETY: any BSRR value is valid.
    gpioc().bsrr().write(|w| unsafe { w.bits(bit) });
}

impl StepOutputs for Pins {
    fn set_step(&mut self, axis: usize, high: bool) {
        if axis < 4 {
            set(2 * axis as u32, high);
        }
    }
    fn set_dir(&mut self, axis: usize, positive: bool) {
        if axis < 4 {
            set(2 * axis as u32 + 1, positive);
        }
    }
    fn set_enabled(&mut self, enabled: bool) {
        set(8, !enabled);
    }
    fn set_microstep(&mut self, _axis: usize, levels: u8) {
        let on = u32::from(levels & 0b111);
        let off = !on & 0b111;
        // SAFETY: any BSRR value is valid.
        gpiob()
            .bsrr()
            .write(|w| unsafe { w.bits(on | (off << 16)) });
    }
}

/// Sets up clocks (PLL at 168 MHz on silicon; HSI under QEMU, detected by RCC_CR reading 0)
/// and the GPIO pins. Returns whether the emulator was detected.
pub fn init_clocks_and_pins() -> bool {
    // SAFETY: single-threaded init before interrupts are enabled.
    let dp = unsafe { pac::Peripherals::steal() };
    let rcc = &dp.RCC;
    let emulated = rcc.cr().read().bits() == 0;
    if !emulated {
        // HSE 8 MHz → PLL: M = 8, N = 336, P = 2 (168 MHz), Q = 7; APB1 /4, APB2 /2.
        rcc.cr()
            .modify(|r, w| unsafe { w.bits(r.bits() | (1 << 16)) });
        while rcc.cr().read().bits() & (1 << 17) == 0 {}
        rcc.pllcfgr()
            .write(|w| unsafe { w.bits(8 | (336 << 6) | (7 << 24) | (1 << 22)) });
        rcc.cr()
            .modify(|r, w| unsafe { w.bits(r.bits() | (1 << 24)) });
        while rcc.cr().read().bits() & (1 << 25) == 0 {}
        dp.FLASH
            .acr()
            .write(|w| unsafe { w.bits(5 | (1 << 8) | (1 << 9) | (1 << 10)) });
        rcc.cfgr()
            .write(|w| unsafe { w.bits((0b101 << 10) | (0b100 << 13) | 0b10) });
        while (rcc.cfgr().read().bits() >> 2) & 0b11 != 0b10 {}
    }
    // GPIOA, GPIOB, GPIOC clocks; USART1 clock.
    rcc.ahb1enr()
        .modify(|r, w| unsafe { w.bits(r.bits() | 0b111) });
    rcc.apb2enr()
        .modify(|r, w| unsafe { w.bits(r.bits() | (1 << 4)) });
    // PC0..PC8 outputs, drivers disabled (PC8 high) until the host enables them.
    set(8, true);
    dp.GPIOC
        .moder()
        .modify(|r, w| unsafe { w.bits((r.bits() & !0x3_FFFF) | 0x1_5555) });
    dp.GPIOB
        .moder()
        .modify(|r, w| unsafe { w.bits((r.bits() & !0x3F) | 0x15) });
    // PA9 (TX), PA10 (RX): alternate function 7.
    dp.GPIOA
        .moder()
        .modify(|r, w| unsafe { w.bits((r.bits() & !(0xF << 18)) | (0b1010 << 18)) });
    dp.GPIOA
        .afrh()
        .modify(|r, w| unsafe { w.bits((r.bits() & !(0xFF << 4)) | (0x77 << 4)) });
    set(8, false); // drivers on
    emulated
}

/// USART1 at `baud`, 8N1, receive interrupt on.
pub fn init_usart1(emulated: bool, baud: u32) {
    // SAFETY: init before the USART interrupt is unmasked.
    let dp = unsafe { pac::Peripherals::steal() };
    let pclk = if emulated { 16_000_000 } else { 84_000_000 };
    dp.USART1
        .brr()
        .write(|w| unsafe { w.bits(((pclk + baud / 2) / baud) as u16) });
    // UE | TE | RE | RXNEIE
    dp.USART1
        .cr1()
        .write(|w| unsafe { w.bits((1 << 13) | (1 << 3) | (1 << 2) | (1 << 5)) });
}

fn usart1() -> &'static pac::usart1::RegisterBlock {
    // SAFETY: reading SR/DR and writing DR is what the USART's owner (this module) does.
    unsafe { &*pac::USART1::ptr() }
}

/// A received byte, if one is waiting (clears overrun too).
pub fn usart1_read() -> Option<u8> {
    let u = usart1();
    let sr = u.sr().read().bits();
    if sr & ((1 << 5) | (1 << 3)) != 0 {
        Some(u.dr().read().bits() as u8)
    } else {
        None
    }
}

/// Writes bytes, waiting for TXE before each.
pub fn usart1_write(bytes: &[u8]) {
    let u = usart1();
    for &b in bytes {
        while u.sr().read().bits() & (1 << 7) == 0 {}
        u.dr().write(|w| unsafe { w.bits(u16::from(b)) });
    }
}

/// Stops everything safely: drivers disabled, no more ticks. Used by the panic handler.
pub fn halt() -> ! {
    set(8, true);
    // SAFETY: stopping SysTick by clearing its enable bit.
    unsafe {
        let syst = &*cortex_m::peripheral::SYST::PTR;
        syst.csr.modify(|v| v & !1);
    }
    #[cfg(feature = "semihosting")]
    cortex_m_semihosting::debug::exit(cortex_m_semihosting::debug::EXIT_FAILURE);
    loop {
        cortex_m::asm::wfi();
    }
}
