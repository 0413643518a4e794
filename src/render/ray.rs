//! Rays and ray–surface hits.
//!
//! A [`Ray`] is `origin + t * dir` for real `t`; `dir` need not be unit length, and `t` is
//! always measured in units of `dir` in world space (leaf intersection maps the ray into a
//! local frame without renormalising, so `t` is the same in every frame).

use glam::DVec3;

/// A ray (or, with `t` unbounded, a line) in world space.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ray {
    /// Where `t = 0` is.
    pub origin: DVec3,
    /// The direction; any non-zero finite length.
    pub dir: DVec3,
}

impl Ray {
    /// A ray from `origin` along `dir`.
    pub fn new(origin: DVec3, dir: DVec3) -> Ray {
        Ray { origin, dir }
    }

    /// The point at parameter `t`.
    pub fn at(&self, t: f64) -> DVec3 {
        self.origin + self.dir * t
    }

    /// Whether the ray can be traced at all: finite origin and a finite, non-zero direction.
    /// Tracing an invalid ray finds nothing.
    pub fn is_valid(&self) -> bool {
        self.origin.is_finite() && self.dir.is_finite() && self.dir != DVec3::ZERO
    }
}

/// Where a ray crosses a surface.
///
/// Face ids per primitive (exact shapes):
/// - sphere: always `0`;
/// - frustum (cylinder, cone): `0` the side, `1` the bottom cap (z = 0), `2` the top cap (z = 1);
/// - cube: `0..6` for the faces at −x, +x, −y, +y, −z, +z of the local unit cube;
/// - polyhedron: the index of the face in the leaf's mesh (after lowering dropped bad faces).
///
/// Faceted shapes (`Facets::Smooth` off, see [`super::Facets`]) report the face index of the
/// polygon OpenSCAD would build: sphere `0` the top cap, `1 + ring * fragments + j` the band
/// quads, the last one the bottom cap; frustum `0..fragments` the side facets, then the bottom
/// cap, then the top cap (a cap of radius 0 does not exist and has no id).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hit {
    /// Ray parameter of the crossing.
    pub t: f64,
    /// The leaf (primitive) index in [`super::Prepared`].
    pub prim: u32,
    /// Which face of the primitive (see above).
    pub face: u32,
    /// Unit world-space normal, pointing out of the solid this surface bounds (a subtracted
    /// solid's surface is flipped: it bounds the difference from the other side).
    pub normal: DVec3,
    /// The surface bounds the solid from the side its primitive does not: it was contributed by
    /// a subtracted primitive (an odd number of subtractions deep), a cut wall that OpenSCAD's
    /// preview draws in the scheme's face-back ("cutout") colour.
    pub cut: bool,
}

impl Hit {
    /// The same surface seen as bounding the other side (normal negated, [`Hit::cut`]
    /// toggled).
    pub fn flipped(self) -> Hit {
        Hit {
            normal: -self.normal,
            cut: !self.cut,
            ..self
        }
    }
}
