//! Strings and lists: `len`, `chr`, `ord`, `concat`, `lookup`, `search`, `version`,
//! `version_num`.

use super::super::ops::{deep, equal, range_len, x86_f64_to_u32};
use super::super::value::{Value, string_len};
use super::{Call, Caller};

impl Call<'_> {
    /// `len(v)`: elements of a vector or code points of a string.
    pub(super) fn len(&mut self) -> Value {
        if self.count() != 1 {
            return self.count_mismatch();
        }
        match self.arg(0) {
            Value::Vector(v) => Value::Number(v.len() as f64),
            Value::String(s) => Value::Number(string_len(&s) as f64),
            _ => self.not_converted(),
        }
    }

    /// `chr(...)`: the characters of all arguments.
    pub(super) fn chr(&mut self) -> Value {
        let mut s = String::new();
        for i in 0..self.count() {
            let v = self.arg(i);
            chr_into(&mut s, &v, self.c);
        }
        Value::string(&s)
    }

    /// `ord(s)`: the code point of the first character.
    pub(super) fn ord(&mut self) -> Value {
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
    pub(super) fn concat(&mut self) -> Value {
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
    pub(super) fn lookup(&mut self) -> Value {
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
    pub(super) fn search(&mut self) -> Value {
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
    pub(super) fn version_num(&mut self) -> Value {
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
pub(super) fn version() -> Value {
    Value::vector(vec![
        Value::Number(2021.0),
        Value::Number(1.0),
        Value::Number(0.0),
    ])
}
