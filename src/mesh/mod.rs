//! Geometry that needs a mesh (issue 20): what OpenSCAD computes on evaluated geometry
//! rather than draws from the CSG tree. OpenSCAD's polygon meshes of the primitives
//! ([`facets`]), faces as triangles ([`triangulate`]), convex hulls ([`hull`]), mesh booleans
//! with manifold ([`Solid`]) and Minkowski sums ([`minkowski`]).
//!
//! Everything here is a pure function of points and faces; the CSG stage (`csg::meshed`) calls
//! it for `hull`, `minkowski`, `resize` and the meshes of files, and turns the result into a
//! polyhedron leaf.

pub mod facets;
mod hull;
mod minkowski;
mod solid;
pub mod surface;

use std::collections::HashMap;

use glam::{DAffine3, DVec3};

pub use hull::hull;
pub use minkowski::minkowski;
pub use solid::Solid;

/// A closed triangle-or-polygon mesh in its own frame.
#[derive(Clone, Debug, PartialEq)]
pub struct Mesh {
    /// Vertex positions.
    pub points: Vec<DVec3>,
    /// Faces as vertex indices, counter-clockwise seen from outside (OpenSCAD's clockwise input
    /// reversed).
    pub faces: Vec<Vec<u32>>,
}

impl Mesh {
    /// The mesh with no points.
    pub fn empty() -> Mesh {
        Mesh {
            points: Vec::new(),
            faces: Vec::new(),
        }
    }

    /// The mesh's points moved by `t`; a mirroring `t` turns the faces round, so that they
    /// stay counter-clockwise seen from outside.
    pub fn transformed(&self, t: &DAffine3) -> Mesh {
        let flip = t.matrix3.determinant() < 0.0;
        Mesh {
            points: self.points.iter().map(|&p| t.transform_point3(p)).collect(),
            faces: self
                .faces
                .iter()
                .map(|f| {
                    let mut f = f.clone();
                    if flip {
                        f.reverse();
                    }
                    f
                })
                .collect(),
        }
    }

    /// The smallest and largest corner of the points the faces use (`None` without faces).
    pub fn bounds(&self) -> Option<(DVec3, DVec3)> {
        let mut it = self
            .faces
            .iter()
            .flatten()
            .map(|&i| self.points[i as usize]);
        let first = it.next()?;
        Some(it.fold((first, first), |(lo, hi), p| (lo.min(p), hi.max(p))))
    }

    /// The enclosed volume (positive for outward faces; a fan over each face, so exact for
    /// planar faces).
    pub fn volume(&self) -> f64 {
        self.faces
            .iter()
            .filter(|f| f.len() >= 3)
            .map(|f| {
                let a = self.points[f[0] as usize];
                (1..f.len() - 1)
                    .map(|i| {
                        let (b, c) = (self.points[f[i] as usize], self.points[f[i + 1] as usize]);
                        a.dot(b.cross(c))
                    })
                    .sum::<f64>()
            })
            .sum::<f64>()
            / 6.0
    }

    /// The points the faces use, each once (in the order of first use).
    pub fn used_points(&self) -> Vec<DVec3> {
        let mut seen = vec![false; self.points.len()];
        let mut out = Vec::new();
        for &i in self.faces.iter().flatten() {
            if let Some(s) = seen.get_mut(i as usize)
                && !*s
            {
                *s = true;
                out.push(self.points[i as usize]);
            }
        }
        out
    }
}

/// The scale `resize()` applies to a box of `size` (OpenSCAD 2021.01's `PolySet::resize` rule:
/// an axis with a positive new size is scaled to it, an `auto` axis without one by the scale
/// of the largest requested axis, any other kept).
pub fn resize_scale(size: DVec3, newsize: [f64; 3], auto: [bool; 3]) -> DVec3 {
    let mut maxdim = 0;
    for i in 1..3 {
        if newsize[i] > newsize[maxdim] {
            maxdim = i;
        }
    }
    let mut scale = [1.0; 3];
    for i in 0..3 {
        if newsize[i] > 0.0 && size[i] > 0.0 {
            scale[i] = newsize[i] / size[i];
        }
    }
    let autoscale = if newsize[maxdim] > 0.0 {
        scale[maxdim]
    } else {
        1.0
    };
    for i in 0..3 {
        if auto[i] && newsize[i] <= 0.0 {
            scale[i] = autoscale;
        }
    }
    DVec3::from_array(scale)
}

/// Builds a mesh from polygons of points, welding equal points (files and `surface()`).
#[derive(Default)]
pub struct Welder {
    points: Vec<DVec3>,
    index: HashMap<[u64; 3], u32>,
    faces: Vec<Vec<u32>>,
}

impl Welder {
    /// The index of `p`, added when new.
    pub fn point(&mut self, p: DVec3) -> u32 {
        // -0 and 0 are one point.
        let key = (p + DVec3::ZERO).to_array().map(f64::to_bits);
        *self.index.entry(key).or_insert_with(|| {
            self.points.push(p);
            self.points.len() as u32 - 1
        })
    }

    /// Adds a polygon (repeated points dropped; under three points: nothing).
    pub fn face(&mut self, pts: &[DVec3]) {
        let mut f: Vec<u32> = pts.iter().map(|&p| self.point(p)).collect();
        f.dedup();
        while f.len() > 1 && f.first() == f.last() {
            f.pop();
        }
        if f.len() >= 3 {
            self.faces.push(f);
        }
    }

    /// The mesh.
    pub fn mesh(self) -> Mesh {
        Mesh {
            points: self.points,
            faces: self.faces,
        }
    }
}

/// Every face of `mesh` as triangles of its point indices, each with the index of its face:
/// ear clipping in the face's plane, so concave faces stay inside their outline (as OpenSCAD's
/// tessellator keeps them), and a fan where ear clipping cannot split a face. Each triangle
/// keeps its face's winding (its normal along the face's Newell normal). Faces with fewer
/// than three points or with indices out of range are skipped.
pub fn triangulate(mesh: &Mesh) -> Vec<(usize, [u32; 3])> {
    let pts = &mesh.points;
    let mut out = Vec::new();
    let mut ear = earcut::Earcut::new();
    let mut flat: Vec<[f64; 2]> = Vec::new();
    let mut idx: Vec<u32> = Vec::new();
    for (fi, f) in mesh.faces.iter().enumerate() {
        if f.len() < 3 || f.iter().any(|&i| (i as usize) >= pts.len()) {
            continue;
        }
        let n = facets::newell(pts, f);
        idx.clear();
        if f.len() > 3 && n.length() > 0.0 {
            // Drop the axis the face is most nearly perpendicular to.
            let a = n.abs();
            let (u, v) = if a.x >= a.y && a.x >= a.z {
                (1, 2)
            } else if a.y >= a.z {
                (2, 0)
            } else {
                (0, 1)
            };
            flat.clear();
            flat.extend(f.iter().map(|&i| {
                let p = pts[i as usize].to_array();
                [p[u], p[v]]
            }));
            ear.earcut(flat.iter().copied(), &[] as &[u32], &mut idx);
        }
        if idx.is_empty() {
            // A triangle, or a face earcut cannot split: a fan.
            for k in 1..f.len() as u32 - 1 {
                idx.extend([0, k, k + 1]);
            }
        }
        for t in idx.chunks_exact(3) {
            let [a, b, c] = [t[0], t[1], t[2]].map(|k| f[k as usize]);
            let [pa, pb, pc] = [a, b, c].map(|k| pts[k as usize]);
            // Keep the face's winding (earcut's own order is not the face's).
            let tri = if (pb - pa).cross(pc - pa).dot(n) < 0.0 {
                [a, c, b]
            } else {
                [a, b, c]
            };
            out.push((fi, tri));
        }
    }
    out
}
