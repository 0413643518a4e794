//! Compiled functions: a user function's body translated, at its first call, into a tree whose
//! local names (parameters, `let` bindings, comprehension variables) are slots of one array per
//! call, so that it runs without frames, name searches or a stack of scopes.
//!
//! Only code without side effects is compiled: expressions, `let`, `assert` (a failing one
//! bails), list comprehensions (not the C-style `for`), calls of user functions by name and of
//! the pure built-in functions. `echo`, function literals, `$` names bound by the function, and
//! the built-ins with state (`rands`, `parent_module`, `dxf_*`) keep a function interpreted.
//!
//! A compiled run is all or nothing. Whenever it meets something the interpreter would report
//! or treat specially (any warning, an unknown name, a function value called, a limit within
//! reach, a used library not loaded yet), it gives up (*bails*) before anything is visible:
//! it has printed nothing and changed nothing but the step count, which is restored. The
//! interpreter then evaluates the same call from its start, so results, messages and their
//! order are the interpreter's exactly. A function whose compiled run bailed is not run
//! compiled again, which bounds the work wasted on bailing to one run per function.
//!
//! The interpreter enters compiled code when it calls a user function whose frame it has bound
//! (see `Interp::run_tail`): argument evaluation, with its warnings and order, stays the
//! interpreter's; only the body runs compiled.

use std::cell::{Cell, RefCell};
use std::rc::{Rc, Weak};

use smallvec::SmallVec;

use super::builtin_modules::{Builtin, BuiltinModule, arguments_warn};
use super::builtins;
use super::frame::{DefTable, Frame, find_var};
use super::interp::Interp;
use super::iteration::range_len;
use super::limits::{
    MAX_CALL_DEPTH, MAX_FOR_MODULE_RANGE, MAX_RANGE_ELEMENTS, MAX_TAIL_ITERATIONS,
};
use super::names::{BOUND, FUNCTION, NameSets};
use super::node::{Node, NodeKind, Tags};
use super::ops;
use super::value::{Range, Value};
use crate::syntax::ast::*;

/// The compiled form of the construct at address `key` in `map`, compiled at the first ask
/// (`None` remembered too: the construct cannot be compiled).
fn cached<T>(
    map: &mut rustc_hash::FxHashMap<usize, Option<Rc<T>>>,
    key: usize,
    compile: impl FnOnce() -> Option<T>,
) -> Option<Rc<T>> {
    map.entry(key)
        .or_insert_with(|| compile().map(Rc::new))
        .clone()
}

/// A compiled run gave up: the interpreter evaluates the call instead.
pub(crate) struct Bail;

type CRes<T> = Result<T, Bail>;

/// Deepest nesting of expressions in a compiled body (deeper ones stay interpreted, whose
/// evaluation checks the native stack as it goes).
const MAX_COMPILED_NESTING: u32 = 64;

/// Bindings into slots (`None`: an argument without a name, evaluated and dropped), each with
/// its value: a `let`'s or a `for`'s.
type Binds<'p> = Box<[(Option<u32>, CExpr<'p>)]>;

/// A compiled expression.
pub(crate) enum CExpr<'p> {
    /// A number literal.
    Num(f64),
    /// Another literal (boxed: an expression then has no niche in a value's tag to decode).
    Const(Box<Value>),
    /// A slot of the current call.
    Local(u32),
    /// A variable of the function's defining scopes, with where it was last found and its
    /// value in the current run.
    Free(&'p Name, VarCache, Memo),
    /// A `$` variable (dynamic), with its value in the current run.
    Dollar(&'p Name, Memo),
    Unary(UnOp, Box<CExpr<'p>>),
    Binary(BinOp, Box<CExpr<'p>>, Box<CExpr<'p>>),
    And(Box<CExpr<'p>>, Box<CExpr<'p>>),
    Or(Box<CExpr<'p>>, Box<CExpr<'p>>),
    Ternary(Box<CExpr<'p>>, Box<CExpr<'p>>, Box<CExpr<'p>>),
    Index(Box<CExpr<'p>>, Box<CExpr<'p>>),
    Member(Box<CExpr<'p>>, &'p Name),
    Range(Box<CExpr<'p>>, Option<Box<CExpr<'p>>>, Box<CExpr<'p>>),
    Vector(Box<[CElem<'p>]>),
    /// `let`: sequential bindings into slots (`None`: an argument without a name, evaluated
    /// and dropped), then the body.
    Let(Binds<'p>, Box<CExpr<'p>>),
    /// `assert(condition) body`: bails unless the condition holds.
    Assert(Box<CExpr<'p>>, Option<Box<CExpr<'p>>>),
    /// A call of a user function by name.
    Call(Box<CallSite<'p>>),
    /// `is_undef(variable)`: asks without a warning.
    IsUndef(Box<CExpr<'p>>),
    /// A pure built-in function.
    Builtin(Box<BuiltinCall<'p>>),
}

/// A variable's value found in one compiled run from one frame. Nothing changes a frame or the
/// stack of frames while compiled code runs (it has no side effects and never calls the
/// interpreter), so within a run a variable looked up from the same frame has the same value:
/// the memo holds it for the run (`Interp::cepoch`) and the frame's address.
#[derive(Default)]
pub(crate) struct Memo {
    run: Cell<u64>,
    env: Cell<usize>,
    value: Cell<Option<Value>>,
}

impl Memo {
    /// The remembered value for `run` in the frame at `env`, if any.
    #[inline]
    fn get(&self, run: u64, env: usize) -> Option<Value> {
        if self.run.get() != run || self.env.get() != env {
            return None;
        }
        let v = self.value.take();
        let out = v.clone();
        self.value.set(v);
        out
    }

    #[inline]
    fn set(&self, run: u64, env: usize, v: &Value) {
        self.run.set(run);
        self.env.set(env);
        self.value.set(Some(v.clone()));
    }
}

/// A copy of a leaf operand (slot, number, variable) for a condition made on the fly.
fn clone_leaf<'p>(e: &CExpr<'p>) -> CExpr<'p> {
    match e {
        CExpr::Local(k) => CExpr::Local(*k),
        CExpr::Num(x) => CExpr::Num(*x),
        CExpr::Free(n, _, _) => CExpr::Free(n, VarCache::default(), Memo::default()),
        CExpr::Dollar(n, _) => CExpr::Dollar(n, Memo::default()),
        _ => CExpr::Const(Box::new(Value::Undef)),
    }
}

/// A compiled list-comprehension element.
pub(crate) enum CElem<'p> {
    Expr(CExpr<'p>),
    /// `for`: each variable's slot (if named) and list, outermost first.
    For(Binds<'p>, Box<CElem<'p>>),
    If(CExpr<'p>, Box<CElem<'p>>, Option<Box<CElem<'p>>>),
    Let(Binds<'p>, Box<CElem<'p>>),
    /// `each`, and whether its body is itself a generator (whose values are spliced).
    Each(Box<CElem<'p>>, bool),
}

/// Before a call by name: a variable of that name holding a function would be called instead.
pub(crate) enum VarCheck<'p> {
    /// No scope of the program binds the name.
    None,
    /// A slot of the current call has the name.
    Local(u32),
    /// A defining scope may bind it.
    Free(&'p Name, VarCache),
}

/// A user function called by name.
pub(crate) struct CallSite<'p> {
    name: &'p Name,
    args: Box<[(Option<&'p Name>, CExpr<'p>)]>,
    check: VarCheck<'p>,
    /// The callee found from the last caller frame.
    resolved: RefCell<Option<Resolved<'p, CFunc<'p>>>>,
}

/// A pure built-in function's call.
pub(crate) struct BuiltinCall<'p> {
    name: &'p Name,
    args: Box<[CExpr<'p>]>,
    check: VarCheck<'p>,
}

/// A call site's callee (a compiled function or module), valid while the caller's frame is
/// the one it was found from (the weak reference keeps that frame's address from being
/// reused).
struct Resolved<'p, T> {
    from: Weak<Frame<'p>>,
    callee: Rc<T>,
    env: Weak<Frame<'p>>,
    file: usize,
    /// Each argument's parameter slot.
    plan: Rc<[u32]>,
}

/// A resolved callee: the compiled code, its defining frame and file, the argument plan.
type Callee<'p, T> = (Rc<T>, Rc<Frame<'p>>, usize, Rc<[u32]>);

impl<'p, T> Resolved<'p, T> {
    /// The callee for a caller running in `env`, if this is still it (and it has not failed).
    fn get(
        cell: &RefCell<Option<Self>>,
        env: &Rc<Frame<'p>>,
        failed: impl Fn(&T) -> bool,
    ) -> Option<Callee<'p, T>> {
        let r = cell.borrow();
        let r = r.as_ref()?;
        if !std::ptr::eq(r.from.as_ptr(), Rc::as_ptr(env)) || failed(&r.callee) {
            return None;
        }
        let denv = r.env.upgrade()?;
        Some((r.callee.clone(), denv, r.file, r.plan.clone()))
    }
}

/// A compiled user function, or a compiled list comprehension outside functions (no
/// parameters).
pub(crate) struct CFunc<'p> {
    /// The parameters as written (none for a comprehension).
    written: &'p [Param],
    /// Distinct parameter names, in order: the first slots.
    params: Box<[&'p Name]>,
    /// Each parameter's slot and default, in the order written.
    defaults: Box<[(u32, Option<CExpr<'p>>)]>,
    nslots: usize,
    body: CExpr<'p>,
    /// A compiled run of it bailed: it runs interpreted from now on.
    failed: Cell<bool>,
}

/// One running call of a compiled function.
#[derive(Clone, Copy)]
struct Act<'a, 'p> {
    /// Its first slot in [`Interp::cstack`].
    base: usize,
    /// The function's defining frame.
    env: &'a Rc<Frame<'p>>,
    /// The file of the function's code.
    file: usize,
    func: &'a CFunc<'p>,
}

/// The compiler's view of one function.
struct Compiler<'n, 'p> {
    names: &'n NameSets,
    scope: Vec<(&'p Name, u32)>,
    nslots: u32,
    nesting: u32,
    /// `$children` or `$parent_modules` was read (a module body that does stays interpreted:
    /// compiled module calls keep no module stack).
    module_info: Cell<bool>,
}

/// Compiles `def`, or `None` if it uses anything outside the compiled subset.
pub(crate) fn compile<'p>(def: &'p FunctionDef, names: &NameSets) -> Option<CFunc<'p>> {
    let (mut c, (params, defaults)) = Compiler::with_params(&def.params, names)?;
    let body = c.expr(&def.body)?;
    Some(CFunc {
        written: &def.params,
        params: params.into_boxed_slice(),
        defaults: defaults.into_boxed_slice(),
        nslots: c.nslots as usize,
        body,
        failed: Cell::new(false),
    })
}

/// Compiles an expression evaluated outside compiled functions (a list comprehension in a
/// module or at the top level): every name not bound in it is looked up from the frame it runs
/// in.
pub(crate) fn compile_expr<'p>(e: &'p Expr, names: &NameSets) -> Option<CFunc<'p>> {
    let mut c = Compiler {
        names,
        scope: Vec::new(),
        nslots: 0,
        nesting: 0,
        module_info: Cell::new(false),
    };
    let body = c.expr(e)?;
    Some(CFunc {
        written: &[],
        params: Box::new([]),
        defaults: Box::new([]),
        nslots: c.nslots as usize,
        body,
        failed: Cell::new(false),
    })
}

/// A function's or module's distinct parameter names (its first slots) and each parameter's
/// slot and compiled default, in the order written.
type CompiledParams<'p> = (Vec<&'p Name>, Vec<(u32, Option<CExpr<'p>>)>);

impl<'n, 'p> Compiler<'n, 'p> {
    /// A compiler for a body with parameters `written` in scope, and the compiled parameters;
    /// `None` if a parameter is a `$` name.
    fn with_params(
        written: &'p [Param],
        names: &'n NameSets,
    ) -> Option<(Compiler<'n, 'p>, CompiledParams<'p>)> {
        let mut params: Vec<&'p Name> = Vec::new();
        for p in written.iter() {
            if p.name.name.starts_with('$') {
                return None;
            }
            if !params.contains(&&p.name.name) {
                params.push(&p.name.name);
            }
        }
        let mut c = Compiler {
            names,
            scope: Vec::new(),
            nslots: params.len() as u32,
            nesting: 0,
            module_info: Cell::new(false),
        };
        // Defaults are evaluated in the defining scope: no parameter is visible to them.
        let mut defaults = Vec::with_capacity(written.len());
        for p in written.iter() {
            let slot = params.iter().position(|n| **n == p.name.name)? as u32;
            let d = match &p.default {
                Some(e) => Some(c.expr(e)?),
                None => None,
            };
            defaults.push((slot, d));
        }
        for (i, n) in params.iter().enumerate() {
            c.scope.push((n, i as u32));
        }
        Some((c, (params, defaults)))
    }
}

impl<'p> Compiler<'_, 'p> {
    fn new_slot(&mut self) -> u32 {
        self.nslots += 1;
        self.nslots - 1
    }

    fn local(&self, n: &str) -> Option<u32> {
        self.scope
            .iter()
            .rev()
            .find(|(k, _)| k.as_str() == n)
            .map(|&(_, s)| s)
    }

    fn boxed(&mut self, e: &'p Expr) -> Option<Box<CExpr<'p>>> {
        self.expr(e).map(Box::new)
    }

    fn expr(&mut self, e: &'p Expr) -> Option<CExpr<'p>> {
        if self.nesting >= MAX_COMPILED_NESTING {
            return None;
        }
        self.nesting += 1;
        let r = self.expr_inner(e);
        self.nesting -= 1;
        r
    }

    fn expr_inner(&mut self, e: &'p Expr) -> Option<CExpr<'p>> {
        Some(match &e.kind {
            ExprKind::Undef => CExpr::Const(Box::new(Value::Undef)),
            ExprKind::Bool(b) => CExpr::Const(Box::new(Value::Bool(*b))),
            ExprKind::Number(n) => CExpr::Num(*n),
            ExprKind::String(s) => CExpr::Const(Box::new(Value::string(s))),
            ExprKind::Var(n, _) => self.var(n),
            ExprKind::Range { start, step, end } => CExpr::Range(
                self.boxed(start)?,
                match step {
                    Some(s) => Some(self.boxed(s)?),
                    None => None,
                },
                self.boxed(end)?,
            ),
            ExprKind::Vector(els) => CExpr::Vector(
                els.iter()
                    .map(|el| self.element(el))
                    .collect::<Option<_>>()?,
            ),
            ExprKind::Unary(op, a) => CExpr::Unary(*op, self.boxed(a)?),
            ExprKind::Binary(BinOp::And, a, b) => CExpr::And(self.boxed(a)?, self.boxed(b)?),
            ExprKind::Binary(BinOp::Or, a, b) => CExpr::Or(self.boxed(a)?, self.boxed(b)?),
            ExprKind::Binary(op, a, b) => CExpr::Binary(*op, self.boxed(a)?, self.boxed(b)?),
            ExprKind::Ternary(c, a, b) => {
                CExpr::Ternary(self.boxed(c)?, self.boxed(a)?, self.boxed(b)?)
            }
            ExprKind::Index(v, i) => CExpr::Index(self.boxed(v)?, self.boxed(i)?),
            ExprKind::Member(v, m) => CExpr::Member(self.boxed(v)?, m),
            ExprKind::Let(args, body) => {
                let mark = self.scope.len();
                let binds = self.bindings(args, Some(mark));
                let body = binds.as_ref().and_then(|_| self.boxed(body));
                self.scope.truncate(mark);
                CExpr::Let(binds?, body?)
            }
            ExprKind::Call(callee, args) => self.call(callee, args)?,
            ExprKind::Assert(args, body) => {
                // As `Interp::assert`: the condition by name or first position; the message is
                // read only when the assertion fails (and the run bails then).
                let mut cond = None;
                let mut pos = 0;
                for a in args.iter() {
                    match a.name.as_ref().map(|n| n.name.as_str()) {
                        Some("condition") => cond = Some(&a.value),
                        Some(_) => {}
                        None => {
                            if pos == 0 {
                                cond = Some(&a.value);
                            }
                            pos += 1;
                        }
                    }
                }
                CExpr::Assert(
                    self.boxed(cond?)?,
                    match body {
                        Some(b) => Some(self.boxed(b)?),
                        None => None,
                    },
                )
            }
            ExprKind::Echo(..) | ExprKind::Function(..) => return None,
        })
    }

    fn var(&self, n: &'p Name) -> CExpr<'p> {
        if n.starts_with('$') {
            if matches!(n.as_str(), "$children" | "$parent_modules") {
                self.module_info.set(true);
            }
            CExpr::Dollar(n, Memo::default())
        } else if let Some(s) = self.local(n) {
            CExpr::Local(s)
        } else {
            CExpr::Free(n, VarCache::default(), Memo::default())
        }
    }

    /// `let`-style sequential bindings: a later one sees the earlier ones, and a name bound
    /// twice in one `let` is one slot (`reuse_above`: the scope's length before the `let`; a
    /// `for`'s variables pass `None`: each is a new nested variable).
    fn bindings(&mut self, args: &'p [Argument], reuse_above: Option<usize>) -> Option<Binds<'p>> {
        let mut out = Vec::with_capacity(args.len());
        for a in args.iter() {
            let v = self.expr(&a.value)?;
            let slot = match &a.name {
                None => None,
                Some(n) if n.name.starts_with('$') => return None,
                Some(n) => {
                    let again = reuse_above.and_then(|mark| {
                        self.scope[mark..]
                            .iter()
                            .find(|(k, _)| **k == n.name)
                            .map(|&(_, s)| s)
                    });
                    Some(again.unwrap_or_else(|| {
                        let s = self.new_slot();
                        self.scope.push((&n.name, s));
                        s
                    }))
                }
            };
            out.push((slot, v));
        }
        Some(out.into_boxed_slice())
    }

    fn check(&self, name: &'p Name) -> VarCheck<'p> {
        if let Some(s) = self.local(name) {
            VarCheck::Local(s)
        } else if self.names.defined(name) & BOUND != 0 {
            VarCheck::Free(name, VarCache::default())
        } else {
            VarCheck::None
        }
    }

    fn call(&mut self, callee: &'p Expr, args: &'p [Argument]) -> Option<CExpr<'p>> {
        let ExprKind::Var(name, _) = &callee.kind else {
            return None;
        };
        if name.starts_with('$') {
            return None;
        }
        let check = self.check(name);
        if self.names.defined(name) & FUNCTION != 0 {
            let args = args
                .iter()
                .map(|a| Some((a.name.as_ref().map(|n| &n.name), self.expr(&a.value)?)))
                .collect::<Option<_>>()?;
            return Some(CExpr::Call(Box::new(CallSite {
                name,
                args,
                check,
                resolved: RefCell::new(None),
            })));
        }
        if name.as_str() == "is_undef"
            && let [arg] = args
            && let ExprKind::Var(v, _) = &arg.value.kind
        {
            if !matches!(check, VarCheck::None) {
                // A variable named `is_undef`: left to the interpreter.
                return None;
            }
            return Some(CExpr::IsUndef(Box::new(self.var(v))));
        }
        if !builtins::is_pure(name) {
            return None;
        }
        let args = args
            .iter()
            .map(|a| self.expr(&a.value))
            .collect::<Option<_>>()?;
        Some(CExpr::Builtin(Box::new(BuiltinCall { name, args, check })))
    }

    fn element(&mut self, el: &'p Element) -> Option<CElem<'p>> {
        let c = match el {
            Element::Expr(e) => return Some(CElem::Expr(self.expr(e)?)),
            Element::Comp(c) => c,
        };
        if self.nesting >= MAX_COMPILED_NESTING {
            return None;
        }
        self.nesting += 1;
        let r = self.comprehension(&c.kind);
        self.nesting -= 1;
        r
    }

    fn comprehension(&mut self, kind: &'p CompKind) -> Option<CElem<'p>> {
        Some(match kind {
            CompKind::For(args, body) => {
                let mark = self.scope.len();
                let r = self.for_vars(args).and_then(|vars| {
                    let body = self.element(body)?;
                    Some(CElem::For(vars, Box::new(body)))
                });
                self.scope.truncate(mark);
                r?
            }
            CompKind::ForC { .. } => return None,
            CompKind::Each(body) => {
                let splice = matches!(body, Element::Comp(_));
                CElem::Each(Box::new(self.element(body)?), splice)
            }
            CompKind::If {
                cond,
                then,
                otherwise,
            } => CElem::If(
                self.expr(cond)?,
                Box::new(self.element(then)?),
                match otherwise {
                    Some(o) => Some(Box::new(self.element(o)?)),
                    None => None,
                },
            ),
            CompKind::Let(args, body) => {
                let mark = self.scope.len();
                let binds = self.bindings(args, Some(mark));
                let body = binds.as_ref().and_then(|_| self.element(body));
                self.scope.truncate(mark);
                CElem::Let(binds?, Box::new(body?))
            }
        })
    }

    /// A `for`'s variables: each list sees the variables before it.
    fn for_vars(&mut self, args: &'p [Argument]) -> Option<Binds<'p>> {
        self.bindings(args, None)
    }
}

/// Each argument's parameter slot, as 2021.01 matches arguments to parameters
/// (`Interp::bind_call`); `None` where the interpreter would warn (an unknown or repeated name,
/// too many positional arguments) or bind a `$` name.
fn plan(f: &CFunc<'_>, args: &[(Option<&Name>, CExpr<'_>)]) -> Option<Rc<[u32]>> {
    let params = f.written;
    let mut keys: SmallVec<[&Name; 8]> = SmallVec::new();
    let mut out = Vec::with_capacity(args.len());
    let mut pos = 0;
    for (name, _) in args {
        let key = match name {
            Some(n) => {
                if n.starts_with('$') || !params.iter().any(|p| p.name.name == **n) {
                    return None;
                }
                if keys.contains(n) {
                    return None;
                }
                *n
            }
            None => {
                let p = params.get(pos)?;
                pos += 1;
                &p.name.name
            }
        };
        if !keys.contains(&key) {
            keys.push(key);
        }
        out.push(f.params.iter().position(|n| *n == key)? as u32);
    }
    Some(out.into())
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
    fn enter<T>(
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
    fn cbody(&mut self, act: Act<'_, 'p>, mut iterations: usize) -> CRes<Value> {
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
    fn cstep_len(&mut self, len: usize) -> CRes<()> {
        self.steps += 1;
        if self.steps > self.limits.max_steps || len > self.limits.max_vector_len {
            return Err(Bail);
        }
        Ok(())
    }

    fn cstep(&mut self, n: u64) -> CRes<()> {
        self.steps += n;
        if self.steps > self.limits.max_steps {
            return Err(Bail);
        }
        Ok(())
    }

    fn cbind(&mut self, binds: &[(Option<u32>, CExpr<'p>)], act: Act<'_, 'p>) -> CRes<()> {
        for (slot, e) in binds.iter() {
            let v = self.ce(e, act)?;
            if let Some(s) = slot {
                self.cstack[act.base + *s as usize] = v;
            }
        }
        Ok(())
    }

    /// Bails if a variable named like the callee holds a function (which would be called).
    fn ccheck(&self, check: &VarCheck<'p>, act: Act<'_, 'p>) -> CRes<()> {
        if self.closures.is_empty() {
            // No function literal was evaluated: no variable holds a function.
            return Ok(());
        }
        let v = match check {
            VarCheck::None => return Ok(()),
            VarCheck::Local(s) => Some(self.cstack[act.base + *s as usize].clone()),
            VarCheck::Free(n, cache) => find_var(n, cache, act.env),
        };
        match v {
            Some(Value::Function(_)) => Err(Bail),
            _ => Ok(()),
        }
    }

    /// A call site's callee, its defining frame and file, and the argument plan.
    fn resolve(&mut self, site: &CallSite<'p>, act: Act<'_, 'p>) -> CRes<Callee<'p, CFunc<'p>>> {
        self.ccheck(&site.check, act)?;
        self.resolve_callee(
            &site.resolved,
            site.name,
            &site.args,
            act,
            Frame::functions,
            Self::compiled_fn,
            |f: &CFunc<'p>| f,
        )
    }

    /// The callee of a call site (a function or a module), from the site's cache while the
    /// caller's frame is the one it was found from, else looked up (without loading a used
    /// library: that would evaluate its assignments), compiled and cached with its argument
    /// plan.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn resolve_callee<D, T>(
        &mut self,
        cell: &RefCell<Option<Resolved<'p, T>>>,
        name: &Name,
        args: &[(Option<&'p Name>, CExpr<'p>)],
        act: Act<'_, 'p>,
        table: for<'f> fn(&'f Frame<'p>) -> &'f DefTable<'p, D>,
        compile: impl FnOnce(&mut Self, &'p D) -> Option<Rc<T>>,
        code: impl Fn(&T) -> &CFunc<'p>,
    ) -> CRes<Callee<'p, T>> {
        if let Some(c) = Resolved::get(cell, act.env, |t: &T| code(t).failed.get()) {
            return Ok(c);
        }
        let def = self
            .find_loaded_def(name, act.env, act.file, table)
            .ok()
            .flatten()
            .ok_or(Bail)?;
        let callee = compile(self, def.def).ok_or(Bail)?;
        let env = def.env.upgrade().ok_or(Bail)?;
        let plan = plan(code(&callee), args).ok_or(Bail)?;
        *cell.borrow_mut() = Some(Resolved {
            from: Rc::downgrade(act.env),
            callee: callee.clone(),
            env: def.env.clone(),
            file: def.file,
            plan: plan.clone(),
        });
        Ok((callee, env, def.file, plan))
    }

    /// Every parameter's default into its slot (evaluated in the defining frame, `act` being
    /// the callee's).
    fn cdefaults(&mut self, act: Act<'_, 'p>) -> CRes<()> {
        for (slot, d) in act.func.defaults.iter() {
            let v = match d {
                Some(e) => self.ce(e, act)?,
                None => Value::Undef,
            };
            self.cstack[act.base + *slot as usize] = v;
        }
        Ok(())
    }

    fn ccall(&mut self, site: &CallSite<'p>, act: Act<'_, 'p>) -> CRes<Value> {
        let (func, env, file, plan) = self.resolve(site, act)?;
        self.ccall_to(site, act, &func, &env, file, &plan)
    }

    /// A call of `func` (defined in `env`) from `act`: a new set of slots.
    fn ccall_to(
        &mut self,
        site: &CallSite<'p>,
        act: Act<'_, 'p>,
        func: &CFunc<'p>,
        env: &Rc<Frame<'p>>,
        file: usize,
        plan: &[u32],
    ) -> CRes<Value> {
        self.cstep(1)?;
        if self.cdepth + 1 > MAX_CALL_DEPTH / 2 {
            return Err(Bail);
        }
        let base = self.cstack.len();
        self.cstack.resize(base + func.nslots, Value::Undef);
        let callee = Act {
            base,
            env,
            file,
            func,
        };
        // The defaults, then the arguments (evaluated in the caller's slots) into the callee's.
        let r = self.cdefaults(callee).and_then(|()| {
            for ((_, a), &slot) in site.args.iter().zip(plan) {
                let v = self.ce(a, act)?;
                self.cstack[base + slot as usize] = v;
            }
            self.cdepth += 1;
            let r = stacker::maybe_grow(256 * 1024, 8 * 1024 * 1024, || self.cbody(callee, 0));
            self.cdepth -= 1;
            r
        });
        self.cstack.truncate(base);
        r
    }

    /// A free or `$` variable's value, remembered for the run.
    #[inline]
    fn cvar(&self, e: &CExpr<'p>, act: Act<'_, 'p>) -> CRes<Value> {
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
    fn ce(&mut self, e: &CExpr<'p>, act: Act<'_, 'p>) -> CRes<Value> {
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
    fn ctruthy(&mut self, e: &CExpr<'p>, act: Act<'_, 'p>) -> CRes<bool> {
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

    fn celem(&mut self, el: &CElem<'p>, act: Act<'_, 'p>, out: &mut Vec<Value>) -> CRes<()> {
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
                        Value::String(s) if !splice => out.extend(super::value::string_chars(&s)),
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
                for v in super::value::string_chars(s) {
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
        (items, s, a, b, t): (&super::value::List, usize, &CExpr<'p>, &CExpr<'p>, usize),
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

// ------------------------------------------------------------------------- module loops

/// A compiled `for` (or `intersection_for`) module: its variables and the instances of its
/// body, with the slots and the failure flag in `func` (whose body is unused).
pub(crate) struct CLoop<'p> {
    func: CFunc<'p>,
    vars: Binds<'p>,
    body: Box<[CStmt<'p>]>,
}

/// A compiled module instantiation inside a compiled loop or module body.
pub(crate) enum CStmt<'p> {
    Builtin(Box<CBuiltin<'p>>),
    /// A user module call (without children).
    User(Box<CUserCall<'p>>),
    /// A nested `for` / `intersection_for`.
    For {
        span: crate::diag::Span,
        tags: Tags,
        intersection: bool,
        vars: Binds<'p>,
        body: Box<[CStmt<'p>]>,
    },
    If {
        span: crate::diag::Span,
        tags: Tags,
        cond: CExpr<'p>,
        then: Box<[CStmt<'p>]>,
        otherwise: Option<Box<[CStmt<'p>]>>,
    },
}

/// A user module call in compiled code: no child block, no `$` argument.
pub(crate) struct CUserCall<'p> {
    span: crate::diag::Span,
    tags: Tags,
    name: &'p Name,
    args: Box<[(Option<&'p Name>, CExpr<'p>)]>,
    /// The module found from the last caller frame.
    resolved: RefCell<Option<Resolved<'p, CModule<'p>>>>,
}

/// A compiled user module body: parameters and the body's assignments in slots (`func`), the
/// assignments in OpenSCAD's order, the instances.
pub(crate) struct CModule<'p> {
    func: CFunc<'p>,
    assigns: Binds<'p>,
    stmts: Box<[CStmt<'p>]>,
}

/// Compiles a user module's body, or `None` if it defines functions or modules, includes
/// files, reads `$children` or `$parent_modules`, binds `$` names, overwrites a parameter with
/// a literal (which warns at each call), or instantiates anything compiled loops do not.
pub(crate) fn compile_module<'p>(def: &'p ModuleDef, names: &NameSets) -> Option<CModule<'p>> {
    let (mut c, (params, defaults)) = Compiler::with_params(&def.params, names)?;
    // The body as the interpreter collects a scope: blocks spliced, each name assigned at its
    // first position with its last value, the instances after.
    let mut assigned: Vec<(&'p Name, &'p Expr)> = Vec::new();
    let mut instances: Vec<(&'p Instance, crate::diag::Span)> = Vec::new();
    fn walk<'p>(
        st: &'p Stmt,
        assigned: &mut Vec<(&'p Name, &'p Expr)>,
        instances: &mut Vec<(&'p Instance, crate::diag::Span)>,
    ) -> Option<()> {
        match &st.kind {
            StmtKind::Empty => {}
            StmtKind::Block(b) => {
                for s in b.iter() {
                    walk(s, assigned, instances)?;
                }
            }
            StmtKind::Assign(a) => match assigned.iter_mut().find(|(n, _)| **n == a.name.name) {
                Some(slot) => slot.1 = &a.value,
                None => assigned.push((&a.name.name, &a.value)),
            },
            StmtKind::Instance(i) => instances.push((i, st.span)),
            _ => return None,
        }
        Some(())
    }
    walk(&def.body, &mut assigned, &mut instances)?;
    let mut assigns = Vec::with_capacity(assigned.len());
    for (name, e) in &assigned {
        let literal = matches!(
            e.kind,
            ExprKind::Number(_) | ExprKind::String(_) | ExprKind::Bool(_) | ExprKind::Undef
        );
        if name.starts_with('$') || (literal && params.contains(name)) {
            return None;
        }
        // Each assignment sees the parameters and the assignments before it.
        let v = c.expr(e)?;
        let s = c.new_slot();
        c.scope.push((name, s));
        assigns.push((Some(s), v));
    }
    let mut stmts = Vec::new();
    for (i, span) in &instances {
        if let Some(st) = c.instance(i, *span)? {
            stmts.push(st);
        }
    }
    if c.module_info.get() {
        return None;
    }
    Some(CModule {
        func: CFunc {
            written: &def.params,
            params: params.into_boxed_slice(),
            defaults: defaults.into_boxed_slice(),
            nslots: c.nslots as usize,
            body: CExpr::Num(0.0),
            failed: Cell::new(false),
        },
        assigns: assigns.into_boxed_slice(),
        stmts: stmts.into_boxed_slice(),
    })
}

/// A built-in module call in a compiled loop.
pub(crate) struct CBuiltin<'p> {
    span: crate::diag::Span,
    tags: Tags,
    /// The module's row in the table.
    module: &'static BuiltinModule,
    args: Box<[(Option<&'p Name>, CExpr<'p>)]>,
    children: Box<[CStmt<'p>]>,
    /// A primitive: its children are never instantiated.
    leaf: bool,
}

/// Compiles the `for` module instance `inst`, or `None` if its body uses anything but
/// built-in modules that compile (`BuiltinModule::compiles`), `if` and nested `for` loops (with `#` and `%`),
/// without assignments, `$` arguments or `$` loop variables.
pub(crate) fn compile_loop<'p>(inst: &'p Instance, names: &NameSets) -> Option<CLoop<'p>> {
    let InstanceKind::Call { name, args, child } = &inst.kind else {
        return None;
    };
    if !matches!(
        Builtin::of(&name.name),
        Some(Builtin::For | Builtin::IntersectionFor)
    ) || names.modules.contains(&name.name)
    {
        return None;
    }
    let mut c = Compiler {
        names,
        scope: Vec::new(),
        nslots: 0,
        nesting: 0,
        module_info: Cell::new(false),
    };
    let vars = c.for_vars(args)?;
    let mut body = Vec::new();
    c.stmt_list(child, &mut body)?;
    if c.module_info.get() {
        return None;
    }
    Some(CLoop {
        func: CFunc {
            written: &[],
            params: Box::new([]),
            defaults: Box::new([]),
            nslots: c.nslots as usize,
            body: CExpr::Num(0.0),
            failed: Cell::new(false),
        },
        vars,
        body: body.into_boxed_slice(),
    })
}

impl<'p> Compiler<'_, 'p> {
    /// The instances of a child statement (none, one, or a block of instances).
    fn stmt_list(&mut self, st: &'p Stmt, out: &mut Vec<CStmt<'p>>) -> Option<()> {
        if self.nesting >= MAX_COMPILED_NESTING {
            return None;
        }
        self.nesting += 1;
        let r = match &st.kind {
            StmtKind::Empty => Some(()),
            StmtKind::Instance(i) => self.instance(i, st.span).map(|c| out.extend(c)),
            StmtKind::Block(b) => b.iter().try_for_each(|s| self.stmt_list(s, out)),
            _ => None,
        };
        self.nesting -= 1;
        r
    }

    /// An instance: `Some(None)` for a disabled one (`*`).
    fn instance(&mut self, i: &'p Instance, span: crate::diag::Span) -> Option<Option<CStmt<'p>>> {
        let mut tags = Tags::default();
        for m in i.modifiers.iter() {
            match m {
                Modifier::Root => return None,
                Modifier::Highlight => tags.highlight = true,
                Modifier::Background => tags.background = true,
                Modifier::Disable => return Some(None),
            }
        }
        Some(Some(match &i.kind {
            InstanceKind::If {
                cond,
                then,
                otherwise,
            } => {
                let cond = self.expr(cond)?;
                let mut t = Vec::new();
                self.stmt_list(then, &mut t)?;
                let otherwise = match otherwise {
                    Some(o) => {
                        let mut v = Vec::new();
                        self.stmt_list(o, &mut v)?;
                        Some(v.into_boxed_slice())
                    }
                    None => None,
                };
                CStmt::If {
                    span,
                    tags,
                    cond,
                    then: t.into_boxed_slice(),
                    otherwise,
                }
            }
            InstanceKind::Call { name, args, child } => {
                let n = name.name.as_str();
                if self.names.modules.contains(n) {
                    if !matches!(child.kind, StmtKind::Empty)
                        || args
                            .iter()
                            .any(|a| a.name.as_ref().is_some_and(|n| n.name.starts_with('$')))
                    {
                        return None;
                    }
                    let args = args
                        .iter()
                        .map(|a| Some((a.name.as_ref().map(|n| &n.name), self.expr(&a.value)?)))
                        .collect::<Option<_>>()?;
                    return Some(Some(CStmt::User(Box::new(CUserCall {
                        span,
                        tags,
                        name: &name.name,
                        args,
                        resolved: RefCell::new(None),
                    }))));
                }
                let id = Builtin::of(n);
                if matches!(id, Some(Builtin::For | Builtin::IntersectionFor)) {
                    let mark = self.scope.len();
                    let r = self.for_vars(args).and_then(|vars| {
                        let mut body = Vec::new();
                        self.stmt_list(child, &mut body)?;
                        Some((vars, body))
                    });
                    self.scope.truncate(mark);
                    let (vars, body) = r?;
                    return Some(Some(CStmt::For {
                        span,
                        tags,
                        intersection: id == Some(Builtin::IntersectionFor),
                        vars,
                        body: body.into_boxed_slice(),
                    }));
                }
                let info = id?.module();
                if !info.compiles
                    || args
                        .iter()
                        .any(|a| a.name.as_ref().is_some_and(|n| n.name.starts_with('$')))
                {
                    return None;
                }
                let leaf = info.primitive();
                if leaf && !matches!(child.kind, StmtKind::Empty) {
                    return None;
                }
                let names: SmallVec<[Option<&str>; 8]> = args
                    .iter()
                    .map(|a| a.name.as_ref().map(|n| n.name.as_str()))
                    .collect();
                if arguments_warn(info.params, &names) {
                    return None;
                }
                let cargs = args
                    .iter()
                    .map(|a| Some((a.name.as_ref().map(|n| &n.name), self.expr(&a.value)?)))
                    .collect::<Option<_>>()?;
                let mut children = Vec::new();
                if !leaf {
                    self.stmt_list(child, &mut children)?;
                }
                CStmt::Builtin(Box::new(CBuiltin {
                    span,
                    tags,
                    module: info,
                    args: cargs,
                    children: children.into_boxed_slice(),
                    leaf,
                }))
            }
        }))
    }
}

impl<'p> Interp<'p> {
    /// The nodes of the `for` module instance `inst` met in `frame`, instantiated compiled;
    /// `None` if it cannot be or the run bailed (nothing happened: the interpreter runs it).
    pub(crate) fn run_compiled_for(
        &mut self,
        inst: &'p Instance,
        _span: crate::diag::Span,
        frame: &Rc<Frame<'p>>,
        file: usize,
    ) -> Option<Vec<Node>> {
        let key = inst as *const Instance as usize;
        let l = cached(&mut self.compiled_fors, key, || {
            compile_loop(inst, &self.names)
        })
        .filter(|l| !l.func.failed.get())?;
        let r = self.enter(&l.func, [], frame, file, |it, act| {
            let mut out = Vec::new();
            it.cfor_module(&l.vars, &l.body, act, &mut out)
                .map(|()| out)
        });
        if r.is_none() {
            l.func.failed.set(true);
        }
        r
    }

    /// A module `for`'s iterations (as `Interp::for_module`): each variable's list in turn,
    /// the body's nodes appended to `out`.
    fn cfor_module(
        &mut self,
        vars: &[(Option<u32>, CExpr<'p>)],
        body: &[CStmt<'p>],
        act: Act<'_, 'p>,
        out: &mut Vec<Node>,
    ) -> CRes<()> {
        let Some(((slot, list), rest)) = vars.split_first() else {
            return Ok(());
        };
        let list = self.ce(list, act)?;
        match &list {
            Value::Vector(items) => {
                for v in items.iter() {
                    self.cmod_iter(*slot, v.clone(), rest, body, act, out)?;
                }
            }
            Value::Range(r) => {
                let n = range_len(r);
                if n >= MAX_FOR_MODULE_RANGE {
                    return Err(Bail);
                }
                if rest.is_empty() {
                    out.reserve(n as usize);
                }
                for k in 0..n {
                    let x = if k == 0 {
                        r.begin
                    } else {
                        r.begin + k as f64 * r.step
                    };
                    self.cmod_iter(*slot, Value::Number(x), rest, body, act, out)?;
                }
            }
            Value::String(s) => {
                for v in super::value::string_chars(s) {
                    self.cmod_iter(*slot, v, rest, body, act, out)?;
                }
            }
            Value::Undef => {}
            other => self.cmod_iter(*slot, other.clone(), rest, body, act, out)?,
        }
        Ok(())
    }

    fn cmod_iter(
        &mut self,
        slot: Option<u32>,
        v: Value,
        rest: &[(Option<u32>, CExpr<'p>)],
        body: &[CStmt<'p>],
        act: Act<'_, 'p>,
        out: &mut Vec<Node>,
    ) -> CRes<()> {
        self.cstep(1)?;
        if let Some(s) = slot {
            self.cstack[act.base + s as usize] = v;
        }
        if rest.is_empty() {
            self.cstmts(body, act, out)
        } else {
            self.cfor_module(rest, body, act, out)
        }
    }

    fn cstmts(&mut self, stmts: &[CStmt<'p>], act: Act<'_, 'p>, out: &mut Vec<Node>) -> CRes<()> {
        for st in stmts {
            self.cstmt(st, act, out)?;
        }
        Ok(())
    }

    fn cstmt(&mut self, st: &CStmt<'p>, act: Act<'_, 'p>, out: &mut Vec<Node>) -> CRes<()> {
        match st {
            CStmt::If {
                span,
                tags,
                cond,
                then,
                otherwise,
            } => {
                let branch = if self.ctruthy(cond, act)? {
                    Some(then)
                } else {
                    otherwise.as_ref()
                };
                if let Some(b) = branch {
                    let mut nodes = Vec::with_capacity(b.len());
                    self.cstmts(b, act, &mut nodes)?;
                    self.cpush(NodeKind::Group, nodes, *span, *tags, out)?;
                }
            }
            CStmt::For {
                span,
                tags,
                intersection,
                vars,
                body,
            } => {
                let mut nodes = Vec::new();
                self.cfor_module(vars, body, act, &mut nodes)?;
                let kind = if *intersection {
                    NodeKind::Intersection
                } else {
                    NodeKind::Group
                };
                self.cpush(kind, nodes, *span, *tags, out)?;
            }
            CStmt::User(u) => self.cuser(u, act, out)?,
            CStmt::Builtin(b) => {
                // Argument lists are reused from call to call.
                let mut a = self.arg_pool.pop().unwrap_or_default();
                for (name, e) in b.args.iter() {
                    let value = self.ce(e, act)?;
                    a.push(builtins::Arg {
                        name: name.cloned(),
                        value,
                    });
                }
                // The interpreter's own argument handling; anything it reports bails.
                let mark = self.report_mark();
                let kind = self.builtin_module_checked(b.module, &a, b.span, true);
                a.clear();
                self.arg_pool.push(a);
                if self.take_back_reports(mark) {
                    return Err(Bail);
                }
                let kind = kind.ok_or(Bail)?;
                let mut children = Vec::with_capacity(b.children.len());
                if !b.leaf {
                    self.cstmts(&b.children, act, &mut children)?;
                }
                self.cpush(kind, children, b.span, b.tags, out)?;
            }
        }
        Ok(())
    }

    /// The compiled body of user module `def` (compiled at its first call), unless it cannot
    /// be compiled or a compiled run of it bailed.
    fn compiled_module(&mut self, def: &'p ModuleDef) -> Option<Rc<CModule<'p>>> {
        let key = def as *const ModuleDef as usize;
        let m = cached(&mut self.compiled_modules, key, || {
            compile_module(def, &self.names)
        });
        m.filter(|m| !m.func.failed.get())
    }

    /// The nodes of user module `def`'s body for a call whose frame the interpreter has bound
    /// below `denv` and pushed, instantiated compiled; `None` if it cannot be or the run bailed
    /// (nothing happened: the interpreter instantiates the body).
    pub(crate) fn run_compiled_module(
        &mut self,
        def: &'p ModuleDef,
        frame: &Frame<'p>,
        denv: &Rc<Frame<'p>>,
        file: usize,
    ) -> Option<Vec<Node>> {
        if !self.compile {
            return None;
        }
        let m = self.compiled_module(def)?;
        let params = frame.plain_values_of_call(m.func.params.len())?;
        let r = self.enter(&m.func, params, denv, file, |it, act| {
            it.cmodule_body(&m, act)
        });
        if r.is_none() && !self.bail_marked {
            m.func.failed.set(true);
        }
        r
    }

    fn cmodule_body(&mut self, m: &CModule<'p>, act: Act<'_, 'p>) -> CRes<Vec<Node>> {
        self.cbind(&m.assigns, act)?;
        let mut nodes = Vec::with_capacity(m.stmts.len());
        self.cstmts(&m.stmts, act, &mut nodes)?;
        Ok(nodes)
    }

    /// A user module call: the callee's slots bound (defaults, then the arguments evaluated in
    /// the caller's), its body, one group node.
    fn cuser(&mut self, u: &CUserCall<'p>, act: Act<'_, 'p>, out: &mut Vec<Node>) -> CRes<()> {
        let (m, env, file, plan) = self.resolve_module(u, act)?;
        self.cstep(1)?;
        // The interpreter's stack holds two frames per call (the call's and its body's).
        if self.cdepth + 2 > MAX_CALL_DEPTH / 2 {
            return Err(Bail);
        }
        let base = self.cstack.len();
        self.cstack.resize(base + m.func.nslots, Value::Undef);
        let callee = Act {
            base,
            env: &env,
            file,
            func: &m.func,
        };
        let r = self.cdefaults(callee).and_then(|()| {
            for ((_, a), &slot) in u.args.iter().zip(plan.iter()) {
                let v = self.ce(a, act)?;
                self.cstack[base + slot as usize] = v;
            }
            self.cdepth += 2;
            let r = stacker::maybe_grow(256 * 1024, 8 * 1024 * 1024, || {
                self.cmodule_body(&m, callee)
            });
            self.cdepth -= 2;
            r
        });
        self.cstack.truncate(base);
        if r.is_err() && !self.bail_marked {
            self.bail_marked = true;
            m.func.failed.set(true);
        }
        let nodes = r?;
        self.cpush(NodeKind::Group, nodes, u.span, u.tags, out)
    }

    /// A user module call's callee, its defining frame and file, and the argument plan.
    fn resolve_module(
        &mut self,
        u: &CUserCall<'p>,
        act: Act<'_, 'p>,
    ) -> CRes<Callee<'p, CModule<'p>>> {
        self.resolve_callee(
            &u.resolved,
            u.name,
            &u.args,
            act,
            Frame::modules,
            Self::compiled_module,
            |m: &CModule<'p>| &m.func,
        )
    }

    /// Counts a node (bailing past the limit) and adds it with its modifiers.
    #[inline]
    fn cpush(
        &mut self,
        kind: NodeKind,
        children: Vec<Node>,
        span: crate::diag::Span,
        tags: Tags,
        out: &mut Vec<Node>,
    ) -> CRes<()> {
        self.nodes += 1;
        if self.nodes > self.limits.max_nodes {
            return Err(Bail);
        }
        out.push(Node {
            kind,
            tags,
            children,
            span,
        });
        Ok(())
    }
}
