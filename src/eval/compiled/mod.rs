//! Running compiled code (translated by `eval::compile`): the entries from the interpreter,
//! compiled expressions and calls (`run`, `calls`), comprehensions (`comprehension`), module
//! loops and user module bodies (`modules`).
//!
//! A compiled run is all or nothing: wherever the interpreter would print something or treat
//! a case specially, the run *bails* (`run::Bail`) before anything is visible, and the
//! interpreter evaluates the same construct from its start. Compiled code never calls the
//! interpreter, except for the built-in modules' own argument handling
//! (`Interp::builtin_module_checked`), whose messages are taken back on a bail.

mod calls;
mod comprehension;
mod modules;
mod run;
