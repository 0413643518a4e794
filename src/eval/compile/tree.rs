//! The translated forms: compiled expressions ([`CExpr`]), comprehension elements
//! ([`CElem`]), call sites, functions ([`CFunc`]), module loops ([`CLoop`]), module
//! instances ([`CStmt`]) and user module bodies ([`CModule`]).

use std::cell::{Cell, RefCell};
use std::rc::{Rc, Weak};

use crate::diag::Span;
use crate::eval::builtin_modules::BuiltinModule;
use crate::eval::frame::Frame;
use crate::eval::node::Tags;
use crate::eval::value::Value;
use crate::syntax::ast::*;

/// Bindings into slots (`None`: an argument without a name, evaluated and dropped), each with
/// its value: a `let`'s or a `for`'s.
pub(crate) type Binds<'p> = Box<[(Option<u32>, CExpr<'p>)]>;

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
    pub(crate) env: Cell<usize>,
    value: Cell<Option<Value>>,
}

impl Memo {
    /// The remembered value for `run` in the frame at `env`, if any.
    #[inline]
    pub(crate) fn get(&self, run: u64, env: usize) -> Option<Value> {
        if self.run.get() != run || self.env.get() != env {
            return None;
        }
        let v = self.value.take();
        let out = v.clone();
        self.value.set(v);
        out
    }

    #[inline]
    /// Remembers `v` for `run` in the frame at `env`.
    pub(crate) fn set(&self, run: u64, env: usize, v: &Value) {
        self.run.set(run);
        self.env.set(env);
        self.value.set(Some(v.clone()));
    }
}

/// A copy of a leaf operand (slot, number, variable) for a condition made on the fly.
pub(crate) fn clone_leaf<'p>(e: &CExpr<'p>) -> CExpr<'p> {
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
    pub(crate) name: &'p Name,
    pub(crate) args: Box<[(Option<&'p Name>, CExpr<'p>)]>,
    pub(crate) check: VarCheck<'p>,
    /// The callee found from the last caller frame.
    pub(crate) resolved: RefCell<Option<Resolved<'p, CFunc<'p>>>>,
}

/// A pure built-in function's call.
pub(crate) struct BuiltinCall<'p> {
    pub(crate) name: &'p Name,
    pub(crate) args: Box<[CExpr<'p>]>,
    pub(crate) check: VarCheck<'p>,
}

/// A call site's callee (a compiled function or module), valid while the caller's frame is
/// the one it was found from (the weak reference keeps that frame's address from being
/// reused).
pub(crate) struct Resolved<'p, T> {
    pub(crate) from: Weak<Frame<'p>>,
    pub(crate) callee: Rc<T>,
    pub(crate) env: Weak<Frame<'p>>,
    pub(crate) file: usize,
    /// Each argument's parameter slot.
    pub(crate) plan: Rc<[u32]>,
}

/// A resolved callee: the compiled code, its defining frame and file, the argument plan.
pub(crate) type Callee<'p, T> = (Rc<T>, Rc<Frame<'p>>, usize, Rc<[u32]>);

impl<'p, T> Resolved<'p, T> {
    /// The callee for a caller running in `env`, if this is still it (and it has not failed).
    pub(crate) fn get(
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
    pub(crate) written: &'p [Param],
    /// Distinct parameter names, in order: the first slots.
    pub(crate) params: Box<[&'p Name]>,
    /// Each parameter's slot and default, in the order written.
    pub(crate) defaults: Box<[(u32, Option<CExpr<'p>>)]>,
    pub(crate) nslots: usize,
    pub(crate) body: CExpr<'p>,
    /// A compiled run of it bailed: it runs interpreted from now on.
    pub(crate) failed: Cell<bool>,
}

/// A compiled `for` (or `intersection_for`) module: its variables and the instances of its
/// body, with the slots and the failure flag in `func` (whose body is unused).
pub(crate) struct CLoop<'p> {
    pub(crate) func: CFunc<'p>,
    pub(crate) vars: Binds<'p>,
    pub(crate) body: Box<[CStmt<'p>]>,
}

/// A compiled module instantiation inside a compiled loop or module body.
pub(crate) enum CStmt<'p> {
    Builtin(Box<CBuiltin<'p>>),
    /// A user module call (without children).
    User(Box<CUserCall<'p>>),
    /// A nested `for` / `intersection_for`.
    For {
        span: Span,
        tags: Tags,
        intersection: bool,
        vars: Binds<'p>,
        body: Box<[CStmt<'p>]>,
    },
    If {
        span: Span,
        tags: Tags,
        cond: CExpr<'p>,
        then: Box<[CStmt<'p>]>,
        otherwise: Option<Box<[CStmt<'p>]>>,
    },
}

/// A user module call in compiled code: no child block, no `$` argument.
pub(crate) struct CUserCall<'p> {
    pub(crate) span: Span,
    pub(crate) tags: Tags,
    pub(crate) name: &'p Name,
    pub(crate) args: Box<[(Option<&'p Name>, CExpr<'p>)]>,
    /// The module found from the last caller frame.
    pub(crate) resolved: RefCell<Option<Resolved<'p, CModule<'p>>>>,
}

/// A compiled user module body: parameters and the body's assignments in slots (`func`), the
/// assignments in OpenSCAD's order, the instances.
pub(crate) struct CModule<'p> {
    pub(crate) func: CFunc<'p>,
    pub(crate) assigns: Binds<'p>,
    pub(crate) stmts: Box<[CStmt<'p>]>,
}

/// A built-in module call in a compiled loop.
pub(crate) struct CBuiltin<'p> {
    pub(crate) span: Span,
    pub(crate) tags: Tags,
    /// The module's row in the table.
    pub(crate) module: &'static BuiltinModule,
    pub(crate) args: Box<[(Option<&'p Name>, CExpr<'p>)]>,
    pub(crate) children: Box<[CStmt<'p>]>,
    /// A primitive: its children are never instantiated.
    pub(crate) leaf: bool,
}
