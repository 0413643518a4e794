//! Evaluation: the AST run with OpenSCAD's semantics, to values, echo output and a node tree.

mod builtin_modules;
pub mod builtins;
mod call;
pub mod color;
mod compile;
mod compiled;
mod comprehension;
mod expr;
mod frame;
pub mod interp;
mod iteration;
pub mod limits;
pub mod load;
pub mod messages;
mod modules;
mod names;
pub mod node;
pub mod ops;
mod report;
mod scope;
mod stdmap;
mod toplevel;
pub mod value;

pub use interp::{Evaluated, Limits, Viewport, evaluate, evaluate_interpreted, evaluate_with};
pub use load::{LoadError, Program, Specials, append_defines};
