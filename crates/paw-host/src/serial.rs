//! Serial ports (real ones, and the pseudo-terminals the simulated board serves) as a
//! [`Transport`] for the link. Portable: the port is any [`serialport::SerialPort`]; only
//! pseudo-terminals are Unix-only.

use std::io::{self, Read, Write};
use std::time::Duration;

use paw_proto::transport::Transport;
use serialport::SerialPort;

/// A serial port with short timeouts, read without blocking.
pub struct SerialTransport {
    port: Box<dyn SerialPort>,
    /// A byte [`SerialTransport::wait_readable`] read, handed out by the next read.
    held: Option<u8>,
}

impl std::fmt::Debug for SerialTransport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SerialTransport")
            .field("port", &self.port.name())
            .finish()
    }
}

impl SerialTransport {
    /// Opens `path` at `baud` (8N1, raw).
    pub fn open(path: &str, baud: u32) -> io::Result<Self> {
        Self::open_with(path, baud, serialport::Parity::None)
    }

    /// Opens `path` at `baud` with 8E1, as the STM32 bootloader (AN3155) requires.
    pub fn open_even(path: &str, baud: u32) -> io::Result<Self> {
        Self::open_with(path, baud, serialport::Parity::Even)
    }

    fn open_with(path: &str, baud: u32, parity: serialport::Parity) -> io::Result<Self> {
        let port = serialport::new(path, baud)
            .parity(parity)
            .timeout(Duration::from_millis(1))
            .open()
            .map_err(|e| io::Error::other(format!("{path}: {e}")))?;
        Ok(Self { port, held: None })
    }

    /// Wraps an already open port (e.g. the master side of a pseudo-terminal pair).
    pub fn from_port(mut port: Box<dyn SerialPort>) -> io::Result<Self> {
        port.set_timeout(Duration::from_millis(1))
            .map_err(io::Error::other)?;
        Ok(Self { port, held: None })
    }
}

impl Transport for SerialTransport {
    /// Waits until a byte arrives or `timeout` passes (for a loop with nothing else to do:
    /// it wakes at once when the other end writes, where a sleep would add its whole length).
    fn wait_readable(&mut self, timeout: Duration) -> io::Result<()> {
        if self.held.is_some() || !matches!(self.port.bytes_to_read(), Ok(0)) {
            return Ok(());
        }
        self.port.set_timeout(timeout).map_err(io::Error::other)?;
        let mut b = [0u8; 1];
        let r = self.port.read(&mut b);
        self.port
            .set_timeout(Duration::from_millis(1))
            .map_err(io::Error::other)?;
        match r {
            Ok(1) => self.held = Some(b[0]),
            Err(e) if e.raw_os_error() == Some(EIO) => std::thread::sleep(timeout),
            _ => {}
        }
        Ok(())
    }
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
        if let (Some(b), Some(first)) = (self.held, buf.first_mut()) {
            *first = b;
            self.held = None;
            return Ok(1);
        }
        // Ask first: a read of an empty port would wait out its timeout (1 ms), and a link
        // loop reads until nothing is left, so that wait would cap it at one round per ms.
        if matches!(self.port.bytes_to_read(), Ok(0)) {
            return Ok(0);
        }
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
            Err(e) if e.raw_os_error() == Some(EIO) => Ok(0),
            Err(e) => Err(e),
        }
    }
}

/// EIO, what a pty master reads while no slave is open.
const EIO: i32 = 5;

/// A pseudo-terminal pair: the master as a transport for a simulated board, the slave kept open
/// so the master does not see a hang-up, and the slave's path for the other side to open.
#[cfg(unix)]
pub fn pty_pair() -> io::Result<(SerialTransport, serialport::TTYPort, String)> {
    let (master, slave) = serialport::TTYPort::pair()
        .map_err(|e| io::Error::other(format!("opening a pseudo-terminal: {e}")))?;
    let name = slave
        .name()
        .ok_or_else(|| io::Error::other("the pseudo-terminal has no name"))?;
    Ok((SerialTransport::from_port(Box::new(master))?, slave, name))
}

/// The serial ports this machine has, as (path, description).
pub fn ports() -> io::Result<Vec<(String, String)>> {
    let list = serialport::available_ports().map_err(io::Error::other)?;
    Ok(list
        .into_iter()
        .map(|p| {
            let what = match p.port_type {
                serialport::SerialPortType::UsbPort(u) => format!(
                    "USB {:04x}:{:04x}{}{}",
                    u.vid,
                    u.pid,
                    u.manufacturer.map(|m| format!(" {m}")).unwrap_or_default(),
                    u.product.map(|m| format!(" {m}")).unwrap_or_default()
                ),
                serialport::SerialPortType::PciPort => "PCI".into(),
                serialport::SerialPortType::BluetoothPort => "Bluetooth".into(),
                serialport::SerialPortType::Unknown => "serial".into(),
            };
            (p.port_name, what)
        })
        .collect())
}
