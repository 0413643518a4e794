//! Scopes: a scope's statements collected as OpenSCAD stores them (definitions, assignments
//! with last-wins, instances; includes spliced) and evaluated, child blocks, and the lookups of
//! variables and definitions (lexical, dynamic, in used libraries).
//!
//! Each scope (file, module body, child block) evaluates all its assignments first, in order (a
//! name assigned twice keeps the first position and the last value), then its module
//! instantiations.

use std::rc::{Rc, Weak};

use super::frame::{Collected, Def, DefTable, Frame, def_in, find_var, lexical_def};
use super::interp::{Interp, Res};
use super::node::Node;
use super::value::Value;
use crate::diag::Span;
use crate::syntax::ast::*;

impl<'p> Interp<'p> {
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

    /// Binds a collected scope's functions and modules in `frame`.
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
            frame.functions(),
            funcs.map(|(f, file)| (&f.name.name, *f, *file)),
            &weak,
        );
        let mods = c.modules.iter().zip(&c.module_files);
        bind(
            frame.modules(),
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

    /// [`Interp::child_scope`] of a block: collected, in a frame of its own if it binds names.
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
    pub(crate) fn lookup_var(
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

    /// The files that `file` `use`s, in order, each once.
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
        self.find_def_in(name, env, env.file(), table)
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
    pub(crate) fn find_function(
        &mut self,
        name: &str,
        env: &Rc<Frame<'p>>,
    ) -> Option<Def<'p, FunctionDef>> {
        self.find_def(name, env, Frame::functions)
    }

    /// A user module named `name`.
    pub(crate) fn find_module(
        &mut self,
        name: &str,
        env: &Rc<Frame<'p>>,
    ) -> Option<Def<'p, ModuleDef>> {
        // The call site has checked that the program defines a module of this name.
        self.find_def(name, env, Frame::modules)
    }

    /// Whether any file of the program defines a module named `name`.
    pub(crate) fn defines_module(&self, name: &str) -> bool {
        self.names.modules.contains(name)
    }
}
