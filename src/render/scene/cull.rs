//! Culling the prepared tree by beams: the tile's node mask ([`Prepared::cull`],
//! [`Prepared::mask_leaves`]), candidate lists ([`Prepared::leaves_in`]), the exact
//! leaf-vs-beam test ([`Prepared::leaf_misses`]) and dropping subtracted leaves whose minuend
//! is gone ([`Prepared::prune_subtracted`]).

use glam::DVec3;

use super::{Kind, MASK_CHILDREN_MAX, Node, NodeId, NodeMask, Prepared, deep};
use crate::csg::Primitive;
use crate::render::beam::{Beam, BeamKind};
use crate::render::intersect::{LeafShape, Shape};
use crate::render::ray::Ray;
use crate::render::span::Spans;

impl Prepared {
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
                    if !f.misses(&self.clip[*p as usize]) && !self.leaf_misses_shape(*p, f) {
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

    /// Whether leaf `prim`'s clip box (its box within every difference and intersection above
    /// it: where it can change the model) misses `frustum`; the leaf's shape is not tested.
    pub fn leaf_clip_misses(&self, prim: u32, frustum: &Beam) -> bool {
        self.clip.get(prim as usize).is_none_or(|b| frustum.misses(b))
    }

    /// Whether leaf `prim` certainly misses `frustum`: its world box clipped by the boxes of
    /// the differences and intersections above it, then its exact shape in its canonical
    /// frame. `true` for an unknown leaf.
    pub fn leaf_misses(&self, prim: u32, frustum: &Beam) -> bool {
        match self.clip.get(prim as usize) {
            Some(b) => frustum.misses(b) || self.leaf_misses_shape(prim, frustum),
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
        if f.misses(&self.clip[prim as usize]) {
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
        if let Some(m) = leaf.primitive.mesh()
            && !matches!(local.kind, BeamKind::Hull { .. } | BeamKind::Planes)
        {
            return match &shape.shape {
                Shape::Mesh(tm) => !tm.meets_beam(&local),
                Shape::Revolution(rv) => {
                    rv.beam_in_hole(&local)
                        || rv.shell.as_ref().is_some_and(|tm| !tm.meets_beam(&local))
                }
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

    /// Whether leaf `prim` is a plain operand: neither subtracted nor under an intersection,
    /// so that its shape is its own wherever no subtracted leaf meets it.
    pub fn leaf_is_plain(&self, prim: u32) -> bool {
        let i = prim as usize;
        self.minuend.get(i).copied().flatten().is_none()
            && !self.intersected.get(i).copied().unwrap_or(true)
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
}

/// The beam's middle ray crosses the shape: it meets the beam (exact, one ray test).
fn middle_ray_meets(shape: &LeafShape, f: &Beam) -> bool {
    let Some((o, dir, t0, t1)) = f.middle() else {
        return false;
    };
    let mut spans = Spans::new();
    shape.local_spans_into(&Ray::new(o, dir), &mut spans);
    spans.iter().any(|sp| sp.exit.t >= t0 && sp.enter.t <= t1)
}
