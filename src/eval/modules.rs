//! Module instantiation: user modules, `children()`, control-flow modules and the built-in
//! primitives, transforms and operations, each with OpenSCAD 2021.01's argument handling.

use std::path::Path;
use std::rc::Rc;

use smallvec::SmallVec;

use super::builtins::Arg;
use super::builtins::{cos_degrees as cos_deg, sin_degrees as sin_deg};
use super::call::CallArgs;
use super::color::parse_color;
use super::frame::{Children, Collected, Def, Frame, dollar_epoch, reuse_frame, tagged};
use super::interp::{Interp, Res};
use super::iteration::range_len;
use super::limits::{MAX_CALL_DEPTH, MAX_FOR_MODULE_RANGE};
use super::node::{Fragments, IDENTITY, Matrix, Node, NodeKind, Tags, write_number_g};
use super::value::Value;
use crate::diag::Span;
use crate::syntax::ast::*;

/// Arguments of a built-in module bound to its positional parameter names.
struct Bound<'a> {
    /// (key, name, value) of each argument, a later one of a name replacing an earlier one;
    /// the key is the name's length and first bytes (see [`short_key`]).
    named: SmallVec<[(u64, &'a str, &'a Value); 6]>,
}

/// A name's length and first 7 bytes in one word: names of up to 7 bytes are equal exactly
/// when their keys are.
#[inline]
fn short_key(name: &str) -> u64 {
    let b = name.as_bytes();
    let mut k = b.len().min(255) as u64;
    for (i, &c) in b.iter().take(7).enumerate() {
        k |= u64::from(c) << (8 * (i + 1));
    }
    k
}

impl<'a> Bound<'a> {
    fn new(args: &'a [Arg], positional: &[&'static str]) -> Bound<'a> {
        let mut named: SmallVec<[(u64, &'a str, &'a Value); 6]> = SmallVec::new();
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
            let k = short_key(key);
            match named.iter_mut().find(|(kk, n, _)| *kk == k && *n == key) {
                Some(slot) => slot.2 = &a.value,
                None => named.push((k, key, &a.value)),
            }
        }
        Bound { named }
    }

    fn get(&self, name: &str) -> Value {
        let k = short_key(name);
        self.named
            .iter()
            .find(|(kk, n, _)| *kk == k && (name.len() <= 7 || *n == name))
            .map(|(_, _, v)| (*v).clone())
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

/// The parameters of a built-in module as 2021.01 declares them: those a positional argument
/// binds to, in order, and those that only a named argument sets. `None` for the modules that do
/// not read their arguments at all (the CSG operations and `group`), which warn about nothing.
/// A built-in module's positional and named-only parameters (see [`builtin_params`]).
pub(crate) type Params = (&'static [&'static str], &'static [&'static str]);

fn builtin_params(name: &str) -> Option<Params> {
    Some(match name {
        "hull" => (&[], &[]),
        "cube" | "square" => (&["size", "center"], &[]),
        "sphere" | "circle" => (&["r"], &["d"]),
        "cylinder" => (&["h", "r1", "r2", "center"], &["r", "d", "d1", "d2"]),
        "polyhedron" => (&["points", "faces", "convexity"], &["triangles"]),
        "translate" | "scale" | "mirror" => (&["v"], &[]),
        "rotate" => (&["a", "v"], &[]),
        "multmatrix" => (&["m"], &[]),
        "color" => (&["c", "alpha"], &[]),
        "render" | "minkowski" => (&["convexity"], &[]),
        "resize" => (&["newsize", "auto", "convexity"], &[]),
        "polygon" => (&["points", "paths", "convexity"], &[]),
        "linear_extrude" | "dxf_linear_extrude" => (
            &[
                "file", "layer", "height", "origin", "scale", "center", "twist", "slices",
            ],
            &["convexity"],
        ),
        "rotate_extrude" | "dxf_rotate_extrude" => (
            &["file", "layer", "origin", "scale"],
            &["convexity", "angle"],
        ),
        "projection" => (&["cut"], &["convexity"]),
        "offset" => (&["r"], &["delta", "chamfer"]),
        "text" => (
            &["text", "size", "font"],
            &[
                "direction",
                "language",
                "script",
                "halign",
                "valign",
                "spacing",
            ],
        ),
        "import" | "import_stl" | "import_dxf" | "import_off" => (
            &["file", "layer", "convexity", "origin", "scale"],
            &["width", "height", "filename", "layername", "center", "dpi"],
        ),
        "surface" => (&["file", "center", "convexity"], &["invert"]),
        _ => return None,
    })
}

/// What `call_module` needs to know of a built-in module's name, found once per call site.
pub(crate) struct BuiltinInfo {
    pub(crate) name: &'static str,
    pub(crate) deprecated: Option<&'static str>,
    /// A primitive: warns about children, never instantiates them.
    pub(crate) primitive: bool,
    /// A leaf whatever its arguments (primitives, `text`, `import`, `surface`).
    pub(crate) leaf_by_name: bool,
    pub(crate) params: Option<Params>,
    /// Whether compiled code may instantiate it (`eval::compiled`): its only effects are
    /// warnings and a node. Not the statements (`children`, `echo`, `assert`, `let`, the
    /// loops), the file readers, the extrusions, `resize`, `text` or the deprecated names.
    pub(crate) compiles: bool,
}

/// Every built-in module name with its own handling (the names `call_module` and
/// `builtin_module` match), in a table that call sites index.
pub(crate) const BUILTIN_NAMES: [&str; 39] = [
    "children",
    "echo",
    "assert",
    "let",
    "for",
    "intersection_for",
    "group",
    "union",
    "difference",
    "intersection",
    "cube",
    "sphere",
    "cylinder",
    "polyhedron",
    "translate",
    "rotate",
    "scale",
    "mirror",
    "multmatrix",
    "color",
    "render",
    "hull",
    "minkowski",
    "square",
    "circle",
    "polygon",
    "linear_extrude",
    "rotate_extrude",
    "dxf_linear_extrude",
    "dxf_rotate_extrude",
    "projection",
    "offset",
    "resize",
    "text",
    "import",
    "import_stl",
    "import_dxf",
    "import_off",
    "surface",
];

impl BuiltinInfo {
    fn of(name: &'static str) -> BuiltinInfo {
        let primitive = matches!(
            name,
            "cube" | "sphere" | "cylinder" | "polyhedron" | "square" | "circle" | "polygon"
        );
        BuiltinInfo {
            name,
            deprecated: deprecated_module(name),
            primitive,
            leaf_by_name: primitive
                || matches!(
                    name,
                    "text" | "import" | "import_stl" | "import_dxf" | "import_off" | "surface"
                ),
            params: builtin_params(name),
            compiles: !name.is_empty()
                && deprecated_module(name).is_none()
                && !matches!(
                    name,
                    "children"
                        | "echo"
                        | "assert"
                        | "let"
                        | "for"
                        | "intersection_for"
                        | "linear_extrude"
                        | "rotate_extrude"
                        | "resize"
                        | "text"
                        | "import"
                        | "surface"
                ),
        }
    }

    /// The table of [`BUILTIN_NAMES`].
    pub(crate) fn table() -> &'static [BuiltinInfo] {
        static TABLE: std::sync::OnceLock<Vec<BuiltinInfo>> = std::sync::OnceLock::new();
        TABLE.get_or_init(|| BUILTIN_NAMES.iter().map(|n| BuiltinInfo::of(n)).collect())
    }
}

/// Whether a built-in module call with these argument names (`None` for a positional one)
/// draws one of `EvalContext::resolveArguments`' warnings (see `builtin_module`): a name that
/// is not a parameter, a name given twice, too many positional arguments. The names are the
/// call's text, so this is known before the call.
pub(crate) fn arguments_warn(params: Option<Params>, names: &[Option<&str>]) -> bool {
    let Some((pos, opt)) = params else {
        return false;
    };
    let mut resolved: SmallVec<[&str; 8]> = SmallVec::new();
    let mut posarg = 0;
    for n in names {
        match n {
            Some(n) => {
                if (!n.starts_with('$') && !pos.contains(n) && !opt.contains(n))
                    || resolved.contains(n)
                {
                    return true;
                }
                resolved.push(n);
            }
            None if posarg < pos.len() => {
                resolved.push(pos[posarg]);
                posarg += 1;
            }
            None => return true,
        }
    }
    false
}

/// The deprecated names of built-in modules in 2021.01, with what to use instead.
fn deprecated_module(name: &str) -> Option<&'static str> {
    Some(match name {
        "dxf_linear_extrude" => "linear_extrude()",
        "dxf_rotate_extrude" => "rotate_extrude()",
        "import_stl" | "import_dxf" | "import_off" => "import()",
        _ => return None,
    })
}

/// 2021.01's `Value::getVec2`: both elements of a two-element vector, if they are numbers
/// (finite ones with `finite`); nothing is read otherwise.
fn get_vec2(v: &Value, finite: bool) -> Option<[f64; 2]> {
    let items = v.as_vector().filter(|i| i.len() == 2)?;
    let x = items[0].as_number()?;
    let y = items[1].as_number()?;
    (!finite || (x.is_finite() && y.is_finite())).then_some([x, y])
}

/// 2021.01's `Value::getVec3(x, y, z)`: a three-element vector read in order into `out` up to
/// the first element that is not a number (the elements before it stay written).
fn get_vec3(v: &Value, out: &mut [f64; 3]) -> bool {
    let Some(items) = v.as_vector().filter(|i| i.len() == 3) else {
        return false;
    };
    for (slot, item) in out.iter_mut().zip(items.iter()) {
        match item.as_number() {
            Some(x) => *slot = x,
            None => return false,
        }
    }
    true
}

/// 2021.01's `Value::getVec3(x, y, z, default)`: as [`get_vec3`], and a two-element vector sets
/// z to `default` and x, y as [`get_vec2`] does, and counts as converted even if they are not
/// numbers.
fn get_vec3_or(v: &Value, out: &mut [f64; 3], default: f64) -> bool {
    if let Some(items) = v.as_vector()
        && items.len() == 2
    {
        if let Some([x, y]) = get_vec2(v, false) {
            out[0] = x;
            out[1] = y;
        }
        out[2] = default;
        return true;
    }
    get_vec3(v, out)
}

/// `static_cast<int>` of a double: truncated, and `INT_MIN` (what x86 gives) for a value that
/// does not fit or is not finite, which every caller treats as "not positive".
fn int_of(x: f64) -> i64 {
    if x.is_finite() && x.abs() < 2_147_483_648.0 {
        x as i64
    } else {
        i64::from(i32::MIN)
    }
}

/// [`int_of`] stored in an `unsigned int` (the convexity of `minkowski` and `resize`).
fn unsigned(x: f64) -> u32 {
    int_of(x) as i32 as u32
}

/// A finite number (`Value::getFiniteDouble`).
fn finite(v: &Value) -> Option<f64> {
    v.as_number().filter(|x| x.is_finite())
}

/// A string as 2021.01's `QuotedString` prints it: in double quotes, with `\t \n \r \" \\`
/// escaped.
fn quoted(out: &mut String, s: &str) {
    out.push('"');
    for c in s.chars() {
        match c {
            '\t' => out.push_str("\\t"),
            '\n' => out.push_str("\\n"),
            '\r' => out.push_str("\\r"),
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            c => out.push(c),
        }
    }
    out.push('"');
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
/// (0, 0, 1); the flag says whether the conversion succeeded.
fn rotation_axis_of(v: &Value) -> ([f64; 3], bool) {
    let mut axis = [0.0, 0.0, 1.0];
    let ok = get_vec3_or(v, &mut axis, 0.0);
    (axis, ok)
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
        // Whether the program defines a module of this name anywhere, and which built-in the
        // name is, found once per call site: 1 user module, 2 neither user nor in the table,
        // 3 + k the built-in `BUILTIN_NAMES[k]`.
        let cached = match inst.cache.0.get() {
            0 => {
                let c = if self.defines_module(&name.name) {
                    1
                } else {
                    BUILTIN_NAMES
                        .iter()
                        .position(|b| *b == name.name)
                        .map_or(2, |k| 3 + k as u8)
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
        let found;
        let info = match cached {
            3.. => &BuiltinInfo::table()[usize::from(cached - 3)],
            _ => {
                let known = BUILTIN_NAMES.iter().find(|b| **b == n);
                found = BuiltinInfo::of(known.copied().unwrap_or(""));
                &found
            }
        };
        match info.name {
            "children" => {
                let a = self.args(args, frame)?;
                return self.children(&a, span, frame);
            }
            "echo" => {
                let line = self.echo_line(args, frame)?;
                self.push_echo(line, span)?;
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
                if self.compile
                    && let Some(nodes) = self.run_compiled_for(inst, span, frame, file)
                {
                    let kind = if n == "for" {
                        NodeKind::Group
                    } else {
                        NodeKind::Intersection
                    };
                    return Ok(Some(Node::new(kind, nodes, span)));
                }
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
        let primitive = info.primitive;
        if primitive && !matches!(child.kind, StmtKind::Empty) {
            self.warn(format!("module {n}() does not support child modules"), span);
        }
        let leaf_by_name = info.leaf_by_name;
        // 2021.01's other built-ins evaluate their child block's assignments right after their
        // arguments, before they read them (`inst->scope.apply(evalctx)`); the instances come
        // last.
        let prepared = if leaf_by_name || info.params.is_none() {
            None
        } else {
            Some(self.prepare_builtin_children(child, &a, frame, file)?)
        };
        let kind = match self.builtin_module(n, info.params, &a, span) {
            Some(k) => k,
            None => {
                self.warn(format!("Ignoring unknown module '{n}'"), span);
                return Ok(None);
            }
        };
        let leaf = leaf_by_name
            || matches!(
                &kind,
                NodeKind::Other { name: "linear_extrude" | "rotate_extrude", args }
                    if args.starts_with("file = ")
            );
        if leaf {
            return Ok(Some(Node::new(kind, Vec::new(), span)));
        }
        let children = match prepared {
            Some(p) => self.instantiate_prepared(p)?,
            None => self.builtin_children(child, &a, frame, file)?,
        };
        Ok(Some(Node::new(kind, children, span)))
    }

    /// The children of a built-in module: a scope below the caller's frame that also sees the
    /// call's `$` arguments.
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

    fn user_module(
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
        if ch.own_frame {
            self.stack.pop();
        }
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
    /// ([`dollar_epoch`]).
    fn fragment_values(&mut self, args: &[Arg]) -> [Value; 3] {
        let own = args
            .iter()
            .any(|a| a.name.as_ref().is_some_and(|n| n.starts_with('$')));
        let epoch = dollar_epoch();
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
        // Without `$` arguments and while the dynamic bindings are unchanged, the numbers of
        // the last primitive are this one's (when they needed no clamping, which warns).
        let own = args
            .iter()
            .any(|a| a.name.as_ref().is_some_and(|n| n.starts_with('$')));
        let epoch = dollar_epoch();
        if !own
            && let Some((e, f)) = self.primitive_fragments_cache
            && e == epoch
        {
            return f;
        }
        let [fn_, fa, fs] = self.fragment_values(args);
        let mut f = Fragments {
            fn_: fn_.as_number().unwrap_or(0.0),
            fs: fs.as_number().unwrap_or(0.0),
            fa: fa.as_number().unwrap_or(0.0),
        };
        let mut clamped = false;
        if f.fs < F_MINIMUM {
            self.warn("$fs too small - clamping to 0.010000", span);
            f.fs = F_MINIMUM;
            clamped = true;
        }
        if f.fa < F_MINIMUM {
            self.warn("$fa too small - clamping to 0.010000", span);
            f.fa = F_MINIMUM;
            clamped = true;
        }
        // A clamped value warns at every primitive: not remembered.
        if !own && !clamped {
            self.primitive_fragments_cache = Some((epoch, f));
        }
        f
    }

    /// Argument `name` as a string (any defined value, `""` if none), else the deprecated
    /// `old` one, with 2021.01's deprecation line.
    fn string_or_deprecated(&mut self, b: &Bound, name: &str, old: &str) -> String {
        let mut v = b.get(name);
        if v.is_undef() {
            v = b.get(old);
            if !v.is_undef() {
                self.deprecated_plain(&format!("{old}= is deprecated. Please use {name}="));
            }
        }
        if v.is_undef() {
            String::new()
        } else {
            v.to_str()
        }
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

    /// The `origin` of an extrusion as 2021.01 reads it: a vector of two numbers, else [0, 0]
    /// (or what was read of it), with a warning if it is given but not two finite numbers.
    fn extrude_origin(&mut self, module: &str, b: &Bound, span: Span) -> [f64; 2] {
        let ov = b.get("origin");
        let origin = get_vec2(&ov, false);
        let ok = origin.is_some_and(|[x, y]| x.is_finite() && y.is_finite());
        if !ov.is_undef() && !ok {
            self.warn(
                format!("{module}(..., origin={}) could not be converted", ov.repr()),
                span,
            );
        }
        origin.unwrap_or([0.0, 0.0])
    }

    /// `file = "F", layer = "L", origin = [x, y]` of an extrusion of a file.
    fn file_fields(&self, out: &mut String, file: &str, b: &Bound, origin: [f64; 2], span: Span) {
        out.push_str("file = ");
        quoted(out, &self.relative_to_main(file, span));
        out.push_str(", layer = ");
        let layer = b.get("layer");
        quoted(
            out,
            &if layer.is_undef() {
                String::new()
            } else {
                layer.to_str()
            },
        );
        out.push_str(", origin = [");
        write_number_g(out, origin[0]);
        out.push_str(", ");
        write_number_g(out, origin[1]);
        out.push(']');
    }

    pub(crate) fn builtin_module(
        &mut self,
        name: &str,
        params: Option<Params>,
        a: &[Arg],
        span: Span,
    ) -> Option<NodeKind> {
        self.builtin_module_checked(name, params, a, span, false)
    }

    /// [`Interp::builtin_module`]; `names_checked` when the call's argument names are known
    /// to draw no warning (see [`arguments_warn`]).
    pub(crate) fn builtin_module_checked(
        &mut self,
        name: &str,
        params: Option<Params>,
        a: &[Arg],
        span: Span,
        names_checked: bool,
    ) -> Option<NodeKind> {
        let positional: &'static [&'static str] = params.map_or(&[], |(p, _)| p);
        // As 2021.01's `EvalContext::resolveArguments`: one pass over the arguments.
        if let Some((pos, opt)) = params
            && !names_checked
        {
            let mut resolved: SmallVec<[&str; 8]> = SmallVec::new();
            let mut posarg = 0;
            let mut too_many = false;
            for arg in a {
                match &arg.name {
                    Some(n) => {
                        let n = n.as_str();
                        if !n.starts_with('$') && !pos.contains(&n) && !opt.contains(&n) {
                            self.warn(format!("variable {n} not specified as parameter"), span);
                        }
                        if resolved.contains(&n) {
                            self.warn(format!("argument {n} supplied more than once"), span);
                        }
                        resolved.push(n);
                    }
                    None if posarg < pos.len() => {
                        resolved.push(pos[posarg]);
                        posarg += 1;
                    }
                    None => {
                        if !too_many {
                            self.warn("Too many unnamed arguments supplied", span);
                            too_many = true;
                        }
                    }
                }
            }
        }
        let name = match name {
            "dxf_linear_extrude" => "linear_extrude",
            "dxf_rotate_extrude" => "rotate_extrude",
            n => n,
        };
        Some(match name {
            "group" => NodeKind::Group,
            "union" => NodeKind::Union,
            "difference" => NodeKind::Difference,
            "intersection" => NodeKind::Intersection,
            "cube" => {
                self.primitive_fragments(a, span);
                let b = Bound::new(a, positional);
                // As 2021.01: a number is every edge; a vector of three is read in order up to
                // the first element that is not a number (what was read stays).
                let mut size = [1.0; 3];
                let sv = b.get("size");
                if !sv.is_undef() {
                    let converted = match sv.as_number() {
                        Some(s) => {
                            size = [s; 3];
                            true
                        }
                        None => get_vec3(&sv, &mut size),
                    };
                    if !converted {
                        self.warn(
                            format!(
                                "Unable to convert cube(size={}, ...) parameter to a number or a vec3 of numbers",
                                sv.repr()
                            ),
                            span,
                        );
                    }
                }
                NodeKind::Cube {
                    size,
                    center: b.bool_or("center", false),
                }
            }
            "sphere" => {
                let frag = self.primitive_fragments(a, span);
                let b = Bound::new(a, positional);
                let r = self.radius(&b, "d", "r", span).unwrap_or(1.0);
                NodeKind::Sphere { r, frag }
            }
            "cylinder" => {
                let frag = self.primitive_fragments(a, span);
                let b = Bound::new(a, positional);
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
                let b = Bound::new(a, positional);
                let mut faces = b.get("faces");
                if faces.is_undef() {
                    let t = b.get("triangles");
                    if !t.is_undef() {
                        self.deprecated_plain("polyhedron(triangles=[]) will be removed in future releases. Use polyhedron(faces=[]) instead.");
                        faces = t;
                    }
                }
                NodeKind::Polyhedron(Box::new(super::node::PolyhedronArgs {
                    points: b.get("points"),
                    faces,
                    convexity: int_of(b.num("convexity").unwrap_or(0.0)).max(1) as f64,
                }))
            }
            "translate" => {
                let b = Bound::new(a, positional);
                let vv = b.get("v");
                let mut t = [0.0; 3];
                let ok = get_vec3_or(&vv, &mut t, 0.0) && t.iter().all(|x| x.is_finite());
                if !ok {
                    self.warn(
                        format!(
                            "Unable to convert translate({}) parameter to a vec3 or vec2 of numbers",
                            vv.repr()
                        ),
                        span,
                    );
                }
                NodeKind::Transform(Box::new(if ok { translation(t) } else { IDENTITY }))
            }
            "rotate" => {
                // As 2021.01's TransformModule: a vector `a` is [x, y, z] angles (and `v` is
                // ignored); anything else is an angle about `v`, 0 if it is not a finite number.
                let b = Bound::new(a, positional);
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
                let b = Bound::new(a, positional);
                let v = b.get("v");
                let mut s = [1.0; 3];
                if !get_vec3_or(&v, &mut s, 1.0) {
                    match v.as_number() {
                        Some(x) => s = [x; 3],
                        None => self.warn(
                            format!(
                                "Unable to convert scale({}) parameter to a number, a vec3 or vec2 of numbers or a number",
                                v.repr()
                            ),
                            span,
                        ),
                    }
                }
                // Eigen's `scale`: the identity times diag(s), so 0 · inf gives NaN.
                let mut m = IDENTITY;
                for row in m.iter_mut().take(3) {
                    for (j, e) in row.iter_mut().take(3).enumerate() {
                        *e *= s[j];
                    }
                }
                NodeKind::Transform(Box::new(m))
            }
            "mirror" => {
                let b = Bound::new(a, positional);
                let vv = b.get("v");
                let mut v = [1.0, 0.0, 0.0];
                if !get_vec3_or(&vv, &mut v, 0.0) {
                    self.warn(
                        format!(
                            "Unable to convert mirror({}) parameter to a vec3 or vec2 of numbers",
                            vv.repr()
                        ),
                        span,
                    );
                }
                if v == [0.0; 3] {
                    NodeKind::Transform(Box::new(IDENTITY))
                } else {
                    // I - 2 v vᵀ / |v|² (no square root: exact zeros stay exact; an infinite
                    // or NaN element makes NaNs).
                    let l2 = v[0] * v[0] + v[1] * v[1] + v[2] * v[2];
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
                let b = Bound::new(a, positional);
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
                // Divided by m[3][3] whenever it is not 1, even 0 or NaN (as 2021.01).
                if m[3][3] != 1.0 {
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
                // As 2021.01's ColorModule: a vector gives four floats (`toDouble`: 0 for what
                // is not a number, 1 past its end), each outside [0, 1] warned about; a name
                // is looked up in lower case.
                let b = Bound::new(a, positional);
                let mut c = [-1.0, -1.0, -1.0, 1.0];
                let float = |x: f64| f64::from(x as f32);
                match b.get("c") {
                    Value::Vector(items) => {
                        for (i, slot) in c.iter_mut().enumerate() {
                            *slot = items
                                .get(i)
                                .map_or(1.0, |v| float(v.as_number().unwrap_or(0.0)));
                            if *slot > 1.0 || *slot < 0.0 {
                                self.warn(
                                    format!(
                                        "color() expects numbers between 0.0 and 1.0. Value of {:.1} is out of range",
                                        *slot
                                    ),
                                    span,
                                );
                            }
                        }
                    }
                    Value::String(s) => match parse_color(&s) {
                        Some(rgba) => c = rgba,
                        None => {
                            self.warn(
                                format!("Unable to parse color \"{}\"", s.to_ascii_lowercase()),
                                span,
                            );
                            self.note_plain("Please see https://en.wikipedia.org/wiki/Web_colors");
                        }
                    },
                    _ => {}
                }
                if let Some(alpha) = b.num("alpha") {
                    c[3] = float(alpha);
                }
                NodeKind::Color(c)
            }
            "render" => {
                let b = Bound::new(a, positional);
                let args = format!("convexity = {}", b.num("convexity").map_or(1, int_of));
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
                let b = Bound::new(a, positional);
                let args = format!(
                    "convexity = {}",
                    unsigned(b.num("convexity").unwrap_or(0.0))
                );
                NodeKind::Other {
                    name: "minkowski",
                    args,
                }
            }
            _ => return self.other_module(name, positional, a, span),
        })
    }

    /// Modules this renderer keeps by name with OpenSCAD's printed arguments.
    fn other_module(
        &mut self,
        name: &str,
        positional: &'static [&'static str],
        a: &[Arg],
        span: Span,
    ) -> Option<NodeKind> {
        let mut out = String::new();
        let frag = |it: &mut Self, out: &mut String| {
            let f = it.fragments(a);
            super::node::fragments(out, &f);
        };
        let num = |out: &mut String, v: f64| write_number_g(out, v);
        let name: &'static str = match name {
            "square" => {
                self.primitive_fragments(a, span);
                let b = Bound::new(a, positional);
                let mut size = [1.0; 2];
                let sv = b.get("size");
                if !sv.is_undef() {
                    let converted = match (sv.as_number(), get_vec2(&sv, false)) {
                        (Some(s), _) => {
                            size = [s; 2];
                            true
                        }
                        (None, Some(v)) => {
                            size = v;
                            true
                        }
                        (None, None) => false,
                    };
                    if !converted {
                        self.warn(
                            format!(
                                "Unable to convert square(size={}, ...) parameter to a number or a vec2 of numbers",
                                sv.repr()
                            ),
                            span,
                        );
                    }
                }
                out.push_str("size = [");
                num(&mut out, size[0]);
                out.push_str(", ");
                num(&mut out, size[1]);
                out.push_str(&format!("], center = {}", b.bool_or("center", false)));
                "square"
            }
            "circle" => {
                let f = self.primitive_fragments(a, span);
                let b = Bound::new(a, positional);
                let r = self.radius(&b, "d", "r", span).unwrap_or(1.0);
                super::node::fragments(&mut out, &f);
                out.push_str(", r = ");
                num(&mut out, r);
                "circle"
            }
            "polygon" => {
                self.primitive_fragments(a, span);
                let b = Bound::new(a, positional);
                out.push_str("points = ");
                b.get("points").write_repr(&mut out);
                out.push_str(", paths = ");
                b.get("paths").write_repr(&mut out);
                out.push_str(", convexity = ");
                out.push_str(&int_of(b.num("convexity").unwrap_or(0.0)).max(1).to_string());
                "polygon"
            }
            "linear_extrude" => {
                let b = Bound::new(a, positional);
                // A string `file` (deprecated) is a DXF to extrude; the children are ignored then.
                let file = match b.get("file") {
                    Value::String(f) => {
                        self.deprecated_plain(
                            "Support for reading files in linear_extrude will be removed in future releases. Use a child import() instead.",
                        );
                        f.to_string()
                    }
                    _ => String::new(),
                };
                // A finite height; without one, a first positional number (it is bound to
                // `file` too).
                let mut height = 100.0;
                let hv = b.get("height");
                if !hv.is_undef() {
                    height = finite(&hv).unwrap_or(height);
                } else if let Some(first) = a.first()
                    && first.name.is_none()
                    && let Some(h) = finite(&first.value)
                {
                    height = h;
                }
                let mut convexity = int_of(finite(&b.get("convexity")).unwrap_or(0.0));
                let origin = self.extrude_origin("linear_extrude", &b, span);
                let sv = b.get("scale");
                let mut scale = [1.0, 1.0];
                let mut scale_ok = match finite(&sv) {
                    Some(x) => {
                        scale = [x, x];
                        true
                    }
                    None => false,
                };
                if let Some(v) = get_vec2(&sv, true) {
                    scale = v;
                    scale_ok = true;
                }
                // 2021.01 checks the scale only when an origin is given.
                if !b.get("origin").is_undef() && !scale_ok {
                    self.warn(
                        format!(
                            "linear_extrude(..., scale={}) could not be converted",
                            sv.repr()
                        ),
                        span,
                    );
                }
                let center = b.bool_or("center", false);
                if height <= 0.0 {
                    height = 0.0;
                }
                if convexity <= 0 {
                    convexity = 1;
                }
                let scale = scale.map(|x| if x < 0.0 { 0.0 } else { x });
                let slices = int_of(finite(&b.get("slices")).unwrap_or(0.0));
                let twist = finite(&b.get("twist")).unwrap_or(0.0);
                if !file.is_empty() {
                    self.file_fields(&mut out, &file, &b, origin, span);
                    out.push_str(&format!(", timestamp = {}, ", self.timestamp(&file, span)));
                }
                out.push_str("height = ");
                num(&mut out, height);
                out.push_str(&format!(", center = {center}, convexity = {convexity}"));
                if twist != 0.0 {
                    out.push_str(", twist = ");
                    num(&mut out, twist);
                }
                if slices > 0 {
                    out.push_str(&format!(", slices = {slices}"));
                }
                out.push_str(", scale = [");
                num(&mut out, scale[0]);
                out.push_str(", ");
                num(&mut out, scale[1]);
                out.push(']');
                if slices <= 0 {
                    out.push_str(", ");
                    frag(self, &mut out);
                }
                "linear_extrude"
            }
            "rotate_extrude" => {
                let b = Bound::new(a, positional);
                // Any defined `file` (deprecated) is a DXF to extrude, as its string; an empty
                // one extrudes the children after all.
                let fv = b.get("file");
                let mut file = String::new();
                if !fv.is_undef() {
                    self.deprecated_plain(
                        "Support for reading files in rotate_extrude will be removed in future releases. Use a child import() instead.",
                    );
                    file = fv.to_str();
                }
                let mut convexity = int_of(b.num("convexity").unwrap_or(0.0));
                let origin = self.extrude_origin("rotate_extrude", &b, span);
                let mut scale = b.num("scale").unwrap_or(0.0);
                let mut angle = finite(&b.get("angle")).unwrap_or(360.0);
                if convexity <= 0 {
                    convexity = 2;
                }
                if scale <= 0.0 {
                    scale = 1.0;
                }
                if angle <= -360.0 || angle > 360.0 {
                    angle = 360.0;
                }
                if !file.is_empty() {
                    self.file_fields(&mut out, &file, &b, origin, span);
                    out.push_str(", scale = ");
                    num(&mut out, scale);
                    out.push_str(&format!(", timestamp = {}, ", self.timestamp(&file, span)));
                }
                out.push_str("angle = ");
                num(&mut out, angle);
                out.push_str(&format!(", convexity = {convexity}, "));
                frag(self, &mut out);
                "rotate_extrude"
            }
            "projection" => {
                let b = Bound::new(a, positional);
                out.push_str(&format!("cut = {}, convexity = ", b.bool_or("cut", false)));
                out.push_str(&int_of(b.num("convexity").unwrap_or(0.0)).to_string());
                "projection"
            }
            "offset" => {
                // As 2021.01: a numeric r wins over a numeric delta; chamfer only if it is true.
                let b = Bound::new(a, positional);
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
                // As 2021.01: up to three elements of a vector (`toDouble`: 0 if not a number);
                // `auto` a vector of up to three truth values or one boolean for all.
                let b = Bound::new(a, positional);
                let mut size = [0.0; 3];
                if let Some(items) = b.get("newsize").as_vector() {
                    for (slot, x) in size.iter_mut().zip(items.iter()) {
                        *slot = x.as_number().unwrap_or(0.0);
                    }
                }
                let mut auto = [false; 3];
                match b.get("auto") {
                    Value::Bool(t) => auto = [t; 3],
                    Value::Vector(items) => {
                        for (slot, x) in auto.iter_mut().zip(items.iter()) {
                            *slot = x.truthy();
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
                out.push_str(&unsigned(b.num("convexity").unwrap_or(0.0)).to_string());
                "resize"
            }
            "text" => {
                let b = Bound::new(a, positional);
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
            "import" | "import_stl" | "import_dxf" | "import_off" => {
                let b = Bound::new(a, positional);
                // `file` and `layer` as strings (any defined value); else the deprecated names.
                let file = self.string_or_deprecated(&b, "file", "filename");
                let layer = self.string_or_deprecated(&b, "layer", "layername");
                let mut convexity = int_of(b.num("convexity").unwrap_or(0.0));
                if convexity <= 0 {
                    convexity = 1;
                }
                // (2021.01's warning names linear_extrude here.)
                let origin = self.extrude_origin("linear_extrude", &b, span);
                let mut scale = b.num("scale").unwrap_or(0.0);
                if scale <= 0.0 {
                    scale = 1.0;
                }
                out.push_str("file = ");
                quoted(&mut out, &self.relative_to_main(&file, span));
                out.push_str(", layer = ");
                quoted(&mut out, &layer);
                out.push_str(", origin = [");
                num(&mut out, origin[0]);
                out.push_str(", ");
                num(&mut out, origin[1]);
                out.push(']');
                // The type comes from the extension, except for import_stl() and the like.
                let svg = name == "import"
                    && Path::new(&file)
                        .extension()
                        .is_some_and(|e| e.eq_ignore_ascii_case("svg"));
                if svg {
                    out.push_str(&format!(
                        ", center = {}, dpi = ",
                        b.bool_or("center", false)
                    ));
                    let dpi = b.num("dpi").filter(|&d| d >= 0.001).unwrap_or(72.0);
                    num(&mut out, dpi);
                }
                out.push_str(", scale = ");
                num(&mut out, scale);
                out.push_str(&format!(", convexity = {convexity}, "));
                frag(self, &mut out);
                out.push_str(&format!(", timestamp = {}", self.timestamp(&file, span)));
                "import"
            }
            "surface" => {
                let b = Bound::new(a, positional);
                let fv = b.get("file");
                let file = if fv.is_undef() {
                    String::new()
                } else {
                    fv.to_str()
                };
                out.push_str("file = ");
                quoted(&mut out, &self.relative_to_main(&file, span));
                out.push_str(&format!(
                    ", center = {}, invert = {}, timestamp = {}",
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
