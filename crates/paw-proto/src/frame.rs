//! Frames: a two-byte link header, a postcard body and a CRC-16, COBS-encoded, 0x00-delimited.
//!
//! ```text
//! raw   = [kind << 4 | seq] [ack] [postcard body ...] [crc16 lo] [crc16 hi]
//! wire  = COBS(raw) 0x00
//! ```
//! The CRC is CRC-16/IBM-SDLC (X.25, as in HDLC) over header and body.

use crc::{Crc, CRC_16_IBM_SDLC};
use heapless::Vec;
use serde::{de::DeserializeOwned, Serialize};

/// Largest frame on the wire, delimiter included. Longer runs of bytes are dropped unread.
pub const MAX_FRAME: usize = 64;
/// Largest raw (pre-COBS) frame: header + body + CRC.
pub const MAX_RAW: usize = MAX_FRAME - 2;
/// Largest postcard body.
pub const MAX_BODY: usize = MAX_RAW - 4;
/// Sequence numbers count modulo this.
pub const SEQ_MOD: u8 = 16;

const CRC16: Crc<u16> = Crc::<u16>::new(&CRC_16_IBM_SDLC);

/// What a frame is for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// Carries one message; `seq` numbers it, `ack` acknowledges the peer's frames.
    Data = 0,
    /// Carries no message; `ack` is the next sequence number expected from the peer.
    Ack = 1,
    /// Like `Ack`, and asks the peer to retransmit from `ack` at once (a frame was lost or bad).
    Nak = 2,
    /// Starts a new session: both ends' sequence numbers go back to 0 (see docs/protocol.md).
    Reset = 3,
}

/// The two header bytes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Header {
    /// Frame kind.
    pub kind: Kind,
    /// Sequence number of a data frame (mod 16); 0 otherwise.
    pub seq: u8,
    /// Cumulative acknowledgement: the next sequence number expected (mod 16).
    pub ack: u8,
}

/// A frame that passed COBS and CRC checks; its body is not yet deserialized.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RawFrame {
    /// The header.
    pub header: Header,
    /// The postcard body (empty for acks and naks).
    pub body: Vec<u8, MAX_BODY>,
}

/// Why bytes did not make a frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum FrameError {
    /// More than [`MAX_FRAME`] bytes before a delimiter.
    Oversized,
    /// The bytes were not valid COBS.
    Cobs,
    /// Shorter than a header and a CRC.
    TooShort,
    /// The CRC did not match.
    Crc,
    /// An unknown frame kind or a sequence number out of range.
    BadHeader,
    /// The body is not a message of this protocol (unknown tag, truncated, trailing bytes).
    Body,
    /// A message too large for a frame (a bug in the sender, never a wire condition).
    MessageTooLarge,
}

impl core::fmt::Display for FrameError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(match self {
            Self::Oversized => "frame longer than the maximum size",
            Self::Cobs => "frame is not valid COBS",
            Self::TooShort => "frame shorter than header and CRC",
            Self::Crc => "frame CRC mismatch",
            Self::BadHeader => "frame header invalid",
            Self::Body => "frame body is not a known message",
            Self::MessageTooLarge => "message too large for a frame",
        })
    }
}

impl core::error::Error for FrameError {}

/// Encodes one frame into `out`, delimiter included; returns its length.
pub fn encode<M: Serialize>(
    header: Header,
    body: Option<&M>,
    out: &mut [u8],
) -> Result<usize, FrameError> {
    let mut raw = [0u8; MAX_RAW];
    raw[0] = ((header.kind as u8) << 4) | (header.seq % SEQ_MOD);
    raw[1] = header.ack % SEQ_MOD;
    let body_len = match body {
        Some(m) => postcard::to_slice(m, &mut raw[2..MAX_RAW - 2])
            .map_err(|_| FrameError::MessageTooLarge)?
            .len(),
        None => 0,
    };
    let n = 2 + body_len;
    let crc = CRC16.checksum(&raw[..n]);
    raw[n..n + 2].copy_from_slice(&crc.to_le_bytes());
    let n = n + 2;
    let end = out.len().saturating_sub(1);
    let k =
        cobs::try_encode(&raw[..n], &mut out[..end]).map_err(|_| FrameError::MessageTooLarge)?;
    out[k] = 0;
    Ok(k + 1)
}

/// Deserializes a frame's body as `M`; every byte must belong to the message.
pub fn decode_body<M: DeserializeOwned>(frame: &RawFrame) -> Result<M, FrameError> {
    match postcard::take_from_bytes::<M>(&frame.body) {
        Ok((m, [])) => Ok(m),
        _ => Err(FrameError::Body),
    }
}

/// Accumulates received bytes and yields frames at each 0x00 delimiter.
///
/// Never panics and never allocates; garbage between frames is reported once per delimiter and
/// skipped.
#[derive(Debug, Default)]
pub struct Decoder {
    buf: Vec<u8, MAX_FRAME>,
    overflow: bool,
}

impl Decoder {
    /// An empty decoder.
    pub fn new() -> Self {
        Self::default()
    }

    /// Feeds one byte; at a delimiter returns the frame (or why there was none).
    pub fn push(&mut self, byte: u8) -> Option<Result<RawFrame, FrameError>> {
        if byte != 0 {
            if self.buf.push(byte).is_err() {
                self.overflow = true;
            }
            return None;
        }
        if self.buf.is_empty() && !self.overflow {
            return None; // idle delimiters are allowed (resynchronisation)
        }
        let result = if self.overflow {
            Err(FrameError::Oversized)
        } else {
            parse(&mut self.buf)
        };
        self.buf.clear();
        self.overflow = false;
        Some(result)
    }
}

fn parse(buf: &mut [u8]) -> Result<RawFrame, FrameError> {
    let n = cobs::decode_in_place(buf).map_err(|_| FrameError::Cobs)?;
    let raw = buf.get(..n).ok_or(FrameError::Cobs)?;
    if raw.len() < 4 {
        return Err(FrameError::TooShort);
    }
    let (content, crc) = raw.split_at(raw.len() - 2);
    if CRC16.checksum(content).to_le_bytes() != [crc[0], crc[1]] {
        return Err(FrameError::Crc);
    }
    let kind = match content[0] >> 4 {
        0 => Kind::Data,
        1 => Kind::Ack,
        2 => Kind::Nak,
        3 => Kind::Reset,
        _ => return Err(FrameError::BadHeader),
    };
    if content[1] >= SEQ_MOD
        || (kind != Kind::Data && (content[0] & 0x0F != 0 || content.len() > 2))
    {
        return Err(FrameError::BadHeader);
    }
    let body = Vec::from_slice(&content[2..]).map_err(|_| FrameError::Oversized)?;
    Ok(RawFrame {
        header: Header {
            kind,
            seq: content[0] & 0x0F,
            ack: content[1],
        },
        body,
    })
}
