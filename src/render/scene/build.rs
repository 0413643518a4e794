//! Making the prepared tree from the CSG tree: leaves with their shapes (faceted round
//! primitives shared between equal leaves, meshes prepared once), nodes with their boxes, BVHs
//! over wide unions, and what each leaf needs later (its minuend, whether it is solid, its
//! least width).

use std::collections::HashMap;
use std::sync::Arc;

use super::{CONVEX_MAX_PLANES, Kind, Node, NodeId, Prepared, UNION_BVH_MIN};
use crate::csg::{Aabb, Csg, Leaf, Primitive, Scene};
use crate::render::bvh::Bvh;
use crate::render::extruded::{extrusion_shape, revolution_shape};
use crate::render::intersect::{
    Convex, Facets, LeafShape, Shape, faceted_frustum, faceted_frustum_mesh, faceted_sphere,
    faceted_sphere_mesh, prepare_mesh, prepare_polyhedron,
};

#[derive(Default)]
struct Builder {
    polys: HashMap<*const crate::csg::Mesh, Shape>,
    /// Extrusions' and revolutions' shapes, by their primitive's address.
    extruded: HashMap<*const (), Shape>,
    facets: HashMap<(u8, u32, u64, u64), Shape>,
}

impl Prepared {
    /// Prepares `scene`, drawing round primitives as `facets` says.
    pub fn new(scene: &Scene, facets: Facets) -> Prepared {
        let mut p = Prepared {
            shapes: Vec::new(),
            sources: Vec::new(),
            nodes: Vec::new(),
            children: Vec::new(),
            root: None,
            background: Vec::new(),
            highlight: Vec::new(),
            warnings: Vec::new(),
            minuend: Vec::new(),
            intersected: Vec::new(),
            clip: Vec::new(),
            solid: Vec::new(),
            min_widths: Vec::new(),
        };
        let mut b = Builder::default();
        if let Some(r) = &scene.root {
            p.root = Some(NodeId(p.add(r, facets, &mut b)));
        }
        p.solid = vec![false; p.shapes.len()];
        if let Some(r) = p.root {
            // Down through unions only (an explicit stack: trees may be deep).
            let mut stack = vec![r.0];
            while let Some(ni) = stack.pop() {
                let n = &p.nodes[ni as usize];
                match n.kind {
                    Kind::Leaf(l) => p.solid[l as usize] = true,
                    Kind::Union(_) => stack.extend_from_slice(p.kids(n)),
                    _ => {}
                }
            }
        }
        for bg in &scene.background {
            let id = p.add(bg, facets, &mut b);
            p.background.push(NodeId(id));
        }
        for h in &scene.highlight {
            let id = p.add(h, facets, &mut b);
            p.highlight.push(NodeId(id));
        }
        p.min_widths = (0..p.sources.len() as u32)
            .map(|l| p.min_width_of(l))
            .collect();
        p
    }

    fn add(&mut self, c: &Csg, facets: Facets, b: &mut Builder) -> u32 {
        stacker::maybe_grow(128 * 1024, 4 * 1024 * 1024, || self.add_inner(c, facets, b))
    }

    fn add_inner(&mut self, c: &Csg, facets: Facets, b: &mut Builder) -> u32 {
        let (kids, kind) = match c {
            Csg::Leaf(l) => {
                let prim = self.shapes.len() as u32;
                let shape = self.shape(l, facets, b);
                self.shapes.push(LeafShape::new(&l.transform, shape, prim));
                self.sources.push((**l).clone());
                self.minuend.push(None);
                self.intersected.push(false);
                self.clip.push(l.bounds);
                let id = self.nodes.len() as u32;
                self.nodes.push(Node {
                    kind: Kind::Leaf(prim),
                    bounds: l.bounds,
                    first: 0,
                    count: 0,
                    leaves: (prim, prim + 1),
                });
                return id;
            }
            Csg::Union(k, _) => (k, Kind::Union(None)),
            Csg::Difference(k, _) => (k, Kind::Difference),
            Csg::Intersection(k, _) => (k, Kind::Intersection),
        };
        // Flatten what associativity allows, so that a ray visits fewer nodes: a union's
        // union children, an intersection's intersection children, and a difference's
        // subtracted unions (a − (b ∪ c) = a − b − c).
        let mut flat: Vec<&Csg> = Vec::with_capacity(kids.len());
        for (i, k) in kids.iter().enumerate() {
            let inline = match (&kind, k) {
                (Kind::Union(_), Csg::Union(..)) => true,
                (Kind::Intersection, Csg::Intersection(..)) => true,
                (Kind::Difference, Csg::Union(..)) => i > 0,
                _ => false,
            };
            if inline {
                flatten_into(k, &mut flat);
            } else {
                flat.push(k);
            }
        }
        let leaves_from = self.shapes.len() as u32;
        let mut ranges = Vec::with_capacity(flat.len());
        let mut ids = Vec::with_capacity(flat.len());
        for k in &flat {
            let before = self.shapes.len() as u32;
            ids.push(self.add(k, facets, b));
            ranges.push((before, self.shapes.len() as u32));
        }
        if let Kind::Intersection = kind {
            for m in &mut self.intersected[leaves_from as usize..] {
                *m = true;
            }
        }
        if let Kind::Difference = kind
            && let Some(&first) = ranges.first()
        {
            for &(lo, hi) in &ranges[1..] {
                for m in &mut self.minuend[lo as usize..hi as usize] {
                    m.get_or_insert(first);
                }
            }
        }
        // What a leaf under a difference or an intersection adds to the model lies inside the
        // operation's box (a difference's is its first operand's): its surface outside that
        // box is never drawn, nor shadows anything.
        if matches!(kind, Kind::Difference | Kind::Intersection) {
            let b = c.bounds();
            for clip in &mut self.clip[leaves_from as usize..] {
                *clip = clip.intersection(b);
            }
        }
        let kind = match kind {
            Kind::Union(_) if ids.len() > UNION_BVH_MIN => {
                let boxes: Vec<Aabb> = ids.iter().map(|&i| self.nodes[i as usize].bounds).collect();
                Kind::Union(Some(Box::new(Bvh::build(&boxes))))
            }
            k => k,
        };
        let first = self.children.len() as u32;
        self.children.extend_from_slice(&ids);
        let id = self.nodes.len() as u32;
        self.nodes.push(Node {
            kind,
            bounds: c.bounds(),
            first,
            count: ids.len() as u32,
            leaves: (leaves_from, self.shapes.len() as u32),
        });
        id
    }

    fn shape(&mut self, l: &Leaf, facets: Facets, b: &mut Builder) -> Shape {
        let faceted = |f: u32| facets.faceted(f);
        match &l.primitive {
            Primitive::Sphere { fragments } if faceted(*fragments) => {
                let n = (*fragments).max(3);
                let planes = 2 + (n.div_ceil(2) - 1) * n;
                b.facets
                    .entry((0, n, 0, 0))
                    .or_insert_with(|| {
                        faceted_shape(planes, || faceted_sphere(n), || faceted_sphere_mesh(n))
                    })
                    .clone()
            }
            Primitive::Sphere { .. } => Shape::Sphere,
            Primitive::Frustum {
                r_bottom,
                r_top,
                fragments,
            } if faceted(*fragments) => {
                let (rb, rt, n) = (*r_bottom, *r_top, (*fragments).max(3));
                b.facets
                    .entry((1, n, rb.to_bits(), rt.to_bits()))
                    .or_insert_with(|| {
                        faceted_shape(
                            n + 2,
                            || faceted_frustum(rb, rt, n),
                            || faceted_frustum_mesh(rb, rt, n),
                        )
                    })
                    .clone()
            }
            Primitive::Frustum {
                r_bottom, r_top, ..
            } => Shape::Frustum {
                r_bottom: *r_bottom,
                r_top: *r_top,
            },
            Primitive::Cube => Shape::Cube,
            // Prisms always exactly; revolutions exactly unless faceted; twisted or unevenly
            // scaled extrusions finer than OpenSCAD's mesh unless `--facets exact`.
            Primitive::Extrusion(e) if e.is_prism() || facets != Facets::Exact => b
                .extruded
                .entry(Arc::as_ptr(e).cast())
                .or_insert_with(|| extrusion_shape(e, facets))
                .clone(),
            Primitive::Revolution(r) if !faceted(r.fragments) => b
                .extruded
                .entry(Arc::as_ptr(r).cast())
                .or_insert_with(|| revolution_shape(r, facets))
                .clone(),
            Primitive::Polyhedron(_) | Primitive::Extrusion(_) | Primitive::Revolution(_) => {
                let Some(m) = l.primitive.mesh() else {
                    return Shape::Empty;
                };
                let key = Arc::as_ptr(m);
                if let Some(s) = b.polys.get(&key) {
                    return s.clone();
                }
                let info = prepare_polyhedron(m);
                if let Some(w) = info.warning
                    && !self.warnings.iter().any(|d| d.message == w)
                {
                    let severity = crate::diag::Severity::Warning;
                    self.warnings
                        .push(crate::diag::Diagnostic::at(severity, l.span, w));
                }
                b.polys.insert(key, info.shape.clone());
                info.shape
            }
        }
    }
}

/// The shape of a faceted primitive of `planes` faces: half-spaces when few, a mesh otherwise.
fn faceted_shape(
    planes: u32,
    convex: impl FnOnce() -> Convex,
    mesh: impl FnOnce() -> crate::csg::Mesh,
) -> Shape {
    if planes <= CONVEX_MAX_PLANES {
        Shape::Convex(Arc::new(convex()))
    } else {
        prepare_mesh(&mesh()).shape
    }
}

/// Pushes the operands of a union (or intersection), inlining nested ones of the same kind
/// (iteratively: nesting may be deep).
fn flatten_into<'a>(c: &'a Csg, out: &mut Vec<&'a Csg>) {
    let same = |x: &Csg| {
        matches!(
            (c, x),
            (Csg::Union(..), Csg::Union(..)) | (Csg::Intersection(..), Csg::Intersection(..))
        )
    };
    let mut stack: Vec<&'a Csg> = vec![c];
    while let Some(x) = stack.pop() {
        match x {
            Csg::Union(k, _) | Csg::Intersection(k, _) if same(x) => {
                stack.extend(k.iter().rev());
            }
            _ => out.push(x),
        }
    }
}
