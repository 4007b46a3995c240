//! Host-side flow control: never send more queue-using commands than the device has room for.

use heapless::Deque;

/// Tracks the device's free move-queue slots from its `Accepted` replies.
///
/// A reply `Accepted { command, free_slots }` describes the queue after command `command`;
/// queue-using commands the host sent after it are still in flight and take slots from that
/// figure. `N` bounds the commands in flight (the link window is far smaller).
#[derive(Debug, Clone, Default)]
pub struct FlowControl<const N: usize> {
    free: u16,
    outstanding: Deque<u32, N>,
}

impl<const N: usize> FlowControl<N> {
    /// No slots known yet (until the first reply, nothing may be sent).
    pub fn new() -> Self {
        Self::default()
    }

    /// Records an advertisement: `free_slots` free after command index `command`.
    pub fn on_accepted(&mut self, command: u32, free_slots: u16) {
        while self.outstanding.front().is_some_and(|&c| c <= command) {
            self.outstanding.pop_front();
        }
        self.free = free_slots;
    }

    /// Slots the host may still fill.
    pub fn available(&self) -> u16 {
        let in_flight = u16::try_from(self.outstanding.len()).unwrap_or(u16::MAX);
        self.free.saturating_sub(in_flight)
    }

    /// Whether one more queue-using command may be sent.
    pub fn can_send(&self) -> bool {
        self.can_send_n(1)
    }

    /// Whether a command taking `slots` queue slots may be sent.
    pub fn can_send_n(&self, slots: u16) -> bool {
        self.available() >= slots
            && self.outstanding.len() + usize::from(slots) <= self.outstanding.capacity()
    }

    /// Records that queue-using command `command` was sent; false (and nothing recorded) if
    /// it was not allowed.
    pub fn on_sent(&mut self, command: u32) -> bool {
        self.on_sent_n(command, 1)
    }

    /// Records that a command taking `slots` slots, numbered `first`, `first + 1`, … (one index
    /// per slot, as a batch of moves is), was sent; false (and nothing recorded) if it was not
    /// allowed.
    pub fn on_sent_n(&mut self, first: u32, slots: u16) -> bool {
        if !self.can_send_n(slots) {
            return false;
        }
        for i in 0..u32::from(slots) {
            let _ = self.outstanding.push_back(first.wrapping_add(i));
        }
        true
    }
}
