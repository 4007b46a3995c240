//! Flow control: the host never sends more queue commands than the device has room for.

use paw_proto::FlowControl;

#[test]
fn nothing_may_be_sent_before_the_device_advertises_its_slots() {
    let f = FlowControl::<32>::new();
    assert!(!f.can_send());
}

#[test]
fn commands_sent_after_an_advertisement_use_up_its_slots() {
    let mut f = FlowControl::<32>::new();
    f.on_accepted(0, 3);
    assert!(f.on_sent(1) && f.on_sent(2) && f.on_sent(3));
    assert!(
        !f.on_sent(4),
        "a fourth move would overflow the device queue"
    );
    // The device took command 2 and now has 2 free: command 3 is still in flight, so 1 remains.
    f.on_accepted(2, 2);
    assert_eq!(f.available(), 1);
    assert!(f.on_sent(4));
    assert!(!f.can_send());
}

#[test]
fn a_stale_advertisement_never_grants_more_than_the_queue_holds() {
    let mut f = FlowControl::<4>::new();
    f.on_accepted(0, 100);
    for c in 1..=4 {
        assert!(f.on_sent(c));
    }
    // Tracking capacity bounds the commands in flight even when the device claims more room.
    assert!(!f.on_sent(5));
}
