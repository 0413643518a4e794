//! The names a program defines anywhere, found once before evaluation, and the key that
//! compares names quickly ([`name_key`]).
//!
//! Most calls are to built-ins (`cube`, `translate`, `len`, `concat`), and OpenSCAD looks for a
//! user definition of the same name first: through every scope of the lexical chain and the used
//! libraries, and for a function call also for a variable holding a function literal. When no
//! file of the program defines a module, function or binding of that name anywhere, those
//! searches cannot succeed, and the evaluator skips them.

use rustc_hash::FxHashSet;

use crate::syntax::ast::*;

/// A name's length and first 7 bytes in one word: most comparisons of names then need no
/// string comparison, and names of up to 7 bytes are equal exactly when their keys are.
#[inline]
pub(crate) fn name_key(name: &str) -> u64 {
    let b = name.as_bytes();
    let mut k = b.len().min(255) as u64;
    for (i, &c) in b.iter().take(7).enumerate() {
        k |= u64::from(c) << (8 * (i + 1));
    }
    k
}

/// Every module, function and bound name in a set of files (at any depth).
#[derive(Default)]
pub(crate) struct NameSets {
    /// Names of `module` definitions.
    pub(crate) modules: FxHashSet<Name>,
    /// Names of `function` definitions.
    pub(crate) functions: FxHashSet<Name>,
    /// Names that a scope may bind: assignments, parameters and named arguments.
    pub(crate) bindings: FxHashSet<Name>,
}

/// [`NameSets::defined`]: some scope may bind the name.
pub(crate) const BOUND: u8 = 2;
/// [`NameSets::defined`]: some file defines a function of the name.
pub(crate) const FUNCTION: u8 = 4;

impl NameSets {
    /// What the program defines of `name` as a callee: [`BOUND`] and [`FUNCTION`] bits, plus
    /// 1 so that the answer is never 0 (the callee's cache keeps it).
    pub(crate) fn defined(&self, name: &str) -> u8 {
        let mut d = 1;
        if self.bindings.contains(name) {
            d |= BOUND;
        }
        if self.functions.contains(name) {
            d |= FUNCTION;
        }
        d
    }

    /// The names of all of `files`' statements.
    pub(crate) fn of<'a>(files: impl IntoIterator<Item = &'a [Stmt]>) -> NameSets {
        let mut n = NameSets::default();
        for stmts in files {
            for s in stmts {
                n.stmt(s);
            }
        }
        n
    }

    fn stmt(&mut self, s: &Stmt) {
        match &s.kind {
            StmtKind::Empty | StmtKind::Include(_) | StmtKind::Use(_) => {}
            StmtKind::Block(b) => b.iter().for_each(|s| self.stmt(s)),
            StmtKind::Assign(a) => {
                self.bindings.insert(a.name.name.clone());
                self.expr(&a.value);
            }
            StmtKind::ModuleDef(m) => {
                self.modules.insert(m.name.name.clone());
                self.params(&m.params);
                self.stmt(&m.body);
            }
            StmtKind::FunctionDef(f) => {
                self.functions.insert(f.name.name.clone());
                self.params(&f.params);
                self.expr(&f.body);
            }
            StmtKind::Instance(i) => match &i.kind {
                InstanceKind::Call { args, child, .. } => {
                    self.args(args);
                    self.stmt(child);
                }
                InstanceKind::If {
                    cond,
                    then,
                    otherwise,
                } => {
                    self.expr(cond);
                    self.stmt(then);
                    if let Some(o) = otherwise {
                        self.stmt(o);
                    }
                }
            },
        }
    }

    fn params(&mut self, params: &[Param]) {
        for p in params {
            self.bindings.insert(p.name.name.clone());
            if let Some(d) = &p.default {
                self.expr(d);
            }
        }
    }

    fn args(&mut self, args: &[Argument]) {
        for a in args {
            if let Some(n) = &a.name {
                self.bindings.insert(n.name.clone());
            }
            self.expr(&a.value);
        }
    }

    fn expr(&mut self, e: &Expr) {
        // Deeply nested expressions are walked with a stack of their own, not by recursion.
        let mut todo: Vec<&Expr> = vec![e];
        let mut elements: Vec<&Element> = Vec::new();
        while !todo.is_empty() || !elements.is_empty() {
            if let Some(el) = elements.pop() {
                match el {
                    Element::Expr(e) => todo.push(e),
                    Element::Comp(c) => match &c.kind {
                        CompKind::For(args, body) | CompKind::Let(args, body) => {
                            self.arg_names(args, &mut todo);
                            elements.push(body);
                        }
                        CompKind::ForC {
                            init,
                            cond,
                            update,
                            body,
                        } => {
                            self.arg_names(init, &mut todo);
                            self.arg_names(update, &mut todo);
                            todo.push(cond);
                            elements.push(body);
                        }
                        CompKind::Each(body) => elements.push(body),
                        CompKind::If {
                            cond,
                            then,
                            otherwise,
                        } => {
                            todo.push(cond);
                            elements.push(then);
                            if let Some(o) = otherwise {
                                elements.push(o);
                            }
                        }
                    },
                }
                continue;
            }
            let Some(e) = todo.pop() else { break };
            match &e.kind {
                ExprKind::Undef
                | ExprKind::Bool(_)
                | ExprKind::Number(_)
                | ExprKind::String(_)
                | ExprKind::Var(..) => {}
                ExprKind::Range { start, step, end } => {
                    todo.push(start);
                    if let Some(s) = step {
                        todo.push(s);
                    }
                    todo.push(end);
                }
                ExprKind::Vector(els) => elements.extend(els.iter()),
                ExprKind::Unary(_, a) | ExprKind::Member(a, _) => todo.push(a),
                ExprKind::Binary(_, a, b) | ExprKind::Index(a, b) => {
                    todo.push(a);
                    todo.push(b);
                }
                ExprKind::Ternary(c, a, b) => {
                    todo.push(c);
                    todo.push(a);
                    todo.push(b);
                }
                ExprKind::Call(callee, args) => {
                    todo.push(callee);
                    self.arg_names(args, &mut todo);
                }
                ExprKind::Let(args, body) => {
                    self.arg_names(args, &mut todo);
                    todo.push(body);
                }
                ExprKind::Assert(args, body) | ExprKind::Echo(args, body) => {
                    self.arg_names(args, &mut todo);
                    if let Some(b) = body {
                        todo.push(b);
                    }
                }
                ExprKind::Function(params, body) => {
                    for p in params.iter() {
                        self.bindings.insert(p.name.name.clone());
                        if let Some(d) = &p.default {
                            todo.push(d);
                        }
                    }
                    todo.push(body);
                }
            }
        }
    }

    fn arg_names<'e>(&mut self, args: &'e [Argument], todo: &mut Vec<&'e Expr>) {
        for a in args {
            if let Some(n) = &a.name {
                self.bindings.insert(n.name.clone());
            }
            todo.push(&a.value);
        }
    }
}
