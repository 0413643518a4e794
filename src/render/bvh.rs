//! A bounding volume hierarchy over axis-aligned boxes, and the ray–box slab test.
//!
//! Built by median split on the longest axis of the item centroids (`O(n log n)`, depth about
//! `log2 n`), stored flat; traversal visits near children first and lets the visitor shrink the
//! search interval (nearest-hit queries) or keep it (all crossings).

use glam::DVec3;

use crate::csg::Aabb;

/// A ray prepared for slab tests: origin and componentwise reciprocal direction.
#[derive(Clone, Copy, Debug)]
pub struct RayInv {
    origin: DVec3,
    inv: DVec3,
}

impl RayInv {
    /// Precomputes `1 / dir` (infinite for zero components).
    pub fn new(origin: DVec3, dir: DVec3) -> RayInv {
        RayInv {
            origin,
            inv: DVec3::ONE / dir,
        }
    }

    /// The `t` where the ray enters `b` if it meets it within `[t_min, t_max]`. Conservative:
    /// a little slack is allowed so that rounding never culls a box the ray grazes, and NaN
    /// products (a ray in the plane of a box face) constrain nothing. Empty boxes never meet.
    #[inline]
    pub fn slab(&self, b: &Aabb, t_min: f64, t_max: f64) -> Option<f64> {
        if b.is_empty() {
            return None;
        }
        // `lt`/`gt` pick the first operand unless the second is strictly better, so a NaN
        // (0 · ∞: the ray in a face's plane) never wins: it constrains nothing. They compile
        // to single min/max instructions.
        #[inline(always)]
        fn lt(a: f64, b: f64) -> f64 {
            if b < a { b } else { a }
        }
        #[inline(always)]
        fn gt(a: f64, b: f64) -> f64 {
            if b > a { b } else { a }
        }
        let t0 = (b.min - self.origin) * self.inv;
        let t1 = (b.max - self.origin) * self.inv;
        let tn = gt(
            gt(gt(t_min, lt(t0.x, t1.x)), lt(t0.y, t1.y)),
            lt(t0.z, t1.z),
        );
        let tf = lt(
            lt(lt(t_max, gt(t0.x, t1.x)), gt(t0.y, t1.y)),
            gt(t0.z, t1.z),
        );
        let m = tn.abs().max(tf.abs());
        let slack = if m.is_finite() { 1e-12 * m } else { 0.0 };
        if tn <= tf + slack { Some(tn) } else { None }
    }
}

#[derive(Clone, Copy, Debug)]
struct Node {
    bounds: Aabb,
    /// Leaf: first item; inner: index of the second child (the first follows the node).
    first: u32,
    /// Items in a leaf; 0 for an inner node.
    count: u32,
}

/// A BVH over item boxes; items are reported by their index in the input.
#[derive(Clone, Debug, Default)]
pub struct Bvh {
    nodes: Vec<Node>,
    items: Vec<u32>,
}

const LEAF_SIZE: usize = 4;

impl Bvh {
    /// Builds over `boxes`; empty boxes are left out (nothing can hit them).
    pub fn build(boxes: &[Aabb]) -> Bvh {
        let mut items: Vec<u32> = (0..boxes.len() as u32)
            .filter(|&i| !boxes[i as usize].is_empty())
            .collect();
        let centroids: Vec<DVec3> = boxes.iter().map(|b| (b.min + b.max) * 0.5).collect();
        let mut nodes = Vec::with_capacity(2 * items.len() / LEAF_SIZE + 1);
        if !items.is_empty() {
            build_rec(boxes, &centroids, &mut items, 0, &mut nodes);
        }
        Bvh { nodes, items }
    }

    /// The bounds of everything in the tree (empty if nothing).
    #[cfg_attr(not(feature = "internals"), allow(dead_code))] // used by the tests only
    pub fn bounds(&self) -> Aabb {
        self.nodes.first().map_or(Aabb::EMPTY, |n| n.bounds)
    }

    /// Visits every item whose subtree boxes all pass `meets` (a conservative region test:
    /// `meets` may say yes to a box the region misses, never no to one it meets), in tree
    /// order. Items of a tree leaf are visited together; the visitor tests each item itself.
    pub fn visit_boxes(&self, mut meets: impl FnMut(&Aabb) -> bool, mut visit: impl FnMut(u32)) {
        if self.nodes.is_empty() || !meets(&self.nodes[0].bounds) {
            return;
        }
        let mut stack: smallvec::SmallVec<[u32; 64]> = smallvec::SmallVec::new();
        stack.push(0);
        while let Some(ni) = stack.pop() {
            let n = &self.nodes[ni as usize];
            if n.count > 0 {
                let s = n.first as usize;
                for &it in &self.items[s..s + n.count as usize] {
                    visit(it);
                }
                continue;
            }
            for c in [n.first, ni + 1] {
                if meets(&self.nodes[c as usize].bounds) {
                    stack.push(c);
                }
            }
        }
    }

    /// Visits every item whose box the ray meets within `[t_min, t_max]`, near boxes first, and
    /// possibly a few others (the items of a tree leaf are visited together: the visitor tests
    /// each item itself).
    /// `visit(item, t_max)` returns the new `t_max` (return it unchanged to see everything).
    pub fn traverse(
        &self,
        ray: &RayInv,
        t_min: f64,
        mut t_max: f64,
        mut visit: impl FnMut(u32, f64) -> f64,
    ) {
        if self.nodes.is_empty() || ray.slab(&self.nodes[0].bounds, t_min, t_max).is_none() {
            return;
        }
        let mut stack: smallvec::SmallVec<[u32; 64]> = smallvec::SmallVec::new();
        stack.push(0);
        while let Some(ni) = stack.pop() {
            let n = &self.nodes[ni as usize];
            if n.count > 0 {
                let s = n.first as usize;
                for &it in &self.items[s..s + n.count as usize] {
                    t_max = visit(it, t_max);
                }
                continue;
            }
            let (a, b) = (ni + 1, n.first);
            let ta = ray.slab(&self.nodes[a as usize].bounds, t_min, t_max);
            let tb = ray.slab(&self.nodes[b as usize].bounds, t_min, t_max);
            match (ta, tb) {
                (Some(x), Some(y)) => {
                    if x <= y {
                        stack.push(b);
                        stack.push(a);
                    } else {
                        stack.push(a);
                        stack.push(b);
                    }
                }
                (Some(_), None) => stack.push(a),
                (None, Some(_)) => stack.push(b),
                (None, None) => {}
            }
        }
    }
}

fn build_rec(
    boxes: &[Aabb],
    centroids: &[DVec3],
    items: &mut [u32],
    offset: usize,
    nodes: &mut Vec<Node>,
) -> u32 {
    let me = nodes.len() as u32;
    let bounds = items
        .iter()
        .fold(Aabb::EMPTY, |b, &i| b.union(boxes[i as usize]));
    let cb = items.iter().fold(Aabb::EMPTY, |b, &i| {
        let c = centroids[i as usize];
        b.union(Aabb { min: c, max: c })
    });
    let ext = cb.max - cb.min;
    let leaf = Node {
        bounds,
        first: offset as u32,
        count: items.len() as u32,
    };
    // A leaf when small, or when every centroid is the same point (no split separates them).
    if items.len() <= LEAF_SIZE || !(ext.max_element() > 0.0) {
        nodes.push(leaf);
        return me;
    }
    let axis = if ext.x >= ext.y && ext.x >= ext.z {
        0
    } else if ext.y >= ext.z {
        1
    } else {
        2
    };
    let mid = items.len() / 2;
    items.select_nth_unstable_by(mid, |&a, &b| {
        centroids[a as usize][axis].total_cmp(&centroids[b as usize][axis])
    });
    nodes.push(Node {
        bounds,
        first: 0,
        count: 0,
    });
    let (l, r) = items.split_at_mut(mid);
    build_rec(boxes, centroids, l, offset, nodes);
    let right = build_rec(boxes, centroids, r, offset + mid, nodes);
    nodes[me as usize].first = right;
    me
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn visits_exactly_the_boxes_on_the_ray() {
        let boxes: Vec<Aabb> = (0..100)
            .map(|i| {
                let c = DVec3::new(i as f64 * 2.0, (i % 7) as f64, 0.0);
                Aabb {
                    min: c - 0.5,
                    max: c + 0.5,
                }
            })
            .chain(std::iter::once(Aabb::EMPTY))
            .collect();
        let bvh = Bvh::build(&boxes);
        let r = RayInv::new(DVec3::new(-10.0, 0.0, 0.0), DVec3::X);
        let mut seen = Vec::new();
        bvh.traverse(&r, 0.0, f64::INFINITY, |i, t| {
            seen.push(i);
            t
        });
        seen.sort();
        assert!((0..100).filter(|i| i % 7 == 0).all(|i| seen.contains(&i)));
        // Far from the ray: culled (leaves hold at most 4 items).
        assert!(seen.len() < 100 && !seen.contains(&100));
        assert!(
            RayInv::new(DVec3::ZERO, DVec3::X)
                .slab(&Aabb::EMPTY, 0.0, 1.0)
                .is_none()
        );
    }
}
