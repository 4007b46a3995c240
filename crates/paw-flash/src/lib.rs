//! # paw-flash — the flashing client
//!
//! Firmware onto an STM32 through its system-memory bootloader over USART (ST AN3155), with
//! read-back verification. The chip's facts (flash map, product ID) are in [`chip`], which the
//! simulated bootloader the tests flash against (`paw_sim::bootloader`) reads too.

use std::path::Path;
use std::time::{Duration, Instant};

use paw_proto::transport::Transport;
pub mod chip;

use chip::{sectors, ACK, FLASH_BASE, FLASH_SIZE, NACK, STM32F40X_PID};

/// Why flashing failed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum FlashError {
    /// The image file is unusable (unreadable, not an image, does not fit the flash).
    #[error("{0}")]
    Image(String),
    /// A raw binary was given without the address it loads at (an ELF carries its own).
    #[error("a raw binary needs its load address")]
    NoAddress,
    /// The bootloader did not answer in time.
    #[error("timeout: no answer to {what} within {timeout:?} (is BOOT0 high, the board reset, the wiring right?)")]
    Timeout {
        /// The command that went unanswered.
        what: String,
        /// How long paw waited.
        timeout: Duration,
    },
    /// The bootloader answered NACK.
    #[error("the bootloader refused {0} (NACK)")]
    Refused(String),
    /// A byte that is neither ACK nor NACK.
    #[error("unexpected byte {byte:#04x} in answer to {what}")]
    Unexpected {
        /// The byte.
        byte: u8,
        /// The command it answered.
        what: String,
    },
    /// The bootloader lacks a command paw needs.
    #[error("bootloader {major}.{minor} does not offer {name}")]
    MissingCommand {
        /// Bootloader major version.
        major: u8,
        /// Bootloader minor version.
        minor: u8,
        /// The command.
        name: &'static str,
    },
    /// The chip is not an STM32F405/407.
    #[error("chip ID {0:#06x} is not an STM32F405/407 (0x0413): nothing written")]
    WrongChip(u16),
    /// Read-back differs from what was written.
    #[error("verify failed at {addr:#010x}: read {read:#04x}, wrote {wrote:#04x}")]
    Verify {
        /// First differing address.
        addr: u32,
        /// Byte read back.
        read: u8,
        /// Byte written.
        wrote: u8,
    },
    /// The serial link failed.
    #[error("serial link: {0}")]
    Io(#[from] std::io::Error),
    /// The operator stopped the flash (Ctrl-C, SIGTERM).
    #[error("stopped (Ctrl-C or SIGTERM)")]
    Stopped,
    /// Flashing failed after the chip was erased: what it is left holding.
    #[error(
        "{}; {state}: the board will not boot until it is flashed again",
        mid_write(cause)
    )]
    PartlyWritten {
        /// What failed.
        cause: Box<FlashError>,
        /// The sectors erased and how far the writing got, in words.
        state: String,
    },
}

/// A failure once the writing began, in words that fit it: a timeout then is the link
/// dropping mid-write, not BOOT0 or the wiring (they were fine: the erase was answered).
fn mid_write(e: &FlashError) -> String {
    match e {
        FlashError::Timeout { what, timeout } => {
            format!("the link dropped mid-write: no answer to {what} within {timeout:?}")
        }
        other => other.to_string(),
    }
}

/// "sectors 0–1 erased, written up to 0x08000500" (or "nothing written yet").
fn chip_state(erased: &[u16], mass: bool, written_to: Option<u32>) -> String {
    let sectors = if mass {
        "the whole flash erased".to_string()
    } else {
        match (erased.first(), erased.last()) {
            (Some(a), Some(b)) if a == b => format!("sector {a} erased"),
            (Some(a), Some(b)) if usize::from(b - a) + 1 == erased.len() => {
                format!("sectors {a}–{b} erased")
            }
            _ => format!(
                "sectors {} erased",
                erased
                    .iter()
                    .map(u16::to_string)
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        }
    };
    match written_to {
        Some(a) => format!("{sectors}, written up to {a:#010x}"),
        None => format!("{sectors}, nothing written yet"),
    }
}

/// Refuses an image whose pieces overlap, or whose first piece in a sector starts inside it:
/// erasing is by whole sector, so that piece (at 0x0800_0100, or at 0x0802_0100 after a gap)
/// would wipe bytes before it the image was not asked to touch — the vector table, another
/// program's data. Gaps between pieces within a sector the image already starts in (the
/// alignment between .rodata and .data) and the bytes after the image's end in its last
/// sector are erased, as every flashing tool does.
fn check_layout(path: &Path, chunks: &[Chunk]) -> Result<(), FlashError> {
    let end = |c: &Chunk| u64::from(c.addr) + c.data.len() as u64;
    for w in chunks.windows(2) {
        if u64::from(w[1].addr) < end(&w[0]) {
            return Err(FlashError::Image(format!(
                "{}: two load segments overlap at {:#010x}..{:#010x}: nothing written",
                path.display(),
                w[1].addr,
                end(&w[0]).min(end(&w[1]))
            )));
        }
    }
    for (i, c) in chunks.iter().enumerate() {
        let Some(&(a, size)) = sectors()
            .iter()
            .find(|&&(a, s)| a <= c.addr && c.addr < a + s)
        else {
            continue;
        };
        // A piece after another in the same sector (an alignment gap between .rodata and
        // .data) lies in a sector the image erases anyway, from the image's own start on.
        let shared = i > 0 && end(&chunks[i - 1]) > u64::from(a);
        if a != c.addr && !shared {
            return Err(FlashError::Image(format!(
                "{}: a segment starts at {:#010x}, inside sector {a:#010x}..{:#010x}: erasing it \
                 would destroy the {} bytes before it, which the image does not hold: nothing \
                 written (start each segment at a sector boundary, or right after the one before)",
                path.display(),
                c.addr,
                a + size,
                c.addr - a
            )));
        }
    }
    Ok(())
}

/// A contiguous piece of the image.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Chunk {
    /// Load (physical) address.
    pub addr: u32,
    /// Bytes.
    pub data: Vec<u8>,
}

/// The image to write: chunks, and the entry point of an ELF.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Image {
    /// Chunks in address order, each within the flash.
    pub chunks: Vec<Chunk>,
    /// The ELF's entry point, if the image came from an ELF.
    pub entry: Option<u32>,
}

impl Image {
    /// Loads an ELF's PT_LOAD segments (at their physical addresses), or a raw binary at
    /// `address`; refuses what does not fit the STM32F405's flash.
    pub fn load(path: &Path, address: Option<u32>) -> Result<Self, FlashError> {
        use object::{Object, ObjectSegment};
        let data = std::fs::read(path)
            .map_err(|e| FlashError::Image(format!("{}: {e}", path.display())))?;
        let image = if data.starts_with(b"\x7fELF") {
            let elf = object::File::parse(&*data)
                .map_err(|e| FlashError::Image(format!("{}: {e}", path.display())))?;
            // An STM32 runs 32-bit little-endian ARM code; anything else is the wrong file.
            if elf.is_64()
                || !elf.is_little_endian()
                || elf.architecture() != object::Architecture::Arm
            {
                return Err(FlashError::Image(format!(
                    "{}: a {}-bit {} {:?} ELF, not 32-bit little-endian ARM firmware: nothing written",
                    path.display(),
                    if elf.is_64() { 64 } else { 32 },
                    if elf.is_little_endian() { "little-endian" } else { "big-endian" },
                    elf.architecture()
                )));
            }
            let mut chunks = Vec::new();
            for seg in elf.segments() {
                let bytes = seg
                    .data()
                    .map_err(|e| FlashError::Image(format!("{}: {e}", path.display())))?;
                if bytes.is_empty() {
                    continue;
                }
                // The load address: the physical address, which object exposes for ELF via the
                // file range's segment address when vaddr ≠ paddr is not modelled; use paddr.
                let addr = elf_paddr(&data, seg.address()).unwrap_or(seg.address());
                let addr = u32::try_from(addr).map_err(|_| {
                    FlashError::Image(format!(
                        "{}: a segment at {addr:#x}, beyond 32-bit addresses",
                        path.display()
                    ))
                })?;
                chunks.push(Chunk {
                    addr,
                    data: bytes.to_vec(),
                });
            }
            chunks.sort_by_key(|c| c.addr);
            Self {
                chunks,
                entry: Some(elf.entry() as u32),
            }
        } else {
            let addr = address.ok_or(FlashError::NoAddress)?;
            Self {
                chunks: vec![Chunk { addr, data }],
                entry: None,
            }
        };
        for c in &image.chunks {
            let end = u64::from(c.addr) + c.data.len() as u64;
            if c.addr < FLASH_BASE || end > u64::from(FLASH_BASE) + u64::from(FLASH_SIZE) {
                return Err(FlashError::Image(format!(
                    "{}: {} bytes at {:#010x} do not fit the flash ({:#010x}..{:#010x}, 1 MiB)",
                    path.display(),
                    c.data.len(),
                    c.addr,
                    FLASH_BASE,
                    FLASH_BASE + FLASH_SIZE
                )));
            }
        }
        if image.is_empty() {
            return Err(FlashError::Image(format!(
                "{}: nothing to write (an empty image would only erase): nothing done",
                path.display()
            )));
        }
        let mut image = image;
        image.chunks.retain(|c| !c.data.is_empty());
        check_layout(path, &image.chunks)?;
        Ok(image)
    }

    /// Total bytes.
    pub fn len(&self) -> usize {
        self.chunks.iter().map(|c| c.data.len()).sum()
    }

    /// Whether there is nothing to write.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The image as one raw binary from its lowest address (gaps 0xFF, the erased value), with
    /// that address — what tools without ELF support (stm32flash) take.
    pub fn to_bin(&self) -> (u32, Vec<u8>) {
        let base = self.chunks.first().map_or(FLASH_BASE, |c| c.addr);
        let end = self
            .chunks
            .iter()
            .map(|c| c.addr as usize + c.data.len())
            .max()
            .unwrap_or(base as usize);
        let mut out = vec![0xFF; end - base as usize];
        for c in &self.chunks {
            let o = (c.addr - base) as usize;
            out[o..o + c.data.len()].copy_from_slice(&c.data);
        }
        (base, out)
    }
}

/// The physical address of the program header whose virtual address is `vaddr` (ELF32 LE).
fn elf_paddr(data: &[u8], vaddr: u64) -> Option<u64> {
    let u32_at = |o: usize| {
        data.get(o..o + 4)
            .map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
    };
    let u16_at = |o: usize| data.get(o..o + 2).map(|b| u16::from_le_bytes([b[0], b[1]]));
    if data.get(4) != Some(&1) {
        return None; // not ELF32
    }
    let (phoff, phentsize, phnum) = (
        u32_at(0x1C)? as usize,
        u16_at(0x2A)? as usize,
        u16_at(0x2C)? as usize,
    );
    (0..phnum).find_map(|i| {
        let o = phoff + i * phentsize;
        (u32_at(o)? == 1 && u64::from(u32_at(o + 8)?) == vaddr)
            .then(|| u64::from(u32_at(o + 12).unwrap_or(0)))
    })
}

/// The bootloader end of the wire: AN3155 commands over a transport, with timeouts.
pub struct Stm32Boot<T: Transport> {
    io: T,
    timeout: Duration,
    pending: Vec<u8>,
}

fn xor(b: &[u8]) -> u8 {
    b.iter().fold(0, |a, x| a ^ x)
}

impl<T: Transport> Stm32Boot<T> {
    /// A client on `io`; every reply must come within `timeout`.
    pub fn new(io: T, timeout: Duration) -> Self {
        Self {
            io,
            timeout,
            pending: Vec::new(),
        }
    }

    fn read(&mut self, n: usize, what: &str) -> Result<Vec<u8>, FlashError> {
        let end = Instant::now() + self.timeout;
        let mut buf = [0u8; 512];
        while self.pending.len() < n {
            if Instant::now() > end {
                return Err(FlashError::Timeout {
                    what: what.into(),
                    timeout: self.timeout,
                });
            }
            let k = self.io.read_available(&mut buf)?;
            if k == 0 {
                std::thread::sleep(Duration::from_micros(200));
            }
            self.pending.extend_from_slice(&buf[..k]);
        }
        Ok(self.pending.drain(..n).collect())
    }

    fn ack(&mut self, what: &str) -> Result<(), FlashError> {
        match self.read(1, what)?[0] {
            ACK => Ok(()),
            NACK => Err(FlashError::Refused(what.into())),
            other => Err(FlashError::Unexpected {
                byte: other,
                what: what.into(),
            }),
        }
    }

    fn command(&mut self, cmd: u8, what: &str) -> Result<(), FlashError> {
        self.io.write_all(&[cmd, !cmd])?;
        self.ack(what)
    }

    /// Synchronises (0x7F autobaud); a NACK means it already was.
    ///
    /// A bootloader that an earlier session already synchronised reads the 0x7F as the first
    /// byte of a command and waits for its complement: when no answer comes within 300 ms,
    /// paw sends 0x80, the bootloader refuses that "command" (0x7F, 0x80) with a NACK, and
    /// both sides are in step again. An ACK instead is a fresh bootloader's late answer to the
    /// 0x7F (a slow adapter, a loaded machine): it has taken the 0x80 as a command's first
    /// byte, so paw sends its complement 0x7F and reads the NACK of that unknown command.
    ///
    /// A bootloader left inside a command by a flash that was killed mid-write (it waits for
    /// the rest of a Write Memory's 256 data bytes) answers neither: paw then sends 0xFF bytes
    /// until it has had the bytes it waits for (programming 0xFF changes no flash bit) and
    /// refuses the pairs that follow, reads its answers away, and synchronises again.
    pub fn sync(&mut self) -> Result<(), FlashError> {
        match self.sync_once() {
            Err(FlashError::Timeout { .. }) => {
                self.io.write_all(&[0xFF; 2 * 256 + 8])?;
                self.drain(Duration::from_millis(300))?;
                self.sync_once()
            }
            other => other,
        }
    }

    /// Reads and drops whatever comes until the line has been quiet for `quiet`.
    fn drain(&mut self, quiet: Duration) -> Result<(), FlashError> {
        let mut buf = [0u8; 256];
        let mut last = Instant::now();
        while last.elapsed() < quiet {
            match self.io.read_available(&mut buf)? {
                0 => std::thread::sleep(Duration::from_millis(2)),
                _ => last = Instant::now(),
            }
        }
        Ok(())
    }

    fn sync_once(&mut self) -> Result<(), FlashError> {
        self.io.write_all(&[0x7F])?;
        let saved = self.timeout;
        self.timeout = saved.min(Duration::from_millis(300));
        let first = self.read(1, "the 0x7F sync");
        let answer = match first {
            Ok(b) => b[0],
            Err(FlashError::Timeout { .. }) => {
                self.io.write_all(&[0x80])?;
                let what = "the 0x7F sync (sent again as a command)";
                self.timeout = saved;
                let late = self.read(1, what)?[0];
                if late == ACK {
                    self.io.write_all(&[0x7F])?;
                    self.read(1, what)?;
                }
                late
            }
            Err(e) => {
                self.timeout = saved;
                return Err(e);
            }
        };
        self.timeout = saved;
        match answer {
            ACK | NACK => Ok(()),
            other => Err(FlashError::Unexpected {
                byte: other,
                what: "the 0x7F sync".into(),
            }),
        }
    }

    /// Get: bootloader version and supported commands.
    pub fn get(&mut self) -> Result<(u8, Vec<u8>), FlashError> {
        self.command(0x00, "Get")?;
        let n = usize::from(self.read(1, "Get")?[0]);
        let body = self.read(n + 1, "Get")?;
        self.ack("Get")?;
        Ok((body[0], body[1..].to_vec()))
    }

    /// Get ID: the product ID.
    pub fn get_id(&mut self) -> Result<u16, FlashError> {
        self.command(0x02, "Get ID")?;
        let n = usize::from(self.read(1, "Get ID")?[0]);
        let id = self.read(n + 1, "Get ID")?;
        self.ack("Get ID")?;
        Ok(u16::from_be_bytes([id[0], id[n.min(1)]]))
    }

    fn address(&mut self, addr: u32, what: &str) -> Result<(), FlashError> {
        let a = addr.to_be_bytes();
        self.io.write_all(&[a[0], a[1], a[2], a[3], xor(&a)])?;
        self.ack(what)
    }

    /// Read Memory: up to 256 bytes at `addr`.
    pub fn read_memory(&mut self, addr: u32, len: usize) -> Result<Vec<u8>, FlashError> {
        let what = format!("Read Memory at {addr:#010x}");
        self.command(0x11, &what)?;
        self.address(addr, &what)?;
        let n = (len - 1) as u8;
        self.io.write_all(&[n, !n])?;
        self.ack(&what)?;
        self.read(len, &what)
    }

    /// Write Memory: up to 256 bytes (a multiple of 4) at `addr`.
    pub fn write_memory(&mut self, addr: u32, data: &[u8]) -> Result<(), FlashError> {
        let what = format!("Write Memory at {addr:#010x}");
        self.command(0x31, &what)?;
        self.address(addr, &what)?;
        let n = (data.len() - 1) as u8;
        let mut out = vec![n];
        out.extend_from_slice(data);
        out.push(n ^ xor(data));
        self.io.write_all(&out)?;
        self.ack(&what)
    }

    /// Extended Erase of these flash sectors (at least one: an empty list would be the
    /// special code for a mass erase, which is [`Stm32Boot::mass_erase`]).
    pub fn erase_sectors(&mut self, list: &[u16]) -> Result<(), FlashError> {
        if list.is_empty() || list.len() > 0xFFF0 {
            return Err(FlashError::Image(format!(
                "{} sectors to erase: nothing erased",
                list.len()
            )));
        }
        let mut out = ((list.len() - 1) as u16).to_be_bytes().to_vec();
        for s in list {
            out.extend(s.to_be_bytes());
        }
        out.push(xor(&out));
        self.extended_erase(&out)
    }

    /// Extended Erase of the whole flash (the 0xFFFF special code): only when asked for.
    pub fn mass_erase(&mut self) -> Result<(), FlashError> {
        self.extended_erase(&[0xFF, 0xFF, 0x00])
    }

    fn extended_erase(&mut self, out: &[u8]) -> Result<(), FlashError> {
        self.command(0x44, "Extended Erase")?;
        self.io.write_all(out)?;
        // Erasing a 128 KiB sector takes 1–2 s on silicon: allow for it.
        let saved = self.timeout;
        self.timeout = saved.max(Duration::from_secs(30));
        let r = self.ack("Extended Erase");
        self.timeout = saved;
        r
    }

    /// Go: start the application at `addr`.
    pub fn go(&mut self, addr: u32) -> Result<(), FlashError> {
        let what = format!("Go {addr:#010x}");
        self.command(0x21, &what)?;
        self.address(addr, &what)
    }
}

/// How to flash.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct FlashOptions {
    /// Read everything back and compare.
    pub verify: bool,
    /// Start the application at the start of flash when done.
    pub go: bool,
    /// Erase the whole flash first instead of just the sectors the image covers.
    pub mass_erase: bool,
}

/// What a flash run did.
#[derive(Debug, Clone, PartialEq)]
pub struct FlashReport {
    /// Bytes written.
    pub bytes: usize,
    /// Whether every byte was read back and matched.
    pub verified: bool,
    /// Seconds the write (and verify) took.
    pub seconds: f64,
}

/// Writes `image` through the bootloader on `io`: sync, check the chip, erase the sectors the
/// image touches, write in 256-byte blocks, optionally verify and Go. `progress` hears
/// (bytes done, of total) and answers whether to go on: `false` (the operator's Ctrl-C) stops
/// between blocks. A failure once the erase has begun is [`FlashError::PartlyWritten`],
/// saying which sectors are erased and how far the writing got.
pub fn flash<T: Transport>(
    io: T,
    image: &Image,
    opts: FlashOptions,
    progress: &mut dyn FnMut(u64, u64) -> bool,
) -> Result<FlashReport, FlashError> {
    let mut b = Stm32Boot::new(io, Duration::from_secs(2));
    b.sync()?;
    let (version, cmds) = b.get()?;
    for (c, name) in [
        (0x11, "Read Memory"),
        (0x31, "Write Memory"),
        (0x44, "Extended Erase"),
    ] {
        if !cmds.contains(&c) {
            return Err(FlashError::MissingCommand {
                major: version >> 4,
                minor: version & 0xF,
                name,
            });
        }
    }
    let id = b.get_id()?;
    if id != STM32F40X_PID {
        return Err(FlashError::WrongChip(id));
    }
    let start = Instant::now();
    let mut erase: Vec<u16> = Vec::new();
    for c in &image.chunks {
        let end = c.addr + c.data.len() as u32;
        for (i, &(a, s)) in sectors().iter().enumerate() {
            if a < end && c.addr < a + s && !erase.contains(&(i as u16)) {
                erase.push(i as u16);
            }
        }
    }
    erase.sort_unstable();
    if !progress(0, 0) {
        return Err(FlashError::Stopped);
    }
    // From the erase on, a failure says what the chip is left holding.
    let mut written_to = None;
    let left = |cause: FlashError, written_to: Option<u32>| FlashError::PartlyWritten {
        cause: Box::new(cause),
        state: chip_state(&erase, opts.mass_erase, written_to),
    };
    let erased = if opts.mass_erase {
        b.mass_erase()
    } else {
        b.erase_sectors(&erase)
    };
    erased.map_err(|e| left(e, None))?;
    let verify = opts.verify;
    let total = (image.len() * if verify { 2 } else { 1 }) as u64;
    let mut done = 0u64;
    if !progress(done, total) {
        return Err(left(FlashError::Stopped, written_to));
    }
    for c in &image.chunks {
        for (k, block) in c.data.chunks(256).enumerate() {
            let mut block = block.to_vec();
            while block.len() % 4 != 0 {
                block.push(0xFF); // erased value: pads without changing anything
            }
            let addr = c.addr + 256 * k as u32;
            b.write_memory(addr, &block)
                .map_err(|e| left(e, written_to))?;
            written_to = Some(addr + block.len() as u32);
            done += block.len().min(c.data.len() - 256 * k) as u64;
            if !progress(done, total) {
                return Err(left(FlashError::Stopped, written_to));
            }
        }
    }
    let mut verified = false;
    if verify {
        for c in &image.chunks {
            for (k, block) in c.data.chunks(256).enumerate() {
                let addr = c.addr + 256 * k as u32;
                let back = b
                    .read_memory(addr, block.len())
                    .map_err(|e| left(e, written_to))?;
                if back != block {
                    let i = back
                        .iter()
                        .zip(block)
                        .position(|(x, y)| x != y)
                        .unwrap_or(0);
                    return Err(left(
                        FlashError::Verify {
                            addr: addr + i as u32,
                            read: back[i],
                            wrote: block[i],
                        },
                        written_to,
                    ));
                }
                done += block.len() as u64;
                if !progress(done, total) {
                    return Err(left(FlashError::Stopped, written_to));
                }
            }
        }
        verified = true;
    }
    let seconds = start.elapsed().as_secs_f64();
    if opts.go {
        b.go(FLASH_BASE)?;
    }
    Ok(FlashReport {
        bytes: image.len(),
        verified,
        seconds,
    })
}
