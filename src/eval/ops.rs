//! Operators with OpenSCAD 2021.01's type rules.
//!
//! Each function returns the result, or `Err(message)` when OpenSCAD yields `undef` with a
//! warning; the message is OpenSCAD's wording without the location (the caller adds
//! " in file F, line N"). `&&`, `||` and `?:` short-circuit and live in the evaluator.

use super::value::Value;
use crate::syntax::ast::{BinOp, UnOp};

/// `a op b` for every binary operator except `&&` and `||`.
pub fn binary(op: BinOp, a: &Value, b: &Value) -> Result<Value, String> {
    let _ = (op, a, b);
    todo!("helper")
}

/// `op a`.
pub fn unary(op: UnOp, a: &Value) -> Result<Value, String> {
    let _ = (op, a);
    todo!("helper")
}

/// `v[i]`.
pub fn index(v: &Value, i: &Value) -> Result<Value, String> {
    let _ = (v, i);
    todo!("helper")
}

/// `v.name` (`x y z` on vectors, `begin step end` on ranges).
pub fn member(v: &Value, name: &str) -> Result<Value, String> {
    let _ = (v, name);
    todo!("helper")
}

/// `a == b` (deep, across types false).
pub fn equal(a: &Value, b: &Value) -> bool {
    let _ = (a, b);
    todo!("helper")
}
