//! The scene made render-ready ([`Prepared`]), and tracing a ray through its CSG tree.
//!
//! Leaves sit in one array with their inverse transforms and precomputed shapes (convex planes,
//! mesh BVHs, faceted polygons); the tree is an index tree with each node's world AABB; every
//! union of more than [`UNION_BVH_MIN`] children has a BVH over them.
//!
//! Tracing: a union asks its children (near first, through its BVH) for their first entry and
//! stops at the nearest, as long as the ray starts outside every child; differences and
//! intersections combine full span lists, narrowing the interval to what their first operand
//! covers. Every node is skipped when the ray misses its box within the interval.

use std::collections::HashMap;

use glam::DVec3;
use std::sync::Arc;

use super::bvh::{Bvh, RayInv};
use super::intersect::{
    Convex, Facets, LeafShape, Shape, faceted_frustum, faceted_frustum_mesh, faceted_sphere,
    faceted_sphere_mesh, prepare_mesh, prepare_polyhedron,
};
use super::ray::{Hit, Ray};
use super::span::{self, Spans};
use crate::csg::{Aabb, Csg, Leaf, Primitive, Scene};

/// Tree recursion makes sure of stack room once every this many levels.
const STACK_CHECK_EVERY: u32 = 16;

/// Runs `f` (one level of a tree recursion `depth` deep) with stack room ensured every
/// [`STACK_CHECK_EVERY`] levels: reading the stack's limit costs more than a shallow level.
#[inline(always)]
fn deep<R>(depth: u32, f: impl FnOnce() -> R) -> R {
    if depth % STACK_CHECK_EVERY == STACK_CHECK_EVERY - 1 {
        stacker::maybe_grow(256 * 1024, 2 * 1024 * 1024, f)
    } else {
        f()
    }
}

/// Tile culling ([`Prepared::cull`]) stops at unions with more children than this.
pub const MASK_CHILDREN_MAX: usize = 64;

/// Unions with more children than this get a BVH over them.
pub const UNION_BVH_MIN: usize = 8;

/// One ray being traced, with its slab-test form.
struct Query<'r> {
    ray: &'r Ray,
    ri: RayInv,
}

/// A node of the prepared tree.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct NodeId(pub u32);

#[derive(Debug)]
enum Kind {
    Leaf(u32),
    Union(Option<Box<Bvh>>),
    Difference,
    Intersection,
}

#[derive(Debug)]
struct Node {
    kind: Kind,
    bounds: Aabb,
    first: u32,
    count: u32,
    /// The leaves under it: `leaves.0..leaves.1` (leaves are numbered depth-first).
    leaves: (u32, u32),
}

/// The scene as flat, render-ready data.
#[derive(Debug)]
pub struct Prepared {
    shapes: Vec<LeafShape>,
    sources: Vec<Leaf>,
    nodes: Vec<Node>,
    children: Vec<u32>,
    root: Option<NodeId>,
    background: Vec<NodeId>,
    highlight: Vec<NodeId>,
    warnings: Vec<String>,
    /// For a leaf in a subtracted operand: the leaves (a range of indices, as leaves are
    /// numbered depth-first) of the first operand of the innermost difference subtracting it.
    minuend: Vec<Option<(u32, u32)>>,
    /// Leaves of the model with only unions above them: their whole solid is the model's.
    solid: Vec<bool>,
    /// Per leaf: [`Prepared::leaf_min_width`].
    min_widths: Vec<f64>,
}

/// What a node says about the start of an interval.
enum Probe {
    /// No surface in the interval, and the start is outside.
    Miss,
    /// The start is outside; the first surface is this entry.
    Enter(Hit),
    /// The start is inside (or on the boundary of) the solid: the caller needs spans.
    Inside,
}

use super::beam::Beam;

/// Which nodes of a [`Prepared`] tree can matter to the rays of one [`Beam`] (from
/// [`Prepared::cull`]): per-tile candidate lists. Below a union of more than
/// [`MASK_CHILDREN_MAX`] children nothing is culled (its BVH does it per ray).
#[derive(Clone, Debug, Default)]
pub struct NodeMask {
    active: Vec<u32>,
    open: Vec<u32>,
    /// For an active node, the node that has the same solid for the tile's rays: a union
    /// with one active child is that child, a difference whose subtracted children are all
    /// inactive is its first child (followed down), so a ray skips the levels in between.
    target: Vec<u32>,
    /// For an active node with children (not open): its active children, in order, as a
    /// range of `kid_list` (so that a ray skips the inactive ones without looking at them).
    kid_at: Vec<(u32, u32)>,
    kid_list: Vec<u32>,
    epoch: u32,
}

impl NodeMask {
    fn active(&self, n: u32) -> bool {
        self.active[n as usize] == self.epoch
    }

    /// The active children of active node `n` (not open), in order.
    fn live_kids(&self, n: u32) -> &[u32] {
        let (a, len) = self.kid_at[n as usize];
        &self.kid_list[a as usize..(a + len) as usize]
    }

    /// What to visit for node `n` (active): itself or the descendant with the same solid.
    fn target(&self, n: u32) -> u32 {
        self.target[n as usize]
    }

    /// The mask for the children of node `n`: none below a BVH union.
    fn below(&self, n: u32) -> Option<&NodeMask> {
        if self.open[n as usize] == self.epoch {
            None
        } else {
            Some(self)
        }
    }
}

#[derive(Default)]
struct Builder {
    polys: HashMap<*const crate::csg::Mesh, Shape>,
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
        if let Kind::Difference = kind
            && let Some(&first) = ranges.first()
        {
            for &(lo, hi) in &ranges[1..] {
                for m in &mut self.minuend[lo as usize..hi as usize] {
                    m.get_or_insert(first);
                }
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
            Primitive::Polyhedron(m) => {
                let key = Arc::as_ptr(m);
                if let Some(s) = b.polys.get(&key) {
                    return s.clone();
                }
                let info = prepare_polyhedron(m);
                if let Some(w) = info.warning
                    && !self.warnings.contains(&w)
                {
                    self.warnings.push(w);
                }
                b.polys.insert(key, info.shape.clone());
                info.shape
            }
        }
    }

    /// Warnings found while preparing (open or inside-out polyhedra), each once.
    pub fn warnings(&self) -> &[String] {
        &self.warnings
    }

    /// Number of leaves (valid `Hit::prim` values are below it).
    pub fn leaf_count(&self) -> usize {
        self.shapes.len()
    }

    /// The source leaf of a primitive index (colour, flags, span), if it exists.
    pub fn leaf(&self, prim: u32) -> Option<&Leaf> {
        self.sources.get(prim as usize)
    }

    /// The model's root node, if any.
    pub fn root(&self) -> Option<NodeId> {
        self.root
    }

    /// The background (`%`) trees.
    pub fn background(&self) -> &[NodeId] {
        &self.background
    }

    /// The highlighted (`#`) trees, each alone (their leaves are also part of the model, under
    /// other primitive indices).
    pub fn highlight(&self) -> &[NodeId] {
        &self.highlight
    }

    /// A node's world AABB (empty for an unknown id).
    pub fn bounds(&self, node: NodeId) -> Aabb {
        self.nodes
            .get(node.0 as usize)
            .map_or(Aabb::EMPTY, |n| n.bounds)
    }

    /// The spans of one leaf alone along the whole line, world normals (no culling; for
    /// reference and tests).
    pub fn leaf_spans(&self, prim: u32, ray: &Ray) -> Spans {
        self.shapes
            .get(prim as usize)
            .map_or_else(Spans::new, |s| s.spans(ray))
    }

    /// The first surface of the model in `[t_min, t_max]`.
    pub fn trace(&self, ray: &Ray, t_min: f64, t_max: f64) -> Option<Hit> {
        self.trace_node(self.root?, ray, t_min, t_max)
    }

    /// Marks in `mask` the nodes whose boxes meet `frustum` (and whose parents do).
    pub fn cull(&self, frustum: &Beam, mask: &mut NodeMask) {
        self.reset_mask(mask);
        if let Some(r) = self.root {
            self.cull_node(r.0, frustum, mask, 0);
        }
    }

    /// Marks in `mask` the nodes that hold a leaf of `list` (sorted), as [`Prepared::cull`]
    /// does for the leaves that meet a frustum: for rays that only the leaves of `list` can
    /// meet (a beam whose conservative candidate list it is), tracing under this mask gives
    /// what tracing the whole tree gives.
    pub fn mask_leaves(&self, list: &[u32], mask: &mut NodeMask) {
        self.reset_mask(mask);
        if let Some(r) = self.root {
            let holds = |lo: u32, hi: u32| {
                let j = list.partition_point(|&q| q < lo);
                j < list.len() && list[j] < hi
            };
            self.mark_node(
                r.0,
                &|n: &Node| holds(n.leaves.0, n.leaves.1),
                &|_| true,
                mask,
                0,
            );
        }
    }

    fn reset_mask(&self, mask: &mut NodeMask) {
        if mask.active.len() != self.nodes.len() {
            mask.active = vec![0; self.nodes.len()];
            mask.open = vec![0; self.nodes.len()];
            mask.target = (0..self.nodes.len() as u32).collect();
            mask.kid_at = vec![(0, 0); self.nodes.len()];
            mask.epoch = 0;
        }
        mask.kid_list.clear();
        mask.epoch = mask.epoch.wrapping_add(1);
        if mask.epoch == 0 {
            mask.active.fill(0);
            mask.open.fill(0);
            mask.epoch = 1;
        }
    }

    fn cull_node(&self, ni: u32, f: &Beam, mask: &mut NodeMask, depth: u32) {
        self.mark_node(
            ni,
            &|n: &Node| !f.misses(&n.bounds),
            // The box may meet the beam where the shape does not (a rotated cylinder).
            &|p| {
                let leaf = &self.sources[p as usize];
                !f.to_local(&leaf.transform)
                    .misses_primitive(&leaf.primitive)
            },
            mask,
            depth,
        )
    }

    /// Marks `ni` and what under it `node_ok` and `leaf_ok` keep (see [`NodeMask`]).
    fn mark_node(
        &self,
        ni: u32,
        node_ok: &dyn Fn(&Node) -> bool,
        leaf_ok: &dyn Fn(u32) -> bool,
        mask: &mut NodeMask,
        depth: u32,
    ) {
        deep(depth, || {
            self.mark_node_inner(ni, node_ok, leaf_ok, mask, depth)
        })
    }

    fn mark_node_inner(
        &self,
        ni: u32,
        node_ok: &dyn Fn(&Node) -> bool,
        leaf_ok: &dyn Fn(u32) -> bool,
        mask: &mut NodeMask,
        depth: u32,
    ) {
        let n = &self.nodes[ni as usize];
        if !node_ok(n) {
            return;
        }
        let mut target = ni;
        match &n.kind {
            Kind::Leaf(p) => {
                if !leaf_ok(*p) {
                    return;
                }
            }
            // A large union's children are left to its BVH (culling them per tile would cost
            // more than it saves).
            Kind::Union(Some(_)) if n.count as usize > MASK_CHILDREN_MAX => {
                mask.open[ni as usize] = mask.epoch
            }
            kind => {
                let kids = self.kids(n);
                for &k in kids {
                    self.mark_node(k, node_ok, leaf_ok, mask, depth + 1);
                }
                let live = |k: &&u32| mask.active(**k);
                match kind {
                    Kind::Union(_) => {
                        let mut it = kids.iter().filter(live);
                        match (it.next(), it.next()) {
                            (None, _) => return, // no child meets the tile: nothing here
                            (Some(&k), None) => target = mask.target(k),
                            _ => {}
                        }
                    }
                    Kind::Difference => {
                        if !mask.active(kids[0]) {
                            return;
                        }
                        if !kids[1..].iter().any(|k| mask.active(*k)) {
                            target = mask.target(kids[0]);
                        }
                    }
                    // An intersection with a child that misses the tile is empty there.
                    _ => {
                        if !kids.iter().all(|k| mask.active(*k)) {
                            return;
                        }
                    }
                }
                let a = mask.kid_list.len() as u32;
                for &k in kids {
                    if mask.active(k) {
                        mask.kid_list.push(k);
                    }
                }
                mask.kid_at[ni as usize] = (a, mask.kid_list.len() as u32 - a);
            }
        }
        mask.active[ni as usize] = mask.epoch;
        mask.target[ni as usize] = target;
    }

    /// Appends to `out` the leaves under `node` that can meet `frustum`: a leaf is left out
    /// only when its box or its exact shape misses the beam, when an ancestor's box does, when
    /// an intersection it is under has an operand whose box misses, or when the difference it
    /// is under has a first operand whose box misses (the beam tracer's candidate lists, §2.1).
    /// Conservative: every leaf a ray inside the beam can cross a surface of is kept. What it
    /// appends is sorted (a BVH visits leaves out of order), as lists that
    /// [`Prepared::prune_subtracted`] and [`Prepared::mask_leaves`] read must be.
    pub fn leaves_in(&self, node: NodeId, frustum: &Beam, out: &mut Vec<u32>) {
        if (node.0 as usize) < self.nodes.len() {
            let start = out.len();
            self.leaves_rec(node.0, frustum, out, 0);
            out[start..].sort_unstable();
        }
    }

    fn leaves_rec(&self, ni: u32, f: &Beam, out: &mut Vec<u32>, depth: u32) {
        deep(depth, || {
            let n = &self.nodes[ni as usize];
            if f.misses(&n.bounds) {
                return;
            }
            match &n.kind {
                Kind::Leaf(p) => {
                    if !self.leaf_misses_shape(*p, f) {
                        out.push(*p);
                    }
                }
                Kind::Union(Some(bvh)) => {
                    let kids = self.kids(n);
                    bvh.visit_boxes(
                        |b| !f.misses(b),
                        |i| self.leaves_rec(kids[i as usize], f, out, depth + 1),
                    );
                }
                kind => {
                    // The operands whose boxes must meet the beam for anything here to: all of
                    // an intersection's, a difference's first, none of a plain union's.
                    let kids = self.kids(n);
                    let needed = match kind {
                        Kind::Intersection => kids,
                        Kind::Difference if kids.is_empty() => return,
                        Kind::Difference => &kids[..1],
                        _ => &[],
                    };
                    if needed
                        .iter()
                        .any(|&k| f.misses(&self.nodes[k as usize].bounds))
                    {
                        return;
                    }
                    for &k in kids {
                        self.leaves_rec(k, f, out, depth + 1);
                    }
                }
            }
        })
    }

    /// Whether leaf `prim` certainly misses `frustum`: its world box, then its exact shape in
    /// its canonical frame. `true` for an unknown leaf.
    pub fn leaf_misses(&self, prim: u32, frustum: &Beam) -> bool {
        match self.sources.get(prim as usize) {
            Some(l) => frustum.misses(&l.bounds) || self.leaf_misses_shape(prim, frustum),
            None => true,
        }
    }

    /// [`Prepared::leaf_misses`] for a cube or frustum leaf, trying the separating axis
    /// `hint` (in the leaf's frame) first and leaving in it the axis that separated: beams
    /// tested one after another against the same leaf (sibling regions) are alike. Other
    /// leaves are tested as by `leaf_misses`.
    pub fn leaf_misses_hinted(&self, prim: u32, f: &Beam, hint: &mut Option<DVec3>) -> bool {
        let Some(leaf) = self.sources.get(prim as usize) else {
            return true;
        };
        if !matches!(leaf.primitive, Primitive::Cube | Primitive::Frustum { .. })
            || matches!(self.shapes[prim as usize].shape, Shape::Empty)
        {
            return self.leaf_misses(prim, f);
        }
        if f.misses(&leaf.bounds) {
            return true;
        }
        let shape = &self.shapes[prim as usize];
        let local = || f.to_local_with(&leaf.transform, &shape.inverse);
        // The hint first (it needs the beam in the leaf's frame, which the full test reuses).
        let mut framed = None;
        if let Some(a) = *hint {
            let l = framed.insert(local());
            if l.separates_along(&leaf.primitive, a) {
                return true;
            }
        }
        if middle_ray_meets(shape, f) {
            return false;
        }
        framed
            .unwrap_or_else(local)
            .misses_primitive_axis(&leaf.primitive, hint)
    }

    fn leaf_misses_shape(&self, prim: u32, f: &Beam) -> bool {
        let (leaf, shape) = (&self.sources[prim as usize], &self.shapes[prim as usize]);
        if matches!(shape.shape, Shape::Empty) {
            return true;
        }
        if middle_ray_meets(shape, f) {
            return false;
        }
        let local = f.to_local_with(&leaf.transform, &shape.inverse);
        if local.misses_primitive(&leaf.primitive) {
            return true;
        }
        // Polyhedra, exactly: no face meets the beam (a bounded beam could lie inside the
        // solid without crossing a face, so only unbounded beams are tested so).
        if let Primitive::Polyhedron(m) = &leaf.primitive
            && !matches!(
                local.kind,
                super::beam::BeamKind::Hull { .. } | super::beam::BeamKind::Planes
            )
        {
            return match &shape.shape {
                Shape::Mesh(tm) => !tm.meets_beam(&local),
                Shape::Convex(cv) => {
                    // The middle ray through the solid: keep.
                    if let Some((o, dir, t0, t1)) = local.middle() {
                        let (mut a, mut b) = (t0, t1);
                        for pl in &cv.planes {
                            let (num, den) = (pl.d - pl.n.dot(o), pl.n.dot(dir));
                            if den.abs() < 1e-300 {
                                if num < 0.0 {
                                    b = f64::NEG_INFINITY;
                                }
                            } else if den > 0.0 {
                                b = b.min(num / den);
                            } else {
                                a = a.max(num / den);
                            }
                        }
                        if a < b {
                            return false;
                        }
                    }
                    let inside =
                        |p: &glam::DVec3| local.planes.iter().all(|&(n, d)| n.dot(*p) <= d);
                    if m.points.iter().any(inside) {
                        return false;
                    }
                    let mut pts: smallvec::SmallVec<[glam::DVec3; 16]> = smallvec::SmallVec::new();
                    m.faces.iter().all(|face| {
                        pts.clear();
                        pts.extend(
                            face.iter()
                                .filter_map(|&i| m.points.get(i as usize).copied()),
                        );
                        local.misses_polygon(&pts)
                    })
                }
                _ => false,
            };
        }
        false
    }

    /// Drops from `list[start..]` (sorted) the subtracted leaves whose minuend has no leaf
    /// left in it other than `exclude`: what is subtracted from nothing in the beam changes
    /// nothing there (repeated for nested differences).
    pub fn prune_subtracted(&self, list: &mut Vec<u32>, start: usize, exclude: Option<u32>) {
        loop {
            // Decide on the list as it is, then compact.
            let seg = &list[start..];
            let present = |lo: u32, hi: u32| {
                let j = seg.partition_point(|&q| q < lo);
                seg[j..]
                    .iter()
                    .take_while(|&&q| q < hi)
                    .any(|&q| Some(q) != exclude)
            };
            let keep: smallvec::SmallVec<[bool; 64]> = seg
                .iter()
                .map(|&p| match self.minuend.get(p as usize).copied().flatten() {
                    Some((lo, hi)) => present(lo, hi),
                    None => true,
                })
                .collect();
            if keep.iter().all(|k| *k) {
                return;
            }
            let mut w = start;
            for (i, k) in keep.into_iter().enumerate() {
                if k {
                    list[w] = list[start + i];
                    w += 1;
                }
            }
            list.truncate(w);
        }
    }

    /// The intersectable shape of leaf `prim`.
    pub fn leaf_shape(&self, prim: u32) -> Option<&LeafShape> {
        self.shapes.get(prim as usize)
    }

    /// Whether face `face` of leaf `prim` is flat (a plane in world space too, as affine maps
    /// keep planes): cube faces, convex polyhedra's faces, frustum caps. A mesh's faces may be
    /// non-planar polygons and a sphere or a frustum's side is curved: `false`.
    pub fn face_is_planar(&self, prim: u32, face: u32) -> bool {
        match self.shapes.get(prim as usize).map(|s| &s.shape) {
            Some(Shape::Cube | Shape::Convex(_)) => true,
            Some(Shape::Frustum { .. }) => face != 0,
            _ => false,
        }
    }

    /// For four rays that all see the side of frustum leaf `prim` first (its outside, or its
    /// inside for a subtracted one, `cut`): whether a cap may show between them. The side's
    /// part of the view is not convex (a cap facing the eye, or for the inside one facing
    /// away, cuts an ellipse out of it that can poke into a region without reaching its
    /// corners), so such a region is not uniform when the rays' beam meets a cap's disk that
    /// faces that way. Conservative: `true` when the beam's section by the cap's plane is not
    /// a bounded quad. `eye`: the perspective eye, `None` for parallel rays.
    pub fn cap_may_show(&self, prim: u32, cut: bool, rays: &[Ray; 4], eye: Option<DVec3>) -> bool {
        let Some(sh) = self.shapes.get(prim as usize) else {
            return false;
        };
        let Shape::Frustum { r_bottom, r_top } = sh.shape else {
            return false;
        };
        let inv = &sh.inverse;
        let local = rays.map(|r| (inv.transform_point3(r.origin), inv.transform_vector3(r.dir)));
        let e = eye.map(|e| inv.transform_point3(e));
        for (z, r, outward) in [(0.0, r_bottom, -1.0), (1.0, r_top, 1.0)] {
            // The eye on the cap's outer side (it faces the eye): seen from outside; on the
            // inner side: seen from inside.
            let faces_eye = match e {
                Some(e) => (e.z - z) * outward > 0.0,
                None => local[0].1.z * outward < 0.0,
            };
            if faces_eye == cut {
                continue;
            }
            let mut q = [(0.0f64, 0.0f64); 4];
            for (i, (o, d)) in local.iter().enumerate() {
                let t = (z - o.z) / d.z;
                if !t.is_finite() || (eye.is_some() && t < 0.0) {
                    return true;
                }
                q[i] = (o.x + t * d.x, o.y + t * d.y);
            }
            // The disk (centre at the origin, radius r) meets the convex quad: the centre is
            // inside, or an edge comes within r of it.
            let cross = |a: (f64, f64), b: (f64, f64)| a.0 * b.1 - a.1 * b.0;
            let sides: [f64; 4] = std::array::from_fn(|i| {
                let (a, b) = (q[i], q[(i + 1) % 4]);
                cross((b.0 - a.0, b.1 - a.1), (-a.0, -a.1))
            });
            if sides.iter().all(|&x| x >= 0.0) || sides.iter().all(|&x| x <= 0.0) {
                return true;
            }
            let near = (0..4).any(|i| {
                let (a, b) = (q[i], q[(i + 1) % 4]);
                let (ex, ey) = (b.0 - a.0, b.1 - a.1);
                let len2 = ex * ex + ey * ey;
                let s = if len2 > 0.0 {
                    ((-a.0 * ex - a.1 * ey) / len2).clamp(0.0, 1.0)
                } else {
                    0.0
                };
                let (px, py) = (a.0 + s * ex, a.1 + s * ey);
                px * px + py * py <= r * r * (1.0 + 1e-9) + 1e-18
            });
            if near {
                return true;
            }
        }
        false
    }

    /// Whether leaf `prim` belongs to the model with only unions above it, so that its whole
    /// solid is part of the model's (and blocks light).
    pub fn leaf_is_solid(&self, prim: u32) -> bool {
        self.solid.get(prim as usize).copied().unwrap_or(false)
    }

    /// The eight corners of a parallelepiped holding leaf `prim` (its canonical box under its
    /// transform, much tighter than the world box for a rotated cylinder; the world box for a
    /// polyhedron), numbered as bits (x, y, z).
    pub fn leaf_hull_box(&self, prim: u32) -> Option<[DVec3; 8]> {
        let l = self.sources.get(prim as usize)?;
        let (lo, hi, m) = match l.primitive {
            Primitive::Sphere { .. } => (DVec3::splat(-1.0), DVec3::ONE, Some(&l.transform)),
            Primitive::Cube => (DVec3::ZERO, DVec3::ONE, Some(&l.transform)),
            Primitive::Frustum { .. } => {
                (DVec3::new(-1.0, -1.0, 0.0), DVec3::ONE, Some(&l.transform))
            }
            Primitive::Polyhedron(_) => (l.bounds.min, l.bounds.max, None),
        };
        let mut out = [DVec3::ZERO; 8];
        for (i, o) in out.iter_mut().enumerate() {
            let p = DVec3::new(
                if i & 1 == 0 { lo.x } else { hi.x },
                if i & 2 == 0 { lo.y } else { hi.y },
                if i & 4 == 0 { lo.z } else { hi.z },
            );
            *o = m.map_or(p, |m| m.transform_point3(p));
        }
        out.iter().all(|p| p.is_finite()).then_some(out)
    }

    /// A lower bound on leaf `prim`'s thinnest width (world units: the least distance between
    /// two parallel planes holding it); 0 when none is known. Exact for a cube (a
    /// parallelepiped, whose thinnest width is across a pair of faces) and for a round sphere
    /// under a transform without shear; for a faceted sphere and for a cylinder or cone
    /// without shear, the holding box's times the radius of a ball inside the canonical shape
    /// over the box's largest half-width (see `min_width_of`); 0 for a polyhedron or a sheared
    /// sphere, cylinder or cone.
    pub fn leaf_min_width(&self, prim: u32) -> f64 {
        self.min_widths.get(prim as usize).copied().unwrap_or(0.0)
    }

    /// [`Prepared::leaf_min_width`], worked out (once per leaf, when the scene is prepared).
    fn min_width_of(&self, prim: u32) -> f64 {
        let Some(l) = self.sources.get(prim as usize) else {
            return 0.0;
        };
        let m = &l.transform.matrix3;
        let cols = [m.x_axis, m.y_axis, m.z_axis];
        let square = (0..3).all(|i| {
            let (a, b) = (cols[i], cols[(i + 1) % 3]);
            a.dot(b).abs() <= 1e-9 * a.length() * b.length()
        });
        // Round and faceted spheres and frusta are thinner than their boxes. With orthogonal
        // columns the map is a rotation of a scaling by s_i, so a ball of radius r inside the
        // canonical shape becomes an ellipsoid at least 2·r·min(s_i) across, while the box is
        // 2·h_i·s_i across along axis i (h_i its half-widths): r / max(h_i) times the box's
        // least width is never more than the shape's. The box half-widths are (1, 1, 1) for
        // spheres and (1, 1, 1/2) for frusta.
        let factor = match (&l.primitive, &self.shapes[prim as usize].shape) {
            (Primitive::Cube, _) => 1.0,
            (Primitive::Sphere { .. }, Shape::Sphere) if square => 1.0,
            // A faceted sphere: the ball about the centre touching its nearest face.
            (Primitive::Sphere { .. }, Shape::Convex(c)) if square => c
                .planes
                .iter()
                .map(|p| p.d)
                .fold(f64::INFINITY, f64::min)
                .max(0.0),
            (
                Primitive::Frustum {
                    r_bottom,
                    r_top,
                    fragments,
                },
                shape,
            ) if square => {
                // A polygon's sides are cos(π/n) of its corner radius from the axis.
                let k = match shape {
                    Shape::Frustum { .. } => 1.0,
                    _ => (std::f64::consts::PI / f64::from((*fragments).max(3))).cos(),
                };
                frustum_inball(r_bottom * k, r_top * k)
            }
            _ => return 0.0,
        };
        if !(factor > 0.0) {
            return 0.0;
        }
        let Some(v) = self.leaf_hull_box(prim) else {
            return 0.0;
        };
        let e = [v[1] - v[0], v[2] - v[0], v[4] - v[0]];
        let vol = e[0].dot(e[1].cross(e[2])).abs();
        let w = (0..3)
            .map(|i| vol / e[(i + 1) % 3].cross(e[(i + 2) % 3]).length())
            .fold(f64::INFINITY, f64::min);
        if w.is_finite() { factor * w } else { 0.0 }
    }

    /// Whether leaf `prim` is convex (no ray leaving its surface outwards meets it again).
    pub fn leaf_is_convex(&self, prim: u32) -> bool {
        matches!(
            self.shapes.get(prim as usize).map(|s| &s.shape),
            Some(Shape::Sphere | Shape::Frustum { .. } | Shape::Cube | Shape::Convex(_))
        )
    }

    /// [`Prepared::trace`] for a ray inside the frustum `mask` was culled for: nodes the
    /// mask leaves out are not visited.
    pub fn trace_masked(&self, ray: &Ray, t_min: f64, t_max: f64, mask: &NodeMask) -> Option<Hit> {
        let root = self.root?;
        if mask.active.len() != self.nodes.len() || !mask.active(root.0) {
            return if mask.active.len() == self.nodes.len() {
                None
            } else {
                self.trace(ray, t_min, t_max)
            };
        }
        let target = NodeId(mask.target(root.0));
        self.trace_in(target, ray, t_min, t_max, Some(mask))
    }

    /// The first surface of the solid of `node` in `[t_min, t_max]`: an entry, or the exit if
    /// the ray starts inside.
    pub fn trace_node(&self, node: NodeId, ray: &Ray, t_min: f64, t_max: f64) -> Option<Hit> {
        self.trace_in(node, ray, t_min, t_max, None)
    }

    fn trace_in(
        &self,
        node: NodeId,
        ray: &Ray,
        t_min: f64,
        t_max: f64,
        mask: Option<&NodeMask>,
    ) -> Option<Hit> {
        if !ray.is_valid() || !(t_min <= t_max) || (node.0 as usize) >= self.nodes.len() {
            return None;
        }
        let q = Query {
            ray,
            ri: RayInv::new(ray.origin, ray.dir),
        };
        let h = match self.probe(node.0, &q, t_min, t_max, 0, mask) {
            Probe::Miss => return None,
            Probe::Enter(h) => h,
            Probe::Inside => {
                let s = self.node_spans(node.0, &q, t_min, t_max, 0, mask);
                let sp = s.iter().find(|s| s.exit.t >= t_min)?;
                let h = if sp.enter.t >= t_min {
                    sp.enter
                } else {
                    sp.exit
                };
                if h.t > t_max {
                    return None;
                }
                h
            }
        };
        Some(self.finish(h))
    }

    /// The model's spans along the whole line, world normals.
    pub fn spans(&self, ray: &Ray) -> Spans {
        match self.root {
            Some(r) => self.spans_in(r, ray, f64::NEG_INFINITY, f64::INFINITY),
            None => Spans::new(),
        }
    }

    /// The spans of `node` that overlap `[t_min, t_max]` (whole, not clipped), world normals.
    pub fn spans_in(&self, node: NodeId, ray: &Ray, t_min: f64, t_max: f64) -> Spans {
        if !ray.is_valid() || !(t_min <= t_max) || (node.0 as usize) >= self.nodes.len() {
            return Spans::new();
        }
        let q = Query {
            ray,
            ri: RayInv::new(ray.origin, ray.dir),
        };
        let mut s = self.node_spans(node.0, &q, t_min, t_max, 0, None);
        for sp in s.iter_mut() {
            sp.enter = self.finish(sp.enter);
            sp.exit = self.finish(sp.exit);
        }
        s
    }

    fn finish(&self, mut h: Hit) -> Hit {
        if let Some(s) = self.shapes.get(h.prim as usize) {
            h.normal = s.world_normal(h.normal);
        }
        h
    }

    fn kids(&self, n: &Node) -> &[u32] {
        &self.children[n.first as usize..(n.first + n.count) as usize]
    }

    fn probe(
        &self,
        ni: u32,
        q: &Query<'_>,
        t_min: f64,
        t_max: f64,
        depth: u32,
        mask: Option<&NodeMask>,
    ) -> Probe {
        deep(depth, || self.probe_inner(ni, q, t_min, t_max, depth, mask))
    }

    fn probe_inner(
        &self,
        ni: u32,
        q: &Query<'_>,
        t_min: f64,
        t_max: f64,
        depth: u32,
        mask: Option<&NodeMask>,
    ) -> Probe {
        let (ray, ri) = (q.ray, &q.ri);
        if mask.is_some_and(|m| !m.active(ni)) {
            return Probe::Miss;
        }
        let n = &self.nodes[ni as usize];
        if ri.slab(&n.bounds, t_min, t_max).is_none() {
            return Probe::Miss;
        }
        let mask = mask.and_then(|m| m.below(ni));
        match &n.kind {
            Kind::Leaf(p) => {
                let mut s = Spans::new();
                self.shapes[*p as usize].local_spans_valid(ray, &mut s);
                first(&s, t_min, t_max)
            }
            Kind::Union(bvh) => {
                let kids = mask.map_or_else(|| self.kids(n), |m| m.live_kids(ni));
                let mut best: Option<Hit> = None;
                let mut inside = false;
                let mut visit = |k: u32, lim: f64| -> f64 {
                    if inside {
                        return f64::NEG_INFINITY;
                    }
                    match self.probe(k, q, t_min, lim, depth + 1, mask) {
                        Probe::Enter(h) if best.is_none_or(|b| h.t < b.t) => {
                            best = Some(h);
                            h.t
                        }
                        Probe::Inside => {
                            inside = true;
                            f64::NEG_INFINITY
                        }
                        _ => lim,
                    }
                };
                match bvh {
                    // Under a tile mask the few children that matter are cheaper to scan than
                    // the BVH is to walk.
                    Some(b) if mask.is_none() => {
                        b.traverse(ri, t_min, t_max, |i, lim| visit(kids[i as usize], lim))
                    }
                    _ => {
                        let mut lim = t_max;
                        for &k in kids {
                            let k = match mask {
                                Some(m) if !m.active(k) => continue,
                                Some(m) => m.target(k),
                                None => k,
                            };
                            lim = visit(k, lim);
                            if lim == f64::NEG_INFINITY {
                                break;
                            }
                        }
                    }
                }
                if inside {
                    Probe::Inside
                } else {
                    best.map_or(Probe::Miss, Probe::Enter)
                }
            }
            Kind::Difference | Kind::Intersection => {
                // Read the first span straight from the stack (no copy of the list).
                self.with_spans(ni, q, t_min, t_max, depth, mask, |s| first(s, t_min, t_max))
            }
        }
    }

    /// The spans of `ni` (whose box and mask it checks itself), world normals not applied.
    fn node_spans(
        &self,
        ni: u32,
        q: &Query<'_>,
        t_min: f64,
        t_max: f64,
        depth: u32,
        mask: Option<&NodeMask>,
    ) -> Spans {
        if mask.is_some_and(|m| !m.active(ni))
            || q.ri
                .slab(&self.nodes[ni as usize].bounds, t_min, t_max)
                .is_none()
        {
            return Spans::new();
        }
        let mask = mask.and_then(|m| m.below(ni));
        self.with_spans(ni, q, t_min, t_max, depth, mask, |s| {
            s.iter().copied().collect()
        })
    }

    /// Runs `f` on the spans of `ni` (box and own mask checked by the caller; `mask` applies to
    /// its children), built on this thread's span stack.
    #[allow(clippy::too_many_arguments)]
    fn with_spans<R>(
        &self,
        ni: u32,
        q: &Query<'_>,
        t_min: f64,
        t_max: f64,
        depth: u32,
        mask: Option<&NodeMask>,
        f: impl FnOnce(&[span::Span]) -> R,
    ) -> R {
        SPAN_ARENA.with(|cell| {
            let mut arena = cell.take();
            arena.clear();
            self.spans_into(ni, q, t_min, t_max, depth, &mut arena, mask);
            let r = f(&arena);
            cell.set(arena);
            r
        })
    }

    /// Appends the spans of node `ni` that overlap `[t_min, t_max]` (sorted, disjoint) to
    /// `buf`, which is used as a stack: each node's result replaces what its children appended.
    /// A leaf is handled here, inline in its parent's loop (most visits are leaves).
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn spans_into(
        &self,
        ni: u32,
        q: &Query<'_>,
        t_min: f64,
        t_max: f64,
        depth: u32,
        buf: &mut Vec<span::Span>,
        mask: Option<&NodeMask>,
    ) {
        if let Kind::Leaf(p) = self.nodes[ni as usize].kind {
            return self.leaf_into(p, q.ray, t_min, t_max, buf);
        }
        deep(depth, || {
            self.spans_into_inner(ni, q, t_min, t_max, depth, buf, mask)
        })
    }

    /// Appends leaf `p`'s spans that overlap `[t_min, t_max]` to `buf`.
    #[inline(always)]
    fn leaf_into(&self, p: u32, ray: &Ray, t_min: f64, t_max: f64, buf: &mut Vec<span::Span>) {
        let start = buf.len();
        self.shapes[p as usize].local_spans_valid(ray, buf);
        // Keep only what overlaps the interval (in place; most leaves give one span).
        let overlaps = |s: &span::Span| s.exit.t >= t_min && s.enter.t <= t_max;
        match &buf[start..] {
            [] => {}
            [one] => {
                if !overlaps(one) {
                    buf.truncate(start);
                }
            }
            _ => {
                let mut w = start;
                for r in start..buf.len() {
                    let s = buf[r];
                    if overlaps(&s) {
                        buf[w] = s;
                        w += 1;
                    }
                }
                buf.truncate(w);
            }
        }
    }

    #[allow(clippy::too_many_arguments)]
    fn spans_into_inner(
        &self,
        ni: u32,
        q: &Query<'_>,
        t_min: f64,
        t_max: f64,
        depth: u32,
        buf: &mut Vec<span::Span>,
        mask: Option<&NodeMask>,
    ) {
        let (ray, ri) = (q.ray, &q.ri);
        // The caller has checked that the ray meets this node's box (once is enough).
        let n = &self.nodes[ni as usize];
        let start = buf.len();
        // A child is visited if the mask (for `ni`'s children) keeps it; its own children get
        // the mask below it.
        let keep = |k: u32| mask.is_none_or(|m| m.active(k));
        let to = |k: u32| mask.map_or(k, |m| m.target(k));
        let sub = |k: u32| mask.and_then(|m| m.below(k));
        // Under a mask, only the children it keeps (in order: a difference's first operand
        // stays first, as the difference is active only when it is).
        let kids = mask.map_or_else(|| self.kids(n), |m| m.live_kids(ni));
        match &n.kind {
            Kind::Leaf(p) => self.leaf_into(*p, ray, t_min, t_max, buf),
            Kind::Union(bvh) => {
                let mut lists = 0;
                let mut collect = |k: u32, buf: &mut Vec<span::Span>| {
                    if !keep(k) {
                        return;
                    }
                    let k = to(k);
                    let before = buf.len();
                    self.spans_into(k, q, t_min, t_max, depth + 1, buf, sub(k));
                    if buf.len() > before {
                        lists += 1;
                    }
                };
                match bvh {
                    Some(b) if mask.is_none() => b.traverse(ri, t_min, t_max, |i, lim| {
                        let k = kids[i as usize];
                        if ri
                            .slab(&self.nodes[k as usize].bounds, t_min, t_max)
                            .is_some()
                        {
                            collect(k, buf);
                        }
                        lim
                    }),
                    _ => {
                        for &k in kids {
                            if !keep(k) {
                                continue;
                            }
                            // Cull here: a call per missed child costs more than the test.
                            let b = &self.nodes[k as usize].bounds;
                            if ri.slab(b, t_min, t_max).is_some() {
                                collect(k, buf);
                            }
                        }
                    }
                }
                if lists > 1 {
                    span::union_in_place(buf, start);
                }
            }
            Kind::Intersection | Kind::Difference => {
                let diff = matches!(n.kind, Kind::Difference);
                let k0 = to(kids[0]);
                if keep(kids[0])
                    && ri
                        .slab(&self.nodes[k0 as usize].bounds, t_min, t_max)
                        .is_some()
                {
                    self.spans_into(k0, q, t_min, t_max, depth + 1, buf, sub(k0));
                }
                for &k in &kids[1..] {
                    if buf.len() == start {
                        break;
                    }
                    let lo = buf[start].enter.t.max(t_min);
                    let hi = buf[buf.len() - 1].exit.t.min(t_max);
                    let mid = buf.len();
                    if keep(k) {
                        let k = to(k);
                        if ri.slab(&self.nodes[k as usize].bounds, lo, hi).is_some() {
                            self.spans_into(k, q, lo, hi, depth + 1, buf, sub(k));
                        }
                    }
                    if buf.len() == mid {
                        if !diff {
                            buf.truncate(start);
                        }
                        continue;
                    }
                    let r = if diff {
                        span::difference2(&buf[start..mid], &buf[mid..])
                    } else {
                        span::intersection2(&buf[start..mid], &buf[mid..])
                    };
                    buf.truncate(start);
                    buf.extend_from_slice(&r);
                }
            }
        }
    }
}

/// The beam's middle ray crosses the shape: it meets the beam (exact, one ray test).
/// The radius of a ball inside the frustum from radius `rb` at z = 0 to `rt` at z = 1 (radii
/// as seen from the axis, so a polygon's are its sides'), centred on the axis: the best of
/// 65 heights, each a ball that fits (so the result never exceeds the true inscribed radius).
fn frustum_inball(rb: f64, rt: f64) -> f64 {
    let slope = (rt - rb).hypot(1.0);
    (0..=64)
        .map(|i| {
            let z = f64::from(i) / 64.0;
            // Below the top, above the bottom, and inside the side at every height.
            z.min(1.0 - z).min((rb + (rt - rb) * z) / slope)
        })
        .fold(0.0, f64::max)
}

fn middle_ray_meets(shape: &LeafShape, f: &Beam) -> bool {
    let Some((o, dir, t0, t1)) = f.middle() else {
        return false;
    };
    let mut spans = Spans::new();
    shape.local_spans_into(&Ray::new(o, dir), &mut spans);
    spans.iter().any(|sp| sp.exit.t >= t0 && sp.enter.t <= t1)
}

thread_local! {
    /// Per-thread span stack for [`Prepared::spans_into`].
    static SPAN_ARENA: std::cell::Cell<Vec<span::Span>> = const { std::cell::Cell::new(Vec::new()) };
}

/// A faceted round primitive with more planes than this is traced as a triangle mesh with a
/// BVH (logarithmic in its faces) rather than clipped by every half-space (linear).
pub const CONVEX_MAX_PLANES: u32 = 64;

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

/// What a span list says about the start of `[t_min, t_max]`.
fn first(s: &[span::Span], t_min: f64, t_max: f64) -> Probe {
    match s.iter().find(|s| s.exit.t >= t_min) {
        None => Probe::Miss,
        Some(sp) if sp.enter.t >= t_min => {
            if sp.enter.t <= t_max {
                Probe::Enter(sp.enter)
            } else {
                Probe::Miss
            }
        }
        Some(_) => Probe::Inside,
    }
}
