//! The interpreter's hub: the evaluation state ([`Interp`]), the entry points
//! ([`evaluate`], [`evaluate_with`], [`evaluate_interpreted`]) and what they return
//! ([`Evaluated`], [`Viewport`]).
//!
//! The interpreter runs the AST with OpenSCAD 2021.01's semantics; its behaviour is split by
//! construct: `frame` (frames and remembered lookups), `scope` (scopes and lookups), `expr`
//! (expressions), `call` (calls and argument binding), `comprehension` (list comprehensions),
//! `modules` (module instantiations), `toplevel` (the built-in frame and the file-level
//! warnings), `report` (every line of the log, and the limits). Code that can runs compiled
//! (`compile` translates it, `compiled` runs it).

use rustc_hash::FxHashMap as HashMap;
use std::rc::Rc;

use super::builtins::{self, Arg};
use super::compile::{CFunc, CLoop, CModule};
use super::frame::{Collected, Frame, FrameStack};
use super::load::Program;
use super::names::NameSets;
use super::node::{Fragments, Node};
use super::value::Value;
use crate::diag::{Diagnostic, Span};
use crate::syntax::ast::*;

pub use super::limits::Limits;

/// Unwinds evaluation: an assertion failed or a limit was reached.
pub(crate) struct Abort;

/// A result of evaluation, or the [`Abort`] that unwinds it.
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

/// The state of one evaluation.
pub(crate) struct Interp<'p> {
    /// The program evaluated.
    pub(crate) prog: &'p Program,
    pub(crate) log: Vec<String>,
    pub(crate) diagnostics: Vec<(usize, crate::diag::Diagnostic)>,
    pub(crate) stack: FrameStack<'p>,
    pub(crate) modules: Vec<Name>,
    pub(crate) depth: usize,
    /// Printed text of each function literal, by its node.
    pub(crate) closure_text: HashMap<*const Expr, Rc<str>>,
    /// Each function value made: its literal's parameters and body, and its frame.
    pub(crate) closures: Vec<(&'p [Param], &'p Expr, Rc<Frame<'p>>)>,
    /// Collected scopes by file and statements.
    pub(crate) collected: HashMap<(usize, *const Stmt, usize), Rc<Collected<'p>>>,
    /// The frames of used libraries, by file.
    pub(crate) libraries: HashMap<usize, Rc<Frame<'p>>>,
    /// The files being included (the main file is not on it: it may include itself once).
    pub(crate) include_stack: Vec<usize>,
    /// Set by `children(i)` with one number: OpenSCAD then drops the call's modifiers.
    pub(crate) last_children_single: bool,
    /// TRACE lines printed for the current error.
    pub(crate) traces: usize,
    /// Set when a call fails its depth check: that call gets no TRACE line of its own.
    pub(crate) untraced: bool,
    /// The dynamic `$fn`, `$fa`, `$fs` and the [`dollar_epoch`] they were read at.
    pub(crate) fragments_cache: Option<(u64, [Value; 3])>,
    /// A primitive's `$fn`, `$fa`, `$fs` as numbers and the [`dollar_epoch`] they were read at
    /// (only when they needed no clamping).
    pub(crate) primitive_fragments_cache: Option<(u64, Fragments)>,
    /// Whether any instantiation carried a `!` modifier.
    pub(crate) saw_root: bool,
    /// What the program defines anywhere: searches for other names are skipped.
    pub(crate) names: NameSets,
    pub(crate) limits: Limits,
    /// Steps taken so far (see [`Limits::max_steps`]).
    pub(crate) steps: u64,
    /// Nodes made so far.
    pub(crate) nodes: usize,
    /// Bytes of `ECHO:` lines so far.
    pub(crate) echo_bytes: usize,
    /// Whether user functions run compiled where they can (see `eval::compiled`).
    pub(crate) compile: bool,
    /// Compiled functions by their definition's address (`None`: not compilable).
    pub(crate) compiled: HashMap<usize, Option<Rc<CFunc<'p>>>>,
    /// Compiled list comprehensions met outside compiled functions, by the expression's address.
    pub(crate) compiled_exprs: HashMap<usize, Option<Rc<CFunc<'p>>>>,
    /// Compiled `for` module loops by their instance's address (`None`: not compilable).
    pub(crate) compiled_fors: HashMap<usize, Option<Rc<CLoop<'p>>>>,
    /// Compiled user module bodies by their definition's address (`None`: not compilable).
    pub(crate) compiled_modules: HashMap<usize, Option<Rc<CModule<'p>>>>,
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
    pub(crate) arg_orders: HashMap<(usize, usize), smallvec::SmallVec<[usize; 8]>>,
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
#[cfg_attr(not(feature = "internals"), allow(dead_code))] // used by the tests only
pub fn evaluate_interpreted(prog: &Program, limits: Limits) -> Evaluated {
    evaluate_impl(prog, limits, false)
}

/// Evaluates `prog`, with compiled code where it can run (`compile`) or none.
fn evaluate_impl(prog: &Program, limits: Limits, compile: bool) -> Evaluated {
    let mut it = Interp {
        prog,
        log: prog.log.iter().map(Diagnostic::openscad_line).collect(),
        diagnostics: prog.log.iter().cloned().enumerate().collect(),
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
        names: NameSets::of(prog.files.iter().map(|f| &f.ast.stmts[..])),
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

impl Interp<'_> {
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
}
