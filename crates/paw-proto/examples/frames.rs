//! Prints example frames byte by byte (the figures in docs/protocol.md).
use paw_proto::frame::{encode, Header, Kind, MAX_FRAME};
use paw_proto::msg::{Command, LinearMove};
use paw_proto::{PROTOCOL_VERSION, SCHEMA_FINGERPRINT};

fn show<M: serde::Serialize>(name: &str, h: Header, m: Option<&M>) {
    let mut out = [0u8; MAX_FRAME];
    let n = encode(h, m, &mut out).unwrap();
    println!("{name} ({n} bytes): {:02x?}", &out[..n]);
}

fn main() {
    let mv = Command::Move(LinearMove::EXAMPLE);
    show(
        "move",
        Header {
            kind: Kind::Data,
            seq: 5,
            ack: 2,
        },
        Some(&mv),
    );
    show(
        "hello",
        Header {
            kind: Kind::Data,
            seq: 0,
            ack: 0,
        },
        Some(&Command::Hello {
            protocol: PROTOCOL_VERSION,
            schema: SCHEMA_FINGERPRINT,
        }),
    );
    show::<()>(
        "ack",
        Header {
            kind: Kind::Ack,
            seq: 0,
            ack: 6,
        },
        None,
    );
    show::<()>(
        "nak",
        Header {
            kind: Kind::Nak,
            seq: 0,
            ack: 3,
        },
        None,
    );
    show(
        "estop",
        Header {
            kind: Kind::Data,
            seq: 9,
            ack: 4,
        },
        Some(&Command::EmergencyStop),
    );
    println!("fingerprint {SCHEMA_FINGERPRINT:#010x}");
    let mut raw = [0u8; 64];
    println!(
        "move body: {:02x?}",
        postcard::to_slice(&mv, &mut raw).unwrap()
    );
}
