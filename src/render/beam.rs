//! Beams: the region of space the rays through an image region sweep ([`Frustum`], the paper's
//! vision pyramids, §2), and the conservative test of whether a primitive can meet one
//! (§2.1, §2.3): a primitive is dropped only when one of the beam's planes separates it from
//! the beam. The test runs in the primitive's canonical local frame, where an affine map has
//! taken the planes to planes: there the unit sphere, the unit frustum and the unit cube have
//! closed-form extremes along any direction.

use glam::{DAffine3, DVec3};
use smallvec::SmallVec;

use crate::csg::{Aabb, Primitive};

/// A region of space bounded by planes `n · x <= d`: the rays through an image region (a
/// vision pyramid, or a parallel beam for an orthogonal view).
#[derive(Clone, Debug, Default)]
pub struct Frustum {
    /// The bounding planes, outward normal and offset: four sides, and for a pyramid the
    /// plane through its apex (rays go forward from it).
    pub planes: SmallVec<[(DVec3, f64); 5]>,
}

impl Frustum {
    /// The region between rays from one point `origin` along `corners` (given in order around
    /// the region; a perspective tile).
    pub fn from_point(origin: DVec3, corners: [DVec3; 4]) -> Frustum {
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
        Frustum { planes }
    }

    /// The region swept by parallel rays along `dir` from the quadrilateral `origins` (given
    /// in order around it; an orthogonal tile).
    pub fn from_parallel(origins: [DVec3; 4], dir: DVec3) -> Frustum {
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
        Frustum { planes }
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

impl Frustum {
    /// The planes in a leaf's local frame, given its local → world map: `n · (A y + b) <= d`
    /// is `(Aᵀ n) · y <= d − n · b`.
    pub fn to_local(&self, transform: &DAffine3) -> Frustum {
        let at = transform.matrix3.transpose();
        Frustum {
            planes: self
                .planes
                .iter()
                .map(|&(n, d)| (at * n, d - n.dot(transform.translation)))
                .collect(),
        }
    }

    /// Whether one plane separates the primitive's exact canonical shape (in the frame these
    /// planes are in) from the beam: conservative, `false` may still miss. OpenSCAD's faceted
    /// spheres and frusta lie inside the exact ones, so the test holds for them too; polyhedra
    /// are left to their world box (always `false` here).
    pub fn misses_primitive(&self, p: &Primitive) -> bool {
        self.planes.iter().any(|&(n, d)| {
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
                Primitive::Polyhedron(_) => return false,
            };
            // A relative margin: rounding never drops a shape a ray grazes.
            low - d > 1e-9 * (d.abs() + n.length())
        })
    }
}
