//! What the beam tracer asks about one leaf: its spans along a ray, whether a face is planar,
//! whether a cap may show between four rays on a side, whether it is solid or convex, the
//! parallelepiped holding it, and a lower bound on its least width.

use glam::DVec3;

use super::Prepared;
use crate::csg::Primitive;
use crate::render::intersect::Shape;
use crate::render::ray::Ray;
use crate::render::span::Spans;

impl Prepared {
    /// The spans of one leaf alone along the whole line, world normals (no culling; for
    /// reference and tests).
    pub fn leaf_spans(&self, prim: u32, ray: &Ray) -> Spans {
        self.shapes
            .get(prim as usize)
            .map_or_else(Spans::new, |s| s.spans(ray))
    }

    /// Whether face `face` of leaf `prim` is flat (a plane in world space too, as affine maps
    /// keep planes): cube faces, convex polyhedra's faces, frustum caps. A mesh's faces may be
    /// non-planar polygons and a sphere or a frustum's side is curved: `false`.
    pub fn face_is_planar(&self, prim: u32, face: u32) -> bool {
        match self.shapes.get(prim as usize).map(|s| &s.shape) {
            Some(Shape::Cube | Shape::Convex(_) | Shape::Prism(_)) => true,
            Some(Shape::Frustum { .. }) => face != 0,
            Some(Shape::Revolution(r)) => r.face_is_planar(face),
            _ => false,
        }
    }

    /// For four rays that all see face `face` of leaf `prim` first (its outside, or its
    /// inside for a subtracted one, `cut`): whether another face may show between them,
    /// though the face's part of the view is not convex. `eye`: the perspective eye, `None`
    /// for parallel rays. Conservative: `true` when a beam's section needed is not a bounded
    /// quad.
    ///
    /// - A frustum's side (face 0): a cap facing the eye (or for the inside one facing away)
    ///   cuts an ellipse out of the side's part of the view that can poke into a region
    ///   without reaching its corners, so the region is not uniform when the rays' beam meets
    ///   a cap's disk that faces that way.
    /// - A revolution's swept surface (a cone band, a cylinder or an annulus): the same for the
    ///   circles bounding it (where the neighbouring surfaces begin, or the hole of an
    ///   annulus), tested whether the circle itself crosses the beam's section by its plane;
    ///   and for a partial sweep, whether the beam meets a cap's plane inside the box of the
    ///   cap. Caps of revolutions and prisms are reported by convex piece and need nothing.
    pub fn cap_may_show(
        &self,
        prim: u32,
        face: u32,
        cut: bool,
        rays: &[Ray; 4],
        eye: Option<DVec3>,
    ) -> bool {
        let Some(sh) = self.shapes.get(prim as usize) else {
            return false;
        };
        match sh.shape {
            Shape::Frustum { .. } if face == 0 => {}
            Shape::Revolution(_) => {}
            _ => return false,
        }
        let inv = &sh.inverse;
        let local = rays.map(|r| (inv.transform_point3(r.origin), inv.transform_vector3(r.dir)));
        let e = eye.map(|e| inv.transform_point3(e));
        match &sh.shape {
            Shape::Frustum { r_bottom, r_top } if face == 0 => {
                for (z, r, outward) in [(0.0, *r_bottom, -1.0), (1.0, *r_top, 1.0)] {
                    // The eye on the cap's outer side (it faces the eye): seen from outside; on
                    // the inner side: seen from inside.
                    let faces_eye = match e {
                        Some(e) => (e.z - z) * outward > 0.0,
                        None => local[0].1.z * outward < 0.0,
                    };
                    if faces_eye == cut {
                        continue;
                    }
                    match section(&local, eye.is_some(), DVec3::Z, z) {
                        None => return true,
                        Some(q) if disk_meets_quad(&q, r) => return true,
                        _ => {}
                    }
                }
                false
            }
            Shape::Revolution(rv) => {
                if let Some(ends) = rv.face_circles(face) {
                    for c in ends {
                        match section(&local, eye.is_some(), DVec3::Z, c.y) {
                            None => return true,
                            Some(q) => {
                                let r = c.x.abs();
                                let inside = q.iter().all(|p| p.0 * p.0 + p.1 * p.1 < r * r);
                                if !inside && disk_meets_quad(&q, r) {
                                    return true;
                                }
                            }
                        }
                    }
                }
                if rv.is_full() {
                    return false;
                }
                let (z0, z1) = rv.z_range;
                let n1 = rv.end_normal;
                // The caps' planes: θ = 0 (normal −Y, along +X) and θ = angle.
                for (n, along) in [
                    (DVec3::new(0.0, -1.0, 0.0), DVec3::X),
                    (n1, DVec3::new(n1.y, -n1.x, 0.0)),
                ] {
                    let Some(q) = plane_section(&local, eye.is_some(), n, along) else {
                        return true;
                    };
                    let (mut lo, mut hi) = ((f64::INFINITY, f64::INFINITY), (-f64::INFINITY, -f64::INFINITY));
                    for p in q {
                        lo = (lo.0.min(p.0), lo.1.min(p.1));
                        hi = (hi.0.max(p.0), hi.1.max(p.1));
                    }
                    let pad = 1e-9 * (rv.r_max + z1.abs().max(z0.abs()));
                    if lo.0 <= rv.r_max + pad && hi.0 >= -pad && lo.1 <= z1 + pad && hi.1 >= z0 - pad {
                        return true;
                    }
                }
                false
            }
            _ => false,
        }
    }

    /// Whether leaf `prim` belongs to the model with only unions above it, so that its whole
    /// solid is part of the model's (and blocks light).
    pub fn leaf_is_solid(&self, prim: u32) -> bool {
        self.solid.get(prim as usize).copied().unwrap_or(false)
    }

    /// The eight corners of a parallelepiped holding leaf `prim` (its canonical box under its
    /// transform, much tighter than the world box for a rotated cylinder; for an extrusion or a
    /// revolution [`crate::render::extruded::extruded_box`] under it; the world box for a
    /// polyhedron), numbered as bits (x, y, z).
    pub fn leaf_hull_box(&self, prim: u32) -> Option<[DVec3; 8]> {
        let l = self.sources.get(prim as usize)?;
        let (lo, hi, m) = match l.primitive {
            Primitive::Sphere { .. } => (DVec3::splat(-1.0), DVec3::ONE, Some(&l.transform)),
            Primitive::Cube => (DVec3::ZERO, DVec3::ONE, Some(&l.transform)),
            Primitive::Frustum { .. } => {
                (DVec3::new(-1.0, -1.0, 0.0), DVec3::ONE, Some(&l.transform))
            }
            Primitive::Extrusion(_) | Primitive::Revolution(_) => {
                let b = crate::render::extruded::extruded_box(&l.primitive)?;
                (b.min, b.max, Some(&l.transform))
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
    pub(super) fn min_width_of(&self, prim: u32) -> f64 {
        let Some(l) = self.sources.get(prim as usize) else {
            return 0.0;
        };
        let m = &l.transform.matrix3;
        // Extrusions and revolutions: their width in their own frame times the least stretch
        // of the map (σ_min ≥ |det| / ‖M‖_F², a lower bound that needs no decomposition).
        let local = match &l.primitive {
            Primitive::Extrusion(e) => Some(extrusion_width(e)),
            Primitive::Revolution(r) => Some(revolution_width(r)),
            _ => None,
        };
        if let Some(w) = local {
            let frob2 = m.x_axis.length_squared() + m.y_axis.length_squared() + m.z_axis.length_squared();
            let sigma = m.determinant().abs() / frob2;
            let w = w * sigma;
            return if w.is_finite() && w > 0.0 { w } else { 0.0 };
        }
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

    /// The radius, in the canonical frame, of a ball about the axis (or centre) inside leaf
    /// `prim`'s shape as drawn, over its canonical radius: 1 for a round sphere or frustum,
    /// the nearest face's distance for a faceted sphere, `cos(π/n)` for an n-sided frustum;
    /// 0 for other leaves.
    pub fn leaf_inball(&self, prim: u32) -> f64 {
        let i = prim as usize;
        let (Some(l), Some(sh)) = (self.sources.get(i), self.shapes.get(i)) else {
            return 0.0;
        };
        match (&l.primitive, &sh.shape) {
            (Primitive::Sphere { .. }, Shape::Sphere) => 1.0,
            (Primitive::Sphere { .. }, Shape::Convex(c)) => c
                .planes
                .iter()
                .map(|p| p.d)
                .fold(f64::INFINITY, f64::min)
                .clamp(0.0, 1.0),
            (Primitive::Frustum { .. }, Shape::Frustum { .. }) => 1.0,
            (Primitive::Frustum { fragments, .. }, _) => {
                (std::f64::consts::PI / f64::from((*fragments).max(3))).cos()
            }
            _ => 0.0,
        }
    }

    /// Whether leaf `prim` is convex (no ray leaving its surface outwards meets it again).
    pub fn leaf_is_convex(&self, prim: u32) -> bool {
        matches!(
            self.shapes.get(prim as usize).map(|s| &s.shape),
            Some(Shape::Sphere | Shape::Frustum { .. } | Shape::Cube | Shape::Convex(_))
        ) || matches!(
            self.shapes.get(prim as usize).map(|s| &s.shape),
            Some(Shape::Prism(p)) if p.convex
        )
    }
}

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

/// Where the four local rays meet the plane `z = h` (`axis` Z), as (x, y); `None` when one is
/// parallel to it or (perspective) meets it behind the eye.
fn section(local: &[(DVec3, DVec3); 4], forward: bool, axis: DVec3, h: f64) -> Option<[(f64, f64); 4]> {
    let mut q = [(0.0f64, 0.0f64); 4];
    for (i, (o, d)) in local.iter().enumerate() {
        let t = (h - o.dot(axis)) / d.dot(axis);
        if !t.is_finite() || (forward && t < 0.0) {
            return None;
        }
        q[i] = (o.x + t * d.x, o.y + t * d.y);
    }
    Some(q)
}

/// Where the four local rays meet the plane through the Z axis with normal `n`, as
/// (`along` coordinate, z); `None` as for [`section`].
fn plane_section(
    local: &[(DVec3, DVec3); 4],
    forward: bool,
    n: DVec3,
    along: DVec3,
) -> Option<[(f64, f64); 4]> {
    let mut q = [(0.0f64, 0.0f64); 4];
    for (i, (o, d)) in local.iter().enumerate() {
        let t = -o.dot(n) / d.dot(n);
        if !t.is_finite() || (forward && t < 0.0) {
            return None;
        }
        let p = *o + *d * t;
        q[i] = (p.dot(along), p.z);
    }
    Some(q)
}

/// Whether the disk of radius `r` about the origin meets the convex quad `q`: the centre is
/// inside, or an edge comes within r of it.
fn disk_meets_quad(q: &[(f64, f64); 4], r: f64) -> bool {
    let cross = |a: (f64, f64), b: (f64, f64)| a.0 * b.1 - a.1 * b.0;
    let sides: [f64; 4] = std::array::from_fn(|i| {
        let (a, b) = (q[i], q[(i + 1) % 4]);
        cross((b.0 - a.0, b.1 - a.1), (-a.0, -a.1))
    });
    if sides.iter().all(|&x| x >= 0.0) || sides.iter().all(|&x| x <= 0.0) {
        return true;
    }
    (0..4).any(|i| {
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
    })
}

/// The least width of a set of 2D points' hull over `n` directions, less what the width can
/// change between two samples (it moves by at most the span of the points times the angle
/// step), so never more than the true least width; 0 for fewer than three points.
fn least_width_2d(pts: &[glam::DVec2], n: u32) -> f64 {
    if pts.len() < 3 {
        return 0.0;
    }
    let c = pts.iter().fold(glam::DVec2::ZERO, |a, p| a + *p) / pts.len() as f64;
    let r = pts.iter().map(|p| (*p - c).length()).fold(0.0, f64::max);
    let step = std::f64::consts::PI / f64::from(n);
    let least = (0..n)
        .map(|k| {
            let (sn, cs) = (step * f64::from(k)).sin_cos();
            let d = glam::DVec2::new(cs, sn);
            let (lo, hi) = pts.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
                let t = (*p - c).dot(d);
                (lo.min(t), hi.max(t))
            });
            hi - lo
        })
        .fold(f64::INFINITY, f64::min);
    (least - 2.0 * r * step).max(0.0)
}

/// A lower bound on a straight prism's least width in its frame (z from 0 to 1), for a convex
/// section: the solid is its region times [0, 1], whose width along a direction at θ to the
/// axis is |cos θ| · 1 + |sin θ| · (the region's width), at least the smaller of the two.
/// Non-convex sections, scaled and twisted extrusions: 0 (not worked out).
fn extrusion_width(e: &crate::csg::Extrusion) -> f64 {
    if e.twist != 0.0 || e.scale != glam::DVec2::ONE {
        return 0.0;
    }
    // Only a convex section makes the width between planes the thinnest chord (a thin-walled
    // L or a letter is thinner than its hull).
    let [o] = &e.region.outlines[..] else {
        return 0.0;
    };
    let n = o.len();
    let convex = n >= 3
        && (0..n).all(|i| {
            let (a, b, c) = (o[i], o[(i + 1) % n], o[(i + 2) % n]);
            (b - a).perp_dot(c - b) >= 0.0
        });
    if !convex {
        return 0.0;
    }
    least_width_2d(o, 720).min(1.0)
}

/// A revolution's thinnest width is not worked out (a ring or a hollow is much thinner than
/// its hull): 0, which claims nothing.
fn revolution_width(_r: &crate::csg::Revolution) -> f64 {
    0.0
}
