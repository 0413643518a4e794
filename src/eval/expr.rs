//! Expressions: literals, variables, operators, ranges, vectors, function literals, and `echo`
//! and `assert` (as expressions and as modules). Calls and the expressions that end in one
//! (`let`, `assert`, `echo` with a body) are `eval::call`'s; list comprehensions
//! `eval::comprehension`'s.

use std::rc::Rc;

use super::frame::{Frame, remembered};
use super::interp::{Interp, Res};
use super::ops;
use super::value::{Closure, Range, Value};
use crate::diag::Span;
use crate::syntax::ast::*;

/// The number a literal or a remembered variable holds, without evaluating anything else (no
/// warning can be due: a variable not remembered, or not a number, gives `None`).
#[inline(always)]
fn leaf_number(e: &Expr, env: &Frame<'_>) -> Option<f64> {
    match &e.kind {
        ExprKind::Number(n) => Some(*n),
        ExprKind::Var(n, cache) => match remembered(n, cache, env)? {
            Value::Number(x) => Some(x),
            _ => None,
        },
        _ => None,
    }
}

impl<'p> Interp<'p> {
    /// The value of `e` in `env`.
    #[inline(always)]
    pub(crate) fn expr(&mut self, e: &'p Expr, env: &Rc<Frame<'p>>) -> Res<Value> {
        // The commonest leaves need neither the stack check nor the big match.
        match &e.kind {
            ExprKind::Number(n) => return Ok(Value::Number(*n)),
            ExprKind::Var(n, cache) => {
                if let Some(v) = remembered(n, cache, env) {
                    return Ok(v);
                }
            }
            ExprKind::Binary(op, a, b) => {
                // Arithmetic and comparisons of two numeric leaves (`x < pivot`, `n - 1`).
                if let (Some(x), Some(y)) = (leaf_number(b, env), leaf_number(a, env))
                    && let Some(v) = ops::binary_numbers(*op, y, x)
                {
                    return Ok(v);
                }
            }
            _ => {}
        }
        self.expr_checked(e, env)
    }

    /// [`Interp::expr_inner`] with the stack checked.
    #[inline(never)]
    fn expr_checked(&mut self, e: &'p Expr, env: &Rc<Frame<'p>>) -> Res<Value> {
        // The stack is checked every 8 nested expressions: far fewer than fit in the red zone.
        self.depth += 1;
        let r = if self.depth.is_multiple_of(8) {
            stacker::maybe_grow(512 * 1024, 8 * 1024 * 1024, || self.expr_inner(e, env))
        } else {
            self.expr_inner(e, env)
        };
        self.depth -= 1;
        r
    }

    /// Every kind of expression.
    fn expr_inner(&mut self, e: &'p Expr, env: &Rc<Frame<'p>>) -> Res<Value> {
        Ok(match &e.kind {
            ExprKind::Undef => Value::Undef,
            ExprKind::Bool(b) => Value::Bool(*b),
            ExprKind::Number(n) => Value::Number(*n),
            ExprKind::String(s) => Value::string(s),
            ExprKind::Var(n, cache) => self.lookup_var(n, cache, env, e.span),
            ExprKind::Range { start, step, end } => {
                self.range(e, start, step.as_deref(), end, env)?
            }
            ExprKind::Vector(elems) => {
                if self.compile
                    && elems.iter().any(|el| matches!(el, Element::Comp(_)))
                    && let Some(v) = self.run_compiled_expr(e, env)
                {
                    return Ok(v);
                }
                let mut out = Vec::with_capacity(elems.len());
                for el in elems.iter() {
                    self.element(el, env, &mut out)?;
                }
                Value::vector(out)
            }
            ExprKind::Unary(op, a) => {
                let v = self.expr(a, env)?;
                match ops::unary(*op, &v) {
                    Ok(v) => v,
                    Err(m) => {
                        self.warn(m, e.span);
                        Value::Undef
                    }
                }
            }
            ExprKind::Binary(BinOp::And, a, b) => {
                let a = self.expr(a, env)?;
                Value::Bool(a.truthy() && self.expr(b, env)?.truthy())
            }
            ExprKind::Binary(BinOp::Or, a, b) => {
                let a = self.expr(a, env)?;
                Value::Bool(a.truthy() || self.expr(b, env)?.truthy())
            }
            ExprKind::Binary(op, a, b) => {
                // OpenSCAD 2021.01 evaluates the right operand first (visible in the order of
                // warnings).
                let b = self.expr(b, env)?;
                let a = self.expr(a, env)?;
                if let (Value::Number(x), Value::Number(y)) = (&a, &b)
                    && let Some(v) = ops::binary_numbers(*op, *x, *y)
                {
                    return Ok(v);
                }
                match ops::binary(*op, &a, &b) {
                    Ok(v) => v,
                    Err(m) => {
                        self.warn(m, e.span);
                        Value::Undef
                    }
                }
            }
            ExprKind::Ternary(c, a, b) => {
                if self.expr(c, env)?.truthy() {
                    self.expr(a, env)?
                } else {
                    self.expr(b, env)?
                }
            }
            ExprKind::Index(v, i) => {
                let v = self.expr(v, env)?;
                let i = self.expr(i, env)?;
                match ops::index(&v, &i) {
                    Ok(v) => v,
                    Err(m) => {
                        self.warn(m, e.span);
                        Value::Undef
                    }
                }
            }
            ExprKind::Member(v, m) => {
                let v = self.expr(v, env)?;
                match ops::member(&v, m) {
                    Ok(v) => v,
                    Err(msg) => {
                        self.warn(msg, e.span);
                        Value::Undef
                    }
                }
            }
            ExprKind::Function(params, body) => self.closure(e, params, body, env),
            ExprKind::Let(..) | ExprKind::Assert(..) | ExprKind::Echo(..) | ExprKind::Call(..) => {
                let base = self.stack.len();
                let r = self.tail(e, env).and_then(|t| self.finish_tail(t, base));
                self.stack.truncate(base);
                r?
            }
        })
    }

    /// `[start : end]` or `[start : step : end]`, with OpenSCAD's warnings.
    #[inline(never)]
    fn range(
        &mut self,
        e: &'p Expr,
        start: &'p Expr,
        step: Option<&'p Expr>,
        end: &'p Expr,
        env: &Rc<Frame<'p>>,
    ) -> Res<Value> {
        Ok({
            let b = self.expr(start, env)?;
            let s = match step {
                Some(s) => Some(self.expr(s, env)?),
                None => None,
            };
            let en = self.expr(end, env)?;
            match (b, s, en) {
                (Value::Number(b), None, Value::Number(en)) => {
                    let (b, en) = if b > en {
                        self.deprecated(
                            "Using ranges of the form [begin:end] with begin value greater than the end value is deprecated",
                            e.span,
                        );
                        (en, b)
                    } else {
                        (b, en)
                    };
                    Value::Range(
                        Range {
                            begin: b,
                            step: 1.0,
                            end: en,
                        }
                        .into(),
                    )
                }
                (Value::Number(b), Some(Value::Number(s)), Value::Number(en)) => {
                    if !(b.is_finite() && s.is_finite() && en.is_finite()) {
                        // OpenSCAD checks the direction only of finite ranges.
                    } else if s < 0.0 && b < en {
                        self.warn(
                            "begin is smaller than the end, but step is negative",
                            e.span,
                        );
                    } else if s > 0.0 && b > en {
                        self.warn(
                            "begin is greater than the end, but step is positive",
                            e.span,
                        );
                    }
                    Value::Range(
                        Range {
                            begin: b,
                            step: s,
                            end: en,
                        }
                        .into(),
                    )
                }
                _ => Value::Undef,
            }
        })
    }

    /// A function literal's value: its parameters, body and frame, and its printed text.
    fn closure(
        &mut self,
        e: &'p Expr,
        params: &'p [Param],
        body: &'p Expr,
        env: &Rc<Frame<'p>>,
    ) -> Value {
        let text = self
            .closure_text
            .entry(e as *const Expr)
            .or_insert_with(|| Rc::from(crate::syntax::print::expr(e).as_str()))
            .clone();
        self.closures.push((params, body, env.clone()));
        Value::Function(Rc::new(Closure {
            id: self.closures.len() - 1,
            text,
        }))
    }

    /// The `ECHO:` line of `echo(args)`.
    pub(crate) fn echo_line(&mut self, args: &'p [Argument], env: &Rc<Frame<'p>>) -> Res<String> {
        let mut line = String::from("ECHO: ");
        for (i, a) in args.iter().enumerate() {
            let v = self.expr(&a.value, env)?;
            if i > 0 {
                line.push_str(", ");
            }
            if let Some(n) = &a.name {
                line.push_str(&n.name);
                line.push_str(" = ");
            }
            v.write_repr(&mut line);
        }
        Ok(line)
    }

    /// `assert(condition, message)`: an error that stops evaluation unless the condition holds.
    pub(crate) fn assert(
        &mut self,
        args: &'p [Argument],
        span: Span,
        env: &Rc<Frame<'p>>,
    ) -> Res<()> {
        // Parameters `condition` and `message`, by name or position.
        let mut cond = None;
        let mut message = None;
        let mut pos = 0;
        for a in args.iter() {
            match a.name.as_ref().map(|n| n.name.as_str()) {
                Some("condition") => cond = Some(&a.value),
                Some("message") => message = Some(&a.value),
                Some(_) => {}
                None => {
                    match pos {
                        0 => cond = Some(&a.value),
                        1 => message = Some(&a.value),
                        _ => {}
                    }
                    pos += 1;
                }
            }
        }
        let (ok, text) = match cond {
            Some(c) => (
                self.expr(c, env)?.truthy(),
                Some(crate::syntax::print::expr(c)),
            ),
            None => {
                self.warn("Ignoring unknown variable 'condition'", span);
                (false, None)
            }
        };
        if ok {
            return Ok(());
        }
        let head = match text {
            Some(t) => format!("Assertion '{t}' failed"),
            None => "Assertion failed".to_string(),
        };
        let msg = match message {
            Some(m) => {
                let m = self.expr(m, env)?;
                format!("{head}: {}", m.repr())
            }
            None => head,
        };
        Err(self.error(msg, span))
    }
}
