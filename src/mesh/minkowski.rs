//! `minkowski()` of solids. OpenSCAD sums convex parts pairwise (each pair: the hull of all
//! sums of their vertices) and unions the results; its parts come from CGAL's convex
//! decomposition. Here a convex operand is one part, and a non-convex one is covered by
//! convex pieces of its own, its surface triangles (the sum of two convex sets is the hull of
//! their vertex sums), plus translated copies of it that fill the inside:
//!
//! - for a convex B, `A ⊕ B = (A + b) ∪ ⋃ (t ⊕ B)` over the triangles `t` of A's surface, for
//!   any point `b` of B (a point `a + b'` of the sum is in `A + b` or, on the segment from `b`
//!   to `b'`, the point `a` leaves A through its surface);
//! - for any B, `A ⊕ B = (a + B) ∪ ⋃ (A ⊕ u)` over the triangles `u` of B's surface, for any
//!   point `a` of A (if `A ∩ (p − B)` is all of A, `p` is in `a + B`; else it has a point on
//!   the surface of `p − B`), and each `A ⊕ u` is the first case.
//!
//! So two non-convex operands take one copy of B, a copy of A per triangle of B, and the sums of
//! all pairs of triangles.

use glam::DVec3;

use super::{Mesh, Solid, hull, triangulate};

/// The most convex pieces one sum may make (a 500-face polyhedron and a non-convex operand of
/// 400 faces would make 200,000 hulls): over it, [`minkowski`] gives up with an error.
pub const MAX_PIECES: usize = 100_000;

/// Whether a closed mesh is convex: its hull has its volume (to a relative 1e-9).
pub fn is_convex(m: &Mesh) -> bool {
    let v = m.volume();
    hull(&m.used_points()).is_some_and(|h| (h.volume() - v).abs() <= 1e-9 * v.abs().max(1e-300))
}

/// The convex pieces whose union is the mesh's solid, as point sets: the mesh itself when it
/// is convex, else each surface triangle and the whole mesh (marked `true`: a copy to
/// translate, not a convex piece).
fn pieces(m: &Mesh) -> Vec<(Vec<DVec3>, bool)> {
    if is_convex(m) {
        return vec![(m.used_points(), false)];
    }
    let mut out: Vec<(Vec<DVec3>, bool)> = triangulate(m)
        .into_iter()
        .map(|(_, t)| (t.iter().map(|&i| m.points[i as usize]).collect(), false))
        .collect();
    out.push((m.used_points(), true));
    out
}

/// The Minkowski sum of two closed meshes, or an error when it would take more than
/// [`MAX_PIECES`] convex pieces. An empty operand gives the other (OpenSCAD drops empty
/// children).
pub fn minkowski(a: &Mesh, b: &Mesh) -> Result<Mesh, String> {
    if a.faces.is_empty() {
        return Ok(b.clone());
    }
    if b.faces.is_empty() {
        return Ok(a.clone());
    }
    let (pa, pb) = (pieces(a), pieces(b));
    if pa.len().saturating_mul(pb.len()) > MAX_PIECES {
        return Err(format!(
            "minkowski() of {} and {} convex pieces exceeds the limit of {MAX_PIECES}",
            pa.len(),
            pb.len()
        ));
    }
    let mut hulls = Vec::new();
    let mut solids = Vec::new();
    let mut copied_b = false;
    for (x, x_whole) in &pa {
        for (y, y_whole) in &pb {
            match (x_whole, y_whole) {
                // Two copies: one of them translated by a point of the other's convex piece
                // is enough, and is made below.
                (true, true) => continue,
                // A copy of A for each convex piece of B, but one copy of B is enough (the
                // second case above); with a convex A there is only one piece anyway.
                (false, true) if copied_b => continue,
                (true, false) | (false, true) => {
                    let (whole, by) = if *x_whole { (a, y[0]) } else { (b, x[0]) };
                    copied_b |= *y_whole;
                    let t = glam::DAffine3::from_translation(by);
                    if let Some(s) = Solid::from_mesh(&whole.transformed(&t)) {
                        solids.push(s);
                    }
                }
                (false, false) => {
                    let sums: Vec<DVec3> = x
                        .iter()
                        .flat_map(|&p| y.iter().map(move |&q| p + q))
                        .collect();
                    if let Some(h) = hull(&sums) {
                        hulls.push(h);
                    }
                }
            }
        }
    }
    if solids.is_empty() && hulls.len() == 1 {
        return Ok(hulls.pop().expect("one hull"));
    }
    solids.extend(hulls.iter().filter_map(Solid::from_mesh));
    Ok(Solid::union_all(solids).to_mesh())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::facets::cube_mesh;
    use glam::DAffine3;

    #[test]
    fn convex_sums_are_hulls() {
        // [0,1]³ ⊕ [0,2]³ = [0,3]³.
        let two = cube_mesh().transformed(&DAffine3::from_scale(DVec3::splat(2.0)));
        let m = minkowski(&cube_mesh(), &two).expect("a sum");
        assert!((m.volume() - 27.0).abs() < 1e-9);
        assert!(is_convex(&m));
    }

    #[test]
    fn a_non_convex_operand() {
        // An L of three unit cubes (volume 3) ⊕ [0, 0.5]³: the L's outline grown by 0.5 on
        // its +x, +y, +z sides: the 2D L (area 3) swept to the L of 1.5-wide arms, i.e. the
        // union of [0,2.5]×[0,1.5] and [0,1.5]×[0,2.5] (area 2.5·1.5·2 − 1.5² = 5.25),
        // 1.5 high.
        let l = Mesh {
            points: vec![
                DVec3::new(0.0, 0.0, 0.0),
                DVec3::new(2.0, 0.0, 0.0),
                DVec3::new(2.0, 1.0, 0.0),
                DVec3::new(1.0, 1.0, 0.0),
                DVec3::new(1.0, 2.0, 0.0),
                DVec3::new(0.0, 2.0, 0.0),
                DVec3::new(0.0, 0.0, 1.0),
                DVec3::new(2.0, 0.0, 1.0),
                DVec3::new(2.0, 1.0, 1.0),
                DVec3::new(1.0, 1.0, 1.0),
                DVec3::new(1.0, 2.0, 1.0),
                DVec3::new(0.0, 2.0, 1.0),
            ],
            faces: vec![
                vec![5, 4, 3, 2, 1, 0],
                vec![6, 7, 8, 9, 10, 11],
                vec![0, 1, 7, 6],
                vec![1, 2, 8, 7],
                vec![2, 3, 9, 8],
                vec![3, 4, 10, 9],
                vec![4, 5, 11, 10],
                vec![5, 0, 6, 11],
            ],
        };
        assert!((l.volume() - 3.0).abs() < 1e-12);
        assert!(!is_convex(&l));
        let half = cube_mesh().transformed(&DAffine3::from_scale(DVec3::splat(0.5)));
        let m = minkowski(&l, &half).expect("a sum");
        assert!((m.volume() - 5.25 * 1.5).abs() < 1e-4, "{}", m.volume());
        // Either order.
        let m = minkowski(&half, &l).expect("a sum");
        assert!((m.volume() - 5.25 * 1.5).abs() < 1e-4, "{}", m.volume());
        // Two non-convex operands (one copy of the second is enough): the L's arms
        // h = [0,2]×[0,1] and v = [0,1]×[0,2] sum to h+h ∪ h+v ∪ v+v = [0,4]×[0,2] ∪
        // [0,3]×[0,3] ∪ [0,2]×[0,4], of area 8 + 3 + 2 = 13, 2 high.
        let m = minkowski(&l, &l).expect("a sum");
        assert!((m.volume() - 26.0).abs() < 1e-4, "{}", m.volume());
    }
}
