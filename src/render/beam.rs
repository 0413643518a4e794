//! Beams: the region of space the rays through an image region sweep ([`Beam`], the paper's
//! vision pyramids, §2), and the conservative test of whether a primitive can meet one
//! (§2.1, §2.3): a primitive is dropped only when one of the beam's planes separates it from
//! the beam. The test runs in the primitive's canonical local frame, where an affine map has
//! taken the planes to planes: there the unit sphere, the unit frustum and the unit cube have
//! closed-form extremes along any direction.

use glam::{DAffine3, DVec3};
use smallvec::SmallVec;

use crate::csg::{Aabb, Primitive};

/// A beam: a convex region of space bounded by planes `n · x <= d`, with the generators it
/// was made from ([`BeamKind`]): the rays through an image region (a vision pyramid, or a
/// prism of parallel rays for an orthogonal view), a light beam (a half prism towards the
/// light), or the part of a beam in front of an occluding face (a hull).
#[derive(Clone, Debug, Default)]
pub struct Beam {
    /// How the beam was made: its apex and edge directions, or its start quad and direction.
    pub kind: BeamKind,
    /// The bounding planes, outward normal and offset: four sides, and for a pyramid the
    /// plane through its apex (rays go forward from it).
    pub planes: SmallVec<[(DVec3, f64); 5]>,
}

/// The generators of a beam.
// `Hull` is the largest (20 vectors); beams are short-lived stack values built per region, and
// boxing it would cost an allocation per occlusion test.
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub enum BeamKind {
    /// Rays from `apex` along any mix of the four edge directions (in order around).
    Pyramid {
        /// Where the rays start.
        apex: DVec3,
        /// The corner rays' directions.
        edges: [DVec3; 4],
    },
    /// Parallel rays along `dir` through the quadrilateral `corners` (in order around), both
    /// ways.
    Prism {
        /// The start quad.
        corners: [DVec3; 4],
        /// The direction.
        dir: DVec3,
    },
    /// Parallel rays along `dir` from the quadrilateral `corners` (in order around, in a plane
    /// across `dir`), forwards only: a light beam from a patch towards a directional light.
    HalfPrism {
        /// The start quad.
        corners: [DVec3; 4],
        /// The direction.
        dir: DVec3,
    },
    /// A bounded convex polytope, the hull of `points[..count]`, whose edges run along
    /// `edges[..edge_count]`: the part of a beam in front of an occluding face.
    Hull {
        /// The vertices.
        points: [DVec3; 8],
        /// How many of `points` are used.
        count: u8,
        /// The edge directions.
        edges: [DVec3; 12],
        /// How many of `edges` are used.
        edge_count: u8,
    },
    /// A beam of planes only (tests that need generators keep everything).
    #[default]
    Planes,
}

impl Beam {
    /// The region between rays from one point `origin` along `corners` (given in order around
    /// the region; a perspective tile).
    pub fn from_point(origin: DVec3, corners: [DVec3; 4]) -> Beam {
        let centre = corners.iter().sum::<DVec3>() / 4.0;
        let mut planes: SmallVec<[(DVec3, f64); 5]> = (0..4)
            .map(|i| {
                let n = corners[i].cross(corners[(i + 1) % 4]);
                let n = if n.dot(centre) > 0.0 { -n } else { n };
                (n, n.dot(origin))
            })
            .collect();
        // The rays start at the apex: nothing behind it (the plane through the apex across the
        // beam's middle direction) can be met.
        planes.push((-centre, -centre.dot(origin)));
        Beam {
            kind: BeamKind::Pyramid {
                apex: origin,
                edges: corners,
            },
            planes,
        }
    }

    /// The region swept by parallel rays along `dir` from the quadrilateral `origins` (given
    /// in order around it; an orthogonal tile).
    pub fn from_parallel(origins: [DVec3; 4], dir: DVec3) -> Beam {
        let centre = origins.iter().sum::<DVec3>() / 4.0;
        let planes = (0..4)
            .map(|i| {
                let n = (origins[(i + 1) % 4] - origins[i]).cross(dir);
                let n = if n.dot(centre - origins[i]) > 0.0 {
                    -n
                } else {
                    n
                };
                (n, n.dot(origins[i]))
            })
            .collect();
        Beam {
            kind: BeamKind::Prism {
                corners: origins,
                dir,
            },
            planes,
        }
    }

    /// A light beam: parallel rays along `dir` from the quadrilateral `corners` (in order
    /// around, in a plane across `dir`), forwards only.
    pub fn from_parallel_forward(corners: [DVec3; 4], dir: DVec3) -> Beam {
        let mut f = Beam::from_parallel(corners, dir);
        f.kind = BeamKind::HalfPrism { corners, dir };
        f.planes.push((-dir, -dir.dot(corners[0])));
        f
    }

    /// The part of the beam of four corner rays between their points `near` and `far` (in
    /// order around; `far` on an occluding face): the hull of the eight points, bounded by
    /// this beam's side planes and by `cap`, the face's plane (`n · x <= d` in front of it).
    pub fn front_part(&self, near: [DVec3; 4], far: [DVec3; 4], cap: (DVec3, f64)) -> Beam {
        let mut points = [DVec3::ZERO; 8];
        points[..4].copy_from_slice(&near);
        points[4..].copy_from_slice(&far);
        let mut edges = [DVec3::ZERO; 12];
        for i in 0..4 {
            edges[i] = far[i] - near[i];
            edges[4 + i] = near[(i + 1) % 4] - near[i];
            edges[8 + i] = far[(i + 1) % 4] - far[i];
        }
        let mut planes: SmallVec<[(DVec3, f64); 5]> = self.planes.iter().take(4).copied().collect();
        planes.push(cap);
        Beam {
            kind: BeamKind::Hull {
                points,
                count: 8,
                edges,
                edge_count: 12,
            },
            planes,
        }
    }

    /// The beam with one more bounding plane `n · x <= d`, its generators unchanged: the tests
    /// then separate a shape from the planes' region or from the generators' hull, each of
    /// which holds the capped beam, so they stay conservative.
    pub fn capped(mut self, plane: (DVec3, f64)) -> Beam {
        self.planes.push(plane);
        self
    }

    /// Whether `b` lies wholly outside one of the planes (conservative: `false` may still
    /// miss).
    pub fn misses(&self, b: &Aabb) -> bool {
        if b.is_empty() {
            return true;
        }
        self.planes.iter().any(|&(n, d)| {
            // The corner of the box furthest inside the plane.
            let p = DVec3::new(
                if n.x > 0.0 { b.min.x } else { b.max.x },
                if n.y > 0.0 { b.min.y } else { b.max.y },
                if n.z > 0.0 { b.min.z } else { b.max.z },
            );
            let v = n.dot(p) - d;
            v > 1e-9 * (d.abs() + n.length() * p.abs().max_element())
        })
    }
}

impl Beam {
    /// The planes in a leaf's local frame, given its local → world map: `n · (A y + b) <= d`
    /// is `(Aᵀ n) · y <= d − n · b`.
    pub fn to_local(&self, transform: &DAffine3) -> Beam {
        self.to_local_with(transform, &transform.inverse())
    }

    /// [`Beam::to_local`] with the inverse map already known (world → local).
    pub fn to_local_with(&self, transform: &DAffine3, inv: &DAffine3) -> Beam {
        let at = transform.matrix3.transpose();
        let kind = match self.kind {
            BeamKind::Pyramid { apex, edges } => BeamKind::Pyramid {
                apex: inv.transform_point3(apex),
                edges: edges.map(|e| inv.transform_vector3(e)),
            },
            BeamKind::Prism { corners, dir } => BeamKind::Prism {
                corners: corners.map(|c| inv.transform_point3(c)),
                dir: inv.transform_vector3(dir),
            },
            BeamKind::HalfPrism { corners, dir } => BeamKind::HalfPrism {
                corners: corners.map(|c| inv.transform_point3(c)),
                dir: inv.transform_vector3(dir),
            },
            BeamKind::Hull {
                points,
                count,
                edges,
                edge_count,
            } => BeamKind::Hull {
                points: points.map(|c| inv.transform_point3(c)),
                count,
                edges: edges.map(|e| inv.transform_vector3(e)),
                edge_count,
            },
            BeamKind::Planes => BeamKind::Planes,
        };
        Beam {
            kind,
            planes: self
                .planes
                .iter()
                .map(|&(n, d)| (at * n, d - n.dot(transform.translation)))
                .collect(),
        }
    }

    /// The squared distance from `p` to the beam (0 inside), or a lower bound of it; `None`
    /// for fewer than four planes. Exact for a pyramid and a prism: the nearest point of a
    /// convex beam lies inside it, on a side, on an edge or at the apex, and each candidate
    /// counts only where it is one. A hull (the part of a beam in front of a face) and a beam
    /// of planes: the distance to the region its planes bound ([`planes_distance2`]), which
    /// holds it.
    pub fn distance2(&self, p: DVec3) -> Option<f64> {
        if self.planes.len() < 4 {
            return None;
        }
        let inside = self.planes[..4].iter().all(|&(n, d)| n.dot(p) <= d);
        match self.kind {
            BeamKind::Pyramid { apex, edges } => {
                if inside && self.planes.get(4).is_none_or(|&(n, d)| n.dot(p) <= d) {
                    return Some(0.0);
                }
                let v = p - apex;
                let mut best = v.length_squared();
                for i in 0..4 {
                    let (e, f) = (edges[i], edges[(i + 1) % 4]);
                    // The edge ray.
                    let t = v.dot(e) / e.length_squared();
                    if t > 0.0 {
                        best = best.min((v - e * t).length_squared());
                    }
                    // The side between e and f: the foot of p in its plane, if inside the wedge.
                    if let Some(d2) = wedge_distance2(v, e, f) {
                        best = best.min(d2);
                    }
                }
                Some(best)
            }
            // A half prism lies inside its whole prism: the distance to that is a lower bound.
            BeamKind::Prism { corners, dir } | BeamKind::HalfPrism { corners, dir } => {
                if inside {
                    return Some(0.0);
                }
                // Across the direction the prism is its quad: the distance to its sides.
                let k = dir.normalize();
                let flat = |x: DVec3| x - k * x.dot(k);
                let q = flat(p);
                let mut best = f64::INFINITY;
                for i in 0..4 {
                    let (a, b) = (flat(corners[i]), flat(corners[(i + 1) % 4]));
                    let ab = b - a;
                    let t = ((q - a).dot(ab) / ab.length_squared()).clamp(0.0, 1.0);
                    best = best.min((q - a - ab * t).length_squared());
                }
                Some(best)
            }
            BeamKind::Hull { .. } | BeamKind::Planes => Some(planes_distance2(&self.planes, p)),
        }
    }

    /// Whether the primitive's exact canonical shape (in the frame this beam is in) misses the
    /// beam: conservative, `false` may still miss. The unit sphere is tested exactly (its
    /// centre's distance to the beam, the paper's side planes and edge-tangent planes in one),
    /// the unit cube exactly too (separating axes); a frustum by the separating axes its axis
    /// and the beam's planes and edges give. OpenSCAD's faceted spheres
    /// and frusta lie inside the exact ones, so the test holds for them too. A polyhedron is
    /// dropped when all its vertices lie outside one plane (the paper's test for convex
    /// polyhedra; sound for any mesh, which lies in the hull of its vertices). Extrusions and
    /// revolutions are bounded by [`super::extruded::extruded_range`] (which holds for their
    /// exact shapes and every mesh of them drawn), by plane and by separating axes like a
    /// frustum's.
    ///
    /// Planes beyond the generators' (an occluding face, a light beam's base) are honoured by
    /// the plane tests, so a beam with extra planes culls at least as much as without them.
    pub fn misses_primitive(&self, p: &Primitive) -> bool {
        self.misses_primitive_axis(p, &mut None)
    }

    /// Whether the axis `a` separates the cube or frustum `p` from the beam (any axis that
    /// does proves a miss; `false` for other primitives).
    pub fn separates_along(&self, p: &Primitive, a: DVec3) -> bool {
        matches!(
            p,
            Primitive::Cube
                | Primitive::Frustum { .. }
                | Primitive::Extrusion(_)
                | Primitive::Revolution(_)
        ) && self
                .separating_axis(&[a], false, |a| range_along(p, a))
                .is_some_and(|x| x.is_some())
    }

    /// [`Beam::misses_primitive`], leaving in `found` the axis that separated when one
    /// did (a plane's normal or a separating axis), for [`Beam::separates_along`] to try
    /// first on the next, similar beam.
    pub fn misses_primitive_axis(&self, p: &Primitive, found: &mut Option<DVec3>) -> bool {
        // 1. A point of the shape inside every plane: keep the shape (keeping is always sound;
        // for a beam its planes describe exactly, the shape does meet it).
        let inner = match p {
            Primitive::Sphere { .. } => Some(DVec3::ZERO),
            Primitive::Cube => Some(DVec3::splat(0.5)),
            Primitive::Frustum { .. } => Some(DVec3::new(0.0, 0.0, 0.5)),
            Primitive::Polyhedron(_) | Primitive::Extrusion(_) | Primitive::Revolution(_) => None,
        };
        if let Some(q) = inner
            && self.planes.iter().all(|&(n, d)| n.dot(q) <= d)
        {
            return false;
        }
        // 1b. The beam's middle ray (or segment) meets the shape: keep it. This is what keeps
        // a large primitive (a floor) cheaply.
        if let Some((o, dir, t0, t1)) = self.middle() {
            let ri_hit = |lo: DVec3, hi: DVec3| slab(o, dir, t0, t1, lo, hi);
            let hit = match p {
                Primitive::Cube => ri_hit(DVec3::ZERO, DVec3::ONE),
                Primitive::Frustum {
                    r_bottom, r_top, ..
                } => {
                    // The square inside the thinner rim, up the whole height.
                    let r = r_bottom.min(*r_top) * std::f64::consts::FRAC_1_SQRT_2;
                    r > 0.0 && ri_hit(DVec3::new(-r, -r, 0.0), DVec3::new(r, r, 1.0))
                }
                Primitive::Sphere { .. } => {
                    // The inscribed cube.
                    let r = 1.0 / 3f64.sqrt();
                    ri_hit(DVec3::splat(-r), DVec3::splat(r))
                }
                Primitive::Polyhedron(_) | Primitive::Extrusion(_) | Primitive::Revolution(_) => {
                    false
                }
            };
            if hit {
                return false;
            }
        }
        // 2. One plane with the whole shape outside it.
        if let Primitive::Polyhedron(m) = p {
            return self.planes.iter().any(|&(n, d)| {
                let margin = 1e-9 * (d.abs() + n.length());
                !m.points.is_empty() && m.points.iter().all(|v| n.dot(*v) - d > margin)
            });
        }
        let by_plane = self.planes.iter().find(|&&(n, d)| {
            // The lowest value of n · y over the shape.
            let low = match p {
                Primitive::Sphere { .. } => -n.length(),
                Primitive::Frustum {
                    r_bottom, r_top, ..
                } => {
                    let h = n.truncate().length();
                    (-r_bottom * h).min(n.z - r_top * h)
                }
                Primitive::Cube => n.x.min(0.0) + n.y.min(0.0) + n.z.min(0.0),
                Primitive::Extrusion(_) | Primitive::Revolution(_) => range_along(p, n).0,
                Primitive::Polyhedron(_) => return false,
            };
            // A relative margin: rounding never drops a shape a ray grazes.
            low - d > 1e-9 * (d.abs() + n.length())
        });
        if let Some(&(n, _)) = by_plane {
            *found = Some(n);
            return true;
        }
        // 3. The exact tests: the sphere's centre distance (the paper's edge-tangent planes),
        // separating axes for the cube and the frustum.
        if let Primitive::Sphere { .. } = p {
            return self
                .distance2(DVec3::ZERO)
                .is_some_and(|d2| d2 > 1.0 + 1e-9);
        }
        let mut axes: SmallVec<[DVec3; 6]> = match p {
            Primitive::Cube => SmallVec::from_slice(&[DVec3::X, DVec3::Y, DVec3::Z]),
            Primitive::Frustum { .. } | Primitive::Extrusion(_) | Primitive::Revolution(_) => {
                SmallVec::from_slice(&[DVec3::Z])
            }
            _ => SmallVec::new(),
        };
        if let Primitive::Frustum {
            r_bottom, r_top, ..
        } = p
            && let Some((o, dir, _, _)) = self.middle()
        {
            // The side's tangent plane facing the beam (the paper's P1/P2, Fig. 9): its normal,
            // and its generator line (crossed with the beam's edges below).
            let w = DVec3::new(o.x, o.y, 0.0);
            let m = DVec3::new(dir.x, dir.y, 0.0);
            // The azimuth of the middle ray's closest approach to the axis (within the ray's
            // range: a light beam starts at its patch).
            let (t0, t1) = match self.middle() {
                Some((_, _, a, b)) => (a, b),
                None => (f64::NEG_INFINITY, f64::INFINITY),
            };
            let rho = if m.length_squared() > 1e-300 {
                let t = (-w.dot(m) / m.length_squared()).clamp(t0, t1);
                (w + m * t).normalize_or_zero()
            } else {
                w.normalize_or_zero()
            };
            // The silhouette seen along the beam: the side's tangent planes that contain the
            // beam's direction, n(φ) = (cos φ, sin φ, r_bottom − r_top) with n · dir = 0.
            let k = r_bottom - r_top;
            let (a, b, c) = (dir.x, dir.y, -k * dir.z);
            let r = (a * a + b * b).sqrt();
            if r > 1e-300 && c.abs() <= r {
                let base = b.atan2(a);
                let off = (c / r).acos();
                for phi in [base + off, base - off] {
                    axes.push(DVec3::new(phi.cos(), phi.sin(), k));
                }
            }
            if rho != DVec3::ZERO {
                axes.push(DVec3::new(rho.x, rho.y, r_bottom - r_top));
                axes.push(DVec3::new(
                    (r_top - r_bottom) * rho.x,
                    (r_top - r_bottom) * rho.y,
                    1.0,
                ));
            }
        }
        if axes.is_empty() {
            return false;
        }
        match self.separating_axis(&axes, true, |a| range_along(p, a)) {
            Some(Some(a)) => {
                *found = Some(a);
                true
            }
            _ => false,
        }
    }
}

impl Beam {
    /// Whether the flat convex polygon with these vertices (in order) misses the beam, by
    /// separating axes: its normal, its edges crossed with the beam's, the beam's planes.
    /// Conservative (a non-convex polygon is tested as its hull). `false` for a beam of planes
    /// only.
    pub fn misses_polygon(&self, v: &[DVec3]) -> bool {
        if v.len() < 3 {
            return false;
        }
        // A vertex inside every plane: keep. The polygon's box outside one plane: drop.
        if v.iter()
            .any(|p| self.planes.iter().all(|&(n, d)| n.dot(*p) <= d))
        {
            return false;
        }
        // The middle ray through the (fan of the) polygon: keep.
        if let Some((o, dir, t0, t1)) = self.middle() {
            for i in 1..v.len() - 1 {
                if let Some(t) = ray_triangle(o, dir, v[0], v[i], v[i + 1])
                    && t >= t0
                    && t <= t1
                {
                    return false;
                }
            }
        }
        let bounds = v
            .iter()
            .fold(Aabb::EMPTY, |b, p| b.union(Aabb { min: *p, max: *p }));
        if self.misses(&bounds) {
            return true;
        }
        let mut axes: SmallVec<[DVec3; 8]> = SmallVec::new();
        let mut n = DVec3::ZERO;
        for i in 0..v.len() {
            let (a, b) = (v[i], v[(i + 1) % v.len()]);
            n += (a - v[0]).cross(b - v[0]);
            if axes.len() < 7 {
                axes.push(b - a);
            }
        }
        axes.insert(0, n);
        let range = |a: DVec3| {
            v.iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
                    let t = a.dot(*p);
                    (lo.min(t), hi.max(t))
                })
        };
        self.separated(&axes, range) == Some(true)
    }
}

impl Beam {
    /// A ray inside the beam: origin, direction and parameter range (the middle of its
    /// generators).
    pub fn middle(&self) -> Option<(DVec3, DVec3, f64, f64)> {
        match self.kind {
            BeamKind::Pyramid { apex, edges } => {
                Some((apex, edges.iter().sum::<DVec3>() * 0.25, 0.0, f64::INFINITY))
            }
            BeamKind::Prism { corners, dir } => Some((
                corners.iter().sum::<DVec3>() * 0.25,
                dir,
                f64::NEG_INFINITY,
                f64::INFINITY,
            )),
            BeamKind::HalfPrism { corners, dir } => Some((
                corners.iter().sum::<DVec3>() * 0.25,
                dir,
                0.0,
                f64::INFINITY,
            )),
            BeamKind::Hull {
                points, count: 8, ..
            } => {
                let near = points[..4].iter().sum::<DVec3>() * 0.25;
                let far = points[4..].iter().sum::<DVec3>() * 0.25;
                Some((near, far - near, 0.0, 1.0))
            }
            _ => None,
        }
    }

    /// Whether an axis separates a convex shape from the beam: the shape's face normals or axis
    /// (`axes`, which are also its edge directions), the beam's side normals, and the cross
    /// products of the shape's and the beam's edges (the separating axis theorem; exact for the
    /// cube, a sound subset of the axes for a frustum). `range` is the shape's extent along an
    /// axis. `None` for a beam of planes only.
    #[inline]
    fn separated(&self, axes: &[DVec3], range: impl Fn(DVec3) -> (f64, f64)) -> Option<bool> {
        self.separating_axis(axes, true, range).map(|a| a.is_some())
    }

    /// [`Beam::separated`], saying which axis separated; with `full` false only `axes` are
    /// tried (not the beam's planes nor the crosses of edges).
    fn separating_axis(
        &self,
        axes: &[DVec3],
        full: bool,
        range: impl Fn(DVec3) -> (f64, f64),
    ) -> Option<Option<DVec3>> {
        // The beam's generating points, the rays it sweeps them along, and its edge directions
        // (fixed arrays: this runs for every candidate of every region).
        let mut points = [DVec3::ZERO; 8];
        let mut rays = [DVec3::ZERO; 4];
        let mut edges = [DVec3::ZERO; 12];
        let (np, nr, ne, both_ways) = match self.kind {
            BeamKind::Pyramid { apex, edges: e } => {
                points[0] = apex;
                rays = e;
                edges[..4].copy_from_slice(&e);
                (1, 4, 4, false)
            }
            BeamKind::Prism { corners, dir } | BeamKind::HalfPrism { corners, dir } => {
                points[..4].copy_from_slice(&corners);
                rays[0] = dir;
                for i in 0..4 {
                    edges[i] = corners[(i + 1) % 4] - corners[i];
                }
                edges[4] = dir;
                let both = matches!(self.kind, BeamKind::Prism { .. });
                (4, 1, 5, both)
            }
            BeamKind::Hull {
                points: p,
                count,
                edges: e,
                edge_count,
            } => {
                points = p;
                edges = e;
                (count as usize, 0, edge_count as usize, false)
            }
            BeamKind::Planes => return None,
        };
        let (points, rays, edges) = (&points[..np], &rays[..nr], &edges[..ne]);
        let apart = |a: DVec3| -> bool {
            let len = a.length();
            if !(len > 1e-12) {
                return false;
            }
            // The beam's extent along `a`: its points, swept along its rays.
            let mut blo = f64::INFINITY;
            let mut bhi = f64::NEG_INFINITY;
            for p in points {
                let v = p.dot(a);
                blo = blo.min(v);
                bhi = bhi.max(v);
            }
            for r in rays {
                let v = r.dot(a);
                if v > 0.0 || (both_ways && v != 0.0) {
                    bhi = f64::INFINITY;
                }
                if v < 0.0 || (both_ways && v != 0.0) {
                    blo = f64::NEG_INFINITY;
                }
            }
            if blo == f64::NEG_INFINITY && bhi == f64::INFINITY {
                return false;
            }
            let (clo, chi) = range(a);
            let margin = 1e-9 * (len + blo.abs().min(bhi.abs()).min(1e300));
            clo > bhi + margin || chi < blo - margin
        };
        for &a in axes {
            if apart(a) {
                return Some(Some(a));
            }
        }
        if !full {
            return Some(None);
        }
        for &(n, _) in &self.planes {
            if apart(n) {
                return Some(Some(n));
            }
        }
        for &x in axes {
            for &e in edges {
                let a = x.cross(e);
                if apart(a) {
                    return Some(Some(a));
                }
            }
        }
        Some(None)
    }
}

/// The parameter where the line `o + t·dir` crosses the triangle `a b c`, if it does.
fn ray_triangle(o: DVec3, dir: DVec3, a: DVec3, b: DVec3, c: DVec3) -> Option<f64> {
    let (e1, e2) = (b - a, c - a);
    let p = dir.cross(e2);
    let det = e1.dot(p);
    if !(det.abs() > 1e-300) {
        return None;
    }
    let inv = 1.0 / det;
    let s = o - a;
    let u = s.dot(p) * inv;
    if !(0.0..=1.0).contains(&u) {
        return None;
    }
    let q = s.cross(e1);
    let w = dir.dot(q) * inv;
    if !(w >= 0.0 && u + w <= 1.0) {
        return None;
    }
    Some(e2.dot(q) * inv)
}

/// Whether the ray `o + t·dir`, `t` in `[t0, t1]`, meets the box `[lo, hi]` (with a small
/// shrink so that a graze does not count).
fn slab(o: DVec3, dir: DVec3, t0: f64, t1: f64, lo: DVec3, hi: DVec3) -> bool {
    let (mut a, mut b) = (t0, t1);
    let pad = (hi - lo) * 1e-9;
    let (lo, hi) = (lo + pad, hi - pad);
    for i in 0..3 {
        if dir[i] == 0.0 {
            if o[i] < lo[i] || o[i] > hi[i] {
                return false;
            }
            continue;
        }
        let (u, v) = ((lo[i] - o[i]) / dir[i], (hi[i] - o[i]) / dir[i]);
        let (u, v) = if u < v { (u, v) } else { (v, u) };
        a = a.max(u);
        b = b.min(v);
        if !(a <= b) {
            return false;
        }
    }
    true
}

/// The extent of a canonical primitive along `a`: `(min, max)` of `a · y` over it.
fn range_along(p: &Primitive, a: DVec3) -> (f64, f64) {
    match p {
        Primitive::Cube => (
            a.x.min(0.0) + a.y.min(0.0) + a.z.min(0.0),
            a.x.max(0.0) + a.y.max(0.0) + a.z.max(0.0),
        ),
        Primitive::Frustum {
            r_bottom, r_top, ..
        } => {
            // The two rims: radius r at height z spans z·a_z ± r·|a_xy|.
            let h = a.truncate().length();
            (
                (-r_bottom * h).min(a.z - r_top * h),
                (r_bottom * h).max(a.z + r_top * h),
            )
        }
        Primitive::Sphere { .. } => (-a.length(), a.length()),
        Primitive::Extrusion(_) | Primitive::Revolution(_) => {
            super::extruded::extruded_range(p, a).unwrap_or((f64::NEG_INFINITY, f64::INFINITY))
        }
        Primitive::Polyhedron(_) => (f64::NEG_INFINITY, f64::INFINITY),
    }
}

/// The squared distance from `v` (relative to the apex) to the flat wedge spanned by `e` and
/// `f`, if the foot of `v` in the wedge's plane lies inside it.
/// The squared distance from `p` to the convex region `n · x <= d` of every plane (0 inside;
/// 0 too when it finds no nearest point, as for an empty region: keeping is sound). The
/// nearest point is where some one, two or three of the planes are active: `p` projected onto
/// each such plane, line or point, the feasible ones compared. Feasibility has a relative
/// margin, so a grazing region is taken as reached.
fn planes_distance2(planes: &[(DVec3, f64)], p: DVec3) -> f64 {
    let slack = |x: DVec3, (n, d): (DVec3, f64)| {
        n.dot(x) - d <= 1e-9 * (d.abs() + n.length() * (1.0 + x.abs().max_element()))
    };
    let feasible = |x: DVec3| x.is_finite() && planes.iter().all(|&pl| slack(x, pl));
    if feasible(p) {
        return 0.0;
    }
    let m = planes.len();
    let mut best = f64::INFINITY;
    let mut consider = |x: DVec3| {
        let d2 = (x - p).length_squared();
        if d2 < best && feasible(x) {
            best = d2;
        }
    };
    for i in 0..m {
        let (n, d) = planes[i];
        let nn = n.length_squared();
        if nn > 1e-300 {
            consider(p - n * ((n.dot(p) - d) / nn));
        }
        for j in i + 1..m {
            let (g, e) = planes[j];
            // p − a·n − b·g on both planes: the 2 × 2 Gram system.
            let (ng, gg) = (n.dot(g), g.length_squared());
            let det = nn * gg - ng * ng;
            if det.abs() <= 1e-12 * nn * gg {
                continue;
            }
            let (ri, rj) = (n.dot(p) - d, g.dot(p) - e);
            let a = (ri * gg - rj * ng) / det;
            let b = (rj * nn - ri * ng) / det;
            consider(p - n * a - g * b);
            for &(h, f) in &planes[j + 1..] {
                // The point on all three: x = (d (g × h) + e (h × n) + f (n × g)) / n · (g × h).
                let gh = g.cross(h);
                let den = n.dot(gh);
                if den.abs() <= 1e-12 * n.length() * gh.length().max(1e-300) {
                    continue;
                }
                consider((gh * d + h.cross(n) * e + n.cross(g) * f) / den);
            }
        }
    }
    if best.is_finite() { best } else { 0.0 }
}

fn wedge_distance2(v: DVec3, e: DVec3, f: DVec3) -> Option<f64> {
    let n = e.cross(f);
    let nn = n.length_squared();
    if !(nn > 0.0) {
        return None;
    }
    let h = v.dot(n) / nn;
    let foot = v - n * h;
    // foot = a e + b f: solve with the Gram matrix.
    let (ee, ef, ff) = (e.dot(e), e.dot(f), f.dot(f));
    let (fe, fv) = (foot.dot(e), foot.dot(f));
    let det = ee * ff - ef * ef;
    if !(det > 0.0) {
        return None;
    }
    let a = (fe * ff - fv * ef) / det;
    let b = (fv * ee - fe * ef) / det;
    (a >= 0.0 && b >= 0.0).then_some(h * h * nn)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The unit cube `[0, 1]³` as six planes.
    fn unit_box() -> Vec<(DVec3, f64)> {
        vec![
            (DVec3::X, 1.0),
            (-DVec3::X, 0.0),
            (DVec3::Y, 1.0),
            (-DVec3::Y, 0.0),
            (DVec3::Z, 1.0),
            (-DVec3::Z, 0.0),
        ]
    }

    #[test]
    fn distance_to_planes_is_exact_at_faces_edges_and_vertices() {
        let b = unit_box();
        let at = |x, y, z| planes_distance2(&b, DVec3::new(x, y, z));
        assert_eq!(at(0.5, 0.5, 0.5), 0.0);
        assert!((at(0.5, 0.5, 3.0) - 4.0).abs() < 1e-12);
        assert!((at(2.0, 3.0, 0.5) - 5.0).abs() < 1e-12);
        assert!((at(-1.0, -1.0, -1.0) - 3.0).abs() < 1e-12);
        // Planes scaled arbitrarily bound the same region.
        let scaled: Vec<_> = b.iter().map(|&(n, d)| (n * 3.0, d * 3.0)).collect();
        assert!((planes_distance2(&scaled, DVec3::new(2.0, 3.0, 0.5)) - 5.0).abs() < 1e-12);
    }

    #[test]
    fn distance_to_planes_matches_dykstras_projection() {
        // A slanted region: the box cut by x + y + z <= 2. Dykstra's alternating projections
        // onto the half-spaces converge to the nearest point, independently of the active
        // sets the function enumerates.
        let mut b = unit_box();
        b.push((DVec3::ONE, 2.0));
        let mut seed = 7u64;
        let mut rnd = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        for _ in 0..200 {
            let p = DVec3::new(rnd() * 6.0 - 3.0, rnd() * 6.0 - 3.0, rnd() * 6.0 - 3.0);
            let mut x = p;
            let mut inc = vec![DVec3::ZERO; b.len()];
            for _ in 0..5000 {
                for (i, &(n, d)) in b.iter().enumerate() {
                    let y = x + inc[i];
                    let over = (n.dot(y) - d).max(0.0) / n.length_squared();
                    let z = y - n * over;
                    inc[i] = y - z;
                    x = z;
                }
            }
            let want = (x - p).length_squared();
            let got = planes_distance2(&b, p);
            assert!((got - want).abs() < 1e-6, "{p}: {got} against Dykstra's {want}");
        }
    }
}
