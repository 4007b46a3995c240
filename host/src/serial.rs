//! Serial ports (real ones, and the pseudo-terminals the simulated board serves) as a
//! [`Transport`] for the link.

use std::io::{self, Read, Write};
use std::time::Duration;

use paw_proto::transport::Transport;
use serialport::{SerialPort, TTYPort};

/// A serial port with short timeouts, read without blocking.
pub struct SerialTransport {
    port: TTYPort,
}

impl SerialTransport {
    /// Opens `path` at `baud` (8N1, raw).
    pub fn open(path: &str, baud: u32) -> io::Result<Self> {
        let port = serialport::new(path, baud)
            .timeout(Duration::from_millis(1))
            .open_native()
            .map_err(|e| io::Error::other(format!("{path}: {e}")))?;
        Ok(Self { port })
    }

    /// Opens `path` at `baud` with 8E1, as the STM32 bootloader (AN3155) requires.
    pub fn open_even(path: &str, baud: u32) -> io::Result<Self> {
        let port = serialport::new(path, baud)
            .parity(serialport::Parity::Even)
            .timeout(Duration::from_millis(1))
            .open_native()
            .map_err(|e| io::Error::other(format!("{path}: {e}")))?;
        Ok(Self { port })
    }

    /// Wraps an already open port (e.g. the master side of a pseudo-terminal pair).
    pub fn from_port(mut port: TTYPort) -> io::Result<Self> {
        port.set_timeout(Duration::from_millis(1))
            .map_err(io::Error::other)?;
        Ok(Self { port })
    }
}

impl Transport for SerialTransport {
    fn write_all(&mut self, bytes: &[u8]) -> io::Result<()> {
        let mut rest = bytes;
        while !rest.is_empty() {
            match self.port.write(rest) {
                Ok(n) => rest = &rest[n..],
                Err(e)
                    if e.kind() == io::ErrorKind::TimedOut
                        || e.kind() == io::ErrorKind::WouldBlock => {}
                Err(e) => return Err(e),
            }
        }
        Ok(())
    }

    fn read_available(&mut self, buf: &mut [u8]) -> io::Result<usize> {
        match self.port.read(buf) {
            Ok(n) => Ok(n),
            Err(e)
                if matches!(
                    e.kind(),
                    io::ErrorKind::TimedOut
                        | io::ErrorKind::WouldBlock
                        | io::ErrorKind::Interrupted
                ) =>
            {
                Ok(0)
            }
            // The other end of a pseudo-terminal is not open (yet, or any more): nothing to read.
            Err(e) if e.raw_os_error() == Some(libc_eio()) => Ok(0),
            Err(e) => Err(e),
        }
    }
}

/// EIO, what a pty master reads while no slave is open.
fn libc_eio() -> i32 {
    5
}
