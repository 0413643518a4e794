//! A 2D region's outlines as the exact extruded shapes ([`super::prism`], [`super::revolve`])
//! read them: the vertices, the edges (the region on the left of each), a BVH over the edges
//! for the crossings of a line, and the triangles of the region's cap for face ids.
//!
//! The BVH is the 3D one ([`Bvh`]) over flat boxes (z = 0) traversed by a ray with no z
//! component: its slab test lets the `0 · ∞` of the flat axis constrain nothing.

use glam::{DVec2, DVec3};

use super::bvh::{Bvh, RayInv};
use crate::csg::Aabb;
use crate::geom2d::{Region, triangulate};

/// Below this many edges every edge is tested (a BVH costs more than it saves).
const BVH_MIN_EDGES: usize = 24;

/// The outlines of a region, prepared.
#[derive(Clone, Debug)]
pub struct Outline {
    /// Every vertex of every outline.
    pub verts: Vec<DVec2>,
    /// Each edge as the indices of its ends in [`Outline::verts`], the region on its left.
    pub edges: Vec<(u32, u32)>,
    bvh: Option<Bvh>,
    /// The box of the vertices (empty: `lo > hi`).
    pub lo: DVec2,
    /// See [`Outline::lo`].
    pub hi: DVec2,
    /// The region's triangles (counter-clockwise), for telling cap pieces apart.
    tris: Vec<[DVec2; 3]>,
    tri_bvh: Option<Bvh>,
}

fn flat_box(pts: &[DVec2]) -> Aabb {
    let mut b = Aabb::EMPTY;
    for p in pts {
        let q = DVec3::new(p.x, p.y, 0.0);
        b = b.union(Aabb { min: q, max: q });
    }
    b
}

impl Outline {
    /// The outlines of `region`; outlines with a non-finite point are left out.
    pub fn new(region: &Region) -> Outline {
        let mut verts = Vec::new();
        let mut edges = Vec::new();
        let mut kept = Region::default();
        for o in &region.outlines {
            if o.len() < 2 || !o.iter().all(|p| p.is_finite()) {
                continue;
            }
            kept.outlines.push(o.clone());
            let base = verts.len() as u32;
            let n = o.len() as u32;
            verts.extend_from_slice(o);
            edges.extend((0..n).map(|i| (base + i, base + (i + 1) % n)));
        }
        let (mut lo, mut hi) = (DVec2::splat(f64::INFINITY), DVec2::splat(f64::NEG_INFINITY));
        for v in &verts {
            lo = lo.min(*v);
            hi = hi.max(*v);
        }
        let bvh = (edges.len() >= BVH_MIN_EDGES).then(|| {
            let boxes: Vec<Aabb> = edges
                .iter()
                .map(|&(a, b)| flat_box(&[verts[a as usize], verts[b as usize]]))
                .collect();
            Bvh::build(&boxes)
        });
        let tris: Vec<[DVec2; 3]> = triangulate(&kept)
            .into_iter()
            .map(|t| t.map(|(k, i)| kept.outlines[k as usize][i as usize]))
            .collect();
        let tri_bvh = (tris.len() > 1).then(|| {
            let boxes: Vec<Aabb> = tris.iter().map(|t| flat_box(t)).collect();
            Bvh::build(&boxes)
        });
        Outline {
            verts,
            edges,
            bvh,
            lo,
            hi,
            tris,
            tri_bvh,
        }
    }

    /// Whether there is no edge.
    pub fn is_empty(&self) -> bool {
        self.edges.is_empty()
    }

    /// The number of cap triangles (at least 1: an empty or untriangulable cap is one piece).
    pub fn tri_count(&self) -> u32 {
        (self.tris.len() as u32).max(1)
    }

    /// The largest distance of a vertex from the origin.
    pub fn max_radius(&self) -> f64 {
        self.verts.iter().map(|v| v.length()).fold(0.0, f64::max)
    }

    /// Calls `visit` with every edge that may cross the line `b + λ·dir` (unit `dir`) for λ
    /// in `[l0, l1]` (every edge when there are few).
    pub fn edges_near(&self, b: DVec2, dir: DVec2, l0: f64, l1: f64, mut visit: impl FnMut(u32)) {
        match &self.bvh {
            None => (0..self.edges.len() as u32).for_each(visit),
            Some(bvh) => {
                let ri = RayInv::new(DVec3::new(b.x, b.y, 0.0), DVec3::new(dir.x, dir.y, 0.0));
                bvh.traverse(&ri, l0, l1, |i, t| {
                    visit(i);
                    t
                });
            }
        }
    }

    /// The cap triangle holding `p` (the nearest one when rounding puts it on no triangle; 0
    /// when there are none): which convex piece of a cap a hit is on.
    pub fn triangle_at(&self, p: DVec2) -> u32 {
        let Some(bvh) = &self.tri_bvh else {
            return 0;
        };
        let pad = 1e-9 * (self.hi - self.lo).max_element().max(1e-300);
        let q = Aabb {
            min: DVec3::new(p.x - pad, p.y - pad, 0.0),
            max: DVec3::new(p.x + pad, p.y + pad, 0.0),
        };
        let (mut best, mut score) = (0u32, f64::NEG_INFINITY);
        bvh.visit_boxes(
            |b| {
                b.min.x <= q.max.x && b.max.x >= q.min.x && b.min.y <= q.max.y && b.max.y >= q.min.y
            },
            |i| {
                let [a, b, c] = self.tris[i as usize];
                // The least signed distance-like value to the three sides (≥ 0 inside).
                let s = [(a, b), (b, c), (c, a)]
                    .iter()
                    .map(|&(u, v)| {
                        let e = v - u;
                        e.perp_dot(p - u) / e.length().max(1e-300)
                    })
                    .fold(f64::INFINITY, f64::min);
                if s > score {
                    (best, score) = (i, s);
                }
            },
        );
        best
    }
}
