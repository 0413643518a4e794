//! Calls: expressions in tail position, user function calls (tail calls iterated, not recursed,
//! as OpenSCAD 2021.01 does), calls of function values and of built-in functions, and the
//! binding of a call's arguments to parameters.
//!
//! Functions called in tail position (through `?:`, `let`, `assert`, `echo`) are iterated, not
//! recursed: [`Interp::tail`] returns the call at the end of a body, and
//! [`Interp::finish_tail`] makes it.

use std::rc::Rc;

use super::builtins::{self, Arg};
use super::frame::{Def, Frame};
use super::interp::{Abort, Interp, Res};
use super::limits::{MAX_CALL_DEPTH, MAX_TAIL_ITERATIONS};
use super::names::{BOUND, FUNCTION};
use super::stdmap;
use super::value::{Closure, Value};
use crate::diag::Span;
use crate::syntax::ast::*;

/// Evaluated arguments of a built-in module call (most have at most four).
pub(crate) type ArgList = Vec<Arg>;

/// A user call's arguments as written and the frame they are evaluated in: 2021.01 evaluates
/// them only once the callee's frame exists (see [`Interp::bind_call`]).
pub(crate) struct CallArgs<'p> {
    pub(crate) args: &'p [Argument],
    pub(crate) env: Rc<Frame<'p>>,
}

/// Result of evaluating a function body in tail position.
pub(crate) enum Tail<'p> {
    Value(Value),
    Call(Def<'p, FunctionDef>, CallArgs<'p>, Span),
    /// A function value, with the name it was called by (`function` for an expression).
    Closure(Rc<Closure>, CallArgs<'p>, Span, Name),
}

impl<'p> Interp<'p> {
    /// Evaluates `e` in tail position: a call at the end is returned, not made.
    pub(crate) fn tail(&mut self, e: &'p Expr, env: &Rc<Frame<'p>>) -> Res<Tail<'p>> {
        match &e.kind {
            ExprKind::Ternary(c, a, b) => {
                if self.expr(c, env)?.truthy() {
                    self.tail(a, env)
                } else {
                    self.tail(b, env)
                }
            }
            ExprKind::Let(args, body) => {
                let frame = env.child_of(e);
                self.bind_sequential(args, &frame)?;
                frame.seal();
                self.stack.push(frame.clone());
                let r = self.tail(body, &frame)?;
                // A call in tail position keeps the `let`'s `$` variables (OpenSCAD's "config
                // variables" survive tail recursion); `finish_tail` unwinds the stack.
                if matches!(r, Tail::Value(_)) {
                    self.stack.pop();
                }
                Ok(r)
            }
            ExprKind::Assert(args, body) => {
                self.assert(args, e.span, env)?;
                match body {
                    Some(b) => self.tail(b, env),
                    None => Ok(Tail::Value(Value::Undef)),
                }
            }
            ExprKind::Echo(args, body) => {
                let line = self.echo_line(args, env)?;
                self.push_echo(line, e.span)?;
                match body {
                    Some(b) => self.tail(b, env),
                    None => Ok(Tail::Value(Value::Undef)),
                }
            }
            ExprKind::Call(callee, args) => self.call(callee, args, e.span, env),
            _ => Ok(Tail::Value(self.expr(e, env)?)),
        }
    }

    /// Runs tail calls until a value results. Frames above `base` belong to the chain; each
    /// iteration replaces them by one frame of the `$` variables they set, then the callee's.
    pub(crate) fn finish_tail(&mut self, t: Tail<'p>, base: usize) -> Res<Value> {
        let first = match &t {
            Tail::Call(def, _, span) => Some((def.def.name.name.clone(), *span)),
            Tail::Closure(_, _, span, name) => Some((name.clone(), *span)),
            Tail::Value(_) => None,
        };
        let r = self.run_tail(t, base);
        if r.is_err()
            && let Some((name, span)) = first
        {
            // The call that hit the depth limit itself is not one of the callers.
            if !std::mem::take(&mut self.untraced) {
                self.trace(&name, span);
            }
        }
        r
    }

    /// [`Interp::finish_tail`]'s loop.
    fn run_tail(&mut self, mut t: Tail<'p>, base: usize) -> Res<Value> {
        let mut iterations = 0usize;
        // OpenSCAD 2021.01 iterates a function's calls to itself in tail position; a tail call
        // to another function (mutual recursion) is a nested call.
        let mut current = 0usize;
        loop {
            let callee = match &t {
                Tail::Value(_) => 0,
                Tail::Call(def, ..) => def.def as *const FunctionDef as usize,
                Tail::Closure(c, ..) => self
                    .closures
                    .get(c.id)
                    .map_or(0, |(_, body, _)| *body as *const Expr as usize),
            };
            if current != 0 && callee != 0 && callee != current {
                let nested = self.stack.len();
                // Mutual recursion nests natively: continue on a new stack segment if needed.
                let r = stacker::maybe_grow(256 * 1024, 8 * 1024 * 1024, || {
                    self.finish_tail(t, nested)
                });
                self.stack.truncate(nested);
                t = Tail::Value(r?);
            } else if callee != 0 {
                current = callee;
            }
            match t {
                Tail::Value(v) => return Ok(v),
                Tail::Call(def, args, span) => {
                    self.step(1, span)?;
                    iterations += 1;
                    if iterations > MAX_TAIL_ITERATIONS {
                        return Err(self.error(
                            format!(
                                "Recursion detected calling function '{}'",
                                def.def.name.name
                            ),
                            span,
                        ));
                    }
                    let Some(denv) = def.env.upgrade() else {
                        return Ok(Value::Undef);
                    };
                    let layout = def.def as *const FunctionDef as usize;
                    let frame = Frame::new(Some(denv.clone()), def.file, layout);
                    self.carry_specials(base);
                    self.stack.push(frame.clone());
                    self.bind_call(&def.def.params, &args, &denv, span, &frame)?;
                    if self.stack.len() > MAX_CALL_DEPTH + 1 {
                        self.untraced = true;
                        return Err(self.error(
                            format!(
                                "Recursion detected calling function '{}'",
                                def.def.name.name
                            ),
                            span,
                        ));
                    }
                    if let Some(f) = self.compiled_fn(def.def)
                        && let Some(v) = self.run_compiled(&f, &frame, &denv, def.file, iterations)
                    {
                        t = Tail::Value(v);
                        continue;
                    }
                    t = self.tail(&def.def.body, &frame)?;
                }
                Tail::Closure(c, args, span, name) => {
                    self.step(1, span)?;
                    iterations += 1;
                    if iterations > MAX_TAIL_ITERATIONS {
                        return Err(self.recursion_error(&name, span));
                    }
                    let Some((params, body, cenv)) = self.closures.get(c.id).cloned() else {
                        return Ok(Value::Undef);
                    };
                    let file = cenv.file();
                    let layout = body as *const Expr as usize;
                    let frame = Frame::new(Some(cenv.clone()), file, layout);
                    self.carry_specials(base);
                    self.stack.push(frame.clone());
                    self.bind_call(params, &args, &cenv, span, &frame)?;
                    if self.stack.len() > MAX_CALL_DEPTH + 1 {
                        self.untraced = true;
                        return Err(self.recursion_error(&name, span));
                    }
                    t = self.tail(body, &frame)?;
                }
            }
        }
    }

    /// OpenSCAD's error for a function value called too deeply: named by the variable it was
    /// called through.
    fn recursion_error(&mut self, name: &str, span: Span) -> Abort {
        if name == "function" {
            self.error("Recursion detected calling function", span)
        } else {
            self.error(
                format!("Recursion detected calling function '{name}'"),
                span,
            )
        }
    }

    /// Replaces the frames above `base` by one holding just the `$` variables they set.
    fn carry_specials(&mut self, base: usize) {
        if self.stack.len() <= base {
            return;
        }
        let carry = Frame::new(None, 0, 0);
        for f in &self.stack[base..] {
            f.copy_vars_to(&carry, true);
        }
        self.stack.truncate(base);
        if !carry.has_no_vars() {
            self.stack.push(carry);
        }
    }

    /// `callee(args)` in tail position: a user function or function value to call, or the value
    /// of a built-in's call.
    fn call(
        &mut self,
        callee: &'p Expr,
        args: &'p [Argument],
        span: Span,
        env: &Rc<Frame<'p>>,
    ) -> Res<Tail<'p>> {
        if let ExprKind::Var(name, cache) = &callee.kind {
            if name.starts_with('$') {
                self.args(args, env)?;
                self.warn("Can't call function on dynamically scoped variable", span);
                return Ok(Tail::Value(Value::Undef));
            }
            let defined = match cache.defined() {
                0 => {
                    let d = self.names.defined(name);
                    cache.set_defined(d);
                    d
                }
                d => d,
            };
            // A variable holding a function literal comes first.
            if defined & BOUND != 0
                && let Some(Value::Function(c)) = self.try_var(name, env)
            {
                let a = CallArgs {
                    args,
                    env: env.clone(),
                };
                return Ok(Tail::Closure(c, a, span, name.clone()));
            }
            if defined & FUNCTION != 0
                && let Some(def) = self.find_function(name, env)
            {
                let a = CallArgs {
                    args,
                    env: env.clone(),
                };
                return Ok(Tail::Call(def, a, span));
            }
            if name.as_str() == "is_undef"
                && let [arg] = args
                && let ExprKind::Var(v, _) = &arg.value.kind
            {
                // is_undef(x) asks; it does not warn about an unknown x.
                let known = if v.starts_with('$') {
                    Some(self.lookup_special(v, env))
                } else {
                    self.try_var(v, env)
                };
                return Ok(Tail::Value(Value::Bool(known.is_none_or(|x| x.is_undef()))));
            }
            if name.as_str() == "parent_module" {
                let a = self.args(args, env)?;
                return Ok(Tail::Value(self.parent_module(&a, span)));
            }
            if let f @ ("dxf_dim" | "dxf_cross") = name.as_str() {
                let a = self.args(args, env)?;
                return Ok(Tail::Value(self.dxf_function(f, &a, span)));
            }
            // Built-ins read (and evaluate) their arguments lazily, in OpenSCAD's order.
            let mut caller = LazyArgs {
                it: self,
                args,
                env,
                span,
                aborted: false,
            };
            let r = builtins::call_lazy(name, &mut caller);
            if caller.aborted {
                return Err(Abort);
            }
            return match r {
                Some(v) => Ok(Tail::Value(v)),
                None => {
                    // Unknown function: 2021.01 does not evaluate the arguments (no warning or
                    // echo from them).
                    self.warn(format!("Ignoring unknown function '{name}'"), span);
                    Ok(Tail::Value(Value::Undef))
                }
            };
        }
        let f = self.expr(callee, env)?;
        match f {
            Value::Function(c) => {
                let a = CallArgs {
                    args,
                    env: env.clone(),
                };
                Ok(Tail::Closure(c, a, span, Name::new("function")))
            }
            other => {
                self.warn(
                    format!("Can't call function on {}", other.type_name()),
                    span,
                );
                Ok(Tail::Value(Value::Undef))
            }
        }
    }

    /// `dxf_dim(file, layer, origin, scale, name)` and `dxf_cross(file, layer, origin, scale)`
    /// with 2021.01's argument checks (arguments by name only; a positional one is "not
    /// supported"). A file that does not exist gives OpenSCAD's warning and `undef`; an existing
    /// one is read by [`crate::formats::dxf`] (its warnings printed, unlocated, as 2021.01 does
    /// at every call) and measured as 2021.01's `dxfdim.cc` does.
    fn dxf_function(&mut self, f: &str, args: &[Arg], span: Span) -> Value {
        let mut raw = String::new();
        let mut given = false;
        let mut layer = String::new();
        let mut name = String::new();
        let mut origin = glam::DVec2::ZERO;
        let mut scale = 1.0;
        for a in args {
            let n = a.name.as_deref().unwrap_or("");
            match n {
                "file" => {
                    raw = a.value.to_str();
                    given = true;
                }
                "layer" => layer = a.value.to_str(),
                "scale" => {
                    if let Some(s) = a.value.as_number() {
                        scale = s;
                    }
                }
                "name" if f == "dxf_dim" => name = a.value.to_str(),
                "origin" => {
                    // 2021.01's `getVec2`: two numbers (kept even when not finite, with the
                    // warning).
                    let v =
                        a.value.as_vector().filter(|v| v.len() == 2).and_then(|v| {
                            Some(glam::DVec2::new(v[0].as_number()?, v[1].as_number()?))
                        });
                    if let Some(v) = v {
                        origin = v;
                    }
                    if !v.is_some_and(|v| v.is_finite()) {
                        self.warn(
                            format!("{f}(..., origin={}) could not be converted", a.value.repr()),
                            span,
                        );
                    }
                }
                other => self.warn(format!("{f}(..., {other}=...) is not supported"), span),
            }
        }
        // 2021.01's `lookup_file`: relative to the calling file's folder, else (deprecated) to
        // the main file's.
        let path = if raw.is_empty() {
            None
        } else {
            Some(self.lookup_dir(&raw, span).join(&raw))
        };
        let Some(path) = path.filter(|p| given && p.exists()) else {
            self.warn(format!("Can't open DXF file '{raw}'!"), span);
            return Value::Undef;
        };
        // 2021.01 reads with $fn = 36 (the fragments do not change dimensions or crosses).
        let frag = crate::eval::node::Fragments {
            fn_: 36.0,
            fa: 0.0,
            fs: 0.0,
        };
        let data = match crate::formats::dxf::read(&path, &layer, origin, scale, &frag) {
            Ok(d) => d,
            Err(msg) => {
                // A folder or an unreadable file: 2021.01 warns and finds nothing.
                self.warn_plain(msg);
                crate::formats::dxf::DxfData::default()
            }
        };
        for w in &data.warnings {
            self.warn_plain(w);
        }
        if f == "dxf_dim" {
            match crate::formats::dxf::dimension(&data, &name) {
                Some(Ok(v)) => return Value::Number(v),
                Some(Err(())) => self.warn(
                    format!("Dimension '{name}' in '{raw}', layer '{layer}' has unsupported type!"),
                    span,
                ),
                None => self.warn(
                    format!("Can't find dimension '{name}' in '{raw}', layer '{layer}'!"),
                    span,
                ),
            }
        } else {
            match crate::formats::dxf::cross(&data) {
                Some(p) => {
                    return Value::vector(vec![Value::Number(p.x), Value::Number(p.y)]);
                }
                None => self.warn(
                    format!("Can't find cross in '{raw}', layer '{layer}'!"),
                    span,
                ),
            }
        }
        Value::Undef
    }

    /// `parent_module(n)`: the name of the `n`-th module up the stack of module calls.
    fn parent_module(&mut self, args: &[Arg], span: Span) -> Value {
        let n = match args.first().map(|a| &a.value) {
            None => 1.0,
            Some(Value::Number(n)) => *n,
            Some(_) => 1.0,
        };
        let depth = self.modules.len();
        if n < 0.0 || (n as usize) >= depth {
            self.warn(
                format!(
                    "Parent module index ({n}) greater than the number of modules on the stack"
                ),
                span,
            );
            return Value::Undef;
        }
        Value::string(&self.modules[depth - 1 - n as usize])
    }

    /// Evaluates call arguments in the caller's frame.
    pub(crate) fn args(&mut self, args: &'p [Argument], env: &Rc<Frame<'p>>) -> Res<ArgList> {
        let mut out = ArgList::with_capacity(args.len());
        for a in args.iter() {
            let value = self.expr(&a.value, env)?;
            out.push(Arg {
                name: a.name.as_ref().map(|n| n.name.clone()),
                value,
            });
        }
        Ok(out)
    }

    /// Binds a user call's arguments in `frame` (its new frame below `denv`, already on the
    /// stack) as 2021.01's `Context::setVariables` does: first every parameter's default
    /// (evaluated in the defining frame), then the warnings about the argument names in the
    /// order written (`EvalContext::resolveArguments`: a name that is not a parameter, a name
    /// given twice, one "Too many unnamed arguments"), then the values, evaluated in the
    /// caller's frame in the iteration order of 2021.01's `std::unordered_map` of them
    /// ([`super::stdmap`]). A value given twice and positional arguments beyond the parameters
    /// are never evaluated; a `$` argument set before another is evaluated is visible to it.
    /// A named argument that is not a parameter is bound too (the frame becomes dynamic).
    /// Seals the frame.
    pub(crate) fn bind_call(
        &mut self,
        params: &'p [Param],
        call: &CallArgs<'p>,
        denv: &Rc<Frame<'p>>,
        span: Span,
        frame: &Rc<Frame<'p>>,
    ) -> Res<()> {
        for p in params.iter() {
            let v = match &p.default {
                Some(d) => self.expr(d, denv)?,
                None => Value::Undef,
            };
            frame.set(&p.name.name, v);
        }
        let mut keys: smallvec::SmallVec<[(&'p Name, &'p Expr); 8]> = smallvec::SmallVec::new();
        let mut pos = 0;
        let mut too_many = false;
        for a in call.args {
            let key = match &a.name {
                Some(n) => {
                    let n = &n.name;
                    if !n.starts_with('$') && !params.iter().any(|p| p.name.name == *n) {
                        self.warn(format!("variable {n} not specified as parameter"), span);
                    }
                    if keys.iter().any(|(k, _)| *k == n) {
                        self.warn(format!("argument {n} supplied more than once"), span);
                    }
                    n
                }
                None => match params.get(pos) {
                    Some(p) => {
                        pos += 1;
                        &p.name.name
                    }
                    None => {
                        if !too_many {
                            self.warn("Too many unnamed arguments supplied", span);
                            too_many = true;
                        }
                        continue;
                    }
                },
            };
            match keys.iter_mut().find(|(k, _)| *k == key) {
                Some(slot) => slot.1 = &a.value,
                None => keys.push((key, &a.value)),
            }
        }
        // The order depends on the call site and the callee only: found once for each pair.
        let site = (call.args.as_ptr() as usize, params.as_ptr() as usize);
        let order = match self.arg_orders.get(&site) {
            Some(o) if o.len() == keys.len() => o.clone(),
            _ => {
                let names: smallvec::SmallVec<[&str; 8]> =
                    keys.iter().map(|(k, _)| k.as_str()).collect();
                let o = stdmap::iteration_order(&names);
                self.arg_orders.insert(site, o.clone());
                o
            }
        };
        for i in order {
            let (name, e) = keys[i];
            let v = self.expr(e, &call.env)?;
            if params.iter().any(|p| p.name.name == *name) {
                frame.set(name, v);
            } else {
                frame.set_extra(name, v);
            }
        }
        frame.seal();
        Ok(())
    }

    /// `let`-style sequential assignment into `frame` (later arguments see earlier ones).
    pub(crate) fn bind_sequential(
        &mut self,
        args: &'p [Argument],
        frame: &Rc<Frame<'p>>,
    ) -> Res<()> {
        self.stack.push(frame.clone());
        let mut r = Ok(());
        for a in args.iter() {
            match self.expr(&a.value, frame) {
                Ok(v) => {
                    if let Some(n) = &a.name {
                        frame.set(&n.name, v);
                    }
                }
                Err(e) => {
                    r = Err(e);
                    break;
                }
            }
        }
        self.stack.pop();
        r
    }
}

/// The arguments of a built-in call, evaluated when the built-in reads them.
struct LazyArgs<'i, 'p> {
    it: &'i mut Interp<'p>,
    args: &'p [Argument],
    env: &'i Rc<Frame<'p>>,
    span: Span,
    /// An argument's evaluation stopped (failed `assert`): the call returns the abort.
    aborted: bool,
}

impl builtins::Caller for LazyArgs<'_, '_> {
    fn arg_count(&self) -> usize {
        self.args.len()
    }

    fn arg(&mut self, i: usize) -> Value {
        if self.aborted {
            return Value::Undef;
        }
        match self.it.expr(&self.args[i].value, self.env) {
            Ok(v) => v,
            Err(Abort) => {
                self.aborted = true;
                Value::Undef
            }
        }
    }

    fn warn(&mut self, msg: String) {
        self.it.warn(msg, self.span);
    }

    fn warn_plain(&mut self, msg: String) {
        self.it.warn_plain(msg);
    }

    fn work(&mut self, elements: usize, len: usize) -> bool {
        if self.aborted {
            return false;
        }
        let r = self
            .it
            .step(elements as u64, self.span)
            .and_then(|()| self.it.check_len(len, self.span));
        if r.is_err() {
            self.aborted = true;
        }
        r.is_ok()
    }
}
