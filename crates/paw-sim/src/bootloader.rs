//! A simulated STM32 system-memory bootloader (ST AN3155, USART) with a faithful flash model of
//! the STM32F405: 1 MiB at 0x0800_0000 in twelve sectors (4 × 16 KiB, 64 KiB, 7 × 128 KiB),
//! erased to 0xFF, programming that can only clear bits. Served on any transport, so real
//! clients (`stm32flash`) and `paw flash` can be tested against it.

use std::io;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use paw_proto::transport::Transport;

pub use paw_flash::chip::{sectors, ACK, FLASH_BASE, FLASH_SIZE, NACK, STM32F40X_PID};

/// Bootloader version reported by Get (3.1).
const VERSION: u8 = 0x31;
/// The commands this bootloader implements, as Get lists them.
const COMMANDS: [u8; 7] = [0x00, 0x01, 0x02, 0x11, 0x21, 0x31, 0x44];

/// The flash memory: erase sets a sector to 0xFF, programming can only clear bits.
#[derive(Debug, Clone)]
pub struct Flash {
    /// The bytes, from `FLASH_BASE`.
    pub mem: Vec<u8>,
}

impl Default for Flash {
    fn default() -> Self {
        Self {
            mem: vec![0xFF; FLASH_SIZE as usize],
        }
    }
}

impl Flash {
    fn range(addr: u32, len: usize) -> Option<std::ops::Range<usize>> {
        let start = addr.checked_sub(FLASH_BASE)? as usize;
        let end = start.checked_add(len)?;
        (end <= FLASH_SIZE as usize).then_some(start..end)
    }

    /// Erases sector `n` (0..12).
    pub fn erase_sector(&mut self, n: usize) -> bool {
        match sectors().get(n) {
            Some(&(a, s)) => {
                let r = (a - FLASH_BASE) as usize..(a - FLASH_BASE + s) as usize;
                self.mem[r].fill(0xFF);
                true
            }
            None => false,
        }
    }

    /// Programs `data` at `addr`; fails (changing nothing) outside the flash or where a bit would
    /// have to go from 0 to 1 (not erased).
    pub fn program(&mut self, addr: u32, data: &[u8]) -> bool {
        let Some(r) = Self::range(addr, data.len()) else {
            return false;
        };
        if self.mem[r.clone()]
            .iter()
            .zip(data)
            .any(|(&old, &new)| old & new != new)
        {
            return false;
        }
        self.mem[r].copy_from_slice(data);
        true
    }

    /// Reads `len` bytes at `addr`.
    pub fn read(&self, addr: u32, len: usize) -> Option<&[u8]> {
        Self::range(addr, len).map(|r| &self.mem[r])
    }
}

/// Faults the simulator can inject, for testing clients.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Faults {
    /// Answer the n-th Write Memory (0-based) with a NACK.
    pub nack_write: Option<usize>,
    /// Stop answering altogether after n Write Memory commands (a dropped connection).
    pub drop_after_writes: Option<usize>,
}

/// The simulated bootloader.
#[derive(Debug, Clone)]
pub struct Bootloader {
    /// The flash.
    pub flash: Flash,
    /// Product ID reported by Get ID.
    pub chip_id: u16,
    /// Injected faults.
    pub faults: Faults,
    /// Emulated line rate (bytes are paced as 8E1 at this baud), or unpaced.
    pub baud: Option<u32>,
    /// The address of the last Go command: after it the "chip" runs the application.
    pub go: Option<u32>,
    /// Write Memory commands received so far.
    pub writes: usize,
    /// Whether the simulated connection has dropped (it answers nothing any more).
    pub dead: bool,
}

impl Default for Bootloader {
    fn default() -> Self {
        Self {
            flash: Flash::default(),
            chip_id: STM32F40X_PID,
            faults: Faults::default(),
            baud: None,
            go: None,
            writes: 0,
            dead: false,
        }
    }
}

/// A byte reader over a transport with deadlines and optional line-rate pacing.
struct Line<'a, T: Transport> {
    io: &'a mut T,
    buf: Vec<u8>,
    pos: usize,
    per_byte: Duration,
    budget: Instant,
}

impl<T: Transport> Line<'_, T> {
    /// Waits until `n` more bytes have crossed the line. The line's time runs on from where
    /// the last byte left it, not from when this thread woke: a sleep that overshot (a loaded
    /// machine) is caught up by the bytes already received, as a UART's FIFO would hold them,
    /// so the bootloader never answers later than the line rate and the scheduler make it.
    fn pace(&mut self, n: usize) {
        if self.per_byte.is_zero() {
            return;
        }
        self.budget += self.per_byte * n as u32;
        let wait = self.budget.saturating_duration_since(Instant::now());
        if wait > Duration::from_millis(1) {
            std::thread::sleep(wait);
        }
    }

    fn byte(&mut self, stop: &AtomicBool) -> io::Result<Option<u8>> {
        loop {
            if self.pos < self.buf.len() {
                let b = self.buf[self.pos];
                self.pos += 1;
                self.pace(1);
                return Ok(Some(b));
            }
            if stop.load(Ordering::Relaxed) {
                return Ok(None);
            }
            let mut tmp = [0u8; 512];
            let n = self.io.read_available(&mut tmp)?;
            if n == 0 {
                std::thread::sleep(Duration::from_micros(200));
            } else {
                self.buf = tmp[..n].to_vec();
                self.pos = 0;
                // These bytes started to arrive no earlier than now, nor before the line was
                // free of the ones before them.
                self.budget = self.budget.max(Instant::now());
            }
        }
    }

    fn send(&mut self, bytes: &[u8]) -> io::Result<()> {
        self.pace(bytes.len());
        self.io.write_all(bytes)
    }
}

fn xor(bytes: &[u8]) -> u8 {
    bytes.iter().fold(0, |a, b| a ^ b)
}

impl Bootloader {
    /// The image's initial stack pointer and reset vector: the first two words of the flash,
    /// what a Cortex-M loads at reset.
    pub fn vectors(&self) -> (u32, u32) {
        let word = |a: usize| {
            let b = |i: usize| self.flash.mem.get(a + i).copied().unwrap_or(0xFF);
            u32::from_le_bytes([b(0), b(1), b(2), b(3)])
        };
        (word(0), word(4))
    }

    /// Serves the bootloader protocol on `io` until `stop` is set.
    pub fn serve<T: Transport>(&mut self, io: &mut T, stop: &AtomicBool) -> io::Result<()> {
        // 8E1: a start bit, eight data bits, parity and a stop bit.
        let per_byte = self.baud.map_or(Duration::ZERO, |b| {
            Duration::from_secs_f64(11.0 / f64::from(b.max(1)))
        });
        let mut line = Line {
            io,
            buf: Vec::new(),
            pos: 0,
            per_byte,
            budget: Instant::now(),
        };
        let mut synced = false;
        while let Some(b) = line.byte(stop)? {
            if self.dead || self.go.is_some() {
                continue; // dropped, or running the application: the bootloader is gone
            }
            if !synced {
                if b == 0x7F {
                    synced = true;
                    line.send(&[ACK])?;
                }
                continue;
            }
            let Some(c) = line.byte(stop)? else { break };
            if c != !b {
                line.send(&[NACK])?;
                continue;
            }
            if !self.command(b, &mut line, stop)? {
                break;
            }
        }
        Ok(())
    }

    /// One command; `Ok(false)` when the line closed mid-command.
    fn command<T: Transport>(
        &mut self,
        cmd: u8,
        line: &mut Line<'_, T>,
        stop: &AtomicBool,
    ) -> io::Result<bool> {
        macro_rules! get {
            () => {
                match line.byte(stop)? {
                    Some(b) => b,
                    None => return Ok(false),
                }
            };
        }
        match cmd {
            0x00 => {
                let mut out = vec![ACK, COMMANDS.len() as u8, VERSION];
                out.extend(COMMANDS);
                out.push(ACK);
                line.send(&out)?;
            }
            0x01 => line.send(&[ACK, VERSION, 0, 0, ACK])?,
            0x02 => {
                let [hi, lo] = self.chip_id.to_be_bytes();
                line.send(&[ACK, 1, hi, lo, ACK])?;
            }
            0x11 | 0x31 | 0x21 => {
                line.send(&[ACK])?;
                let a = [get!(), get!(), get!(), get!()];
                let cs = get!();
                let addr = u32::from_be_bytes(a);
                let valid = cs == xor(&a)
                    && (cmd != 0x31 || Flash::range(addr, 1).is_some())
                    && (cmd == 0x31 || Flash::range(addr, 1).is_some());
                if !valid {
                    line.send(&[NACK])?;
                    return Ok(true);
                }
                line.send(&[ACK])?;
                match cmd {
                    0x21 => self.go = Some(addr),
                    0x11 => {
                        let n = get!();
                        let nc = get!();
                        match self.flash.read(addr, usize::from(n) + 1) {
                            Some(data) if nc == !n => {
                                let mut out = vec![ACK];
                                out.extend_from_slice(data);
                                line.send(&out)?;
                            }
                            _ => line.send(&[NACK])?,
                        }
                    }
                    _ => {
                        let n = get!();
                        let mut data = Vec::with_capacity(usize::from(n) + 1);
                        for _ in 0..=n {
                            data.push(get!());
                        }
                        let cs = get!();
                        let index = self.writes;
                        self.writes += 1;
                        if self.faults.drop_after_writes.is_some_and(|k| index >= k) {
                            self.dead = true;
                            return Ok(true);
                        }
                        let ok = cs == (n ^ xor(&data))
                            && self.faults.nack_write != Some(index)
                            && self.flash.program(addr, &data);
                        line.send(&[if ok { ACK } else { NACK }])?;
                    }
                }
            }
            0x44 => {
                line.send(&[ACK])?;
                let (h, l) = (get!(), get!());
                let n = u16::from_be_bytes([h, l]);
                if n >= 0xFFF0 {
                    let cs = get!();
                    let ok = cs == h ^ l && matches!(n, 0xFFFD..=0xFFFF);
                    if ok {
                        for s in 0..12 {
                            self.flash.erase_sector(s);
                        }
                    }
                    line.send(&[if ok { ACK } else { NACK }])?;
                } else {
                    let mut raw = vec![h, l];
                    let mut pages = Vec::new();
                    for _ in 0..=n {
                        let (a, b) = (get!(), get!());
                        raw.extend([a, b]);
                        pages.push(usize::from(u16::from_be_bytes([a, b])));
                    }
                    let cs = get!();
                    let ok = cs == xor(&raw) && pages.iter().all(|&p| p < 12);
                    if ok {
                        for p in pages {
                            self.flash.erase_sector(p);
                        }
                    }
                    line.send(&[if ok { ACK } else { NACK }])?;
                }
            }
            _ => line.send(&[NACK])?,
        }
        Ok(true)
    }
}
