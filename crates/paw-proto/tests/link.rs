//! The link under faults: nothing lost, nothing duplicated, order kept, both ways.

use paw_proto::frame::MAX_FRAME;
use paw_proto::link::{Link, LinkConfig};
use paw_proto::transport::{memory_pair, Faulty, MemoryEnd, Transport};

type End = Link<u32, u32, 8, 16>;

/// Pumps both ends in virtual time (1 ms per round) until every message is through.
/// Returns (rounds, link stats a, link stats b).
fn run(n: u32, rate: f64, seed: u64) -> (u64, End, End) {
    let (ea, eb) = memory_pair();
    // Faults on one end corrupt both directions (its writes and its reads): `rate` each way.
    let mut ta = Faulty::new(ea, rate, seed);
    let mut tb = Faulty::new(eb, 0.0, 0);
    let mut a = End::new(LinkConfig::default());
    let mut b = End::new(LinkConfig::default());
    let (mut next_a, mut next_b) = (0u32, 0u32);
    let (mut got_a, mut got_b) = (Vec::new(), Vec::new());
    let mut now = 0u64;
    while got_a.len() < n as usize || got_b.len() < n as usize || !a.is_idle() || !b.is_idle() {
        now += 1;
        assert!(
            now < 10_000_000,
            "link stalled: a got {}, b got {}",
            got_a.len(),
            got_b.len()
        );
        while next_a < n && a.send(next_a).is_ok() {
            next_a += 1;
        }
        while next_b < n && b.send(next_b).is_ok() {
            next_b += 1;
        }
        pump(&mut a, &mut ta, now);
        pump(&mut b, &mut tb, now);
        while let Some(m) = a.recv() {
            got_a.push(m);
        }
        while let Some(m) = b.recv() {
            got_b.push(m);
        }
    }
    let expected: Vec<u32> = (0..n).collect();
    assert_eq!(got_a, expected, "a's inbox");
    assert_eq!(got_b, expected, "b's inbox");
    (now, a, b)
}

/// Lets `link` write everything it has through its end `io`, then read what the peer wrote.
fn pump(link: &mut End, io: &mut Faulty<MemoryEnd>, now: u64) {
    let mut frame = [0u8; MAX_FRAME];
    while let Some(len) = link.poll_transmit(now, &mut frame) {
        io.write_all(&frame[..len]).unwrap();
    }
    let mut buf = [0u8; 256];
    loop {
        let k = io.read_available(&mut buf).unwrap();
        if k == 0 {
            break;
        }
        link.handle_bytes(&buf[..k], now);
    }
}

#[test]
fn ten_thousand_messages_each_way_arrive_exactly_once_in_order_on_a_clean_link() {
    let (rounds, a, b) = run(10_000, 0.0, 1);
    assert_eq!(a.stats().retransmits + b.stats().retransmits, 0);
    assert_eq!(a.stats().delivered, 10_000);
    assert!(rounds < 10_000, "{rounds}");
}

#[test]
fn ten_thousand_messages_each_way_survive_one_percent_flips_drops_and_duplicates() {
    for seed in [7, 8, 9] {
        let (rounds, a, b) = run(10_000, 0.01, seed);
        let (sa, sb) = (a.stats(), b.stats());
        println!(
            "seed {seed}: {rounds} virtual ms, retransmits {} + {}, crc errors {} + {}, frame errors {} + {}",
            sa.retransmits, sb.retransmits, sa.crc_errors, sb.crc_errors, sa.frame_errors, sb.frame_errors
        );
        assert!(sa.crc_errors + sa.frame_errors > 0, "faults were injected");
        assert_eq!(sa.body_errors + sb.body_errors, 0);
    }
}

#[test]
fn a_full_window_refuses_ordinary_messages_but_takes_an_urgent_one() {
    let mut a = End::new(LinkConfig::default());
    for i in 0..7 {
        a.send(i).unwrap();
    }
    assert!(a.send(99).is_err());
    a.send_urgent(1000).unwrap();
    assert!(a.send_urgent(1001).is_err());
    assert_eq!(a.in_flight(), 8);
}

#[test]
fn an_unanswered_frame_is_retransmitted_with_a_doubling_timeout_up_to_the_bound() {
    let cfg = LinkConfig {
        rto_initial_ms: 10,
        rto_max_ms: 40,
        ..LinkConfig::default()
    };
    let mut a = End::new(cfg);
    a.send(1).unwrap();
    let mut buf = [0u8; MAX_FRAME];
    let mut sent_at = Vec::new();
    for now in 0..200 {
        while a.poll_transmit(now, &mut buf).is_some() {
            sent_at.push(now);
        }
    }
    // Sent at 0, then after 10, 20, 40, 40, 40 ... ms of silence.
    assert_eq!(&sent_at[..5], &[0, 10, 30, 70, 110]);
    assert_eq!(a.stats().retransmits, sent_at.len() as u64 - 1);
}

#[test]
fn a_duplicate_frame_is_dropped_and_re_acked() {
    let mut a = End::new(LinkConfig::default());
    let mut b = End::new(LinkConfig::default());
    a.send(42).unwrap();
    let mut buf = [0u8; MAX_FRAME];
    let n = a.poll_transmit(0, &mut buf).unwrap();
    b.handle_bytes(&buf[..n], 0);
    b.handle_bytes(&buf[..n], 0);
    assert_eq!(b.recv(), Some(42));
    assert_eq!(b.recv(), None);
    assert_eq!(b.stats().duplicates, 1);
    let mut ack = [0u8; MAX_FRAME];
    let k = b.poll_transmit(0, &mut ack).unwrap();
    a.handle_bytes(&ack[..k], 1);
    assert!(a.is_idle());
}

#[test]
fn a_new_session_after_a_reset_starts_from_sequence_zero_on_both_ends() {
    let (ea, eb) = memory_pair();
    let (mut ta, mut tb) = (Faulty::new(ea, 0.0, 0), Faulty::new(eb, 0.0, 0));
    let mut host = End::new(LinkConfig::default());
    let mut board = End::new(LinkConfig::default());
    // An old session leaves the board expecting sequence 5.
    for i in 0..5 {
        host.send(i).unwrap();
        for now in 0..3 {
            pump(&mut host, &mut ta, now);
            pump(&mut board, &mut tb, now);
        }
    }
    while board.recv().is_some() {}
    // A new host: without a reset its frame 0 would be taken for an old duplicate.
    let mut host = End::new(LinkConfig::default());
    host.begin_reset(10);
    assert!(!host.can_send());
    for now in 10..20 {
        pump(&mut host, &mut ta, now);
        pump(&mut board, &mut tb, now);
    }
    assert!(!host.is_resetting() && board.take_reset());
    host.send(77).unwrap();
    for now in 20..30 {
        pump(&mut host, &mut ta, now);
        pump(&mut board, &mut tb, now);
    }
    assert_eq!(board.recv(), Some(77));
    assert!(host.is_idle());
}
