//! Mesh booleans with manifold (the engine current OpenSCAD uses), through the `manifold-rs`
//! binding. Its meshes cross the boundary in f32: a solid that goes through a boolean has its
//! points rounded to f32 (about 6e-8 relative), as an STL file rounds them.

use glam::DVec3;

use super::{Mesh, triangulate};

/// A closed solid in manifold's representation.
pub struct Solid(manifold_rs::Manifold);

impl Solid {
    /// The empty solid.
    pub fn empty() -> Solid {
        Solid(manifold_rs::Manifold::empty())
    }

    /// The solid a closed mesh bounds (faces triangulated); `None` when manifold does not
    /// accept the mesh as a closed oriented surface (open, self-touching or badly wound).
    pub fn from_mesh(m: &Mesh) -> Option<Solid> {
        let tris = triangulate(m);
        if tris.is_empty() {
            return None;
        }
        let verts: Vec<f32> = m
            .points
            .iter()
            .flat_map(|p| [p.x as f32, p.y as f32, p.z as f32])
            .collect();
        let idx: Vec<u32> = tris.iter().flat_map(|(_, t)| *t).collect();
        let s = manifold_rs::Mesh::new(&verts, &idx).to_manifold();
        (!s.is_empty()).then_some(Solid(s))
    }

    /// Whether the solid has no triangles.
    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }

    /// Everything in either.
    pub fn union(&self, o: &Solid) -> Solid {
        Solid(self.0.union(&o.0))
    }

    /// This minus `o`.
    pub fn difference(&self, o: &Solid) -> Solid {
        Solid(self.0.difference(&o.0))
    }

    /// What both share.
    pub fn intersection(&self, o: &Solid) -> Solid {
        Solid(self.0.intersection(&o.0))
    }

    /// The union of many solids, folded as a balanced tree (so that a long list costs about
    /// `n log n`, not `n²`, in the size of the partial results).
    pub fn union_all(mut parts: Vec<Solid>) -> Solid {
        while parts.len() > 1 {
            let mut next = Vec::with_capacity(parts.len().div_ceil(2));
            let mut it = parts.into_iter();
            while let Some(a) = it.next() {
                match it.next() {
                    Some(b) => next.push(a.union(&b)),
                    None => next.push(a),
                }
            }
            parts = next;
        }
        parts.pop().unwrap_or_else(Solid::empty)
    }

    /// The solid's surface as a triangle mesh (outward faces), points in f64.
    pub fn to_mesh(&self) -> Mesh {
        let m = self.0.to_mesh();
        let np = (m.num_props() as usize).max(3);
        let points = m
            .vertices()
            .chunks_exact(np)
            .map(|c| DVec3::new(c[0] as f64, c[1] as f64, c[2] as f64))
            .collect();
        let faces = m.indices().chunks_exact(3).map(|t| t.to_vec()).collect();
        Mesh { points, faces }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::facets::cube_mesh;
    use glam::DAffine3;

    fn cube_at(o: DVec3, s: f64) -> Solid {
        let t = DAffine3::from_scale_rotation_translation(DVec3::splat(s), Default::default(), o);
        Solid::from_mesh(&cube_mesh().transformed(&t)).expect("a closed cube")
    }

    #[test]
    fn booleans_of_two_cubes() {
        let (a, b) = (cube_at(DVec3::ZERO, 2.0), cube_at(DVec3::ONE, 2.0));
        let v = |s: Solid| s.to_mesh().volume();
        assert!((v(a.union(&b)) - 15.0).abs() < 1e-5);
        assert!((v(a.difference(&b)) - 7.0).abs() < 1e-5);
        assert!((v(a.intersection(&b)) - 1.0).abs() < 1e-5);
        assert!(a.difference(&a).is_empty());
        let parts = (0..5)
            .map(|i| cube_at(DVec3::X * (3 * i) as f64, 1.0))
            .collect();
        assert!((v(Solid::union_all(parts)) - 5.0).abs() < 1e-5);
    }

    #[test]
    fn open_meshes_are_refused() {
        let mut m = cube_mesh();
        m.faces.pop();
        assert!(Solid::from_mesh(&m).is_none());
    }
}
