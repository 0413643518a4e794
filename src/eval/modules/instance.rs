//! Module instantiation: modifiers, `if`/`else`, and a call's dispatch to a user module, to a
//! statement (`children`, `echo`, `assert`, `let`, `for`, `intersection_for`) or to a built-in
//! module's node and the instances of its child block.

use std::rc::Rc;

use crate::diag::Span;
use crate::eval::builtin_modules::{Builtin, Kind, MODULES};
use crate::eval::builtins::Arg;
use crate::eval::frame::{Collected, Frame, reuse_frame, tagged};
use crate::eval::interp::{Interp, Res};
use crate::eval::limits::MAX_FOR_MODULE_RANGE;
use crate::eval::node::{Node, NodeKind, Tags};
use crate::syntax::ast::*;

/// A group node of `children`.
pub(super) fn group(children: Vec<Node>, span: Span) -> Node {
    Node::new(NodeKind::Group, children, span)
}

/// A built-in's child block whose assignments are evaluated: see
/// `Interp::prepare_builtin_children`.
struct PreparedChildren<'p> {
    enter: smallvec::SmallVec<[Rc<Frame<'p>>; 2]>,
    env: Rc<Frame<'p>>,
    instances: Instances<'p>,
}

/// A child block's instances: none, the one statement itself, or a collected scope's.
enum Instances<'p> {
    None,
    One(&'p Instance, Span, usize),
    Collected(Rc<Collected<'p>>),
}

impl<'p> Instances<'p> {
    fn get(&self, i: usize) -> Option<(&'p Instance, Span, usize)> {
        match self {
            Instances::None => None,
            Instances::One(inst, span, f) => (i == 0).then_some((*inst, *span, *f)),
            Instances::Collected(c) => c.instances.get(i).copied(),
        }
    }

    fn len(&self) -> usize {
        match self {
            Instances::None => 0,
            Instances::One(..) => 1,
            Instances::Collected(c) => c.instances.len(),
        }
    }
}

impl<'p> Interp<'p> {
    /// One module instantiation (with its modifiers) in `frame`.
    pub(crate) fn instance(
        &mut self,
        inst: &'p Instance,
        span: Span,
        frame: &Rc<Frame<'p>>,
        file: usize,
    ) -> Res<Option<Node>> {
        // Module recursion nests deeply: continue on a new stack segment when this one runs low
        // (checked every fourth nested instance, which take far less than the red zone).
        self.depth += 1;
        let r = if self.depth.is_multiple_of(4) {
            stacker::maybe_grow(256 * 1024, 8 * 1024 * 1024, || {
                self.instance_inner(inst, span, frame, file)
            })
        } else {
            self.instance_inner(inst, span, frame, file)
        };
        self.depth -= 1;
        r
    }

    fn instance_inner(
        &mut self,
        inst: &'p Instance,
        span: Span,
        frame: &Rc<Frame<'p>>,
        file: usize,
    ) -> Res<Option<Node>> {
        let mut tags = Tags::default();
        for m in inst.modifiers.iter() {
            match m {
                Modifier::Root => {
                    tags.root = true;
                    self.saw_root = true;
                }
                Modifier::Highlight => tags.highlight = true,
                Modifier::Background => tags.background = true,
                Modifier::Disable => return Ok(None),
            }
        }
        let node = match &inst.kind {
            InstanceKind::If {
                cond,
                then,
                otherwise,
            } => {
                let branch = if self.expr(cond, frame)?.truthy() {
                    Some(then)
                } else {
                    otherwise.as_ref()
                };
                match branch {
                    Some(b) => match self.child_scope(b, frame, file) {
                        Ok(nodes) => Some(group(nodes, span)),
                        Err(abort) => {
                            self.trace("if", span);
                            return Err(abort);
                        }
                    },
                    None => None,
                }
            }
            InstanceKind::Call { name, args, .. } => {
                let node = match self.call_module(inst, span, frame, file) {
                    Ok(n) => n,
                    Err(abort) => {
                        self.trace(&name.name, span);
                        return Err(abort);
                    }
                };
                // OpenSCAD 2021.01 loses the modifier of `children(i)` with one index.
                if name.name == Builtin::Children.name()
                    && args.len() == 1
                    && node.is_some()
                    && self.last_children_single
                {
                    return Ok(node);
                }
                node
            }
        };
        if node.is_some() {
            self.count_node(span)?;
        }
        Ok(node.map(|mut n| {
            n.tags.root |= tags.root;
            n.tags.highlight |= tags.highlight;
            n.tags.background |= tags.background;
            n
        }))
    }

    /// A module call: a user module, a statement or a built-in module.
    fn call_module(
        &mut self,
        inst: &'p Instance,
        span: Span,
        frame: &Rc<Frame<'p>>,
        file: usize,
    ) -> Res<Option<Node>> {
        let InstanceKind::Call { name, args, child } = &inst.kind else {
            return Ok(None);
        };
        // Whether the program defines a module of this name anywhere, and which built-in the
        // name is, found once per call site: 1 user module, 2 neither user nor in the table,
        // 3 + k the built-in `MODULES[k]`.
        let cached = match inst.cache.0.get() {
            0 => {
                let c = if self.defines_module(&name.name) {
                    1
                } else {
                    Builtin::of(&name.name).map_or(2, |b| 3 + b as u8)
                };
                inst.cache.0.set(c);
                c
            }
            c => c,
        };
        if cached == 1
            && let Some(def) = self.find_module(&name.name, frame)
        {
            return self
                .user_module(def, args, child, span, frame, file)
                .map(Some);
        }
        let n = name.name.as_str();
        let info = match cached {
            3.. => &MODULES[usize::from(cached - 3)],
            _ => match Builtin::of(n) {
                Some(b) => b.module(),
                None => {
                    // Not a module: its arguments are evaluated (with what they print), then
                    // 2021.01 warns.
                    self.args(args, frame)?;
                    self.warn(format!("Ignoring unknown module '{n}'"), span);
                    return Ok(None);
                }
            },
        };
        match info.id {
            Builtin::Children => {
                let a = self.args(args, frame)?;
                return self.children(&a, span, frame);
            }
            Builtin::Echo => {
                let line = self.echo_line(args, frame)?;
                self.push_echo(line, span)?;
                return self.optional_group(child, frame, file, span);
            }
            Builtin::Assert => {
                self.assert(args, span, frame)?;
                return self.optional_group(child, frame, file, span);
            }
            Builtin::Let => {
                let f = frame.child_of(name);
                self.bind_sequential(args, &f)?;
                f.seal();
                self.stack.push(f.clone());
                let r = self.child_scope(child, &f, file);
                self.stack.pop();
                return Ok(Some(group(r?, span)));
            }
            Builtin::For | Builtin::IntersectionFor => {
                let kind = if info.id == Builtin::For {
                    NodeKind::Group
                } else {
                    NodeKind::Intersection
                };
                if self.compile
                    && let Some(nodes) = self.run_compiled_for(inst, span, frame, file)
                {
                    return Ok(Some(Node::new(kind, nodes, span)));
                }
                let mut nodes = Vec::new();
                self.for_module(args, child, frame, file, &mut nodes)?;
                return Ok(Some(Node::new(kind, nodes, span)));
            }
            _ => {}
        }
        if let Some(instead) = info.deprecated {
            // 2021.01 says so before it reads the arguments, with the place of the call.
            self.deprecated(
                &format!(
                    "The {n}() module will be removed in future releases. Use {instead} instead."
                ),
                span,
            );
        }
        let a = self.args(args, frame)?;
        // 2021.01's primitives warn about children before they read their arguments, and never
        // instantiate them; import(), surface(), text() and an extrusion of a file ignore them.
        if info.primitive() && !matches!(child.kind, StmtKind::Empty) {
            self.warn(format!("module {n}() does not support child modules"), span);
        }
        let leaf_by_name = info.leaf();
        // 2021.01's other built-ins evaluate their child block's assignments right after their
        // arguments, before they read them (`inst->scope.apply(evalctx)`); the instances come
        // last.
        let prepared = if leaf_by_name || info.params.is_none() {
            None
        } else {
            Some(self.prepare_builtin_children(child, &a, frame, file)?)
        };
        let kind = match self.builtin_module(info, &a, span) {
            Some(k) => k,
            None => {
                self.warn(format!("Ignoring unknown module '{n}'"), span);
                return Ok(None);
            }
        };
        // An extrusion of a file is a leaf too.
        let leaf = leaf_by_name
            || (info.kind == Kind::Extrusion
                && matches!(&kind, NodeKind::Other { args, .. } if args.starts_with("file = ")));
        if leaf {
            return Ok(Some(Node::new(kind, Vec::new(), span)));
        }
        let children = match prepared {
            Some(p) => self.instantiate_prepared(p)?,
            None => self.builtin_children(child, &a, frame, file)?,
        };
        Ok(Some(Node::new(kind, children, span)))
    }

    /// A built-in's child block with its assignments evaluated (see `call_module`): the frames to
    /// enter (the call's `$` arguments, the block's own scope) and its instances.
    fn prepare_builtin_children(
        &mut self,
        child: &'p Stmt,
        args: &[Arg],
        frame: &Rc<Frame<'p>>,
        file: usize,
    ) -> Res<PreparedChildren<'p>> {
        let mut enter = smallvec::SmallVec::new();
        let mut env = frame.clone();
        if matches!(child.kind, StmtKind::Empty) {
            return Ok(PreparedChildren {
                enter,
                env,
                instances: Instances::None,
            });
        }
        if args
            .iter()
            .any(|a| a.name.as_ref().is_some_and(|n| n.starts_with('$')))
        {
            // Only `$` names are bound here, so the frame is clean for ordinary lookups.
            let f = frame.child_with(tagged(child, 1));
            for a in args {
                if let Some(n) = &a.name
                    && n.starts_with('$')
                {
                    f.set(n, a.value.clone());
                }
            }
            f.seal();
            enter.push(f.clone());
            env = f;
        }
        if let StmtKind::Instance(i) = &child.kind {
            // One instance (the commonest child): nothing to collect.
            let instances = if i.modifiers.contains(&Modifier::Disable) {
                Instances::None
            } else {
                Instances::One(i, child.span, file)
            };
            return Ok(PreparedChildren {
                enter,
                env,
                instances,
            });
        }
        let c = self.collect(std::slice::from_ref(child), file);
        if !c.assignments.is_empty() {
            let scope = env.child_of(child);
            let depth = self.stack.len();
            for f in &enter {
                self.stack.push(f.clone());
            }
            self.stack.push(scope.clone());
            for (name, e) in &c.assignments {
                match self.expr(e, &scope) {
                    Ok(v) => scope.set(name, v),
                    Err(abort) => {
                        self.stack.truncate(depth);
                        return Err(abort);
                    }
                }
            }
            scope.seal();
            self.stack.truncate(depth);
            enter.push(scope.clone());
            env = scope;
        }
        Ok(PreparedChildren {
            enter,
            env,
            instances: Instances::Collected(c),
        })
    }

    /// The instances of a prepared child block, in its frames.
    fn instantiate_prepared(&mut self, p: PreparedChildren<'p>) -> Res<Vec<Node>> {
        let depth = self.stack.len();
        for f in &p.enter {
            self.stack.push(f.clone());
        }
        let mut nodes = Vec::with_capacity(p.instances.len());
        let mut r = Ok(());
        for k in 0..p.instances.len() {
            let Some((inst, span, f)) = p.instances.get(k) else {
                break;
            };
            match self.instance(inst, span, &p.env, f) {
                Ok(Some(n)) => nodes.push(n),
                Ok(None) => {}
                Err(e) => {
                    r = Err(e);
                    break;
                }
            }
        }
        self.stack.truncate(depth);
        r.map(|()| nodes)
    }

    /// The children of a built-in module: its child block below the caller's frame, which also
    /// sees the call's `$` arguments.
    fn builtin_children(
        &mut self,
        child: &'p Stmt,
        args: &[Arg],
        frame: &Rc<Frame<'p>>,
        file: usize,
    ) -> Res<Vec<Node>> {
        let p = self.prepare_builtin_children(child, args, frame, file)?;
        self.instantiate_prepared(p)
    }

    /// The child block of `echo` or `assert` as a group, if there is one.
    fn optional_group(
        &mut self,
        child: &'p Stmt,
        frame: &Rc<Frame<'p>>,
        file: usize,
        span: Span,
    ) -> Res<Option<Node>> {
        if matches!(child.kind, StmtKind::Empty) {
            return Ok(None);
        }
        Ok(Some(group(self.child_scope(child, frame, file)?, span)))
    }

    /// The `for` module's iterations: each variable's list in turn, the child block's nodes
    /// appended to `out`.
    fn for_module(
        &mut self,
        args: &'p [Argument],
        child: &'p Stmt,
        frame: &Rc<Frame<'p>>,
        file: usize,
        out: &mut Vec<Node>,
    ) -> Res<()> {
        let Some((first, rest)) = args.split_first() else {
            return Ok(());
        };
        let list = self.expr(&first.value, frame)?;
        let items = self.iteration(&list, first.value.span, MAX_FOR_MODULE_RANGE);
        let layout = first as *const Argument as usize;
        let mut reused = frame.child_with(layout);
        if rest.is_empty() {
            // Most bodies make one node an iteration.
            out.reserve(items.len());
        }
        for k in 0..items.len() {
            self.step(1, first.value.span)?;
            let v = items.get(k);
            if rest.is_empty() {
                reused = reuse_frame(reused, frame, layout);
                let f = reused.clone();
                if let Some(n) = &first.name {
                    f.set(&n.name, v);
                }
                f.seal();
                self.stack.push(f.clone());
                let r = self.child_scope_into(child, &f, file, out);
                self.stack.pop();
                r?;
                continue;
            }
            let f = frame.child_with(layout);
            if let Some(n) = &first.name {
                f.set(&n.name, v);
            }
            f.seal();
            self.stack.push(f.clone());
            let r = self.for_module(rest, child, &f, file, out);
            self.stack.pop();
            r?;
        }
        Ok(())
    }
}
