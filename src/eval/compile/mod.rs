//! Compiled code: user functions, list comprehensions, module `for` loops and user module
//! bodies translated, at their first use, into trees whose local names (parameters, `let`
//! bindings, loop variables) are slots of one array per call, so that they run without
//! frames, name searches or a stack of scopes. This module translates (`tree` holds the
//! translated forms, `functions` translates expressions, functions and comprehensions,
//! `modules` module loops and user module bodies); `eval::compiled` runs them.
//!
//! Only code without side effects is compiled: expressions, `let`, `assert` (a failing one
//! bails), list comprehensions (not the C-style `for`), calls of user functions by name and of
//! the pure built-in functions. `echo`, function literals, `$` names bound by the function, and
//! the built-ins with state (`rands`, `parent_module`, `dxf_*`) keep a function interpreted.
//!
//! A compiled run is all or nothing. Whenever it meets something the interpreter would report
//! or treat specially (any warning, an unknown name, a function value called, a limit within
//! reach, a used library not loaded yet), it gives up (*bails*) before anything is visible:
//! it has printed nothing and changed nothing but the step count, which is restored. The
//! interpreter then evaluates the same call from its start, so results, messages and their
//! order are the interpreter's exactly. A function whose compiled run bailed is not run
//! compiled again, which bounds the work wasted on bailing to one run per function.
//!
//! The interpreter enters compiled code when it calls a user function whose frame it has bound
//! (see `Interp::run_tail`): argument evaluation, with its warnings and order, stays the
//! interpreter's; only the body runs compiled.

mod functions;
mod modules;
mod tree;

pub(crate) use functions::{compile, compile_expr};
pub(crate) use modules::{compile_loop, compile_module};
pub(crate) use tree::*;
