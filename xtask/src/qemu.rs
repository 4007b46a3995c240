//! Running the real firmware under QEMU (netduinoplus2, an STM32F405) with USART1 on a
//! pseudo-terminal — for `cargo xtask qemu` and the end-to-end tests.

use std::io::{BufRead, BufReader, Write};
use std::path::{Path, PathBuf};
use std::process::{Child, ChildStdin, Command, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use std::io;

/// What this module's calls return; errors name what failed.
pub type Result<T> = io::Result<T>;

fn fail(msg: impl Into<String>) -> io::Error {
    io::Error::other(msg.into())
}

/// The STM32F405 firmware's ELF after `cargo build --release` in `firmware/stm32f405`.
pub fn firmware_elf(repo: &Path) -> PathBuf {
    repo.join("firmware/stm32f405/target/thumbv7em-none-eabihf/release/paw-firmware-stm32f405")
}

/// Builds the STM32F405 firmware (release) in `repo/firmware/stm32f405`.
pub fn build_firmware(repo: &Path) -> Result<PathBuf> {
    let status = Command::new(std::env::var("CARGO").unwrap_or_else(|_| "cargo".into()))
        .args(["build", "--release", "--quiet"])
        .current_dir(repo.join("firmware/stm32f405"))
        // The host workspace's settings must not leak into the firmware's own build.
        .env_remove("CARGO_TARGET_DIR")
        .env_remove("RUSTFLAGS")
        .status()
        .map_err(|e| fail(format!("running cargo build in firmware/stm32f405: {e}")))?;
    if !status.success() {
        return Err(fail("building the firmware failed"));
    }
    Ok(firmware_elf(repo))
}

/// A running QEMU, killed when dropped (also when a test fails).
pub struct Qemu {
    child: Child,
    monitor: ChildStdin,
    /// The pseudo-terminal of USART1.
    pub pty: String,
    /// When the CPU was started.
    pub started: Instant,
}

impl Qemu {
    /// Starts QEMU halted (`-S`), reads the pty path, and lets the CPU run once the caller's
    /// side is ready (`cont` on the monitor). Fails after `timeout`.
    pub fn start(elf: &Path, timeout: Duration) -> Result<Self> {
        let mut child = Command::new("qemu-system-arm")
            // Instruction counting: a virtual nanosecond per instruction, so the 200 kHz step
            // interrupt gets its real share of the CPU (in real time QEMU cannot keep up with
            // it, and the main loop would starve).
            .args(["-M", "netduinoplus2", "-nographic", "-icount", "shift=0", "-S", "-monitor", "stdio", "-serial", "pty", "-kernel"])
            .arg(elf)
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::null())
            .spawn()
            .map_err(|e| fail(format!("starting qemu-system-arm: {e} (apt-get install -y --no-install-recommends qemu-system-arm)")))?;
        let monitor = child.stdin.take().ok_or_else(|| fail("qemu stdin"))?;
        let out = child.stdout.take().ok_or_else(|| fail("qemu stdout"))?;
        let (tx, rx) = mpsc::channel();
        std::thread::spawn(move || {
            for line in BufReader::new(out).lines().map_while(Result::ok) {
                if tx.send(line).is_err() {
                    break;
                }
            }
        });
        let deadline = Instant::now() + timeout;
        let pty = loop {
            let left = deadline.saturating_duration_since(Instant::now());
            let line = rx
                .recv_timeout(left)
                .map_err(|_| fail(format!("qemu printed no pseudo-terminal in {timeout:?}")))?;
            if let Some(i) = line.find("/dev/pts/") {
                let path: String = line[i..]
                    .chars()
                    .take_while(|c| !c.is_whitespace())
                    .collect();
                break path;
            }
        };
        let mut q = Self {
            child,
            monitor,
            pty,
            started: Instant::now(),
        };
        q.monitor_command("cont")?;
        q.started = Instant::now();
        Ok(q)
    }

    /// Sends one command to the QEMU monitor.
    pub fn monitor_command(&mut self, cmd: &str) -> Result<()> {
        writeln!(self.monitor, "{cmd}")?;
        self.monitor.flush()?;
        Ok(())
    }

    /// Whether QEMU is still running.
    pub fn is_running(&mut self) -> bool {
        matches!(self.child.try_wait(), Ok(None))
    }
}

impl Drop for Qemu {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}
