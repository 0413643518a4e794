//! Module instantiation: user modules, `children()`, the statements (`echo`, `assert`, `let`,
//! the loops) and the built-in primitives, transforms and operations, each with OpenSCAD
//! 2021.01's argument handling. Which built-in a name is comes from the table in
//! `eval::builtin_modules`.
//!
//! - `instance`: modifiers, `if`, a call's dispatch, built-ins' child blocks, the `for` module;
//! - `user`: user module calls and `children()`;
//! - `builtin`: a built-in's argument warnings and its node, by the table's row;
//! - `primitives`, `transforms`, `operations`: each built-in's node;
//! - `args`: reading built-ins' arguments.

mod args;
mod builtin;
mod instance;
mod operations;
mod primitives;
mod transforms;
mod user;
