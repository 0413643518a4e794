//! Operators with OpenSCAD 2021.01's type rules.
//!
//! Each function returns the result, or `Err(message)` when OpenSCAD yields `undef` with a
//! warning; the message is OpenSCAD's wording without the location (the caller adds
//! " in file F, line N"). `&&`, `||` and `?:` short-circuit and live in the evaluator.
//!
//! Two details of OpenSCAD's messages are kept in the text:
//!
//! - A message can span lines: a failed vector comparison says
//!   `"undefined operation (number < string)\n\tin vector comparison at index 0"`, exactly as
//!   OpenSCAD prints it (the location follows the last line).
//! - Vector × matrix products that fail first print an extra warning *without* a location
//!   (`WARNING: Matrix must be rectangular. Problem at row 1`) and then the located one. The
//!   message then reads `"<first>\nWARNING: <second>"`, so that printing
//!   `"WARNING: " + message + " in file F, line N"` reproduces OpenSCAD's two lines byte for byte.
//!
//! Errors inside vectors stay silent, as in OpenSCAD: `[1, "a"] + [2, 3]` is `[3, undef]` without
//! a warning. Indexing and member access never warn in 2021.01 (`[1, 2][5]` is a silent `undef`).
//!
//! Every function recurses through [`stacker::maybe_grow`], so vectors nested arbitrarily deep
//! (built by recursive functions) cannot overflow the stack.

use super::value::{Range, Value};
use crate::syntax::ast::{BinOp, UnOp};

/// Stack kept free before recursing into a nested vector.
const STACK_RED_ZONE: usize = 64 * 1024;
/// Size of each new stack segment.
const STACK_SEGMENT: usize = 1024 * 1024;

/// Runs `f` with at least [`STACK_RED_ZONE`] bytes of stack.
pub(crate) fn deep<R>(f: impl FnOnce() -> R) -> R {
    stacker::maybe_grow(STACK_RED_ZONE, STACK_SEGMENT, f)
}

/// `a op b` for every binary operator except `&&` and `||` (those short-circuit in the
/// evaluator; given here they are an `Err`).
///
/// - `+ -`: numbers; vectors element-wise, truncated to the shorter.
/// - `*`: numbers; vector × number and number × vector element-wise; vector × vector as a dot
///   product, matrix × vector, vector × matrix or matrix × matrix, with 2021.01's checks and
///   messages (`vector*vector requires matching lengths (2 != 1)`, ...).
/// - `/`: numbers, vector / number, number / vector. `%`: C `fmod` of numbers. `^`: `pow`.
/// - `< <= > >=`: numbers, bools, strings (bytewise), vectors (lexicographically), ranges.
/// - `== !=`: [`equal`], never an error.
/// - `| & << >>`: current OpenSCAD's integer operators (truncated to 64 bits).
///
/// Any other combination is `Err("undefined operation (number + string)")` or the like.
pub fn binary(op: BinOp, a: &Value, b: &Value) -> Result<Value, String> {
    deep(|| match op {
        BinOp::Or | BinOp::And => Err(format!(
            "operator {} short-circuits and is evaluated by the evaluator",
            op.symbol()
        )),
        BinOp::Eq => Ok(Value::Bool(equal(a, b))),
        BinOp::Ne => Ok(Value::Bool(!equal(a, b))),
        BinOp::Lt => compare(Cmp::Lt, a, b).map(Value::Bool),
        BinOp::Le => compare(Cmp::Le, a, b).map(Value::Bool),
        BinOp::Gt => compare(Cmp::Gt, a, b).map(Value::Bool),
        BinOp::Ge => compare(Cmp::Ge, a, b).map(Value::Bool),
        BinOp::Add => add_sub(op, a, b),
        BinOp::Sub => add_sub(op, a, b),
        BinOp::Mul => mul(a, b),
        BinOp::Div => div(a, b),
        BinOp::Mod => match (a, b) {
            (Value::Number(x), Value::Number(y)) => Ok(Value::Number(fmod(*x, *y))),
            _ => Err(undefined_operation(a, "%", b)),
        },
        BinOp::Pow => match (a, b) {
            (Value::Number(x), Value::Number(y)) => Ok(Value::Number(x.powf(*y))),
            _ => Err(undefined_operation(a, "^", b)),
        },
        BinOp::BitOr | BinOp::BitAnd | BinOp::Shl | BinOp::Shr => bitwise(op, a, b),
    })
}

/// `x op y` for two numbers, the evaluator's fast path: the same results as [`binary`] for the
/// arithmetic and comparison operators, `None` for the others.
#[inline]
pub fn binary_numbers(op: BinOp, x: f64, y: f64) -> Option<Value> {
    Some(match op {
        BinOp::Eq => Value::Bool(x == y),
        BinOp::Ne => Value::Bool(x != y),
        BinOp::Lt => Value::Bool(x < y),
        BinOp::Le => Value::Bool(x <= y),
        BinOp::Gt => Value::Bool(x > y),
        BinOp::Ge => Value::Bool(x >= y),
        BinOp::Add => Value::Number(x + y),
        BinOp::Sub => Value::Number(x - y),
        BinOp::Mul => Value::Number(x * y),
        BinOp::Div => Value::Number(x / y),
        BinOp::Mod => Value::Number(fmod(x, y)),
        BinOp::Pow => Value::Number(x.powf(y)),
        _ => return None,
    })
}

/// C's `fmod` (Rust's `%` on `f64`), with integers of up to 2^53 in magnitude done exactly in
/// integer arithmetic (the commonest case, `i % 2`, without the library call): the remainder
/// of integers is exact in both, and a zero remainder keeps the dividend's sign.
#[inline]
pub fn fmod(x: f64, y: f64) -> f64 {
    const I32: f64 = 2_147_483_648.0;
    if x.abs() < I32 && y.abs() < I32 && y != 0.0 {
        // 32-bit division is several times cheaper than 64-bit (`i % 2` in loops).
        let (xi, yi) = (x as i32, y as i32);
        if f64::from(xi) == x && f64::from(yi) == y {
            let r = f64::from(xi % yi);
            return if r == 0.0 { 0.0f64.copysign(x) } else { r };
        }
    }
    const EXACT: f64 = 9_007_199_254_740_992.0;
    if x.abs() < EXACT && y.abs() < EXACT && y != 0.0 && x.fract() == 0.0 && y.fract() == 0.0 {
        let r = ((x as i64) % (y as i64)) as f64;
        return if r == 0.0 { 0.0f64.copysign(x) } else { r };
    }
    x % y
}

/// `"undefined operation (number + string)"`.
fn undefined_operation(a: &Value, op: &str, b: &Value) -> String {
    format!(
        "undefined operation ({} {op} {})",
        a.type_name(),
        b.type_name()
    )
}

/// `op a`: `!` (truthiness), `+` (the value itself, as 2021.01 parses it), `-` (numbers, and
/// vectors element by element) and `~` (current OpenSCAD's bitwise not of an integer).
pub fn unary(op: UnOp, a: &Value) -> Result<Value, String> {
    match op {
        UnOp::Not => Ok(Value::Bool(!a.truthy())),
        // 2021.01 parses `+x` as `x` itself.
        UnOp::Plus => Ok(a.clone()),
        UnOp::Neg => neg(a),
        UnOp::BitNot => match a {
            Value::Number(x) => Ok(Value::Number(!to_int64(*x) as f64)),
            _ => Err(format!("undefined operation (~{})", a.type_name())),
        },
    }
}

/// Unary minus: numbers, and vectors element by element (failed elements become `undef`).
fn neg(a: &Value) -> Result<Value, String> {
    match a {
        Value::Number(x) => Ok(Value::Number(-x)),
        Value::Vector(v) => deep(|| {
            Ok(Value::vector(
                v.iter().map(|e| neg(e).unwrap_or_default()).collect(),
            ))
        }),
        _ => Err(format!("undefined operation (-{})", a.type_name())),
    }
}

/// `a + b` or `a - b`: numbers, or vectors element-wise truncated to the shorter one.
fn add_sub(op: BinOp, a: &Value, b: &Value) -> Result<Value, String> {
    match (a, b) {
        (Value::Number(x), Value::Number(y)) => {
            Ok(Value::Number(if op == BinOp::Add { x + y } else { x - y }))
        }
        (Value::Vector(x), Value::Vector(y)) => Ok(Value::vector(
            x.iter()
                .zip(y.iter())
                .map(|(p, q)| deep(|| add_sub(op, p, q)).unwrap_or_default())
                .collect(),
        )),
        _ => Err(undefined_operation(a, op.symbol(), b)),
    }
}

/// Vector × number, element by element (the element stays the left operand, as in OpenSCAD).
fn mul_vec_num(v: &[Value], n: &Value) -> Value {
    Value::vector(
        v.iter()
            .map(|e| deep(|| mul(e, n)).unwrap_or_default())
            .collect(),
    )
}

/// `a * b`.
fn mul(a: &Value, b: &Value) -> Result<Value, String> {
    match (a, b) {
        (Value::Number(x), Value::Number(y)) => Ok(Value::Number(x * y)),
        (Value::Number(_), Value::Vector(v)) => Ok(mul_vec_num(v, a)),
        (Value::Vector(v), Value::Number(_)) => Ok(mul_vec_num(v, b)),
        (Value::Vector(x), Value::Vector(y)) => mul_vec_vec(x, y),
        _ => Err(undefined_operation(a, "*", b)),
    }
}

/// Vector × vector: dot product, matrix × vector, vector × matrix or matrix × matrix, chosen by
/// the type of the first element of each operand (2021.01's `multiply_visitor`).
fn mul_vec_vec(x: &[Value], y: &[Value]) -> Result<Value, String> {
    let (Some(x0), Some(y0)) = (x.first(), y.first()) else {
        return Err("Multiplication is undefined on empty vectors".to_string());
    };
    match (x0, y0) {
        (Value::Number(_), Value::Number(_)) => {
            if x.len() == y.len() {
                dot(x, y)
            } else {
                Err(format!(
                    "vector*vector requires matching lengths ({} != {})",
                    x.len(),
                    y.len()
                ))
            }
        }
        (Value::Number(_), Value::Vector(_)) => {
            if x.len() == y.len() {
                mul_vec_mat(x, y)
            } else {
                Err(format!(
                    "vector*matrix requires vector length to match matrix row count ({} != {})",
                    x.len(),
                    y.len()
                ))
            }
        }
        (Value::Vector(row0), Value::Number(_)) => {
            if row0.len() == y.len() {
                mul_mat_vec(x, y)
            } else {
                Err(format!(
                    "matrix*vector requires matrix column count to match vector length ({} != {})",
                    row0.len(),
                    y.len()
                ))
            }
        }
        (Value::Vector(row0), Value::Vector(_)) => {
            if row0.len() != y.len() {
                return Err(format!(
                    "matrix*matrix requires left operand column count to match right operand row count ({} != {})",
                    row0.len(),
                    y.len()
                ));
            }
            let mut rows = Vec::with_capacity(x.len());
            for (i, row) in x.iter().enumerate() {
                let row = row.as_vector().unwrap_or_default();
                if row.len() != y.len() {
                    return Err(format!(
                        "matrix*matrix left operand row length does not match right operand row count ({} != {}) at row {i}",
                        row.len(),
                        y.len()
                    ));
                }
                match mul_vec_mat(row, y) {
                    Ok(r) => rows.push(r),
                    Err(m) => {
                        return Err(format!("{m}\n\twhile processing left operand at row {i}"));
                    }
                }
            }
            Ok(Value::vector(rows))
        }
        _ => Err(format!(
            "undefined vector*vector multiplication where first elements are types {} and {}",
            x0.type_name(),
            y0.type_name()
        )),
    }
}

/// Dot product of two vectors of equal length.
fn dot(x: &[Value], y: &[Value]) -> Result<Value, String> {
    let mut sum = 0.0;
    for (p, q) in x.iter().zip(y) {
        match (p, q) {
            (Value::Number(p), Value::Number(q)) => sum += p * q,
            _ => return Err(undefined_operation(p, "*", q)),
        }
    }
    Ok(Value::Number(sum))
}

/// Matrix × column vector; every row must have the vector's length.
fn mul_mat_vec(m: &[Value], v: &[Value]) -> Result<Value, String> {
    let mut out = Vec::with_capacity(m.len());
    for (i, row) in m.iter().enumerate() {
        let row = match row {
            Value::Vector(r) if r.len() == v.len() => r,
            _ => return Err(format!("Matrix must be rectangular. Problem at row {i}")),
        };
        let mut sum = 0.0;
        for (j, (e, x)) in row.iter().zip(v).enumerate() {
            let Value::Number(e) = e else {
                return Err(format!(
                    "Matrix must contain only numbers. Problem at row {i}, col {j}"
                ));
            };
            let Value::Number(x) = x else {
                return Err(format!(
                    "Vector must contain only numbers. Problem at index {j}"
                ));
            };
            sum += e * x;
        }
        out.push(Value::Number(sum));
    }
    Ok(Value::vector(out))
}

/// Row vector × matrix (`v.len() == m.len()`); the columns are counted from the first row.
/// Its failures are also printed by OpenSCAD without a location, hence the doubled message.
fn mul_vec_mat(v: &[Value], m: &[Value]) -> Result<Value, String> {
    let fail = |msg: String| Err(format!("{msg}\nWARNING: {msg}"));
    let cols = m
        .first()
        .and_then(Value::as_vector)
        .map_or(0, <[Value]>::len);
    let mut out = Vec::with_capacity(cols);
    for i in 0..cols {
        let mut sum = 0.0;
        for (j, (x, row)) in v.iter().zip(m).enumerate() {
            let row = match row {
                Value::Vector(r) if r.len() == cols => r,
                _ => return fail(format!("Matrix must be rectangular. Problem at row {j}")),
            };
            let Value::Number(x) = x else {
                return fail(format!(
                    "Vector must contain only numbers. Problem at index {j}"
                ));
            };
            let Value::Number(e) = row[i] else {
                return fail(format!(
                    "Matrix must contain only numbers. Problem at row {j}, col {i}"
                ));
            };
            sum += x * e;
        }
        out.push(Value::Number(sum));
    }
    Ok(Value::vector(out))
}

/// `a / b`: numbers, vector / number and number / vector (element-wise).
fn div(a: &Value, b: &Value) -> Result<Value, String> {
    match (a, b) {
        (Value::Number(x), Value::Number(y)) => Ok(Value::Number(x / y)),
        (Value::Vector(v), Value::Number(_)) => Ok(Value::vector(
            v.iter()
                .map(|e| deep(|| div(e, b)).unwrap_or_default())
                .collect(),
        )),
        (Value::Number(_), Value::Vector(v)) => Ok(Value::vector(
            v.iter()
                .map(|e| deep(|| div(a, e)).unwrap_or_default())
                .collect(),
        )),
        _ => Err(undefined_operation(a, "/", b)),
    }
}

/// A number as current OpenSCAD's bitwise operators see it: truncated to an `int64_t` the way
/// x86-64 converts (NaN, infinities and values out of range give `i64::MIN`).
fn to_int64(x: f64) -> i64 {
    if (-9_223_372_036_854_775_808.0..9_223_372_036_854_775_808.0).contains(&x) {
        x as i64
    } else {
        i64::MIN
    }
}

/// `| & << >>` of current OpenSCAD (not in 2021.01, where they are syntax errors).
fn bitwise(op: BinOp, a: &Value, b: &Value) -> Result<Value, String> {
    let (Value::Number(x), Value::Number(y)) = (a, b) else {
        return Err(undefined_operation(a, op.symbol(), b));
    };
    let (x, y) = (to_int64(*x), to_int64(*y));
    let r = match op {
        BinOp::BitOr => x | y,
        BinOp::BitAnd => x & y,
        _ => {
            if y < 0 {
                return Err("negative shift".to_string());
            }
            if y >= 64 {
                return Err("shift too large".to_string());
            }
            let y = y as u32;
            if op == BinOp::Shl {
                x.wrapping_shl(y)
            } else {
                x.wrapping_shr(y)
            }
        }
    };
    Ok(Value::Number(r as f64))
}

/// The ordering comparisons.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Cmp {
    Lt,
    Le,
    Gt,
    Ge,
}

impl Cmp {
    fn symbol(self) -> &'static str {
        match self {
            Cmp::Lt => "<",
            Cmp::Le => "<=",
            Cmp::Gt => ">",
            Cmp::Ge => ">=",
        }
    }

    /// Applies the comparison to two values of an ordered type.
    fn apply<T: PartialOrd + ?Sized>(self, a: &T, b: &T) -> bool {
        match self {
            Cmp::Lt => a < b,
            Cmp::Le => a <= b,
            Cmp::Gt => a > b,
            Cmp::Ge => a >= b,
        }
    }
}

/// An undefined comparison: OpenSCAD's reason, and the indices of the vectors it is nested in
/// (innermost first), each printed as "in vector comparison at index i".
struct CmpError {
    reason: String,
    path: Vec<usize>,
}

impl CmpError {
    fn new(reason: String) -> CmpError {
        CmpError {
            reason,
            path: Vec::new(),
        }
    }

    fn render(self) -> String {
        use std::fmt::Write;
        let mut s = self.reason;
        for i in self.path {
            let _ = write!(s, "\n\tin vector comparison at index {i}");
        }
        s
    }
}

/// `a < b` etc.: numbers, bools, strings (bytewise), vectors (lexicographic), ranges; anything
/// else, including mixed types, is `undef` with a warning.
fn compare(op: Cmp, a: &Value, b: &Value) -> Result<bool, String> {
    compare_raw(op, a, b).map_err(CmpError::render)
}

/// [`compare`] with the error still in parts (so that nesting costs no copying).
fn compare_raw(op: Cmp, a: &Value, b: &Value) -> Result<bool, CmpError> {
    match (a, b) {
        (Value::Number(x), Value::Number(y)) => Ok(op.apply(x, y)),
        (Value::Bool(x), Value::Bool(y)) => Ok(op.apply(x, y)),
        (Value::String(x), Value::String(y)) => Ok(op.apply(x.as_bytes(), y.as_bytes())),
        (Value::Range(x), Value::Range(y)) => Ok(range_compare(op, x, y)),
        (Value::Vector(x), Value::Vector(y)) => {
            let (lt, gt) = deep(|| vec_less_both(x, y));
            match op {
                Cmp::Lt => lt,
                Cmp::Gt => gt,
                Cmp::Le => gt.map(|r| !r),
                Cmp::Ge => lt.map(|r| !r),
            }
        }
        (Value::Undef, Value::Undef) => Err(CmpError::new(format!(
            "operation undefined (undefined {} undefined)",
            op.symbol()
        ))),
        (Value::Function(_), Value::Function(_)) => Err(CmpError::new(format!(
            "operation undefined (function {} function)",
            op.symbol()
        ))),
        _ => Err(CmpError::new(undefined_operation(a, op.symbol(), b))),
    }
}

/// Whether `a < b` for two values, with the silent `false` that `std::min_element` sees when the
/// comparison is undefined (2021.01's `Value::cmp_less`, used by `min`/`max` of a vector).
pub(crate) fn cmp_less(a: &Value, b: &Value) -> bool {
    matches!(compare_raw(Cmp::Lt, a, b), Ok(true))
}

/// `(a < b, b < a)`: the two directions of the lexicographic walk of [`vec_less_both`].
type BothWays = (Result<bool, CmpError>, Result<bool, CmpError>);

/// `a < b` and `b < a` at once (for vectors both in one pass, see [`vec_less_both`]).
fn less_both(a: &Value, b: &Value) -> BothWays {
    match (a, b) {
        (Value::Vector(x), Value::Vector(y)) => deep(|| vec_less_both(x, y)),
        _ => (compare_raw(Cmp::Lt, a, b), compare_raw(Cmp::Lt, b, a)),
    }
}

/// 2021.01's lexicographic `x < y` and `y < x` of two vectors.
///
/// For `x < y` OpenSCAD walks the elements: an undefined `x[i] < y[i]` is the result (with
/// "in vector comparison at index i" added), a true one makes the result true, and a true
/// `y[i] < x[i]` makes it false; if all are equal the shorter vector is the lesser. Computing
/// both directions together visits each pair of elements once, where evaluating `x[i] < y[i]`
/// and `y[i] < x[i]` separately would take time exponential in the nesting depth.
fn vec_less_both(x: &[Value], y: &[Value]) -> BothWays {
    /// The outcome of one direction at element `i`, if that element decides it.
    fn decide(
        this: Result<bool, CmpError>,
        other_true: bool,
        i: usize,
    ) -> Option<Result<bool, CmpError>> {
        match this {
            Err(mut e) => {
                e.path.push(i);
                Some(Err(e))
            }
            Ok(true) => Some(Ok(true)),
            Ok(false) => other_true.then_some(Ok(false)),
        }
    }
    let mut fwd = None;
    let mut bwd = None;
    for (i, (p, q)) in x.iter().zip(y).enumerate() {
        if fwd.is_some() && bwd.is_some() {
            break;
        }
        let (lt, gt) = less_both(p, q);
        let (lt_true, gt_true) = (matches!(lt, Ok(true)), matches!(gt, Ok(true)));
        if fwd.is_none() {
            fwd = decide(lt, gt_true, i);
        }
        if bwd.is_none() {
            bwd = decide(gt, lt_true, i);
        }
    }
    (
        fwd.unwrap_or(Ok(x.len() < y.len())),
        bwd.unwrap_or(Ok(y.len() < x.len())),
    )
}

/// The number of values of a range, as 2021.01's `RangeType::numValues` counts them
/// (`u32::MAX` for a zero step or an infinite end).
pub(crate) fn range_len(r: &Range) -> u32 {
    let (b, s, e) = (r.begin, r.step, r.end);
    if b.is_nan() || s.is_nan() || e.is_nan() {
        return 0;
    }
    if (s < 0.0 && b < e) || (s >= 0.0 && b > e) {
        return 0;
    }
    if b == e || s.is_infinite() {
        return 1;
    }
    if b.is_infinite() || e.is_infinite() || s == 0.0 {
        return u32::MAX;
    }
    let max = u32::MAX;
    let steps = x86_f64_to_u32(next_toward((e - b) / s, max as f64));
    if steps == max { max } else { steps + 1 }
}

/// `std::nextafter(x, toward)`.
fn next_toward(x: f64, toward: f64) -> f64 {
    if x.is_nan() || toward.is_nan() {
        return f64::NAN;
    }
    if x == toward {
        return toward;
    }
    if x == 0.0 {
        let tiny = f64::from_bits(1);
        return if toward > 0.0 { tiny } else { -tiny };
    }
    let bits = x.to_bits();
    let up = (toward > x) == (x > 0.0);
    f64::from_bits(if up { bits + 1 } else { bits - 1 })
}

/// A C++ `double` → `uint32_t` conversion as GCC does it on x86-64 (through a 64-bit signed
/// conversion, keeping the low 32 bits); values outside `int64_t` give 0.
pub(crate) fn x86_f64_to_u32(x: f64) -> u32 {
    to_int64(x) as u32
}

/// 2021.01's `RangeType` comparisons: by begin, then step, then number of values; an empty
/// range sorts before every other.
fn range_compare(op: Cmp, x: &Range, y: &Range) -> bool {
    let (n1, n2) = (range_len(x), range_len(y));
    let (b1, s1, b2, s2) = (x.begin, x.step, y.begin, y.step);
    match op {
        Cmp::Lt if n1 == 0 => n2 > 0,
        Cmp::Le if n1 == 0 => true,
        Cmp::Gt if n2 == 0 => n1 > 0,
        Cmp::Ge if n2 == 0 => true,
        Cmp::Lt | Cmp::Le if n2 == 0 => false,
        Cmp::Gt | Cmp::Ge if n1 == 0 => false,
        Cmp::Lt | Cmp::Le => b1 < b2 || (b1 == b2 && (s1 < s2 || (s1 == s2 && op.apply(&n1, &n2)))),
        Cmp::Gt | Cmp::Ge => b1 > b2 || (b1 == b2 && (s1 > s2 || (s1 == s2 && op.apply(&n1, &n2)))),
    }
}

/// A number used as an index, as 2021.01 converts it: truncated toward zero when it fits in a
/// `uint32_t` (so `-0.5` is 0), else `u32::MAX` (never a valid index).
fn index_of(d: f64) -> u32 {
    if d > -1.0 && d < 4_294_967_296.0 {
        d as u32
    } else {
        u32::MAX
    }
}

/// `v[i]`.
///
/// Vectors and strings (by code point) take a number, ranges take 0, 1, 2 (begin, step, end).
/// Everything else, and any index out of range, is `undef`; 2021.01 prints no warning for any of
/// these, so this never returns `Err`.
pub fn index(v: &Value, i: &Value) -> Result<Value, String> {
    let Value::Number(d) = i else {
        return Ok(Value::Undef);
    };
    let i = index_of(*d) as usize;
    Ok(match v {
        Value::Vector(vec) => vec.get(i).cloned().unwrap_or_default(),
        Value::String(s) => super::value::string_char(s, i).unwrap_or_default(),
        Value::Range(r) => match i {
            0 => Value::Number(r.begin),
            1 => Value::Number(r.step),
            2 => Value::Number(r.end),
            _ => Value::Undef,
        },
        _ => Value::Undef,
    })
}

/// `v.name` (`x y z` on vectors, `begin step end` on ranges).
///
/// Anything else is a silent `undef` in 2021.01, so this never returns `Err`.
pub fn member(v: &Value, name: &str) -> Result<Value, String> {
    let i = match (v, name) {
        (Value::Vector(_), "x") | (Value::Range(_), "begin") => 0.0,
        (Value::Vector(_), "y") | (Value::Range(_), "step") => 1.0,
        (Value::Vector(_), "z") | (Value::Range(_), "end") => 2.0,
        _ => return Ok(Value::Undef),
    };
    index(v, &Value::Number(i))
}

/// `a == b` (deep, across types false).
///
/// Numbers compare as doubles (`nan != nan`), vectors element by element, ranges as 2021.01 does
/// (same begin, step and number of values; all empty ranges are equal), functions by identity.
pub fn equal(a: &Value, b: &Value) -> bool {
    match (a, b) {
        (Value::Undef, Value::Undef) => true,
        (Value::Bool(x), Value::Bool(y)) => x == y,
        (Value::Number(x), Value::Number(y)) => x == y,
        (Value::String(x), Value::String(y)) => x == y,
        (Value::Vector(x), Value::Vector(y)) => {
            x.len() == y.len() && deep(|| x.iter().zip(y.iter()).all(|(p, q)| equal(p, q)))
        }
        (Value::Range(x), Value::Range(y)) => {
            let (n1, n2) = (range_len(x), range_len(y));
            if n1 == 0 || n2 == 0 {
                n1 == n2
            } else {
                x.begin == y.begin && x.step == y.step && n1 == n2
            }
        }
        (Value::Function(x), Value::Function(y)) => std::rc::Rc::ptr_eq(x, y),
        _ => false,
    }
}

#[cfg(test)]
mod fast_path_tests;
#[cfg(test)]
mod tests;
