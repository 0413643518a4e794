//! The interpreter: scopes, variables, functions, modules and control flow with OpenSCAD
//! 2021.01's semantics.
//!
//! - Each scope (file, module body, child block) evaluates all its assignments first, in order
//!   (a name assigned twice keeps the first position and the last value), then its module
//!   instantiations.
//! - Ordinary names are looked up lexically; `$` names dynamically, through the stack of frames
//!   that evaluation has entered (so a `$fn` set by a caller reaches `children()`).
//! - Functions called in tail position (through `?:`, `let`, `assert`, `echo`) are iterated,
//!   not recursed, as OpenSCAD does.

use rustc_hash::FxHashMap as HashMap;
use std::cell::{Cell, RefCell};
use std::rc::{Rc, Weak};

use super::builtins::{self, Arg};
use super::load::Program;
use super::node::Node;
use super::ops;
use super::value::{Closure, Range, Value};
use crate::diag::Span;
use crate::syntax::ast::*;

/// Deepest nesting of non-tail function calls and module instantiations.
pub const MAX_CALL_DEPTH: usize = 10_000;
/// Most iterations of a tail-recursive function call.
pub const MAX_TAIL_ITERATIONS: usize = 1_000_000;
/// Most elements of a range that a list comprehension's `for` iterates over (fewer are refused).
pub const MAX_RANGE_ELEMENTS: u64 = 1_000_000;
/// The `for` module refuses ranges of this many elements or more (OpenSCAD 2021.01).
pub const MAX_FOR_MODULE_RANGE: u64 = 10_000;
/// Most iterations of a C-style `for` comprehension.
pub const MAX_FOR_C_ITERATIONS: usize = 1_000_000;
/// Most `TRACE:` lines after an error.
pub const MAX_TRACE_LINES: usize = 12;
/// Most elements of one vector that a comprehension or `concat` builds (the default of
/// [`Limits::max_vector_len`]).
pub const MAX_VECTOR_LEN: usize = 10_000_000;
/// Most evaluation steps (the default of [`Limits::max_steps`]).
pub const MAX_STEPS: u64 = 200_000_000;
/// Most nodes (primitives, transforms, groups) one evaluation makes (the default of
/// [`Limits::max_nodes`]).
pub const MAX_NODES: usize = 10_000_000;
/// Most bytes of `ECHO:` lines one evaluation prints (the default of
/// [`Limits::max_echo_bytes`]).
pub const MAX_ECHO_BYTES: usize = 256 << 20;

/// Bounds on one evaluation against hostile or runaway models: past each, evaluation stops with
/// an `ERROR:` line at the place that crossed it (OpenSCAD has none of these; it runs until it
/// is out of memory or time). See `docs/limits.md`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Limits {
    /// Steps: function calls, loop iterations (of comprehensions and of `for` modules) and
    /// elements copied by `concat`. 200,000,000 is about 20 s of evaluation.
    pub max_steps: u64,
    /// Elements of one vector built by a comprehension or `concat`.
    pub max_vector_len: usize,
    /// Nodes in the tree.
    pub max_nodes: usize,
    /// Bytes of `ECHO:` output.
    pub max_echo_bytes: usize,
}

impl Default for Limits {
    fn default() -> Self {
        Limits {
            max_steps: MAX_STEPS,
            max_vector_len: MAX_VECTOR_LEN,
            max_nodes: MAX_NODES,
            max_echo_bytes: MAX_ECHO_BYTES,
        }
    }
}

/// A function or module definition with the frame it was defined in.
pub(crate) struct Def<'p, T> {
    pub(crate) def: &'p T,
    pub(crate) env: Weak<Frame<'p>>,
    pub(crate) file: usize,
}

impl<T> Clone for Def<'_, T> {
    fn clone(&self) -> Self {
        Def {
            def: self.def,
            env: self.env.clone(),
            file: self.file,
        }
    }
}

/// A frame's functions or modules by name.
pub(crate) type DefTable<'p, T> = RefCell<Vec<(Name, Def<'p, T>)>>;

/// The children of a user module call: the child statement and the caller's frame.
#[derive(Clone)]
pub(crate) struct Children<'p> {
    pub(crate) stmt: &'p Stmt,
    pub(crate) env: Rc<Frame<'p>>,
    pub(crate) file: usize,
    /// Whether `env` is the block's own frame (it has assignments), entered for `children()`;
    /// otherwise it is the caller's frame, already where it belongs on the stack.
    pub(crate) own_frame: bool,
}

/// A name's length and first 7 bytes in one word: most comparisons of names then need no
/// string comparison (and names of up to 7 bytes none at all).
fn name_key(name: &str) -> u64 {
    let b = name.as_bytes();
    let mut k = b.len().min(255) as u64;
    for (i, &c) in b.iter().take(7).enumerate() {
        k |= u64::from(c) << (8 * (i + 1));
    }
    k
}

/// One scope's bindings.
///
/// Frames made by the same construct of the program (the same `let`, function, loop or block)
/// share a `layout`, and once `sealed` hold the same names in the same order unless `dynamic`
/// (a name outside the construct's own was bound, such as an argument that is not a
/// parameter). Variable lookups remember where they found a name along a chain of such frames
/// (see [`Interp::lookup_var`]) and skip the search next time.
pub(crate) struct Frame<'p> {
    vars: RefCell<Vec<(u64, Name, Value)>>,
    funcs: DefTable<'p, FunctionDef>,
    mods: DefTable<'p, ModuleDef>,
    pub(crate) parent: Option<Rc<Frame<'p>>>,
    pub(crate) children: Option<Children<'p>>,
    /// The file whose code runs in this frame (for `use` lookups and messages).
    file: usize,
    /// Whether any `$` variable is bound here: dynamic lookups skip the other frames.
    pub(crate) specials: Cell<bool>,
    /// The construct that made the frame (an address in the program), 0 for none.
    layout: usize,
    /// Whether the construct has bound all its names.
    sealed: Cell<bool>,
    /// Whether a name was bound that other frames of the same layout may lack.
    dynamic: Cell<bool>,
    /// A module call's `$children` and `$parent_modules`, kept apart from `vars` so that
    /// lookups of other `$` names pass module frames by.
    module: Cell<Option<(usize, usize)>>,
}

impl<'p> Frame<'p> {
    fn new(parent: Option<Rc<Frame<'p>>>, file: usize, layout: usize) -> Rc<Frame<'p>> {
        Frame::with_children(parent, file, layout, None)
    }

    /// A frame that may hold the children of a module call.
    pub(crate) fn with_children(
        parent: Option<Rc<Frame<'p>>>,
        file: usize,
        layout: usize,
        children: Option<Children<'p>>,
    ) -> Rc<Frame<'p>> {
        Rc::new(Frame {
            vars: RefCell::new(Vec::new()),
            funcs: RefCell::new(Vec::new()),
            mods: RefCell::new(Vec::new()),
            parent,
            children,
            file,
            specials: Cell::new(false),
            layout,
            sealed: Cell::new(false),
            dynamic: Cell::new(false),
            module: Cell::new(None),
        })
    }

    /// A frame below this one whose lookups are never remembered.
    pub(crate) fn child(self: &Rc<Self>) -> Rc<Frame<'p>> {
        Frame::new(Some(self.clone()), self.file, 0)
    }

    /// A frame below this one made by the construct at `layout` (its address).
    pub(crate) fn child_of<T>(self: &Rc<Self>, layout: *const T) -> Rc<Frame<'p>> {
        Frame::new(Some(self.clone()), self.file, layout as usize)
    }

    /// A frame below this one with an explicit layout id (see [`tagged`]).
    pub(crate) fn child_with(self: &Rc<Self>, layout: usize) -> Rc<Frame<'p>> {
        Frame::new(Some(self.clone()), self.file, layout)
    }

    /// Marks the frame's own names as all bound.
    pub(crate) fn seal(&self) {
        self.sealed.set(true);
    }

    /// Whether lookups may pass through this frame on a remembered path.
    fn clean(&self) -> bool {
        self.sealed.get() && !self.dynamic.get() && self.layout != 0
    }

    pub(crate) fn set(&self, name: &Name, v: Value) {
        if name.starts_with('$') {
            self.specials.set(true);
            bump_dollar_epoch();
        }
        let key = name_key(name);
        let mut vars = self.vars.borrow_mut();
        match vars.iter_mut().find(|(k, n, _)| *k == key && n == name) {
            Some(slot) => slot.2 = v,
            None => {
                if self.sealed.get() && !name.starts_with('$') {
                    self.dynamic.set(true);
                }
                vars.push((key, name.clone(), v))
            }
        }
    }

    /// Makes a comprehension loop's frame, which nothing else holds, the next iteration's: the
    /// loop variable (if any) bound to `v`. Only the loop binds names in such a frame (a
    /// comprehension has no statements), so its one variable is the loop's.
    fn rebind_loop(&self, name: Option<&Name>, v: Value) {
        if self.specials.get() {
            bump_dollar_epoch();
        }
        let mut vars = self.vars.borrow_mut();
        if let (Some(_), [(_, _, slot)]) = (name, vars.as_mut_slice()) {
            *slot = v;
            return;
        }
        vars.clear();
        drop(vars);
        self.specials.set(false);
        if let Some(n) = name {
            self.set(n, v);
        }
    }

    /// Binds a name that other frames of this layout may not have.
    fn set_extra(&self, name: &Name, v: Value) {
        if !name.starts_with('$') {
            self.dynamic.set(true);
        }
        self.set(name, v);
    }

    fn get_local(&self, name: &str) -> Option<Value> {
        if let Some((children, parents)) = self.module.get() {
            match name {
                "$children" => return Some(Value::Number(children as f64)),
                "$parent_modules" => return Some(Value::Number(parents as f64)),
                _ => {}
            }
        }
        self.find_local(name_key(name), name).map(|(_, v)| v)
    }

    /// The values bound here, in order, if they are exactly `n` ordinary names bound as a
    /// construct of this frame's layout binds them (no `$` name, no extra name).
    pub(crate) fn plain_values(&self, n: usize) -> Option<smallvec::SmallVec<[Value; 8]>> {
        if self.module.get().is_some() {
            return None;
        }
        self.plain_values_of_call(n)
    }

    /// [`Frame::plain_values`] of a module call's frame (which also holds its `$children`).
    pub(crate) fn plain_values_of_call(&self, n: usize) -> Option<smallvec::SmallVec<[Value; 8]>> {
        if self.specials.get() || self.dynamic.get() {
            return None;
        }
        let vars = self.vars.borrow();
        if vars.len() != n {
            return None;
        }
        Some(vars.iter().map(|(_, _, v)| v.clone()).collect())
    }

    /// The file whose code runs in this frame.
    pub(crate) fn file(&self) -> usize {
        self.file
    }

    /// The functions defined in this frame.
    pub(crate) fn functions(&self) -> &DefTable<'p, FunctionDef> {
        &self.funcs
    }

    /// The modules defined in this frame.
    pub(crate) fn modules(&self) -> &DefTable<'p, ModuleDef> {
        &self.mods
    }

    /// Sets a module call's `$children` and `$parent_modules`.
    pub(crate) fn set_module_info(&self, children: usize, parent_modules: usize) {
        self.module.set(Some((children, parent_modules)));
    }

    /// Whether a dynamic lookup of `name` must look into this frame.
    #[inline]
    fn may_hold_dollar(&self, module_name: bool) -> bool {
        self.specials.get() || (module_name && self.module.get().is_some())
    }

    /// The slot and value of `name` (whose key is `key`).
    fn find_local(&self, key: u64, name: &str) -> Option<(usize, Value)> {
        // Names of up to 7 bytes are equal exactly when their keys are.
        let short = name.len() <= 7;
        self.vars
            .borrow()
            .iter()
            .enumerate()
            .find(|(_, (k, n, _))| *k == key && (short || n == name))
            .map(|(i, (_, _, v))| (i, v.clone()))
    }
}

/// A layout for a second kind of frame made by the construct at `p`: program nodes are at
/// least 8-byte aligned, so `tag` (1 to 7) keeps it apart from the construct's own layout.
pub(crate) fn tagged<T>(p: *const T, tag: usize) -> usize {
    p as usize | tag
}

/// The value of `name` where `cache` remembers it, if the chain from `env` is the remembered one
/// and every frame passed is still clean (see [`Interp::lookup_var`]). The binding's slot is
/// checked to hold the name unless its frame is clean and holds no `$` variable (such frames
/// of one layout hold their names in one order).
#[inline(always)]
fn remembered<'p>(name: &Name, cache: &VarCache, env: &Frame<'p>) -> Option<Value> {
    let sig = cache.sig.get();
    if sig == 0 {
        return None;
    }
    let (hops, slot) = cache.position();
    let mut f: &Frame<'p> = env;
    let mut s = mix(0, f.layout);
    for _ in 0..hops {
        if !f.clean() {
            return None;
        }
        f = f.parent.as_deref()?;
        s = mix(s, f.layout);
    }
    if (s | 1) != sig {
        return None;
    }
    let vars = f.vars.borrow();
    let (_, n, v) = vars.get(slot)?;
    // Without `$` variables a clean frame holds its layout's names in one order; `$` arguments
    // and assignments take slots that vary from frame to frame (`m($fn = 1)` and `m(x = 1)`).
    if (!f.clean() || f.specials.get()) && n != name {
        return None;
    }
    Some(v.clone())
}

thread_local! {
    /// Counts the changes that can change what a dynamic (`$`) lookup finds: a `$` variable
    /// bound anywhere, a frame holding `$` variables entering or leaving the stack.
    static DOLLAR_EPOCH: Cell<u64> = const { Cell::new(0) };
}

fn bump_dollar_epoch() {
    DOLLAR_EPOCH.with(|e| e.set(e.get() + 1));
}

/// The current [`DOLLAR_EPOCH`]: equal values mean every dynamic lookup finds what it found.
pub(crate) fn dollar_epoch() -> u64 {
    DOLLAR_EPOCH.with(|e| e.get())
}

/// The stack of frames evaluation has entered (for `$` lookups); entering or leaving with a
/// frame that holds `$` variables counts in [`DOLLAR_EPOCH`].
#[derive(Default)]
pub(crate) struct FrameStack<'p>(Vec<Rc<Frame<'p>>>);

impl<'p> FrameStack<'p> {
    pub(crate) fn push(&mut self, f: Rc<Frame<'p>>) {
        if f.specials.get() {
            bump_dollar_epoch();
        }
        self.0.push(f);
    }

    pub(crate) fn pop(&mut self) -> Option<Rc<Frame<'p>>> {
        let f = self.0.pop();
        if f.as_ref().is_some_and(|f| f.specials.get()) {
            bump_dollar_epoch();
        }
        f
    }

    pub(crate) fn truncate(&mut self, len: usize) {
        if self
            .0
            .get(len..)
            .is_some_and(|gone| gone.iter().any(|f| f.specials.get()))
        {
            bump_dollar_epoch();
        }
        self.0.truncate(len);
    }

    pub(crate) fn replace(&mut self, i: usize, f: Rc<Frame<'p>>) {
        if f.specials.get() || self.0[i].specials.get() {
            bump_dollar_epoch();
        }
        self.0[i] = f;
    }
}

impl<'p> std::ops::Deref for FrameStack<'p> {
    type Target = [Rc<Frame<'p>>];
    fn deref(&self) -> &Self::Target {
        &self.0
    }
}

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

/// Folds one more frame's layout into a path signature.
#[inline]
fn mix(sig: u64, layout: usize) -> u64 {
    (sig.rotate_left(23) ^ layout as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15)
}

/// A scope's statements sorted as OpenSCAD stores them.
#[derive(Default)]
pub(crate) struct Collected<'p> {
    functions: Vec<&'p FunctionDef>,
    modules: Vec<&'p ModuleDef>,
    /// (name, value expression) in the order of first assignment, last expression.
    pub(crate) assignments: Vec<(&'p Name, &'p Expr)>,
    pub(crate) instances: Vec<(&'p Instance, Span, usize)>,
    /// File of each function and module (parallel to `functions`/`modules`).
    function_files: Vec<usize>,
    module_files: Vec<usize>,
}

impl Collected<'_> {
    /// Whether the scope binds no name (no assignment, function or module).
    pub(crate) fn binds_nothing(&self) -> bool {
        self.assignments.is_empty() && self.functions.is_empty() && self.modules.is_empty()
    }
}

/// Unwinds evaluation: an assertion failed or a limit was reached.
pub(crate) struct Abort;

pub(crate) type Res<T> = Result<T, Abort>;

/// What `evaluate` produced.
#[derive(Debug, Default)]
pub struct Evaluated {
    /// The top-level nodes.
    pub top: Vec<Node>,
    /// The echo and warning lines, as `openscad -o x.echo` writes them.
    pub log: Vec<String>,
    /// The log lines that have a place in the source, as diagnostics (for terminals):
    /// `(index into log, diagnostic)`.
    pub diagnostics: Vec<(usize, crate::diag::Diagnostic)>,
    /// Whether evaluation stopped at an error (failed assertion, recursion).
    pub aborted: bool,
    /// The file's top-level `$vpt/$vpr/$vpd/$vpf` that hold usable values (the camera takes
    /// them when no `--camera` is given).
    pub viewport: Viewport,
    /// Calls whose body ran compiled to the end, and compiled runs that bailed (for tests
    /// that check that the fast path is taken).
    #[doc(hidden)]
    pub compiled_runs: (usize, usize),
}

pub(crate) struct Interp<'p> {
    prog: &'p Program,
    pub(crate) log: Vec<String>,
    pub(crate) diagnostics: Vec<(usize, crate::diag::Diagnostic)>,
    pub(crate) stack: FrameStack<'p>,
    pub(crate) modules: Vec<Name>,
    pub(crate) depth: usize,
    /// Printed text of each function literal, by its node.
    closure_text: HashMap<*const Expr, Rc<str>>,
    /// Each function value made: its literal's parameters and body, and its frame.
    pub(crate) closures: Vec<(&'p [Param], &'p Expr, Rc<Frame<'p>>)>,
    collected: HashMap<(usize, *const Stmt, usize), Rc<Collected<'p>>>,
    libraries: HashMap<usize, Rc<Frame<'p>>>,
    /// The files being included (the main file is not on it: it may include itself once).
    include_stack: Vec<usize>,
    /// Set by `children(i)` with one number: OpenSCAD then drops the call's modifiers.
    pub(crate) last_children_single: bool,
    /// TRACE lines printed for the current error.
    traces: usize,
    /// Set when a call fails its depth check: that call gets no TRACE line of its own.
    untraced: bool,
    /// The dynamic `$fn`, `$fa`, `$fs` and the [`dollar_epoch`] they were read at.
    pub(crate) fragments_cache: Option<(u64, [Value; 3])>,
    /// A primitive's `$fn`, `$fa`, `$fs` as numbers and the [`dollar_epoch`] they were read at
    /// (only when they needed no clamping).
    pub(crate) primitive_fragments_cache: Option<(u64, super::node::Fragments)>,
    /// Whether any instantiation carried a `!` modifier.
    pub(crate) saw_root: bool,
    /// What the program defines anywhere: searches for other names are skipped.
    pub(crate) names: super::names::NameSets,
    pub(crate) limits: Limits,
    /// Steps taken so far (see [`Limits::max_steps`]).
    pub(crate) steps: u64,
    /// Nodes made so far.
    pub(crate) nodes: usize,
    /// Bytes of `ECHO:` lines so far.
    echo_bytes: usize,
    /// Whether user functions run compiled where they can (see [`super::compiled`]).
    pub(crate) compile: bool,
    /// Compiled functions by their definition's address (`None`: not compilable).
    pub(crate) compiled: HashMap<usize, Option<Rc<super::compiled::CFunc<'p>>>>,
    /// Compiled list comprehensions met outside compiled functions, by the expression's address.
    pub(crate) compiled_exprs: HashMap<usize, Option<Rc<super::compiled::CFunc<'p>>>>,
    /// Compiled `for` module loops by their instance's address (`None`: not compilable).
    pub(crate) compiled_fors: HashMap<usize, Option<Rc<super::compiled::CLoop<'p>>>>,
    /// Compiled user module bodies by their definition's address (`None`: not compilable).
    pub(crate) compiled_modules: HashMap<usize, Option<Rc<super::compiled::CModule<'p>>>>,
    /// Emptied argument lists of compiled built-in calls, for the next calls.
    pub(crate) arg_pool: Vec<Vec<Arg>>,
    /// Counts compiled runs (each gets a new number for the variables it remembers).
    pub(crate) cepoch: u64,
    /// The slots of the compiled calls running.
    pub(crate) cstack: Vec<Value>,
    /// How deep the interpreter's stack of frames would be in the compiled code running.
    pub(crate) cdepth: usize,
    /// A bail of the compiled run in progress has marked its function.
    pub(crate) bail_marked: bool,
    /// The order in which a call site evaluates its arguments for a callee, by the addresses
    /// of its arguments and of the callee's parameters (see [`Interp::bind_call`]).
    arg_orders: HashMap<(usize, usize), smallvec::SmallVec<[usize; 8]>>,
    /// Compiled runs that finished, and that bailed.
    pub(crate) compiled_ok: usize,
    pub(crate) compiled_bailed: usize,
}

/// Evaluates a loaded program with the default [`Limits`].
pub fn evaluate(prog: &Program) -> Evaluated {
    evaluate_with(prog, Limits::default())
}

/// Evaluates a loaded program within `limits`.
pub fn evaluate_with(prog: &Program, limits: Limits) -> Evaluated {
    evaluate_impl(prog, limits, true)
}

/// [`evaluate_with`] with every function interpreted, none compiled: for tests that compare
/// the two.
#[doc(hidden)]
pub fn evaluate_interpreted(prog: &Program, limits: Limits) -> Evaluated {
    evaluate_impl(prog, limits, false)
}

fn evaluate_impl(prog: &Program, limits: Limits, compile: bool) -> Evaluated {
    let mut it = Interp {
        prog,
        log: prog.log.clone(),
        diagnostics: Vec::new(),
        stack: FrameStack::default(),
        modules: Vec::new(),
        depth: 0,
        closure_text: HashMap::default(),
        closures: Vec::new(),
        collected: HashMap::default(),
        libraries: HashMap::default(),
        // The main file is not on it: it may include itself once, as in 2021.01.
        include_stack: Vec::new(),
        last_children_single: false,
        traces: 0,
        untraced: false,
        fragments_cache: None,
        primitive_fragments_cache: None,
        saw_root: false,
        names: super::names::NameSets::of(prog.files.iter().map(|f| &f.ast.stmts[..])),
        limits,
        steps: 0,
        nodes: 0,
        echo_bytes: 0,
        compile,
        compiled: HashMap::default(),
        compiled_exprs: HashMap::default(),
        compiled_fors: HashMap::default(),
        arg_pool: Vec::new(),
        compiled_modules: HashMap::default(),
        cepoch: 0,
        cstack: Vec::new(),
        cdepth: 0,
        bail_marked: false,
        compiled_ok: 0,
        compiled_bailed: 0,
        arg_orders: HashMap::default(),
    };
    // Unseeded rands() start from the same state in every evaluation (watch mode, tests).
    builtins::reset_rands();
    it.overwrite_warnings(0);
    // A used library is parsed after the main file, with its own warnings.
    for lib in prog.used_files() {
        it.overwrite_warnings(lib);
    }
    let root = it.builtin_frame();
    it.stack.push(root.clone());
    let file = root.child_of(prog.files[0].ast.stmts.as_ptr());
    it.stack.push(file.clone());
    let result = it.scope(&prog.files[0].ast.stmts, &file, 0);
    let (top, aborted) = match result {
        Ok(nodes) => (nodes, false),
        Err(Abort) => (Vec::new(), true),
    };
    let viewport = it.camera_warnings(&file);
    // Only a model that used `!` needs the walks for the root node.
    let top = if it.saw_root {
        let mut roots = count_roots(&top);
        roots.dedup();
        if roots.len() > 1 {
            it.warn("More than one Root Modifier (!)", roots[1]);
        }
        select_root(top)
    } else {
        top
    };
    let (log, diagnostics) = super::messages::suppress_repeats(
        std::mem::take(&mut it.log),
        std::mem::take(&mut it.diagnostics),
    );
    Evaluated {
        top,
        log,
        diagnostics,
        aborted,
        viewport,
        compiled_runs: (it.compiled_ok, it.compiled_bailed),
    }
}

/// The camera variables a file set at its top level, each if it holds a usable value: `$vpt`
/// and `$vpr` a vector of 2 or 3 numbers (z = 0 for 2, as OpenSCAD's `Value::getVec3`), `$vpd`
/// and `$vpf` a number.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Viewport {
    /// `$vpt`: the point looked at.
    pub vpt: Option<[f64; 3]>,
    /// `$vpr`: the rotation, degrees.
    pub vpr: Option<[f64; 3]>,
    /// `$vpd`: the distance.
    pub vpd: Option<f64>,
    /// `$vpf`: the field of view, degrees.
    pub vpf: Option<f64>,
}

/// The spans of all `!` nodes, depth first.
fn count_roots(nodes: &[Node]) -> Vec<Span> {
    let mut out = Vec::new();
    for n in nodes {
        if n.tags.root {
            out.push(n.span);
        }
        out.extend(count_roots(&n.children));
    }
    out
}

/// With a `!` node anywhere, only the first one (depth first) is shown.
fn select_root(top: Vec<Node>) -> Vec<Node> {
    fn find(nodes: &[Node]) -> Option<&Node> {
        nodes.iter().find_map(|n| {
            if n.tags.root {
                Some(n)
            } else {
                find(&n.children)
            }
        })
    }
    match find(&top) {
        Some(n) => vec![n.clone()],
        None => top,
    }
}

impl<'p> Interp<'p> {
    fn builtin_frame(&self) -> Rc<Frame<'p>> {
        // The address of the interpreter's program stands for the built-in scope's layout.
        let f = Frame::new(None, 0, self.prog as *const Program as usize);
        for (n, v) in [
            ("$fn", Value::Number(0.0)),
            ("$fs", Value::Number(2.0)),
            ("$fa", Value::Number(12.0)),
            ("$t", Value::Number(self.prog.specials.t)),
            ("$preview", Value::Bool(self.prog.specials.preview)),
            (
                "$vpt",
                Value::vector(vec![
                    Value::Number(0.0),
                    Value::Number(0.0),
                    Value::Number(0.0),
                ]),
            ),
            (
                "$vpr",
                Value::vector(vec![
                    Value::Number(0.0),
                    Value::Number(0.0),
                    Value::Number(0.0),
                ]),
            ),
            ("$vpd", Value::Number(500.0)),
            ("$vpf", Value::Number(22.5)),
            ("PI", Value::Number(std::f64::consts::PI)),
        ] {
            f.set(&Name::new(n), v);
        }
        f.seal();
        f
    }

    // ------------------------------------------------------------------------------- messages

    /// OpenSCAD's warnings when the file sets the camera through `$vpr $vpt $vpd $vpf` (in
    /// that order, as 2021.01's `Camera::updateView` reads them): one for each that cannot be
    /// converted, then, if any could, that viewall and autocenter are off. Returns the usable
    /// ones.
    fn camera_warnings(&mut self, file: &Rc<Frame<'p>>) -> Viewport {
        let mut vp = Viewport::default();
        let mut any = false;
        for (name, vector) in [
            ("$vpr", true),
            ("$vpt", true),
            ("$vpd", false),
            ("$vpf", false),
        ] {
            let Some(v) = file.get_local(name) else {
                continue;
            };
            if v.is_undef() {
                continue;
            }
            let ok = if vector {
                v.as_vector().is_some_and(|items| {
                    (2..=3).contains(&items.len()) && items.iter().all(|x| x.as_number().is_some())
                })
            } else {
                v.as_number().is_some()
            };
            if ok {
                any = true;
                let items = v.as_vector().unwrap_or(&[]);
                let n = |i: usize| items.get(i).and_then(Value::as_number).unwrap_or(0.0);
                match name {
                    "$vpr" => vp.vpr = Some([n(0), n(1), n(2)]),
                    "$vpt" => vp.vpt = Some([n(0), n(1), n(2)]),
                    "$vpd" => vp.vpd = v.as_number(),
                    _ => vp.vpf = v.as_number(),
                }
            } else {
                let what = if vector {
                    "a vec3 or vec2 of numbers"
                } else {
                    "a number"
                };
                self.warn_plain(format!("Unable to convert {name}={} to {what}", v.repr()));
            }
        }
        if any {
            self.warn_plain("Viewall and autocenter disabled in favor of $vp*");
        }
        vp
    }

    /// OpenSCAD's parser warns, in source order, about every name assigned twice in one scope,
    /// includes expanded where they are. Each assignment's file and line replace the name's
    /// earlier ones; 2021.01 words the warning by where both are, and says nothing when the
    /// earlier one is in an included file and the later one in another file:
    /// - both in the main file: `x was assigned on line 1 but was overwritten`;
    /// - both in one included file, or the earlier in the main file: `... on line 1 of "f.scad"
    ///   but was overwritten`;
    /// - none for the same statement again (a file included twice).
    fn overwrite_warnings(&mut self, file: usize) {
        struct Walk {
            /// Files being included (the main file is not on it, as in 2021.01).
            stack: Vec<usize>,
            expanded: usize,
        }
        fn walk(
            it: &mut Interp<'_>,
            w: &mut Walk,
            stmts: &[Stmt],
            file: usize,
            seen: &mut Vec<(Name, usize, usize, u32)>,
        ) {
            for s in stmts {
                match &s.kind {
                    StmtKind::Assign(a) => {
                        let line = it.line(file, s.span);
                        match seen.iter_mut().find(|(n, ..)| *n == a.name.name) {
                            Some(slot) => {
                                let (prev_file, prev_line) = (slot.1, slot.2);
                                let defined = file == 0
                                    && it
                                        .prog
                                        .defines_at
                                        .is_some_and(|at| s.span.start as usize >= at);
                                let msg = if defined {
                                    // A `-D` assignment overrides silently.
                                    None
                                } else if prev_file == file && slot.3 == s.span.start {
                                    // The same statement again (a file included twice).
                                    None
                                } else if prev_file == 0 && file == 0 {
                                    Some(format!(
                                        "{} was assigned on line {prev_line} but was overwritten",
                                        a.name.name
                                    ))
                                } else if prev_file == file || prev_file == 0 {
                                    Some(format!(
                                        "{} was assigned on line {prev_line} of \"{}\" but was overwritten",
                                        a.name.name, it.prog.files[prev_file].display
                                    ))
                                } else {
                                    None
                                };
                                if let Some(msg) = msg {
                                    it.warn(msg, s.span);
                                }
                                *slot = (a.name.name.clone(), file, line, s.span.start);
                            }
                            None => seen.push((a.name.name.clone(), file, line, s.span.start)),
                        }
                    }
                    StmtKind::Block(b) => walk(it, w, b, file, seen),
                    StmtKind::Include(p) => {
                        let Some(&target) = it.prog.resolved.get(&(file, p.path.clone())) else {
                            continue;
                        };
                        w.expanded += 1;
                        if w.stack.contains(&target)
                            || w.expanded > super::load::MAX_INCLUDE_EXPANSIONS
                        {
                            continue;
                        }
                        w.stack.push(target);
                        let inc = &it.prog.files[target].ast.stmts;
                        walk(it, w, inc, target, seen);
                        w.stack.pop();
                    }
                    StmtKind::ModuleDef(m) => {
                        walk(it, w, std::slice::from_ref(&m.body), file, &mut Vec::new())
                    }
                    StmtKind::Instance(i) => match &i.kind {
                        InstanceKind::Call { child, .. } => {
                            walk(it, w, std::slice::from_ref(child), file, &mut Vec::new())
                        }
                        InstanceKind::If {
                            then, otherwise, ..
                        } => {
                            walk(it, w, std::slice::from_ref(then), file, &mut Vec::new());
                            if let Some(o) = otherwise {
                                walk(it, w, std::slice::from_ref(o), file, &mut Vec::new());
                            }
                        }
                    },
                    _ => {}
                }
            }
        }
        let stmts = &self.prog.files[file].ast.stmts;
        let mut w = Walk {
            stack: Vec::new(),
            expanded: 0,
        };
        walk(self, &mut w, stmts, file, &mut Vec::new());
    }

    fn line(&self, file: usize, span: Span) -> usize {
        let f = &self.prog.files[file];
        self.prog.sources.get(f.id).line_col(span.start as usize).0
    }

    fn location(&self, file: usize, span: Span) -> String {
        let f = &self.prog.files[file];
        let (line, _) = self.prog.sources.get(f.id).line_col(span.start as usize);
        format!("in file {}, line {line}", f.display)
    }

    /// The main file's folder.
    pub(crate) fn main_dir(&self) -> std::path::PathBuf {
        let f = &self.prog.files[0];
        f.path.parent().map(|p| p.to_path_buf()).unwrap_or_default()
    }

    /// The folder of the file that `span` is in.
    pub(crate) fn source_dir(&self, span: Span) -> std::path::PathBuf {
        let f = &self.prog.files[self.file_of(span)];
        f.path.parent().map(|p| p.to_path_buf()).unwrap_or_default()
    }

    fn file_of(&self, span: Span) -> usize {
        self.prog
            .files
            .iter()
            .position(|f| f.id == span.file)
            .unwrap_or(0)
    }

    pub(crate) fn warn(&mut self, msg: impl AsRef<str>, span: Span) {
        let loc = self.location(self.file_of(span), span);
        self.diagnostics.push((
            self.log.len(),
            crate::diag::Diagnostic::warning(span, msg.as_ref()),
        ));
        self.log.push(format!("WARNING: {} {loc}", msg.as_ref()));
    }

    /// A `DEPRECATED:` line (a warning on the terminal).
    pub(crate) fn deprecated(&mut self, msg: &str, span: Span) {
        let loc = self.location(self.file_of(span), span);
        self.diagnostics
            .push((self.log.len(), crate::diag::Diagnostic::warning(span, msg)));
        self.log.push(format!("DEPRECATED: {msg} {loc}"));
    }

    pub(crate) fn warn_plain(&mut self, msg: impl AsRef<str>) {
        self.log.push(format!("WARNING: {}", msg.as_ref()));
    }

    pub(crate) fn error(&mut self, msg: impl AsRef<str>, span: Span) -> Abort {
        self.traces = 0;
        let loc = self.location(self.file_of(span), span);
        self.diagnostics.push((
            self.log.len(),
            crate::diag::Diagnostic::error(span, msg.as_ref()),
        ));
        self.log.push(format!("ERROR: {} {loc}", msg.as_ref()));
        Abort
    }

    /// Counts `n` steps; past the limit, evaluation stops with an error at `span`.
    #[inline]
    pub(crate) fn step(&mut self, n: u64, span: Span) -> Res<()> {
        self.steps += n;
        if self.steps > self.limits.max_steps {
            return Err(self.limit_error(span));
        }
        Ok(())
    }

    #[cold]
    fn limit_error(&mut self, span: Span) -> Abort {
        let max = self.limits.max_steps;
        self.error(
            format!(
                "Evaluation stopped after {max} steps (function calls, loop iterations, copied elements)"
            ),
            span,
        )
    }

    /// Checks a vector being built against the length limit.
    #[inline]
    pub(crate) fn check_len(&mut self, len: usize, span: Span) -> Res<()> {
        if len > self.limits.max_vector_len {
            let max = self.limits.max_vector_len;
            return Err(self.error(format!("Vector too long: more than {max} elements"), span));
        }
        Ok(())
    }

    /// Adds an `ECHO:` line to the log, counting its bytes against the limit.
    pub(crate) fn push_echo(&mut self, line: String, span: Span) -> Res<()> {
        self.echo_bytes += line.len();
        if self.echo_bytes > self.limits.max_echo_bytes {
            let max = self.limits.max_echo_bytes;
            return Err(self.error(format!("Echo output exceeded {max} bytes"), span));
        }
        self.log.push(line);
        Ok(())
    }

    /// Counts one more node; past the limit, evaluation stops with an error at `span`.
    #[inline]
    pub(crate) fn count_node(&mut self, span: Span) -> Res<()> {
        self.nodes += 1;
        if self.nodes > self.limits.max_nodes {
            let max = self.limits.max_nodes;
            return Err(self.error(
                format!("More than {max} nodes: the model is too large (primitive count limit)"),
                span,
            ));
        }
        Ok(())
    }

    // --------------------------------------------------------------------------------- scopes

    /// Sorts a scope's statements (splicing includes and plain blocks).
    pub(crate) fn collect(&mut self, stmts: &'p [Stmt], file: usize) -> Rc<Collected<'p>> {
        let key = (file, stmts.as_ptr(), stmts.len());
        if let Some(c) = self.collected.get(&key) {
            return c.clone();
        }
        let mut c = Collected::default();
        self.collect_into(stmts, file, &mut c);
        let c = Rc::new(c);
        self.collected.insert(key, c.clone());
        c
    }

    fn collect_into(&mut self, stmts: &'p [Stmt], file: usize, c: &mut Collected<'p>) {
        for s in stmts {
            match &s.kind {
                StmtKind::Assign(a) => {
                    match c.assignments.iter_mut().find(|(n, _)| **n == a.name.name) {
                        Some(slot) => slot.1 = &a.value,
                        None => c.assignments.push((&a.name.name, &a.value)),
                    }
                }
                StmtKind::FunctionDef(f) => {
                    c.functions.push(f);
                    c.function_files.push(file);
                }
                StmtKind::ModuleDef(m) => {
                    c.modules.push(m);
                    c.module_files.push(file);
                }
                StmtKind::Block(b) => self.collect_into(b, file, c),
                StmtKind::Instance(i) if i.modifiers.contains(&Modifier::Disable) => {}
                StmtKind::Instance(i) => c.instances.push((i, s.span, file)),
                StmtKind::Include(p) => {
                    let Some(&target) = self.prog.resolved.get(&(file, p.path.clone())) else {
                        continue;
                    };
                    if self.include_stack.contains(&target) {
                        continue;
                    }
                    self.include_stack.push(target);
                    let inc = &self.prog.files[target].ast.stmts;
                    self.collect_into(inc, target, c);
                    self.include_stack.pop();
                }
                StmtKind::Empty | StmtKind::Use(_) => {}
            }
        }
    }

    /// Evaluates a scope in `frame`: definitions, then assignments, then instantiations.
    pub(crate) fn scope(
        &mut self,
        stmts: &'p [Stmt],
        frame: &Rc<Frame<'p>>,
        file: usize,
    ) -> Res<Vec<Node>> {
        let c = self.collect(stmts, file);
        self.scope_collected(&c, frame)
    }

    /// [`Interp::scope`] of statements already collected.
    pub(crate) fn scope_collected(
        &mut self,
        c: &Collected<'p>,
        frame: &Rc<Frame<'p>>,
    ) -> Res<Vec<Node>> {
        self.define(c, frame);
        for (name, e) in &c.assignments {
            let v = self.expr(e, frame)?;
            frame.set(name, v);
        }
        frame.seal();
        let mut nodes = Vec::with_capacity(c.instances.len());
        for (inst, span, f) in &c.instances {
            if let Some(n) = self.instance(inst, *span, frame, *f)? {
                nodes.push(n);
            }
        }
        Ok(nodes)
    }

    fn define(&mut self, c: &Collected<'p>, frame: &Rc<Frame<'p>>) {
        /// Binds each definition in `table`, a later one replacing an earlier of the same name.
        fn bind<'p, T>(
            table: &DefTable<'p, T>,
            defs: impl Iterator<Item = (&'p Name, &'p T, usize)>,
            env: &Weak<Frame<'p>>,
        ) {
            let mut table = table.borrow_mut();
            for (name, def, file) in defs {
                let d = Def {
                    def,
                    env: env.clone(),
                    file,
                };
                match table.iter_mut().find(|(n, _)| n == name) {
                    Some(slot) => slot.1 = d,
                    None => table.push((name.clone(), d)),
                }
            }
        }
        let weak = Rc::downgrade(frame);
        let funcs = c.functions.iter().zip(&c.function_files);
        bind(
            &frame.funcs,
            funcs.map(|(f, file)| (&f.name.name, *f, *file)),
            &weak,
        );
        let mods = c.modules.iter().zip(&c.module_files);
        bind(
            &frame.mods,
            mods.map(|(m, file)| (&m.name.name, *m, *file)),
            &weak,
        );
    }

    /// The children of a child statement in a new scope below `env`.
    pub(crate) fn child_scope(
        &mut self,
        stmt: &'p Stmt,
        env: &Rc<Frame<'p>>,
        file: usize,
    ) -> Res<Vec<Node>> {
        let mut nodes = Vec::new();
        self.child_scope_into(stmt, env, file, &mut nodes)?;
        Ok(nodes)
    }

    /// [`Interp::child_scope`] appending to `out`.
    pub(crate) fn child_scope_into(
        &mut self,
        stmt: &'p Stmt,
        env: &Rc<Frame<'p>>,
        file: usize,
        out: &mut Vec<Node>,
    ) -> Res<()> {
        if let StmtKind::Instance(i) = &stmt.kind {
            // One instance (the commonest child): nothing to collect, no frame.
            if !i.modifiers.contains(&Modifier::Disable)
                && let Some(n) = self.instance(i, stmt.span, env, file)?
            {
                out.push(n);
            }
            return Ok(());
        }
        out.extend(self.child_scope_collected(stmt, env, file)?);
        Ok(())
    }

    fn child_scope_collected(
        &mut self,
        stmt: &'p Stmt,
        env: &Rc<Frame<'p>>,
        file: usize,
    ) -> Res<Vec<Node>> {
        if let StmtKind::Instance(i) = &stmt.kind {
            // One instance (the commonest child): nothing to collect, no frame.
            if i.modifiers.contains(&Modifier::Disable) {
                return Ok(Vec::new());
            }
            return Ok(self
                .instance(i, stmt.span, env, file)?
                .into_iter()
                .collect());
        }
        let stmts = std::slice::from_ref(stmt);
        let c = self.collect(stmts, file);
        if c.assignments.is_empty() && c.functions.is_empty() && c.modules.is_empty() {
            // A scope that binds nothing looks up exactly as its parent does: no frame.
            let mut nodes = Vec::with_capacity(c.instances.len());
            for (inst, span, f) in &c.instances {
                if let Some(n) = self.instance(inst, *span, env, *f)? {
                    nodes.push(n);
                }
            }
            return Ok(nodes);
        }
        let frame = env.child_of(stmt);
        self.stack.push(frame.clone());
        let r = self.scope(stmts, &frame, file);
        self.stack.pop();
        r
    }

    // ------------------------------------------------------------------------------- lookups

    /// An ordinary variable's value, or `undef` with a warning.
    ///
    /// The first lookup searches the lexical chain by name. When every frame it passed was
    /// clean (sealed, not dynamic, with a layout), `cache` remembers the signature of the
    /// chain's layouts and the binding's position; later lookups from a chain with the same
    /// signature read that slot directly (after checking that it holds the name). Clean frames
    /// of one layout hold the same names, so no frame passed can have gained this one.
    fn lookup_var(
        &mut self,
        name: &Name,
        cache: &VarCache,
        env: &Rc<Frame<'p>>,
        span: Span,
    ) -> Value {
        if name.starts_with('$') {
            return self.lookup_dollar(name, env, span);
        }
        if let Some(v) = find_var(name, cache, env) {
            return v;
        }
        self.warn(format!("Ignoring unknown variable '{name}'"), span);
        Value::Undef
    }
}

/// The value of the ordinary (not `$`) variable `name` seen from `env`, remembering where it
/// was found in `cache` (see [`Interp::lookup_var`]); `None` if it is unknown.
#[inline]
pub(crate) fn find_var<'p>(name: &Name, cache: &VarCache, env: &Frame<'p>) -> Option<Value> {
    {
        if let Some(v) = remembered(name, cache, env) {
            return Some(v);
        }
        let key = name_key(name);
        let mut f: &Frame<'p> = env;
        let mut s = mix(0, f.layout);
        let mut hops = 0u32;
        let mut clean = true;
        loop {
            if let Some((slot, v)) = f.find_local(key, name) {
                if clean && hops < 0x100 && slot < 0x1_0000 {
                    cache.sig.set(s | 1);
                    cache.set_position(hops, slot);
                }
                return Some(v);
            }
            clean &= f.clean();
            match f.parent.as_deref() {
                Some(p) => f = p,
                None => break,
            }
            s = mix(s, f.layout);
            hops += 1;
        }
        None
    }
}

impl<'p> Interp<'p> {
    /// A `$` variable's value: `$children` lexically first, then through the stack of frames.
    fn lookup_dollar(&mut self, name: &str, env: &Rc<Frame<'p>>, span: Span) -> Value {
        // `$children` belongs to the module whose code this is (children of a call see their
        // caller's count, not the callee's), so it is found lexically first.
        if name == "$children"
            && let Some(v) = self.try_var(name, env)
        {
            return v;
        }
        if let Some(v) = self.dynamic_binding(name) {
            return v;
        }
        // Frames not on the stack (a lexical chain) can hold `$` names too.
        if let Some(v) = self.try_var(name, env) {
            return v;
        }
        self.warn(format!("Ignoring unknown variable '{name}'"), span);
        Value::Undef
    }

    /// The innermost binding of a `$` name on the stack of frames.
    pub(crate) fn dynamic_binding(&self, name: &str) -> Option<Value> {
        let module_name = name == "$children" || name == "$parent_modules";
        self.stack
            .iter()
            .rev()
            .filter(|f| f.may_hold_dollar(module_name))
            .find_map(|f| f.get_local(name))
    }

    /// The dynamic binding of a `$` name (no warning if unknown: `undef`).
    pub(crate) fn lookup_special(&mut self, name: &str, env: &Rc<Frame<'p>>) -> Value {
        if let Some(v) = self.dynamic_binding(name) {
            return v;
        }
        self.try_var(name, env).unwrap_or(Value::Undef)
    }

    /// A variable's value without a warning if it is unknown.
    pub(crate) fn try_var(&self, name: &str, env: &Rc<Frame<'p>>) -> Option<Value> {
        let mut f = Some(env);
        while let Some(fr) = f {
            if let Some(v) = fr.get_local(name) {
                return Some(v);
            }
            f = fr.parent.as_ref();
        }
        None
    }

    fn used_libraries(&self, file: usize) -> Vec<usize> {
        let mut out = Vec::new();
        for s in self.prog.files[file].ast.stmts.iter() {
            if let StmtKind::Use(p) = &s.kind
                && let Some(&t) = self.prog.resolved.get(&(file, p.path.clone()))
                && !out.contains(&t)
            {
                out.push(t);
            }
        }
        out
    }

    /// The frame of a used library, its top-level assignments evaluated once.
    fn library(&mut self, lib: usize) -> Rc<Frame<'p>> {
        if let Some(f) = self.libraries.get(&lib) {
            return f.clone();
        }
        let root = self.stack[0].clone();
        let frame = Frame::new(
            Some(root),
            lib,
            self.prog.files[lib].ast.stmts.as_ptr() as usize,
        );
        self.libraries.insert(lib, frame.clone());
        let c = self.collect(&self.prog.files[lib].ast.stmts, lib);
        self.define(&c, &frame);
        self.stack.push(frame.clone());
        for (name, e) in &c.assignments {
            if let Ok(v) = self.expr(e, &frame) {
                frame.set(name, v);
            }
        }
        frame.seal();
        self.stack.pop();
        frame
    }

    /// A definition named `name`: through the lexical chain of `env`, then in the libraries
    /// the code's file `use`s. `table` picks the functions or the modules of a frame.
    fn find_def<T>(
        &mut self,
        name: &str,
        env: &Rc<Frame<'p>>,
        table: for<'f> fn(&'f Frame<'p>) -> &'f DefTable<'p, T>,
    ) -> Option<Def<'p, T>> {
        self.find_def_in(name, env, env.file, table)
    }

    /// [`Interp::find_def`] for code of `file` running in a frame below `env` that defines
    /// nothing itself (a function's body).
    pub(crate) fn find_def_in<T>(
        &mut self,
        name: &str,
        env: &Rc<Frame<'p>>,
        file: usize,
        table: for<'f> fn(&'f Frame<'p>) -> &'f DefTable<'p, T>,
    ) -> Option<Def<'p, T>> {
        if let Some(d) = lexical_def(name, env, table) {
            return Some(d);
        }
        for lib in self.used_libraries(file) {
            if let Some(d) = def_in(&self.library(lib), name, table) {
                return Some(d);
            }
        }
        None
    }

    /// [`Interp::find_def_in`] without loading a used library (loading evaluates its
    /// assignments): `Err(())` where it would have to load one.
    pub(crate) fn find_loaded_def<T>(
        &self,
        name: &str,
        env: &Rc<Frame<'p>>,
        file: usize,
        table: for<'f> fn(&'f Frame<'p>) -> &'f DefTable<'p, T>,
    ) -> Result<Option<Def<'p, T>>, ()> {
        if let Some(d) = lexical_def(name, env, table) {
            return Ok(Some(d));
        }
        for lib in self.used_libraries(file) {
            let frame = self.libraries.get(&lib).ok_or(())?;
            if let Some(d) = def_in(frame, name, table) {
                return Ok(Some(d));
            }
        }
        Ok(None)
    }

    /// A user function named `name` (the caller has checked that the program defines one).
    fn find_function(&mut self, name: &str, env: &Rc<Frame<'p>>) -> Option<Def<'p, FunctionDef>> {
        self.find_def(name, env, |f| &f.funcs)
    }

    pub(crate) fn find_module(
        &mut self,
        name: &str,
        env: &Rc<Frame<'p>>,
    ) -> Option<Def<'p, ModuleDef>> {
        // The call site has checked that the program defines a module of this name.
        self.find_def(name, env, |f| &f.mods)
    }

    /// Whether any file of the program defines a module named `name`.
    pub(crate) fn defines_module(&self, name: &str) -> bool {
        self.names.modules.contains(name)
    }
}

/// Evaluated arguments of a built-in module call (most have at most four).
pub(crate) type ArgList = Vec<Arg>;

/// The definition `name` in `frame`'s `table` (its functions or its modules).
fn def_in<'p, T>(
    frame: &Frame<'p>,
    name: &str,
    table: for<'f> fn(&'f Frame<'p>) -> &'f DefTable<'p, T>,
) -> Option<Def<'p, T>> {
    table(frame)
        .borrow()
        .iter()
        .find(|(k, _)| k == name)
        .map(|(_, d)| d.clone())
}

/// The definition `name` in the lexical chain of `env`, innermost first.
fn lexical_def<'p, T>(
    name: &str,
    env: &Rc<Frame<'p>>,
    table: for<'f> fn(&'f Frame<'p>) -> &'f DefTable<'p, T>,
) -> Option<Def<'p, T>> {
    let mut f = Some(env);
    while let Some(fr) = f {
        if let Some(d) = def_in(fr, name, table) {
            return Some(d);
        }
        f = fr.parent.as_ref();
    }
    None
}

/// A user call's arguments as written and the frame they are evaluated in: 2021.01 evaluates
/// them only once the callee's frame exists (see [`Interp::bind_call`]).
pub(crate) struct CallArgs<'p> {
    pub(crate) args: &'p [Argument],
    pub(crate) env: Rc<Frame<'p>>,
}

/// Result of evaluating a function body in tail position.
enum Tail<'p> {
    Value(Value),
    Call(Def<'p, FunctionDef>, CallArgs<'p>, Span),
    /// A function value, with the name it was called by (`function` for an expression).
    Closure(Rc<Closure>, CallArgs<'p>, Span, Name),
}

impl<'p> Interp<'p> {
    // ---------------------------------------------------------------------------- expressions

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

    /// Evaluates `e` in tail position: a call at the end is returned, not made.
    fn tail(&mut self, e: &'p Expr, env: &Rc<Frame<'p>>) -> Res<Tail<'p>> {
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
    fn finish_tail(&mut self, t: Tail<'p>, base: usize) -> Res<Value> {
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
                    let file = cenv.file;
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
            for (_, n, v) in f.vars.borrow().iter() {
                if n.starts_with('$') {
                    carry.set(n, v.clone());
                }
            }
        }
        self.stack.truncate(base);
        if !carry.vars.borrow().is_empty() {
            self.stack.push(carry);
        }
    }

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
            if defined & super::names::BOUND != 0
                && let Some(Value::Function(c)) = self.try_var(name, env)
            {
                let a = CallArgs {
                    args,
                    env: env.clone(),
                };
                return Ok(Tail::Closure(c, a, span, name.clone()));
            }
            if defined & super::names::FUNCTION != 0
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
    /// supported"). A file that does not exist gives OpenSCAD's warning and `undef`; reading
    /// DXF files is not implemented yet, so an existing file gives a warning of ours and `undef`.
    fn dxf_function(&mut self, f: &str, args: &[Arg], span: Span) -> Value {
        let mut raw = String::new();
        let mut given = false;
        for a in args {
            let n = a.name.as_deref().unwrap_or("");
            match n {
                "file" => {
                    raw = a.value.to_str();
                    given = true;
                }
                "layer" | "scale" => {}
                "name" if f == "dxf_dim" => {}
                "origin" => {
                    let ok = a.value.as_vector().is_some_and(|v| {
                        v.len() == 2 && v.iter().all(|x| x.as_number().is_some_and(f64::is_finite))
                    });
                    if !ok {
                        self.warn(
                            format!("{f}(..., origin={}) could not be converted", a.value.repr()),
                            span,
                        );
                    }
                }
                other => self.warn(format!("{f}(..., {other}=...) is not supported"), span),
            }
        }
        // OpenSCAD looks the file up relative to the main file's folder (its issue #217).
        let path = if raw.is_empty() {
            None
        } else {
            Some(self.main_dir().join(&raw))
        };
        if !given || !path.as_ref().is_some_and(|p| p.exists()) {
            self.warn(format!("Can't open DXF file '{raw}'!"), span);
            return Value::Undef;
        }
        self.warn(
            format!("{f}(): reading DXF files is not supported by scadbeam yet ('{raw}')"),
            span,
        );
        Value::Undef
    }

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
                let o = super::stdmap::iteration_order(&names);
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

    /// Adds OpenSCAD's `TRACE: called by 'name'` line while an error unwinds through a call.
    pub(crate) fn trace(&mut self, name: &str, span: Span) {
        // OpenSCAD prints at most twelve frames of the call stack (and, like any message, no
        // more than five equal ones in a row: `messages`).
        if self.traces >= MAX_TRACE_LINES {
            return;
        }
        self.traces += 1;
        let loc = self.location(self.file_of(span), span);
        self.log.push(format!("TRACE: called by '{name}' {loc}"));
    }

    // --------------------------------------------------------------------- comprehensions

    fn element(&mut self, el: &'p Element, env: &Rc<Frame<'p>>, out: &mut Vec<Value>) -> Res<()> {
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
                    for (_, k, v) in frame.vars.borrow().iter() {
                        next.set(k, v.clone());
                    }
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
                        Value::String(s) if !splice => out.extend(super::value::string_chars(&s)),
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

    /// The frame for a loop's next iteration: the last one emptied if nothing kept it (no
    /// function literal captured it), else a new one below `env`.
    pub(crate) fn reuse_frame(
        &self,
        frame: Rc<Frame<'p>>,
        env: &Rc<Frame<'p>>,
        layout: usize,
    ) -> Rc<Frame<'p>> {
        if Rc::strong_count(&frame) == 1 && Rc::weak_count(&frame) == 0 {
            if frame.specials.get() {
                bump_dollar_epoch();
            }
            frame.vars.borrow_mut().clear();
            frame.specials.set(false);
            frame.sealed.set(false);
            frame.dynamic.set(false);
            frame.module.set(None);
            frame.funcs.borrow_mut().clear();
            frame.mods.borrow_mut().clear();
            frame
        } else {
            env.child_with(layout)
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
            Value::String(s) => Iteration::Values(super::value::string_chars(s)),
            Value::Undef => Iteration::Values(Vec::new()),
            other => Iteration::Values(vec![other.clone()]),
        }
    }

    pub(crate) fn range_values(&self, r: Range) -> impl Iterator<Item = f64> {
        let n = range_len(&r).min(MAX_RANGE_ELEMENTS);
        (0..n).map(move |i| r.begin + i as f64 * r.step)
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

/// What a `for` iterates over, without copying a vector.
pub(crate) enum Iteration {
    /// A vector's elements.
    Vector(Rc<super::value::List>),
    /// A range and its element count.
    Range(Range, u64),
    /// Explicit values.
    Values(Vec<Value>),
}

impl Iteration {
    /// Number of iterations.
    pub(crate) fn len(&self) -> usize {
        match self {
            Iteration::Vector(v) => v.len(),
            Iteration::Range(_, n) => *n as usize,
            Iteration::Values(v) => v.len(),
        }
    }

    /// The `i`-th value.
    pub(crate) fn get(&self, i: usize) -> Value {
        match self {
            Iteration::Vector(v) => v[i].clone(),
            // OpenSCAD starts at `begin` itself (an infinite step would make 0·inf = NaN).
            Iteration::Range(r, _) if i == 0 => Value::Number(r.begin),
            Iteration::Range(r, _) => Value::Number(r.begin + i as f64 * r.step),
            Iteration::Values(v) => v[i].clone(),
        }
    }
}

/// OpenSCAD's element count of a range (`RangeType::numValues`, a 32-bit count): none when the
/// step points away from the end or a value is NaN; one when begin equals end or the step is
/// infinite; the 32-bit maximum when an end is infinite or the step is zero; else
/// `floor((end - begin) / step) + 1`.
pub fn range_len(r: &Range) -> u64 {
    const MAX: u64 = u32::MAX as u64;
    let (b, s, e) = (r.begin, r.step, r.end);
    if b.is_nan() || s.is_nan() || e.is_nan() {
        return 0;
    }
    if (s < 0.0 && b < e) || (s >= 0.0 && b > e) {
        return 0;
    }
    if s == 0.0 && b == e {
        return 0;
    }
    if b == e || s.is_infinite() {
        return 1;
    }
    if b.is_infinite() || e.is_infinite() || s == 0.0 {
        return MAX;
    }
    // nextafter absorbs the rounding error of the division ([0:0.1:0.3] has 4 values).
    let steps = ((e - b) / s).next_up().floor();
    if steps >= MAX as f64 {
        MAX
    } else {
        steps as u64 + 1
    }
}
