//! The transforms (`translate`, `rotate`, `scale`, `mirror`, `multmatrix`, `color`): each
//! call's matrix or colour, computed term by term as 2021.01 computes it (with Eigen), and its
//! warnings.

use super::args::{Bound, get_vec3_or};
use crate::diag::Span;
use crate::eval::builtins::{Arg, cos_degrees as cos_deg, sin_degrees as sin_deg};
use crate::eval::color::parse_color;
use crate::eval::interp::Interp;
use crate::eval::node::{IDENTITY, Matrix, NodeKind};
use crate::eval::value::Value;

/// The translation by `v`.
fn translation(v: [f64; 3]) -> Matrix {
    let mut m = IDENTITY;
    m[0][3] = v[0];
    m[1][3] = v[1];
    m[2][3] = v[2];
    m
}

/// The 3x3 matrix `m3` in a 4x4 one.
fn mat3(m3: [[f64; 3]; 3]) -> Matrix {
    let mut m = IDENTITY;
    for i in 0..3 {
        for j in 0..3 {
            m[i][j] = m3[i][j];
        }
    }
    m
}

/// What OpenSCAD's `node->matrix.rotate(M)` makes of the 3x3 rotation `M`: the identity times
/// `M` (Eigen's product, every term summed), so a NaN anywhere in a column of `M` fills that
/// column, and a zero's sign is that of the sum of the zero terms.
fn rotated_identity(m3: [[f64; 3]; 3]) -> Matrix {
    let mut out = [[0.0; 3]; 3];
    for (i, row) in out.iter_mut().enumerate() {
        let unit = |k: usize| if k == i { 1.0 } else { 0.0 };
        for (j, e) in row.iter_mut().enumerate() {
            *e = unit(0) * m3[0][j] + unit(1) * m3[1][j] + unit(2) * m3[2][j];
        }
    }
    mat3(out)
}

/// `rotate([x, y, z])` as 2021.01 builds it: about X, then Y, then Z, from the product Rz·Ry·Rx
/// written out term by term, its sines and cosines taken even of a NaN or infinite angle (they
/// are NaN then). An element that is not a number keeps the angle read before it (2021.01 reads
/// z, y, x into one variable, starting at 0); a missing z or y is 0.
fn rotation_xyz(items: &[Value]) -> Matrix {
    let (mut sx, mut sy, mut sz) = (0.0, 0.0, 0.0);
    let (mut cx, mut cy, mut cz) = (1.0, 1.0, 1.0);
    let n = items.len();
    if n > 0 {
        let mut a = 0.0;
        let mut read = |i: usize| {
            if let Some(x) = items[i].as_number() {
                a = x;
            }
            (sin_deg(a), cos_deg(a))
        };
        if n >= 3 {
            (sz, cz) = read(2);
        }
        if n >= 2 {
            (sy, cy) = read(1);
        }
        (sx, cx) = read(0);
    }
    rotated_identity([
        [cy * cz, cz * sx * sy - cx * sz, cx * cz * sy + sx * sz],
        [cy * sz, cx * cz + sx * sy * sz, -cz * sx + cx * sy * sz],
        [-sy, cy * sx, cx * cy],
    ])
}

/// `rotate(a, v)`: `a` degrees about the axis `v`, dividing by |v| as little as possible (as
/// OpenSCAD's `angle_axis_degrees`); a zero or NaN axis gives the identity.
fn rotation_axis(a: f64, v: [f64; 3]) -> Matrix {
    let s = sin_deg(a);
    let c = cos_deg(a);
    let m = v[0] * v[0] + v[1] * v[1] + v[2] * v[2];
    if m.is_nan() || m <= 0.0 {
        return rotated_identity([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]);
    }
    let k = (1.0 - c) / m;
    let cv = [v[0] * k, v[1] * k, v[2] * k];
    let n = m.sqrt();
    let us = [v[0] / n * s, v[1] / n * s, v[2] / n * s];
    rotated_identity([
        [cv[0] * v[0] + c, cv[1] * v[0] - us[2], cv[2] * v[0] + us[1]],
        [cv[0] * v[1] + us[2], cv[1] * v[1] + c, cv[2] * v[1] - us[0]],
        [cv[0] * v[2] - us[1], cv[1] * v[2] + us[0], cv[2] * v[2] + c],
    ])
}

/// The axis `rotate(a, v)` uses, read as 2021.01's `getVec3(x, y, z, 0)` reads it into
/// (0, 0, 1); the flag says whether the conversion succeeded.
fn rotation_axis_of(v: &Value) -> ([f64; 3], bool) {
    let mut axis = [0.0, 0.0, 1.0];
    let ok = get_vec3_or(v, &mut axis, 0.0);
    (axis, ok)
}

impl Interp<'_> {
    /// `translate(v)`.
    pub(super) fn translate(
        &mut self,
        a: &[Arg],
        positional: &'static [&'static str],
        span: Span,
    ) -> NodeKind {
        let b = Bound::new(a, positional);
        let vv = b.get("v");
        let mut t = [0.0; 3];
        let ok = get_vec3_or(&vv, &mut t, 0.0) && t.iter().all(|x| x.is_finite());
        if !ok {
            self.warn(
                format!(
                    "Unable to convert translate({}) parameter to a vec3 or vec2 of numbers",
                    vv.repr()
                ),
                span,
            );
        }
        NodeKind::Transform(Box::new(if ok { translation(t) } else { IDENTITY }))
    }

    /// `rotate(a, v)`.
    pub(super) fn rotate(
        &mut self,
        a: &[Arg],
        positional: &'static [&'static str],
        span: Span,
    ) -> NodeKind {
        // As 2021.01's TransformModule: a vector `a` is [x, y, z] angles (and `v` is
        // ignored); anything else is an angle about `v`, 0 if it is not a finite number.
        let b = Bound::new(a, positional);
        let av = b.get("a");
        let vv = b.get("v");
        let m = if let Value::Vector(items) = &av {
            let ok = items.len() <= 3
                && items
                    .iter()
                    .all(|x| x.as_number().is_some_and(f64::is_finite));
            let warning = match (ok, vv.is_undef()) {
                (true, true) => None,
                (true, false) => Some(format!(
                    "When parameter a is supplied as vector, v is ignored rotate(a={}, v={})",
                    av.repr(),
                    vv.repr()
                )),
                (false, true) => Some(format!(
                    "Problem converting rotate(a={}) parameter",
                    av.repr()
                )),
                (false, false) => Some(format!(
                    "Problem converting rotate(a={}, v={}) parameter",
                    av.repr(),
                    vv.repr()
                )),
            };
            if let Some(w) = warning {
                self.warn(w, span);
            }
            rotation_xyz(items)
        } else {
            let angle = av.as_number().filter(|x| x.is_finite());
            let (axis, axis_ok) = rotation_axis_of(&vv);
            let warning = if !vv.is_undef() && !axis_ok {
                Some(match angle {
                    Some(_) => {
                        format!("Problem converting rotate(..., v={}) parameter", vv.repr())
                    }
                    None => format!(
                        "Problem converting rotate(a={}, v={}) parameter",
                        av.repr(),
                        vv.repr()
                    ),
                })
            } else if angle.is_none() {
                Some(format!(
                    "Problem converting rotate(a={}) parameter",
                    av.repr()
                ))
            } else {
                None
            };
            if let Some(w) = warning {
                self.warn(w, span);
            }
            rotation_axis(angle.unwrap_or(0.0), axis)
        };
        NodeKind::Transform(Box::new(m))
    }

    /// `scale(v)`.
    pub(super) fn scale(
        &mut self,
        a: &[Arg],
        positional: &'static [&'static str],
        span: Span,
    ) -> NodeKind {
        let b = Bound::new(a, positional);
        let v = b.get("v");
        let mut s = [1.0; 3];
        if !get_vec3_or(&v, &mut s, 1.0) {
            match v.as_number() {
                Some(x) => s = [x; 3],
                None => self.warn(
                    format!(
                        "Unable to convert scale({}) parameter to a number, a vec3 or vec2 of numbers or a number",
                        v.repr()
                    ),
                    span,
                ),
            }
        }
        // Eigen's `scale`: the identity times diag(s), so 0 · inf gives NaN.
        let mut m = IDENTITY;
        for row in m.iter_mut().take(3) {
            for (j, e) in row.iter_mut().take(3).enumerate() {
                *e *= s[j];
            }
        }
        NodeKind::Transform(Box::new(m))
    }

    /// `mirror(v)`.
    pub(super) fn mirror(
        &mut self,
        a: &[Arg],
        positional: &'static [&'static str],
        span: Span,
    ) -> NodeKind {
        let b = Bound::new(a, positional);
        let vv = b.get("v");
        let mut v = [1.0, 0.0, 0.0];
        if !get_vec3_or(&vv, &mut v, 0.0) {
            self.warn(
                format!(
                    "Unable to convert mirror({}) parameter to a vec3 or vec2 of numbers",
                    vv.repr()
                ),
                span,
            );
        }
        if v == [0.0; 3] {
            NodeKind::Transform(Box::new(IDENTITY))
        } else {
            // I - 2 v vᵀ / |v|² (no square root: exact zeros stay exact; an infinite
            // or NaN element makes NaNs).
            let l2 = v[0] * v[0] + v[1] * v[1] + v[2] * v[2];
            let mut m3 = [[0.0; 3]; 3];
            for (i, row) in m3.iter_mut().enumerate() {
                for (j, e) in row.iter_mut().enumerate() {
                    let d = if i == j { 1.0 } else { 0.0 };
                    *e = d - 2.0 * v[i] * v[j] / l2;
                }
            }
            NodeKind::Transform(Box::new(mat3(m3)))
        }
    }

    /// `multmatrix(m)`.
    pub(super) fn multmatrix(
        &mut self,
        a: &[Arg],
        positional: &'static [&'static str],
    ) -> NodeKind {
        let b = Bound::new(a, positional);
        let mut m = IDENTITY;
        if let Some(rows) = b.get("m").as_vector() {
            for (i, row) in rows.iter().take(4).enumerate() {
                if let Some(cols) = row.as_vector() {
                    for (j, c) in cols.iter().take(4).enumerate() {
                        if let Some(x) = c.as_number() {
                            m[i][j] = x;
                        }
                    }
                }
            }
        }
        // Divided by m[3][3] whenever it is not 1, even 0 or NaN (as 2021.01).
        if m[3][3] != 1.0 {
            let w = m[3][3];
            for row in &mut m {
                for x in row.iter_mut() {
                    *x /= w;
                }
            }
        }
        NodeKind::Transform(Box::new(m))
    }

    /// `color(c, alpha)`.
    pub(super) fn color(
        &mut self,
        a: &[Arg],
        positional: &'static [&'static str],
        span: Span,
    ) -> NodeKind {
        // As 2021.01's ColorModule: a vector gives four floats (`toDouble`: 0 for what
        // is not a number, 1 past its end), each outside [0, 1] warned about; a name
        // is looked up in lower case.
        let b = Bound::new(a, positional);
        let mut c = [-1.0, -1.0, -1.0, 1.0];
        let float = |x: f64| f64::from(x as f32);
        match b.get("c") {
            Value::Vector(items) => {
                for (i, slot) in c.iter_mut().enumerate() {
                    *slot = items
                        .get(i)
                        .map_or(1.0, |v| float(v.as_number().unwrap_or(0.0)));
                    if *slot > 1.0 || *slot < 0.0 {
                        self.warn(
                            format!(
                                "color() expects numbers between 0.0 and 1.0. Value of {:.1} is out of range",
                                *slot
                            ),
                            span,
                        );
                    }
                }
            }
            Value::String(s) => match parse_color(&s) {
                Some(rgba) => c = rgba,
                None => {
                    self.warn(
                        format!("Unable to parse color \"{}\"", s.to_ascii_lowercase()),
                        span,
                    );
                    self.note_plain("Please see https://en.wikipedia.org/wiki/Web_colors");
                }
            },
            _ => {}
        }
        if let Some(alpha) = b.num("alpha") {
            c[3] = float(alpha);
        }
        NodeKind::Color(c)
    }
}
