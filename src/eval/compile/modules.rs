//! Translating module code: a `for` / `intersection_for` module whose body holds only
//! built-in modules compiled code may instantiate (`BuiltinModule::compiles`), `if` and
//! nested loops ([`CLoop`]), and a user module body of assignments and such instances
//! ([`CModule`]).

use std::cell::{Cell, RefCell};

use smallvec::SmallVec;

use super::functions::{Compiler, MAX_COMPILED_NESTING};
use super::tree::*;
use crate::diag::Span;
use crate::eval::builtin_modules::{Builtin, arguments_warn};
use crate::eval::names::NameSets;
use crate::eval::node::Tags;
use crate::syntax::ast::*;

/// Compiles a user module's body, or `None` if it defines functions or modules, includes
/// files, reads `$children` or `$parent_modules`, binds `$` names, overwrites a parameter with
/// a literal (which warns at each call), or instantiates anything compiled loops do not.
pub(crate) fn compile_module<'p>(def: &'p ModuleDef, names: &NameSets) -> Option<CModule<'p>> {
    let (mut c, (params, defaults)) = Compiler::with_params(&def.params, names)?;
    // The body as the interpreter collects a scope: blocks spliced, each name assigned at its
    // first position with its last value, the instances after.
    let mut assigned: Vec<(&'p Name, &'p Expr)> = Vec::new();
    let mut instances: Vec<(&'p Instance, Span)> = Vec::new();
    fn walk<'p>(
        st: &'p Stmt,
        assigned: &mut Vec<(&'p Name, &'p Expr)>,
        instances: &mut Vec<(&'p Instance, Span)>,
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
    fn instance(&mut self, i: &'p Instance, span: Span) -> Option<Option<CStmt<'p>>> {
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
