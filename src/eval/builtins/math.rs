//! `log`, `min`, `max`, `norm`, `cross`.

use super::super::ops::cmp_less;
use super::super::value::Value;
use super::Call;

impl Call<'_> {
    /// `log(x)` (base 10) or `log(b, x)`, computed as `ln(x) / ln(b)` like OpenSCAD.
    pub(super) fn log(&mut self) -> Value {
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
    pub(super) fn min_max(&mut self, is_min: bool) -> Value {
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

    /// `norm(v)`: the Euclidean length of a vector of numbers.
    pub(super) fn norm(&mut self) -> Value {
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
    pub(super) fn cross(&mut self) -> Value {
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
