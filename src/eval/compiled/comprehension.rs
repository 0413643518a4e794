//! List comprehensions in compiled code: `for` (with the commonest loops' bodies decided once,
//! and the filter `[for (x = v) if (x OP y) x]` comparing without making values), `if`,
//! `let`, `each`.

use super::run::{Act, Bail, CRes};
use crate::eval::compile::{CElem, CExpr, clone_leaf};
use crate::eval::interp::Interp;
use crate::eval::iteration::range_len;
use crate::eval::limits::MAX_RANGE_ELEMENTS;
use crate::eval::ops;
use crate::eval::value::{List, Value, string_chars};
use crate::syntax::ast::*;

impl<'p> Interp<'p> {
    /// Appends the values of element `el` to `out`.
    pub(super) fn celem(
        &mut self,
        el: &CElem<'p>,
        act: Act<'_, 'p>,
        out: &mut Vec<Value>,
    ) -> CRes<()> {
        match el {
            CElem::Expr(e) => {
                let v = self.ce(e, act)?;
                out.push(v);
            }
            CElem::For(vars, body) => self.cfor(vars, body, act, out)?,
            CElem::If(c, then, otherwise) => {
                if self.ctruthy(c, act)? {
                    self.celem(then, act, out)?;
                } else if let Some(o) = otherwise {
                    self.celem(o, act, out)?;
                }
            }
            CElem::Let(binds, body) => {
                self.cdepth += 1;
                let r = self
                    .cbind(binds, act)
                    .and_then(|()| self.celem(body, act, out));
                self.cdepth -= 1;
                r?;
            }
            CElem::Each(body, splice) => {
                let mut inner = Vec::new();
                self.celem(body, act, &mut inner)?;
                if out.len() + inner.len() > self.limits.max_vector_len {
                    return Err(Bail);
                }
                for v in inner {
                    match v {
                        Value::Vector(items) if !splice => out.extend(items.iter().cloned()),
                        Value::Range(r) => out.extend(self.range_values(*r).map(Value::Number)),
                        Value::String(s) if !splice => out.extend(string_chars(&s)),
                        Value::Undef if !splice => {}
                        other if *splice => match other {
                            Value::Vector(items) => out.extend(items.iter().cloned()),
                            o => out.push(o),
                        },
                        other => out.push(other),
                    }
                }
            }
        }
        Ok(())
    }

    /// A `for` over its variables `vars`, outermost first.
    fn cfor(
        &mut self,
        vars: &[(Option<u32>, CExpr<'p>)],
        body: &CElem<'p>,
        act: Act<'_, 'p>,
        out: &mut Vec<Value>,
    ) -> CRes<()> {
        let Some(((slot, list), rest)) = vars.split_first() else {
            return self.celem(body, act, out);
        };
        let list = self.ce(list, act)?;
        self.cdepth += 1;
        let r = self.cfor_values(&list, *slot, rest, body, act, out);
        self.cdepth -= 1;
        r
    }

    /// The iterations of a `for` over `list`.
    fn cfor_values(
        &mut self,
        list: &Value,
        slot: Option<u32>,
        rest: &[(Option<u32>, CExpr<'p>)],
        body: &CElem<'p>,
        act: Act<'_, 'p>,
        out: &mut Vec<Value>,
    ) -> CRes<()> {
        match list {
            Value::Vector(items) if rest.is_empty() && slot.is_some() => {
                // The commonest loops with the body's form decided once.
                let s = act.base + slot.unwrap_or(0) as usize;
                match body {
                    CElem::Expr(e) => {
                        out.reserve(items.len().min(self.limits.max_vector_len));
                        for v in items.iter() {
                            self.cstep_len(out.len())?;
                            self.cstack[s] = v.clone();
                            let v = self.ce(e, act)?;
                            out.push(v);
                        }
                    }
                    CElem::If(CExpr::Binary(op, a, b), then, None)
                        if matches!(**then, CElem::Expr(CExpr::Local(_)))
                            && matches!(
                                **a,
                                CExpr::Local(_)
                                    | CExpr::Num(_)
                                    | CExpr::Free(..)
                                    | CExpr::Dollar(..)
                            )
                            && matches!(
                                **b,
                                CExpr::Local(_)
                                    | CExpr::Num(_)
                                    | CExpr::Free(..)
                                    | CExpr::Dollar(..)
                            )
                            && matches!(
                                op,
                                BinOp::Lt
                                    | BinOp::Le
                                    | BinOp::Gt
                                    | BinOp::Ge
                                    | BinOp::Eq
                                    | BinOp::Ne
                            ) =>
                    {
                        // `[for (x = v) if (x < y) x]`: the comparison chosen once.
                        let CElem::Expr(CExpr::Local(t)) = &**then else {
                            return Err(Bail);
                        };
                        let t = act.base + *t as usize;
                        let (o, x) = (*op, (&**items, s, &**a, &**b, t));
                        match o {
                            BinOp::Lt => self.cfilter(x, o, |x, y| x < y, act, out)?,
                            BinOp::Le => self.cfilter(x, o, |x, y| x <= y, act, out)?,
                            BinOp::Gt => self.cfilter(x, o, |x, y| x > y, act, out)?,
                            BinOp::Ge => self.cfilter(x, o, |x, y| x >= y, act, out)?,
                            BinOp::Eq => self.cfilter(x, o, |x, y| x == y, act, out)?,
                            _ => self.cfilter(x, o, |x, y| x != y, act, out)?,
                        }
                    }
                    CElem::If(c, then, None) if matches!(**then, CElem::Expr(_)) => {
                        let CElem::Expr(t) = &**then else {
                            return Err(Bail);
                        };
                        for v in items.iter() {
                            self.cstep_len(out.len())?;
                            self.cstack[s] = v.clone();
                            if self.ctruthy(c, act)? {
                                let v = self.ce(t, act)?;
                                out.push(v);
                            }
                        }
                    }
                    _ => {
                        for v in items.iter() {
                            self.cstep_len(out.len())?;
                            self.cstack[s] = v.clone();
                            self.celem(body, act, out)?;
                        }
                    }
                }
            }
            Value::Vector(items) => {
                for v in items.iter() {
                    self.citer(slot, v.clone(), rest, body, act, out)?;
                }
            }
            Value::Range(r) => {
                let n = range_len(r);
                if n >= MAX_RANGE_ELEMENTS {
                    return Err(Bail);
                }
                for k in 0..n {
                    // As `Iteration::get`: the first value is `begin` itself.
                    let x = if k == 0 {
                        r.begin
                    } else {
                        r.begin + k as f64 * r.step
                    };
                    self.citer(slot, Value::Number(x), rest, body, act, out)?;
                }
            }
            Value::String(s) => {
                for v in string_chars(s) {
                    self.citer(slot, v, rest, body, act, out)?;
                }
            }
            Value::Undef => {}
            other => self.citer(slot, other.clone(), rest, body, act, out)?,
        }
        Ok(())
    }

    /// `[for (x = items) if (a OP b) t]` with `a` and `b` slots or numbers and `t` a slot, the
    /// loop variable in slot `s` (absolute), `f` the comparison `op` of numbers; other values
    /// are compared as [`Interp::ce`] compares them.
    #[allow(clippy::type_complexity)]
    fn cfilter(
        &mut self,
        (items, s, a, b, t): (&List, usize, &CExpr<'p>, &CExpr<'p>, usize),
        op: BinOp,
        f: impl Fn(f64, f64) -> bool,
        act: Act<'_, 'p>,
        out: &mut Vec<Value>,
    ) -> CRes<()> {
        // Where an operand is: the loop's value (`None`), another slot, or a number. The loop
        // variable's slot is not written: nothing else reads it.
        #[derive(Clone, Copy)]
        enum Opd {
            Item,
            Slot(usize),
            Num(f64),
        }
        if items.is_empty() {
            return Ok(());
        }
        // A free variable is the same in every iteration (see `Memo`): read once, and used as
        // a number if it is one; otherwise the general loop.
        let operand = |e: &CExpr<'p>| -> CRes<Option<Opd>> {
            Ok(Some(match e {
                CExpr::Local(k) if act.base + *k as usize == s => Opd::Item,
                CExpr::Local(k) => Opd::Slot(act.base + *k as usize),
                CExpr::Num(x) => Opd::Num(*x),
                CExpr::Free(..) | CExpr::Dollar(..) => match self.cvar(e, act)? {
                    Value::Number(x) => Opd::Num(x),
                    _ => return Ok(None),
                },
                _ => return Ok(None),
            }))
        };
        // The interpreter evaluates the right operand first.
        let (b_, a_) = (operand(b)?, operand(a)?);
        let (Some(a), Some(b)) = (a_, b_) else {
            let cond = CExpr::Binary(op, Box::new(clone_leaf(a)), Box::new(clone_leaf(b)));
            for v in items.iter() {
                self.cstep_len(out.len())?;
                self.cstack[s] = v.clone();
                if self.ctruthy(&cond, act)? {
                    out.push(self.cstack[t].clone());
                }
            }
            return Ok(());
        };
        let t = if t == s { Opd::Item } else { Opd::Slot(t) };
        let val = |st: &[Value], o: Opd, v: &Value| match o {
            Opd::Item => v.clone(),
            Opd::Slot(k) => st[k].clone(),
            Opd::Num(x) => Value::Number(x),
        };
        let num = |st: &[Value], o: Opd, v: &Value| match o {
            Opd::Item => v.as_number(),
            Opd::Slot(k) => st[k].as_number(),
            Opd::Num(x) => Some(x),
        };
        for v in items.iter() {
            self.cstep_len(out.len())?;
            let keep = match (num(&self.cstack, a, v), num(&self.cstack, b, v)) {
                (Some(x), Some(y)) => f(x, y),
                _ => {
                    let (x, y) = (val(&self.cstack, a, v), val(&self.cstack, b, v));
                    ops::binary(op, &x, &y).map_err(|_| Bail)?.truthy()
                }
            };
            if keep {
                out.push(val(&self.cstack, t, v));
            }
        }
        Ok(())
    }

    /// One iteration of a `for`: the variable bound, then the inner variables or the body.
    #[inline]
    fn citer(
        &mut self,
        slot: Option<u32>,
        v: Value,
        rest: &[(Option<u32>, CExpr<'p>)],
        body: &CElem<'p>,
        act: Act<'_, 'p>,
        out: &mut Vec<Value>,
    ) -> CRes<()> {
        self.cstep(1)?;
        if out.len() > self.limits.max_vector_len {
            return Err(Bail);
        }
        if let Some(s) = slot {
            self.cstack[act.base + s as usize] = v;
        }
        if !rest.is_empty() {
            return self.cfor(rest, body, act, out);
        }
        match body {
            CElem::Expr(e) => {
                let v = self.ce(e, act)?;
                out.push(v);
                Ok(())
            }
            CElem::If(c, then, None) if matches!(**then, CElem::Expr(_)) => {
                if self.ctruthy(c, act)?
                    && let CElem::Expr(e) = &**then
                {
                    let v = self.ce(e, act)?;
                    out.push(v);
                }
                Ok(())
            }
            _ => self.celem(body, act, out),
        }
    }
}
