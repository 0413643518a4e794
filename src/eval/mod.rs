//! Evaluation: the AST run with OpenSCAD's semantics, to values, echo output and a node tree.

pub mod builtins;
pub mod color;
pub mod ops;
pub mod value;
