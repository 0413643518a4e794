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
//!
//! The files: this one holds the prepared tree and its accessors; `build` makes it from the
//! CSG tree, `trace` traces rays and span lists through it, `cull` culls it by beams
//! (tile node masks, candidate lists, leaf-vs-beam tests) and `leaf` answers what the beam
//! tracer asks about one leaf (planar faces, convexity, boxes, widths).

use super::bvh::Bvh;
use super::intersect::LeafShape;
use crate::csg::{Aabb, Leaf};

mod build;
mod cull;
mod leaf;
mod trace;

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
    warnings: Vec<crate::diag::Diagnostic>,
    /// For a leaf in a subtracted operand: the leaves (a range of indices, as leaves are
    /// numbered depth-first) of the first operand of the innermost difference subtracting it.
    minuend: Vec<Option<(u32, u32)>>,
    /// Per leaf: it lies under an intersection (its shape is cut by another operand's).
    intersected: Vec<bool>,
    /// Per leaf: its world box intersected with the boxes of every difference and
    /// intersection above it (a difference's box is its first operand's). Nothing of the leaf
    /// outside it is drawn or casts a shadow, so culling tests this box
    /// ([`Prepared::leaf_misses`]).
    clip: Vec<Aabb>,
    /// Leaves of the model with only unions above them: their whole solid is the model's.
    solid: Vec<bool>,
    /// Per leaf: [`Prepared::leaf_min_width`].
    min_widths: Vec<f64>,
}

/// Which nodes of a [`Prepared`] tree can matter to the rays of one [`Beam`](super::beam::Beam) (from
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
    pub(super) fn live_kids(&self, n: u32) -> &[u32] {
        let (a, len) = self.kid_at[n as usize];
        &self.kid_list[a as usize..(a + len) as usize]
    }

    /// What to visit for node `n` (active): itself or the descendant with the same solid.
    pub(super) fn target(&self, n: u32) -> u32 {
        self.target[n as usize]
    }

    /// The mask for the children of node `n`: none below a BVH union.
    pub(super) fn below(&self, n: u32) -> Option<&NodeMask> {
        if self.open[n as usize] == self.epoch {
            None
        } else {
            Some(self)
        }
    }
}

/// A faceted round primitive with more planes than this is traced as a triangle mesh with a
/// BVH (logarithmic in its faces) rather than clipped by every half-space (linear).
pub const CONVEX_MAX_PLANES: u32 = 64;

impl Prepared {
    /// Warnings found while preparing (open or inside-out polyhedra), each once, at the first
    /// leaf that gave it.
    pub fn warnings(&self) -> &[crate::diag::Diagnostic] {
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

    /// The intersectable shape of leaf `prim`.
    pub fn leaf_shape(&self, prim: u32) -> Option<&LeafShape> {
        self.shapes.get(prim as usize)
    }

    fn kids(&self, n: &Node) -> &[u32] {
        &self.children[n.first as usize..(n.first + n.count) as usize]
    }
}
