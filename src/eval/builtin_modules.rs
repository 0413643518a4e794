//! The table of built-in modules: every name OpenSCAD 2021.01 handles as a module of its own,
//! with its parameters as 2021.01 declares them and what the evaluator needs to know of it
//! (a statement, a CSG operation, a transform, a primitive; whether it instantiates children;
//! whether compiled code may instantiate it; the name to use instead of a deprecated one).
//!
//! A name is looked up once per call site ([`Builtin::of`]); from then on the evaluator
//! dispatches on the [`Builtin`], whose discriminant is its row in [`MODULES`].

use smallvec::SmallVec;

/// A built-in module's parameters as 2021.01 declares them: those a positional argument binds
/// to, in order, and those that only a named argument sets.
pub(crate) type Params = (&'static [&'static str], &'static [&'static str]);

/// Each built-in module, in the order of [`MODULES`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u8)]
pub(crate) enum Builtin {
    Children,
    Echo,
    Assert,
    Let,
    For,
    IntersectionFor,
    Group,
    Union,
    Difference,
    Intersection,
    Cube,
    Sphere,
    Cylinder,
    Polyhedron,
    Translate,
    Rotate,
    Scale,
    Mirror,
    Multmatrix,
    Color,
    Render,
    Hull,
    Minkowski,
    Square,
    Circle,
    Polygon,
    LinearExtrude,
    RotateExtrude,
    DxfLinearExtrude,
    DxfRotateExtrude,
    Projection,
    Offset,
    Resize,
    Text,
    Import,
    ImportStl,
    ImportDxf,
    ImportOff,
    Surface,
}

/// What a built-in module is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Kind {
    /// `children`, `echo`, `assert`, `let`, `for`, `intersection_for`: statements the
    /// instantiation handles itself, with no node of their own kind.
    Control,
    /// `group`, `union`, `difference`, `intersection`: they read no argument.
    Csg,
    /// The transformations of OpenSCAD's manual: `translate`, `rotate`, `scale`, `mirror`,
    /// `multmatrix`, `color`, `resize`, `offset`, `hull`, `minkowski`.
    Transform,
    /// The 3D and 2D primitives: they warn about children and never instantiate them.
    Primitive,
    /// `linear_extrude`, `rotate_extrude` and their deprecated `dxf_` names: of a file
    /// (`file = ...`) they are leaves, else they extrude their children.
    Extrusion,
    /// `render`, `projection`.
    Other,
    /// `text`, `import` (and its deprecated names), `surface`: leaves that ignore children.
    Shape,
}

/// One row of the table.
pub(crate) struct BuiltinModule {
    /// The name as written in a program.
    pub(crate) name: &'static str,
    /// The module (its row in [`MODULES`]).
    pub(crate) id: Builtin,
    /// What the module is.
    pub(crate) kind: Kind,
    /// The parameters; `None` for the modules that do not read their arguments at all (the
    /// statements, whose arguments are their own, and the CSG operations), which warn about
    /// nothing.
    pub(crate) params: Option<Params>,
    /// For a deprecated name, what to use instead.
    pub(crate) deprecated: Option<&'static str>,
    /// Whether compiled code may instantiate it (`eval::compiled`): its only effects are
    /// warnings and a node. Not the statements, the file readers, the extrusions, `resize`,
    /// `text` or the deprecated names.
    pub(crate) compiles: bool,
}

impl BuiltinModule {
    /// A primitive: warns about children, never instantiates them.
    #[inline]
    pub(crate) fn primitive(&self) -> bool {
        self.kind == Kind::Primitive
    }

    /// A leaf whatever its arguments (primitives, `text`, `import`, `surface`): its children
    /// are never instantiated.
    #[inline]
    pub(crate) fn leaf(&self) -> bool {
        matches!(self.kind, Kind::Primitive | Kind::Shape)
    }
}

// The parameters of the modules (named after the first module that has them).
const NONE: Option<Params> = None;
const HULL: Params = (&[], &[]);
const CUBE: Params = (&["size", "center"], &[]);
const SPHERE: Params = (&["r"], &["d"]);
const CYLINDER: Params = (&["h", "r1", "r2", "center"], &["r", "d", "d1", "d2"]);
const POLYHEDRON: Params = (&["points", "faces", "convexity"], &["triangles"]);
const TRANSLATE: Params = (&["v"], &[]);
const ROTATE: Params = (&["a", "v"], &[]);
const MULTMATRIX: Params = (&["m"], &[]);
const COLOR: Params = (&["c", "alpha"], &[]);
const RENDER: Params = (&["convexity"], &[]);
const POLYGON: Params = (&["points", "paths", "convexity"], &[]);
const LINEAR_EXTRUDE: Params = (
    &[
        "file", "layer", "height", "origin", "scale", "center", "twist", "slices",
    ],
    &["convexity"],
);
const ROTATE_EXTRUDE: Params = (
    &["file", "layer", "origin", "scale"],
    &["convexity", "angle"],
);
const PROJECTION: Params = (&["cut"], &["convexity"]);
const OFFSET: Params = (&["r"], &["delta", "chamfer"]);
const RESIZE: Params = (&["newsize", "auto", "convexity"], &[]);
const TEXT: Params = (
    &["text", "size", "font"],
    &[
        "direction",
        "language",
        "script",
        "halign",
        "valign",
        "spacing",
    ],
);
const IMPORT: Params = (
    &["file", "layer", "convexity", "origin", "scale"],
    &["width", "height", "filename", "layername", "center", "dpi"],
);
const SURFACE: Params = (&["file", "center", "convexity"], &["invert"]);

/// A row of [`MODULES`].
const fn row(
    name: &'static str,
    id: Builtin,
    kind: Kind,
    params: Option<Params>,
    deprecated: Option<&'static str>,
    compiles: bool,
) -> BuiltinModule {
    BuiltinModule {
        name,
        id,
        kind,
        params,
        deprecated,
        compiles,
    }
}

/// Every built-in module, in the order of [`Builtin`]: name, id, kind, parameters, the name to
/// use instead of a deprecated one, whether compiled code may instantiate it.
#[rustfmt::skip]
pub(crate) static MODULES: [BuiltinModule; 39] = {
    use Builtin as B;
    use Kind as K;
    [
        row("children",           B::Children,         K::Control,   NONE,                 None,                     false),
        row("echo",               B::Echo,             K::Control,   NONE,                 None,                     false),
        row("assert",             B::Assert,           K::Control,   NONE,                 None,                     false),
        row("let",                B::Let,              K::Control,   NONE,                 None,                     false),
        row("for",                B::For,              K::Control,   NONE,                 None,                     false),
        row("intersection_for",   B::IntersectionFor,  K::Control,   NONE,                 None,                     false),
        row("group",              B::Group,            K::Csg,       NONE,                 None,                     true),
        row("union",              B::Union,            K::Csg,       NONE,                 None,                     true),
        row("difference",         B::Difference,       K::Csg,       NONE,                 None,                     true),
        row("intersection",       B::Intersection,     K::Csg,       NONE,                 None,                     true),
        row("cube",               B::Cube,             K::Primitive, Some(CUBE),           None,                     true),
        row("sphere",             B::Sphere,           K::Primitive, Some(SPHERE),         None,                     true),
        row("cylinder",           B::Cylinder,         K::Primitive, Some(CYLINDER),       None,                     true),
        row("polyhedron",         B::Polyhedron,       K::Primitive, Some(POLYHEDRON),     None,                     true),
        row("translate",          B::Translate,        K::Transform, Some(TRANSLATE),      None,                     true),
        row("rotate",             B::Rotate,           K::Transform, Some(ROTATE),         None,                     true),
        row("scale",              B::Scale,            K::Transform, Some(TRANSLATE),      None,                     true),
        row("mirror",             B::Mirror,           K::Transform, Some(TRANSLATE),      None,                     true),
        row("multmatrix",         B::Multmatrix,       K::Transform, Some(MULTMATRIX),     None,                     true),
        row("color",              B::Color,            K::Transform, Some(COLOR),          None,                     true),
        row("render",             B::Render,           K::Other,     Some(RENDER),         None,                     true),
        row("hull",               B::Hull,             K::Transform, Some(HULL),           None,                     true),
        row("minkowski",          B::Minkowski,        K::Transform, Some(RENDER),         None,                     true),
        row("square",             B::Square,           K::Primitive, Some(CUBE),           None,                     true),
        row("circle",             B::Circle,           K::Primitive, Some(SPHERE),         None,                     true),
        row("polygon",            B::Polygon,          K::Primitive, Some(POLYGON),        None,                     true),
        row("linear_extrude",     B::LinearExtrude,    K::Extrusion, Some(LINEAR_EXTRUDE), None,                     false),
        row("rotate_extrude",     B::RotateExtrude,    K::Extrusion, Some(ROTATE_EXTRUDE), None,                     false),
        row("dxf_linear_extrude", B::DxfLinearExtrude, K::Extrusion, Some(LINEAR_EXTRUDE), Some("linear_extrude()"), false),
        row("dxf_rotate_extrude", B::DxfRotateExtrude, K::Extrusion, Some(ROTATE_EXTRUDE), Some("rotate_extrude()"), false),
        row("projection",         B::Projection,       K::Other,     Some(PROJECTION),     None,                     true),
        row("offset",             B::Offset,           K::Transform, Some(OFFSET),         None,                     true),
        row("resize",             B::Resize,           K::Transform, Some(RESIZE),         None,                     false),
        row("text",               B::Text,             K::Shape,     Some(TEXT),           None,                     false),
        row("import",             B::Import,           K::Shape,     Some(IMPORT),         None,                     false),
        row("import_stl",         B::ImportStl,        K::Shape,     Some(IMPORT),         Some("import()"),         false),
        row("import_dxf",         B::ImportDxf,        K::Shape,     Some(IMPORT),         Some("import()"),         false),
        row("import_off",         B::ImportOff,        K::Shape,     Some(IMPORT),         Some("import()"),         false),
        row("surface",            B::Surface,          K::Shape,     Some(SURFACE),        None,                     false),
    ]
};

impl Builtin {
    /// The built-in module named `name`, if there is one.
    pub(crate) fn of(name: &str) -> Option<Builtin> {
        MODULES.iter().find(|m| m.name == name).map(|m| m.id)
    }

    /// The module's row in [`MODULES`].
    #[inline]
    pub(crate) fn module(self) -> &'static BuiltinModule {
        &MODULES[self as usize]
    }

    /// The module's name.
    #[inline]
    pub(crate) fn name(self) -> &'static str {
        self.module().name
    }
}

/// Whether a built-in module call with these argument names (`None` for a positional one)
/// draws one of `EvalContext::resolveArguments`' warnings (see `Interp::builtin_module`): a
/// name that is not a parameter, a name given twice, too many positional arguments. The names
/// are the call's text, so this is known before the call.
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_are_in_the_order_of_their_ids() {
        for (i, m) in MODULES.iter().enumerate() {
            assert_eq!(m.id as usize, i, "{}", m.name);
            assert_eq!(Builtin::of(m.name), Some(m.id));
            assert_eq!(m.id.name(), m.name);
        }
        assert_eq!(Builtin::of("cubes"), None);
        assert_eq!(Builtin::of(""), None);
    }

    /// The flags as the string matches they replace spelled them.
    #[test]
    fn flags_are_2021_01_s() {
        for m in MODULES.iter() {
            let n = m.name;
            let primitive = matches!(
                n,
                "cube" | "sphere" | "cylinder" | "polyhedron" | "square" | "circle" | "polygon"
            );
            assert_eq!(m.primitive(), primitive, "{n}");
            let leaf = primitive
                || matches!(
                    n,
                    "text" | "import" | "import_stl" | "import_dxf" | "import_off" | "surface"
                );
            assert_eq!(m.leaf(), leaf, "{n}");
            let deprecated = match n {
                "dxf_linear_extrude" => Some("linear_extrude()"),
                "dxf_rotate_extrude" => Some("rotate_extrude()"),
                "import_stl" | "import_dxf" | "import_off" => Some("import()"),
                _ => None,
            };
            assert_eq!(m.deprecated, deprecated, "{n}");
            let compiles = deprecated.is_none()
                && !matches!(
                    n,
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
                );
            assert_eq!(m.compiles, compiles, "{n}");
            let reads_no_arguments = matches!(
                n,
                "children"
                    | "echo"
                    | "assert"
                    | "let"
                    | "for"
                    | "intersection_for"
                    | "group"
                    | "union"
                    | "difference"
                    | "intersection"
            );
            assert_eq!(m.params.is_none(), reads_no_arguments, "{n}");
        }
    }
}
