//! OpenSCAD values and how OpenSCAD prints them.
//!
//! Values are cheap to clone: strings and vectors are reference-counted. Numbers print as
//! OpenSCAD 2021.01 prints them (6 significant digits, `1e+6`), see [`fmt_number`].

use std::fmt;
use std::rc::Rc;

/// A range `[begin : step : end]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Range {
    /// First value.
    pub begin: f64,
    /// Increment.
    pub step: f64,
    /// Last value (inclusive, if reached).
    pub end: f64,
}

/// A function literal with the scope it was defined in. The evaluator that created it keeps the
/// literal's parameters, body and frame under `id`.
pub struct Closure {
    /// The evaluator's handle of the literal and its frame.
    pub id: usize,
    /// The literal's source text as OpenSCAD prints it (`function(x) (x * 2)`).
    pub text: Rc<str>,
}

impl fmt::Debug for Closure {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.text)
    }
}

/// The elements of a vector value. Dropping it is iterative, so a vector nested a million deep
/// (a tail-recursive function can build one) does not overflow the stack.
#[derive(Clone, Debug, Default)]
pub struct List(pub Vec<Value>);

impl std::ops::Deref for List {
    type Target = Vec<Value>;
    fn deref(&self) -> &Vec<Value> {
        &self.0
    }
}

impl std::ops::DerefMut for List {
    fn deref_mut(&mut self) -> &mut Vec<Value> {
        &mut self.0
    }
}

impl Drop for List {
    fn drop(&mut self) {
        if !self.0.iter().any(|v| matches!(v, Value::Vector(_))) {
            // No nesting (numbers, points' coordinates): the plain drop.
            return;
        }
        let mut stack = std::mem::take(&mut self.0);
        while let Some(v) = stack.pop() {
            if let Value::Vector(rc) = v
                && let Ok(mut inner) = Rc::try_unwrap(rc)
            {
                stack.append(&mut inner.0);
            }
        }
    }
}

/// An OpenSCAD value.
#[derive(Debug, Default)]
pub enum Value {
    /// `undef`
    #[default]
    Undef,
    /// `true` / `false`
    Bool(bool),
    /// A double.
    Number(f64),
    /// A UTF-8 string (length and indexing count code points).
    String(Rc<str>),
    /// A vector of values.
    Vector(Rc<List>),
    /// A range (behind a reference count: a value is then three words, not four).
    Range(Rc<Range>),
    /// A function literal.
    Function(Rc<Closure>),
}

impl Clone for Value {
    /// Numbers (most values) are copied inline; the others count a reference.
    #[inline]
    fn clone(&self) -> Self {
        match self {
            Value::Number(n) => Value::Number(*n),
            other => other.clone_shared(),
        }
    }
}

impl Value {
    #[inline(never)]
    fn clone_shared(&self) -> Value {
        match self {
            Value::Undef => Value::Undef,
            Value::Bool(b) => Value::Bool(*b),
            Value::Number(n) => Value::Number(*n),
            Value::String(s) => Value::String(s.clone()),
            Value::Vector(v) => Value::Vector(v.clone()),
            Value::Range(r) => Value::Range(r.clone()),
            Value::Function(f) => Value::Function(f.clone()),
        }
    }
}

/// How OpenSCAD 2021.01 steps through a string that holds raw bytes (see
/// [`crate::syntax::decode_source`]): glib's `g_utf8_next_char`, which takes a character's length
/// from its first byte alone, so an invalid byte may swallow the bytes after it. Returns the
/// characters (each re-read like source text) and whether the last one runs past the end (glib's
/// `g_utf8_strlen` does not count it, the string iterator stops at the end with it). `None` when
/// `s` holds no raw byte: then it is valid UTF-8 and its characters are its code points.
fn glib_chars(s: &str) -> Option<(Vec<String>, bool)> {
    use crate::syntax::{decode_source, encode_raw, has_raw};
    if !has_raw(s) {
        return None;
    }
    let bytes = encode_raw(s);
    let (mut out, mut at) = (Vec::new(), 0);
    while at < bytes.len() {
        let n = match bytes[at] {
            0xC0..=0xDF => 2,
            0xE0..=0xEF => 3,
            0xF0..=0xF7 => 4,
            0xF8..=0xFB => 5,
            0xFC..=0xFD => 6,
            _ => 1,
        };
        let end = (at + n).min(bytes.len());
        out.push(decode_source(&bytes[at..end]).0);
        if at + n > bytes.len() {
            return Some((out, true));
        }
        at = end;
    }
    Some((out, false))
}

/// The characters of a string as OpenSCAD iterates over them (`for (c = s)`, `each s`).
pub fn string_chars(s: &str) -> Vec<Value> {
    match glib_chars(s) {
        None => s
            .chars()
            .map(|c| Value::string(c.encode_utf8(&mut [0; 4])))
            .collect(),
        Some((chars, _)) => chars.iter().map(|c| Value::string(c)).collect(),
    }
}

/// `len(s)` of a string: code points, or glib's count if it holds raw bytes.
pub fn string_len(s: &str) -> usize {
    match glib_chars(s) {
        None => s.chars().count(),
        Some((chars, partial)) => chars.len() - usize::from(partial),
    }
}

/// `s[i]` of a string, `None` past its end.
pub fn string_char(s: &str, i: usize) -> Option<Value> {
    match glib_chars(s) {
        None => s
            .chars()
            .nth(i)
            .map(|c| Value::string(c.encode_utf8(&mut [0; 4]))),
        Some((chars, partial)) => chars
            .get(i)
            .filter(|_| i + usize::from(partial) < chars.len())
            .map(|c| Value::string(c)),
    }
}

impl Value {
    /// A vector value.
    pub fn vector(v: Vec<Value>) -> Value {
        Value::Vector(Rc::new(List(v)))
    }

    /// A string value.
    pub fn string(s: &str) -> Value {
        Value::String(Rc::from(s))
    }

    /// The type name OpenSCAD uses in warnings (`number`, `string`, `vector`, ...).
    pub fn type_name(&self) -> &'static str {
        match self {
            Value::Undef => "undefined",
            Value::Bool(_) => "bool",
            Value::Number(_) => "number",
            Value::String(_) => "string",
            Value::Vector(_) => "vector",
            Value::Range(_) => "range",
            Value::Function(_) => "function",
        }
    }

    /// OpenSCAD truthiness: undef, false, 0, "" and [] are false; ranges and functions true.
    pub fn truthy(&self) -> bool {
        match self {
            Value::Undef => false,
            Value::Bool(b) => *b,
            Value::Number(n) => *n != 0.0,
            Value::String(s) => !s.is_empty(),
            Value::Vector(v) => !v.is_empty(),
            Value::Range(_) | Value::Function(_) => true,
        }
    }

    /// The number, if this is one.
    pub fn as_number(&self) -> Option<f64> {
        match self {
            Value::Number(n) => Some(*n),
            _ => None,
        }
    }

    /// The elements, if this is a vector.
    pub fn as_vector(&self) -> Option<&[Value]> {
        match self {
            Value::Vector(v) => Some(v),
            _ => None,
        }
    }

    /// Whether this is `undef`.
    pub fn is_undef(&self) -> bool {
        matches!(self, Value::Undef)
    }
}

pub use crate::syntax::print::{number as fmt_number, write_number};

impl Value {
    /// Appends the value as `echo` and the `.csg` dump print it: strings in double quotes (not
    /// escaped), vectors as `[a, b]`, ranges as `[b : s : e]`.
    pub fn write_repr(&self, out: &mut String) {
        stacker::maybe_grow(256 * 1024, 8 * 1024 * 1024, || self.write_repr_inner(out))
    }

    fn write_repr_inner(&self, out: &mut String) {
        match self {
            Value::Undef => out.push_str("undef"),
            Value::Bool(b) => out.push_str(if *b { "true" } else { "false" }),
            Value::Number(n) => write_number(out, *n),
            Value::String(s) => {
                out.push('"');
                out.push_str(s);
                out.push('"');
            }
            Value::Vector(v) => {
                out.push('[');
                for (i, e) in v.iter().enumerate() {
                    if i > 0 {
                        out.push_str(", ");
                    }
                    e.write_repr(out);
                }
                out.push(']');
            }
            Value::Range(r) => {
                out.push('[');
                write_number(out, r.begin);
                out.push_str(" : ");
                write_number(out, r.step);
                out.push_str(" : ");
                write_number(out, r.end);
                out.push(']');
            }
            Value::Function(f) => out.push_str(&f.text),
        }
    }

    /// The value as `echo` prints it.
    pub fn repr(&self) -> String {
        let mut s = String::new();
        self.write_repr(&mut s);
        s
    }

    /// The value as `str()` converts it: like [`Value::repr`] but a top-level string is not
    /// quoted.
    pub fn to_str(&self) -> String {
        match self {
            Value::String(s) => s.to_string(),
            v => v.repr(),
        }
    }
}
