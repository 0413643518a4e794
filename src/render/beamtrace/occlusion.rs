//! Occlusion (beyond the paper): when all four corners of a region see the same opaque
//! surface that can hide things (a flat face, or the outside of a convex leaf), a candidate
//! lying wholly behind it within the region's beam is dropped from the region's list.

use glam::DVec3;

use crate::render::beam::Beam;
use crate::render::scene::Prepared;

use super::cull::sublist;
use super::region::{BeamTracer, Corner, Key, TileCtx};

impl BeamTracer<'_, '_> {
    /// Drops from `list` the candidates (other than `keep`) wholly behind the plane of the
    /// face the four corners see, within `beam`.
    pub(super) fn occlude(
        &self,
        ctx: &mut TileCtx,
        lists: &mut Vec<u32>,
        beam: &Beam,
        c: &[Corner; 4],
        list: (usize, usize),
        keep: u32,
    ) -> (usize, usize) {
        let Some(hulls) = self.occlusion_hulls(beam, c, keep) else {
            return list;
        };
        let scene = self.tr.scene;
        let kept = sublist(
            lists,
            list,
            |p| p == keep || !hulls.hides(scene, p),
            |_, _| {},
        );
        ctx.stats.beam.occluded += ((list.1 - list.0) - (kept.1 - kept.0)) as u64;
        kept
    }

    /// Whether the surface `k` can hide candidates (see [`BeamTracer::occluder`]).
    pub(super) fn occludes(&self, k: Key) -> bool {
        let scene = self.tr.scene;
        scene.face_is_planar(k.prim, k.face) || (!k.cut && scene.leaf_is_convex(k.prim))
    }

    /// The plane in front of which the opaque surface all four corners see (of leaf `prim`)
    /// hides the region's beam: `(n, d, far, flat)`, "in front" being `n · x >= d`, `far` the
    /// corner rays where they reach the plane, and `flat` whether the surface is on the plane.
    /// - A flat face: its own plane, through the corners' hits.
    /// - The outside of a convex leaf: the plane across the view at the deepest of the four
    ///   hits. Every ray of the region meets the leaf (its view from the eye is convex), and
    ///   the depth of its near side is largest at a corner (under the perspective map, which
    ///   keeps convexity, the near side's inverse depth is a concave function over the
    ///   image), so what lies wholly beyond that plane is behind the leaf's near side.
    fn occluder(&self, c: &[Corner; 4], prim: u32) -> Option<(DVec3, f64, [DVec3; 4], bool)> {
        let k = c[0].key?;
        let scene = self.tr.scene;
        if scene.face_is_planar(k.prim, k.face) {
            let n = c[0].normal;
            if !(n.length_squared() > 0.0) {
                return None;
            }
            let d = c
                .iter()
                .map(|x| n.dot(x.point))
                .fold(f64::INFINITY, f64::min);
            return Some((n, d, c.map(|x| x.point), true));
        }
        if k.cut || k.prim != prim || !scene.leaf_is_convex(prim) {
            return None;
        }
        let cam = self.tr.camera;
        let depth = |p: DVec3| -cam.to_eye(p).z;
        let z0 = depth(DVec3::ZERO);
        let g = DVec3::new(
            depth(DVec3::X) - z0,
            depth(DVec3::Y) - z0,
            depth(DVec3::Z) - z0,
        );
        let len = g.length();
        if !(len > 0.0 && len.is_finite()) {
            return None;
        }
        let zmax = c
            .iter()
            .map(|x| depth(x.point))
            .fold(f64::NEG_INFINITY, f64::max);
        let mut far = [DVec3::ZERO; 4];
        for (i, x) in c.iter().enumerate() {
            let (a, b) = (depth(x.ray.origin), depth(x.ray.origin + x.ray.dir));
            if !((b - a) > 0.0) {
                return None;
            }
            far[i] = x.ray.at((zmax - a) / (b - a));
        }
        // depth(x) = g·x + z0 <= zmax, as n·x >= d with n = −g/|g|.
        Some((-g / len, (z0 - zmax) / len, far, false))
    }

    /// The part of `beam` in front of what the four corners see (see
    /// [`BeamTracer::occluder`]), if it can hide anything.
    pub(super) fn occlusion_hulls(
        &self,
        beam: &Beam,
        c: &[Corner; 4],
        keep: u32,
    ) -> Option<OcclusionHulls> {
        let (n, d, far, flat) = self.occluder(c, keep)?;
        let near = c.map(|x| x.ray.at(self.tr.t_near));
        Some(OcclusionHulls::new(
            beam,
            (near, far),
            n,
            d,
            1e-7 * self.tr.size,
            flat,
        ))
    }
}

/// The part of a region's beam in front of the opaque flat face all four corners see (the
/// hull of the corner rays from the near clip to their hits, cut by the face's plane), for
/// occlusion.
pub(super) struct OcclusionHulls {
    /// What lies in front of the plane by more than the margin. A leaf of the model's solid
    /// (only unions above it) that misses it is hidden: touching the plane from behind (a
    /// union's member tangent to it) it cannot show.
    strict: Beam,
    /// What reaches the plane within the margin. A leaf under a difference or an
    /// intersection is hidden only when it misses this one: a subtracted leaf touching the
    /// plane from behind carves the face away (adjacent holes of a Menger sponge).
    touching: Beam,
    /// For a flat face: the region's quad on the face (the beam's section by its plane),
    /// thickened by the margin both ways. A leaf under a difference or an intersection whose
    /// clip box (where it can change the model) misses `strict` lies behind the plane or on
    /// it; missing this slab too, it reaches the face nowhere in the region, so it carves
    /// nothing there (a drilled hole's cylinder or a sponge's bar beside the region, whose
    /// clip box ends at the face).
    slab: Option<Beam>,
}

impl OcclusionHulls {
    pub(super) fn new(
        beam: &Beam,
        (near, far): ([DVec3; 4], [DVec3; 4]),
        n: DVec3,
        d: f64,
        margin: f64,
        flat: bool,
    ) -> OcclusionHulls {
        OcclusionHulls {
            strict: beam.front_part(near, far, (-n, -(d + margin))),
            // Its far points pushed behind the plane too (the hull holds the margin's slab).
            touching: beam.front_part(
                near,
                far.map(|p| p - n * (2.0 * margin)),
                (-n, -(d - margin)),
            ),
            slab: flat.then(|| {
                beam.front_part(
                    far.map(|p| p + n * (2.0 * margin)),
                    far.map(|p| p - n * (2.0 * margin)),
                    (-n, -(d - margin)),
                )
                .capped((n, d + margin))
            }),
        }
    }

    /// Whether leaf `p` lies wholly behind the face.
    pub(super) fn hides(&self, scene: &Prepared, p: u32) -> bool {
        if scene.leaf_is_solid(p) {
            scene.leaf_misses(p, &self.strict)
        } else {
            scene.leaf_misses(p, &self.touching)
                || self.slab.as_ref().is_some_and(|slab| {
                    scene.leaf_clip_misses(p, &self.strict) && scene.leaf_misses(p, slab)
                })
        }
    }
}
