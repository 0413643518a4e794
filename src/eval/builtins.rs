//! OpenSCAD 2021.01's built-in functions.

use super::value::Value;
use crate::syntax::ast::Name;

/// One evaluated call argument.
#[derive(Clone, Debug)]
pub struct Arg {
    /// `Some` for `name = value`.
    pub name: Option<Name>,
    /// The value.
    pub value: Value,
}

/// Calls the built-in function `name`, or returns `None` if there is none of that name.
/// Warnings (OpenSCAD's wording, without location) are pushed to `warnings`.
pub fn call(name: &str, args: &[Arg], warnings: &mut Vec<String>) -> Option<Value> {
    let _ = (name, args, warnings);
    todo!("helper")
}
