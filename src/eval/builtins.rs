//! OpenSCAD 2021.01's built-in functions.
//!
//! 2021.01's built-ins read their arguments by position only: a name given to an argument is
//! ignored (`sin(x = 30)` is `sin(30)`, `rands(min = 0, max = 1, num_results = 2, seed = 42)`
//! works because the names happen to be in order). Wrong argument counts or types give `undef`
//! and, where 2021.01 prints one, its warning (`abs() parameter could not be converted`).
//!
//! 2021.01 also evaluates a built-in's arguments lazily: only those the built-in reads, in the
//! order it reads them, and again at each read (`abs(1, f())` never evaluates `f()`; `lookup`
//! reads a bad first argument twice, once more for its warning). `call_lazy` reproduces that
//! for an evaluator that passes unevaluated arguments; [`call`] takes evaluated ones.
//!
//! Not here: `parent_module` (it needs the module stack, the evaluator has it), `echo`, `assert`
//! and `let` (expressions), `dxf_dim`/`dxf_cross` (they read DXF files). `is_undef(x)` of a
//! plain variable must look it up without the unknown-variable warning; that is the caller's.
//!
//! A few of 2021.01's warnings are printed *without* a location (the second line of the
//! infinite-`rands` warnings, `chr` of a range of 10000 values or more); they go through
//! `Caller::warn_plain`.

use std::cell::RefCell;

use super::ops::{cmp_less, deep, equal, range_len, x86_f64_to_u32};
use super::value::{Value, fmt_number};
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
    call_lazy(name, &mut Evaluated { args, warnings })
}

/// What a built-in needs from its caller: its arguments, evaluated on demand, and a place for
/// warnings (in order with whatever evaluating the arguments prints).
pub(crate) trait Caller {
    /// How many arguments the call has (named ones included: names are ignored).
    fn arg_count(&self) -> usize;
    /// Evaluates argument `i` (`i < arg_count()`), again at each call, as 2021.01 does.
    fn arg(&mut self, i: usize) -> Value;
    /// Reports a warning (OpenSCAD's wording, without location).
    fn warn(&mut self, msg: String);
    /// Reports a warning that OpenSCAD prints without a location.
    fn warn_plain(&mut self, msg: String) {
        self.warn(msg);
    }
    /// Counts work of `elements` copied into a vector of `len` elements against the evaluation's
    /// limits; `false` when a limit is crossed (the caller has reported it: return at once).
    fn work(&mut self, _elements: usize, _len: usize) -> bool {
        true
    }
}

/// [`Caller`] of arguments already evaluated.
struct Evaluated<'a> {
    args: &'a [Arg],
    warnings: &'a mut Vec<String>,
}

impl Caller for Evaluated<'_> {
    fn arg_count(&self) -> usize {
        self.args.len()
    }

    fn arg(&mut self, i: usize) -> Value {
        self.args
            .get(i)
            .map(|a| a.value.clone())
            .unwrap_or_default()
    }

    fn warn(&mut self, msg: String) {
        self.warnings.push(msg);
    }
}

/// [`call`] with arguments evaluated only when, and as often as, 2021.01's built-in reads them.
pub(crate) fn call_lazy(name: &str, caller: &mut dyn Caller) -> Option<Value> {
    let mut c = Call { name, c: caller };
    Some(match name {
        "abs" => c.num1(f64::abs),
        "sign" => c.num1(|x| {
            if x < 0.0 {
                -1.0
            } else if x > 0.0 {
                1.0
            } else {
                0.0
            }
        }),
        "sin" => c.num1(sin_degrees),
        "cos" => c.num1(cos_degrees),
        "tan" => c.num1(tan_degrees),
        "asin" => c.num1(asin_degrees),
        "acos" => c.num1(acos_degrees),
        "atan" => c.num1(atan_degrees),
        "round" => c.num1(f64::round),
        "ceil" => c.num1(f64::ceil),
        "floor" => c.num1(f64::floor),
        "sqrt" => c.num1(f64::sqrt),
        "exp" => c.num1(f64::exp),
        "ln" => c.num1(f64::ln),
        "atan2" => c.num2(atan2_degrees),
        "pow" => c.num2(f64::powf),
        "log" => c.log(),
        "min" => c.min_max(true),
        "max" => c.min_max(false),
        "rands" => c.rands(),
        "len" => c.len(),
        "str" => {
            let mut s = String::new();
            for i in 0..c.count() {
                s.push_str(&c.arg(i).to_str());
            }
            Value::string(&s)
        }
        "chr" => c.chr(),
        "ord" => c.ord(),
        "concat" => c.concat(),
        "lookup" => c.lookup(),
        "search" => c.search(),
        "version" => version(),
        "version_num" => c.version_num(),
        "norm" => c.norm(),
        "cross" => c.cross(),
        "is_undef" => c.is(|v| matches!(v, Value::Undef)),
        "is_list" => c.is(|v| matches!(v, Value::Vector(_))),
        "is_num" => c.is(|v| matches!(v, Value::Number(x) if !x.is_nan())),
        "is_bool" => c.is(|v| matches!(v, Value::Bool(_))),
        "is_string" => c.is(|v| matches!(v, Value::String(_))),
        "is_function" => c.is(|v| matches!(v, Value::Function(_))),
        _ => return None,
    })
}

/// Whether `name` is a built-in function of [`call_lazy`] without state: its value depends on
/// its arguments alone, and its only effects are warnings (all but `rands`).
pub(crate) fn is_pure(name: &str) -> bool {
    matches!(
        name,
        "abs"
            | "sign"
            | "sin"
            | "cos"
            | "tan"
            | "asin"
            | "acos"
            | "atan"
            | "round"
            | "ceil"
            | "floor"
            | "sqrt"
            | "exp"
            | "ln"
            | "atan2"
            | "pow"
            | "log"
            | "min"
            | "max"
            | "len"
            | "str"
            | "chr"
            | "ord"
            | "concat"
            | "lookup"
            | "search"
            | "version"
            | "version_num"
            | "norm"
            | "cross"
            | "is_undef"
            | "is_list"
            | "is_num"
            | "is_bool"
            | "is_string"
            | "is_function"
    )
}

/// One call in progress: the function's name and its caller.
struct Call<'a> {
    name: &'a str,
    c: &'a mut dyn Caller,
}

impl Call<'_> {
    fn count(&self) -> usize {
        self.c.arg_count()
    }

    /// Evaluates the `i`th argument (positional, names ignored); `undef` past the end.
    fn arg(&mut self, i: usize) -> Value {
        if i < self.c.arg_count() {
            self.c.arg(i)
        } else {
            Value::Undef
        }
    }

    /// The `i`th argument if it is a number.
    fn number(&mut self, i: usize) -> Option<f64> {
        self.arg(i).as_number()
    }

    fn warn(&mut self, msg: impl Into<String>) {
        self.c.warn(msg.into());
    }

    fn warn_plain(&mut self, msg: impl Into<String>) {
        self.c.warn_plain(msg.into());
    }

    /// `undef` with "name() number of parameters does not match".
    fn count_mismatch(&mut self) -> Value {
        self.warn(format!(
            "{}() number of parameters does not match",
            self.name
        ));
        Value::Undef
    }

    /// `undef` with "name() parameter could not be converted".
    fn not_converted(&mut self) -> Value {
        self.warn(format!("{}() parameter could not be converted", self.name));
        Value::Undef
    }

    /// A function of one number.
    fn num1(&mut self, f: impl FnOnce(f64) -> f64) -> Value {
        if self.count() != 1 {
            return self.count_mismatch();
        }
        match self.number(0) {
            Some(x) => Value::Number(f(x)),
            None => self.not_converted(),
        }
    }

    /// A function of two numbers (both are evaluated, first to last).
    fn num2(&mut self, f: impl FnOnce(f64, f64) -> f64) -> Value {
        if self.count() != 2 {
            return self.count_mismatch();
        }
        match (self.number(0), self.number(1)) {
            (Some(x), Some(y)) => Value::Number(f(x, y)),
            _ => self.not_converted(),
        }
    }

    /// `is_xxx(v)`.
    fn is(&mut self, f: impl FnOnce(&Value) -> bool) -> Value {
        if self.count() != 1 {
            return self.count_mismatch();
        }
        Value::Bool(f(&self.arg(0)))
    }

    /// `log(x)` (base 10) or `log(b, x)`, computed as `ln(x) / ln(b)` like OpenSCAD.
    fn log(&mut self) -> Value {
        let n = self.count();
        if n != 1 && n != 2 {
            return self.count_mismatch();
        }
        let Some(first) = self.number(0) else {
            return self.not_converted();
        };
        let (base, x) = if n == 2 {
            let Some(x) = self.number(1) else {
                return self.not_converted();
            };
            (first, x)
        } else {
            (10.0, first)
        };
        Value::Number(x.ln() / base.ln())
    }

    /// `min`/`max` of one vector (any comparable elements, `<` as OpenSCAD's `cmp_less`) or of
    /// numbers (read up to the first that is not a number).
    fn min_max(&mut self, is_min: bool) -> Value {
        let n = self.count();
        if n == 0 {
            return self.count_mismatch();
        }
        let first = self.arg(0);
        if n == 1
            && let Value::Vector(v) = &first
            && let Some(mut best) = v.first()
        {
            for e in &v[1..] {
                let better = if is_min {
                    cmp_less(e, best)
                } else {
                    cmp_less(best, e)
                };
                if better {
                    best = e;
                }
            }
            return best.clone();
        }
        let Value::Number(mut val) = first else {
            return self.not_converted();
        };
        for i in 1..n {
            let Some(x) = self.number(i) else {
                return self.not_converted();
            };
            if (is_min && x < val) || (!is_min && x > val) {
                val = x;
            }
        }
        Value::Number(val)
    }

    /// `rands(min, max, n[, seed])`: OpenSCAD 2021.01's sequence (a `std::mt19937` seeded with
    /// a hash of the double seed, shared by all calls: a call without seed continues it).
    fn rands(&mut self) -> Value {
        let n = self.count();
        if n != 3 && n != 4 {
            return self.count_mismatch();
        }
        let Some(mut min) = self.number(0) else {
            return Value::Undef;
        };
        if !min.is_finite() {
            self.warn("rands() range min cannot be infinite");
            min = -f64::MAX / 2.0;
            self.warn_plain(format!("resetting to {min:.6}"));
        }
        let Some(mut max) = self.number(1) else {
            return Value::Undef;
        };
        if !max.is_finite() {
            self.warn("rands() range max cannot be infinite");
            max = f64::MAX / 2.0;
            self.warn_plain(format!("resetting to {max:.6}"));
        }
        if max < min {
            std::mem::swap(&mut min, &mut max);
        }
        let Some(count) = self.number(2) else {
            return Value::Undef;
        };
        let mut count = count.abs();
        if !count.is_finite() {
            self.warn("rands() cannot create an infinite number of results");
            self.warn_plain("resetting number of results to 1");
            count = 1.0;
        }
        if count >= MAX_RANDS as f64 + 1.0 {
            self.warn(format!(
                "rands() cannot create {} results, limited to {MAX_RANDS}",
                fmt_number(count)
            ));
            count = MAX_RANDS as f64;
        }
        let count = count as usize;
        if n > 3 {
            let Some(seed) = self.number(3) else {
                return Value::Undef;
            };
            RNG.with(|r| r.borrow_mut().seed(hash_floating_point(seed)));
        }
        if min >= max {
            return Value::vector(vec![Value::Number(min); count]);
        }
        RNG.with(|r| {
            let mut r = r.borrow_mut();
            Value::vector(
                (0..count)
                    .map(|_| Value::Number(r.canonical() * (max - min) + min))
                    .collect(),
            )
        })
    }

    /// `len(v)`: elements of a vector or code points of a string.
    fn len(&mut self) -> Value {
        if self.count() != 1 {
            return self.count_mismatch();
        }
        match self.arg(0) {
            Value::Vector(v) => Value::Number(v.len() as f64),
            Value::String(s) => Value::Number(super::value::string_len(&s) as f64),
            _ => self.not_converted(),
        }
    }

    /// `chr(...)`: the characters of all arguments.
    fn chr(&mut self) -> Value {
        let mut s = String::new();
        for i in 0..self.count() {
            let v = self.arg(i);
            chr_into(&mut s, &v, self.c);
        }
        Value::string(&s)
    }

    /// `ord(s)`: the code point of the first character.
    fn ord(&mut self) -> Value {
        match self.count() {
            0 => return Value::Undef,
            1 => {}
            n => {
                self.warn(format!(
                    "ord() called with {n} arguments, only 1 argument expected"
                ));
                return Value::Undef;
            }
        }
        match self.arg(0) {
            Value::String(s) => {
                // OpenSCAD's strings are bytes: one with raw (invalid UTF-8) bytes is refused,
                // unless its bytes happen to form valid UTF-8.
                let bytes = crate::syntax::encode_raw(&s);
                match std::str::from_utf8(&bytes) {
                    Ok(t) => t
                        .chars()
                        .next()
                        .map_or(Value::Undef, |c| Value::Number(f64::from(u32::from(c)))),
                    Err(_) => {
                        self.warn(format!("ord() argument '{s}' is not a valid utf8 string"));
                        Value::Undef
                    }
                }
            }
            v => {
                self.warn(format!("ord() argument {} is not of type string", v.repr()));
                Value::Undef
            }
        }
    }

    /// `concat(...)`: vectors are spliced, other values appended.
    fn concat(&mut self) -> Value {
        let mut out = Vec::new();
        for i in 0..self.count() {
            match self.arg(i) {
                Value::Vector(v) => {
                    if !self.c.work(v.len(), out.len() + v.len()) {
                        return Value::Undef;
                    }
                    if out.is_empty() {
                        // A first vector that nothing else holds becomes the result's start.
                        match std::rc::Rc::try_unwrap(v) {
                            Ok(mut list) => out = std::mem::take(&mut list.0),
                            Err(v) => out.extend(v.iter().cloned()),
                        }
                    } else {
                        out.extend(v.iter().cloned())
                    }
                }
                v => out.push(v),
            }
        }
        Value::vector(out)
    }

    /// `lookup(key, [[k, v], ...])`: linear interpolation, clamped at the ends.
    fn lookup(&mut self) -> Value {
        if self.count() != 2 {
            return self.count_mismatch();
        }
        let Some(p) = self.number(0).filter(|p| p.is_finite()) else {
            // 2021.01 evaluates the argument once more for the message.
            let again = self.arg(0).repr();
            self.warn(format!(
                "lookup({again}, ...) first argument is not a number"
            ));
            return Value::Undef;
        };
        let table = self.arg(1);
        let table = table.as_vector().unwrap_or_default();
        let Some((mut low_p, mut low_v)) = table.first().and_then(vec2) else {
            return Value::Undef;
        };
        let (mut high_p, mut high_v) = (low_p, low_v);
        for (this_p, this_v) in table[1..].iter().filter_map(vec2) {
            if this_p <= p && (this_p > low_p || low_p > p) {
                (low_p, low_v) = (this_p, this_v);
            }
            if this_p >= p && (this_p < high_p || high_p < p) {
                (high_p, high_v) = (this_p, this_v);
            }
        }
        if p <= low_p {
            return Value::Number(high_v);
        }
        if p >= high_p {
            return Value::Number(low_v);
        }
        let f = (p - low_p) / (high_p - low_p);
        Value::Number(high_v * f + low_v * (1.0 - f))
    }

    /// `search(match, table[, num_returns_per_match[, index_col_num]])`, every form of 2021.01.
    fn search(&mut self) -> Value {
        let n = self.count();
        if n < 2 {
            return self.count_mismatch();
        }
        let find = self.arg(0);
        let table = self.arg(1);
        // `(unsigned int)` of the double, as GCC converts on x86-64 (-1 is 4294967295).
        let mut as_u32 = |i: usize| x86_f64_to_u32(self.number(i).unwrap_or(0.0));
        let per_match = if n > 2 { as_u32(2) } else { 1 };
        let col = if n > 3 { as_u32(3) } else { 0 };
        let found = |n: &mut u32| {
            *n += 1;
            per_match > 1 && *n >= per_match
        };
        let num = |j: usize| Value::Number(j as f64);
        let entries = table.as_vector().unwrap_or_default();
        match &find {
            Value::Number(_) => {
                let mut out = Vec::new();
                let mut count = 0;
                for (j, e) in entries.iter().enumerate() {
                    if matches_entry(&find, e, col) {
                        out.push(num(j));
                        count += 1;
                        if per_match != 0 && count >= per_match {
                            break;
                        }
                    }
                }
                Value::vector(out)
            }
            Value::String(f) => {
                let mut out = Vec::new();
                // A string table is searched by character; anything else as a vector.
                let table_chars: Option<Vec<char>> = match &table {
                    Value::String(t) => Some(t.chars().collect()),
                    _ => None,
                };
                for fc in f.chars() {
                    let mut count = 0;
                    let mut result = Vec::new();
                    let len = table_chars.as_ref().map_or(entries.len(), Vec::len);
                    for j in 0..len {
                        let hit = match &table_chars {
                            Some(t) => t[j] == fc,
                            None => {
                                let entry = entries[j].as_vector().unwrap_or_default();
                                let Some(cell) = entry.get(col as usize) else {
                                    self.warn(format!(
                                        "Invalid entry in search vector at index {j}, required number of values in the entry: {}. Invalid entry: {}",
                                        col.wrapping_add(1),
                                        entries[j].repr()
                                    ));
                                    return Value::vector(Vec::new());
                                };
                                // The first character of the cell as `str()` prints it.
                                cell.to_str().chars().next().unwrap_or('\0') == fc
                            }
                        };
                        if hit {
                            if per_match == 1 {
                                count += 1;
                                out.push(num(j));
                                break;
                            }
                            result.push(num(j));
                            if found(&mut count) {
                                break;
                            }
                        }
                    }
                    if count == 0 && table_chars.is_none() {
                        self.warn(format!("search term not found: \"{fc}\""));
                    }
                    if per_match != 1 {
                        out.push(Value::vector(result));
                    }
                }
                Value::vector(out)
            }
            Value::Vector(keys) => {
                let mut out = Vec::new();
                for key in keys.iter() {
                    let mut count = 0;
                    let mut result = Vec::new();
                    for (j, e) in entries.iter().enumerate() {
                        if matches_entry(key, e, col) {
                            if per_match == 1 {
                                count += 1;
                                out.push(num(j));
                                break;
                            }
                            result.push(num(j));
                            if found(&mut count) {
                                break;
                            }
                        }
                    }
                    if per_match != 1 || count == 0 {
                        out.push(Value::vector(result));
                    }
                }
                Value::vector(out)
            }
            _ => Value::Undef,
        }
    }

    /// `version_num([y, m, d])` = `y * 10000 + m * 100 + d`; `[y, m]` counts as day 0. Without
    /// an argument, of `version()`.
    fn version_num(&mut self) -> Value {
        let v = if self.count() == 0 {
            version()
        } else {
            self.arg(0)
        };
        let (y, m, d) = match v.as_vector() {
            Some([Value::Number(y), Value::Number(m)]) => (*y, *m, 0.0),
            Some([Value::Number(y), Value::Number(m), Value::Number(d)]) => (*y, *m, *d),
            // 2021.01 accepts any 2-vector but then reads uninitialised memory for
            // non-numbers: some number.
            Some([_, _]) => (0.0, 0.0, 0.0),
            _ => return Value::Undef,
        };
        Value::Number(y * 10000.0 + m * 100.0 + d)
    }

    /// `norm(v)`: the Euclidean length of a vector of numbers.
    fn norm(&mut self) -> Value {
        if self.count() != 1 {
            return self.count_mismatch();
        }
        let Value::Vector(v) = self.arg(0) else {
            return Value::Undef;
        };
        let mut sum = 0.0;
        for e in v.iter() {
            let Value::Number(x) = e else {
                self.warn("Incorrect arguments to norm()");
                return Value::Undef;
            };
            sum += x * x;
        }
        Value::Number(sum.sqrt())
    }

    /// `cross(a, b)`: of two 3-vectors, or the z of two 2-vectors.
    fn cross(&mut self) -> Value {
        if self.count() != 2 {
            self.warn("Invalid number of parameters for cross()");
            return Value::Undef;
        }
        let (a, b) = (self.arg(0), self.arg(1));
        let (Value::Vector(a), Value::Vector(b)) = (a, b) else {
            self.warn("Invalid type of parameters for cross()");
            return Value::Undef;
        };
        let num = |v: &Value| v.as_number().unwrap_or(0.0);
        if a.len() == 2 && b.len() == 2 {
            return Value::Number(num(&a[0]) * num(&b[1]) - num(&a[1]) * num(&b[0]));
        }
        if a.len() != 3 || b.len() != 3 {
            self.warn("Invalid vector size of parameter for cross()");
            return Value::Undef;
        }
        let mut x = [0.0; 3];
        let mut y = [0.0; 3];
        for i in 0..3 {
            let (Value::Number(p), Value::Number(q)) = (&a[i], &b[i]) else {
                self.warn("Invalid value in parameter vector for cross()");
                return Value::Undef;
            };
            if p.is_nan() || q.is_nan() {
                self.warn("Invalid value (NaN) in parameter vector for cross()");
                return Value::Undef;
            }
            if p.is_infinite() || q.is_infinite() {
                self.warn("Invalid value (INF) in parameter vector for cross()");
                return Value::Undef;
            }
            (x[i], y[i]) = (*p, *q);
        }
        Value::vector(vec![
            Value::Number(x[1] * y[2] - x[2] * y[1]),
            Value::Number(x[2] * y[0] - x[0] * y[2]),
            Value::Number(x[0] * y[1] - x[1] * y[0]),
        ])
    }
}

/// Whether a search key matches a table entry: the entry itself (for column 0) or its element
/// `col`.
fn matches_entry(key: &Value, entry: &Value, col: u32) -> bool {
    (col == 0 && equal(key, entry))
        || entry
            .as_vector()
            .and_then(|v| v.get(col as usize))
            .is_some_and(|cell| equal(key, cell))
}

/// `[x, y]` of two numbers (2021.01's `getVec2`).
fn vec2(v: &Value) -> Option<(f64, f64)> {
    match v.as_vector()? {
        [Value::Number(x), Value::Number(y)] => Some((*x, *y)),
        _ => None,
    }
}

/// Ranges with this many values or more give `""` from `chr` (2021.01's `MAX_RANGE_STEPS`).
const MAX_RANGE_STEPS: u32 = 10000;

/// Most results `rands` makes at once (OpenSCAD has no limit and runs out of memory).
const MAX_RANDS: usize = 10_000_000;

/// Appends `chr(v)`: a number's character (nothing for 0, negatives, surrogates, or past
/// U+10FFFF), the characters of a vector's or a range's elements; other values add nothing.
fn chr_into(out: &mut String, v: &Value, c: &mut dyn Caller) {
    match v {
        Value::Number(x) => {
            if *x > 0.0
                && let Some(ch) = char::from_u32(x86_f64_to_u32(*x))
                && ch != '\0'
            {
                out.push(ch);
            }
        }
        Value::Vector(v) => deep(|| {
            for e in v.iter() {
                chr_into(out, e, c);
            }
        }),
        Value::Range(r) => {
            let n = range_len(r);
            if n >= MAX_RANGE_STEPS {
                c.warn_plain(format!(
                    "Bad range parameter in for statement: too many elements ({n})."
                ));
                return;
            }
            // A zero step never reaches here (it counts as u32::MAX values).
            for i in 0..n {
                chr_into(out, &Value::Number(r.begin + r.step * f64::from(i)), c);
            }
        }
        _ => {}
    }
}

/// `version()`: `[2021, 1, 0]` (its arguments are not evaluated).
fn version() -> Value {
    Value::vector(vec![
        Value::Number(2021.0),
        Value::Number(1.0),
        Value::Number(0.0),
    ])
}

// ---------------------------------------------------------------------------------------------
// Trigonometry in degrees, exact at multiples of 30 and 45 degrees (2021.01's degree_trig.cc).

/// `M_DEG2RAD` of 2021.01 (π/180 as the literal it writes).
const DEG2RAD: f64 = 0.017_453_292_519_943_295;
/// `M_RAD2DEG` (180/π).
const RAD2DEG: f64 = 57.295_779_513_082_32;
/// sqrt(3/4).
const SQRT3_4: f64 = 0.866_025_403_784_438_6;
/// sqrt(1/3), as 2021.01 writes it (`0.57735026918962573106`, one ulp below the true value).
const SQRT1_3: f64 = 0.577_350_269_189_625_7;
/// sqrt(3).
const SQRT3: f64 = 1.732_050_807_568_877_2;
/// Beyond this the reduction to one revolution loses all precision: the result is NaN.
const TRIG_HUGE_VAL: f64 = (1u64 << 26) as f64 * 360.0 * (1u64 << 26) as f64;

/// Reduces `x` to [0, 360) as `sin_degrees`/`cos_degrees` do; `None` (a NaN result) when |x|
/// is too large for that, or infinite, or NaN.
fn reduce_360(x: f64) -> Option<f64> {
    if (0.0..360.0).contains(&x) {
        Some(x)
    } else if x < TRIG_HUGE_VAL && x > -TRIG_HUGE_VAL {
        Some(x - 360.0 * (x / 360.0).floor())
    } else {
        None
    }
}

/// `sin` of degrees.
pub(crate) fn sin_degrees(x: f64) -> f64 {
    let Some(mut x) = reduce_360(x) else {
        return f64::NAN;
    };
    let oppose = x >= 180.0;
    if oppose {
        x -= 180.0;
    }
    if x > 90.0 {
        x = 180.0 - x;
    }
    let r = if x < 45.0 {
        if x == 30.0 { 0.5 } else { (x * DEG2RAD).sin() }
    } else if x == 45.0 {
        std::f64::consts::FRAC_1_SQRT_2
    } else if x == 60.0 {
        SQRT3_4
    } else {
        ((90.0 - x) * DEG2RAD).cos()
    };
    if oppose { -r } else { r }
}

/// `cos` of degrees.
pub(crate) fn cos_degrees(x: f64) -> f64 {
    let Some(mut x) = reduce_360(x) else {
        return f64::NAN;
    };
    let mut oppose = x >= 180.0;
    if oppose {
        x -= 180.0;
    }
    if x > 90.0 {
        x = 180.0 - x;
        oppose = !oppose;
    }
    let r = if x > 45.0 {
        if x == 60.0 {
            0.5
        } else {
            ((90.0 - x) * DEG2RAD).sin()
        }
    } else if x == 45.0 {
        std::f64::consts::FRAC_1_SQRT_2
    } else if x == 30.0 {
        SQRT3_4
    } else {
        (x * DEG2RAD).cos()
    };
    if oppose { -r } else { r }
}

/// C++'s `int cycles = floor(x)` on x86-64: out of range (and NaN) gives `INT_MIN`.
fn x86_f64_to_i32(x: f64) -> i32 {
    if (-2_147_483_648.0..2_147_483_648.0).contains(&x) {
        x as i32
    } else {
        i32::MIN
    }
}

/// `tan` of degrees (±inf at odd multiples of 90).
fn tan_degrees(x: f64) -> f64 {
    let cycles = x86_f64_to_i32((x / 180.0).floor());
    let mut x = x;
    if !(0.0..180.0).contains(&x) {
        if !(x < TRIG_HUGE_VAL && x > -TRIG_HUGE_VAL) {
            return f64::NAN;
        }
        x -= 180.0 * f64::from(cycles);
    }
    let oppose = x > 90.0;
    if oppose {
        x = 180.0 - x;
    }
    let even = cycles % 2 == 0;
    let r = if x == 0.0 {
        if even { 0.0 } else { -0.0 }
    } else if x == 30.0 {
        SQRT1_3
    } else if x == 45.0 {
        1.0
    } else if x == 60.0 {
        SQRT3
    } else if x == 90.0 {
        if even {
            f64::INFINITY
        } else {
            f64::NEG_INFINITY
        }
    } else {
        (x * DEG2RAD).tan()
    };
    if oppose { -r } else { r }
}

/// `asin` in degrees, a whole number when that is exact.
fn asin_degrees(x: f64) -> f64 {
    let degs = x.asin() * RAD2DEG;
    let whole = degs.round();
    if sin_degrees(whole) == x { whole } else { degs }
}

/// `acos` in degrees, a whole number when that is exact.
fn acos_degrees(x: f64) -> f64 {
    let degs = x.acos() * RAD2DEG;
    let whole = degs.round();
    if cos_degrees(whole) == x { whole } else { degs }
}

/// `atan` in degrees, a whole number when that is exact.
fn atan_degrees(x: f64) -> f64 {
    let degs = x.atan() * RAD2DEG;
    let whole = degs.round();
    if tan_degrees(whole) == x { whole } else { degs }
}

/// `atan2(y, x)` in degrees, snapped to a whole number within 3e-14.
fn atan2_degrees(y: f64, x: f64) -> f64 {
    let degs = y.atan2(x) * RAD2DEG;
    let whole = degs.round();
    if (degs - whole).abs() < 3.0e-14 {
        whole
    } else {
        degs
    }
}

// ---------------------------------------------------------------------------------------------
// Random numbers: std::mt19937 and libstdc++'s uniform_real_distribution<double>.

thread_local! {
    /// The generator every `rands` call shares (2021.01's `deterministic_rng`), seeded with
    /// mt19937's default seed until a call passes one.
    static RNG: RefCell<Mt19937> = RefCell::new(Mt19937::new(DEFAULT_SEED));
}

/// Puts the generator of unseeded `rands` calls back to its initial state (as at the start of a
/// process), so that an evaluation does not depend on the ones before it in the same thread.
pub(crate) fn reset_rands() {
    RNG.with(|r| r.borrow_mut().seed(DEFAULT_SEED));
}

/// The seed unseeded `rands` start from (OpenSCAD uses the time and process id).
const DEFAULT_SEED: u32 = 5489;

/// The 32-bit Mersenne Twister (`std::mt19937`).
struct Mt19937 {
    state: [u32; 624],
    index: usize,
}

impl Mt19937 {
    fn new(seed: u32) -> Self {
        let mut m = Mt19937 {
            state: [0; 624],
            index: 624,
        };
        m.seed(seed);
        m
    }

    fn seed(&mut self, seed: u32) {
        self.state[0] = seed;
        for i in 1..624 {
            let prev = self.state[i - 1];
            self.state[i] = 1_812_433_253u32
                .wrapping_mul(prev ^ (prev >> 30))
                .wrapping_add(i as u32);
        }
        self.index = 624;
    }

    fn twist(&mut self) {
        for i in 0..624 {
            let y = (self.state[i] & 0x8000_0000) | (self.state[(i + 1) % 624] & 0x7fff_ffff);
            let mut v = self.state[(i + 397) % 624] ^ (y >> 1);
            if y & 1 != 0 {
                v ^= 0x9908_b0df;
            }
            self.state[i] = v;
        }
        self.index = 0;
    }

    fn next_u32(&mut self) -> u32 {
        if self.index >= 624 {
            self.twist();
        }
        let mut y = self.state[self.index];
        self.index += 1;
        y ^= y >> 11;
        y ^= (y << 7) & 0x9d2c_5680;
        y ^= (y << 15) & 0xefc6_0000;
        y ^ (y >> 18)
    }

    /// libstdc++'s `generate_canonical<double, 53>`: two draws, `(a + b·2³²) / 2⁶⁴` in double
    /// arithmetic, kept below 1.
    fn canonical(&mut self) -> f64 {
        let a = f64::from(self.next_u32());
        let b = f64::from(self.next_u32());
        let r = (a + b * 4_294_967_296.0) / 18_446_744_073_709_551_616.0;
        if r >= 1.0 {
            1.0 - f64::EPSILON / 2.0
        } else {
            r
        }
    }
}

/// `frexp`: `v = m · 2^e` with 0.5 ≤ |m| < 1 (`(v, 0)` for 0, infinities and NaN).
fn frexp(v: f64) -> (f64, i32) {
    if v == 0.0 || !v.is_finite() {
        return (v, 0);
    }
    let bits = v.to_bits();
    let exp = ((bits >> 52) & 0x7ff) as i32;
    if exp == 0 {
        // Subnormal: scale into the normal range first.
        let (m, e) = frexp(v * 18_014_398_509_481_984.0); // 2^54
        return (m, e - 54);
    }
    let m = f64::from_bits((bits & !(0x7ffu64 << 52)) | (1022u64 << 52));
    (m, exp - 1022)
}

/// The seed 2021.01 derives from a double: Python's numeric hash modulo 2³¹−1, in 32-bit
/// unsigned arithmetic (`hash_floating_point` in linalg.cc).
fn hash_floating_point(v: f64) -> u32 {
    const BITS: i32 = 31;
    const MODULUS: u32 = (1 << BITS) - 1;
    const INF: u32 = 314_159;
    if v.is_infinite() {
        return if v > 0.0 { INF } else { INF.wrapping_neg() };
    }
    if v.is_nan() {
        return 0;
    }
    let (mut m, mut e) = frexp(v);
    let mut sign = 1u32;
    if m < 0.0 {
        sign = u32::MAX; // -1
        m = -m;
    }
    let mut x: u32 = 0;
    while m != 0.0 {
        x = ((x << 28) & MODULUS) | (x >> (BITS - 28));
        m *= 268_435_456.0; // 2^28
        e -= 28;
        let y = m as u32;
        m -= f64::from(y);
        x += y;
        if x >= MODULUS {
            x -= MODULUS;
        }
    }
    let e = if e >= 0 {
        e % BITS
    } else {
        BITS - 1 - ((-1 - e) % BITS)
    } as u32;
    x = ((x << e) & MODULUS) | (x >> (BITS as u32 - e));
    x.wrapping_mul(sign)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn args(values: &[Value]) -> Vec<Arg> {
        values
            .iter()
            .map(|v| Arg {
                name: None,
                value: v.clone(),
            })
            .collect()
    }

    fn n(x: f64) -> Value {
        Value::Number(x)
    }

    /// `name(values...)` printed, with its warnings.
    fn run(name: &str, values: &[Value]) -> (String, Vec<String>) {
        let mut w = Vec::new();
        let v = call(name, &args(values), &mut w).map_or("<none>".into(), |v| v.repr());
        (v, w)
    }

    fn rands(min: f64, max: f64, count: f64, seed: f64) -> String {
        run("rands", &[n(min), n(max), n(count), n(seed)]).0
    }

    #[test]
    fn rands_matches_openscad_sequences() {
        // From `openscad -o x.echo` (2021.01).
        assert_eq!(rands(0.0, 1.0, 2.0, 42.0), "[0.796543, 0.183435]");
        assert_eq!(rands(0.0, 1.0, 3.0, 0.0), "[0.592845, 0.844266, 0.857946]");
        assert_eq!(
            rands(5.0, 10.0, 4.0, 7.0),
            "[6.1367, 6.59486, 9.89111, 7.27792]"
        );
        assert_eq!(
            rands(10.0, 5.0, 4.0, 7.0),
            "[6.1367, 6.59486, 9.89111, 7.27792]"
        );
        assert_eq!(rands(0.0, 1.0, 2.0, 1.5), "[0.7768, 0.0249309]");
        assert_eq!(rands(0.0, 1.0, 2.0, -1.0), "[0.111607, 0.562693]");
        assert_eq!(
            rands(-100.0, 100.0, 3.0, 123456789.0),
            "[98.1298, -97.3691, 44.7731]"
        );
        assert_eq!(rands(0.0, 1.0, 2.0, 1e20), "[0.263902, 0.6545]");
        assert_eq!(rands(0.0, 1.0, 2.0, f64::INFINITY), "[0.0776717, 0.997662]");
        assert_eq!(
            rands(0.0, 1.0, 2.0, f64::NEG_INFINITY),
            "[0.458262, 0.925352]"
        );
        assert_eq!(rands(0.0, 1.0, 2.0, f64::NAN), "[0.592845, 0.844266]");
        assert_eq!(rands(0.0, 1.0, 2.0, 0.1), "[0.855521, 0.678363]");
        assert_eq!(rands(0.0, 1.0, 2.0, -0.1), "[0.00170276, 0.360636]");
        assert_eq!(rands(0.0, 1.0, 2.0, 1e-300), "[0.238691, 0.371707]");
        assert_eq!(rands(0.0, 1.0, -2.0, 42.0), "[0.796543, 0.183435]");
        assert_eq!(rands(0.0, 1.0, 2.5, 42.0), "[0.796543, 0.183435]");
        assert_eq!(rands(0.0, 1.0, 0.0, 42.0), "[]");
        assert_eq!(rands(3.0, 3.0, 2.0, 42.0), "[3, 3]");
    }

    #[test]
    fn rands_without_seed_continues_the_sequence() {
        reset_rands();
        let (fresh, _) = run("rands", &[n(0.0), n(1.0), n(3.0)]);
        assert_eq!(fresh, rands(0.0, 1.0, 3.0, f64::from(DEFAULT_SEED)));
        let both = rands(0.0, 1.0, 2.0, 42.0);
        let first = rands(0.0, 1.0, 1.0, 42.0);
        let (second, _) = run("rands", &[n(0.0), n(1.0), n(1.0)]);
        assert_eq!(
            both,
            format!(
                "[{}, {}]",
                &first[1..first.len() - 1],
                &second[1..second.len() - 1]
            )
        );
    }

    #[test]
    fn rands_infinite_arguments() {
        let (v, w) = run("rands", &[n(0.0), n(f64::INFINITY), n(1.0), n(42.0)]);
        assert_eq!(v, "[7.1597e+307]");
        assert_eq!(w[0], "rands() range max cannot be infinite");
        assert!(w[1].starts_with("resetting to 8988465674311578540726371186585217839903"));
        assert!(w[1].ends_with("2062429184.000000"));
        let (v, w) = run("rands", &[n(0.0), n(1.0), n(f64::INFINITY), n(42.0)]);
        assert_eq!(v, "[0.796543]");
        assert_eq!(
            w,
            [
                "rands() cannot create an infinite number of results",
                "resetting number of results to 1"
            ]
        );
        let mut w = Vec::new();
        let v = call("rands", &args(&[n(0.0), n(1.0), n(1e300)]), &mut w);
        assert_eq!(
            v.as_ref().and_then(Value::as_vector).map(<[Value]>::len),
            Some(MAX_RANDS)
        );
        assert_eq!(
            w,
            ["rands() cannot create 1e+300 results, limited to 10000000"]
        );
    }

    #[test]
    fn seed_hash() {
        assert_eq!(hash_floating_point(0.0), 0);
        assert_eq!(hash_floating_point(42.0), 42);
        assert_eq!(hash_floating_point(-1.0), u32::MAX);
        assert_eq!(hash_floating_point(f64::INFINITY), 314_159);
        // Python: hash(1.5) == 1073741825 (2^30 + 1) with a 31-bit modulus.
        assert_eq!(hash_floating_point(1.5), 1_073_741_825);
        assert_eq!(hash_floating_point(5e-324), hash_floating_point(5e-324));
        assert_eq!(frexp(8.0), (0.5, 4));
        assert_eq!(frexp(-3.0), (-0.75, 2));
        assert_eq!(frexp(5e-324), (0.5, -1073));
    }

    #[test]
    fn mt19937_reference_value() {
        // The C++ standard requires the 10000th output of a default-seeded mt19937.
        let mut m = Mt19937::new(5489);
        let mut last = 0;
        for _ in 0..10000 {
            last = m.next_u32();
        }
        assert_eq!(last, 4_123_659_995);
    }

    #[test]
    fn trig_is_exact_at_special_angles() {
        for (deg, s) in [
            (0.0, 0.0),
            (30.0, 0.5),
            (90.0, 1.0),
            (150.0, 0.5),
            (180.0, 0.0),
        ] {
            assert_eq!(sin_degrees(deg), s, "sin {deg}");
        }
        assert_eq!(sin_degrees(-30.0), -0.5);
        assert_eq!(sin_degrees(750.0), 0.5);
        assert_eq!(cos_degrees(60.0), 0.5);
        assert_eq!(cos_degrees(90.0), 0.0);
        assert_eq!(cos_degrees(120.0), -0.5);
        assert_eq!(cos_degrees(-60.0), 0.5);
        assert_eq!(tan_degrees(45.0), 1.0);
        assert_eq!(tan_degrees(90.0), f64::INFINITY);
        assert_eq!(tan_degrees(-90.0), f64::NEG_INFINITY);
        assert_eq!(tan_degrees(270.0), f64::NEG_INFINITY);
        assert_eq!(tan_degrees(135.0), -1.0);
        assert_eq!(asin_degrees(0.5), 30.0);
        assert_eq!(acos_degrees(0.5), 60.0);
        assert_eq!(atan_degrees(1.0), 45.0);
        assert_eq!(atan2_degrees(1.0, 1.0), 45.0);
        assert_eq!(atan2_degrees(-0.0, -1.0), -180.0);
        for x in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY, 1e300, -1e300] {
            assert!(sin_degrees(x).is_nan());
            assert!(cos_degrees(x).is_nan());
            assert!(tan_degrees(x).is_nan());
        }
        // 2021.01 overflows `int cycles` here; the result is what it prints.
        assert_eq!(
            crate::eval::value::fmt_number(tan_degrees(1e17)),
            "-4.30594"
        );
    }

    #[test]
    fn argument_counts_and_types() {
        assert_eq!(
            run("abs", &[]),
            (
                "undef".into(),
                vec!["abs() number of parameters does not match".into()]
            )
        );
        assert_eq!(
            run("sqrt", &[Value::string("x")]),
            (
                "undef".into(),
                vec!["sqrt() parameter could not be converted".into()]
            )
        );
        assert_eq!(run("ord", &[]), ("undef".into(), vec![]));
        assert_eq!(run("str", &[]).0, "\"\"");
        assert_eq!(run("nosuch", &[]).0, "<none>");
        assert_eq!(run("parent_module", &[]).0, "<none>");
        assert_eq!(run("version", &[n(1.0)]).0, "[2021, 1, 0]");
        assert_eq!(run("version_num", &[]).0, "2.02101e+7");
    }

    #[test]
    fn named_arguments_are_positional() {
        let mut w = Vec::new();
        let a = vec![Arg {
            name: Some("x".into()),
            value: n(30.0),
        }];
        assert_eq!(
            call("sin", &a, &mut w).map(|v| v.repr()),
            Some("0.5".into())
        );
    }

    #[test]
    fn chr_conversions() {
        assert_eq!(run("chr", &[n(4294967361.0)]).0, "\"A\"");
        assert_eq!(run("chr", &[n(55296.0)]).0, "\"\"");
        assert_eq!(run("chr", &[n(1e300)]).0, "\"\"");
        assert_eq!(run("chr", &[n(f64::NAN)]).0, "\"\"");
        let r = Value::Range(
            crate::eval::value::Range {
                begin: 0.0,
                step: 1.0,
                end: 20000.0,
            }
            .into(),
        );
        assert_eq!(
            run("chr", &[r]),
            (
                "\"\"".into(),
                vec!["Bad range parameter in for statement: too many elements (20001).".into()]
            )
        );
        let r = Value::Range(
            crate::eval::value::Range {
                begin: 65.0,
                step: 0.0,
                end: 70.0,
            }
            .into(),
        );
        assert_eq!(run("chr", &[r]).1.len(), 1);
    }

    #[test]
    fn deep_vectors_are_fast_and_do_not_overflow() {
        let mut v = n(65.0);
        for _ in 0..200_000 {
            v = Value::vector(vec![v]);
        }
        let pair = Value::vector(vec![v.clone(), v.clone()]);
        let mut w = Vec::new();
        assert_eq!(run("chr", std::slice::from_ref(&v)).0, "\"A\"");
        let max = call("max", &args(std::slice::from_ref(&pair)), &mut w);
        assert!(max.is_some_and(|m| equal(&m, &v)));
        assert_eq!(run("search", &[pair.clone(), pair.clone()]).0, "[0, 0]");
        assert!(w.is_empty());
        drop(pair);
        // Value's own drop recurses; take the nest apart from the outside.
        while let Value::Vector(rc) = v {
            v = std::rc::Rc::try_unwrap(rc)
                .map_or(Value::Undef, |mut e| e.pop().unwrap_or_default());
        }
    }

    /// Records the order in which a built-in reads its arguments and warns.
    struct Recorder {
        values: Vec<Value>,
        log: Vec<String>,
    }

    impl Caller for Recorder {
        fn arg_count(&self) -> usize {
            self.values.len()
        }

        fn arg(&mut self, i: usize) -> Value {
            self.log.push(format!("arg {i}"));
            self.values.get(i).cloned().unwrap_or_default()
        }

        fn warn(&mut self, msg: String) {
            self.log.push(msg);
        }
    }

    fn reads(name: &str, values: &[Value]) -> Vec<String> {
        let mut r = Recorder {
            values: values.to_vec(),
            log: Vec::new(),
        };
        let _ = call_lazy(name, &mut r);
        r.log
    }

    #[test]
    fn arguments_are_read_as_2021_01_reads_them() {
        let s = Value::string("a");
        assert_eq!(
            reads("abs", &[n(1.0), n(2.0)]),
            ["abs() number of parameters does not match"]
        );
        assert_eq!(reads("sin", &[n(1.0)]), ["arg 0"]);
        assert_eq!(
            reads("pow", &[s.clone(), n(2.0)]),
            ["arg 0", "arg 1", "pow() parameter could not be converted"]
        );
        assert_eq!(
            reads("log", &[s.clone(), n(2.0)]),
            ["arg 0", "log() parameter could not be converted"]
        );
        assert_eq!(
            reads("max", &[n(1.0), s.clone(), n(3.0)]),
            ["arg 0", "arg 1", "max() parameter could not be converted"]
        );
        assert_eq!(
            reads("max", &[s.clone(), n(1.0)]),
            ["arg 0", "max() parameter could not be converted"]
        );
        assert_eq!(
            reads("lookup", &[s.clone(), v(&[])]),
            [
                "arg 0",
                "arg 0",
                "lookup(\"a\", ...) first argument is not a number"
            ]
        );
        let log = reads("rands", &[n(f64::INFINITY), s.clone(), n(1.0)]);
        assert_eq!(log[..2], ["arg 0", "rands() range min cannot be infinite"]);
        assert!(log[2].starts_with("resetting to -8988"));
        assert_eq!(log[3..], ["arg 1"]);
        assert_eq!(reads("version", &[n(1.0)]), Vec::<String>::new());
        assert_eq!(
            reads("ord", &[s.clone(), s.clone()]),
            ["ord() called with 2 arguments, only 1 argument expected"]
        );
        assert_eq!(
            reads("cross", &[n(1.0)]),
            ["Invalid number of parameters for cross()"]
        );
        let big = Value::Range(
            crate::eval::value::Range {
                begin: 0.0,
                step: 1.0,
                end: 1e6,
            }
            .into(),
        );
        assert_eq!(
            reads("chr", &[n(65.0), big, n(66.0)]),
            [
                "arg 0",
                "arg 1",
                "Bad range parameter in for statement: too many elements (1000001).",
                "arg 2"
            ]
        );
        assert_eq!(
            reads("search", &[s.clone(), s, n(0.0), n(0.0)]),
            ["arg 0", "arg 1", "arg 2", "arg 3"]
        );
    }

    fn v(items: &[Value]) -> Value {
        Value::vector(items.to_vec())
    }
}
