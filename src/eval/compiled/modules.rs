//! Module code in compiled code: `for` / `intersection_for` loops, `if`, built-in module
//! instances (through the interpreter's own `builtin_module_checked`, whose messages make the
//! run bail), and user module calls and bodies.

use std::rc::Rc;

use super::run::{Act, Bail, CRes, cached};
use crate::diag::Span;
use crate::eval::builtins;
use crate::eval::compile::{
    CExpr, CModule, CStmt, CUserCall, Callee, compile_loop, compile_module,
};
use crate::eval::frame::Frame;
use crate::eval::interp::Interp;
use crate::eval::iteration::range_len;
use crate::eval::limits::{MAX_CALL_DEPTH, MAX_FOR_MODULE_RANGE};
use crate::eval::node::{Node, NodeKind, Tags};
use crate::eval::value::{Value, string_chars};
use crate::syntax::ast::*;

impl<'p> Interp<'p> {
    /// The nodes of the `for` module instance `inst` met in `frame`, instantiated compiled;
    /// `None` if it cannot be or the run bailed (nothing happened: the interpreter runs it).
    pub(crate) fn run_compiled_for(
        &mut self,
        inst: &'p Instance,
        _span: Span,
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
                for v in string_chars(s) {
                    self.cmod_iter(*slot, v, rest, body, act, out)?;
                }
            }
            Value::Undef => {}
            other => self.cmod_iter(*slot, other.clone(), rest, body, act, out)?,
        }
        Ok(())
    }

    /// One iteration of a module `for`: the variable bound, then the inner variables or the
    /// body.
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

    /// The nodes of compiled instances, appended to `out`.
    fn cstmts(&mut self, stmts: &[CStmt<'p>], act: Act<'_, 'p>, out: &mut Vec<Node>) -> CRes<()> {
        for st in stmts {
            self.cstmt(st, act, out)?;
        }
        Ok(())
    }

    /// The node of one compiled instance, appended to `out`.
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

    /// A compiled user module body: its assignments, then its instances.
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
        span: Span,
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
