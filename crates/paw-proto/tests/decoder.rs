//! Arbitrary bytes never panic the decoder and never deliver a frame that was not sent.

use paw_proto::frame::{self, Decoder, Header, Kind, MAX_FRAME};
use paw_proto::msg::{Command, LinearMove};
use proptest::prelude::*;
use proptest::test_runner::RngSeed;

fn frame_of(i: u8) -> (Command, Vec<u8>) {
    let cmd = Command::Move(LinearMove {
        target: [i32::from(i) * 1000, -i32::from(i), 7, 0],
        feed: 1000 + u32::from(i),
        ramp: i,
        entry: 0,
        exit: 0,
    });
    let mut out = [0u8; MAX_FRAME];
    let h = Header {
        kind: Kind::Data,
        seq: i % 16,
        ack: 0,
    };
    let n = frame::encode(h, Some(&cmd), &mut out).unwrap();
    (cmd, out[..n].to_vec())
}

proptest! {
    // A fixed seed keeps the run reproducible: with a 16-bit CRC, pure random garbage passes
    // the check with probability 2⁻¹⁶ per candidate frame, and a test must not flake on that.
    #![proptest_config(ProptestConfig {
        cases: 512,
        rng_seed: RngSeed::Fixed(0x5eed),
        failure_persistence: None,
        ..ProptestConfig::default()
    })]

    #[test]
    fn arbitrary_bytes_never_panic_the_decoder(bytes in prop::collection::vec(any::<u8>(), 0..512)) {
        let mut d = Decoder::new();
        for b in bytes {
            if let Some(Ok(f)) = d.push(b) {
                let _ = frame::decode_body::<Command>(&f);
            }
        }
    }

    #[test]
    fn frames_mixed_with_garbage_and_corruption_deliver_only_frames_that_were_sent(
        pieces in prop::collection::vec((any::<u8>(), prop::collection::vec(any::<u8>(), 0..40), any::<Option<(u8, u8)>>()), 1..30)
    ) {
        let mut stream = Vec::new();
        let mut sent = Vec::new();
        for (i, garbage, corrupt) in &pieces {
            let (cmd, mut bytes) = frame_of(*i);
            if let Some((pos, bit)) = corrupt {
                let k = usize::from(*pos) % bytes.len();
                bytes[k] ^= 1 << (bit % 8);
            } else {
                sent.push(cmd);
            }
            stream.extend(bytes);
            stream.extend(garbage);
        }
        let mut d = Decoder::new();
        let mut delivered = Vec::new();
        for b in stream {
            if let Some(Ok(f)) = d.push(b) {
                if let Ok(c) = frame::decode_body::<Command>(&f) {
                    delivered.push(c);
                }
            }
        }
        // What is delivered is a subsequence of what was sent intact: garbage may swallow a
        // frame (the link retransmits it), but nothing is invented, altered or reordered.
        let mut rest = sent.iter();
        for c in &delivered {
            prop_assert!(rest.any(|s| s == c), "delivered a frame not sent (or out of order): {c:?}");
        }
    }
}
