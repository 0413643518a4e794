//! List comprehensions: the elements of a vector (`for`, the C-style `for`, `each`, `if`,
//! `let`), and what a `for` (of a comprehension or of a module) iterates over.

use std::rc::Rc;

use super::frame::Frame;
use super::interp::{Interp, Res};
use super::iteration::{Iteration, range_len};
use super::limits::{MAX_FOR_C_ITERATIONS, MAX_RANGE_ELEMENTS};
use super::value::{Range, Value, string_chars};
use crate::diag::Span;
use crate::syntax::ast::*;

impl<'p> Interp<'p> {
    /// Appends the values of element `el` to `out`.
    pub(crate) fn element(
        &mut self,
        el: &'p Element,
        env: &Rc<Frame<'p>>,
        out: &mut Vec<Value>,
    ) -> Res<()> {
        let c = match el {
            Element::Expr(e) => {
                out.push(self.expr(e, env)?);
                return Ok(());
            }
            Element::Comp(c) => c,
        };
        match &c.kind {
            CompKind::For(args, body) => self.lc_for(args, body, env, out),
            CompKind::ForC {
                init,
                cond,
                update,
                body,
            } => {
                let mut frame = env.child();
                self.bind_sequential(init, &frame)?;
                let mut n = 0;
                loop {
                    self.stack.push(frame.clone());
                    let go = self.expr(cond, &frame);
                    self.stack.pop();
                    if !go?.truthy() {
                        break;
                    }
                    n += 1;
                    if n > MAX_FOR_C_ITERATIONS {
                        return Err(self.error("For loop counter exceeded limit", c.span));
                    }
                    self.step(1, c.span)?;
                    self.check_len(out.len(), c.span)?;
                    self.stack.push(frame.clone());
                    let r = self.element(body, &frame, out);
                    self.stack.pop();
                    r?;
                    // The updates run in order, each seeing the ones before it.
                    let next = env.child();
                    frame.copy_vars_to(&next, false);
                    self.bind_sequential(update, &next)?;
                    frame = next;
                }
                Ok(())
            }
            CompKind::Each(body) => {
                let mut inner = Vec::new();
                self.element(body, env, &mut inner)?;
                self.check_len(out.len() + inner.len(), c.span)?;
                let splice = matches!(body, Element::Comp(_));
                for v in inner {
                    match v {
                        Value::Vector(items) if !splice => out.extend(items.iter().cloned()),
                        Value::Range(r) => out.extend(self.range_values(*r).map(Value::Number)),
                        Value::String(s) if !splice => out.extend(string_chars(&s)),
                        Value::Undef if !splice => {}
                        other if splice => match other {
                            Value::Vector(items) => out.extend(items.iter().cloned()),
                            o => out.push(o),
                        },
                        other => out.push(other),
                    }
                }
                Ok(())
            }
            CompKind::If {
                cond,
                then,
                otherwise,
            } => {
                if self.expr(cond, env)?.truthy() {
                    self.element(then, env, out)
                } else if let Some(o) = otherwise {
                    self.element(o, env, out)
                } else {
                    Ok(())
                }
            }
            CompKind::Let(args, body) => {
                let frame = env.child_of(&**c);
                self.bind_sequential(args, &frame)?;
                frame.seal();
                self.stack.push(frame.clone());
                let r = self.element(body, &frame, out);
                self.stack.pop();
                r
            }
        }
    }

    /// A comprehension's `for` over its variables `args`, outermost first.
    fn lc_for(
        &mut self,
        args: &'p [Argument],
        body: &'p Element,
        env: &Rc<Frame<'p>>,
        out: &mut Vec<Value>,
    ) -> Res<()> {
        let Some((first, rest)) = args.split_first() else {
            return self.element(body, env, out);
        };
        let list = self.expr(&first.value, env)?;
        let items = self.iteration(&list, first.value.span, MAX_RANGE_ELEMENTS);
        if rest.is_empty() && matches!(body, Element::Expr(_)) {
            // One element per iteration.
            out.reserve(items.len().min(self.limits.max_vector_len));
        }
        let layout = first as *const Argument as usize;
        let mut frame = env.child_with(layout);
        // The loop's frame stays on the stack for all iterations (one reference there, one here).
        self.stack.push(frame.clone());
        let top = self.stack.len() - 1;
        let mut r = Ok(());
        let span = first.value.span;
        for k in 0..items.len() {
            if let Err(e) = self
                .step(1, span)
                .and_then(|()| self.check_len(out.len(), span))
            {
                r = Err(e);
                break;
            }
            let v = items.get(k);
            if k > 0 {
                if Rc::strong_count(&frame) == 2 && Rc::weak_count(&frame) == 0 {
                    frame.rebind_loop(first.name.as_ref().map(|n| &n.name), v);
                } else {
                    frame = env.child_with(layout);
                    self.stack.replace(top, frame.clone());
                    if let Some(n) = &first.name {
                        frame.set(&n.name, v);
                    }
                    frame.seal();
                }
            } else {
                if let Some(n) = &first.name {
                    frame.set(&n.name, v);
                }
                frame.seal();
            }
            r = if rest.is_empty() {
                self.lc_body(body, &frame, out)
            } else {
                self.lc_for(rest, body, &frame, out)
            };
            if r.is_err() {
                break;
            }
        }
        self.stack.truncate(top);
        r
    }

    /// One iteration's body: the commonest forms (a value, a filtered value) without the
    /// general element dispatch.
    #[inline]
    fn lc_body(&mut self, body: &'p Element, env: &Rc<Frame<'p>>, out: &mut Vec<Value>) -> Res<()> {
        match body {
            Element::Expr(e) => {
                let v = self.expr(e, env)?;
                out.push(v);
                Ok(())
            }
            Element::Comp(c) => match &c.kind {
                CompKind::If {
                    cond,
                    then: Element::Expr(t),
                    otherwise: None,
                } => {
                    if self.expr(cond, env)?.truthy() {
                        let v = self.expr(t, env)?;
                        out.push(v);
                    }
                    Ok(())
                }
                _ => self.element(body, env, out),
            },
        }
    }

    /// The values a `for` iterates over: vector elements, range values, string characters;
    /// `undef` none; anything else once. Ranges of `limit` elements or more are refused with
    /// OpenSCAD's warning.
    pub(crate) fn iteration(&mut self, v: &Value, span: Span, limit: u64) -> Iteration {
        match v {
            Value::Vector(items) => Iteration::Vector(items.clone()),
            Value::Range(r) => {
                let n = range_len(r);
                if n >= limit {
                    self.warn(
                        format!("Bad range parameter in for statement: too many elements ({n})"),
                        span,
                    );
                    return Iteration::Values(Vec::new());
                }
                Iteration::Range(**r, n)
            }
            Value::String(s) => Iteration::Values(string_chars(s)),
            Value::Undef => Iteration::Values(Vec::new()),
            other => Iteration::Values(vec![other.clone()]),
        }
    }

    /// The values of a range (at most [`MAX_RANGE_ELEMENTS`]).
    pub(crate) fn range_values(&self, r: Range) -> impl Iterator<Item = f64> {
        let n = range_len(&r).min(MAX_RANGE_ELEMENTS);
        (0..n).map(move |i| r.begin + i as f64 * r.step)
    }
}
