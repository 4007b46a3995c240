//! Arbitrary bytes into the frame decoder and a link: must never panic.
#![no_main]

use libfuzzer_sys::fuzz_target;
use paw_proto::frame::{decode_body, Decoder, MAX_FRAME};
use paw_proto::link::{Link, LinkConfig};
use paw_proto::msg::{Command, Reply};

fuzz_target!(|data: &[u8]| {
    let mut d = Decoder::new();
    for &b in data {
        if let Some(Ok(f)) = d.push(b) {
            let _ = decode_body::<Command>(&f);
        }
    }
    let mut link: Link<Reply, Command, 8, 16> = Link::new(LinkConfig::default());
    link.handle_bytes(data, 0);
    let mut out = [0u8; MAX_FRAME];
    while link.poll_transmit(1_000, &mut out).is_some() {}
    while link.recv().is_some() {}
});
