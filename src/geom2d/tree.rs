//! The 2D subtree of the evaluated node tree to one [`Region`], as OpenSCAD 2021.01's
//! `GeometryEvaluator` computes it: primitives, 2D transforms, booleans, `offset`, `hull`,
//! `text` and the imported outlines; a node's dimension is its first child's with geometry,
//! and mixing gives OpenSCAD's warnings.

use glam::{DAffine2, DMat2, DVec2};

use super::clip::{self, Fill, Op};
use super::text::Fonts;
use super::{Region, offset, text};
use crate::diag::Span;
use crate::eval::builtins::{cos_degrees, sin_degrees};
use crate::eval::node::{ImportParams, Node, NodeKind, Params};
use crate::eval::value::Value;

/// The dimension of a node's geometry.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Dim {
    /// No geometry decides it (an empty group, only `%` children).
    None,
    /// A 2D shape.
    Two,
    /// A solid.
    Three,
}

/// What the 2D stage needs beside the tree, and what it says.
pub struct Context<'a> {
    /// The fonts `text()` may use.
    pub fonts: &'a Fonts,
    /// Warnings, each with the node it is about.
    pub warnings: Vec<(Span, String)>,
}

impl Context<'_> {
    fn warn(&mut self, span: Span, msg: impl Into<String>) {
        let msg = msg.into();
        if !self.warnings.iter().any(|(_, m)| *m == msg) {
            self.warnings.push((span, msg));
        }
    }
}

/// Whether a node kept by name is a 2D shape, a solid, or takes its children's dimension.
fn own_dim(n: &Node) -> Option<Dim> {
    match &n.kind {
        NodeKind::Cube { .. }
        | NodeKind::Sphere { .. }
        | NodeKind::Cylinder { .. }
        | NodeKind::Polyhedron(_) => Some(Dim::Three),
        NodeKind::Other { name, params, .. } => match *name {
            "square" | "circle" | "polygon" | "text" | "offset" | "projection" => Some(Dim::Two),
            "linear_extrude" | "rotate_extrude" | "surface" => Some(Dim::Three),
            "import" => Some(match params {
                Params::Import(p) if is_2d_file(p) => Dim::Two,
                _ => Dim::Three,
            }),
            _ => None,
        },
        _ => None,
    }
}

/// Whether an import reads a 2D file (DXF or SVG).
pub fn is_2d_file(p: &ImportParams) -> bool {
    matches!(p.extension().as_deref(), Some("dxf" | "svg"))
}

/// The dimension of `n`: its own, or its first non-background child's that has one.
pub fn dim(n: &Node) -> Dim {
    if let Some(d) = own_dim(n) {
        return d;
    }
    stacker::maybe_grow(64 * 1024, 1024 * 1024, || {
        n.children
            .iter()
            .filter(|c| !c.tags.background)
            .map(dim)
            .find(|d| *d != Dim::None)
            .unwrap_or(Dim::None)
    })
}

/// The region of the 2D children of a node (their union), warning about 3D children as
/// OpenSCAD's 2D operations do.
pub fn children(nodes: &[Node], span: Span, ctx: &mut Context) -> Region {
    let regions = operands(nodes, span, ctx);
    union(regions)
}

fn union(mut regions: Vec<Region>) -> Region {
    match regions.len() {
        0 => Region::default(),
        1 => regions.pop().unwrap_or_default(),
        _ => clip::apply(Op::Union, &regions, Fill::NonZero),
    }
}

/// The 2D operands among `nodes`: background children are left out; 3D ones are ignored with
/// OpenSCAD's warnings ("Mixing 2D and 3D objects is not supported" once, then one "Ignoring
/// 3D child object for 2D operation" per child).
fn operands(nodes: &[Node], span: Span, ctx: &mut Context) -> Vec<Region> {
    let mut out = Vec::new();
    let mut mixed = false;
    for c in nodes.iter().filter(|c| !c.tags.background) {
        match dim(c) {
            Dim::Three => {
                if !mixed {
                    ctx.warn(span, "Mixing 2D and 3D objects is not supported");
                    mixed = true;
                }
                ctx.warn(c.span, "Ignoring 3D child object for 2D operation");
            }
            _ => out.push(region(c, ctx)),
        }
    }
    out
}

/// The region of a 2D node.
pub fn region(n: &Node, ctx: &mut Context) -> Region {
    stacker::maybe_grow(128 * 1024, 4 * 1024 * 1024, || region_inner(n, ctx))
}

fn region_inner(n: &Node, ctx: &mut Context) -> Region {
    match &n.kind {
        NodeKind::Group | NodeKind::Union | NodeKind::Color(_) => {
            children(&n.children, n.span, ctx)
        }
        NodeKind::Difference => {
            let ops = operands(&n.children, n.span, ctx);
            match ops.len() {
                0 => Region::default(),
                1 => ops.into_iter().next().unwrap_or_default(),
                _ => clip::apply(Op::Difference, &ops, Fill::NonZero),
            }
        }
        NodeKind::Intersection => {
            let ops = operands(&n.children, n.span, ctx);
            match ops.len() {
                0 => Region::default(),
                1 => ops.into_iter().next().unwrap_or_default(),
                _ => clip::apply(Op::Intersection, &ops, Fill::NonZero),
            }
        }
        NodeKind::Transform(m) => {
            let r = children(&n.children, n.span, ctx);
            transform(&r, m, n.span, ctx)
        }
        NodeKind::Cube { .. }
        | NodeKind::Sphere { .. }
        | NodeKind::Cylinder { .. }
        | NodeKind::Polyhedron(_) => Region::default(),
        NodeKind::Other { name, params, .. } => match (*name, params) {
            ("square", Params::Square { size, center }) => square(*size, *center),
            ("circle", Params::Circle { r, frag }) => circle(*r, frag.for_radius(*r)),
            ("polygon", Params::Polygon(pp)) => polygon(&pp.0, &pp.1, n.span, ctx),
            ("text", Params::Text(p)) => match text::glyph_outlines(p, ctx.fonts) {
                Ok(glyphs) => clip::apply(Op::Union, &[Region { outlines: glyphs }], Fill::NonZero),
                Err(e) => {
                    ctx.warn(n.span, e);
                    Region::default()
                }
            },
            ("import", Params::Import(p)) => import(p, n.span, ctx),
            ("offset", Params::Offset { join, amount, frag }) => {
                let r = children(&n.children, n.span, ctx);
                offset::offset(&r, *join, *amount, frag)
            }
            ("hull", _) => hull(&operands(&n.children, n.span, ctx)),
            ("minkowski", _) => clip::minkowski(&operands(&n.children, n.span, ctx)),
            ("resize", Params::Resize { newsize, auto }) => {
                resize(&children(&n.children, n.span, ctx), *newsize, *auto)
            }
            ("render", _) => children(&n.children, n.span, ctx),
            (other, _) => {
                ctx.warn(n.span, format!("{other}() is not rendered yet; skipped"));
                Region::default()
            }
        },
    }
}

/// `resize()` of 2D children: their box scaled to the new size by 2021.01's
/// `Polygon2d::resize` rule (as for solids, [`crate::mesh::resize_scale`]), about the origin.
fn resize(r: &Region, newsize: [f64; 3], auto: [bool; 3]) -> Region {
    let mut pts = r.outlines.iter().flatten();
    let Some(&first) = pts.next() else {
        return Region::default();
    };
    let (lo, hi) = pts.fold((first, first), |(lo, hi), &p| (lo.min(p), hi.max(p)));
    let size = glam::DVec3::new(hi.x - lo.x, hi.y - lo.y, 0.0);
    let s = crate::mesh::resize_scale(
        size,
        [newsize[0], newsize[1], 0.0],
        [auto[0], auto[1], false],
    );
    let outlines = r
        .outlines
        .iter()
        .map(|o| o.iter().map(|p| DVec2::new(p.x * s.x, p.y * s.y)).collect())
        .collect();
    Region { outlines }
}

/// The 2D part of a node's matrix applied to a region: rows and columns x, y and the
/// translation (z dropped); a singular one removes the object, as OpenSCAD warns; a mirror
/// turns the outlines round so that they keep their orientation.
fn transform(r: &Region, m: &[[f64; 4]; 4], span: Span, ctx: &mut Context) -> Region {
    let a = DAffine2 {
        matrix2: DMat2::from_cols(DVec2::new(m[0][0], m[1][0]), DVec2::new(m[0][1], m[1][1])),
        translation: DVec2::new(m[0][3], m[1][3]),
    };
    if !a.matrix2.is_finite() || !a.translation.is_finite() {
        ctx.warn(
            span,
            "Transformation matrix contains Not-a-Number and/or Infinity - removing object.",
        );
        return Region::default();
    }
    let det = a.matrix2.determinant();
    if det == 0.0 {
        ctx.warn(span, "Scaling a 2D object with 0 - removing object");
        return Region::default();
    }
    let mut outlines: Vec<Vec<DVec2>> = r
        .outlines
        .iter()
        .map(|o| o.iter().map(|p| a.transform_point2(*p)).collect())
        .collect();
    if det < 0.0 {
        for o in &mut outlines {
            o.reverse();
        }
    }
    Region { outlines }
}

/// `square(size, center)`: counter-clockwise from the corner at the origin.
pub fn square(size: [f64; 2], center: bool) -> Region {
    let [x, y] = size;
    if !(x > 0.0 && y > 0.0 && x.is_finite() && y.is_finite()) {
        return Region::default();
    }
    let o = if center {
        DVec2::new(-x / 2.0, -y / 2.0)
    } else {
        DVec2::ZERO
    };
    Region {
        outlines: vec![vec![
            o,
            o + DVec2::new(x, 0.0),
            o + DVec2::new(x, y),
            o + DVec2::new(0.0, y),
        ]],
    }
}

/// `circle(r)` of `n` fragments: vertex i at 360°·i/n, the first on +X, counter-clockwise.
pub fn circle(r: f64, n: u32) -> Region {
    if !(r > 0.0 && r.is_finite()) {
        return Region::default();
    }
    let n = n.max(3);
    let outline = (0..n)
        .map(|i| {
            let phi = 360.0 * f64::from(i) / f64::from(n);
            DVec2::new(r * cos_degrees(phi), r * sin_degrees(phi))
        })
        .collect();
    Region {
        outlines: vec![outline],
    }
}

/// `polygon(points, paths)`, sanitized as OpenSCAD does at the leaf (even-odd union, so path
/// order and winding do not matter).
fn polygon(points: &Value, paths: &Value, span: Span, ctx: &mut Context) -> Region {
    let Some(pts) = points.as_vector() else {
        return Region::default();
    };
    let mut vs = Vec::with_capacity(pts.len());
    for (i, p) in pts.iter().enumerate() {
        let xy = p.as_vector().filter(|v| v.len() >= 2).and_then(|v| {
            let x = v[0].as_number()?;
            let y = v[1].as_number()?;
            (x.is_finite() && y.is_finite()).then_some(DVec2::new(x, y))
        });
        match xy {
            Some(q) => vs.push(q),
            None => {
                ctx.warn(
                    span,
                    format!(
                        "Unable to convert points[{i}] = {} to a vec2 of numbers",
                        p.repr()
                    ),
                );
                return Region::default();
            }
        }
    }
    let mut outlines = Vec::new();
    match paths.as_vector() {
        Some(ps) if !ps.is_empty() => {
            for (pi, path) in ps.iter().enumerate() {
                let Some(idx) = path.as_vector() else {
                    continue;
                };
                let mut o = Vec::with_capacity(idx.len());
                for (j, ix) in idx.iter().enumerate() {
                    let k = ix.as_number().unwrap_or(-1.0);
                    // `(unsigned)toDouble()`: truncated.
                    if k >= 0.0 && (k as usize) < vs.len() {
                        o.push(vs[k as usize]);
                    } else {
                        ctx.warn(
                            span,
                            format!(
                                "Point index {} is out of bounds (from paths[{pi}][{j}])",
                                k as i64
                            ),
                        );
                    }
                }
                outlines.push(o);
            }
        }
        _ => {
            if vs.len() >= 3 {
                outlines.push(vs);
            }
        }
    }
    clip::sanitize(&Region { outlines })
}

/// A 2D `import()`: DXF outlines (sanitized even-odd) or SVG shapes (each even-odd, then
/// united).
fn import(p: &ImportParams, span: Span, ctx: &mut Context) -> Region {
    match p.extension().as_deref() {
        Some("dxf") => dxf_region(p, span, ctx),
        Some("svg") => match crate::formats::svg::read_shapes(&p.path, p.dpi, p.center) {
            Ok(s) => {
                for w in s.warnings {
                    ctx.warn(span, w);
                }
                let shapes: Vec<Region> = s
                    .shapes
                    .into_iter()
                    .map(|outlines| clip::sanitize(&Region { outlines }))
                    .collect();
                union(shapes)
            }
            Err(e) => {
                ctx.warn(span, e);
                Region::default()
            }
        },
        _ => Region::default(),
    }
}

/// The outlines of a DXF file (an `import()`, or an extrusion's `file`), sanitized.
pub fn dxf_region(p: &ImportParams, span: Span, ctx: &mut Context) -> Region {
    let origin = DVec2::from_array(p.origin);
    match crate::formats::dxf::read_outlines(&p.path, &p.layer, origin, p.scale, &p.frag) {
        Ok(d) => {
            for w in d.warnings {
                ctx.warn(span, w);
            }
            clip::sanitize(&Region {
                outlines: d.outlines,
            })
        }
        Err(e) => {
            ctx.warn(span, e);
            Region::default()
        }
    }
}

/// `hull()` of 2D operands: the convex hull of all their vertices, counter-clockwise from the
/// lowest of the leftmost points (CGAL's `convex_hull_2`), not quantised.
fn hull(ops: &[Region]) -> Region {
    let mut pts: Vec<DVec2> = ops
        .iter()
        .flat_map(|r| r.outlines.iter().flatten().copied())
        .collect();
    pts.sort_by(|a, b| a.x.total_cmp(&b.x).then(a.y.total_cmp(&b.y)));
    pts.dedup();
    if pts.len() < 3 {
        return Region::default();
    }
    // Andrew's monotone chain.
    let cross = |o: DVec2, a: DVec2, b: DVec2| (a - o).perp_dot(b - o);
    let mut lower: Vec<DVec2> = Vec::new();
    for &p in &pts {
        while lower.len() >= 2 && cross(lower[lower.len() - 2], lower[lower.len() - 1], p) <= 0.0 {
            lower.pop();
        }
        lower.push(p);
    }
    let mut upper: Vec<DVec2> = Vec::new();
    for &p in pts.iter().rev() {
        while upper.len() >= 2 && cross(upper[upper.len() - 2], upper[upper.len() - 1], p) <= 0.0 {
            upper.pop();
        }
        upper.push(p);
    }
    lower.pop();
    upper.pop();
    lower.extend(upper);
    if lower.len() < 3 {
        return Region::default();
    }
    Region {
        outlines: vec![lower],
    }
}
