//! A file read on a thread of its own, a few chunks ahead of its reader: the system calls and
//! the copy out of the page cache leave the planning thread (a tenth of its time on a big
//! program), and memory stays at the chunks in flight.

use std::io::{BufRead, Read};
use std::sync::mpsc::{sync_channel, Receiver, SyncSender};

/// Bytes read at a time.
const CHUNK: usize = 1 << 18;
/// Chunks read ahead of the reader at most.
const AHEAD: usize = 3;

/// A [`BufRead`] over `inner`, read on a thread of its own. The thread ends at the end of the
/// input, at an error (handed on), or when this is dropped.
pub struct ReadAhead {
    chunks: Receiver<std::io::Result<Vec<u8>>>,
    /// Emptied chunks handed back for the thread to fill again.
    spare: SyncSender<Vec<u8>>,
    buf: Vec<u8>,
    pos: usize,
    ended: bool,
}

impl ReadAhead {
    /// Starts reading `inner`.
    pub fn new<R: Read + Send + 'static>(mut inner: R) -> Self {
        let (tx, chunks) = sync_channel(AHEAD);
        let (spare, spares) = sync_channel::<Vec<u8>>(AHEAD + 2);
        std::thread::spawn(move || loop {
            let mut v = spares.try_recv().unwrap_or_default();
            v.resize(CHUNK, 0);
            match inner.read(&mut v) {
                Ok(n) => {
                    v.truncate(n);
                    if tx.send(Ok(v)).is_err() || n == 0 {
                        return;
                    }
                }
                Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
                Err(e) => {
                    let _ = tx.send(Err(e));
                    return;
                }
            }
        });
        Self {
            chunks,
            spare,
            buf: Vec::new(),
            pos: 0,
            ended: false,
        }
    }
}

impl Read for ReadAhead {
    fn read(&mut self, out: &mut [u8]) -> std::io::Result<usize> {
        let have = self.fill_buf()?;
        let n = have.len().min(out.len());
        out[..n].copy_from_slice(&have[..n]);
        self.consume(n);
        Ok(n)
    }
}

impl BufRead for ReadAhead {
    fn fill_buf(&mut self) -> std::io::Result<&[u8]> {
        if self.pos == self.buf.len() && !self.ended {
            match self.chunks.recv() {
                Ok(Ok(v)) => {
                    self.ended = v.is_empty();
                    let old = std::mem::replace(&mut self.buf, v);
                    let _ = self.spare.try_send(old);
                    self.pos = 0;
                }
                Ok(Err(e)) => {
                    self.ended = true;
                    return Err(e);
                }
                Err(_) => self.ended = true, // the thread ended: so does the input
            }
        }
        Ok(&self.buf[self.pos..])
    }

    fn consume(&mut self, n: usize) {
        self.pos = (self.pos + n).min(self.buf.len());
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_byte_arrives_once_in_order_across_chunk_boundaries() {
        let data: Vec<u8> = (0..(3 * CHUNK + 12_345))
            .map(|i| (i * 7 % 251) as u8)
            .collect();
        let mut r = ReadAhead::new(std::io::Cursor::new(data.clone()));
        let mut got = Vec::new();
        r.read_to_end(&mut got).unwrap();
        assert_eq!(got, data);
        // Lines split across chunks read whole.
        let text: String = (0..100_000).map(|i| format!("G1 X{i}\n")).collect();
        let r = ReadAhead::new(std::io::Cursor::new(text.clone().into_bytes()));
        let lines: Vec<String> = r.lines().map(Result::unwrap).collect();
        assert_eq!(lines.len(), 100_000);
        assert_eq!(lines[99_999], "G1 X99999");
    }

    #[test]
    fn a_read_error_is_handed_on_and_ends_the_input() {
        struct Failing(bool);
        impl Read for Failing {
            fn read(&mut self, out: &mut [u8]) -> std::io::Result<usize> {
                if std::mem::replace(&mut self.0, true) {
                    Err(std::io::Error::other("disk gone"))
                } else {
                    out[..3].copy_from_slice(b"G1\n");
                    Ok(3)
                }
            }
        }
        let mut r = ReadAhead::new(Failing(false));
        assert_eq!(r.fill_buf().unwrap(), b"G1\n");
        r.consume(3);
        let e = r.fill_buf().unwrap_err();
        assert_eq!(e.to_string(), "disk gone");
        assert!(r.fill_buf().unwrap().is_empty());
    }
}
