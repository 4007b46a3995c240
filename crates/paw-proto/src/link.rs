//! The reliable link: a sans-IO state machine used by both ends.
//!
//! Go-back-N over [`crate::frame`]s: a sliding window of up to `W` unacknowledged data frames,
//! cumulative acks (piggybacked on data or in 6-byte ack frames), duplicates dropped and re-acked,
//! out-of-order frames dropped and answered with one nak (fast retransmit), and a retransmit
//! timeout with exponential backoff between bounds. Bytes in, bytes out; the caller passes time.

use heapless::Deque;
use serde::{de::DeserializeOwned, Serialize};

use crate::frame::{self, Decoder, FrameError, Header, Kind, RawFrame, MAX_FRAME, SEQ_MOD};

/// Retransmit-timer bounds, in milliseconds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct LinkConfig {
    /// First retransmit timeout, and the value it returns to after progress.
    pub rto_initial_ms: u32,
    /// The timeout doubles on each expiry up to this.
    pub rto_max_ms: u32,
    /// Whether a reset frame from the peer starts a new session here (the board's side), or is
    /// only the answer to this end's own reset and otherwise ignored (the host's side).
    pub answer_resets: bool,
    /// How long an acknowledgement may wait for a data frame to ride on, ms (0: an ack frame
    /// goes out at once). It goes out alone after this, or once 4 frames wait for it — well
    /// inside the peer's retransmit timeout and window.
    pub ack_delay_ms: u32,
}

impl Default for LinkConfig {
    fn default() -> Self {
        Self {
            rto_initial_ms: 25,
            rto_max_ms: 1000,
            answer_resets: true,
            ack_delay_ms: 0,
        }
    }
}

/// Counters of what happened on the link.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct LinkStats {
    /// Frames written (all kinds).
    pub frames_sent: u64,
    /// Data frames sent again after a timeout or a nak.
    pub retransmits: u64,
    /// Frames dropped for a CRC mismatch.
    pub crc_errors: u64,
    /// Frames dropped for other framing errors (COBS, size, header).
    pub frame_errors: u64,
    /// Frames whose CRC was right but whose body was not a known message.
    pub body_errors: u64,
    /// Duplicate data frames dropped.
    pub duplicates: u64,
    /// Out-of-order data frames dropped.
    pub out_of_order: u64,
    /// Naks received.
    pub naks_received: u64,
    /// Messages delivered to the application.
    pub delivered: u64,
}

/// Why a message could not be queued for sending.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LinkError {
    /// The window is full: wait for acks (call `handle_bytes` / `poll_transmit`) and retry.
    WindowFull,
}

impl core::fmt::Display for LinkError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str("link window full")
    }
}

impl core::error::Error for LinkError {}

#[derive(Debug, Clone)]
struct Slot<Tx> {
    seq: u8,
    msg: Tx,
    sent: bool,
}

/// One end of a reliable link sending `Tx` and receiving `Rx`, with a send window of `W`
/// frames (at most 8; one is kept for urgent messages) and an inbox of `R` messages.
#[derive(Debug)]
pub struct Link<Tx, Rx, const W: usize, const R: usize> {
    cfg: LinkConfig,
    window: Deque<Slot<Tx>, W>,
    next_seq: u8,
    rto: u32,
    deadline: Option<u64>,
    expected: u8,
    ack_due: bool,
    /// When the oldest frame not yet acknowledged arrived, and how many wait.
    ack_wait: Option<(u64, u8)>,
    nak_due: bool,
    nak_sent_for: Option<u8>,
    inbox: Deque<Rx, R>,
    decoder: Decoder,
    stats: LinkStats,
    last_error: Option<FrameError>,
    /// This end asked for a new session and waits for the peer's answer.
    resetting: bool,
    reset_deadline: u64,
    /// The peer asked for a new session: answer it.
    reset_reply_due: bool,
    /// A session reset happened since the application last looked.
    was_reset: bool,
}

/// Frames from `from` up to `to`, modulo the sequence space.
fn distance(from: u8, to: u8) -> u8 {
    to.wrapping_sub(from) % SEQ_MOD
}

impl<Tx: Serialize + Clone, Rx: DeserializeOwned, const W: usize, const R: usize>
    Link<Tx, Rx, W, R>
{
    const WINDOW_FITS: () = assert!(W >= 2 && W <= 8, "window must be 2..=8 frames");

    /// A fresh link: sequence numbers start at 0 on both ends.
    pub fn new(cfg: LinkConfig) -> Self {
        let () = Self::WINDOW_FITS;
        Self {
            cfg,
            window: Deque::new(),
            next_seq: 0,
            rto: cfg.rto_initial_ms,
            deadline: None,
            expected: 0,
            ack_due: false,
            ack_wait: None,
            nak_due: false,
            nak_sent_for: None,
            inbox: Deque::new(),
            decoder: Decoder::new(),
            stats: LinkStats::default(),
            last_error: None,
            resetting: false,
            reset_deadline: 0,
            reset_reply_due: false,
            was_reset: false,
        }
    }

    /// Clears every sequence number, window, inbox and pending ack (statistics are kept).
    fn clear(&mut self) {
        self.window.clear();
        self.inbox.clear();
        self.next_seq = 0;
        self.expected = 0;
        self.rto = self.cfg.rto_initial_ms;
        self.deadline = None;
        self.ack_due = false;
        self.ack_wait = None;
        self.nak_due = false;
        self.nak_sent_for = None;
    }

    /// Starts a new session (a host connecting to a board that may have talked to another
    /// host before): sends reset frames until the peer answers with one; nothing else is sent
    /// meanwhile. Everything queued before is dropped.
    pub fn begin_reset(&mut self, now_ms: u64) {
        self.clear();
        self.resetting = true;
        self.reset_deadline = now_ms;
    }

    /// Whether a reset this end started is still waiting for the peer.
    pub fn is_resetting(&self) -> bool {
        self.resetting
    }

    /// True once after the peer reset the session (the application starts over too).
    pub fn take_reset(&mut self) -> bool {
        core::mem::take(&mut self.was_reset)
    }

    /// Whether [`Link::send`] would accept a message now.
    pub fn can_send(&self) -> bool {
        !self.resetting && self.window.len() < W - 1
    }

    /// Whether an urgent message fits now (the window's last slot is kept for them).
    pub fn can_send_urgent(&self) -> bool {
        !self.resetting && self.window.len() < W
    }

    /// Queues a message; it is written by [`Link::poll_transmit`] and kept until acknowledged.
    pub fn send(&mut self, msg: Tx) -> Result<(), LinkError> {
        if !self.can_send() {
            return Err(LinkError::WindowFull);
        }
        self.push_slot(msg)
    }

    /// Queues an urgent message (emergency stop, feed hold): it may use the last window slot,
    /// so it goes out even when ordinary traffic has filled the window.
    pub fn send_urgent(&mut self, msg: Tx) -> Result<(), LinkError> {
        self.push_slot(msg)
    }

    fn push_slot(&mut self, msg: Tx) -> Result<(), LinkError> {
        let slot = Slot {
            seq: self.next_seq,
            msg,
            sent: false,
        };
        self.window
            .push_back(slot)
            .map_err(|_| LinkError::WindowFull)?;
        self.next_seq = (self.next_seq + 1) % SEQ_MOD;
        Ok(())
    }

    /// Feeds received bytes.
    pub fn handle_bytes(&mut self, bytes: &[u8], now_ms: u64) {
        for &b in bytes {
            match self.decoder.push(b) {
                None => {}
                Some(Ok(frame)) => self.handle_frame(&frame, now_ms),
                Some(Err(e)) => {
                    match e {
                        FrameError::Crc => self.stats.crc_errors += 1,
                        _ => self.stats.frame_errors += 1,
                    }
                    self.last_error = Some(e);
                    self.request_nak();
                }
            }
        }
    }

    fn request_nak(&mut self) {
        if self.nak_sent_for != Some(self.expected) {
            self.nak_due = true;
        }
    }

    fn handle_frame(&mut self, frame: &RawFrame, now_ms: u64) {
        let h = frame.header;
        if h.kind == Kind::Reset {
            if self.resetting {
                self.resetting = false; // the peer has started over: the session is open
            } else if self.cfg.answer_resets {
                self.clear();
                self.reset_reply_due = true;
                self.was_reset = true;
            }
            return;
        }
        if self.resetting {
            return; // frames of the old session
        }
        self.process_ack(h.ack, now_ms);
        match h.kind {
            Kind::Ack | Kind::Reset => {}
            Kind::Nak => {
                self.stats.naks_received += 1;
                self.rewind();
            }
            Kind::Data if h.seq == self.expected => {
                if self.inbox.is_full() {
                    return; // not acked: the peer retransmits once the application reads
                }
                match frame::decode_body::<Rx>(frame) {
                    Ok(m) => {
                        let _ = self.inbox.push_back(m);
                        self.stats.delivered += 1;
                    }
                    Err(e) => {
                        self.stats.body_errors += 1;
                        self.last_error = Some(e);
                    }
                }
                self.expected = (self.expected + 1) % SEQ_MOD;
                self.ack_due = true;
                self.ack_wait = Some(match self.ack_wait {
                    Some((t, n)) => (t, n.saturating_add(1)),
                    None => (now_ms, 1),
                });
                self.nak_sent_for = None;
            }
            Kind::Data => {
                let behind = distance(h.seq, self.expected);
                if behind >= 1 && usize::from(behind) <= W {
                    self.stats.duplicates += 1;
                    self.ack_due = true;
                } else {
                    self.stats.out_of_order += 1;
                    self.request_nak();
                }
            }
        }
    }

    fn process_ack(&mut self, ack: u8, now_ms: u64) {
        let mut progressed = false;
        while let Some(front) = self.window.front() {
            let d = distance(front.seq, ack);
            if d >= 1 && usize::from(d) <= self.window.len() {
                self.window.pop_front();
                progressed = true;
            } else {
                break;
            }
        }
        if progressed {
            self.rto = self.cfg.rto_initial_ms;
            self.deadline = (!self.window.is_empty()).then(|| now_ms + u64::from(self.rto));
        }
    }

    /// Marks every unacknowledged frame for sending again (go-back-N).
    fn rewind(&mut self) {
        for slot in self.window.iter_mut().filter(|s| s.sent) {
            slot.sent = false;
            self.stats.retransmits += 1;
        }
    }

    /// The next frame to write, if any, encoded into `out`; returns its length.
    pub fn poll_transmit(&mut self, now_ms: u64, out: &mut [u8; MAX_FRAME]) -> Option<usize> {
        if self.reset_reply_due {
            self.reset_reply_due = false;
            return self.control(Kind::Reset, 0, out);
        }
        if self.resetting {
            if now_ms >= self.reset_deadline {
                self.reset_deadline = now_ms + u64::from(self.cfg.rto_initial_ms);
                return self.control(Kind::Reset, 0, out);
            }
            return None;
        }
        if self.deadline.is_some_and(|d| now_ms >= d) {
            self.deadline = None;
            self.rto = self.rto.saturating_mul(2).min(self.cfg.rto_max_ms);
            self.rewind();
        }
        let ack = self.expected;
        if self.nak_due {
            self.nak_due = false;
            self.ack_due = false;
            self.nak_sent_for = Some(ack);
            return self.control(Kind::Nak, ack, out);
        }
        if let Some(slot) = self.window.iter_mut().find(|s| !s.sent) {
            let header = Header {
                kind: Kind::Data,
                seq: slot.seq,
                ack,
            };
            // Messages are bounded by the protocol's types; a failure here is a sender bug and
            // the frame is skipped rather than sent corrupt.
            let n = frame::encode(header, Some(&slot.msg), out).ok()?;
            slot.sent = true;
            self.ack_due = false;
            self.ack_wait = None;
            self.stats.frames_sent += 1;
            if self.deadline.is_none() {
                self.deadline = Some(now_ms + u64::from(self.rto));
            }
            return Some(n);
        }
        if self.ack_due {
            let waited = self.ack_wait.is_none_or(|(t, n)| {
                n >= 4 || now_ms >= t.saturating_add(u64::from(self.cfg.ack_delay_ms))
            });
            if waited {
                self.ack_due = false;
                self.ack_wait = None;
                return self.control(Kind::Ack, ack, out);
            }
        }
        None
    }

    fn control(&mut self, kind: Kind, ack: u8, out: &mut [u8; MAX_FRAME]) -> Option<usize> {
        let header = Header { kind, seq: 0, ack };
        let n = frame::encode::<()>(header, None, out).ok()?;
        self.stats.frames_sent += 1;
        Some(n)
    }

    /// The next delivered message, in order.
    pub fn recv(&mut self) -> Option<Rx> {
        self.inbox.pop_front()
    }

    /// Messages sent but not yet acknowledged.
    pub fn in_flight(&self) -> usize {
        self.window.len()
    }

    /// True when nothing is waiting to be sent or acknowledged.
    pub fn is_idle(&self) -> bool {
        self.window.is_empty()
            && !self.ack_due
            && !self.nak_due
            && !self.resetting
            && !self.reset_reply_due
    }

    /// When the retransmit timer fires next, if it is armed (ms).
    pub fn deadline(&self) -> Option<u64> {
        self.deadline
    }

    /// The link's counters.
    pub fn stats(&self) -> LinkStats {
        self.stats
    }

    /// The most recent framing or body error, cleared by reading it.
    pub fn take_error(&mut self) -> Option<FrameError> {
        self.last_error.take()
    }
}
