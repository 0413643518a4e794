//! Entering compiled code from the interpreter, and evaluating compiled expressions: slots,
//! literals, free and `$` variables (remembered for the run), operators, ranges, vectors,
//! `let`, `assert`, calls (`super::calls`) and the pure built-in functions.

use std::rc::Rc;

use crate::eval::builtins;
use crate::eval::compile::{CExpr, CFunc, compile, compile_expr};
use crate::eval::frame::{Frame, find_var};
use crate::eval::interp::Interp;
use crate::eval::limits::MAX_TAIL_ITERATIONS;
use crate::eval::ops;
use crate::eval::value::{Range, Value};
use crate::syntax::ast::*;

/// The compiled form of the construct at address `key` in `map`, compiled at the first ask
/// (`None` remembered too: the construct cannot be compiled).
pub(super) fn cached<T>(
    map: &mut rustc_hash::FxHashMap<usize, Option<Rc<T>>>,
    key: usize,
    compile: impl FnOnce() -> Option<T>,
) -> Option<Rc<T>> {
    map.entry(key)
        .or_insert_with(|| compile().map(Rc::new))
        .clone()
}

/// A compiled run gave up: the interpreter evaluates the call instead.
pub(super) struct Bail;

/// A compiled run's result, or its bail.
pub(super) type CRes<T> = Result<T, Bail>;

/// One running call of a compiled function.
#[derive(Clone, Copy)]
pub(super) struct Act<'a, 'p> {
    /// Its first slot in [`Interp::cstack`].
    pub(super) base: usize,
    /// The function's defining frame.
    pub(super) env: &'a Rc<Frame<'p>>,
    /// The file of the function's code.
    pub(super) file: usize,
    pub(super) func: &'a CFunc<'p>,
}

/// The arguments of a built-in called from compiled code: evaluated when read; any warning
/// bails.
struct CArgs<'i, 'a, 'p> {
    it: &'i mut Interp<'p>,
    args: &'a [CExpr<'p>],
    act: Act<'a, 'p>,
    bailed: bool,
}

impl builtins::Caller for CArgs<'_, '_, '_> {
    fn arg_count(&self) -> usize {
        self.args.len()
    }

    fn arg(&mut self, i: usize) -> Value {
        if self.bailed {
            return Value::Undef;
        }
        match self.it.ce(&self.args[i], self.act) {
            Ok(v) => v,
            Err(Bail) => {
                self.bailed = true;
                Value::Undef
            }
        }
    }

    fn warn(&mut self, _msg: String) {
        self.bailed = true;
    }

    fn warn_plain(&mut self, _msg: String) {
        self.bailed = true;
    }

    fn work(&mut self, elements: usize, len: usize) -> bool {
        if self.bailed {
            return false;
        }
        self.it.steps += elements as u64;
        if self.it.steps > self.it.limits.max_steps || len > self.it.limits.max_vector_len {
            self.bailed = true;
            return false;
        }
        true
    }
}

impl<'p> Interp<'p> {
    /// The compiled form of `def` (compiled at its first call), unless it cannot be compiled
    /// or a compiled run of it bailed.
    pub(crate) fn compiled_fn(&mut self, def: &'p FunctionDef) -> Option<Rc<CFunc<'p>>> {
        if !self.compile {
            return None;
        }
        let key = def as *const FunctionDef as usize;
        let f = cached(&mut self.compiled, key, || compile(def, &self.names));
        f.filter(|f| !f.failed.get())
    }

    /// Runs `f`'s body for a call whose frame the interpreter has bound below `denv` and
    /// pushed: its value, or `None` if the run bailed (nothing happened: the interpreter
    /// evaluates the body). `iterations` is how often the interpreter has iterated the tail
    /// call so far.
    /// One entry into compiled code from the interpreter: `func`'s slots (the first ones
    /// `params`) on the slot stack, `body` run in them below `env` (code of `file`). On a
    /// bail the step and node counts are restored and `None` is returned; whether the
    /// construct is marked failed is `body`'s business (see `bail_marked`).
    pub(super) fn enter<T>(
        &mut self,
        func: &CFunc<'p>,
        params: impl IntoIterator<Item = Value>,
        env: &Rc<Frame<'p>>,
        file: usize,
        body: impl FnOnce(&mut Self, Act<'_, 'p>) -> CRes<T>,
    ) -> Option<T> {
        let (steps, nodes) = (self.steps, self.nodes);
        let base = self.cstack.len();
        self.cstack.extend(params);
        self.cstack.resize(base + func.nslots, Value::Undef);
        let depth = self.cdepth;
        self.cdepth = self.stack.len();
        self.bail_marked = false;
        self.cepoch += 1;
        let act = Act {
            base,
            env,
            file,
            func,
        };
        let r = body(self, act);
        self.cstack.truncate(base);
        self.cdepth = depth;
        match r {
            Ok(v) => {
                self.compiled_ok += 1;
                Some(v)
            }
            Err(Bail) => {
                self.compiled_bailed += 1;
                self.steps = steps;
                self.nodes = nodes;
                None
            }
        }
    }

    /// [`Interp::enter`] of a function call's body.
    pub(crate) fn run_compiled(
        &mut self,
        f: &Rc<CFunc<'p>>,
        frame: &Frame<'p>,
        denv: &Rc<Frame<'p>>,
        file: usize,
        iterations: usize,
    ) -> Option<Value> {
        let params = frame.plain_values(f.params.len())?;
        self.enter(f, params, denv, file, |it, act| it.cbody(act, iterations))
    }

    /// The value of `e`, a list comprehension that the interpreter meets in `env`, computed
    /// compiled; `None` if it cannot be or the run bailed (nothing happened).
    pub(crate) fn run_compiled_expr(&mut self, e: &'p Expr, env: &Rc<Frame<'p>>) -> Option<Value> {
        let key = e as *const Expr as usize;
        let f = cached(&mut self.compiled_exprs, key, || {
            compile_expr(e, &self.names)
        })
        .filter(|f| !f.failed.get())?;
        self.enter(&f, [], env, env.file(), |it, act| it.cbody(act, 0))
    }

    /// A function's body, its calls of itself in tail position iterated.
    pub(super) fn cbody(&mut self, act: Act<'_, 'p>, mut iterations: usize) -> CRes<Value> {
        let r = loop {
            match self.ctail(&act.func.body, act) {
                Ok(Some(v)) => break Ok(v),
                Ok(None) => {
                    iterations += 1;
                    if iterations > MAX_TAIL_ITERATIONS / 2 {
                        break Err(Bail);
                    }
                    if let Err(b) = self.cstep(1) {
                        break Err(b);
                    }
                }
                Err(b) => break Err(b),
            }
        };
        if r.is_err() && !self.bail_marked {
            // The innermost function bailed; its callers only pass the bail on.
            self.bail_marked = true;
            act.func.failed.set(true);
        }
        r
    }

    /// `e` in tail position: `None` when it was a call of the running function itself, whose
    /// slots now hold the new arguments.
    fn ctail(&mut self, e: &CExpr<'p>, act: Act<'_, 'p>) -> CRes<Option<Value>> {
        match e {
            CExpr::Ternary(c, a, b) => {
                if self.ctruthy(c, act)? {
                    self.ctail(a, act)
                } else {
                    self.ctail(b, act)
                }
            }
            CExpr::Let(binds, body) => {
                self.cbind(binds, act)?;
                self.ctail(body, act)
            }
            CExpr::Assert(cond, body) => {
                if !self.ctruthy(cond, act)? {
                    return Err(Bail);
                }
                match body {
                    Some(b) => self.ctail(b, act),
                    None => Ok(Some(Value::Undef)),
                }
            }
            CExpr::Call(site) => {
                let (func, env, file, plan) = self.resolve(site, act)?;
                if std::ptr::eq(&*func, act.func) && Rc::ptr_eq(&env, act.env) {
                    // The new arguments above the slots, then the defaults and the arguments
                    // into the parameter slots.
                    let top = self.cstack.len();
                    for (_, a) in site.args.iter() {
                        let v = self.ce(a, act)?;
                        self.cstack.push(v);
                    }
                    self.cdefaults(act)?;
                    for (i, &slot) in plan.iter().enumerate() {
                        let v = std::mem::take(&mut self.cstack[top + i]);
                        self.cstack[act.base + slot as usize] = v;
                    }
                    self.cstack.truncate(top);
                    return Ok(None);
                }
                self.ccall_to(site, act, &func, &env, file, &plan).map(Some)
            }
            _ => self.ce(e, act).map(Some),
        }
    }

    /// One more loop iteration, building a vector of `len` elements so far.
    #[inline(always)]
    pub(super) fn cstep_len(&mut self, len: usize) -> CRes<()> {
        self.steps += 1;
        if self.steps > self.limits.max_steps || len > self.limits.max_vector_len {
            return Err(Bail);
        }
        Ok(())
    }

    /// Counts `n` steps, bailing past the limit.
    pub(super) fn cstep(&mut self, n: u64) -> CRes<()> {
        self.steps += n;
        if self.steps > self.limits.max_steps {
            return Err(Bail);
        }
        Ok(())
    }

    /// Binds `binds` in order into the slots of `act`.
    pub(super) fn cbind(
        &mut self,
        binds: &[(Option<u32>, CExpr<'p>)],
        act: Act<'_, 'p>,
    ) -> CRes<()> {
        for (slot, e) in binds.iter() {
            let v = self.ce(e, act)?;
            if let Some(s) = slot {
                self.cstack[act.base + *s as usize] = v;
            }
        }
        Ok(())
    }

    /// A free or `$` variable's value, remembered for the run.
    #[inline]
    pub(super) fn cvar(&self, e: &CExpr<'p>, act: Act<'_, 'p>) -> CRes<Value> {
        let env = Rc::as_ptr(act.env) as usize;
        let memo = match e {
            CExpr::Free(_, _, m) | CExpr::Dollar(_, m) => m,
            _ => return Err(Bail),
        };
        if let Some(v) = memo.get(self.cepoch, env) {
            return Ok(v);
        }
        let v = match e {
            CExpr::Free(n, cache, _) => find_var(n, cache, act.env).ok_or(Bail)?,
            CExpr::Dollar(n, _) => self.cdollar(n, act.env)?,
            _ => return Err(Bail),
        };
        memo.set(self.cepoch, env, &v);
        Ok(v)
    }

    /// A `$` variable as `Interp::lookup_dollar` finds it (compiled code binds none).
    fn cdollar(&self, name: &str, env: &Rc<Frame<'p>>) -> CRes<Value> {
        if name == "$children"
            && let Some(v) = self.try_var(name, env)
        {
            return Ok(v);
        }
        if let Some(v) = self.dynamic_binding(name) {
            return Ok(v);
        }
        self.try_var(name, env).ok_or(Bail)
    }

    /// Evaluates a compiled expression: slots, literals and arithmetic or comparisons of
    /// numbers in them here, the rest in [`Interp::ce_full`].
    #[inline(always)]
    pub(super) fn ce(&mut self, e: &CExpr<'p>, act: Act<'_, 'p>) -> CRes<Value> {
        match e {
            CExpr::Local(s) => return Ok(self.cstack[act.base + *s as usize].clone()),
            CExpr::Num(x) => return Ok(Value::Number(*x)),
            CExpr::Const(v) => return Ok((**v).clone()),
            CExpr::Binary(op, a, b) => {
                if let (Some(x), Some(y)) = (self.cnum(a, act), self.cnum(b, act))
                    && let Some(v) = ops::binary_numbers(*op, x, y)
                {
                    return Ok(v);
                }
            }
            _ => {}
        }
        self.ce_full(e, act)
    }

    /// Whether `e` is true: comparisons of numbers without making a value.
    #[inline(always)]
    pub(super) fn ctruthy(&mut self, e: &CExpr<'p>, act: Act<'_, 'p>) -> CRes<bool> {
        if let CExpr::Binary(op, a, b) = e
            && let (Some(x), Some(y)) = (self.cnum(a, act), self.cnum(b, act))
        {
            match op {
                BinOp::Lt => return Ok(x < y),
                BinOp::Le => return Ok(x <= y),
                BinOp::Gt => return Ok(x > y),
                BinOp::Ge => return Ok(x >= y),
                BinOp::Eq => return Ok(x == y),
                BinOp::Ne => return Ok(x != y),
                _ => {}
            }
        }
        Ok(self.ce(e, act)?.truthy())
    }

    /// The number in a slot or literal.
    #[inline(always)]
    fn cnum(&self, e: &CExpr<'p>, act: Act<'_, 'p>) -> Option<f64> {
        match e {
            CExpr::Local(s) => match self.cstack[act.base + *s as usize] {
                Value::Number(x) => Some(x),
                _ => None,
            },
            CExpr::Num(x) => Some(*x),
            CExpr::Free(_, _, m) | CExpr::Dollar(_, m) => {
                match m.get(self.cepoch, Rc::as_ptr(act.env) as usize)? {
                    Value::Number(x) => Some(x),
                    _ => None,
                }
            }
            CExpr::Binary(..) => self.arith(e, act),
            _ => None,
        }
    }

    /// Arithmetic of numbers (`(i + j) % 2`) without making values: `None` unless every
    /// operand is a number and the operator gives one (as `ops::binary_numbers`).
    #[inline(never)]
    fn arith(&self, e: &CExpr<'p>, act: Act<'_, 'p>) -> Option<f64> {
        let CExpr::Binary(op, a, b) = e else {
            return None;
        };
        if !matches!(
            op,
            BinOp::Add | BinOp::Sub | BinOp::Mul | BinOp::Div | BinOp::Mod
        ) {
            return None;
        }
        let (x, y) = (self.cnum(a, act)?, self.cnum(b, act)?);
        // As `ops::binary_numbers` computes them.
        Some(match op {
            BinOp::Add => x + y,
            BinOp::Sub => x - y,
            BinOp::Mul => x * y,
            BinOp::Div => x / y,
            _ => ops::fmod(x, y),
        })
    }

    #[inline(never)]
    /// Every kind of compiled expression.
    fn ce_full(&mut self, e: &CExpr<'p>, act: Act<'_, 'p>) -> CRes<Value> {
        Ok(match e {
            CExpr::Num(x) => Value::Number(*x),
            CExpr::Const(v) => (**v).clone(),
            CExpr::Local(s) => self.cstack[act.base + *s as usize].clone(),
            CExpr::Free(..) | CExpr::Dollar(..) => self.cvar(e, act)?,
            CExpr::Unary(op, a) => {
                let v = self.ce(a, act)?;
                ops::unary(*op, &v).map_err(|_| Bail)?
            }
            CExpr::Binary(op, a, b) => {
                let y = self.ce(b, act)?;
                let x = self.ce(a, act)?;
                if let (Value::Number(x), Value::Number(y)) = (&x, &y)
                    && let Some(v) = ops::binary_numbers(*op, *x, *y)
                {
                    return Ok(v);
                }
                ops::binary(*op, &x, &y).map_err(|_| Bail)?
            }
            CExpr::And(a, b) => {
                let a = self.ce(a, act)?;
                Value::Bool(a.truthy() && self.ce(b, act)?.truthy())
            }
            CExpr::Or(a, b) => {
                let a = self.ce(a, act)?;
                Value::Bool(a.truthy() || self.ce(b, act)?.truthy())
            }
            CExpr::Ternary(c, a, b) => {
                if self.ctruthy(c, act)? {
                    self.ce(a, act)?
                } else {
                    self.ce(b, act)?
                }
            }
            CExpr::Index(v, i) => {
                let v = self.ce(v, act)?;
                let i = self.ce(i, act)?;
                ops::index(&v, &i).map_err(|_| Bail)?
            }
            CExpr::Member(v, m) => {
                let v = self.ce(v, act)?;
                ops::member(&v, m).map_err(|_| Bail)?
            }
            CExpr::Range(b, s, e) => self.crange(b, s.as_deref(), e, act)?,
            CExpr::Vector(els) => {
                let mut out = Vec::new();
                for el in els.iter() {
                    self.celem(el, act, &mut out)?;
                }
                Value::vector(out)
            }
            CExpr::Let(binds, body) => {
                self.cdepth += 1;
                let r = self.cbind(binds, act).and_then(|()| self.ce(body, act));
                self.cdepth -= 1;
                r?
            }
            CExpr::Call(site) => self.ccall(site, act)?,
            CExpr::Assert(cond, body) => {
                if !self.ctruthy(cond, act)? {
                    return Err(Bail);
                }
                match body {
                    Some(b) => self.ce(b, act)?,
                    None => Value::Undef,
                }
            }
            CExpr::IsUndef(v) => Value::Bool(match &**v {
                CExpr::Free(n, cache, _) => {
                    find_var(n, cache, act.env).is_none_or(|v| v.is_undef())
                }
                CExpr::Dollar(n, _) => self.lookup_special(n, act.env).is_undef(),
                other => self.ce(other, act)?.is_undef(),
            }),
            CExpr::Builtin(call) => {
                self.ccheck(&call.check, act)?;
                let mut c = CArgs {
                    it: self,
                    args: &call.args,
                    act,
                    bailed: false,
                };
                let r = builtins::call_lazy(call.name, &mut c);
                if c.bailed {
                    return Err(Bail);
                }
                r.ok_or(Bail)?
            }
        })
    }

    /// `[b : e]` or `[b : s : e]` as `Interp::range` makes it; bails where it warns.
    fn crange(
        &mut self,
        b: &CExpr<'p>,
        s: Option<&CExpr<'p>>,
        e: &CExpr<'p>,
        act: Act<'_, 'p>,
    ) -> CRes<Value> {
        let b = self.ce(b, act)?;
        let s = match s {
            Some(s) => Some(self.ce(s, act)?),
            None => None,
        };
        let e = self.ce(e, act)?;
        Ok(match (b, s, e) {
            (Value::Number(b), None, Value::Number(e)) => {
                if b > e {
                    return Err(Bail);
                }
                Value::Range(
                    Range {
                        begin: b,
                        step: 1.0,
                        end: e,
                    }
                    .into(),
                )
            }
            (Value::Number(b), Some(Value::Number(s)), Value::Number(e)) => {
                if b.is_finite()
                    && s.is_finite()
                    && e.is_finite()
                    && ((s < 0.0 && b < e) || (s > 0.0 && b > e))
                {
                    return Err(Bail);
                }
                Value::Range(
                    Range {
                        begin: b,
                        step: s,
                        end: e,
                    }
                    .into(),
                )
            }
            _ => Value::Undef,
        })
    }
}
