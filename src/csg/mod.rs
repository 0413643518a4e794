//! The normalised CSG tree the renderer consumes (specified in `docs/csg-tree.md`).
//!
//! [`lower`] turns the evaluated node tree into n-ary unions, differences and intersections of
//! primitives, each in a canonical local frame (unit sphere, unit cube, frustum of height 1,
//! polyhedron) with one affine transform (f64), its colour, its modifier flags and its fragment
//! count. Groups disappear, transforms are composed into the leaves, the outermost colour wins,
//! and degenerate input (zero or negative sizes, NaN, singular matrices) is dropped with a
//! warning rather than passed on.

mod bounds;
mod extrude;
mod lower2d;
mod meshed;

use std::sync::Arc;

pub use bounds::{MAX_PRODUCT_BOXES, preview_bounds};
pub use extrude::{Extrusion, Revolution};

use glam::{DAffine3, DMat3, DVec3};

use crate::diag::{Diagnostic, Severity, Span};
use crate::eval::node::{Fragments, Matrix, Node, NodeKind, Params};
use crate::eval::value::Value;
use crate::geom2d;
use crate::geom2d::text::Fonts;
pub use crate::mesh::Mesh;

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
    /// A 2D region extruded from z = 0 to z = 1 (`linear_extrude`, and 2D objects, which
    /// OpenSCAD's preview draws as slabs).
    Extrusion(Arc<Extrusion>),
    /// A 2D region swept about the Z axis (`rotate_extrude`).
    Revolution(Arc<Revolution>),
}

impl Primitive {
    /// The mesh of a polyhedron, and OpenSCAD's mesh of an extrusion or a revolution (what the
    /// consumers that need vertices or faces use).
    pub fn mesh(&self) -> Option<&Arc<Mesh>> {
        match self {
            Primitive::Polyhedron(m) => Some(m),
            Primitive::Extrusion(e) => Some(&e.faceted),
            Primitive::Revolution(r) => Some(&r.faceted),
            _ => None,
        }
    }
}

/// Modifier flags of a leaf.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Flags {
    /// `#`: drawn highlighted (and still part of the model).
    pub highlight: bool,
    /// `%`: drawn as background, not part of the model.
    pub background: bool,
    /// Inside `render()`: OpenSCAD's preview draws the subtree as one mesh, so colours from
    /// within it are lost and its cut walls take the material colour.
    pub rendered: bool,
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

/// The model: its CSG term, and the background (`%`) and highlighted (`#`) subtrees drawn
/// beside it.
#[derive(Clone, Debug, PartialEq)]
pub struct Scene {
    /// The model (`None` if empty).
    pub root: Option<Csg>,
    /// `%` subtrees: drawn, but not part of the model.
    pub background: Vec<Csg>,
    /// The outermost `#` subtrees, each alone: they stay part of the model and are drawn once
    /// more, translucent, over it (as OpenSCAD's preview draws its highlight products).
    pub highlight: Vec<Csg>,
    /// What lowering said (OpenSCAD's wording or scadbeam's), each once, at the first node that
    /// said it.
    pub warnings: Vec<Diagnostic>,
}

impl Scene {
    /// Adds a warning at the node of `span`.
    fn warn(&mut self, span: Span, message: String) {
        self.warnings
            .push(Diagnostic::at(Severity::Warning, span, message));
    }

    /// Adds a warning at the node of `span` unless the same message was given before.
    fn warn_once(&mut self, span: Span, message: String) {
        if !self.warnings.iter().any(|w| w.message == message) {
            self.warn(span, message);
        }
    }
}

/// `get_fragments_from_r` of OpenSCAD 2021.01.
pub fn fragments(r: f64, f: &Fragments) -> u32 {
    f.for_radius(r)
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
    /// Inside a subtracted operand of a difference (OpenCSG's preview draws 2D objects there
    /// 1.1 units thick instead of 1).
    subtracted: bool,
}

/// The scene being built and what the 2D stage needs on the way.
struct Lowering<'a> {
    scene: Scene,
    fonts: &'a Fonts,
}

impl std::ops::Deref for Lowering<'_> {
    type Target = Scene;
    fn deref(&self) -> &Scene {
        &self.scene
    }
}

impl std::ops::DerefMut for Lowering<'_> {
    fn deref_mut(&mut self) -> &mut Scene {
        &mut self.scene
    }
}

/// Lowers evaluated top-level nodes to the normalised scene (`text()` with the system's
/// fonts only).
pub fn lower(top: &[Node]) -> Scene {
    lower_with_fonts(top, &Fonts::new(&[]))
}

/// Lowers evaluated top-level nodes to the normalised scene, `text()` finding its fonts in
/// `fonts` (the system's and those the model registered with `use <font.ttf>`).
pub fn lower_with_fonts(top: &[Node], fonts: &Fonts) -> Scene {
    let scene = Scene {
        root: None,
        background: Vec::new(),
        highlight: Vec::new(),
        warnings: Vec::new(),
    };
    let mut scene = Lowering { scene, fonts };
    let st = State {
        transform: DAffine3::IDENTITY,
        color: None,
        flags: Flags::default(),
        subtracted: false,
    };
    let kids = lower_children(top, st, &mut scene);
    if let Some(root) = fold_union(kids, &mut scene)
        && let Some(csg) = root.csg
    {
        // `buildCSGTree`: a highlighted root is drawn highlighted and stays the model.
        if root.highlighted {
            scene.highlight.push(csg.clone());
        }
        scene.root = Some(csg);
    }
    scene.scene
}

/// A lowered subtree: a CSG term, or the empty set (`None`: an empty group, a degenerate
/// primitive, an intersection with nothing), and whether it counts as highlighted
/// (`CSGNode::isHighlight`). A subtree that is no term at all (only `%` objects, an
/// unsupported node) is not a `Lowered`: it takes no part in its parent's boolean, while the
/// empty set does (an intersection with it is empty, as in OpenSCAD).
struct Lowered {
    csg: Option<Csg>,
    highlighted: bool,
}

impl Lowered {
    fn empty() -> Lowered {
        Lowered {
            csg: None,
            highlighted: false,
        }
    }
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

fn difference(mut kids: Vec<Csg>) -> Option<Csg> {
    match kids.len() {
        0 => None,
        1 => kids.pop(),
        _ => {
            let b = kids[0].bounds();
            Some(Csg::Difference(kids, b))
        }
    }
}

fn intersection(mut kids: Vec<Csg>) -> Option<Csg> {
    match kids.len() {
        0 => None,
        1 => kids.pop(),
        _ => {
            let b = kids
                .iter()
                .skip(1)
                .fold(kids[0].bounds(), |b, k| b.intersection(k.bounds()));
            Some(Csg::Intersection(kids, b))
        }
    }
}

// How OpenSCAD 2021.01 folds the children of a boolean left to right
// (`CSGTreeEvaluator::applyToChildren`), for `#`: in a union a highlighted operand next to a
// plain one leaves the model and is drawn only as a highlight; two highlighted operands stay
// together, highlighted. In a difference, a highlighted first operand makes the whole
// difference highlighted, and a highlighted subtracted operand is drawn highlighted too while
// it still cuts. In an intersection, two highlighted operands make a highlighted result;
// otherwise each highlighted operand is drawn highlighted and still intersects.

fn fold_union(kids: Vec<Lowered>, scene: &mut Lowering) -> Option<Lowered> {
    let mut any = false;
    let mut acc: Vec<Csg> = Vec::new();
    let mut acc_hl = false;
    for k in kids {
        any = true;
        let Some(c) = k.csg else { continue };
        if acc.is_empty() {
            acc.push(c);
            acc_hl = k.highlighted;
        } else if acc_hl == k.highlighted {
            acc.push(c);
        } else if acc_hl {
            // The highlighted part so far leaves the model.
            if let Some(h) = union(std::mem::take(&mut acc)) {
                scene.highlight.push(h);
            }
            acc.push(c);
            acc_hl = false;
        } else {
            scene.highlight.push(c);
        }
    }
    any.then(|| Lowered {
        csg: union(acc),
        highlighted: acc_hl,
    })
}

fn fold_difference(kids: Vec<Lowered>, scene: &mut Lowering) -> Option<Lowered> {
    let mut it = kids.into_iter();
    let first = it.next()?;
    let hl = first.highlighted;
    let Some(first) = first.csg else {
        // Nothing to cut from; OpenCSG still draws the highlighted operands.
        for k in it {
            if let (true, Some(c)) = (k.highlighted, k.csg) {
                scene.highlight.push(lower2d::unsubtracted(c));
            }
        }
        return Some(Lowered::empty());
    };
    let mut acc = vec![first];
    for k in it {
        let Some(c) = k.csg else { continue };
        if !hl && k.highlighted {
            scene.highlight.push(lower2d::unsubtracted(c.clone()));
        }
        acc.push(c);
    }
    Some(Lowered {
        csg: difference(acc),
        highlighted: hl,
    })
}

fn fold_intersection(kids: Vec<Lowered>, scene: &mut Lowering) -> Option<Lowered> {
    if kids.is_empty() {
        return None;
    }
    if kids.iter().any(|k| k.csg.is_none()) {
        // An intersection with the empty set is empty (pruned, as OpenSCAD prunes it).
        return Some(Lowered::empty());
    }
    let mut it = kids.into_iter();
    let first = it.next()?;
    let mut acc_hl = first.highlighted;
    let mut acc = Vec::from_iter(first.csg);
    for k in it {
        let Some(c) = k.csg else { continue };
        // Two highlighted operands whose boxes miss each other: the intersection is pruned to
        // the empty set, and both are drawn highlighted.
        let pruned = acc
            .iter()
            .fold(c.bounds(), |b, x| b.intersection(x.bounds()))
            .is_empty();
        if !(acc_hl && k.highlighted) || pruned {
            if acc_hl && let Some(h) = intersection(acc.clone()) {
                scene.highlight.push(h);
            }
            if k.highlighted {
                scene.highlight.push(c.clone());
            }
            acc_hl = false;
        }
        acc.push(c);
    }
    Some(Lowered {
        csg: intersection(acc),
        highlighted: acc_hl,
    })
}

fn lower_children(nodes: &[Node], st: State, scene: &mut Lowering) -> Vec<Lowered> {
    nodes
        .iter()
        .filter_map(|n| lower_node(n, st, scene))
        .collect()
}

fn lower_node(n: &Node, st: State, scene: &mut Lowering) -> Option<Lowered> {
    stacker::maybe_grow(128 * 1024, 4 * 1024 * 1024, || {
        lower_node_inner(n, st, scene)
    })
}

fn lower_node_inner(n: &Node, mut st: State, scene: &mut Lowering) -> Option<Lowered> {
    if n.tags.background && !st.flags.background {
        // `%` leaves the model: drawn beside it, never part of a boolean.
        let mut bst = st;
        bst.flags.background = true;
        // OpenCSG draws background objects by themselves: 2D ones 1 unit thick.
        bst.subtracted = false;
        let mut inner = n.clone();
        inner.tags.background = false;
        if let Some(Lowered { csg: Some(c), .. }) = lower_node(&inner, bst, scene) {
            scene.background.push(c);
        }
        return None;
    }
    if n.tags.highlight {
        st.flags.highlight = true;
    }
    let mut l = lower_kind(n, st, scene)?;
    if l.csg.is_none() && st.flags.rendered {
        // `render()` builds its mesh with the geometry evaluator, which skips empty children
        // (`difference() { group(); cube(); }` is the cube there) instead of pruning.
        return None;
    }
    // A `#` node, or any node below one, is highlighted (`t1->setHighlight(true)`).
    l.highlighted |= st.flags.highlight && !st.flags.background;
    Some(l)
}

fn lower_kind(n: &Node, mut st: State, scene: &mut Lowering) -> Option<Lowered> {
    let plain = |c: Option<Csg>| {
        Some(Lowered {
            csg: c,
            highlighted: false,
        })
    };
    // A group-like node without children is the empty set (`CSGNode::createEmptySet`).
    let group = |st: State, scene: &mut Lowering| {
        if n.children.is_empty() {
            return Some(Lowered::empty());
        }
        let kids = lower_children(&n.children, st, scene);
        fold_union(kids, scene)
    };
    match &n.kind {
        NodeKind::Group | NodeKind::Union => group(st, scene),
        NodeKind::Difference | NodeKind::Intersection if n.children.is_empty() => {
            Some(Lowered::empty())
        }
        NodeKind::Difference => {
            let mut kids = Vec::with_capacity(n.children.len());
            for (i, c) in n.children.iter().enumerate() {
                let mut cst = st;
                cst.subtracted |= i > 0;
                kids.extend(lower_node(c, cst, scene));
            }
            fold_difference(kids, scene)
        }
        NodeKind::Intersection => {
            let kids = lower_children(&n.children, st, scene);
            fold_intersection(kids, scene)
        }
        NodeKind::Transform(m) => {
            let a = affine(m);
            let det = a.matrix3.determinant();
            if !det.is_finite() || det.abs() < 1e-300 || !a.translation.is_finite() {
                let w = "dropping a subtree under a singular or non-finite transform";
                scene.warn(n.span, w.into());
                return plain(None);
            }
            st.transform *= a;
            group(st, scene)
        }
        NodeKind::Color(c) => {
            // `if (!state.color().isValid()) state.setColor(node.color)`: a colour with a
            // channel below 0 (`color(alpha = 0.5)`) is not valid, so an inner one replaces
            // it; `render()` keeps only the colour from outside it.
            let valid = |c: &[f64; 4]| c.iter().all(|x| *x >= 0.0);
            if !st.flags.rendered && !st.color.as_ref().is_some_and(valid) {
                st.color = Some(*c);
            }
            group(st, scene)
        }
        NodeKind::Cube { size, center } => {
            let s = DVec3::from_array(*size);
            if !(positive(s.x) && positive(s.y) && positive(s.z)) {
                return plain(None);
            }
            let offset = if *center { -s / 2.0 } else { DVec3::ZERO };
            let local = DAffine3::from_scale_rotation_translation(s, glam::DQuat::IDENTITY, offset);
            plain(Some(leaf(
                Primitive::Cube,
                local,
                unit_box(0.0),
                st,
                n.span,
            )))
        }
        NodeKind::Sphere { r, frag } => {
            if !positive(*r) {
                return plain(None);
            }
            let local = DAffine3::from_scale(DVec3::splat(*r));
            let p = Primitive::Sphere {
                fragments: fragments(*r, frag),
            };
            plain(Some(leaf(p, local, unit_box(-1.0), st, n.span)))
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
                return plain(None);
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
            plain(Some(leaf(p, local, b, st, n.span)))
        }
        NodeKind::Polyhedron(p) => {
            let (points, faces) = (&p.points, &p.faces);
            let mut said = Vec::new();
            let mesh = polyhedron_mesh(points, faces, &mut said);
            for w in said {
                scene.warn(n.span, w);
            }
            let Some(mesh) = mesh else {
                return plain(None);
            };
            // The box of the points the faces use (OpenSCAD's PolySet has no others).
            let Some((min, max)) = mesh.bounds() else {
                return plain(None);
            };
            let b = Aabb { min, max };
            plain(Some(leaf(
                Primitive::Polyhedron(Arc::new(mesh)),
                DAffine3::IDENTITY,
                b,
                st,
                n.span,
            )))
        }
        NodeKind::Other { name, params, .. } => match (*name, params) {
            // render() only changes how OpenSCAD computes the mesh, not the shape.
            ("render", _) => {
                st.flags.rendered = true;
                group(st, scene)
            }
            ("linear_extrude", _) => plain(lower2d::linear_extrude(n, st, scene)),
            ("rotate_extrude", _) => plain(lower2d::rotate_extrude(n, st, scene)),
            _ if geom2d::tree::dim(n) == geom2d::tree::Dim::Two => {
                plain(lower2d::slab(n, st, scene))
            }
            ("hull", _) => plain(meshed::hull(n, st, scene)),
            ("minkowski", _) => plain(meshed::minkowski(n, st, scene)),
            ("resize", Params::Resize { newsize, auto }) => {
                plain(meshed::resize(n, *newsize, *auto, st, scene))
            }
            ("import", Params::Import(p)) => plain(meshed::import(n, p, st, scene)),
            ("surface", Params::Surface(p)) => plain(meshed::surface(n, p, st, scene)),
            (other, _) => {
                scene.warn_once(n.span, format!("{other}() is not rendered yet; skipped"));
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
                    Primitive::Extrusion(e) => format!(
                        "extrusion outlines={} vertices={} scale=[{}, {}] twist={} slices={}",
                        e.region.outlines.len(),
                        e.region.outlines.iter().map(Vec::len).sum::<usize>(),
                        num(e.scale.x),
                        num(e.scale.y),
                        num(e.twist),
                        e.slices
                    ),
                    Primitive::Revolution(r) => format!(
                        "revolution outlines={} vertices={} angle={} fragments={}",
                        r.region.outlines.len(),
                        r.region.outlines.iter().map(Vec::len).sum::<usize>(),
                        num(r.angle),
                        r.fragments
                    ),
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
    for h in &scene.highlight {
        out.push_str("highlight\n");
        node(h, 1, &mut out);
    }
    for w in &scene.warnings {
        out.push_str(&format!("warning: {}\n", w.message));
    }
    out
}
