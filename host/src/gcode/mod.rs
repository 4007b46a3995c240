//! paw's G-code dialect (docs/gcode.md): [`lex`] splits lines into words, [`interp`] runs the
//! modal machine and turns a program into [`Op`]s in machine millimetres, arcs linearised.

pub mod arc;
pub mod interp;
pub mod lex;

pub use interp::{parse_program, Move, Op, Program, Warning};
pub use lex::{GcodeError, Word};
