//! # paw-proto — the wire between the host and every board
//!
//! `#![no_std]` (the `std` feature adds [`transport`]). The single definition of every message,
//! every limit and the version:
//!
//! - [`msg`]: host → device [`Command`]s and device → host [`Reply`]s (serde, postcard).
//! - [`frame`]: link header + postcard body + CRC-16, COBS-encoded, 0x00-delimited,
//!   at most [`frame::MAX_FRAME`] bytes.
//! - [`link`]: the reliable sans-IO link (window, acks, naks, retransmit with backoff).
//! - [`flow`]: host-side flow control from the device's advertised free slots.
//!
//! The byte-level format, with exact examples, is in `docs/protocol.md`.
#![cfg_attr(not(feature = "std"), no_std)]
#![deny(missing_docs)]

pub mod flow;
pub mod frame;
pub mod link;
pub mod msg;
#[cfg(feature = "std")]
pub mod transport;
#[cfg(feature = "std")]
pub mod units;

/// The byte-exact examples of docs/protocol.md, run as doc tests.
#[cfg(doctest)]
#[doc = include_str!("../../../docs/protocol.md")]
pub struct ProtocolDoc;

pub use flow::FlowControl;
pub use frame::{Decoder, FrameError};
pub use link::{Link, LinkConfig, LinkError, LinkStats};
pub use msg::{Command, Reply};

/// The protocol version; a host and a device must have the same one.
pub const PROTOCOL_VERSION: u16 = 2;

/// What the message types do not say: the protocol's name and version, and the frame around
/// each message. Hashed with the types' schemas into [`SCHEMA_FINGERPRINT`].
pub const FRAMING: &str = "paw-proto 2: frame [kind<<4|seq][ack], kinds data ack nak reset; \
postcard message; crc16-ibm-sdlc; cobs, 0x00 delimited";

/// The schemas' fingerprint, exchanged in the hello so a host never misreads a device: derived
/// from the message types themselves (postcard-schema's hash of [`msg::Command`]'s and
/// [`msg::Reply`]'s schemas — every type, field and variant in order — under [`FRAMING`]),
/// so no change to a message can leave it stale. Computed at compile time, on the board too.
pub const SCHEMA_FINGERPRINT: u32 = fold(
    postcard_schema::key::Key::for_path::<msg::Command>(FRAMING).to_bytes(),
    postcard_schema::key::Key::for_path::<msg::Reply>(FRAMING).to_bytes(),
);

/// Two 64-bit keys folded into 32 bits (exclusive or of their four 32-bit halves).
const fn fold(a: [u8; 8], b: [u8; 8]) -> u32 {
    let mut x = [0u8; 4];
    let mut i = 0;
    while i < 8 {
        x[i % 4] ^= a[i] ^ b[i];
        i += 1;
    }
    u32::from_le_bytes(x)
}

/// Why a hello was refused.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum HandshakeError {
    /// The peer speaks another protocol version.
    Version {
        /// Ours.
        ours: u16,
        /// Theirs.
        theirs: u16,
    },
    /// Same version, different message layouts.
    Schema {
        /// Ours.
        ours: u32,
        /// Theirs.
        theirs: u32,
    },
}

impl core::fmt::Display for HandshakeError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Self::Version { ours, theirs } => write!(
                f,
                "protocol version mismatch: this side speaks {ours}, the peer {theirs}"
            ),
            Self::Schema { ours, theirs } => write!(
                f,
                "schema mismatch: fingerprint {ours:#010x} here, {theirs:#010x} on the peer"
            ),
        }
    }
}

impl core::error::Error for HandshakeError {}

/// Checks a peer's hello against ours.
pub fn check_handshake(protocol: u16, schema: u32) -> Result<(), HandshakeError> {
    if protocol != PROTOCOL_VERSION {
        Err(HandshakeError::Version {
            ours: PROTOCOL_VERSION,
            theirs: protocol,
        })
    } else if schema != SCHEMA_FINGERPRINT {
        Err(HandshakeError::Schema {
            ours: SCHEMA_FINGERPRINT,
            theirs: schema,
        })
    } else {
        Ok(())
    }
}
