//! Flashing: `stm32flash` (a client nobody here wrote) proves the simulated AN3155 bootloader
//! faithful; then `paw flash` must do the same, leaving identical flash contents.

mod common;

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Arc;
use std::thread;
use std::time::{Duration, Instant};

use common::paw;
use paw_flash::Image;
use paw_host::SerialTransport;
use paw_sim::bootloader::{Bootloader, Faults, FLASH_BASE};
use serialport::{SerialPort, TTYPort};
use xtask::qemu::build_firmware;

/// A line that counts the bytes read from it.
struct Counted(SerialTransport, Arc<AtomicUsize>);

impl paw_proto::transport::Transport for Counted {
    fn write_all(&mut self, bytes: &[u8]) -> std::io::Result<()> {
        self.0.write_all(bytes)
    }

    fn read_available(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        let n = self.0.read_available(buf)?;
        self.1.fetch_add(n, Ordering::Relaxed);
        Ok(n)
    }
}

/// A simulated bootloader on a pseudo-terminal, in a thread; returns it when stopped.
struct Sim {
    path: String,
    /// Bytes the bootloader has read from its line so far.
    received: Arc<AtomicUsize>,
    stop: Arc<AtomicBool>,
    handle: Option<thread::JoinHandle<Bootloader>>,
    _slave: TTYPort,
}

impl Sim {
    fn start(bl: Bootloader) -> Self {
        Self::start_after(bl, Duration::ZERO)
    }

    /// A bootloader that begins to read its line only `delay` after the first byte reached it
    /// (what arrives meanwhile waits in the line's buffer).
    fn start_after(bl: Bootloader, delay: Duration) -> Self {
        let (master, slave) = TTYPort::pair().unwrap();
        let path = slave.name().unwrap();
        let stop = Arc::new(AtomicBool::new(false));
        let flag = stop.clone();
        let received = Arc::new(AtomicUsize::new(0));
        let count = received.clone();
        let handle = thread::spawn(move || {
            while !delay.is_zero() && master.bytes_to_read().unwrap() == 0 {
                thread::sleep(Duration::from_millis(1));
            }
            thread::sleep(delay);
            let mut bl = bl;
            let io = SerialTransport::from_port(Box::new(master)).unwrap();
            bl.serve(&mut Counted(io, count), &flag).unwrap();
            bl
        });
        Self {
            path,
            received,
            stop,
            handle: Some(handle),
            _slave: slave,
        }
    }

    fn finish(mut self) -> Bootloader {
        self.stop.store(true, Ordering::Relaxed);
        self.handle.take().unwrap().join().unwrap()
    }
}

impl Drop for Sim {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
    }
}

fn firmware() -> PathBuf {
    build_firmware(&Path::new(env!("CARGO_MANIFEST_DIR")).join("..")).unwrap()
}

/// Runs `paw flash FILE --port PORT --quiet EXTRA…`.
fn paw_flash(file: &Path, port: &str, extra: &[&str]) -> std::process::Output {
    let mut args = vec!["flash", file.to_str().unwrap(), "--port", port, "--quiet"];
    args.extend_from_slice(extra);
    paw(&args)
}

fn tmp(name: &str) -> PathBuf {
    std::env::temp_dir().join(format!("paw-flash-{}-{name}", std::process::id()))
}

fn stm32flash(args: &[&str]) -> std::process::Output {
    std::process::Command::new("stm32flash")
        .args(args)
        .output()
        .expect("stm32flash is installed (cargo xtask test installs it)")
}

#[test]
fn stm32flash_and_paw_flash_write_verify_and_leave_identical_flash() {
    let elf = firmware();
    let image = Image::load(&elf, None).unwrap();
    let (base, bin) = image.to_bin();
    assert_eq!(base, FLASH_BASE);
    let bin_path = tmp("fw.bin");
    std::fs::write(&bin_path, &bin).unwrap();

    // stm32flash: write + verify, then read back with a separate run.
    let sim = Sim::start(Bootloader::default());
    let o = stm32flash(&[
        "-m",
        "8n1",
        "-b",
        "115200",
        "-w",
        bin_path.to_str().unwrap(),
        "-v",
        "-S",
        "0x08000000",
        &sim.path,
    ]);
    assert!(
        o.status.success(),
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    let back = tmp("back.bin");
    let range = format!("0x08000000:{}", bin.len());
    let o = stm32flash(&[
        "-m",
        "8n1",
        "-b",
        "115200",
        "-c",
        "-r",
        back.to_str().unwrap(),
        "-S",
        &range,
        &sim.path,
    ]);
    assert!(
        o.status.success(),
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    assert_eq!(
        std::fs::read(&back).unwrap(),
        bin,
        "stm32flash read back what it wrote"
    );
    let by_stm32flash = sim.finish();

    // paw flash: the ELF, verified, then Go.
    let sim = Sim::start(Bootloader::default());
    let o = paw_flash(&elf, &sim.path, &["--verify", "--go"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(String::from_utf8_lossy(&o.stdout).contains("flashed and verified"));
    let by_paw = sim.finish();

    assert!(
        by_paw.flash.mem == by_stm32flash.flash.mem,
        "both tools leave the same 1 MiB of flash"
    );
    assert_eq!(&by_paw.flash.mem[..bin.len()], &bin[..]);
    // After Go the chip starts at the vector table: its reset vector is the ELF's entry point.
    assert_eq!(by_paw.go, Some(FLASH_BASE));
    let reset = u32::from_le_bytes(by_paw.flash.mem[4..8].try_into().unwrap());
    assert_eq!(reset & !1, image.entry.unwrap() & !1);
}

#[test]
fn a_wrong_chip_id_is_refused_and_nothing_is_written() {
    let sim = Sim::start(Bootloader {
        chip_id: 0x0410,
        ..Bootloader::default()
    });
    let o = paw_flash(&firmware(), &sim.path, &[]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("chip ID 0x0410"),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(sim.finish().flash.mem.iter().all(|&b| b == 0xFF));
}

#[test]
fn a_nack_mid_write_is_an_error_naming_the_address_and_nothing_is_reported_flashed() {
    let sim = Sim::start(Bootloader {
        faults: Faults {
            nack_write: Some(5),
            ..Faults::default()
        },
        ..Bootloader::default()
    });
    let o = paw_flash(&firmware(), &sim.path, &["--verify"]);
    assert_eq!(o.status.code(), Some(1));
    let err = String::from_utf8_lossy(&o.stderr);
    // The sixth 256-byte block of the image (blocks restart at each load segment).
    let image = Image::load(&firmware(), None).unwrap();
    let blocks: Vec<u32> = image
        .chunks
        .iter()
        .flat_map(|c| (0..c.data.len().div_ceil(256)).map(move |k| c.addr + 256 * k as u32))
        .collect();
    let at = format!("Write Memory at {:#010x}", blocks[5]);
    assert!(err.contains(&at) && err.contains("NACK"), "{err}");
    // What the chip is left holding: the sectors the image covers erased, five blocks written.
    let end = image
        .chunks
        .last()
        .map(|c| c.addr + c.data.len() as u32)
        .unwrap();
    let last_sector = paw_flash::chip::sectors()
        .iter()
        .position(|&(a, s)| a < end && end <= a + s)
        .unwrap();
    let state = format!(
        "sectors 0–{last_sector} erased, written up to {:#010x}: the board will not boot until it is flashed again",
        blocks[4] + 256
    );
    assert!(err.contains(&state), "{err}");
    assert!(!String::from_utf8_lossy(&o.stdout).contains("flashed"));
    sim.finish();
}

#[test]
fn a_flash_killed_mid_write_leaves_a_bootloader_the_next_flash_brings_in_step_at_once() {
    use std::io::{Read, Write};
    let sim = Sim::start(Bootloader::default());
    // A flash that dies inside a Write Memory: sync, the command, its address, then 100 of
    // the 256 data bytes — and the port closes.
    {
        let mut p = serialport::new(&sim.path, 115_200)
            .timeout(Duration::from_secs(2))
            .open()
            .unwrap();
        let ack = |p: &mut Box<dyn serialport::SerialPort>| {
            let mut b = [0u8; 1];
            p.read_exact(&mut b).unwrap();
            assert_eq!(b[0], 0x79);
        };
        p.write_all(&[0x7F]).unwrap();
        ack(&mut p);
        p.write_all(&[0x31, 0xCE]).unwrap();
        ack(&mut p);
        let a = 0x0800_0000u32.to_be_bytes();
        p.write_all(&a).unwrap();
        p.write_all(&[a.iter().fold(0, |x, y| x ^ y)]).unwrap();
        ack(&mut p);
        p.write_all(&[255]).unwrap();
        p.write_all(&[0xAA; 100]).unwrap();
        p.flush().unwrap();
    }
    let o = paw_flash(&firmware(), &sim.path, &["--verify"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "the first flash after it: {err}");
    assert!(String::from_utf8_lossy(&o.stdout).contains("flashed and verified"));
    sim.finish();
}

#[test]
fn a_dropped_connection_is_a_timeout_error() {
    let sim = Sim::start(Bootloader {
        faults: Faults {
            drop_after_writes: Some(3),
            ..Faults::default()
        },
        ..Bootloader::default()
    });
    let o = paw_flash(&firmware(), &sim.path, &["--verify"]);
    assert_eq!(o.status.code(), Some(1));
    let err = String::from_utf8_lossy(&o.stderr);
    // The erase was answered, so BOOT0 and the wiring were fine: the link dropped.
    assert!(
        err.contains("the link dropped mid-write") && err.contains("written up to"),
        "{err}"
    );
    assert!(!err.contains("BOOT0"), "{err}");
    assert!(!String::from_utf8_lossy(&o.stdout).contains("flashed"));
    sim.finish();
}

#[test]
fn a_flash_stopped_by_sigterm_says_what_the_chip_holds() {
    let sim = Sim::start(Bootloader {
        baud: Some(115_200),
        ..Bootloader::default()
    });
    let child = std::process::Command::new(env!("CARGO_BIN_EXE_paw"))
        .args([
            "flash",
            firmware().to_str().unwrap(),
            "--port",
            &sim.path,
            "--quiet",
        ])
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // The paced line takes seconds to carry the image: stop it once writing is under way — a
    // few blocks have crossed the line (the sync, checks and erase are under 100 bytes) —
    // not after a guessed delay.
    let start = std::time::Instant::now();
    while sim.received.load(Ordering::Relaxed) < 2000 {
        assert!(
            start.elapsed() < Duration::from_secs(120),
            "no block was written"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    let pid = child.id().to_string();
    std::process::Command::new("kill")
        .args(["-TERM", &pid])
        .status()
        .unwrap();
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(
        err.contains("stopped (Ctrl-C or SIGTERM)") && err.contains("erased, written up to"),
        "{err}"
    );
    sim.finish();
}

#[test]
fn an_image_larger_than_the_flash_is_refused_before_anything_is_sent() {
    let big = tmp("big.bin");
    std::fs::write(&big, vec![0u8; 1024 * 1024 + 1]).unwrap();
    let sim = Sim::start(Bootloader::default());
    let o = paw_flash(&big, &sim.path, &["--address", "0x08000000"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("do not fit"),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(sim.finish().flash.mem.iter().all(|&b| b == 0xFF));
    let o = paw_flash(&big, "/dev/null", &[]);
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("--address"),
        "a .bin needs its address"
    );
}

#[test]
fn flashing_throughput_at_115200_baud_for_paw_and_stm32flash() {
    let elf = firmware();
    let image = Image::load(&elf, None).unwrap();
    let (_, bin) = image.to_bin();
    let bin_path = tmp("fw-paced.bin");
    std::fs::write(&bin_path, &bin).unwrap();
    let paced = || Bootloader {
        baud: Some(115_200),
        ..Bootloader::default()
    };
    let kib = bin.len() as f64 / 1024.0;

    let sim = Sim::start(paced());
    let t = Instant::now();
    let o = paw_flash(&elf, &sim.path, &["--verify"]);
    let paw_s = t.elapsed().as_secs_f64();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    sim.finish();

    let sim = Sim::start(paced());
    let t = Instant::now();
    let o = stm32flash(&[
        "-m",
        "8n1",
        "-b",
        "115200",
        "-w",
        bin_path.to_str().unwrap(),
        "-v",
        "-S",
        "0x08000000",
        &sim.path,
    ]);
    let st_s = t.elapsed().as_secs_f64();
    assert!(o.status.success());
    sim.finish();
    println!(
        "write+verify {kib:.1} KiB at 115200 baud (8E1-paced simulator): paw flash {paw_s:.2} s = {:.2} KiB/s, stm32flash {st_s:.2} s = {:.2} KiB/s",
        kib / paw_s,
        kib / st_s
    );
}

/// A bootloader whose flash is all programmed (0x00), so any erase shows.
fn programmed() -> Bootloader {
    let mut bl = Bootloader::default();
    bl.flash.mem.iter_mut().for_each(|b| *b = 0x00);
    bl
}

#[test]
fn an_empty_image_is_refused_and_nothing_is_erased() {
    let sim = Sim::start(programmed());
    let empty = tmp("empty.bin");
    std::fs::write(&empty, b"").unwrap();
    let o = paw_flash(&empty, &sim.path, &["--address", "0x08000000"]);
    assert_eq!(
        o.status.code(),
        Some(2),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(String::from_utf8_lossy(&o.stderr).contains("nothing to write"));
    assert!(
        sim.finish().flash.mem.iter().all(|&b| b == 0x00),
        "not one byte erased"
    );
}

#[test]
fn an_image_starting_inside_a_sector_is_refused_so_the_vector_table_survives() {
    let sim = Sim::start(programmed());
    let bin = tmp("mid.bin");
    std::fs::write(&bin, [0xAB; 64]).unwrap();
    let o = paw_flash(&bin, &sim.path, &["--address", "0x08000100"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("0x08000100") && err.contains("sector boundary"),
        "{err}"
    );
    assert!(sim.finish().flash.mem.iter().all(|&b| b == 0x00));
}

#[test]
fn an_elf_with_an_address_is_refused_naming_why_and_nothing_is_written() {
    let sim = Sim::start(programmed());
    let o = paw_flash(&firmware(), &sim.path, &["--address", "0x08020000"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("--address") && err.contains("an ELF carries its own load addresses"),
        "{err}"
    );
    assert!(sim.finish().flash.mem.iter().all(|&b| b == 0x00));
}

#[test]
fn an_elf_for_another_architecture_is_refused_and_nothing_is_written() {
    // The paw binary itself: an x86-64 ELF.
    let sim = Sim::start(programmed());
    let o = paw_flash(Path::new(env!("CARGO_BIN_EXE_paw")), &sim.path, &[]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("not 32-bit little-endian ARM"), "{err}");
    assert!(sim.finish().flash.mem.iter().all(|&b| b == 0x00));
}

#[test]
fn only_the_sectors_an_image_covers_are_erased_unless_a_mass_erase_is_asked_for() {
    let bin = tmp("small.bin");
    std::fs::write(&bin, [0xAB; 1000]).unwrap();
    let sim = Sim::start(programmed());
    let o = paw_flash(&bin, &sim.path, &["--address", "0x08000000", "--verify"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let mem = sim.finish().flash.mem;
    assert!(mem[..1000].iter().all(|&b| b == 0xAB));
    assert!(
        mem[1000..16 * 1024].iter().all(|&b| b == 0xFF),
        "sector 0 erased"
    );
    assert!(
        mem[16 * 1024..].iter().all(|&b| b == 0x00),
        "sectors 1–11 untouched"
    );
    let sim = Sim::start(programmed());
    let o = paw_flash(
        &bin,
        &sim.path,
        &["--address", "0x08000000", "--mass-erase"],
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let mem = sim.finish().flash.mem;
    assert!(
        mem[1000..].iter().all(|&b| b == 0xFF),
        "everything else erased"
    );
}

#[test]
fn a_second_flash_in_the_same_bootloader_session_syncs_and_succeeds() {
    let bin = tmp("twice.bin");
    std::fs::write(&bin, [0x11; 256]).unwrap();
    let sim = Sim::start(Bootloader::default());
    for _ in 0..2 {
        let o = paw_flash(&bin, &sim.path, &["--address", "0x08000000", "--verify"]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    assert!(sim.finish().flash.mem[..256].iter().all(|&b| b == 0x11));
}

#[test]
fn a_bootloader_that_answers_the_sync_late_is_brought_in_step_and_the_flash_succeeds() {
    // paw waits 300 ms for the sync's ACK, then sends 0x80 (the complement that ends a
    // command a synchronised bootloader began with the 0x7F); this one reads both late, as a
    // fresh bootloader: it ACKs the 0x7F and takes the 0x80 for a command's first byte.
    let bin = tmp("late.bin");
    std::fs::write(&bin, [0x22; 256]).unwrap();
    let sim = Sim::start_after(Bootloader::default(), Duration::from_millis(600));
    let o = paw_flash(&bin, &sim.path, &["--address", "0x08000000", "--verify"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(sim.finish().flash.mem[..256].iter().all(|&b| b == 0x22));
}
