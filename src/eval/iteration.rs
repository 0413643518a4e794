//! What a `for` iterates over (of a comprehension or a module), and OpenSCAD's count of a
//! range's elements.

use std::rc::Rc;

use super::value::{List, Range, Value};

/// What a `for` iterates over, without copying a vector.
pub(crate) enum Iteration {
    /// A vector's elements.
    Vector(Rc<List>),
    /// A range and its element count.
    Range(Range, u64),
    /// Explicit values.
    Values(Vec<Value>),
}

impl Iteration {
    /// Number of iterations.
    pub(crate) fn len(&self) -> usize {
        match self {
            Iteration::Vector(v) => v.len(),
            Iteration::Range(_, n) => *n as usize,
            Iteration::Values(v) => v.len(),
        }
    }

    /// The `i`-th value.
    pub(crate) fn get(&self, i: usize) -> Value {
        match self {
            Iteration::Vector(v) => v[i].clone(),
            // OpenSCAD starts at `begin` itself (an infinite step would make 0·inf = NaN).
            Iteration::Range(r, _) if i == 0 => Value::Number(r.begin),
            Iteration::Range(r, _) => Value::Number(r.begin + i as f64 * r.step),
            Iteration::Values(v) => v[i].clone(),
        }
    }
}

/// OpenSCAD's element count of a range (`RangeType::numValues`, a 32-bit count): none when the
/// step points away from the end or a value is NaN; one when begin equals end or the step is
/// infinite; the 32-bit maximum when an end is infinite or the step is zero; else
/// `floor((end - begin) / step) + 1`.
pub fn range_len(r: &Range) -> u64 {
    const MAX: u64 = u32::MAX as u64;
    let (b, s, e) = (r.begin, r.step, r.end);
    if b.is_nan() || s.is_nan() || e.is_nan() {
        return 0;
    }
    if (s < 0.0 && b < e) || (s >= 0.0 && b > e) {
        return 0;
    }
    if s == 0.0 && b == e {
        return 0;
    }
    if b == e || s.is_infinite() {
        return 1;
    }
    if b.is_infinite() || e.is_infinite() || s == 0.0 {
        return MAX;
    }
    // nextafter absorbs the rounding error of the division ([0:0.1:0.3] has 4 values).
    let steps = ((e - b) / s).next_up().floor();
    if steps >= MAX as f64 {
        MAX
    } else {
        steps as u64 + 1
    }
}
