//! Exact intersection of a world ray with one leaf.
//!
//! The ray is mapped into the leaf's canonical frame with the inverse affine, without
//! normalising the local direction, so the local `t` is the world `t`. The canonical shape is
//! intersected there; normals are mapped back with the inverse-transpose and normalised
//! ([`LeafShape::world_normal`]).
//!
//! Spans produced here carry **local, unnormalised** normals; [`LeafShape::spans`] converts
//! them, and [`super::Prepared`] converts only the hits it returns.

use std::collections::HashMap;
use std::sync::Arc;

use glam::{DAffine3, DMat3, DVec3};

use super::bvh::{Bvh, RayInv};
use super::ray::{Hit, Ray};
use super::span::{Span, Spans};
use crate::csg::{Aabb, Mesh};
pub use crate::mesh::facets::{faceted_frustum_mesh, faceted_sphere_mesh};
pub use crate::mesh::triangulate;
use crate::mesh::facets::newell;

/// How round primitives are drawn.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Facets {
    /// OpenSCAD's polygons, built from each primitive's `fragments` (`--facets exact`).
    Exact,
    /// The true quadrics, ignoring `fragments` (`--facets smooth`).
    Smooth,
    /// Polygons where the fragment count is at most [`AUTO_MAX_FRAGMENTS`], so small that the
    /// polygon is the shape meant (a `$fn = 6` hexagon, a `$fn = 4` pyramid), quadrics otherwise
    /// (`--facets auto`, the default).
    #[default]
    Auto,
}

impl Facets {
    /// Whether a round primitive of `fragments` fragments is drawn as its polygon.
    pub fn faceted(self, fragments: u32) -> bool {
        match self {
            Facets::Exact => fragments <= MAX_FACET_FRAGMENTS,
            Facets::Smooth => false,
            Facets::Auto => fragments <= AUTO_MAX_FRAGMENTS,
        }
    }

    /// Parses `exact`, `smooth` or `auto`.
    pub fn parse(s: &str) -> Option<Facets> {
        match s.to_ascii_lowercase().as_str() {
            "exact" => Some(Facets::Exact),
            "smooth" => Some(Facets::Smooth),
            "auto" => Some(Facets::Auto),
            _ => None,
        }
    }
}

/// Above this many fragments a faceted sphere or frustum is drawn as the true shape even with
/// [`Facets::Exact`] (the polygon would have millions of faces and look the same).
pub const MAX_FACET_FRAGMENTS: u32 = 1024;

/// [`Facets::Auto`] keeps the polygon up to this many fragments. OpenSCAD's default
/// `$fa = 12, $fs = 2` gives at least 5 fragments and 30 for any radius of 10 or more, so
/// only deliberate `$fn` values and the smallest default circles (radius up to about 2.5: 5 to
/// 8 fragments, which OpenSCAD also shows as such polygons) stay polygons; a default circle of
/// radius 5 (16 fragments) is drawn round.
pub const AUTO_MAX_FRAGMENTS: u32 = 8;

/// A half-space `n · x <= d` bounding a convex polyhedron, from face `face`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Plane {
    /// Outward normal (unit length in the local frame).
    pub n: DVec3,
    /// Offset.
    pub d: f64,
    /// The face id it reports.
    pub face: u32,
}

/// A convex polyhedron as the intersection of half-spaces.
#[derive(Clone, Debug, PartialEq)]
pub struct Convex {
    /// The bounding planes.
    pub planes: Vec<Plane>,
}

/// One triangle of a general mesh (a fan piece of face `face`).
#[derive(Clone, Copy, Debug, PartialEq)]
struct Tri {
    v0: DVec3,
    e1: DVec3,
    e2: DVec3,
    face: u32,
}

/// A general (possibly non-convex, possibly open) triangle mesh with its own BVH.
#[derive(Clone, Debug)]
pub struct TriMesh {
    tris: Vec<Tri>,
    bvh: Bvh,
    /// Every edge has its opposite: crossings pair into solid spans. Otherwise every crossing is
    /// a bare surface.
    pub closed: bool,
    /// Crossings of the same direction closer than this (local length) are one crossing (a ray
    /// through an edge or vertex hits several triangles).
    merge_len: f64,
}

/// The canonical shape of a prepared leaf.
#[derive(Clone, Debug)]
pub enum Shape {
    /// Unit sphere about the origin.
    Sphere,
    /// Radius `r_bottom` at z = 0 to `r_top` at z = 1.
    Frustum {
        /// Radius at z = 0.
        r_bottom: f64,
        /// Radius at z = 1.
        r_top: f64,
    },
    /// The unit cube [0, 1]³.
    Cube,
    /// A convex polyhedron (also faceted spheres and frusta).
    Convex(Arc<Convex>),
    /// A general mesh.
    Mesh(Arc<TriMesh>),
    /// An extrusion with planar walls, exactly ([`super::prism`]).
    Prism(Arc<super::prism::Prism>),
    /// A solid of revolution, exactly ([`super::revolve`]).
    Revolution(Arc<super::revolve::Revolve>),
    /// Nothing (a degenerate polyhedron).
    Empty,
}

/// A leaf ready for intersection: its inverse transform, its normal matrix and its shape.
#[derive(Clone, Debug)]
pub struct LeafShape {
    /// World → local.
    pub inverse: DAffine3,
    /// Local normal → world normal (inverse-transpose of the linear part).
    pub normal_matrix: DMat3,
    /// The canonical shape.
    pub shape: Shape,
    /// This leaf's index (reported as `Hit::prim`).
    pub prim: u32,
}

fn hit(t: f64, prim: u32, face: u32, normal: DVec3) -> Hit {
    Hit {
        t,
        prim,
        face,
        normal,
        cut: false,
    }
}

impl LeafShape {
    /// A leaf from its local → world transform. A non-invertible or non-finite transform (which
    /// lowering never passes on) gives an empty shape.
    pub fn new(transform: &DAffine3, shape: Shape, prim: u32) -> LeafShape {
        let det = transform.matrix3.determinant();
        let inverse = transform.inverse();
        let ok = det.is_finite()
            && det != 0.0
            && inverse.matrix3.is_finite()
            && inverse.translation.is_finite();
        LeafShape {
            inverse: if ok { inverse } else { DAffine3::IDENTITY },
            normal_matrix: if ok {
                inverse.matrix3.transpose()
            } else {
                DMat3::IDENTITY
            },
            shape: if ok { shape } else { Shape::Empty },
            prim,
        }
    }

    /// The unit world normal of a local normal (zero if degenerate).
    pub fn world_normal(&self, local: DVec3) -> DVec3 {
        (self.normal_matrix * local).normalize_or_zero()
    }

    /// The spans of the whole line through `ray`, with world normals.
    pub fn spans(&self, ray: &Ray) -> Spans {
        let mut s = self.local_spans(ray);
        for sp in s.iter_mut() {
            sp.enter.normal = self.world_normal(sp.enter.normal);
            sp.exit.normal = self.world_normal(sp.exit.normal);
        }
        s
    }

    /// The spans of the whole line through `ray`, with local unnormalised normals. Non-finite
    /// rays and degenerate results give nothing (never a NaN span).
    pub fn local_spans(&self, ray: &Ray) -> Spans {
        let mut out = Spans::new();
        self.local_spans_into(ray, &mut out);
        out
    }

    /// [`LeafShape::local_spans`], appended to `out` (sorted and disjoint among themselves).
    pub fn local_spans_into<E: Extend<Span>>(&self, ray: &Ray, out: &mut E) {
        if ray.is_valid() {
            self.local_spans_valid(ray, out);
        }
    }

    /// [`LeafShape::local_spans_into`] for a ray already known to be valid (finite): the
    /// tracer checks that once per ray, not once per leaf. Every shape function rejects what a
    /// non-finite local ray (overflow) would give, and [`push`] drops non-finite spans.
    #[inline(always)]
    pub(crate) fn local_spans_valid<E: Extend<Span>>(&self, ray: &Ray, out: &mut E) {
        let o = self.inverse.transform_point3(ray.origin);
        let d = self.inverse.transform_vector3(ray.dir);
        if d == DVec3::ZERO {
            return;
        }
        let p = self.prim;
        match &self.shape {
            Shape::Sphere => push(out, sphere(o, d, p)),
            Shape::Frustum { r_bottom, r_top } => push(out, frustum(o, d, *r_bottom, *r_top, p)),
            Shape::Cube => push(out, cube(o, d, p)),
            Shape::Convex(c) => push(out, convex(&c.planes, o, d, p)),
            Shape::Mesh(m) => {
                let mut tmp = Spans::new();
                m.spans(o, d, p, &mut tmp);
                out.extend(tmp);
            }
            Shape::Prism(pr) => pr.spans(o, d, p, out),
            Shape::Revolution(rv) => rv.spans(o, d, p, out),
            Shape::Empty => {}
        }
    }
}

fn push<E: Extend<Span>>(out: &mut E, s: Option<Span>) {
    if let Some(s) = s
        && s.enter.t < s.exit.t
        && s.enter.t.is_finite()
        && s.exit.t.is_finite()
    {
        out.extend(std::iter::once(s));
    }
}

/// Unit sphere: the chord about the closest point to the centre (accurate for far rays).
fn sphere(o: DVec3, d: DVec3, prim: u32) -> Option<Span> {
    let a = d.length_squared();
    let tc = -o.dot(d) / a;
    let c = o + d * tc;
    let h2 = 1.0 - c.length_squared();
    if !(h2 > 0.0) {
        return None;
    }
    let s = (h2 / a).sqrt();
    let (t0, t1) = (tc - s, tc + s);
    Some(Span {
        enter: hit(t0, prim, 0, o + d * t0),
        exit: hit(t1, prim, 0, o + d * t1),
    })
}

/// Where `a t² + 2 b t + c <= 0`: up to two intervals, ends possibly infinite.
fn quadric_le0(a: f64, b: f64, c: f64) -> ([(f64, f64); 2], usize) {
    const INF: f64 = f64::INFINITY;
    let none = ([(0.0, 0.0); 2], 0);
    let all = ([(-INF, INF), (0.0, 0.0)], 1);
    if a == 0.0 {
        if b == 0.0 {
            return if c <= 0.0 { all } else { none };
        }
        let r = -c / (2.0 * b);
        return if b > 0.0 {
            ([(-INF, r), (0.0, 0.0)], 1)
        } else {
            ([(r, INF), (0.0, 0.0)], 1)
        };
    }
    let disc = b * b - a * c;
    if !(disc > 0.0) {
        // Touching or no real root: positive everywhere (a > 0) or ≤ 0 everywhere (a < 0).
        return if a < 0.0 && disc.is_finite() {
            all
        } else {
            none
        };
    }
    let q = -(b + disc.sqrt().copysign(b));
    let (mut r0, mut r1) = (q / a, c / q);
    if r0 > r1 {
        std::mem::swap(&mut r0, &mut r1);
    }
    if a > 0.0 {
        ([(r0, r1), (0.0, 0.0)], 1)
    } else {
        ([(-INF, r0), (r1, INF)], 2)
    }
}

/// The frustum between z = 0 and z = 1: slab ∩ the side quadric (exact within the slab, where
/// the radius is never negative, so the mirrored nappe of a cone never counts).
fn frustum(o: DVec3, d: DVec3, rb: f64, rt: f64, prim: u32) -> Option<Span> {
    const INF: f64 = f64::INFINITY;
    let k = rt - rb;
    let cap_bot = DVec3::new(0.0, 0.0, -1.0);
    let cap_top = DVec3::new(0.0, 0.0, 1.0);
    // Slab 0 <= z <= 1 (faces 1 and 2).
    let (s0, s1, f0, f1) = if d.z == 0.0 {
        if !(0.0..=1.0).contains(&o.z) {
            return None;
        }
        (-INF, INF, 1, 2)
    } else {
        let ta = -o.z / d.z;
        let tb = (1.0 - o.z) / d.z;
        if d.z > 0.0 {
            (ta, tb, 1, 2)
        } else {
            (tb, ta, 2, 1)
        }
    };
    let w0 = rb + k * o.z;
    let a = d.x * d.x + d.y * d.y - k * k * d.z * d.z;
    let b = o.x * d.x + o.y * d.y - k * d.z * w0;
    let c = o.x * o.x + o.y * o.y - w0 * w0;
    let (pieces, n) = quadric_le0(a, b, c);
    let side_normal = |t: f64| {
        let p = o + d * t;
        let n = DVec3::new(p.x, p.y, -k * (rb + k * p.z));
        if n.length_squared() > 1e-24 {
            n
        } else if rt <= rb {
            // The apex (or a vanishing radius): point along the axis, away from the body.
            cap_top
        } else {
            cap_bot
        }
    };
    let cap = |f: u32| if f == 1 { cap_bot } else { cap_top };
    let mut result: Option<Span> = None;
    for &(lo, hi) in &pieces[..n] {
        let enter = if s0 >= lo {
            hit(s0, prim, f0, cap(f0))
        } else {
            hit(lo, prim, 0, side_normal(lo))
        };
        let exit = if s1 <= hi {
            hit(s1, prim, f1, cap(f1))
        } else {
            hit(hi, prim, 0, side_normal(hi))
        };
        if !(enter.t < exit.t) {
            continue;
        }
        // The frustum is convex: pieces can only touch (at an apex); join them.
        result = Some(match result {
            None => Span { enter, exit },
            Some(r) => Span {
                enter: r.enter,
                exit,
            },
        });
    }
    result
}

/// The unit cube by the slab method, remembering which face bounds each end.
fn cube(o: DVec3, d: DVec3, prim: u32) -> Option<Span> {
    // Slabs of the unit cube, one axis at a time (unrolled; one division per axis).
    let mut t0 = f64::NEG_INFINITY;
    let mut t1 = f64::INFINITY;
    let (mut f0, mut f1) = (0u32, 0u32);
    let (mut n0, mut n1) = (DVec3::ZERO, DVec3::ZERO);
    let mut axis = |oa: f64, da: f64, lo: u32, unit: DVec3| -> bool {
        if da == 0.0 {
            return (0.0..=1.0).contains(&oa);
        }
        let inv = 1.0 / da;
        let ta = -oa * inv;
        let tb = (1.0 - oa) * inv;
        let (near, far, fn_, ff, nn) = if da > 0.0 {
            (ta, tb, lo, lo + 1, -unit)
        } else {
            (tb, ta, lo + 1, lo, unit)
        };
        if near > t0 {
            t0 = near;
            f0 = fn_;
            n0 = nn;
        }
        if far < t1 {
            t1 = far;
            f1 = ff;
            n1 = -nn;
        }
        true
    };
    if !(axis(o.x, d.x, 0, DVec3::X) && axis(o.y, d.y, 2, DVec3::Y) && axis(o.z, d.z, 4, DVec3::Z))
    {
        return None;
    }
    Some(Span {
        enter: hit(t0, prim, f0, n0),
        exit: hit(t1, prim, f1, n1),
    })
}

/// A convex polyhedron: clip the line by every half-space.
fn convex(planes: &[Plane], o: DVec3, d: DVec3, prim: u32) -> Option<Span> {
    let mut t0 = f64::NEG_INFINITY;
    let mut t1 = f64::INFINITY;
    let (mut p0, mut p1) = (None, None);
    for pl in planes {
        let den = pl.n.dot(d);
        let num = pl.d - pl.n.dot(o);
        if den == 0.0 {
            if num < 0.0 {
                return None;
            }
            continue;
        }
        let t = num / den;
        if den < 0.0 {
            if t > t0 {
                t0 = t;
                p0 = Some(pl);
            }
        } else if t < t1 {
            t1 = t;
            p1 = Some(pl);
        }
        if t0 >= t1 {
            return None;
        }
    }
    let (p0, p1) = (p0?, p1?);
    Some(Span {
        enter: hit(t0, prim, p0.face, p0.n),
        exit: hit(t1, prim, p1.face, p1.n),
    })
}

impl TriMesh {
    /// Whether some triangle may meet `beam` (in this mesh's frame): the mesh's BVH nodes
    /// against the beam's planes, then each triangle by separating axes
    /// ([`super::beam::Beam::misses_polygon`]). Conservative.
    pub fn meets_beam(&self, beam: &super::beam::Beam) -> bool {
        let found = std::cell::Cell::new(false);
        self.bvh.visit_boxes(
            |b| !found.get() && !beam.misses(b),
            |i| {
                if !found.get() {
                    let t = &self.tris[i as usize];
                    found.set(!beam.misses_polygon(&[t.v0, t.v0 + t.e1, t.v0 + t.e2]));
                }
            },
        );
        found.get()
    }
}

impl TriMesh {
    fn spans(&self, o: DVec3, d: DVec3, prim: u32, out: &mut Spans) {
        let ri = RayInv::new(o, d);
        let mut xs: Vec<(f64, bool, u32, DVec3)> = Vec::new();
        self.bvh
            .traverse(&ri, f64::NEG_INFINITY, f64::INFINITY, |i, tmax| {
                let tri = &self.tris[i as usize];
                if let Some((t, entering)) = tri_hit(tri, o, d)
                    && t.is_finite()
                {
                    xs.push((t, entering, tri.face, tri.e1.cross(tri.e2)));
                }
                tmax
            });
        if xs.is_empty() {
            return;
        }
        xs.sort_unstable_by(|a, b| a.0.total_cmp(&b.0));
        let merge_t = self.merge_len / d.length();
        // Drop repeated crossings of the same direction (edge and vertex hits).
        let mut uniq: Vec<(f64, bool, u32, DVec3)> = Vec::with_capacity(xs.len());
        for x in xs {
            if let Some(last) = uniq.last()
                && (x.1 == last.1 || !self.closed)
                && x.0 - last.0 <= merge_t
            {
                continue;
            }
            uniq.push(x);
        }
        if !self.closed {
            for (t, _, face, n) in uniq {
                let h = hit(t, prim, face, n);
                out.push(Span { enter: h, exit: h });
            }
            return;
        }
        // Inside where the crossing count (entries − exits) is positive.
        let mut depth = 0i32;
        let mut enter: Option<Hit> = None;
        for (t, entering, face, n) in uniq {
            let h = hit(t, prim, face, n);
            if entering {
                depth += 1;
                if depth == 1 {
                    enter = Some(h);
                }
            } else if depth > 0 {
                depth -= 1;
                if depth == 0
                    && let Some(e) = enter.take()
                    && e.t < h.t
                {
                    match out.last_mut() {
                        Some(last) if last.exit.t >= e.t => last.exit = h,
                        _ => out.push(Span { enter: e, exit: h }),
                    }
                }
            }
        }
    }
}

/// Möller–Trumbore, both sides, edges inclusive. `entering` when the ray goes against the
/// face's outward normal.
#[inline]
fn tri_hit(tri: &Tri, o: DVec3, d: DVec3) -> Option<(f64, bool)> {
    let p = d.cross(tri.e2);
    let det = tri.e1.dot(p);
    if det == 0.0 || !det.is_finite() {
        return None;
    }
    let inv = 1.0 / det;
    let s = o - tri.v0;
    let u = s.dot(p) * inv;
    if !(0.0..=1.0).contains(&u) {
        return None;
    }
    let q = s.cross(tri.e1);
    let v = d.dot(q) * inv;
    if !(v >= 0.0 && u + v <= 1.0) {
        return None;
    }
    // d · (e1 × e2) = −det: entering (against the normal) when det > 0.
    Some((tri.e2.dot(q) * inv, det > 0.0))
}

/// What preparing a polyhedron found out.
#[derive(Clone, Debug)]
pub struct PolyInfo {
    /// The shape to intersect.
    pub shape: Shape,
    /// A warning for the user, if any (open or inside-out meshes).
    pub warning: Option<String>,
}

/// Prepares a polyhedron: half-spaces if it is closed and convex (every point on or behind
/// every face plane, with a tolerance relative to its size), otherwise a triangle mesh with a
/// BVH. Open meshes are drawn as bare surfaces and inside-out ones flipped, with a warning.
pub fn prepare_polyhedron(mesh: &Mesh) -> PolyInfo {
    prepare(mesh, true)
}

/// Prepares a polyhedron as a general triangle mesh even when it is convex (for comparisons).
pub fn prepare_mesh(mesh: &Mesh) -> PolyInfo {
    prepare(mesh, false)
}

fn prepare(mesh: &Mesh, allow_convex: bool) -> PolyInfo {
    let pts = &mesh.points;
    let faces: Vec<&[u32]> = mesh
        .faces
        .iter()
        .map(|f| f.as_slice())
        .filter(|f| f.len() >= 3 && f.iter().all(|&i| (i as usize) < pts.len()))
        .collect();
    let used: Vec<DVec3> = {
        let mut seen = vec![false; pts.len()];
        for f in &faces {
            for &i in f.iter() {
                seen[i as usize] = true;
            }
        }
        (0..pts.len())
            .filter(|&i| seen[i])
            .map(|i| pts[i])
            .collect()
    };
    let bb = used
        .iter()
        .fold(Aabb::EMPTY, |b, p| b.union(Aabb { min: *p, max: *p }));
    let diag = if bb.is_empty() {
        0.0
    } else {
        (bb.max - bb.min).length()
    };
    if faces.is_empty() || !(diag > 0.0) || !diag.is_finite() {
        return PolyInfo {
            shape: Shape::Empty,
            warning: Some("degenerate polyhedron (no area) not drawn".into()),
        };
    }
    // Closed: every directed edge has its reverse as often as itself.
    let mut edges: HashMap<(u32, u32), i32> = HashMap::new();
    for f in &faces {
        for (i, &a) in f.iter().enumerate() {
            let b = f[(i + 1) % f.len()];
            if a != b {
                let (key, s) = if a < b { ((a, b), 1) } else { ((b, a), -1) };
                *edges.entry(key).or_insert(0) += s;
            }
        }
    }
    let closed = edges.values().all(|&c| c == 0);
    // Signed volume (divergence theorem over fan triangles about the box centre).
    let c0 = (bb.min + bb.max) * 0.5;
    let mut vol = 0.0;
    for f in &faces {
        let a = pts[f[0] as usize] - c0;
        for w in f[1..].windows(2) {
            let b = pts[w[0] as usize] - c0;
            let c = pts[w[1] as usize] - c0;
            vol += a.dot(b.cross(c)) / 6.0;
        }
    }
    let mut warning = None;
    let flip = closed && vol < 0.0;
    if flip {
        warning = Some("polyhedron faces are inside out; drawn flipped".into());
    }
    let solid = closed && vol.abs() > 1e-12 * diag * diag * diag;
    if !closed {
        warning = Some("polyhedron is not closed; drawn as a surface".into());
    }
    let sign = if flip { -1.0 } else { 1.0 };
    if allow_convex && solid && faces.len() <= 1024 && faces.len() * used.len() <= 4_000_000 {
        let tol = 1e-9 * diag;
        let mut planes = Vec::with_capacity(faces.len());
        let mut convex = true;
        'faces: for (fi, f) in mesh.faces.iter().enumerate() {
            if f.len() < 3 || f.iter().any(|&i| (i as usize) >= pts.len()) {
                continue;
            }
            let n = newell(pts, f) * sign;
            let len = n.length();
            if !(len > 1e-300) {
                continue;
            }
            let n = n / len;
            let centroid = f.iter().map(|&i| pts[i as usize]).sum::<DVec3>() / f.len() as f64;
            let d = n.dot(centroid);
            for p in &used {
                if n.dot(*p) - d > tol {
                    convex = false;
                    break 'faces;
                }
            }
            planes.push(Plane {
                n,
                d,
                face: fi as u32,
            });
        }
        if convex {
            return PolyInfo {
                shape: Shape::Convex(Arc::new(Convex { planes })),
                warning,
            };
        }
    }
    // General mesh: every face triangulated (ear clipping in its plane).
    let mut tris = Vec::new();
    for (fi, [a, b, c]) in triangulate(mesh) {
        let [a, b, c] = [a, b, c].map(|k| pts[k as usize]);
        let (b, c) = if flip { (c, b) } else { (b, c) };
        let (e1, e2) = (b - a, c - a);
        if e1.cross(e2) == DVec3::ZERO {
            continue;
        }
        tris.push(Tri {
            v0: a,
            e1,
            e2,
            face: fi as u32,
        });
    }
    let boxes: Vec<Aabb> = tris
        .iter()
        .map(|t| {
            let (a, b, c) = (t.v0, t.v0 + t.e1, t.v0 + t.e2);
            Aabb {
                min: a.min(b).min(c),
                max: a.max(b).max(c),
            }
        })
        .collect();
    let bvh = Bvh::build(&boxes);
    PolyInfo {
        shape: Shape::Mesh(Arc::new(TriMesh {
            tris,
            bvh,
            closed,
            merge_len: 1e-10 * diag,
        })),
        warning,
    }
}


/// Convex planes of a polygon list whose shape contains `centre`, each normal turned away from
/// it. Faces with no area are left out.
fn convex_from_polygons(polys: &[(Vec<DVec3>, u32)], centre: DVec3) -> Convex {
    let mut planes = Vec::with_capacity(polys.len());
    for (poly, face) in polys {
        let idx: Vec<u32> = (0..poly.len() as u32).collect();
        let n = newell(poly, &idx);
        let len = n.length();
        if !(len > 1e-300) {
            continue;
        }
        let mut n = n / len;
        let c = poly.iter().sum::<DVec3>() / poly.len() as f64;
        if n.dot(c - centre) < 0.0 {
            n = -n;
        }
        planes.push(Plane {
            n,
            d: n.dot(c),
            face: *face,
        });
    }
    Convex { planes }
}

/// OpenSCAD's polygonal sphere as half-spaces ([`faceted_sphere_mesh`]'s faces).
pub fn faceted_sphere(fragments: u32) -> Convex {
    convex_of(&faceted_sphere_mesh(fragments), DVec3::ZERO)
}

/// OpenSCAD's polygonal frustum as half-spaces ([`faceted_frustum_mesh`]'s faces).
pub fn faceted_frustum(r_bottom: f64, r_top: f64, fragments: u32) -> Convex {
    convex_of(
        &faceted_frustum_mesh(r_bottom, r_top, fragments),
        DVec3::new(0.0, 0.0, 0.5),
    )
}

fn convex_of(m: &Mesh, centre: DVec3) -> Convex {
    let polys: Vec<(Vec<DVec3>, u32)> = m
        .faces
        .iter()
        .enumerate()
        .map(|(i, f)| (f.iter().map(|&k| m.points[k as usize]).collect(), i as u32))
        .collect();
    convex_from_polygons(&polys, centre)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quadric_intervals() {
        // t² − 1 ≤ 0: [−1, 1].
        assert_eq!(quadric_le0(1.0, 0.0, -1.0), ([(-1.0, 1.0), (0.0, 0.0)], 1));
        // −t² + 1 ≤ 0: outside (−1, 1).
        let (p, n) = quadric_le0(-1.0, 0.0, 1.0);
        assert_eq!(n, 2);
        assert_eq!((p[0].1, p[1].0), (-1.0, 1.0));
        // Linear 2t + 4 ≤ 0: t ≤ −2; no root and a > 0: nothing; NaN: nothing.
        assert_eq!(quadric_le0(0.0, 1.0, 4.0).0[0], (f64::NEG_INFINITY, -2.0));
        assert_eq!(quadric_le0(1.0, 0.0, 1.0).1, 0);
        assert_eq!(quadric_le0(f64::NAN, 0.0, 1.0).1, 0);
    }

    #[test]
    fn faceted_face_counts() {
        // sphere: 2 caps + (rings − 1) bands of `fragments` quads.
        assert_eq!(faceted_sphere(30).planes.len(), 2 + 14 * 30);
        assert_eq!(faceted_sphere(5).planes.len(), 2 + 2 * 5);
        // frustum: sides + caps; a cone has no cap at its apex.
        assert_eq!(faceted_frustum(1.0, 1.0, 6).planes.len(), 8);
        assert_eq!(faceted_frustum(1.0, 0.0, 6).planes.len(), 7);
    }

    #[test]
    fn degenerate_polyhedra() {
        let flat = Mesh {
            points: vec![DVec3::ZERO, DVec3::X, DVec3::Y],
            faces: vec![vec![0, 1, 2], vec![2, 1, 0]],
        };
        // Closed but without volume: a mesh that yields no solid span.
        let info = prepare_polyhedron(&flat);
        let l = LeafShape::new(&DAffine3::IDENTITY, info.shape, 0);
        let r = Ray::new(DVec3::new(0.2, 0.2, 1.0), -DVec3::Z);
        assert!(l.spans(&r).is_empty());
        let point = Mesh {
            points: vec![DVec3::ZERO; 3],
            faces: vec![vec![0, 1, 2]],
        };
        assert!(matches!(prepare_polyhedron(&point).shape, Shape::Empty));
    }
}
