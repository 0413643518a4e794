//! The evaluated node tree, as OpenSCAD builds it, and its `.csg` dump.
//!
//! Every module instantiation that produces geometry becomes a [`Node`]: primitives, transforms
//! (each one a `multmatrix`), colours, booleans, groups (user modules, `for`, `if`, `children()`)
//! and the modules this renderer does not draw yet, which keep their printed arguments so that
//! the dump matches OpenSCAD's. The `csg` module lowers this tree to the normalised CSG tree.

use std::fmt::Write;

use super::value::{Value, write_number};

/// Appends `v` as C++'s `ostream << double` prints it (`%g`, 6 significant digits, ties to
/// even, exponent of at least two digits: `1e+06`, `1e-05`). OpenSCAD prints the plain number
/// fields of primitive nodes this way; values (points, matrices) print as [`write_number`].
pub fn write_number_g(out: &mut String, v: f64) {
    if v.is_nan() {
        // glibc prints the sign of a NaN: `0/0` and `inf/inf` give `-nan` on x86.
        out.push_str(if v.is_sign_negative() { "-nan" } else { "nan" });
        return;
    }
    if v.is_infinite() || v == 0.0 {
        return write_number(out, v);
    }
    let sci = format!("{v:.5e}");
    let (mant, exp) = sci.split_once('e').unwrap_or((&sci, "0"));
    let exp: i32 = exp.parse().unwrap_or(0);
    let trim = |s: &str| -> String {
        if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s.to_string()
        }
    };
    if (-4..6).contains(&exp) {
        let decimals = (5 - exp).max(0) as usize;
        out.push_str(&trim(&format!("{v:.decimals$}")));
    } else {
        let sign = if exp < 0 { '-' } else { '+' };
        let _ = write!(out, "{}e{sign}{:02}", trim(mant), exp.abs());
    }
}
use crate::diag::Span;

/// A 4×4 row-major affine matrix (the last row is `0 0 0 1` for the transforms OpenSCAD makes,
/// except what `multmatrix` is given).
pub type Matrix = [[f64; 4]; 4];

/// The identity matrix.
pub const IDENTITY: Matrix = [
    [1.0, 0.0, 0.0, 0.0],
    [0.0, 1.0, 0.0, 0.0],
    [0.0, 0.0, 1.0, 0.0],
    [0.0, 0.0, 0.0, 1.0],
];

/// The modifiers a node carries (`*` removes the node instead).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Tags {
    /// `!`: show only this subtree.
    pub root: bool,
    /// `#`: highlight.
    pub highlight: bool,
    /// `%`: background.
    pub background: bool,
}

/// The fragment settings a round primitive was instantiated with.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Fragments {
    /// `$fn`
    pub fn_: f64,
    /// `$fa`
    pub fa: f64,
    /// `$fs`
    pub fs: f64,
}

/// What a node is.
#[derive(Clone, Debug)]
pub enum NodeKind {
    /// `group()`: user modules, `for`, `if`, `children()`, `let`, `echo`, `assert` with children.
    Group,
    /// `union()`
    Union,
    /// `difference()`
    Difference,
    /// `intersection()` (also `intersection_for`)
    Intersection,
    /// `multmatrix(m)`: every transform.
    Transform(Box<Matrix>),
    /// `color([r, g, b, a])`
    Color([f64; 4]),
    /// `cube(size, center)`
    Cube {
        /// Edge lengths.
        size: [f64; 3],
        /// Centred on the origin, else corner at the origin.
        center: bool,
    },
    /// `sphere(r)`
    Sphere {
        /// Radius.
        r: f64,
        /// `$fn $fa $fs`.
        frag: Fragments,
    },
    /// `cylinder(h, r1, r2, center)`
    Cylinder {
        /// Height.
        h: f64,
        /// Bottom radius.
        r1: f64,
        /// Top radius.
        r2: f64,
        /// Centred on z = 0, else from z = 0 to h.
        center: bool,
        /// `$fn $fa $fs`.
        frag: Fragments,
    },
    /// `polyhedron(points, faces, convexity)`, with the values as given (boxed: the other
    /// kinds are smaller, and every node is as large as its largest kind).
    Polyhedron(Box<PolyhedronArgs>),
    /// A module kept by name with its printed arguments (2D shapes, extrusions, `render`,
    /// `hull`, `minkowski`, `resize`, `text`, `import`, ...), which later stages compute.
    Other {
        /// The module name as OpenSCAD prints it.
        name: &'static str,
        /// The argument list exactly as OpenSCAD prints it.
        args: String,
        /// The arguments the geometry stages use (2D shapes, extrusions, `offset`, `text`,
        /// `import`); [`Params::None`] for the others.
        params: Params,
    },
}

/// What the geometry stages need of a node kept by name: its arguments as OpenSCAD's module
/// read them (after its defaults, clamps and conversions).
#[derive(Clone, Debug, Default)]
pub enum Params {
    /// Nothing (the node's geometry does not depend on arguments, or is not computed).
    #[default]
    None,
    /// `square(size, center)`.
    Square {
        /// Width and depth (possibly non-positive: then empty).
        size: [f64; 2],
        /// Centred on the origin.
        center: bool,
    },
    /// `circle(r)`.
    Circle {
        /// Radius.
        r: f64,
        /// `$fn $fa $fs`.
        frag: Fragments,
    },
    /// `polygon(points, paths)`, with the values as given.
    Polygon(Box<(Value, Value)>),
    /// `text(...)`.
    Text(Box<TextParams>),
    /// `import(...)` (and the file of a deprecated `linear_extrude(file = ...)`).
    Import(Box<ImportParams>),
    /// `linear_extrude(...)`.
    LinearExtrude(Box<LinearExtrudeParams>),
    /// `rotate_extrude(...)`.
    RotateExtrude(Box<RotateExtrudeParams>),
    /// `resize(newsize, auto)`, as 2021.01 reads them.
    Resize {
        /// The new size per axis (0: keep, or scale with `auto`).
        newsize: [f64; 3],
        /// Per axis: scale like the largest requested axis when its own size is not given.
        auto: [bool; 3],
    },
    /// `surface(file, center, invert)`.
    Surface(Box<SurfaceParams>),
    /// `offset(r | delta, chamfer)`.
    Offset {
        /// How corners are joined.
        join: OffsetJoin,
        /// The signed distance (`r` or `delta`).
        amount: f64,
        /// `$fn $fa $fs`.
        frag: Fragments,
    },
}

/// How `offset` joins corners.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum OffsetJoin {
    /// `r`: round arcs of OpenSCAD's fragments.
    Round,
    /// `delta`: sharp (mitred) corners.
    Miter,
    /// `delta` with `chamfer = true`: corners cut off.
    Chamfer,
}

/// The arguments of `text()`, as 2021.01's `TextModule` reads them.
#[derive(Clone, Debug, PartialEq)]
pub struct TextParams {
    /// The string.
    pub text: String,
    /// The size (about the ascent of capitals).
    pub size: f64,
    /// The fontconfig name (`"Liberation Sans:style=Bold"`); empty for the default.
    pub font: String,
    /// `left`, `center` or `right` (others: left, with a message).
    pub halign: String,
    /// `top`, `center`, `baseline` or `bottom`.
    pub valign: String,
    /// Multiplies the advances.
    pub spacing: f64,
    /// `ltr`, `rtl`, `ttb`, `btt`; empty: detected from the text.
    pub direction: String,
    /// The language tag (`en`).
    pub language: String,
    /// The script tag (`latin`, `Latn`); empty: detected from the text.
    pub script: String,
    /// `$fn $fa $fs`.
    pub frag: Fragments,
}

impl Default for TextParams {
    /// `text("")` with 2021.01's defaults: size 10, the default font, left and baseline, spacing
    /// 1, language "en", direction and script detected, `$fn = 0, $fa = 12, $fs = 2`.
    fn default() -> TextParams {
        TextParams {
            text: String::new(),
            size: 10.0,
            font: String::new(),
            halign: "left".into(),
            valign: "baseline".into(),
            spacing: 1.0,
            direction: String::new(),
            language: "en".into(),
            script: String::new(),
            frag: Fragments {
                fn_: 0.0,
                fa: 12.0,
                fs: 2.0,
            },
        }
    }
}

/// The arguments of `import()` of a 2D file (and of an extrusion's deprecated `file`).
#[derive(Clone, Debug, PartialEq)]
pub struct ImportParams {
    /// The file, found as OpenSCAD looks it up.
    pub path: std::path::PathBuf,
    /// The file name as written in the code.
    pub name: String,
    /// DXF layer (empty: all).
    pub layer: String,
    /// DXF origin (subtracted before scaling).
    pub origin: [f64; 2],
    /// DXF scale.
    pub scale: f64,
    /// SVG: centre on the origin.
    pub center: bool,
    /// SVG: dots per inch of unitless lengths.
    pub dpi: f64,
    /// `$fn $fa $fs`.
    pub frag: Fragments,
}

impl ImportParams {
    /// The lower-cased extension of the file, which says its type (as in 2021.01).
    pub fn extension(&self) -> Option<String> {
        self.path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase)
    }
}

/// The arguments of `surface()`.
#[derive(Clone, Debug, PartialEq)]
pub struct SurfaceParams {
    /// The file, found as OpenSCAD looks it up.
    pub path: std::path::PathBuf,
    /// Centre the grid on the origin in x and y.
    pub center: bool,
    /// PNG: heights from the inverted luminance (with 2021.01's bug, see `mesh::surface`).
    pub invert: bool,
}

/// The arguments of `linear_extrude()`.
#[derive(Clone, Debug, PartialEq)]
pub struct LinearExtrudeParams {
    /// Height (≤ 0: empty).
    pub height: f64,
    /// From −height/2 to height/2 instead of from 0.
    pub center: bool,
    /// Degrees turned (clockwise seen from +Z) from bottom to top.
    pub twist: f64,
    /// Slices given (> 0), else 0: worked out from `twist`, `scale` and the fragments.
    pub slices: u32,
    /// Scale of the top against the bottom, per axis (≥ 0).
    pub scale: [f64; 2],
    /// `$fn $fa $fs`.
    pub frag: Fragments,
    /// A DXF file to extrude instead of the children (deprecated).
    pub file: Option<ImportParams>,
}

/// The arguments of `rotate_extrude()`.
#[derive(Clone, Debug, PartialEq)]
pub struct RotateExtrudeParams {
    /// Degrees swept (360: a full turn; 0: empty).
    pub angle: f64,
    /// `$fn $fa $fs`.
    pub frag: Fragments,
    /// A DXF file to extrude instead of the children (deprecated).
    pub file: Option<ImportParams>,
}

/// The arguments of a `polyhedron` node.
#[derive(Clone, Debug)]
pub struct PolyhedronArgs {
    /// The points argument.
    pub points: Value,
    /// The faces argument.
    pub faces: Value,
    /// Convexity.
    pub convexity: f64,
}

/// One node of the evaluated tree.
#[derive(Clone, Debug)]
pub struct Node {
    /// What it is.
    pub kind: NodeKind,
    /// Its modifiers.
    pub tags: Tags,
    /// Its children.
    pub children: Vec<Node>,
    /// The instantiation it came from.
    pub span: Span,
}

thread_local! {
    /// How deep `Node::drop` has recursed on this thread.
    static DROP_DEPTH: std::cell::Cell<u32> = const { std::cell::Cell::new(0) };
}

impl Drop for Node {
    /// Recursion on `stacker`, so that a tree as deep as the recursion limit allows drops on any
    /// stack (an iterative drop would move every node once more). The stack is checked every 16
    /// levels (a level takes far less than the 64 KiB kept free).
    fn drop(&mut self) {
        if self.children.is_empty() {
            return;
        }
        let children = std::mem::take(&mut self.children);
        let depth = DROP_DEPTH.with(|d| {
            let v = d.get();
            d.set(v + 1);
            v
        });
        if depth % 16 == 15 {
            stacker::maybe_grow(64 * 1024, 1024 * 1024, move || drop(children));
        } else {
            drop(children);
        }
        DROP_DEPTH.with(|d| d.set(depth));
    }
}

impl Node {
    /// A node without modifiers.
    pub fn new(kind: NodeKind, children: Vec<Node>, span: Span) -> Node {
        Node {
            kind,
            tags: Tags::default(),
            children,
            span,
        }
    }
}

impl Fragments {
    /// OpenSCAD 2021.01's `get_fragments_from_r`: the number of segments of a circle of radius
    /// `r` (at least 3; `$fn` truncated when given, else from `$fa` and `$fs`, at least 5).
    pub fn for_radius(&self, r: f64) -> u32 {
        const GRID_FINE: f64 = 0.000_000_953_674_316_406_25;
        if r < GRID_FINE || self.fn_.is_infinite() || self.fn_.is_nan() {
            return 3;
        }
        if self.fn_ > 0.0 {
            return if self.fn_ >= 3.0 { self.fn_ as u32 } else { 3 };
        }
        let fa = self.fa.max(0.01);
        let fs = self.fs.max(0.01);
        let n = (360.0 / fa)
            .min(r * 2.0 * std::f64::consts::PI / fs)
            .max(5.0)
            .ceil();
        if n.is_finite() && n < u32::MAX as f64 {
            n as u32
        } else {
            3
        }
    }
}

/// `$fn = .., $fa = .., $fs = ..` as primitive nodes print them.
pub fn fragments(out: &mut String, f: &Fragments) {
    out.push_str("$fn = ");
    write_number_g(out, f.fn_);
    out.push_str(", $fa = ");
    write_number_g(out, f.fa);
    out.push_str(", $fs = ");
    write_number_g(out, f.fs);
}

/// `[a, b, c]` with `write`.
fn numbers_with(out: &mut String, v: &[f64], write: fn(&mut String, f64)) {
    out.push('[');
    for (i, x) in v.iter().enumerate() {
        if i > 0 {
            out.push_str(", ");
        }
        write(out, *x);
    }
    out.push(']');
}

/// `[a, b, c]` as node fields print.
pub fn numbers_g(out: &mut String, v: &[f64]) {
    numbers_with(out, v, write_number_g);
}

/// An integer parameter (convexity, slices) as OpenSCAD stores it: truncated.
pub fn int(v: f64) -> i64 {
    if v.is_finite() { v as i64 } else { 0 }
}

/// The `name(args)` head of a node as OpenSCAD prints it.
pub fn head(kind: &NodeKind, out: &mut String) {
    match kind {
        NodeKind::Group => out.push_str("group()"),
        NodeKind::Union => out.push_str("union()"),
        NodeKind::Difference => out.push_str("difference()"),
        NodeKind::Intersection => out.push_str("intersection()"),
        NodeKind::Transform(m) => {
            out.push_str("multmatrix([");
            for (i, row) in m.iter().enumerate() {
                if i > 0 {
                    out.push_str(", ");
                }
                numbers_with(out, row, write_number);
            }
            out.push_str("])");
        }
        NodeKind::Color(c) => {
            out.push_str("color(");
            numbers_g(out, c);
            out.push(')');
        }
        NodeKind::Cube { size, center } => {
            out.push_str("cube(size = ");
            numbers_g(out, size);
            let _ = write!(out, ", center = {center})");
        }
        NodeKind::Sphere { r, frag } => {
            out.push_str("sphere(");
            fragments(out, frag);
            out.push_str(", r = ");
            write_number_g(out, *r);
            out.push(')');
        }
        NodeKind::Cylinder {
            h,
            r1,
            r2,
            center,
            frag,
        } => {
            out.push_str("cylinder(");
            fragments(out, frag);
            for (name, v) in [("h", h), ("r1", r1), ("r2", r2)] {
                let _ = write!(out, ", {name} = ");
                write_number_g(out, *v);
            }
            let _ = write!(out, ", center = {center})");
        }
        NodeKind::Polyhedron(p) => {
            let PolyhedronArgs {
                points,
                faces,
                convexity,
            } = &**p;
            out.push_str("polyhedron(points = ");
            points.write_repr(out);
            out.push_str(", faces = ");
            faces.write_repr(out);
            let _ = write!(out, ", convexity = {}", int(*convexity));
            out.push(')');
        }
        NodeKind::Other { name, args, .. } => {
            let _ = write!(out, "{name}({args})");
        }
    }
}

fn write_node(node: &Node, indent: usize, out: &mut String) {
    stacker::maybe_grow(128 * 1024, 4 * 1024 * 1024, || {
        write_node_inner(node, indent, out)
    })
}

fn write_node_inner(node: &Node, indent: usize, out: &mut String) {
    if node.tags.background {
        out.push('%');
    }
    if node.tags.highlight {
        out.push('#');
    }
    for _ in 0..indent {
        out.push('\t');
    }
    head(&node.kind, out);
    if node.children.is_empty() {
        out.push_str(";\n");
    } else {
        out.push_str(" {\n");
        for c in &node.children {
            write_node(c, indent + 1, out);
        }
        for _ in 0..indent {
            out.push('\t');
        }
        out.push_str("}\n");
    }
}

/// The `.csg` dump of the top-level nodes, as `openscad -o x.csg` writes it.
pub fn dump_csg(top: &[Node]) -> String {
    let mut out = String::new();
    for n in top {
        write_node(n, 0, &mut out);
    }
    out.push('\n');
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nan_fields_print_their_sign() {
        // OpenSCAD 2021.01 prints `cube([1, 0/0, 1])` as `size = [1, -nan, 1]` on x86 (the
        // division's NaN has the sign bit set), `cube([1, -(0/0), 1])` as `size = [1, nan, 1]`.
        let g = |v: f64| {
            let mut s = String::new();
            write_number_g(&mut s, v);
            s
        };
        assert_eq!(g(-f64::NAN), "-nan");
        assert_eq!(g(f64::NAN), "nan");
        assert_eq!(g(f64::INFINITY), "inf");
        assert_eq!(g(2.5), "2.5");
    }
}
