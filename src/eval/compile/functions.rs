//! Translating expressions: a user function's body, a list comprehension met outside
//! compiled code, and what they contain (variables resolved to slots, calls of user functions
//! and of the pure built-in functions, comprehensions but the C-style `for`).

use std::cell::{Cell, RefCell};

use super::tree::*;
use crate::eval::builtins;
use crate::eval::names::{BOUND, FUNCTION, NameSets};
use crate::eval::value::Value;
use crate::syntax::ast::*;

/// Deepest nesting of expressions in a compiled body (deeper ones stay interpreted, whose
/// evaluation checks the native stack as it goes).
pub(super) const MAX_COMPILED_NESTING: u32 = 64;

/// The compiler's view of one function.
pub(super) struct Compiler<'n, 'p> {
    pub(super) names: &'n NameSets,
    /// The names in scope and their slots, innermost last.
    pub(super) scope: Vec<(&'p Name, u32)>,
    /// Slots used so far.
    pub(super) nslots: u32,
    /// How deep the expression being translated is nested.
    pub(super) nesting: u32,
    /// `$children` or `$parent_modules` was read (a module body that does stays interpreted:
    /// compiled module calls keep no module stack).
    pub(super) module_info: Cell<bool>,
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
pub(super) type CompiledParams<'p> = (Vec<&'p Name>, Vec<(u32, Option<CExpr<'p>>)>);

impl<'n, 'p> Compiler<'n, 'p> {
    /// A compiler for a body with parameters `written` in scope, and the compiled parameters;
    /// `None` if a parameter is a `$` name.
    pub(super) fn with_params(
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
    /// A new slot.
    pub(super) fn new_slot(&mut self) -> u32 {
        self.nslots += 1;
        self.nslots - 1
    }

    /// The slot of local name `n`, innermost first.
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

    /// `e` translated; `None` if it is outside the compiled subset or nested too deeply.
    pub(super) fn expr(&mut self, e: &'p Expr) -> Option<CExpr<'p>> {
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
    pub(super) fn for_vars(&mut self, args: &'p [Argument]) -> Option<Binds<'p>> {
        self.bindings(args, None)
    }
}
