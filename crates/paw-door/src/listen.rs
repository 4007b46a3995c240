//! Where a door listens — a new pseudo-terminal, or a TCP port (one sender at a time) — and
//! the loop that serves one door over it.

use std::io::{self, Read, Write};
use std::net::{TcpListener, TcpStream};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use paw_proto::transport::Transport;

use super::grbl::Grbl;
use super::marlin::Marlin;
use super::Machine;
use paw_host::client::ClientError;

/// Where a door's sender is: a byte transport that can also wait for the sender.
pub trait Sender: Transport {
    /// Waits until the sender writes or `timeout` passes.
    fn wait(&mut self, timeout: Duration) -> io::Result<()>;
}

impl Sender for paw_host::SerialTransport {
    fn wait(&mut self, timeout: Duration) -> io::Result<()> {
        self.wait_readable(timeout)
    }
}

impl Sender for TcpTransport {
    fn wait(&mut self, timeout: Duration) -> io::Result<()> {
        let mut b = [0u8; 1];
        self.0.set_read_timeout(Some(timeout))?;
        let r = self.0.peek(&mut b);
        self.0.set_read_timeout(Some(Duration::from_millis(1)))?;
        match r {
            Err(e)
                if !matches!(
                    e.kind(),
                    io::ErrorKind::WouldBlock | io::ErrorKind::TimedOut
                ) =>
            {
                Err(e)
            }
            _ => Ok(()),
        }
    }
}

/// A text protocol served over a [`Machine`].
pub trait Door {
    /// What a (re)connecting sender is told first.
    fn greet<T: Transport>(&mut self, m: &mut Machine<T>) -> Result<(), ClientError>;
    /// Bytes from the sender.
    fn input<T: Transport>(&mut self, m: &mut Machine<T>, bytes: &[u8]) -> Result<(), ClientError>;
    /// Runs the machine, answers what can be answered.
    fn run<T: Transport>(&mut self, m: &mut Machine<T>) -> Result<(), ClientError>;
    /// What to send to the sender.
    fn take_output(&mut self) -> Vec<u8>;
}

impl Door for Grbl {
    fn greet<T: Transport>(&mut self, m: &mut Machine<T>) -> Result<(), ClientError> {
        Grbl::greet(self, m)
    }
    fn input<T: Transport>(&mut self, m: &mut Machine<T>, bytes: &[u8]) -> Result<(), ClientError> {
        Grbl::input(self, m, bytes)
    }
    fn run<T: Transport>(&mut self, m: &mut Machine<T>) -> Result<(), ClientError> {
        Grbl::run(self, m)
    }
    fn take_output(&mut self) -> Vec<u8> {
        Grbl::take_output(self)
    }
}

impl Door for Marlin {
    fn greet<T: Transport>(&mut self, _: &mut Machine<T>) -> Result<(), ClientError> {
        Ok(())
    }
    fn input<T: Transport>(&mut self, _: &mut Machine<T>, bytes: &[u8]) -> Result<(), ClientError> {
        Marlin::input(self, bytes);
        Ok(())
    }
    fn run<T: Transport>(&mut self, m: &mut Machine<T>) -> Result<(), ClientError> {
        Marlin::run(self, m)
    }
    fn take_output(&mut self) -> Vec<u8> {
        Marlin::take_output(self)
    }
}

/// A TCP connection as a byte transport (reads never wait).
pub struct TcpTransport(TcpStream);

impl TcpTransport {
    /// Wraps an accepted connection.
    pub fn new(s: TcpStream) -> io::Result<Self> {
        s.set_nodelay(true)?;
        s.set_read_timeout(Some(Duration::from_millis(1)))?;
        Ok(Self(s))
    }
}

impl Transport for TcpTransport {
    fn write_all(&mut self, bytes: &[u8]) -> io::Result<()> {
        self.0.write_all(bytes)
    }
    fn read_available(&mut self, buf: &mut [u8]) -> io::Result<usize> {
        match self.0.read(buf) {
            Ok(0) => Err(io::ErrorKind::UnexpectedEof.into()),
            Ok(n) => Ok(n),
            Err(e)
                if matches!(
                    e.kind(),
                    io::ErrorKind::WouldBlock | io::ErrorKind::TimedOut
                ) =>
            {
                Ok(0)
            }
            Err(e) => Err(e),
        }
    }
}

/// Serves `door` on `io` until `stop` is set or the sender hangs up (`Ok(false)`: hung up).
pub fn serve<D: Door, T: Transport, U: Sender>(
    door: &mut D,
    m: &mut Machine<T>,
    io: &mut U,
    stop: &AtomicBool,
    until: Option<Instant>,
) -> Result<bool, ClientError> {
    door.greet(m)?;
    let mut buf = [0u8; 4096];
    while !stop.load(Ordering::Relaxed) && until.is_none_or(|u| Instant::now() < u) {
        let n = match io.read_available(&mut buf) {
            Ok(n) => n,
            Err(e) if e.kind() == io::ErrorKind::UnexpectedEof => return Ok(false),
            Err(e) => return Err(e.into()),
        };
        door.input(m, &buf[..n])?;
        door.run(m)?;
        let out = door.take_output();
        if !out.is_empty() {
            io.write_all(&out)?;
        }
        if n == 0 && out.is_empty() {
            // The board's replies wait at most this long; the sender's bytes not at all. A
            // millisecond, not a spin: a door that polls in a loop takes a core from the
            // board it serves and the senders beside it.
            io.wait(Duration::from_millis(1))?;
        }
    }
    Ok(true)
}

/// Serves `door` to one TCP sender after another on `listener` until `stop` is set.
pub fn serve_tcp<D: Door, T: Transport>(
    door: &mut D,
    m: &mut Machine<T>,
    listener: &TcpListener,
    stop: &AtomicBool,
    until: Option<Instant>,
) -> Result<(), ClientError> {
    listener.set_nonblocking(true)?;
    while !stop.load(Ordering::Relaxed) && until.is_none_or(|u| Instant::now() < u) {
        match listener.accept() {
            Ok((s, _)) => {
                s.set_nonblocking(false)?;
                let mut io = TcpTransport::new(s)?;
                if serve(door, m, &mut io, stop, until)? {
                    return Ok(());
                }
            }
            Err(e) if e.kind() == io::ErrorKind::WouldBlock => {
                // Keep the board's link alive (acks, status) while no one is connected.
                m.pump()?;
                std::thread::sleep(Duration::from_millis(5));
            }
            Err(e) => return Err(e.into()),
        }
    }
    Ok(())
}
