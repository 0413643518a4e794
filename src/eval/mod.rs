//! Evaluation: the AST run with OpenSCAD's semantics, to values, echo output and a node tree.

pub mod builtins;
pub mod color;
mod compiled;
pub mod interp;
pub mod load;
pub mod messages;
mod modules;
mod names;
pub mod node;
pub mod ops;
mod stdmap;
pub mod value;

pub use interp::{Evaluated, Limits, Viewport, evaluate, evaluate_interpreted, evaluate_with};
pub use load::{LoadError, Program, Specials, append_defines};
