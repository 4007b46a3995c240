//! What paw-host's tests share: the simulated board behind an in-memory link ([`sim`]) and a
//! scripted operator on its clock ([`script`]).
#![allow(dead_code)] // each test file uses its own part

pub mod script;
mod sim;
pub use sim::*;
