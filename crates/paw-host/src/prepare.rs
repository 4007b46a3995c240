//! The checks a job passes before the machine moves: the board's own rules on every line, a
//! board that is latched (e-stop, alarm), and a pause that nothing could end. Each says what
//! is wrong; the CLI adds the file name and the command that clears it.

use paw_gcode::{Job, MachineConfig, Step};
use paw_proto::msg::MachineState;
use paw_sim::SIM_DRIVERS;

use crate::{validate, SessionError};

/// Checks every command of `job` against the board's rules at `tick_hz` with the machine's
/// drivers (the simulated board's where the config names none): `Err(Refused { line, code })`
/// names the first line the board would refuse.
pub fn board_rules(job: &Job, tick_hz: u32, cfg: &MachineConfig) -> Result<(), SessionError> {
    validate(job, tick_hz, drivers(cfg))
}

/// The machine's drivers: the config's, or the simulated board's where it names none.
pub fn drivers(cfg: &MachineConfig) -> [paw_hal::Driver; paw_hal::AXES] {
    core::array::from_fn(|k| cfg.axes[k].driver.unwrap_or(SIM_DRIVERS[k]))
}

/// Why a board in `state` takes no job until it is unlocked; `None` when it may.
pub fn latched(state: MachineState) -> Option<&'static str> {
    match state {
        MachineState::EStop => Some("is in emergency stop"),
        MachineState::Alarm => Some("stands in alarm (a hard limit tripped, or homing failed)"),
        _ => None,
    }
}

/// The line of `job`'s first pause (`M0`, or `M1` when `optional_stop`) — what needs a
/// `resume` from the operator; `None` when it has none.
pub fn first_pause(job: &Job, optional_stop: bool) -> Option<usize> {
    job.steps
        .iter()
        .zip(&job.lines)
        .find(|(s, _)| match s {
            Step::Pause { optional } => !optional || optional_stop,
            _ => false,
        })
        .map(|(_, &line)| line)
}

#[cfg(test)]
mod tests {
    use super::*;
    use paw_gcode::{job, parse_program};

    fn built(text: &str) -> Job {
        let cfg = MachineConfig::default();
        job::build(
            &parse_program("t.gcode", text, &cfg),
            &cfg,
            paw_sim::SIM_TICK_HZ,
        )
    }

    #[test]
    fn the_first_pause_is_found_and_an_optional_stop_only_when_it_counts() {
        let j = built("G1 X1 F600\nM1\nG1 X2\nM0\n");
        assert_eq!(first_pause(&j, false), Some(4));
        assert_eq!(first_pause(&j, true), Some(2));
        assert_eq!(first_pause(&built("G1 X1 F600\n"), true), None);
    }

    #[test]
    fn only_an_estop_or_an_alarm_latches_the_board() {
        assert!(latched(MachineState::EStop).is_some());
        assert!(latched(MachineState::Alarm).is_some());
        for s in [
            MachineState::Idle,
            MachineState::Running,
            MachineState::Hold,
        ] {
            assert_eq!(latched(s), None);
        }
    }

    #[test]
    fn a_line_the_board_would_refuse_is_named_before_anything_is_sent() {
        let cfg = MachineConfig::default();
        assert!(board_rules(&built("G1 X10 F600\n"), paw_sim::SIM_TICK_HZ, &cfg).is_ok());
        // 1/256 on the simulated board's A4988s (1/16 at most): the interpreter passes it.
        let j = built("G1 X1 F600\nM350 Z256\n");
        match board_rules(&j, paw_sim::SIM_TICK_HZ, &cfg) {
            Err(SessionError::Refused { line, code }) => {
                assert_eq!(
                    (line, code),
                    (2, paw_proto::msg::ErrorCode::UnsupportedMicrostep)
                )
            }
            other => panic!("{other:?}"),
        }
    }
}
