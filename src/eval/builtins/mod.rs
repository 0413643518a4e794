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
//!
//! The functions are split by family: `math` (numbers and vectors of numbers), `trig`
//! (trigonometry in degrees), `lists` (strings, lists, `search`, `lookup`, `version`),
//! `rands` (2021.01's random numbers).

mod lists;
mod math;
mod rands;
#[cfg(test)]
mod tests;
pub(crate) mod trig;

pub(crate) use rands::reset_rands;
pub(crate) use trig::{cos_degrees, sin_degrees};

use lists::version;
use trig::{acos_degrees, asin_degrees, atan_degrees, atan2_degrees, tan_degrees};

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
#[cfg_attr(not(feature = "internals"), allow(dead_code))] // used by the tests only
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
}
