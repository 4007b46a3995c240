//! Grbl 1.1's numbered answers for paw's faults: `error:N` for a refused line, `ALARM:N` for
//! a machine that stopped (the numbers of Grbl's interface documentation).

use paw_proto::msg::HomeOutcome;

/// `error:1`: a line that does not start with a letter (or a character paw cannot read).
pub const EXPECTED_COMMAND_LETTER: u8 = 1;
/// `error:2`: a word without a (readable) number.
pub const BAD_NUMBER: u8 = 2;
/// `error:3`: a `$` command Grbl (or paw's door) does not know, or a read-only setting.
pub const INVALID_STATEMENT: u8 = 3;
/// `error:4`: a value that must be positive.
pub const NEGATIVE_VALUE: u8 = 4;
/// `error:5`: `$H` with no axis homing on a switch.
pub const HOMING_DISABLED: u8 = 5;
/// `error:8`: a `$` command that needs an idle machine.
pub const IDLE_ERROR: u8 = 8;
/// `error:9`: G-code while in alarm or jogging.
pub const SYSTEM_GC_LOCK: u8 = 9;
/// `error:11`: a line longer than the receive buffer.
pub const OVERFLOW: u8 = 11;
/// `error:15`: a jog outside the soft limits.
pub const TRAVEL_EXCEEDED: u8 = 15;
/// `error:16`: a `$J=` line that is not a jog.
pub const INVALID_JOG: u8 = 16;
/// `error:20`: an unsupported or unknown G-code command.
pub const UNSUPPORTED: u8 = 20;
/// `error:21`: two commands of one modal group on a line.
pub const MODAL_GROUP: u8 = 21;
/// `error:24`: two commands that both use the line's axis words.
pub const AXIS_COMMAND_CONFLICT: u8 = 24;
/// `error:26`: a command that needs axis words has none.
pub const NO_AXIS_WORDS: u8 = 26;
/// `error:28`: a command's P or L is missing.
pub const VALUE_WORD_MISSING: u8 = 28;
/// `error:29`: a coordinate system that does not exist.
pub const UNSUPPORTED_COORD_SYS: u8 = 29;
/// `error:30`: G53 with a motion other than G0 and G1.
pub const G53_INVALID_MOTION: u8 = 30;
/// `error:36`: a value word nothing on the line uses.
pub const UNUSED_WORDS: u8 = 36;
/// `error:37`: a tool length offset on an axis other than Z.
pub const G43_DYNAMIC_AXIS: u8 = 37;
/// `error:22`: a feed move without a feed rate.
pub const UNDEFINED_FEED: u8 = 22;
/// `error:25`: a word given twice.
pub const WORD_REPEATED: u8 = 25;
/// `error:31`: axis words with no command that uses them.
pub const AXIS_WORDS_UNUSED: u8 = 31;
/// `error:33`: a target the motion cannot reach (an arc to its own start, a probe to where the
/// machine stands).
pub const INVALID_TARGET: u8 = 33;
/// `error:34`: an arc radius that does not fit.
pub const ARC_RADIUS: u8 = 34;
/// `error:35`: an arc without offsets.
pub const ARC_OFFSETS: u8 = 35;

/// `ALARM:1`: a hard limit tripped.
pub const ALARM_HARD_LIMIT: u8 = 1;
/// `ALARM:2`: a target outside the soft limits.
pub const ALARM_SOFT_LIMIT: u8 = 2;
/// `ALARM:3`: reset while moving (paw keeps its position: it decelerates first).
pub const ALARM_ABORT_CYCLE: u8 = 3;
/// `ALARM:5`: a probing move ended without contact.
pub const ALARM_PROBE_FAIL: u8 = 5;
/// `ALARM:8`: homing could not clear the switch.
pub const ALARM_HOMING_PULLOFF: u8 = 8;
/// `ALARM:9`: homing did not find the switch.
pub const ALARM_HOMING_NOT_FOUND: u8 = 9;

/// Whether an interpreter message is a soft-limit violation.
pub fn is_soft_limit(msg: &str) -> bool {
    msg.contains("outside the soft limits")
}

/// The `error:N` for an interpreter message (paw's message goes with it as `[MSG:…]`).
pub fn for_message(msg: &str) -> u8 {
    let has = |s: &str| msg.contains(s);
    if has("has no number") {
        BAD_NUMBER
    } else if has("unexpected character") || has("never closed") || has("checksum") {
        EXPECTED_COMMAND_LETTER
    } else if has("one modal group") {
        MODAL_GROUP
    } else if has("both use the line's axis words") {
        AXIS_COMMAND_CONFLICT
    } else if has("G53 needs G0 or G1") {
        G53_INVALID_MOTION
    } else if has("nothing on this line uses it") || has("not both: give its centre") {
        UNUSED_WORDS
    } else if has("not a coordinate system") {
        UNSUPPORTED_COORD_SYS
    } else if has("G43.1 takes Z only") {
        G43_DYNAMIC_AXIS
    } else if has("G43.1 needs Z") || has("needs axis words") {
        NO_AXIS_WORDS
    } else if has("G10 needs") || has("G4 needs") {
        VALUE_WORD_MISSING
    } else if has("takes no axis words") || has("with G80") {
        AXIS_WORDS_UNUSED
    } else if has("given twice") {
        WORD_REPEATED
    } else if has("without a feed rate") || has("needs a feed rate") {
        UNDEFINED_FEED
    } else if has("must be greater than zero") || has("must not be negative") {
        NEGATIVE_VALUE
    } else if has("without a motion mode") {
        AXIS_WORDS_UNUSED
    } else if has("needs I/J/K offsets") {
        ARC_OFFSETS
    } else if has("arc radius") {
        ARC_RADIUS
    } else if has("end point different") || has("where the machine already stands") {
        INVALID_TARGET
    } else {
        UNSUPPORTED
    }
}

/// The `ALARM:N` for a failed homing cycle.
pub fn for_homing(outcome: HomeOutcome) -> u8 {
    match outcome {
        HomeOutcome::Stuck => ALARM_HOMING_PULLOFF,
        _ => ALARM_HOMING_NOT_FOUND,
    }
}
