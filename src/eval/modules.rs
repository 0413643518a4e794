//! Module instantiation: user modules, `children()`, control-flow modules and the built-in
//! primitives, transforms and operations, each with OpenSCAD 2021.01's argument handling.

use std::path::Path;
use std::rc::Rc;

use smallvec::SmallVec;

use super::builtins::Arg;
use super::builtins::{cos_degrees as cos_deg, sin_degrees as sin_deg};
use super::color::parse_color;
use super::interp::{Children, Frame, Interp, MAX_CALL_DEPTH, Res};
use super::node::{Fragments, IDENTITY, Matrix, Node, NodeKind, Tags, int, write_number_g};
use super::value::Value;
use crate::diag::Span;
use crate::syntax::ast::*;

/// Arguments of a built-in module bound to its positional parameter names.
struct Bound<'a> {
    /// (name, value) of each argument, a later one of a name replacing an earlier one.
    named: SmallVec<[(&'a str, &'a Value); 6]>,
}

impl<'a> Bound<'a> {
    fn new(args: &'a [Arg], positional: &[&'static str]) -> Bound<'a> {
        let mut named: SmallVec<[(&'a str, &'a Value); 6]> = SmallVec::new();
        let mut pos = 0;
        for a in args {
            let key: &'a str = match &a.name {
                Some(n) => n.as_str(),
                None => {
                    let Some(p) = positional.get(pos) else {
                        pos += 1;
                        continue;
                    };
                    pos += 1;
                    p
                }
            };
            match named.iter_mut().find(|(n, _)| *n == key) {
                Some(slot) => slot.1 = &a.value,
                None => named.push((key, &a.value)),
            }
        }
        Bound { named }
    }

    fn get(&self, name: &str) -> Value {
        self.named
            .iter()
            .find(|(n, _)| *n == name)
            .map(|(_, v)| (*v).clone())
            .unwrap_or(Value::Undef)
    }

    fn num(&self, name: &str) -> Option<f64> {
        self.get(name).as_number()
    }

    fn bool_or(&self, name: &str, default: bool) -> bool {
        match self.get(name) {
            Value::Bool(b) => b,
            _ => default,
        }
    }
}

/// Every parameter name a built-in module accepts in OpenSCAD 2021.01 (named arguments not in
/// the list get "variable x not specified as parameter").
fn builtin_params(name: &str) -> Option<&'static [&'static str]> {
    Some(match name {
        "group" | "union" | "difference" | "intersection" | "hull" => &[],
        "cube" => &["size", "center"],
        "sphere" => &["r", "d"],
        "cylinder" => &["h", "r1", "r2", "center", "r", "d", "d1", "d2"],
        "polyhedron" => &["points", "faces", "convexity", "triangles"],
        "translate" | "scale" | "mirror" => &["v"],
        "rotate" => &["a", "v"],
        "multmatrix" => &["m"],
        "color" => &["c", "alpha"],
        "render" | "minkowski" => &["convexity"],
        "resize" => &["newsize", "auto", "convexity"],
        "square" => &["size", "center"],
        "circle" => &["r", "d"],
        "polygon" => &["points", "paths", "convexity"],
        "linear_extrude" => &[
            "file",
            "layer",
            "height",
            "origin",
            "scale",
            "center",
            "twist",
            "slices",
            "convexity",
        ],
        "rotate_extrude" => &["file", "layer", "origin", "scale", "convexity", "angle"],
        "projection" => &["cut", "convexity"],
        "offset" => &["r", "delta", "chamfer"],
        "text" => &[
            "text",
            "size",
            "font",
            "direction",
            "language",
            "script",
            "halign",
            "valign",
            "spacing",
        ],
        "import" => &[
            "file",
            "layer",
            "convexity",
            "origin",
            "scale",
            "width",
            "height",
            "filename",
            "layername",
            "center",
            "dpi",
        ],
        "surface" => &["file", "center", "convexity", "invert"],
        _ => return None,
    })
}

fn vec_of_numbers(v: &Value) -> Option<Vec<f64>> {
    let items = v.as_vector()?;
    items.iter().map(Value::as_number).collect()
}

fn group(children: Vec<Node>, span: Span) -> Node {
    Node::new(NodeKind::Group, children, span)
}

fn translation(v: [f64; 3]) -> Matrix {
    let mut m = IDENTITY;
    m[0][3] = v[0];
    m[1][3] = v[1];
    m[2][3] = v[2];
    m
}

fn mat3(m3: [[f64; 3]; 3]) -> Matrix {
    let mut m = IDENTITY;
    for i in 0..3 {
        for j in 0..3 {
            m[i][j] = m3[i][j];
        }
    }
    m
}

/// What OpenSCAD's `node->matrix.rotate(M)` makes of the 3x3 rotation `M`: the identity times
/// `M` (Eigen's product, every term summed), so a NaN anywhere in a column of `M` fills that
/// column, and a zero's sign is that of the sum of the zero terms.
fn rotated_identity(m3: [[f64; 3]; 3]) -> Matrix {
    let mut out = [[0.0; 3]; 3];
    for (i, row) in out.iter_mut().enumerate() {
        let unit = |k: usize| if k == i { 1.0 } else { 0.0 };
        for (j, e) in row.iter_mut().enumerate() {
            *e = unit(0) * m3[0][j] + unit(1) * m3[1][j] + unit(2) * m3[2][j];
        }
    }
    mat3(out)
}

/// `rotate([x, y, z])` as 2021.01 builds it: about X, then Y, then Z, from the product Rz·Ry·Rx
/// written out term by term, its sines and cosines taken even of a NaN or infinite angle (they
/// are NaN then). An element that is not a number keeps the angle read before it (2021.01 reads
/// z, y, x into one variable, starting at 0); a missing z or y is 0.
fn rotation_xyz(items: &[Value]) -> Matrix {
    let (mut sx, mut sy, mut sz) = (0.0, 0.0, 0.0);
    let (mut cx, mut cy, mut cz) = (1.0, 1.0, 1.0);
    let n = items.len();
    if n > 0 {
        let mut a = 0.0;
        let mut read = |i: usize| {
            if let Some(x) = items[i].as_number() {
                a = x;
            }
            (sin_deg(a), cos_deg(a))
        };
        if n >= 3 {
            (sz, cz) = read(2);
        }
        if n >= 2 {
            (sy, cy) = read(1);
        }
        (sx, cx) = read(0);
    }
    rotated_identity([
        [cy * cz, cz * sx * sy - cx * sz, cx * cz * sy + sx * sz],
        [cy * sz, cx * cz + sx * sy * sz, -cz * sx + cx * sy * sz],
        [-sy, cy * sx, cx * cy],
    ])
}

/// `rotate(a, v)`: `a` degrees about the axis `v`, dividing by |v| as little as possible (as
/// OpenSCAD's `angle_axis_degrees`); a zero or NaN axis gives the identity.
fn rotation_axis(a: f64, v: [f64; 3]) -> Matrix {
    let s = sin_deg(a);
    let c = cos_deg(a);
    let m = v[0] * v[0] + v[1] * v[1] + v[2] * v[2];
    if m.is_nan() || m <= 0.0 {
        return rotated_identity([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]);
    }
    let k = (1.0 - c) / m;
    let cv = [v[0] * k, v[1] * k, v[2] * k];
    let n = m.sqrt();
    let us = [v[0] / n * s, v[1] / n * s, v[2] / n * s];
    rotated_identity([
        [cv[0] * v[0] + c, cv[1] * v[0] - us[2], cv[2] * v[0] + us[1]],
        [cv[0] * v[1] + us[2], cv[1] * v[1] + c, cv[2] * v[1] - us[0]],
        [cv[0] * v[2] - us[1], cv[1] * v[2] + us[0], cv[2] * v[2] + c],
    ])
}

/// The axis `rotate(a, v)` uses, read as 2021.01's `getVec3(x, y, z, 0)` reads it into
/// (0, 0, 1): two numbers are x and y with z = 0 (two other values leave x and y, z is 0), three
/// are read in order up to the first that is not a number; anything else leaves the default.
/// The flag says whether the conversion succeeded.
fn rotation_axis_of(v: &Value) -> ([f64; 3], bool) {
    let mut axis = [0.0, 0.0, 1.0];
    let Some(items) = v.as_vector() else {
        return (axis, false);
    };
    match items.len() {
        2 => {
            if let (Some(x), Some(y)) = (items[0].as_number(), items[1].as_number()) {
                axis[0] = x;
                axis[1] = y;
            }
            axis[2] = 0.0;
            (axis, true)
        }
        3 => {
            for (i, item) in items.iter().enumerate() {
                match item.as_number() {
                    Some(x) => axis[i] = x,
                    None => return (axis, false),
                }
            }
            (axis, true)
        }
        _ => (axis, false),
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
        // Module recursion nests deeply: continue on a new stack segment when this one runs low.
        stacker::maybe_grow(256 * 1024, 8 * 1024 * 1024, || {
            self.instance_inner(inst, span, frame, file)
        })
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
                if name.name == "children"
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
        // Whether the program defines a module of this name anywhere, found once per call site.
        let user = match inst.cache.0.get() {
            0 => {
                let u = self.defines_module(&name.name);
                inst.cache.0.set(if u { 2 } else { 1 });
                u
            }
            c => c == 2,
        };
        if user && let Some(def) = self.find_module(&name.name, frame) {
            let a = self.args(args, frame)?;
            return self.user_module(def, a, child, span, frame, file).map(Some);
        }
        let n = name.name.as_str();
        match n {
            "children" => {
                let a = self.args(args, frame)?;
                return self.children(&a, span, frame);
            }
            "echo" => {
                let line = self.echo_line(args, frame)?;
                self.log.push(line);
                return self.optional_group(child, frame, file, span);
            }
            "assert" => {
                self.assert(args, span, frame)?;
                return self.optional_group(child, frame, file, span);
            }
            "let" => {
                let f = frame.child_of(name);
                self.bind_sequential(args, &f)?;
                f.seal();
                self.stack.push(f.clone());
                let r = self.child_scope(child, &f, file);
                self.stack.pop();
                return Ok(Some(group(r?, span)));
            }
            "for" | "intersection_for" => {
                let mut nodes = Vec::new();
                self.for_module(args, child, frame, file, &mut nodes)?;
                let kind = if n == "for" {
                    NodeKind::Group
                } else {
                    NodeKind::Intersection
                };
                return Ok(Some(Node::new(kind, nodes, span)));
            }
            _ => {}
        }
        let a = self.args(args, frame)?;
        let kind = match self.builtin_module(n, &a, span) {
            Some(k) => k,
            None => {
                self.warn(format!("Ignoring unknown module '{n}'"), span);
                return Ok(None);
            }
        };
        let leaf = matches!(
            kind,
            NodeKind::Cube { .. }
                | NodeKind::Sphere { .. }
                | NodeKind::Cylinder { .. }
                | NodeKind::Polyhedron { .. }
        ) || matches!(
            kind,
            NodeKind::Other {
                name: "square" | "circle" | "polygon" | "text" | "import" | "surface",
                ..
            }
        );
        if leaf {
            if !matches!(child.kind, StmtKind::Empty) {
                self.warn(format!("module {n}() does not support child modules"), span);
            }
            return Ok(Some(Node::new(kind, Vec::new(), span)));
        }
        let children = self.builtin_children(child, &a, frame, file)?;
        Ok(Some(Node::new(kind, children, span)))
    }

    /// The children of a built-in module: a scope below the caller's frame that also sees the
    /// call's `$` arguments.
    fn builtin_children(
        &mut self,
        child: &'p Stmt,
        args: &[Arg],
        frame: &Rc<Frame<'p>>,
        file: usize,
    ) -> Res<Vec<Node>> {
        if matches!(child.kind, StmtKind::Empty) {
            return Ok(Vec::new());
        }
        if !args
            .iter()
            .any(|a| a.name.as_ref().is_some_and(|n| n.starts_with('$')))
        {
            return self.child_scope(child, frame, file);
        }
        // Only `$` names are bound here, so the frame is clean for ordinary lookups.
        let f = frame.child_with(super::interp::tagged(child, 1));
        for a in args {
            if let Some(n) = &a.name
                && n.starts_with('$')
            {
                f.set(n, a.value.clone());
            }
        }
        f.seal();
        self.stack.push(f.clone());
        let r = self.child_scope(child, &f, file);
        self.stack.pop();
        r
    }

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
        let items = self.iteration(&list, first.value.span, super::interp::MAX_FOR_MODULE_RANGE);
        let layout = first as *const Argument as usize;
        let mut reused = frame.child_with(layout);
        for k in 0..items.len() {
            self.step(1, first.value.span)?;
            let v = items.get(k);
            if rest.is_empty() {
                reused = self.reuse_frame(reused, frame, layout);
                let f = reused.clone();
                if let Some(n) = &first.name {
                    f.set(&n.name, v);
                }
                f.seal();
                self.stack.push(f.clone());
                let r = self.child_scope(child, &f, file);
                self.stack.pop();
                out.extend(r?);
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

    fn user_module(
        &mut self,
        def: super::interp::Def<'p, ModuleDef>,
        args: Vec<Arg>,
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
        let children = Children {
            stmt: child,
            env: caller.clone(),
            file,
        };
        let n_children = self
            .collect(std::slice::from_ref(child), file)
            .instances
            .len();
        let layout = def.def as *const ModuleDef as usize;
        let mframe = Frame::with_children(Some(denv.clone()), def.file, layout, Some(children));
        self.bind_params(&def.def.params, &args, &denv, span, &mframe)?;
        self.stack.push(mframe.clone());
        self.modules.push(def.def.name.name.clone());
        mframe.set_module_info(n_children, self.modules.len());
        self.warn_parameter_literals(def.def, def.file);
        let body = mframe.child_of(&*def.def.body);
        self.stack.push(body.clone());
        let r = self.scope(std::slice::from_ref(&*def.def.body), &body, def.file);
        self.stack.pop();
        self.modules.pop();
        self.stack.pop();
        Ok(group(r?, span))
    }

    /// A path written in the code of `span`'s file, as OpenSCAD prints it: relative to the main
    /// file's folder.
    fn relative_to_main(&self, file: &str, span: Span) -> String {
        if file.is_empty() || Path::new(file).is_absolute() {
            return file.to_string();
        }
        let dir = self.source_dir(span);
        let main = self.main_dir();
        if dir == main {
            return file.to_string();
        }
        super::load::display_name(&main, &dir.join(file))
    }

    /// The modification time (seconds) of a file named relative to the code's file, or 0.
    fn timestamp(&self, file: &str, span: Span) -> u64 {
        let dir = self.source_dir(span);
        if file.is_empty() {
            return 0;
        }
        std::fs::metadata(dir.join(file))
            .ok()
            .filter(|m| m.is_file())
            .and_then(|m| m.modified().ok())
            .and_then(|t| t.duration_since(std::time::UNIX_EPOCH).ok())
            .map_or(0, |d| d.as_secs())
    }

    /// OpenSCAD warns, at each call, when a module body assigns a literal to a parameter.
    fn warn_parameter_literals(&mut self, def: &'p ModuleDef, file: usize) {
        let c = self.collect(std::slice::from_ref(&*def.body), file);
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
    fn children(&mut self, args: &[Arg], span: Span, frame: &Rc<Frame<'p>>) -> Res<Option<Node>> {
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
        // The children's scope: its assignments, evaluated below the caller's frame.
        let scope = ch.env.child_with(super::interp::tagged(ch.stmt, 2));
        self.stack.push(scope.clone());
        let r = (|| -> Res<Option<Node>> {
            for (name, e) in &collected.assignments {
                let v = self.expr(e, &scope)?;
                scope.set(name, v);
            }
            scope.seal();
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
                            super::value::fmt_number(i)
                        ));
                        return Ok(None);
                    }
                    if i >= count as f64 || i.is_nan() {
                        self.warn_plain(format!(
                            "Children index ({}) out of bounds ({count} children)",
                            super::value::fmt_number(i)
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
                                super::value::fmt_number(i)
                            )),
                            Some(i) => self.warn_plain(format!(
                                "Children index ({}) out of bounds ({count} children)",
                                super::value::fmt_number(i)
                            )),
                            None => {}
                        }
                    }
                    Ok(Some(group(nodes, span)))
                }
                Some(Value::Range(r)) => {
                    let mut nodes = Vec::new();
                    let n = super::interp::range_len(r);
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
                                super::value::fmt_number(i)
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
        self.stack.pop();
        r
    }

    /// The value of `$name`: a `$` argument of the call, else the dynamic binding.
    fn special(&mut self, name: &str, args: &[Arg]) -> Value {
        if let Some(a) = args.iter().rev().find(|a| a.name.as_deref() == Some(name)) {
            return a.value.clone();
        }
        let root = self.stack[0].clone();
        self.lookup_special(name, &root)
    }

    /// `$fn`, `$fa`, `$fs` as a module call sees them: its own `$` arguments, else the dynamic
    /// bindings. Without `$` arguments the dynamic values are reused from the last call unless
    /// a `$` binding changed or a frame with one entered or left the stack since
    /// ([`super::interp::dollar_epoch`]).
    fn fragment_values(&mut self, args: &[Arg]) -> [Value; 3] {
        let own = args
            .iter()
            .any(|a| a.name.as_ref().is_some_and(|n| n.starts_with('$')));
        let epoch = super::interp::dollar_epoch();
        if !own
            && let Some((e, v)) = &self.fragments_cache
            && *e == epoch
        {
            return v.clone();
        }
        let v = [
            self.special("$fn", args),
            self.special("$fa", args),
            self.special("$fs", args),
        ];
        if !own {
            self.fragments_cache = Some((epoch, v.clone()));
        }
        v
    }

    fn fragments(&mut self, args: &[Arg]) -> Fragments {
        let [fn_, fa, fs] = self.fragment_values(args);
        Fragments {
            fn_: fn_.as_number().unwrap_or(0.0),
            fa: fa.as_number().unwrap_or(12.0),
            fs: fs.as_number().unwrap_or(2.0),
        }
    }

    fn primitive_fragments(&mut self, args: &[Arg], span: Span) -> Fragments {
        const F_MINIMUM: f64 = 0.01;
        let [fn_, fa, fs] = self.fragment_values(args);
        let mut f = Fragments {
            fn_: fn_.as_number().unwrap_or(0.0),
            fs: fs.as_number().unwrap_or(0.0),
            fa: fa.as_number().unwrap_or(0.0),
        };
        if f.fs < F_MINIMUM {
            self.warn("$fs too small - clamping to 0.010000", span);
            f.fs = F_MINIMUM;
        }
        if f.fa < F_MINIMUM {
            self.warn("$fa too small - clamping to 0.010000", span);
            f.fa = F_MINIMUM;
        }
        f
    }

    /// A radius from `d`/`r` (diameter wins, with OpenSCAD's warning if both are given).
    fn radius(&mut self, b: &Bound, d: &str, r: &str, span: Span) -> Option<f64> {
        let dv = b.num(d);
        let rv = b.num(r);
        match (dv, rv) {
            (Some(dv), Some(_)) => {
                self.warn(
                    format!("Ignoring radius variable '{r}' as diameter '{d}' is defined too."),
                    span,
                );
                Some(dv / 2.0)
            }
            (Some(dv), None) => Some(dv / 2.0),
            (None, rv) => rv,
        }
    }

    fn builtin_module(&mut self, name: &str, a: &[Arg], span: Span) -> Option<NodeKind> {
        if let Some(known) = builtin_params(name) {
            let mut seen: Vec<&str> = Vec::new();
            for arg in a {
                let Some(n) = &arg.name else { continue };
                if !n.starts_with('$') && !known.contains(&n.as_str()) {
                    self.warn(format!("variable {n} not specified as parameter"), span);
                } else if seen.contains(&n.as_str()) {
                    self.warn(format!("argument {n} supplied more than once"), span);
                }
                seen.push(n);
            }
        }
        Some(match name {
            "group" => NodeKind::Group,
            "union" => NodeKind::Union,
            "difference" => NodeKind::Difference,
            "intersection" => NodeKind::Intersection,
            "cube" => {
                self.primitive_fragments(a, span);
                let b = Bound::new(a, &["size", "center"]);
                let size = match b.get("size") {
                    Value::Number(s) => [s; 3],
                    Value::Undef => [1.0; 3],
                    v => match vec_of_numbers(&v) {
                        Some(s) if s.len() == 3 => [s[0], s[1], s[2]],
                        _ => {
                            self.warn(
                                format!(
                                    "Unable to convert cube(size={}, ...) parameter to a number or a vec3 of numbers",
                                    v.repr()
                                ),
                                span,
                            );
                            [1.0; 3]
                        }
                    },
                };
                NodeKind::Cube {
                    size,
                    center: b.bool_or("center", false),
                }
            }
            "sphere" => {
                let frag = self.primitive_fragments(a, span);
                let b = Bound::new(a, &["r"]);
                let r = self.radius(&b, "d", "r", span).unwrap_or(1.0);
                NodeKind::Sphere { r, frag }
            }
            "cylinder" => {
                let frag = self.primitive_fragments(a, span);
                let b = Bound::new(a, &["h", "r1", "r2", "center"]);
                let r = self.radius(&b, "d", "r", span);
                let r1 = self.radius(&b, "d1", "r1", span);
                let r2 = self.radius(&b, "d2", "r2", span);
                if r.is_some() && (r1.is_some() || r2.is_some()) {
                    self.warn("Cylinder parameters ambiguous", span);
                }
                let mut rr1 = 1.0;
                let mut rr2 = 1.0;
                if let Some(r) = r {
                    rr1 = r;
                    rr2 = r;
                }
                if let Some(r1) = r1 {
                    rr1 = r1;
                }
                if let Some(r2) = r2 {
                    rr2 = r2;
                }
                NodeKind::Cylinder {
                    h: b.num("h").unwrap_or(1.0),
                    r1: rr1,
                    r2: rr2,
                    center: b.bool_or("center", false),
                    frag,
                }
            }
            "polyhedron" => {
                self.primitive_fragments(a, span);
                let b = Bound::new(a, &["points", "faces", "convexity", "triangles"]);
                let mut faces = b.get("faces");
                if faces.is_undef() {
                    let t = b.get("triangles");
                    if !t.is_undef() {
                        self.warn_plain("DEPRECATED: polyhedron(triangles=[]) will be removed in future releases. Use polyhedron(faces=[]) instead.");
                        faces = t;
                    }
                }
                NodeKind::Polyhedron {
                    points: b.get("points"),
                    faces,
                    convexity: b.num("convexity").unwrap_or(1.0),
                }
            }
            "translate" => {
                let b = Bound::new(a, &["v"]);
                let vv = b.get("v");
                let v = vec_of_numbers(&vv).unwrap_or_default();
                if !(2..=3).contains(&v.len()) {
                    self.warn(
                        format!(
                            "Unable to convert translate({}) parameter to a vec3 or vec2 of numbers",
                            vv.repr()
                        ),
                        span,
                    );
                }
                let t = [
                    v.first().copied().unwrap_or(0.0),
                    v.get(1).copied().unwrap_or(0.0),
                    v.get(2).copied().unwrap_or(0.0),
                ];
                NodeKind::Transform(Box::new(if v.len() >= 2 {
                    translation(t)
                } else {
                    IDENTITY
                }))
            }
            "rotate" => {
                // As 2021.01's TransformModule: a vector `a` is [x, y, z] angles (and `v` is
                // ignored); anything else is an angle about `v`, 0 if it is not a finite number.
                let b = Bound::new(a, &["a", "v"]);
                let av = b.get("a");
                let vv = b.get("v");
                let m = if let Value::Vector(items) = &av {
                    let ok = items.len() <= 3
                        && items
                            .iter()
                            .all(|x| x.as_number().is_some_and(f64::is_finite));
                    let warning = match (ok, vv.is_undef()) {
                        (true, true) => None,
                        (true, false) => Some(format!(
                            "When parameter a is supplied as vector, v is ignored rotate(a={}, v={})",
                            av.repr(),
                            vv.repr()
                        )),
                        (false, true) => Some(format!(
                            "Problem converting rotate(a={}) parameter",
                            av.repr()
                        )),
                        (false, false) => Some(format!(
                            "Problem converting rotate(a={}, v={}) parameter",
                            av.repr(),
                            vv.repr()
                        )),
                    };
                    if let Some(w) = warning {
                        self.warn(w, span);
                    }
                    rotation_xyz(items)
                } else {
                    let angle = av.as_number().filter(|x| x.is_finite());
                    let (axis, axis_ok) = rotation_axis_of(&vv);
                    let warning = if !vv.is_undef() && !axis_ok {
                        Some(match angle {
                            Some(_) => {
                                format!("Problem converting rotate(..., v={}) parameter", vv.repr())
                            }
                            None => format!(
                                "Problem converting rotate(a={}, v={}) parameter",
                                av.repr(),
                                vv.repr()
                            ),
                        })
                    } else if angle.is_none() {
                        Some(format!(
                            "Problem converting rotate(a={}) parameter",
                            av.repr()
                        ))
                    } else {
                        None
                    };
                    if let Some(w) = warning {
                        self.warn(w, span);
                    }
                    rotation_axis(angle.unwrap_or(0.0), axis)
                };
                NodeKind::Transform(Box::new(m))
            }
            "scale" => {
                let b = Bound::new(a, &["v"]);
                let s = match b.get("v") {
                    Value::Number(s) => [s; 3],
                    v => {
                        let vv = v.clone();
                        let v = vec_of_numbers(&v).unwrap_or_default();
                        if !(2..=3).contains(&v.len()) {
                            self.warn(
                                format!(
                                    "Unable to convert scale({}) parameter to a number, a vec3 or vec2 of numbers or a number",
                                    vv.repr()
                                ),
                                span,
                            );
                        }
                        [
                            v.first().copied().unwrap_or(1.0),
                            v.get(1).copied().unwrap_or(1.0),
                            v.get(2).copied().unwrap_or(1.0),
                        ]
                    }
                };
                let mut m = IDENTITY;
                m[0][0] = s[0];
                m[1][1] = s[1];
                m[2][2] = s[2];
                NodeKind::Transform(Box::new(m))
            }
            "mirror" => {
                let b = Bound::new(a, &["v"]);
                let vv = b.get("v");
                let v = match vec_of_numbers(&vv) {
                    Some(v) if (2..=3).contains(&v.len()) => v,
                    _ => {
                        {
                            self.warn(
                                format!(
                                    "Unable to convert mirror({}) parameter to a vec3 or vec2 of numbers",
                                    vv.repr()
                                ),
                                span,
                            );
                        }
                        vec![1.0, 0.0, 0.0]
                    }
                };
                let (x, y, z) = (
                    v.first().copied().unwrap_or(0.0),
                    v.get(1).copied().unwrap_or(0.0),
                    v.get(2).copied().unwrap_or(0.0),
                );
                let l2 = x * x + y * y + z * z;
                if l2 == 0.0 || !l2.is_finite() {
                    NodeKind::Transform(Box::new(IDENTITY))
                } else {
                    // I - 2 v vᵀ / |v|² (no square root: exact zeros stay exact).
                    let v = [x, y, z];
                    let mut m3 = [[0.0; 3]; 3];
                    for (i, row) in m3.iter_mut().enumerate() {
                        for (j, e) in row.iter_mut().enumerate() {
                            let d = if i == j { 1.0 } else { 0.0 };
                            *e = d - 2.0 * v[i] * v[j] / l2;
                        }
                    }
                    NodeKind::Transform(Box::new(mat3(m3)))
                }
            }
            "multmatrix" => {
                let b = Bound::new(a, &["m"]);
                let mut m = IDENTITY;
                if let Some(rows) = b.get("m").as_vector() {
                    for (i, row) in rows.iter().take(4).enumerate() {
                        if let Some(cols) = row.as_vector() {
                            for (j, c) in cols.iter().take(4).enumerate() {
                                if let Some(x) = c.as_number() {
                                    m[i][j] = x;
                                }
                            }
                        }
                    }
                }
                if m[3][3] != 1.0 && m[3][3] != 0.0 && m[3][3].is_finite() {
                    let w = m[3][3];
                    for row in &mut m {
                        for x in row.iter_mut() {
                            *x /= w;
                        }
                    }
                }
                NodeKind::Transform(Box::new(m))
            }
            "color" => {
                let b = Bound::new(a, &["c", "alpha"]);
                let mut c = [-1.0, -1.0, -1.0, 1.0];
                match b.get("c") {
                    Value::Vector(items) => {
                        c = [1.0; 4];
                        for (i, v) in items.iter().take(4).enumerate() {
                            if let Some(x) = v.as_number() {
                                c[i] = x;
                            }
                        }
                    }
                    Value::String(s) => match parse_color(&s) {
                        Some(rgba) => c = rgba,
                        None => {
                            self.warn(format!("Unable to parse color \"{s}\""), span);
                            self.log
                                .push("Please see https://en.wikipedia.org/wiki/Web_colors".into());
                        }
                    },
                    _ => {}
                }
                if let Some(alpha) = b.num("alpha") {
                    c[3] = alpha;
                }
                NodeKind::Color(c)
            }
            "render" => {
                let b = Bound::new(a, &["convexity"]);
                let args = format!(
                    "convexity = {}",
                    super::node::int(b.num("convexity").unwrap_or(1.0))
                );
                NodeKind::Other {
                    name: "render",
                    args,
                }
            }
            "hull" => NodeKind::Other {
                name: "hull",
                args: String::new(),
            },
            "minkowski" => {
                let b = Bound::new(a, &["convexity"]);
                let args = format!("convexity = {}", int(b.num("convexity").unwrap_or(0.0)));
                NodeKind::Other {
                    name: "minkowski",
                    args,
                }
            }
            _ => return self.other_module(name, a, span),
        })
    }

    /// Modules this renderer keeps by name with OpenSCAD's printed arguments.
    fn other_module(&mut self, name: &str, a: &[Arg], span: Span) -> Option<NodeKind> {
        let mut out = String::new();
        let frag = |it: &mut Self, out: &mut String| {
            let f = it.fragments(a);
            super::node::fragments(out, &f);
        };
        let num = |out: &mut String, v: f64| write_number_g(out, v);
        let int = |out: &mut String, v: f64| out.push_str(&super::node::int(v).to_string());
        let name: &'static str = match name {
            "square" => {
                self.primitive_fragments(a, span);
                let b = Bound::new(a, &["size", "center"]);
                let size = match b.get("size") {
                    Value::Number(s) => [s, s],
                    v => match vec_of_numbers(&v) {
                        Some(s) if s.len() == 2 => [s[0], s[1]],
                        _ => [1.0, 1.0],
                    },
                };
                out.push_str("size = [");
                num(&mut out, size[0]);
                out.push_str(", ");
                num(&mut out, size[1]);
                out.push_str(&format!("], center = {}", b.bool_or("center", false)));
                "square"
            }
            "circle" => {
                let f = self.primitive_fragments(a, span);
                let b = Bound::new(a, &["r"]);
                let r = self.radius(&b, "d", "r", span).unwrap_or(1.0);
                super::node::fragments(&mut out, &f);
                out.push_str(", r = ");
                num(&mut out, r);
                "circle"
            }
            "polygon" => {
                self.primitive_fragments(a, span);
                let b = Bound::new(a, &["points", "paths", "convexity"]);
                out.push_str("points = ");
                b.get("points").write_repr(&mut out);
                out.push_str(", paths = ");
                b.get("paths").write_repr(&mut out);
                out.push_str(", convexity = ");
                int(&mut out, b.num("convexity").unwrap_or(1.0));
                "polygon"
            }
            "linear_extrude" => {
                let b = Bound::new(
                    a,
                    &["height", "center", "convexity", "twist", "slices", "scale"],
                );
                let height = b.num("height").unwrap_or(100.0);
                out.push_str("height = ");
                num(&mut out, height);
                out.push_str(&format!(
                    ", center = {}, convexity = ",
                    b.bool_or("center", false)
                ));
                int(&mut out, b.num("convexity").unwrap_or(1.0).max(1.0));
                let twist = b.num("twist").unwrap_or(0.0);
                if twist != 0.0 {
                    out.push_str(", twist = ");
                    num(&mut out, twist);
                }
                let slices = b.num("slices").filter(|&s| super::node::int(s) > 0);
                if let Some(sl) = slices {
                    out.push_str(", slices = ");
                    int(&mut out, sl);
                }
                let scale = match b.get("scale") {
                    Value::Number(s) => [s, s],
                    v => match vec_of_numbers(&v) {
                        Some(s) if s.len() >= 2 => [s[0], s[1]],
                        _ => [1.0, 1.0],
                    },
                };
                out.push_str(", scale = [");
                num(&mut out, scale[0]);
                out.push_str(", ");
                num(&mut out, scale[1]);
                out.push(']');
                if slices.is_none() {
                    out.push_str(", ");
                    frag(self, &mut out);
                }
                "linear_extrude"
            }
            "rotate_extrude" => {
                let b = Bound::new(a, &["angle", "convexity"]);
                out.push_str("angle = ");
                num(&mut out, b.num("angle").unwrap_or(360.0));
                out.push_str(", convexity = ");
                int(&mut out, b.num("convexity").unwrap_or(2.0));
                out.push_str(", ");
                frag(self, &mut out);
                "rotate_extrude"
            }
            "projection" => {
                let b = Bound::new(a, &["cut"]);
                out.push_str(&format!("cut = {}, convexity = ", b.bool_or("cut", false)));
                int(&mut out, b.num("convexity").unwrap_or(0.0));
                "projection"
            }
            "offset" => {
                // As 2021.01: a numeric r wins over a numeric delta; chamfer only if it is true.
                let b = Bound::new(a, &["r"]);
                if let Some(r) = b.num("r") {
                    out.push_str("r = ");
                    num(&mut out, r);
                } else if let Some(d) = b.num("delta") {
                    out.push_str("delta = ");
                    num(&mut out, d);
                    let chamfer = matches!(b.get("chamfer"), Value::Bool(true));
                    out.push_str(&format!(", chamfer = {chamfer}"));
                } else {
                    out.push_str("r = 1");
                }
                out.push_str(", ");
                frag(self, &mut out);
                "offset"
            }
            "resize" => {
                let b = Bound::new(a, &["newsize", "auto", "convexity"]);
                let mut size = [0.0; 3];
                match b.get("newsize") {
                    Value::Number(s) => size = [s.max(0.0); 3],
                    Value::Vector(ref items) if items.len() == 1 => {
                        size = [items[0].as_number().unwrap_or(0.0).max(0.0); 3]
                    }
                    v => {
                        if let Some(items) = v.as_vector() {
                            for (i, x) in items.iter().take(3).enumerate() {
                                size[i] = x.as_number().unwrap_or(0.0);
                            }
                        }
                    }
                }
                let mut auto = [false; 3];
                match b.get("auto") {
                    Value::Bool(t) => auto = [t; 3],
                    Value::Vector(items) => {
                        for (i, x) in items.iter().take(3).enumerate() {
                            auto[i] = x.truthy();
                        }
                    }
                    _ => {}
                }
                out.push_str("newsize = [");
                for (i, x) in size.iter().enumerate() {
                    if i > 0 {
                        out.push(',');
                    }
                    num(&mut out, *x);
                }
                out.push_str("], auto = [");
                for (i, x) in auto.iter().enumerate() {
                    if i > 0 {
                        out.push(',');
                    }
                    out.push(if *x { '1' } else { '0' });
                }
                out.push_str("], convexity = ");
                int(&mut out, b.num("convexity").unwrap_or(0.0));
                "resize"
            }
            "text" => {
                let b = Bound::new(a, &["text", "size", "font"]);
                let s = |v: Value, d: &str| match v {
                    Value::String(s) => s.to_string(),
                    _ => d.to_string(),
                };
                out.push_str(&format!("text = \"{}\", size = ", s(b.get("text"), "")));
                num(&mut out, b.num("size").unwrap_or(10.0));
                out.push_str(", spacing = ");
                num(&mut out, b.num("spacing").unwrap_or(1.0));
                // HarfBuzz guesses the script from the text: Latin letters give "Latn", digits
                // and symbols alone give none.
                let text = s(b.get("text"), "");
                let script = match b.get("script") {
                    Value::String(sc) => Some(sc.to_string()),
                    _ if text.chars().any(|c| c.is_ascii_alphabetic()) => Some("Latn".into()),
                    _ => None,
                };
                out.push_str(&format!(
                    ", font = \"{}\", direction = \"{}\", language = \"{}\", ",
                    s(b.get("font"), ""),
                    s(b.get("direction"), "ltr"),
                    s(b.get("language"), "en"),
                ));
                if let Some(sc) = script {
                    out.push_str(&format!("script = \"{sc}\", "));
                }
                out.push_str(&format!(
                    "halign = \"{}\", valign = \"{}\", ",
                    s(b.get("halign"), "left"),
                    s(b.get("valign"), "baseline"),
                ));
                frag(self, &mut out);
                "text"
            }
            "import" => {
                let b = Bound::new(a, &["file", "layer", "convexity", "origin", "scale"]);
                let file = match b.get("file") {
                    Value::String(f) => f.to_string(),
                    _ => String::new(),
                };
                let layer = match b.get("layer") {
                    Value::String(l) => l.to_string(),
                    _ => String::new(),
                };
                let origin = vec_of_numbers(&b.get("origin"))
                    .filter(|o| o.len() == 2)
                    .unwrap_or(vec![0.0, 0.0]);
                out.push_str(&format!(
                    "file = \"{}\", layer = \"{layer}\", origin = [",
                    self.relative_to_main(&file, span)
                ));
                num(&mut out, origin[0]);
                out.push_str(", ");
                num(&mut out, origin[1]);
                out.push(']');
                if file.to_ascii_lowercase().ends_with(".svg") {
                    out.push_str(&format!(
                        ", center = {}, dpi = ",
                        b.bool_or("center", false)
                    ));
                    num(&mut out, b.num("dpi").unwrap_or(72.0));
                }
                out.push_str(", scale = ");
                num(&mut out, b.num("scale").unwrap_or(1.0));
                out.push_str(", convexity = ");
                int(&mut out, b.num("convexity").unwrap_or(1.0));
                out.push_str(", ");
                frag(self, &mut out);
                out.push_str(&format!(", timestamp = {}", self.timestamp(&file, span)));
                "import"
            }
            "surface" => {
                let b = Bound::new(a, &["file", "center", "convexity"]);
                let file = match b.get("file") {
                    Value::String(f) => f.to_string(),
                    _ => String::new(),
                };
                out.push_str(&format!(
                    "file = \"{}\", center = {}, invert = {}, timestamp = {}",
                    self.relative_to_main(&file, span),
                    b.bool_or("center", false),
                    b.bool_or("invert", false),
                    self.timestamp(&file, span)
                ));
                "surface"
            }
            _ => return None,
        };
        Some(NodeKind::Other { name, args: out })
    }
}
