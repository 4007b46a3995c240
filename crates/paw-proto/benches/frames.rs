//! Encode + decode time per frame, for a typical move.
//!
//! `cargo bench -p paw-proto` (or `cargo xtask bench`).
#![allow(missing_docs)] // criterion_group! generates undocumented functions

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use paw_proto::frame::{decode_body, encode, Decoder, Header, Kind, MAX_FRAME};
use paw_proto::msg::{Command, LinearMove};

fn typical() -> Command {
    Command::Move(LinearMove::EXAMPLE)
}

fn benches(c: &mut Criterion) {
    let cmd = typical();
    let h = Header {
        kind: Kind::Data,
        seq: 5,
        ack: 2,
    };
    let mut out = [0u8; MAX_FRAME];
    let n = encode(h, Some(&cmd), &mut out).unwrap();
    let wire = out[..n].to_vec();
    c.bench_function("encode_move_frame", |b| {
        b.iter(|| encode(black_box(h), Some(black_box(&cmd)), &mut out).unwrap())
    });
    c.bench_function("decode_move_frame", |b| {
        b.iter(|| {
            let mut d = Decoder::new();
            let mut got = None;
            for &byte in black_box(&wire) {
                if let Some(Ok(f)) = d.push(byte) {
                    got = decode_body::<Command>(&f).ok();
                }
            }
            got
        })
    });
    c.bench_function("encode_decode_move_frame", |b| {
        b.iter(|| {
            let n = encode(h, Some(black_box(&cmd)), &mut out).unwrap();
            let mut d = Decoder::new();
            out[..n].iter().filter_map(|&byte| d.push(byte)).count()
        })
    });
}

criterion_group!(frames, benches);
criterion_main!(frames);
