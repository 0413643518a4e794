//! User modules: a call's child block, arguments and frames (as 2021.01's
//! `UserModule::instantiate`), its body run compiled where it can, and `children()`.

use std::rc::Rc;

use super::instance::group;
use crate::diag::Span;
use crate::eval::builtins::Arg;
use crate::eval::call::CallArgs;
use crate::eval::frame::{Children, Collected, Def, Frame, tagged};
use crate::eval::interp::{Interp, Res};
use crate::eval::iteration::range_len;
use crate::eval::limits::MAX_CALL_DEPTH;
use crate::eval::node::Node;
use crate::eval::value::{Value, fmt_number};
use crate::syntax::ast::*;

impl<'p> Interp<'p> {
    /// A call of user module `def`: one group node of its body's nodes.
    pub(super) fn user_module(
        &mut self,
        def: Def<'p, ModuleDef>,
        args: &'p [Argument],
        child: &'p Stmt,
        span: Span,
        caller: &Rc<Frame<'p>>,
        file: usize,
    ) -> Res<Node> {
        self.step(1, span)?;
        if self.stack.len() > MAX_CALL_DEPTH {
            return Err(self.error(
                format!("Recursion detected calling module '{}'", def.def.name.name),
                span,
            ));
        }
        let Some(denv) = def.env.upgrade() else {
            return Ok(group(Vec::new(), span));
        };
        // 2021.01 evaluates the call's child block's assignments once, before anything else
        // (`inst->scope.apply(evalctx)` in `UserModule::instantiate`): the arguments see them,
        // and `children()` instantiates in that scope without evaluating them again.
        // The child block: none, one instance, or a scope to collect.
        let collected = match &child.kind {
            StmtKind::Empty => None,
            StmtKind::Instance(_) => None,
            _ => Some(self.collect(std::slice::from_ref(child), file)),
        };
        let n_children = match (&collected, &child.kind) {
            (Some(c), _) => c.instances.len(),
            (None, StmtKind::Instance(i)) => usize::from(!i.modifiers.contains(&Modifier::Disable)),
            (None, _) => 0,
        };
        let no_assignments: &[(&Name, &Expr)] = &[];
        let assignments = collected
            .as_ref()
            .map_or(no_assignments, |c| &c.assignments[..]);
        // A block without assignments needs no frame of its own (most calls have none).
        let scope = if assignments.is_empty() {
            caller.clone()
        } else {
            let scope = caller.child_with(tagged(child, 2));
            self.stack.push(scope.clone());
            for (name, e) in assignments {
                match self.expr(e, &scope) {
                    Ok(v) => scope.set(name, v),
                    Err(abort) => {
                        self.stack.pop();
                        return Err(abort);
                    }
                }
            }
            scope.seal();
            self.stack.pop();
            scope
        };
        // Its `$` variables are seen by the module's body too (2021.01 keeps the evaluation
        // context on its stack for the whole call).
        let dollar_scope = !assignments.is_empty() && scope.specials.get();
        if dollar_scope {
            self.stack.push(scope.clone());
        }
        let children = Children {
            stmt: child,
            env: scope.clone(),
            file,
            own_frame: !assignments.is_empty(),
        };
        let args = CallArgs { args, env: scope };
        let layout = def.def as *const ModuleDef as usize;
        let mframe = Frame::with_children(Some(denv.clone()), def.file, layout, Some(children));
        self.stack.push(mframe.clone());
        if let Err(e) = self.bind_call(&def.def.params, &args, &denv, span, &mframe) {
            self.stack.pop();
            if dollar_scope {
                self.stack.pop();
            }
            return Err(e);
        }
        self.modules.push(def.def.name.name.clone());
        mframe.set_module_info(n_children, self.modules.len());
        let body_scope = self.collect(std::slice::from_ref(&*def.def.body), def.file);
        self.warn_parameter_literals(def.def, &body_scope);
        let r = if let Some(nodes) = self.run_compiled_module(def.def, &mframe, &denv, def.file) {
            Ok(nodes)
        } else if body_scope.binds_nothing() {
            // A body that binds nothing looks up exactly as the module's frame: no frame.
            self.scope_collected(&body_scope, &mframe)
        } else {
            let body = mframe.child_of(&*def.def.body);
            self.stack.push(body.clone());
            let r = self.scope_collected(&body_scope, &body);
            self.stack.pop();
            r
        };
        self.modules.pop();
        self.stack.pop();
        if dollar_scope {
            self.stack.pop();
        }
        Ok(group(r?, span))
    }

    /// OpenSCAD warns, at each call, when a module body assigns a literal to a parameter.
    fn warn_parameter_literals(&mut self, def: &'p ModuleDef, c: &Collected<'p>) {
        for (name, e) in &c.assignments {
            let literal = matches!(
                e.kind,
                ExprKind::Number(_) | ExprKind::String(_) | ExprKind::Bool(_) | ExprKind::Undef
            );
            if literal && def.params.iter().any(|p| p.name.name == **name) {
                self.warn(
                    format!(
                        "Module {}: Parameter {name} is overwritten with a literal",
                        def.name.name
                    ),
                    e.span,
                );
            }
        }
    }

    /// `children()`, `children(i)`, `children([i, j])`, `children([a : b])`.
    pub(super) fn children(
        &mut self,
        args: &[Arg],
        span: Span,
        frame: &Rc<Frame<'p>>,
    ) -> Res<Option<Node>> {
        let mut f = Some(frame);
        let ch = loop {
            match f {
                Some(fr) => {
                    if let Some(c) = fr.children.clone() {
                        break c;
                    }
                    f = fr.parent.as_ref();
                }
                None => return Ok(None),
            }
        };
        self.last_children_single = false;
        let collected = self.collect(std::slice::from_ref(ch.stmt), ch.file);
        let count = collected.instances.len();
        // The children's scope, its assignments evaluated when the module was called.
        let scope = ch.env.clone();
        if ch.own_frame {
            self.stack.push(scope.clone());
        }
        let r = (|| -> Res<Option<Node>> {
            let pick = |it: &mut Self, i: usize| -> Res<Option<Node>> {
                let (inst, sp, fl) = collected.instances[i];
                it.instance(inst, sp, &scope, fl)
            };
            match args.first().map(|a| &a.value) {
                None => {
                    let mut nodes = Vec::new();
                    for i in 0..count {
                        nodes.extend(pick(self, i)?);
                    }
                    Ok(Some(group(nodes, span)))
                }
                Some(Value::Number(n)) => {
                    self.last_children_single = true;
                    let i = *n;
                    if i < 0.0 {
                        self.warn_plain(format!(
                            "Negative children index ({}) not allowed",
                            fmt_number(i)
                        ));
                        return Ok(None);
                    }
                    if i >= count as f64 || i.is_nan() {
                        self.warn_plain(format!(
                            "Children index ({}) out of bounds ({count} children)",
                            fmt_number(i)
                        ));
                        return Ok(None);
                    }
                    pick(self, i as usize)
                }
                Some(Value::Vector(items)) => {
                    let mut nodes = Vec::new();
                    for v in items.iter() {
                        match v.as_number() {
                            Some(i) if i >= 0.0 && i < count as f64 => {
                                nodes.extend(pick(self, i as usize)?)
                            }
                            Some(i) if i < 0.0 => self.warn_plain(format!(
                                "Negative children index ({}) not allowed",
                                fmt_number(i)
                            )),
                            Some(i) => self.warn_plain(format!(
                                "Children index ({}) out of bounds ({count} children)",
                                fmt_number(i)
                            )),
                            None => {}
                        }
                    }
                    Ok(Some(group(nodes, span)))
                }
                Some(Value::Range(r)) => {
                    let mut nodes = Vec::new();
                    let n = range_len(r);
                    if n > 10_000 {
                        self.warn(
                            format!("Bad range parameter for children: too many elements ({n})"),
                            span,
                        );
                        return Ok(None);
                    }
                    for k in 0..n {
                        let i = r.begin + k as f64 * r.step;
                        if i >= 0.0 && i < count as f64 {
                            nodes.extend(pick(self, i as usize)?);
                        } else {
                            self.warn_plain(format!(
                                "Children index ({}) out of bounds ({count} children)",
                                fmt_number(i)
                            ));
                        }
                    }
                    Ok(Some(group(nodes, span)))
                }
                Some(other) => {
                    self.warn(
                        format!(
                            "Bad parameter type ({}) for children, only accept: empty, number, vector, range",
                            other.repr()
                        ),
                        span,
                    );
                    Ok(None)
                }
            }
        })();
        if ch.own_frame {
            self.stack.pop();
        }
        r
    }
}
