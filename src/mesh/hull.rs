//! `hull()` of solids: the convex hull of points (OpenSCAD 2021.01 hands every vertex of its
//! children to CGAL's `convex_hull_3`; here parry's quickhull in f64).

use glam::DVec3;
use parry3d_f64::math::Vector3 as PVec;

use super::Mesh;

/// The convex hull of `points` as a triangle mesh with outward faces, or `None` when the
/// points span no volume (fewer than four, all on a plane or a line: OpenSCAD's hull is then
/// empty too), or when any point is not finite.
pub fn hull(points: &[DVec3]) -> Option<Mesh> {
    if points.len() < 4 || points.iter().any(|p| !p.is_finite()) {
        return None;
    }
    let mut pts: Vec<DVec3> = points.to_vec();
    // Exact duplicates only slow quickhull down.
    pts.sort_by(|a, b| a.to_array().partial_cmp(&b.to_array()).expect("finite"));
    pts.dedup();
    if pts.len() < 4 {
        return None;
    }
    let input: Vec<PVec> = pts.iter().map(|p| PVec::new(p.x, p.y, p.z)).collect();
    let (verts, tris) = parry3d_f64::transformation::try_convex_hull(&input).ok()?;
    let mut mesh = Mesh {
        points: verts.iter().map(|v| DVec3::new(v.x, v.y, v.z)).collect(),
        faces: tris.iter().map(|t| t.to_vec()).collect(),
    };
    let v = mesh.volume();
    let (lo, hi) = mesh.bounds()?;
    let scale = (hi - lo).max_element();
    // A flat hull (within rounding of the box's size) is no solid.
    if v.abs() <= 1e-12 * scale * scale * scale {
        return None;
    }
    if v < 0.0 {
        for f in &mut mesh.faces {
            f.reverse();
        }
    }
    Some(mesh)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hull_of_a_cube_and_a_point() {
        let mut pts: Vec<DVec3> = (0..8)
            .map(|i| DVec3::new((i & 1) as f64, ((i >> 1) & 1) as f64, ((i >> 2) & 1) as f64))
            .collect();
        // Inside points change nothing.
        pts.push(DVec3::splat(0.5));
        pts.push(DVec3::splat(0.25));
        let m = hull(&pts).expect("a solid");
        assert!((m.volume() - 1.0).abs() < 1e-12);
        // A pyramid of height 1 on the top face adds 1/3.
        pts.push(DVec3::new(0.5, 0.5, 2.0));
        let m = hull(&pts).expect("a solid");
        assert!((m.volume() - 4.0 / 3.0).abs() < 1e-12, "{}", m.volume());
    }

    #[test]
    fn flat_or_few_points_have_no_hull() {
        let square = [DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::new(1.0, 1.0, 0.0)];
        assert!(hull(&square).is_none());
        assert!(hull(&square[..3]).is_none());
        assert!(hull(&[DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::Z, DVec3::NAN]).is_none());
    }
}
