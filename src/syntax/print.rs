//! Printing expressions the way OpenSCAD 2021.01 prints them: in `-o x.ast`, in assertion
//! messages and for function values (`function(x) (x * 2)`): every binary and ternary operation
//! in parentheses, numbers with 6 significant digits.

use std::fmt::Write;

use super::ast::*;

/// Formats a number as OpenSCAD prints it: 6 significant digits, trailing zeros trimmed,
/// exponent form (`1e+6`, `1e-7`) when the decimal exponent is below -5 or above 5; `inf`,
/// `-inf`, `nan`; zero (either sign) prints as `0`.
pub fn number(v: f64) -> String {
    let mut s = String::new();
    write_number(&mut s, v);
    s
}

/// [`number`] into a buffer.
pub fn write_number(out: &mut String, v: f64) {
    if v.is_nan() {
        out.push_str("nan");
        return;
    }
    if v.is_infinite() {
        out.push_str(if v > 0.0 { "inf" } else { "-inf" });
        return;
    }
    if v == 0.0 {
        out.push('0');
        return;
    }
    // Six significant digits, ties rounded away from zero as double-conversion's
    // `ToPrecision` does (Rust's formatting rounds ties to even). 40 digits are exact enough to
    // see a tie.
    let exact = format!("{:.40e}", v.abs());
    let (mant, exp) = exact.split_once('e').unwrap_or((&exact, "0"));
    let mut exp: i32 = exp.parse().unwrap_or(0);
    let digits: Vec<u8> = mant.bytes().filter(u8::is_ascii_digit).collect();
    let mut sig: u32 = digits[..6]
        .iter()
        .fold(0, |a, d| a * 10 + u32::from(d - b'0'));
    if digits.get(6).is_some_and(|&d| d >= b'5') {
        sig += 1;
        if sig == 1_000_000 {
            sig = 100_000;
            exp += 1;
        }
    }
    let mut ds = sig.to_string().into_bytes();
    while ds.len() > 1 && ds.last() == Some(&b'0') {
        ds.pop();
    }
    let ds = String::from_utf8(ds).unwrap_or_default();
    if v < 0.0 {
        out.push('-');
    }
    if -6 < exp && exp < 6 {
        if exp < 0 {
            out.push_str("0.");
            for _ in 0..(-exp - 1) {
                out.push('0');
            }
            out.push_str(&ds);
        } else {
            let int_len = exp as usize + 1;
            if ds.len() <= int_len {
                out.push_str(&ds);
                for _ in ds.len()..int_len {
                    out.push('0');
                }
            } else {
                out.push_str(&ds[..int_len]);
                out.push('.');
                out.push_str(&ds[int_len..]);
            }
        }
    } else {
        out.push_str(&ds[..1]);
        if ds.len() > 1 {
            out.push('.');
            out.push_str(&ds[1..]);
        }
        let sign = if exp < 0 { '-' } else { '+' };
        let _ = write!(out, "e{sign}{}", exp.abs());
    }
}

/// A string literal as OpenSCAD prints it in the AST: quoted, `"` `\\` and control characters
/// escaped.
pub fn string(s: &str) -> String {
    let mut o = String::from("\"");
    for c in s.chars() {
        match c {
            '"' => o.push_str("\\\""),
            '\\' => o.push_str("\\\\"),
            '\n' => o.push_str("\\n"),
            '\t' => o.push_str("\\t"),
            '\r' => o.push_str("\\r"),
            c => o.push(c),
        }
    }
    o.push('"');
    o
}

/// Call arguments: `a, name = b`.
pub fn args(a: &[Argument]) -> String {
    a.iter()
        .map(|a| match &a.name {
            Some(n) => format!("{} = {}", n.name, expr(&a.value)),
            None => expr(&a.value),
        })
        .collect::<Vec<_>>()
        .join(", ")
}

/// Parameters: `a, b = 1`.
pub fn params(p: &[Param]) -> String {
    p.iter()
        .map(|p| match &p.default {
            Some(d) => format!("{} = {}", p.name.name, expr(d)),
            None => p.name.name.to_string(),
        })
        .collect::<Vec<_>>()
        .join(", ")
}

/// An expression.
pub fn expr(e: &Expr) -> String {
    match &e.kind {
        ExprKind::Undef => "undef".into(),
        ExprKind::Bool(b) => b.to_string(),
        ExprKind::Number(v) if *v == 0.0 && v.is_sign_negative() => "-0".into(),
        ExprKind::Number(v) => number(*v),
        ExprKind::String(s) => string(s),
        ExprKind::Var(n, _) => n.to_string(),
        ExprKind::Range { start, step, end } => match step {
            Some(s) => format!("[{} : {} : {}]", expr(start), expr(s), expr(end)),
            None => format!("[{} : {}]", expr(start), expr(end)),
        },
        ExprKind::Vector(els) => format!(
            "[{}]",
            els.iter().map(element).collect::<Vec<_>>().join(", ")
        ),
        ExprKind::Unary(UnOp::Plus, a) => expr(a),
        ExprKind::Unary(op, a) => format!("{}{}", op.symbol(), expr(a)),
        ExprKind::Binary(op, a, b) => format!("({} {} {})", expr(a), op.symbol(), expr(b)),
        ExprKind::Ternary(c, a, b) => format!("({} ? {} : {})", expr(c), expr(a), expr(b)),
        ExprKind::Call(f, a) => match &f.kind {
            ExprKind::Var(n, _) => format!("{n}({})", args(a)),
            _ => format!("({})({})", expr(f), args(a)),
        },
        ExprKind::Index(v, i) => format!("{}[{}]", expr(v), expr(i)),
        ExprKind::Member(v, m) => format!("{}.{m}", expr(v)),
        ExprKind::Let(a, b) => format!("let({}) {}", args(a), expr(b)),
        ExprKind::Assert(a, b) | ExprKind::Echo(a, b) => {
            let kw = if matches!(e.kind, ExprKind::Assert(..)) {
                "assert"
            } else {
                "echo"
            };
            match b {
                Some(b) => format!("{kw}({}) {}", args(a), expr(b)),
                None => format!("{kw}({})", args(a)),
            }
        }
        ExprKind::Function(p, b) => format!("function({}) {}", params(p), expr(b)),
    }
}

/// A vector element.
pub fn element(el: &Element) -> String {
    let c = match el {
        Element::Expr(e) => return expr(e),
        Element::Comp(c) => c,
    };
    match &c.kind {
        // 2021.01 turns `for (a, b)` into nested loops when it parses.
        CompKind::For(a, body) => {
            let mut s = element(body);
            for arg in a.iter().rev() {
                s = format!("for({}) ({s})", args(std::slice::from_ref(arg)));
            }
            if a.is_empty() {
                s = format!("for() ({s})");
            }
            s
        }
        CompKind::ForC {
            init,
            cond,
            update,
            body,
        } => format!(
            "for({};{};{}) {}",
            args(init),
            expr(cond),
            args(update),
            element(body)
        ),
        CompKind::Each(b) => format!("each ({})", element(b)),
        CompKind::If {
            cond,
            then,
            otherwise,
        } => match otherwise {
            Some(b) => format!(
                "if({}) ({}) else ({})",
                expr(cond),
                element(then),
                element(b)
            ),
            None => format!("if({}) ({})", expr(cond), element(then)),
        },
        CompKind::Let(a, b) => format!("let({}) ({})", args(a), element(b)),
    }
}
