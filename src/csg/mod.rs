//! The normalised CSG tree the renderer consumes (specified in `docs/csg-tree.md`).
//!
//! [`lower`] turns the evaluated node tree into n-ary unions, differences and intersections of
//! primitives, each in a canonical local frame (unit sphere, unit cube, frustum of height 1,
//! polyhedron) with one affine transform (f64), its colour, its modifier flags and its fragment
//! count. Groups disappear, transforms are composed into the leaves, the outermost colour wins,
//! and degenerate input (zero or negative sizes, NaN, singular matrices) is dropped with a
//! warning rather than passed on.

use std::sync::Arc;

use glam::{DAffine3, DMat3, DVec3};

use crate::diag::Span;
use crate::eval::node::{Fragments, Matrix, Node, NodeKind};
use crate::eval::value::Value;

/// An axis-aligned bounding box.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Aabb {
    /// Smallest corner.
    pub min: DVec3,
    /// Largest corner.
    pub max: DVec3,
}

impl Aabb {
    /// The empty box (union identity).
    pub const EMPTY: Aabb = Aabb {
        min: DVec3::splat(f64::INFINITY),
        max: DVec3::splat(f64::NEG_INFINITY),
    };

    /// Whether the box contains no point.
    pub fn is_empty(&self) -> bool {
        self.min.x > self.max.x || self.min.y > self.max.y || self.min.z > self.max.z
    }

    /// The smallest box containing both.
    pub fn union(self, o: Aabb) -> Aabb {
        Aabb {
            min: self.min.min(o.min),
            max: self.max.max(o.max),
        }
    }

    /// The overlap of both (possibly empty).
    pub fn intersection(self, o: Aabb) -> Aabb {
        Aabb {
            min: self.min.max(o.min),
            max: self.max.min(o.max),
        }
    }

    /// The box of the 8 transformed corners.
    pub fn transformed(self, t: &DAffine3) -> Aabb {
        if self.is_empty() {
            return self;
        }
        let mut b = Aabb::EMPTY;
        for i in 0..8 {
            let c = DVec3::new(
                if i & 1 == 0 { self.min.x } else { self.max.x },
                if i & 2 == 0 { self.min.y } else { self.max.y },
                if i & 4 == 0 { self.min.z } else { self.max.z },
            );
            let p = t.transform_point3(c);
            b.min = b.min.min(p);
            b.max = b.max.max(p);
        }
        b
    }
}

/// A closed triangle-or-polygon mesh in its own frame.
#[derive(Clone, Debug, PartialEq)]
pub struct Mesh {
    /// Vertex positions.
    pub points: Vec<DVec3>,
    /// Faces as vertex indices, counter-clockwise seen from outside (OpenSCAD's clockwise input
    /// reversed).
    pub faces: Vec<Vec<u32>>,
}

/// A primitive in its canonical local frame.
#[derive(Clone, Debug, PartialEq)]
pub enum Primitive {
    /// The unit sphere about the origin, drawn with `fragments` segments when faceted.
    Sphere {
        /// OpenSCAD's fragment count for the true radius.
        fragments: u32,
    },
    /// The frustum from radius `r_bottom` at z = 0 to `r_top` at z = 1; the larger is 1.
    Frustum {
        /// Radius at z = 0 (0..=1).
        r_bottom: f64,
        /// Radius at z = 1 (0..=1).
        r_top: f64,
        /// OpenSCAD's fragment count for the larger true radius.
        fragments: u32,
    },
    /// The unit cube [0, 1]³.
    Cube,
    /// A polyhedron (points in the local frame are the given ones).
    Polyhedron(Arc<Mesh>),
}

/// Modifier flags of a leaf.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Flags {
    /// `#`: drawn highlighted (and still part of the model).
    pub highlight: bool,
    /// `%`: drawn as background, not part of the model.
    pub background: bool,
}

/// A primitive placed in the world.
#[derive(Clone, Debug, PartialEq)]
pub struct Leaf {
    /// The primitive in its canonical frame.
    pub primitive: Primitive,
    /// Local frame → world.
    pub transform: DAffine3,
    /// RGBA 0..1, if a `color()` applies (the outermost one).
    pub color: Option<[f64; 4]>,
    /// Modifiers.
    pub flags: Flags,
    /// World-space bounds.
    pub bounds: Aabb,
    /// The instantiation it came from.
    pub span: Span,
}

/// A node of the normalised tree.
#[derive(Clone, Debug, PartialEq)]
pub enum Csg {
    /// A primitive.
    Leaf(Box<Leaf>),
    /// Everything in any child.
    Union(Vec<Csg>, Aabb),
    /// The first child minus all others.
    Difference(Vec<Csg>, Aabb),
    /// What all children share.
    Intersection(Vec<Csg>, Aabb),
}

impl Csg {
    /// World-space bounds.
    pub fn bounds(&self) -> Aabb {
        match self {
            Csg::Leaf(l) => l.bounds,
            Csg::Union(_, b) | Csg::Difference(_, b) | Csg::Intersection(_, b) => *b,
        }
    }

    /// Number of leaves.
    pub fn leaf_count(&self) -> usize {
        match self {
            Csg::Leaf(_) => 1,
            Csg::Union(c, _) | Csg::Difference(c, _) | Csg::Intersection(c, _) => {
                c.iter().map(Csg::leaf_count).sum()
            }
        }
    }
}

/// The model: its CSG term and the background (`%`) objects drawn beside it.
#[derive(Clone, Debug, PartialEq)]
pub struct Scene {
    /// The model (`None` if empty).
    pub root: Option<Csg>,
    /// `%` subtrees: drawn, but not part of the model.
    pub background: Vec<Csg>,
    /// Warnings (OpenSCAD wording or scadbeam's), without location.
    pub warnings: Vec<String>,
}

/// `get_fragments_from_r` of OpenSCAD 2021.01.
pub fn fragments(r: f64, f: &Fragments) -> u32 {
    const GRID_FINE: f64 = 0.000_000_953_674_316_406_25;
    if r < GRID_FINE || f.fn_.is_infinite() || f.fn_.is_nan() {
        return 3;
    }
    if f.fn_ > 0.0 {
        return if f.fn_ >= 3.0 { f.fn_ as u32 } else { 3 };
    }
    let fa = f.fa.max(0.01);
    let fs = f.fs.max(0.01);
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

fn affine(m: &Matrix) -> DAffine3 {
    DAffine3 {
        matrix3: DMat3::from_cols(
            DVec3::new(m[0][0], m[1][0], m[2][0]),
            DVec3::new(m[0][1], m[1][1], m[2][1]),
            DVec3::new(m[0][2], m[1][2], m[2][2]),
        ),
        translation: DVec3::new(m[0][3], m[1][3], m[2][3]),
    }
}

#[derive(Clone, Copy)]
struct State {
    transform: DAffine3,
    color: Option<[f64; 4]>,
    flags: Flags,
}

/// Lowers evaluated top-level nodes to the normalised scene.
pub fn lower(top: &[Node]) -> Scene {
    let mut scene = Scene {
        root: None,
        background: Vec::new(),
        warnings: Vec::new(),
    };
    let st = State {
        transform: DAffine3::IDENTITY,
        color: None,
        flags: Flags::default(),
    };
    let mut kids = Vec::new();
    for n in top {
        if let Some(c) = lower_node(n, st, &mut scene) {
            kids.push(c);
        }
    }
    scene.root = union(kids);
    scene
}

fn union(mut kids: Vec<Csg>) -> Option<Csg> {
    match kids.len() {
        0 => None,
        1 => kids.pop(),
        _ => {
            let b = kids.iter().fold(Aabb::EMPTY, |b, k| b.union(k.bounds()));
            Some(Csg::Union(kids, b))
        }
    }
}

fn lower_children(nodes: &[Node], st: State, scene: &mut Scene) -> Vec<Csg> {
    nodes
        .iter()
        .filter_map(|n| lower_node(n, st, scene))
        .collect()
}

fn lower_node(n: &Node, st: State, scene: &mut Scene) -> Option<Csg> {
    stacker::maybe_grow(128 * 1024, 4 * 1024 * 1024, || {
        lower_node_inner(n, st, scene)
    })
}

fn lower_node_inner(n: &Node, mut st: State, scene: &mut Scene) -> Option<Csg> {
    if n.tags.background && !st.flags.background {
        // `%` leaves the model: drawn beside it, never part of a boolean.
        let mut bst = st;
        bst.flags.background = true;
        let mut inner = n.clone();
        inner.tags.background = false;
        if let Some(c) = lower_node(&inner, bst, scene) {
            scene.background.push(c);
        }
        return None;
    }
    if n.tags.highlight {
        st.flags.highlight = true;
    }
    match &n.kind {
        NodeKind::Group | NodeKind::Union => union(lower_children(&n.children, st, scene)),
        NodeKind::Difference => {
            let mut kids = lower_children(&n.children, st, scene);
            if kids.is_empty() {
                return None;
            }
            if kids.len() == 1 {
                return kids.pop();
            }
            let b = kids[0].bounds();
            Some(Csg::Difference(kids, b))
        }
        NodeKind::Intersection => {
            let mut kids = lower_children(&n.children, st, scene);
            if kids.len() <= 1 {
                return kids.pop();
            }
            let b = kids
                .iter()
                .skip(1)
                .fold(kids[0].bounds(), |b, k| b.intersection(k.bounds()));
            Some(Csg::Intersection(kids, b))
        }
        NodeKind::Transform(m) => {
            let a = affine(m);
            let det = a.matrix3.determinant();
            if !det.is_finite() || det.abs() < 1e-300 || !a.translation.is_finite() {
                scene
                    .warnings
                    .push("dropping a subtree under a singular or non-finite transform".into());
                return None;
            }
            st.transform *= a;
            union(lower_children(&n.children, st, scene))
        }
        NodeKind::Color(c) => {
            if st.color.is_none() && c.iter().all(|x| *x >= 0.0) {
                st.color = Some(*c);
            }
            union(lower_children(&n.children, st, scene))
        }
        NodeKind::Cube { size, center } => {
            let s = DVec3::from_array(*size);
            if !(positive(s.x) && positive(s.y) && positive(s.z)) {
                return None;
            }
            let offset = if *center { -s / 2.0 } else { DVec3::ZERO };
            let local = DAffine3::from_scale_rotation_translation(s, glam::DQuat::IDENTITY, offset);
            Some(leaf(Primitive::Cube, local, unit_box(0.0), st, n.span))
        }
        NodeKind::Sphere { r, frag } => {
            if !positive(*r) {
                return None;
            }
            let local = DAffine3::from_scale(DVec3::splat(*r));
            let p = Primitive::Sphere {
                fragments: fragments(*r, frag),
            };
            Some(leaf(p, local, unit_box(-1.0), st, n.span))
        }
        NodeKind::Cylinder {
            h,
            r1,
            r2,
            center,
            frag,
        } => {
            let rmax = r1.max(*r2);
            if !positive(*h) || !positive(rmax) || *r1 < 0.0 || *r2 < 0.0 {
                return None;
            }
            let z0 = if *center { -h / 2.0 } else { 0.0 };
            let local = DAffine3::from_scale_rotation_translation(
                DVec3::new(rmax, rmax, *h),
                glam::DQuat::IDENTITY,
                DVec3::new(0.0, 0.0, z0),
            );
            let p = Primitive::Frustum {
                r_bottom: r1 / rmax,
                r_top: r2 / rmax,
                fragments: fragments(rmax, frag),
            };
            let b = Aabb {
                min: DVec3::new(-1.0, -1.0, 0.0),
                max: DVec3::new(1.0, 1.0, 1.0),
            };
            Some(leaf(p, local, b, st, n.span))
        }
        NodeKind::Polyhedron(p) => {
            let (points, faces) = (&p.points, &p.faces);
            let mesh = polyhedron_mesh(points, faces, &mut scene.warnings)?;
            let b = mesh
                .points
                .iter()
                .fold(Aabb::EMPTY, |b, p| b.union(Aabb { min: *p, max: *p }));
            Some(leaf(
                Primitive::Polyhedron(Arc::new(mesh)),
                DAffine3::IDENTITY,
                b,
                st,
                n.span,
            ))
        }
        NodeKind::Other { name, .. } => match *name {
            // render() only changes how OpenSCAD computes the mesh, not the shape.
            "render" => union(lower_children(&n.children, st, scene)),
            other => {
                let w = format!("{other}() is not rendered yet; skipped");
                if !scene.warnings.contains(&w) {
                    scene.warnings.push(w);
                }
                None
            }
        },
    }
}

/// Finite and greater than zero.
fn positive(x: f64) -> bool {
    x > 0.0 && x.is_finite()
}

fn unit_box(lo: f64) -> Aabb {
    Aabb {
        min: DVec3::splat(lo),
        max: DVec3::splat(1.0),
    }
}

fn leaf(p: Primitive, local: DAffine3, local_box: Aabb, st: State, span: Span) -> Csg {
    let transform = st.transform * local;
    Csg::Leaf(Box::new(Leaf {
        primitive: p,
        transform,
        color: st.color,
        flags: st.flags,
        bounds: local_box.transformed(&transform),
        span,
    }))
}

/// Points and faces of a `polyhedron()`: bad indices are dropped with a warning, faces with
/// fewer than three valid indices too, and the clockwise-from-outside faces are reversed.
fn polyhedron_mesh(points: &Value, faces: &Value, warnings: &mut Vec<String>) -> Option<Mesh> {
    let pts: Vec<DVec3> = points
        .as_vector()?
        .iter()
        .map(|p| {
            let c = p.as_vector().unwrap_or(&[]);
            let g = |i: usize| c.get(i).and_then(Value::as_number).unwrap_or(0.0);
            DVec3::new(g(0), g(1), g(2))
        })
        .collect();
    if pts.iter().any(|p| !p.is_finite()) {
        warnings.push("polyhedron with non-finite points dropped".into());
        return None;
    }
    let mut out = Vec::new();
    for f in faces.as_vector()? {
        let Some(idx) = f.as_vector() else { continue };
        let mut face = Vec::new();
        for i in idx {
            match i.as_number() {
                Some(x) if x >= 0.0 && (x as usize) < pts.len() && x.fract() == 0.0 => {
                    face.push(x as u32)
                }
                _ => warnings.push(format!(
                    "Point index {} is out of bounds (from 0 to {})",
                    i.repr(),
                    pts.len().saturating_sub(1)
                )),
            }
        }
        if face.len() >= 3 {
            face.reverse();
            out.push(face);
        }
    }
    if out.is_empty() {
        return None;
    }
    Some(Mesh {
        points: pts,
        faces: out,
    })
}

/// A compact, deterministic text dump of a scene, for snapshot tests: one node a line.
pub fn dump(scene: &Scene) -> String {
    fn num(v: f64) -> String {
        crate::syntax::print::number(v)
    }
    fn vec3(v: DVec3) -> String {
        format!("[{}, {}, {}]", num(v.x), num(v.y), num(v.z))
    }
    fn node(c: &Csg, depth: usize, out: &mut String) {
        let pad = "  ".repeat(depth);
        let (name, kids) = match c {
            Csg::Leaf(l) => {
                let p = match &l.primitive {
                    Primitive::Sphere { fragments } => format!("sphere fragments={fragments}"),
                    Primitive::Frustum {
                        r_bottom,
                        r_top,
                        fragments,
                    } => format!(
                        "frustum r_bottom={} r_top={} fragments={fragments}",
                        num(*r_bottom),
                        num(*r_top)
                    ),
                    Primitive::Cube => "cube".to_string(),
                    Primitive::Polyhedron(m) => {
                        format!(
                            "polyhedron points={} faces={}",
                            m.points.len(),
                            m.faces.len()
                        )
                    }
                };
                let t = &l.transform;
                let m = t.matrix3;
                out.push_str(&format!(
                    "{pad}{p}\n{pad}  x={} y={} z={} t={}\n",
                    vec3(m.x_axis),
                    vec3(m.y_axis),
                    vec3(m.z_axis),
                    vec3(t.translation)
                ));
                if let Some(col) = l.color {
                    out.push_str(&format!(
                        "{pad}  color=[{}, {}, {}, {}]\n",
                        num(col[0]),
                        num(col[1]),
                        num(col[2]),
                        num(col[3])
                    ));
                }
                if l.flags.highlight {
                    out.push_str(&format!("{pad}  highlight\n"));
                }
                out.push_str(&format!(
                    "{pad}  bounds={} {}\n",
                    vec3(l.bounds.min),
                    vec3(l.bounds.max)
                ));
                return;
            }
            Csg::Union(k, _) => ("union", k),
            Csg::Difference(k, _) => ("difference", k),
            Csg::Intersection(k, _) => ("intersection", k),
        };
        let b = c.bounds();
        out.push_str(&format!(
            "{pad}{name} bounds={} {}\n",
            vec3(b.min),
            vec3(b.max)
        ));
        for k in kids {
            node(k, depth + 1, out);
        }
    }
    let mut out = String::new();
    match &scene.root {
        Some(r) => node(r, 0, &mut out),
        None => out.push_str("empty\n"),
    }
    for b in &scene.background {
        out.push_str("background\n");
        node(b, 1, &mut out);
    }
    for w in &scene.warnings {
        out.push_str(&format!("warning: {w}\n"));
    }
    out
}
