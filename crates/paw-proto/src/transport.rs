//! Byte transports for the link (std only): an in-memory pair and a fault injector.

use std::collections::VecDeque;
use std::io;
use std::sync::{Arc, Mutex};

use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};

/// A byte pipe: write what the link emits, read what arrived. Never blocks.
pub trait Transport {
    /// Writes every byte (or fails).
    fn write_all(&mut self, bytes: &[u8]) -> io::Result<()>;
    /// Reads what is available now into `buf`; 0 when nothing is.
    fn read_available(&mut self, buf: &mut [u8]) -> io::Result<usize>;
    /// Waits until bytes may have arrived or `timeout` passes: what a loop with nothing to do
    /// calls instead of a sleep. A transport that can wake on input (a serial port, a
    /// pseudo-terminal) returns as soon as the other end writes; the default sleeps.
    fn wait_readable(&mut self, timeout: std::time::Duration) -> io::Result<()> {
        std::thread::sleep(timeout);
        Ok(())
    }
}

type Queue = Arc<Mutex<VecDeque<u8>>>;

/// One end of an in-memory pipe pair (for unit tests; the real link is a serial port).
#[derive(Debug, Clone)]
pub struct MemoryEnd {
    tx: Queue,
    rx: Queue,
}

/// Two connected in-memory ends.
pub fn memory_pair() -> (MemoryEnd, MemoryEnd) {
    let (a, b) = (Queue::default(), Queue::default());
    (
        MemoryEnd {
            tx: a.clone(),
            rx: b.clone(),
        },
        MemoryEnd { tx: b, rx: a },
    )
}

fn poisoned<T>(_: T) -> io::Error {
    io::Error::other("memory pipe lock poisoned")
}

impl Transport for MemoryEnd {
    fn write_all(&mut self, bytes: &[u8]) -> io::Result<()> {
        self.tx.lock().map_err(poisoned)?.extend(bytes);
        Ok(())
    }
    fn read_available(&mut self, buf: &mut [u8]) -> io::Result<usize> {
        let mut q = self.rx.lock().map_err(poisoned)?;
        let n = buf.len().min(q.len());
        for (dst, src) in buf.iter_mut().zip(q.drain(..n)) {
            *dst = src;
        }
        Ok(n)
    }
}

/// Counts of the faults a [`Faulty`] transport injected.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct FaultStats {
    /// Bytes with one bit flipped.
    pub flipped: u64,
    /// Bytes dropped.
    pub dropped: u64,
    /// Bytes sent twice.
    pub duplicated: u64,
    /// Random bytes inserted.
    pub inserted: u64,
    /// Writes cut short.
    pub truncated: u64,
}

/// Wraps a transport and corrupts what goes through it both ways, reproducibly (seeded RNG).
///
/// Each byte suffers a fault with probability `rate`: a flipped bit, a drop, a duplicate or an
/// inserted garbage byte, equally likely; each write (and each read) is also cut short with
/// probability `rate`.
#[derive(Debug)]
pub struct Faulty<T> {
    inner: T,
    rng: StdRng,
    rate: f64,
    stats: FaultStats,
}

impl<T: Transport> Faulty<T> {
    /// Corrupts `inner`'s writes at `rate` (0 ≤ rate ≤ 1) with RNG seed `seed`.
    pub fn new(inner: T, rate: f64, seed: u64) -> Self {
        Self {
            inner,
            rng: StdRng::seed_from_u64(seed),
            rate: if rate.is_finite() {
                rate.clamp(0.0, 1.0)
            } else {
                0.0
            },
            stats: FaultStats::default(),
        }
    }

    /// What was injected so far.
    pub fn stats(&self) -> FaultStats {
        self.stats
    }
}

impl<T: Transport> Faulty<T> {
    /// Applies the faults to one chunk of bytes.
    fn corrupt(&mut self, bytes: &[u8]) -> Vec<u8> {
        let mut out = Vec::with_capacity(bytes.len() + 4);
        let keep = if !bytes.is_empty() && self.rng.random_bool(self.rate) {
            self.stats.truncated += 1;
            self.rng.random_range(0..bytes.len())
        } else {
            bytes.len()
        };
        for &b in &bytes[..keep] {
            if !self.rng.random_bool(self.rate) {
                out.push(b);
                continue;
            }
            match self.rng.random_range(0..4) {
                0 => {
                    self.stats.flipped += 1;
                    out.push(b ^ (1 << self.rng.random_range(0..8)));
                }
                1 => self.stats.dropped += 1,
                2 => {
                    self.stats.duplicated += 1;
                    out.extend([b, b]);
                }
                _ => {
                    self.stats.inserted += 1;
                    out.extend([b, self.rng.random()]);
                }
            }
        }
        out
    }
}

impl<T: Transport> Transport for Faulty<T> {
    fn write_all(&mut self, bytes: &[u8]) -> io::Result<()> {
        let out = self.corrupt(bytes);
        self.inner.write_all(&out)
    }
    fn read_available(&mut self, buf: &mut [u8]) -> io::Result<usize> {
        // Read at most half the buffer so duplicates and insertions still fit.
        let half = (buf.len() / 2).max(1);
        let n = self.inner.read_available(&mut buf[..half])?;
        if n == 0 || self.rate == 0.0 {
            return Ok(n);
        }
        let out = self.corrupt(&buf[..n]);
        let m = out.len().min(buf.len());
        buf[..m].copy_from_slice(&out[..m]);
        Ok(m)
    }
}
