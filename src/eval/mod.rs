//! Evaluation: the AST run with OpenSCAD's semantics, to values, echo output and a node tree.

mod builtin_modules;
internal_mod!(builtins);
mod call;
internal_mod!(color);
mod compile;
mod compiled;
mod comprehension;
mod expr;
mod frame;
internal_mod!(interp);
mod iteration;
pub mod limits;
pub mod load;
internal_mod!(messages);
mod modules;
mod names;
pub mod node;
internal_mod!(ops);
mod report;
mod scope;
mod stdmap;
mod toplevel;
pub mod value;

#[cfg(feature = "internals")]
#[doc(hidden)]
pub use interp::evaluate_interpreted;
pub use interp::{Evaluated, Limits, Viewport, evaluate, evaluate_with};
pub use load::{LoadError, Program, Specials, append_defines};
