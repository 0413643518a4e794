//! §2.3: the candidate lists. A region's list is its parent's filtered by the region's beam
//! (the same list when nothing was culled), pushed on a stack that the region's children
//! push theirs after ([`sublist`], [`BeamTracer::filter`]); below the pixel, a candidate's
//! box projected into the image ([`Hull2`]) culls it before any test in space.

use crate::render::beam::Beam;

use super::region::BeamTracer;

impl BeamTracer<'_, '_> {
    /// The candidates of `list` that can meet `beam`, pushed as a new list (or `list` itself
    /// when nothing was culled).
    pub(super) fn filter(
        &self,
        lists: &mut Vec<u32>,
        list: (usize, usize),
        beam: &Beam,
    ) -> (usize, usize) {
        let scene = self.tr.scene;
        sublist(
            lists,
            list,
            |p| !scene.leaf_misses(p, beam),
            |l, start| scene.prune_subtracted(l, start, None),
        )
    }
}

/// Pushes the entries of `list` that `keep` accepts as a new list on the stack, lets `then`
/// edit it (given the stack and its start), and returns it; or `list` itself when it kept
/// everything (nothing is copied then).
pub(super) fn sublist(
    lists: &mut Vec<u32>,
    list: (usize, usize),
    mut keep: impl FnMut(u32) -> bool,
    then: impl FnOnce(&mut Vec<u32>, usize),
) -> (usize, usize) {
    let start = lists.len();
    for k in list.0..list.1 {
        let p = lists[k];
        if keep(p) {
            lists.push(p);
        }
    }
    then(lists, start);
    if lists.len() - start == list.1 - list.0 {
        lists.truncate(start);
        list
    } else {
        (start, lists.len())
    }
}

/// A convex polygon in pixel coordinates (a candidate's projected box), for culling in the
/// image before any test in space.
#[derive(Clone, Copy, Debug)]
pub(super) struct Hull2 {
    /// In order around (counter-clockwise with y up), `n` of them.
    pts: [(f64, f64); 16],
    n: u8,
    lo: (f64, f64),
    hi: (f64, f64),
}

impl Hull2 {
    /// The convex hull of up to 16 finite points (Andrew's monotone chain).
    pub(super) fn of(points: &[(f64, f64)]) -> Option<Hull2> {
        if points.is_empty()
            || points.len() > 16
            || points.iter().any(|p| !(p.0.is_finite() && p.1.is_finite()))
        {
            return None;
        }
        let mut p: smallvec::SmallVec<[(f64, f64); 16]> = points.iter().copied().collect();
        p.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
        let cross = |o: (f64, f64), a: (f64, f64), b: (f64, f64)| {
            (a.0 - o.0) * (b.1 - o.1) - (a.1 - o.1) * (b.0 - o.0)
        };
        let mut h: smallvec::SmallVec<[(f64, f64); 32]> = smallvec::SmallVec::new();
        for &q in &p {
            while h.len() >= 2 && cross(h[h.len() - 2], h[h.len() - 1], q) <= 0.0 {
                h.pop();
            }
            h.push(q);
        }
        let lower = h.len() + 1;
        for &q in p.iter().rev().skip(1) {
            while h.len() >= lower && cross(h[h.len() - 2], h[h.len() - 1], q) <= 0.0 {
                h.pop();
            }
            h.push(q);
        }
        h.pop();
        if h.is_empty() {
            h.push(p[0]);
        }
        let mut out = Hull2 {
            pts: [(0.0, 0.0); 16],
            n: h.len().min(16) as u8,
            lo: (f64::INFINITY, f64::INFINITY),
            hi: (f64::NEG_INFINITY, f64::NEG_INFINITY),
        };
        for (i, q) in h.iter().take(16).enumerate() {
            out.pts[i] = *q;
        }
        for q in &p {
            out.lo = (out.lo.0.min(q.0), out.lo.1.min(q.1));
            out.hi = (out.hi.0.max(q.0), out.hi.1.max(q.1));
        }
        Some(out)
    }

    /// The polygon's least width: the least, over its edges, of the farthest vertex's
    /// distance from the edge's line (a convex polygon's thinnest width is across one of its
    /// edges); 0 for fewer than three vertices.
    pub(super) fn least_width(&self) -> f64 {
        let n = self.n as usize;
        if n < 3 {
            return 0.0;
        }
        let pts = &self.pts[..n];
        (0..n)
            .map(|i| {
                let (a, b) = (pts[i], pts[(i + 1) % n]);
                let (ex, ey) = (b.0 - a.0, b.1 - a.1);
                let len = (ex * ex + ey * ey).sqrt();
                if !(len > 0.0) {
                    return f64::INFINITY;
                }
                pts.iter()
                    .map(|q| ((q.0 - a.0) * ey - (q.1 - a.1) * ex).abs() / len)
                    .fold(0.0, f64::max)
            })
            .fold(f64::INFINITY, f64::min)
    }

    /// Whether the rectangle `[x0, x1] × [y0, y1]` lies wholly outside, by more than a
    /// rounding margin (separating axes: the box's, then the polygon's edges).
    pub(super) fn misses_rect(&self, x0: f64, y0: f64, x1: f64, y1: f64) -> bool {
        let scale = 1.0
            + self
                .hi
                .0
                .abs()
                .max(self.hi.1.abs())
                .max(self.lo.0.abs())
                .max(self.lo.1.abs());
        let eps = 1e-7 * scale;
        if self.hi.0 < x0 - eps
            || self.lo.0 > x1 + eps
            || self.hi.1 < y0 - eps
            || self.lo.1 > y1 + eps
        {
            return true;
        }
        let n = self.n as usize;
        if n < 3 {
            return false;
        }
        let corners = [(x0, y0), (x1, y0), (x1, y1), (x0, y1)];
        (0..n).any(|i| {
            let (a, b) = (self.pts[i], self.pts[(i + 1) % n]);
            let (ex, ey) = (b.0 - a.0, b.1 - a.1);
            let len = (ex * ex + ey * ey).sqrt();
            corners
                .iter()
                .all(|c| ex * (c.1 - a.1) - ey * (c.0 - a.0) < -eps * len)
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::camera::{Camera, CameraSpec, Projection};
    use glam::DVec3;
    use proptest::prelude::*;

    fn pt() -> impl Strategy<Value = (f64, f64)> {
        (0.0f64..100.0, 0.0f64..100.0)
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(2000))]

        /// A convex combination of the points that lies in the rectangle means the hull
        /// meets it.
        #[test]
        fn a_hull_meets_every_rectangle_its_points_reach(
            points in proptest::collection::vec(pt(), 1..16),
            weights in proptest::collection::vec(0.0f64..1.0, 16),
            corner in pt(),
            size in (0.01f64..30.0, 0.01f64..30.0),
        ) {
            let h = Hull2::of(&points).expect("finite points");
            let (x0, y0) = corner;
            let (x1, y1) = (x0 + size.0, y0 + size.1);
            // Each point, and a random mix of them.
            let total: f64 = weights[..points.len()].iter().sum::<f64>().max(1e-12);
            let mix = points.iter().zip(&weights).fold((0.0, 0.0), |a, (p, w)| {
                (a.0 + p.0 * w / total, a.1 + p.1 * w / total)
            });
            for q in points.iter().chain(std::iter::once(&mix)) {
                if (x0..=x1).contains(&q.0) && (y0..=y1).contains(&q.1) {
                    prop_assert!(!h.misses_rect(x0, y0, x1, y1), "{q:?} in the rect");
                }
            }
        }
    }

    fn camera(projection: Projection) -> Camera {
        let spec = CameraSpec {
            projection,
            width: 64,
            height: 64,
            ..CameraSpec::default()
        };
        Camera::resolve(
            &spec,
            Some(crate::csg::Aabb {
                min: DVec3::splat(-3.0),
                max: DVec3::splat(3.0),
            }),
        )
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(1500))]

        /// The image-space cull of the sub-pixel regime is conservative: whenever a ray
        /// through a rectangle of the image crosses a leaf in front of the eye, the leaf's
        /// projected box does not miss the rectangle.
        #[test]
        fn the_projected_box_holds_every_ray_that_crosses_the_leaf(
            which in 0usize..4,
            m in proptest::collection::vec(-1.5f64..1.5, 12),
            ortho in any::<bool>(),
            corner in (0.0f64..64.0, 0.0f64..64.0),
            size in (0.05f64..8.0, 0.05f64..8.0),
            samples in proptest::collection::vec((0.0f64..=1.0, 0.0f64..=1.0), 24),
        ) {
            let leaf = ["sphere(1, $fn = 64);", "cube([1, 2, 0.5]);",
                "cylinder(r1 = 1, r2 = 0.2, h = 2, $fn = 64);",
                "polyhedron([[0,0,0],[1,0,0],[0,1,0],[0,0,1]], [[0,1,2],[0,3,1],[0,2,3],[1,3,2]]);"][which];
            let src = format!(
                "multmatrix([[{},{},{},{}],[{},{},{},{}],[{},{},{},{}],[0,0,0,1]]) {leaf}",
                1.0 + m[0], m[1], m[2], m[3], m[4], 1.0 + m[5], m[6], m[7], m[8], m[9],
                1.0 + m[10], m[11]
            );
            let prog = crate::eval::Program::from_text(
                std::path::Path::new("/nonexistent/leaf.scad"),
                "leaf.scad",
                src,
            )
            .expect("parses");
            let scene = crate::csg::lower(&crate::eval::evaluate(&prog).top);
            let prepared = crate::render::Prepared::new(&scene, crate::render::Facets::Auto);
            prop_assume!(prepared.leaf_count() == 1);
            let cam = camera(if ortho { Projection::Orthogonal } else { Projection::Perspective });
            let v = prepared.leaf_hull_box(0).expect("a box");
            prop_assume!(ortho || v.iter().all(|&p| -cam.to_eye(p).z > 1e-6));
            let h = Hull2::of(&v.map(|p| cam.project(p))).expect("finite");
            let (x0, y0) = corner;
            let (x1, y1) = (x0 + size.0, y0 + size.1);
            if h.misses_rect(x0, y0, x1, y1) {
                for (s, t) in samples {
                    let ray = cam.ray(x0 + s * size.0, y0 + t * size.1);
                    let crosses = prepared
                        .leaf_spans(0, &ray)
                        .iter()
                        .any(|sp| ortho || sp.exit.t > 0.0);
                    prop_assert!(!crosses, "a ray at ({s}, {t}) of the rectangle crosses the leaf");
                }
            }
        }
    }
}
