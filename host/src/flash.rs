//! `paw flash`: the arguments and the progress bar around [`paw_flash`].

use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use paw_flash::chip::FLASH_BASE;
use paw_flash::{flash, FlashError, FlashOptions, Image};
use paw_host::SerialTransport;

use crate::UsageError;

/// Options of `paw flash`.
#[derive(Debug, Args)]
pub struct FlashArgs {
    /// An ELF (its load segments are written) or a raw .bin (with --address).
    pub firmware: PathBuf,
    /// Serial port of the USB-serial adapter wired to USART1 (PA9/PA10), BOOT0 high.
    #[arg(long)]
    pub port: String,
    /// Baud rate (the bootloader detects it from the 0x7F sync byte).
    #[arg(long, default_value_t = 115_200)]
    pub baud: u32,
    /// Load address of a raw .bin image.
    #[arg(long, value_parser = parse_address)]
    pub address: Option<u32>,
    /// Read everything back and compare after writing.
    #[arg(long)]
    pub verify: bool,
    /// Start the application (Go to the start of flash) when done.
    #[arg(long)]
    pub go: bool,
    /// Erase the whole flash first (by default only the sectors the image covers are erased).
    #[arg(long)]
    pub mass_erase: bool,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
}

fn parse_address(s: &str) -> Result<u32, String> {
    let t = s.trim_start_matches("0x").trim_start_matches("0X");
    u32::from_str_radix(t, if t.len() != s.len() { 16 } else { 10 })
        .map_err(|e| format!("{s}: {e}"))
}

/// `paw flash`.
pub fn run(args: &FlashArgs) -> Result<()> {
    let image = Image::load(&args.firmware, args.address).map_err(|e| match e {
        FlashError::Image(m) => anyhow::Error::new(UsageError::new(m)),
        FlashError::NoAddress => {
            anyhow::Error::new(UsageError::arg("--address", FlashError::NoAddress))
        }
        other => other.into(),
    })?;
    if image.entry.is_some() && args.address.is_some() {
        return Err(UsageError::arg(
            "--address",
            "an ELF carries its own load addresses; --address places a raw .bin image",
        )
        .into());
    }
    let io = SerialTransport::open_even(&args.port, args.baud)
        .with_context(|| format!("opening {}", args.port))?;
    let bar = if args.quiet {
        ProgressBar::hidden()
    } else {
        ProgressBar::new(image.len() as u64)
    };
    bar.set_style(
        ProgressStyle::with_template("{bar:40} {bytes}/{total_bytes} {bytes_per_sec} {msg}")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let opts = FlashOptions {
        verify: args.verify,
        go: args.go,
        mass_erase: args.mass_erase,
    };
    // Ctrl-C, SIGTERM and SIGHUP stop between blocks, so paw can say what the chip holds.
    let stop = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    let flag = stop.clone();
    let _ = ctrlc::set_handler(move || flag.store(true, std::sync::atomic::Ordering::Relaxed));
    let r = flash(io, &image, opts, &mut |done, total| {
        bar.set_length(total);
        bar.set_position(done);
        !stop.load(std::sync::atomic::Ordering::Relaxed)
    });
    bar.finish_and_clear();
    let r = r?;
    let rate = r.bytes as f64 / 1024.0 / r.seconds.max(1e-9);
    if r.verified {
        println!(
            "flashed and verified {} bytes in {:.2} s ({rate:.2} KiB/s)",
            r.bytes, r.seconds
        );
    } else {
        println!(
            "wrote {} bytes in {:.2} s ({rate:.2} KiB/s), not verified (use --verify)",
            r.bytes, r.seconds
        );
    }
    if args.go {
        println!("started the application at {FLASH_BASE:#010x}");
    }
    Ok(())
}
