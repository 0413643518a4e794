//! Frames: one scope's bindings, the stack of frames evaluation has entered (for `$` lookups),
//! the remembered lookups of variables (`VarCache`), and a scope's statements as OpenSCAD
//! collects them.
//!
//! Ordinary names are looked up lexically, through a frame's parents; `$` names dynamically,
//! through the [`FrameStack`] (so a `$fn` set by a caller reaches `children()`). Frames are
//! `Rc`-linked; a function or module definition keeps its frame weakly ([`Def`]).

use std::cell::{Cell, RefCell};
use std::rc::{Rc, Weak};

use super::names::name_key;
use super::value::Value;
use crate::diag::Span;
use crate::syntax::ast::*;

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

/// One scope's bindings.
///
/// Frames made by the same construct of the program (the same `let`, function, loop or block)
/// share a `layout`, and once `sealed` hold the same names in the same order unless `dynamic`
/// (a name outside the construct's own was bound, such as an argument that is not a
/// parameter). Variable lookups remember where they found a name along a chain of such frames
/// (see [`find_var`]) and skip the search next time.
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
    /// A frame below `parent` (none for the outermost ones) running code of `file`, made by the
    /// construct at `layout` (0: lookups through it are never remembered).
    pub(crate) fn new(parent: Option<Rc<Frame<'p>>>, file: usize, layout: usize) -> Rc<Frame<'p>> {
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

    /// Binds `name` to `v` (a name bound again keeps its slot).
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
    pub(crate) fn rebind_loop(&self, name: Option<&Name>, v: Value) {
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
    pub(crate) fn set_extra(&self, name: &Name, v: Value) {
        if !name.starts_with('$') {
            self.dynamic.set(true);
        }
        self.set(name, v);
    }

    /// The value of `name` bound in this frame itself (a module call's `$children` and
    /// `$parent_modules` included).
    pub(crate) fn get_local(&self, name: &str) -> Option<Value> {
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
    pub(crate) fn may_hold_dollar(&self, module_name: bool) -> bool {
        self.specials.get() || (module_name && self.module.get().is_some())
    }

    /// Binds every variable of this frame in `to` too (`dollars`: only the `$` ones).
    pub(crate) fn copy_vars_to(&self, to: &Frame<'p>, dollars: bool) {
        for (_, n, v) in self.vars.borrow().iter() {
            if !dollars || n.starts_with('$') {
                to.set(n, v.clone());
            }
        }
    }

    /// Whether no variable is bound here.
    pub(crate) fn has_no_vars(&self) -> bool {
        self.vars.borrow().is_empty()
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
/// and every frame passed is still clean (see [`find_var`]). The binding's slot is
/// checked to hold the name unless its frame is clean and holds no `$` variable (such frames
/// of one layout hold their names in one order).
#[inline(always)]
pub(crate) fn remembered<'p>(name: &Name, cache: &VarCache, env: &Frame<'p>) -> Option<Value> {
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

/// Counts one more change in [`DOLLAR_EPOCH`].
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

/// Folds one more frame's layout into a path signature.
#[inline]
fn mix(sig: u64, layout: usize) -> u64 {
    (sig.rotate_left(23) ^ layout as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15)
}

/// The value of the ordinary (not `$`) variable `name` seen from `env`, remembering where it
/// was found in `cache`; `None` if it is unknown.
///
/// The first lookup searches the lexical chain by name. When every frame it passed was clean
/// (sealed, not dynamic, with a layout), `cache` remembers the signature of the chain's layouts
/// and the binding's position; later lookups from a chain with the same signature read that
/// slot directly (see [`remembered`]). Clean frames of one layout hold the same names, so no
/// frame passed can have gained this one.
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

/// The definition `name` in `frame`'s `table` (its functions or its modules).
pub(crate) fn def_in<'p, T>(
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
pub(crate) fn lexical_def<'p, T>(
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

/// The frame for a loop's next iteration: the last one emptied if nothing kept it (no
/// function literal captured it), else a new one below `env`.
pub(crate) fn reuse_frame<'p>(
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

/// A scope's statements sorted as OpenSCAD stores them.
#[derive(Default)]
pub(crate) struct Collected<'p> {
    pub(crate) functions: Vec<&'p FunctionDef>,
    pub(crate) modules: Vec<&'p ModuleDef>,
    /// (name, value expression) in the order of first assignment, last expression.
    pub(crate) assignments: Vec<(&'p Name, &'p Expr)>,
    pub(crate) instances: Vec<(&'p Instance, Span, usize)>,
    /// File of each function and module (parallel to `functions`/`modules`).
    pub(crate) function_files: Vec<usize>,
    pub(crate) module_files: Vec<usize>,
}

impl Collected<'_> {
    /// Whether the scope binds no name (no assignment, function or module).
    pub(crate) fn binds_nothing(&self) -> bool {
        self.assignments.is_empty() && self.functions.is_empty() && self.modules.is_empty()
    }
}
