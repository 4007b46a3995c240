//! The wire's names for hardware (`paw_proto::msg::Driver`, `Tool`) read as the board's own
//! (`paw_hal`): paw-proto knows no hardware crate, so the board converts at its edge.

use paw_hal::{Driver, Tool};
use paw_proto::msg;

// The wire addresses as many DC joints as the board has.
const _: () = assert!(msg::JOINTS == paw_hal::JOINTS);

/// The board's driver for the wire's (the same four in the same order: a table lookup).
pub fn driver(d: msg::Driver) -> Driver {
    const BOARD: [Driver; 4] = [
        Driver::A4988,
        Driver::Drv8825,
        Driver::Tmc2209Standalone,
        Driver::Fixed,
    ];
    BOARD[d as usize]
}

/// The board's output for the wire's.
pub fn tool(t: msg::Tool) -> Tool {
    match t {
        msg::Tool::Spindle => Tool::Spindle,
        msg::Tool::CoolantMist => Tool::CoolantMist,
        msg::Tool::CoolantFlood => Tool::CoolantFlood,
        msg::Tool::Fan => Tool::Fan,
        msg::Tool::Servo(n) => Tool::Servo(n),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_driver_and_tool_reads_as_itself_and_travels_in_the_same_bytes() {
        let drivers = [
            msg::Driver::A4988,
            msg::Driver::Drv8825,
            msg::Driver::Tmc2209Standalone,
            msg::Driver::Fixed,
        ];
        for d in drivers {
            let (wire, board) = (postcard::to_allocvec(&d), postcard::to_allocvec(&driver(d)));
            assert_eq!(wire.unwrap(), board.unwrap(), "{d:?}");
            assert_eq!(through_the_wire(driver(d)), d);
        }
        let tools = [
            msg::Tool::Spindle,
            msg::Tool::CoolantMist,
            msg::Tool::CoolantFlood,
            msg::Tool::Fan,
            msg::Tool::Servo(3),
        ];
        for t in tools {
            let (wire, board) = (postcard::to_allocvec(&t), postcard::to_allocvec(&tool(t)));
            assert_eq!(wire.unwrap(), board.unwrap(), "{t:?}");
        }
    }

    /// The wire's name of a board driver, by its position in the enum (what postcard sends).
    fn through_the_wire(d: Driver) -> msg::Driver {
        let bytes = postcard::to_allocvec(&d).unwrap();
        postcard::from_bytes(&bytes).unwrap()
    }
}
