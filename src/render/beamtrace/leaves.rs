//! What the beam tracer knows of each leaf in the image, found once per leaf and worker (the
//! render's camera and the leaf alone decide it): whether it looks smaller than a pixel, a
//! lower bound on its thinnest width, the separating axis that last culled it; and where a
//! ray is aimed at a candidate no corner ray met, and how much of a region it covers.

use glam::DVec3;

use crate::csg::Primitive;
use crate::render::beam::Beam;

use super::cull::Hull2;
use super::region::BeamTracer;

/// Per-leaf caches, per worker (see [`BeamTracer::view_width`], [`BeamTracer::is_small_cached`],
/// [`BeamTracer::size_hints`]).
#[derive(Default)]
pub(super) struct LeafCaches {
    /// Per leaf: 0 not yet known, 1 smaller than a pixel, 2 not (the render's camera).
    pub(super) small: Vec<u8>,
    /// Per leaf: a lower bound on its thinnest width in the image (pixels; 0 for a leaf that
    /// is not convex, [`BeamTracer::shape_width`]), NaN until needed.
    pub(super) shape_widths: Vec<f64>,
    /// Per leaf: [`BeamTracer::light_width`], NaN until needed.
    pub(super) light_widths: Vec<f64>,
    /// Per leaf: the axis (in its own frame) that last separated it from a beam, tried first
    /// on the next one (sibling regions' beams are alike). A hint only: a stale one costs a
    /// test, never a wrong answer.
    pub(super) axis_hints: Vec<Option<DVec3>>,
}

impl BeamTracer<'_, '_> {
    /// Makes room for a separating-axis hint per leaf (`axis_hints`).
    pub(super) fn size_hints(&self, lc: &mut LeafCaches) {
        let n = self.tr.scene.leaf_count();
        if lc.axis_hints.len() != n {
            lc.axis_hints.clear();
            lc.axis_hints.resize(n, None);
        }
    }

    /// A lower bound on leaf `p`'s thinnest width in the image, in pixels (its least width
    /// times the fewest pixels per unit at any corner of its box); 0 unless it is solid and
    /// convex. Once per leaf and worker.
    pub(super) fn view_width(&self, lc: &mut LeafCaches, p: u32) -> f64 {
        if self.tr.scene.leaf_is_solid(p) {
            self.shape_width(lc, p)
        } else {
            0.0
        }
    }

    /// A lower bound on leaf `p`'s own thinnest width in the image, in pixels, whatever the
    /// CSG does with it (a subtracted leaf too); 0 unless it is convex. Once per leaf and
    /// worker.
    pub(super) fn shape_width(&self, lc: &mut LeafCaches, p: u32) -> f64 {
        let scene = self.tr.scene;
        per_leaf(&mut lc.shape_widths, scene.leaf_count(), p, || {
            if !scene.leaf_is_convex(p) {
                return 0.0;
            }
            let ppu = scene.leaf_hull_box(p).map_or(0.0, |v| {
                v.iter()
                    .map(|&q| self.pixels_per_unit(q))
                    .fold(f64::INFINITY, f64::min)
            });
            let w = scene.leaf_min_width(p) * ppu;
            let w = if w.is_finite() { w } else { 0.0 };
            // Seen from here a thin plate may be wide: the image of a box inside the leaf.
            w.max(self.inscribed_image_width(p))
        })
    }

    /// The least width in the image (pixels) of a parallelepiped inside leaf `p` (a cube is
    /// its own; a cube inside a sphere; a square prism inside a cylinder or cone, over the
    /// whole height or either half): the image of a convex solid holds the image of any
    /// solid inside it, so it is at least that wide in every direction. 0 when a corner is
    /// behind a perspective eye, or for other primitives.
    fn inscribed_image_width(&self, p: u32) -> f64 {
        let cam = self.tr.camera;
        let perspective = cam.projection() == crate::render::camera::Projection::Perspective;
        let size = self.tr.size;
        self.inscribed_width(p, |w| {
            (!perspective || -cam.to_eye(w).z > 1e-9 * size).then(|| cam.project(w))
        })
    }

    /// A lower bound on leaf `p`'s width seen from the key light (world units, across the
    /// light): its least width, or the width of a box inside it projected along the light.
    /// Once per leaf and worker.
    pub(super) fn light_width(&self, lc: &mut LeafCaches, p: u32) -> f64 {
        let scene = self.tr.scene;
        per_leaf(&mut lc.light_widths, scene.leaf_count(), p, || {
            let (u, v) = self.tr.light.any_orthonormal_pair();
            scene
                .leaf_min_width(p)
                .max(self.inscribed_width(p, |q| Some((u.dot(q), v.dot(q)))))
        })
    }

    /// The least width of a parallelepiped inside leaf `p` (see
    /// [`BeamTracer::inscribed_image_width`]) under the map `project` of world points to a
    /// plane; 0 when `project` fails for a corner, or for other primitives.
    fn inscribed_width(&self, p: u32, project: impl Fn(DVec3) -> Option<(f64, f64)>) -> f64 {
        let scene = self.tr.scene;
        let Some(leaf) = scene.leaf(p) else {
            return 0.0;
        };
        let m = &leaf.transform;
        // Inner boxes in the leaf's canonical frame, as (low, high) corners.
        let mut boxes: smallvec::SmallVec<[(DVec3, DVec3); 3]> = smallvec::SmallVec::new();
        match &leaf.primitive {
            Primitive::Cube => boxes.push((DVec3::ZERO, DVec3::ONE)),
            Primitive::Sphere { .. } => {
                let r = scene.leaf_inball(p) / 3f64.sqrt();
                boxes.push((DVec3::splat(-r), DVec3::splat(r)));
            }
            Primitive::Frustum {
                r_bottom, r_top, ..
            } => {
                let k = scene.leaf_inball(p) / std::f64::consts::SQRT_2;
                let (rb, rt) = (r_bottom * k, r_top * k);
                let rm = 0.5 * (rb + rt);
                let halves = [
                    (0.0, 1.0, rb.min(rt)),
                    (0.0, 0.5, rb.min(rm)),
                    (0.5, 1.0, rm.min(rt)),
                ];
                for (z0, z1, r) in halves {
                    if r > 0.0 {
                        boxes.push((DVec3::new(-r, -r, z0), DVec3::new(r, r, z1)));
                    }
                }
            }
            _ => return 0.0,
        }
        let mut best = 0.0f64;
        for (lo, hi) in boxes {
            let mut pts = [(0.0, 0.0); 8];
            let mut ok = true;
            for (i, q) in pts.iter_mut().enumerate() {
                let v = DVec3::new(
                    if i & 1 == 0 { lo.x } else { hi.x },
                    if i & 2 == 0 { lo.y } else { hi.y },
                    if i & 4 == 0 { lo.z } else { hi.z },
                );
                match project(m.transform_point3(v)) {
                    Some(x) => *q = x,
                    None => ok = false,
                }
            }
            if ok && let Some(h) = Hull2::of(&pts) {
                let w = h.least_width();
                if w.is_finite() {
                    best = best.max(w);
                }
            }
        }
        best
    }

    /// [`BeamTracer::is_small`], found once per leaf and worker (it depends on the camera and
    /// the leaf alone).
    pub(super) fn is_small_cached(&self, lc: &mut LeafCaches, prim: u32) -> bool {
        let cache = &mut lc.small;
        let n = self.tr.scene.leaf_count();
        if cache.len() != n {
            cache.clear();
            cache.resize(n, 0);
        }
        match cache.get(prim as usize) {
            Some(1) => true,
            Some(2) => false,
            Some(_) => {
                let small = self.is_small(prim);
                lc.small[prim as usize] = if small { 1 } else { 2 };
                small
            }
            None => self.is_small(prim),
        }
    }

    /// Whether leaf `prim` looks smaller than a pixel (its box's half diagonal, at its centre).
    fn is_small(&self, prim: u32) -> bool {
        let Some(l) = self.tr.scene.leaf(prim) else {
            return false;
        };
        let b = l.bounds;
        let r = 0.5 * (b.max - b.min).length();
        r.is_finite() && r * self.pixels_per_unit((b.min + b.max) * 0.5) < 0.5
    }

    /// Pixels per world unit across the view at `p`.
    pub(super) fn pixels_per_unit(&self, p: DVec3) -> f64 {
        let cam = self.tr.camera;
        let right = cam
            .inverse_modelview()
            .transform_vector3(DVec3::X)
            .normalize_or_zero();
        let (ax, ay) = cam.project(p);
        let (bx, by) = cam.project(p + right);
        let k = ((bx - ax).powi(2) + (by - ay).powi(2)).sqrt();
        if k.is_finite() { k } else { 0.0 }
    }

    /// A point of candidate `p` inside (or near) `beam`, its cross radius and its length in
    /// the beam (0 for a round or compact one), in world units: what a ray is aimed at and how
    /// much it covers.
    pub(super) fn core(&self, p: u32, beam: &Beam) -> Option<(DVec3, f64, f64)> {
        let leaf = self.tr.scene.leaf(p)?;
        let shape = self.tr.scene.leaf_shape(p)?;
        let m = &leaf.transform;
        let cols = [m.matrix3.x_axis, m.matrix3.y_axis, m.matrix3.z_axis].map(|c| c.length());
        let local = beam.to_local_with(m, &shape.inverse);
        match &leaf.primitive {
            Primitive::Sphere { .. } => {
                let r = (cols[0] * cols[1] * cols[2]).cbrt();
                Some((m.transform_point3(DVec3::ZERO), r, 0.0))
            }
            Primitive::Frustum {
                r_bottom, r_top, ..
            } => {
                let (s0, s1) = clip_segment(&local, DVec3::ZERO, DVec3::Z).unwrap_or((0.0, 1.0));
                let mid = DVec3::Z * (0.5 * (s0 + s1));
                let r = r_bottom.max(*r_top) * (cols[0] * cols[1]).sqrt();
                Some((m.transform_point3(mid), r, (s1 - s0) * cols[2]))
            }
            Primitive::Cube => {
                // Along its longest side, through its middle.
                let k = (0..3)
                    .max_by(|&i, &j| cols[i].total_cmp(&cols[j]))
                    .unwrap_or(0);
                let mut a = DVec3::splat(0.5);
                a[k] = 0.0;
                let mut b = a;
                b[k] = 1.0;
                let (s0, s1) = clip_segment(&local, a, b).unwrap_or((0.0, 1.0));
                let mid = a + (b - a) * (0.5 * (s0 + s1));
                let mut rest: Vec<f64> = (0..3).filter(|&i| i != k).map(|i| cols[i]).collect();
                rest.sort_by(f64::total_cmp);
                Some((m.transform_point3(mid), 0.5 * rest[1], (s1 - s0) * cols[k]))
            }
            Primitive::Polyhedron(_) | Primitive::Extrusion(_) | Primitive::Revolution(_) => {
                let b = leaf.bounds;
                let e = b.max - b.min;
                let mut ext = [e.x, e.y, e.z];
                ext.sort_by(f64::total_cmp);
                Some(((b.min + b.max) * 0.5, 0.5 * ext[1], 0.0))
            }
        }
    }
}

/// Leaf `p`'s entry of a per-leaf cache of `n` leaves (NaN until known), worked out by
/// `compute` when first needed; 0 for a leaf out of range.
fn per_leaf(cache: &mut Vec<f64>, n: usize, p: u32, compute: impl FnOnce() -> f64) -> f64 {
    if cache.len() != n {
        cache.clear();
        cache.resize(n, f64::NAN);
    }
    match cache.get_mut(p as usize) {
        Some(w) if w.is_nan() => {
            *w = compute();
            *w
        }
        Some(w) => *w,
        None => 0.0,
    }
}

/// The part `[s0, s1]` of the segment from `a` to `b` inside the beam's planes, if any.
fn clip_segment(f: &Beam, a: DVec3, b: DVec3) -> Option<(f64, f64)> {
    let (mut s0, mut s1) = (0.0f64, 1.0f64);
    let ab = b - a;
    for &(n, d) in &f.planes {
        let (fa, fd) = (n.dot(a) - d, n.dot(ab));
        if fd.abs() < 1e-300 {
            if fa > 0.0 {
                return None;
            }
            continue;
        }
        let s = -fa / fd;
        if fd > 0.0 {
            s1 = s1.min(s);
        } else {
            s0 = s0.max(s);
        }
        if s0 > s1 {
            return None;
        }
    }
    Some((s0, s1))
}
