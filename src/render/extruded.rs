//! How extrusions and revolutions are drawn ([`extrusion_shape`], [`revolution_shape`]):
//! exact prisms always, exact solids of revolution unless faceted, and twisted or unevenly
//! scaled extrusions as OpenSCAD's mesh (`--facets exact`) or a finer one ([`smooth_mesh`]).

use std::sync::Arc;

use glam::DVec2;

use super::intersect::{Facets, Shape, prepare_mesh, prepare_polyhedron};
use super::prism::Prism;
use super::revolve::Revolve;
use crate::csg::{Extrusion, Mesh, Revolution};
use crate::geom2d::Region;

/// The chord error [`smooth_mesh`] aims at, relative to the radius of the extrusion's bounding
/// cylinder.
pub const SMOOTH_TOLERANCE: f64 = 1e-3;

/// The most wall triangles [`smooth_mesh`] makes; above it the tolerance grows.
pub const SMOOTH_MAX_TRIANGLES: f64 = 1.0e6;

/// The shape an extrusion is drawn as. A prism ([`Extrusion::is_prism`]) is the exact prism
/// whatever `facets` says: its walls are planar, so it is the very solid of OpenSCAD's mesh
/// (walls and caps alike), traced without a triangle mesh. Otherwise OpenSCAD's mesh for
/// [`Facets::Exact`], and the finer [`smooth_mesh`] for the others.
pub fn extrusion_shape(e: &Extrusion, facets: Facets) -> Shape {
    if e.is_prism() {
        let p = Prism::new(e);
        return if p.outline.is_empty() {
            Shape::Empty
        } else {
            Shape::Prism(Arc::new(p))
        };
    }
    if facets == Facets::Exact {
        return prepare_polyhedron(&e.faceted).shape;
    }
    match smooth_mesh(e) {
        Some(m) => prepare_mesh(&m).shape,
        None => prepare_polyhedron(&e.faceted).shape,
    }
}

/// The shape a revolution is drawn as: OpenSCAD's mesh when `facets` keeps its `fragments`
/// faceted, the exact solid otherwise.
pub fn revolution_shape(r: &Revolution, facets: Facets) -> Shape {
    if facets.faceted(r.fragments) {
        return prepare_polyhedron(&r.faceted).shape;
    }
    let mut s = Revolve::new(r);
    if s.outline.is_empty() || !(s.r_max > 0.0) {
        Shape::Empty
    } else {
        if let Shape::Mesh(tm) = prepare_mesh(&revolution_shell(r)).shape {
            s.shell = Some(tm);
        }
        Shape::Revolution(Arc::new(s))
    }
}

/// Triangles that hold the exact surface of a revolution, for the beam tracer's culling (as a
/// polyhedron's faces are tested): with `n` sections of `Δ` degrees, at every height the swept
/// circle of radius r lies between the inscribed polygon (corners at r, OpenSCAD's rings) and
/// the circumscribed one (corners at r / cos(Δ/2)). Each outline edge's band is closed into a
/// shell by both polygons' quads and the flat strips between them at the edge's ends (and, for
/// a partial sweep, the caps of the inscribed rings, which are the exact caps). An unbounded
/// beam that meets the surface enters that shell, so it meets one of these triangles.
pub fn revolution_shell(r: &Revolution) -> Mesh {
    use crate::eval::builtins::{cos_degrees, sin_degrees};
    use glam::DVec3;
    let n = r.fragments.max(3);
    let full = r.is_full();
    let step = if full { 360.0 } else { r.angle } / f64::from(n);
    let k = 1.0 / cos_degrees(step / 2.0);
    let mut points = Vec::new();
    let mut faces = Vec::new();
    let at = |x: f64, y: f64, theta: f64| {
        DVec3::new(x * cos_degrees(theta), x * sin_degrees(theta), y)
    };
    for o in &r.region.outlines {
        let m = o.len();
        for i in 0..m {
            let (p, q) = (o[i], o[(i + 1) % m]);
            for j in 0..n {
                let (t0, t1) = (step * f64::from(j), step * f64::from(j + 1));
                let base = points.len() as u32;
                for (x, y) in [(p.x, p.y), (q.x, q.y)] {
                    for kk in [1.0, k] {
                        points.push(at(x * kk, y, t0));
                        points.push(at(x * kk, y, t1));
                    }
                }
                // Corners: p at r (0, 1), p at k·r (2, 3), q at r (4, 5), q at k·r (6, 7).
                let quad = |a: u32, b: u32, c: u32, d: u32| vec![base + a, base + b, base + c, base + d];
                faces.push(quad(0, 1, 5, 4)); // inscribed band
                faces.push(quad(2, 3, 7, 6)); // circumscribed band
                faces.push(quad(0, 1, 3, 2)); // strip at p
                faces.push(quad(4, 5, 7, 6)); // strip at q
            }
        }
    }
    if !full {
        for f in &r.faceted.faces {
            // The caps are the faceted mesh's faces in the planes θ = 0 and θ = angle.
            let pts: Vec<DVec3> = f.iter().map(|&i| r.faceted.points[i as usize]).collect();
            let in_plane = |theta: f64| {
                let nrm = DVec3::new(-sin_degrees(theta), cos_degrees(theta), 0.0);
                pts.iter().all(|p| nrm.dot(*p).abs() <= 1e-9 * (1.0 + p.length()))
            };
            if in_plane(0.0) || in_plane(r.angle) {
                let base = points.len() as u32;
                points.extend(pts.iter().copied());
                faces.push((0..pts.len() as u32).map(|i| base + i).collect());
            }
        }
    }
    Mesh { points, faces }
}

/// A mesh of a twisted or unevenly scaled extrusion whose deviation from the true (curved,
/// ruled) walls is about [`SMOOTH_TOLERANCE`] of the bounding radius `R = ρ·max(1, sx, sy)`
/// (ρ: the region's largest vertex radius); `None` when the region has no extent.
///
/// The wall over edge p → q is `P(u, z) = Rot(−τz)·((p + u·e) ⊙ k(z)) + z·ẑ` with τ the twist
/// (radians) and `k(z) = 1 − (1 − s)·z`: straight along u at every height, curved along z. A
/// mesh of S slices with each edge cut into n pieces interpolates it linearly on cells of
/// `Δz = 1/S` by `Δu = 1/n`, whose error is at most `(Δz²·|P_zz| + 2·Δz·Δu·|P_uz|) / 8`
/// (`P_uu = 0`), with `|P_zz| ≤ ρ·(τ²·max k + 2τ·|s − 1|)` and
/// `|P_uz| ≤ |e|·(τ·max k + |s − 1|)`. Half the tolerance goes to each term: S from the
/// first (the vertices' helices), then n per edge from the second (the twist of a long edge).
/// OpenSCAD's own slice count is a floor. A 360° twist of the unit square [0, 1]² takes 100
/// slices and 23 pieces per edge (18 400 wall triangles). When that would make more than [`SMOOTH_MAX_TRIANGLES`] wall triangles
/// (long texts), the tolerance is raised until it does not.
pub fn smooth_mesh(e: &Extrusion) -> Option<Mesh> {
    let outlines: Vec<&Vec<DVec2>> = e
        .region
        .outlines
        .iter()
        .filter(|o| o.len() >= 2 && o.iter().all(|p| p.is_finite()))
        .collect();
    let rho = outlines
        .iter()
        .flat_map(|o| o.iter())
        .map(|p| p.length())
        .fold(0.0, f64::max);
    let (sx, sy) = (e.scale.x.max(0.0), e.scale.y.max(0.0));
    if !(rho > 0.0) || !rho.is_finite() || !sx.is_finite() || !sy.is_finite() {
        return None;
    }
    let kmax = sx.max(sy).max(1.0);
    let ds = (sx - 1.0).abs().max((sy - 1.0).abs());
    let tau = e.twist.to_radians().abs();
    if !tau.is_finite() {
        return None;
    }
    let pzz = rho * (tau * tau * kmax + 2.0 * tau * ds);
    let puz = tau * kmax + ds; // per unit of edge length
    let edge_lens: Vec<f64> = outlines
        .iter()
        .flat_map(|o| (0..o.len()).map(move |i| (o[(i + 1) % o.len()] - o[i]).length()))
        .collect();
    let mut tol = SMOOTH_TOLERANCE * rho * kmax;
    let (mut slices, mut pieces) = (1u32, Vec::new());
    for _ in 0..8 {
        let dz = if pzz > 0.0 {
            (4.0 * tol / pzz).sqrt().min(1.0)
        } else {
            1.0
        };
        slices = ((1.0 / dz).ceil() as u32).max(e.slices).clamp(1, 100_000);
        let dz = 1.0 / f64::from(slices);
        pieces = edge_lens
            .iter()
            .map(|&l| ((dz * l * puz / (2.0 * tol)).ceil() as u32).clamp(1, 10_000))
            .collect();
        let tris = 2.0 * f64::from(slices) * pieces.iter().map(|&n| f64::from(n)).sum::<f64>();
        if tris <= SMOOTH_MAX_TRIANGLES {
            break;
        }
        tol *= tris / SMOOTH_MAX_TRIANGLES;
    }
    let mut k = 0;
    let mut region = Region::default();
    for o in outlines {
        let mut out = Vec::new();
        for i in 0..o.len() {
            let (p, q) = (o[i], o[(i + 1) % o.len()]);
            let n = pieces[k];
            k += 1;
            out.extend((0..n).map(|j| p + (q - p) * (f64::from(j) / f64::from(n))));
        }
        region.outlines.push(out);
    }
    let fine = Extrusion::new(region, e.scale, e.twist, slices);
    Some(Arc::try_unwrap(fine.faceted).unwrap_or_else(|m| (*m).clone()))
}

/// The extent `(min, max)` of `a · y` over an extrusion or a revolution in its canonical
/// frame (a bound that holds for the exact shape and for every mesh of it drawn), `None` for
/// other primitives:
/// - an untwisted extrusion: its bottom and top sections' vertices (the solid is in their
///   hull: the section at z is `(1 − z)·bottom + z·top`, point by point);
/// - a twisted one: the frustum of radius ρ at z = 0 to `ρ·max(sx, sy)` at z = 1 (ρ: the
///   largest vertex radius), which holds every section however turned;
/// - a revolution: exactly the full solid's, `a_z·z_v ± r_v·|a_xy|` over the outline's
///   vertices (a partial one lies inside it).
pub fn extruded_range(p: &crate::csg::Primitive, a: glam::DVec3) -> Option<(f64, f64)> {
    use crate::csg::Primitive;
    let mut lo = f64::INFINITY;
    let mut hi = f64::NEG_INFINITY;
    let mut add = |v: f64| {
        lo = lo.min(v);
        hi = hi.max(v);
    };
    let h = a.truncate().length();
    match p {
        Primitive::Extrusion(e) if e.twist == 0.0 => {
            for v in e.region.outlines.iter().flatten() {
                add(a.x * v.x + a.y * v.y);
                add(a.x * v.x * e.scale.x + a.y * v.y * e.scale.y + a.z);
            }
        }
        Primitive::Extrusion(e) => {
            let rho = e
                .region
                .outlines
                .iter()
                .flatten()
                .map(|v| v.length())
                .fold(0.0, f64::max);
            let rt = rho * e.scale.x.max(e.scale.y).max(0.0);
            add(-rho * h);
            add(rho * h);
            add(a.z - rt * h);
            add(a.z + rt * h);
        }
        Primitive::Revolution(r) => {
            for v in r.region.outlines.iter().flatten() {
                add(a.z * v.y - v.x.abs() * h);
                add(a.z * v.y + v.x.abs() * h);
            }
        }
        _ => return None,
    }
    Some((lo, hi))
}

/// The canonical box of an extrusion or a revolution (see [`extruded_range`]); `None` for
/// other primitives.
pub fn extruded_box(p: &crate::csg::Primitive) -> Option<crate::csg::Aabb> {
    use glam::DVec3;
    let r = |a: DVec3| extruded_range(p, a);
    let (x, y, z) = (r(DVec3::X)?, r(DVec3::Y)?, r(DVec3::Z)?);
    Some(crate::csg::Aabb {
        min: DVec3::new(x.0, y.0, z.0),
        max: DVec3::new(x.1, y.1, z.1),
    })
}
