//! The machine's hardware (`paw_hal::Driver`, `Tool`, as the configuration and the dialect
//! name them) in the wire's own names (`paw_proto::msg`): paw-proto knows no hardware crate,
//! so the host converts at its edge, as the board does the other way (`paw_device::wire`).

use paw_hal::{Driver, Tool};
use paw_proto::msg;

/// The wire's name for a driver.
pub fn driver(d: Driver) -> msg::Driver {
    match d {
        Driver::A4988 => msg::Driver::A4988,
        Driver::Drv8825 => msg::Driver::Drv8825,
        Driver::Tmc2209Standalone => msg::Driver::Tmc2209Standalone,
        Driver::Fixed => msg::Driver::Fixed,
    }
}

/// The wire's name for an output.
pub fn tool(t: Tool) -> msg::Tool {
    match t {
        Tool::Spindle => msg::Tool::Spindle,
        Tool::CoolantMist => msg::Tool::CoolantMist,
        Tool::CoolantFlood => msg::Tool::CoolantFlood,
        Tool::Fan => msg::Tool::Fan,
        Tool::Servo(n) => msg::Tool::Servo(n),
    }
}
