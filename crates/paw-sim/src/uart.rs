//! A UART's line rate: bytes cross a [`Transport`] no faster than a serial line at a baud rate
//! carries them, in both directions, as a real board's UART would.

use std::collections::VecDeque;
use std::io;
use std::time::{Duration, Instant};

use paw_proto::transport::Transport;

/// One direction of a paced line: bytes queued with the time the line finishes sending each.
#[derive(Debug, Default)]
struct Direction {
    queue: VecDeque<(Instant, u8)>,
    /// When the line is free again (the last queued byte's stop bit).
    free_at: Option<Instant>,
}

impl Direction {
    fn push(&mut self, bytes: &[u8], per_byte: Duration) {
        let now = Instant::now();
        for &b in bytes {
            let start = self.free_at.map_or(now, |t| t.max(now));
            let done = start + per_byte;
            self.free_at = Some(done);
            self.queue.push_back((done, b));
        }
    }

    /// The bytes the line has finished carrying by now.
    fn due(&mut self, out: &mut Vec<u8>, limit: usize) {
        let now = Instant::now();
        while out.len() < limit && self.queue.front().is_some_and(|&(t, _)| t <= now) {
            if let Some((_, b)) = self.queue.pop_front() {
                out.push(b);
            }
        }
    }
}

/// Wraps the board's end of a transport so both directions run at `baud` with `bits_per_byte`
/// bits a byte (10 for 8N1: start, eight data, stop). Bytes keep their order; nothing is lost.
#[derive(Debug)]
pub struct Paced<T> {
    inner: T,
    per_byte: Duration,
    rx: Direction,
    tx: Direction,
}

impl<T: Transport> Paced<T> {
    /// A line at `baud`, 8N1.
    pub fn new(inner: T, baud: u32) -> Self {
        Self::with_bits(inner, baud, 10)
    }

    /// A line at `baud` with `bits_per_byte` bits per character (11 for 8E1).
    pub fn with_bits(inner: T, baud: u32, bits_per_byte: u32) -> Self {
        let per_byte = Duration::from_secs_f64(f64::from(bits_per_byte) / f64::from(baud.max(1)));
        Self {
            inner,
            per_byte,
            rx: Direction::default(),
            tx: Direction::default(),
        }
    }

    /// Time one byte takes on the line.
    pub fn byte_time(&self) -> Duration {
        self.per_byte
    }

    /// Hands the bytes whose transmission has finished to the other end.
    fn flush_tx(&mut self) -> io::Result<()> {
        let mut out = Vec::new();
        self.tx.due(&mut out, usize::MAX);
        if out.is_empty() {
            Ok(())
        } else {
            self.inner.write_all(&out)
        }
    }
}

impl<T: Transport> Transport for Paced<T> {
    fn write_all(&mut self, bytes: &[u8]) -> io::Result<()> {
        self.tx.push(bytes, self.per_byte);
        self.flush_tx()
    }

    fn read_available(&mut self, buf: &mut [u8]) -> io::Result<usize> {
        self.flush_tx()?;
        let mut tmp = [0u8; 512];
        loop {
            let n = self.inner.read_available(&mut tmp)?;
            if n == 0 {
                break;
            }
            self.rx.push(&tmp[..n], self.per_byte);
        }
        let mut out = Vec::with_capacity(buf.len());
        self.rx.due(&mut out, buf.len());
        buf[..out.len()].copy_from_slice(&out);
        Ok(out.len())
    }
}
