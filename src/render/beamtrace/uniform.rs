//! §2.1, the uniform test (Fig. 2): a region is uniform when its candidate list is empty, or
//! when its four corner rays see the same first surface (leaf, face, side), cross the bare
//! candidates in the same order through the same faces, every candidate crossed by all four
//! (so that a candidate in the beam that no corner ray meets, a small object, splits the
//! region), and, for a surface the key light falls on, the light beam from the patch is
//! uniform too (§2.2). Beyond the paper (issue 19), when the first surface is opaque the
//! crossings behind it do not count ([`super::crossings::front_same`]): every candidate must
//! then be crossed in front of it by all four, the same way, or be hidden by occlusion.

use crate::render::beam::Beam;
use crate::render::camera::Projection;
use crate::render::stats::MAX_LEVELS;

use super::crossings::{Crossing, Front};
use super::light::inherited_light;
use super::region::{BeamTracer, Corner, Fill, Key, Rect, SplitReason, TileCtx, Verdict};
use super::scratch::BeamScratch;

impl BeamTracer<'_, '_> {
    /// Counts region `r` (at `level`, with `candidates` in its list); `false` when the list is
    /// empty: nothing can meet the beam, so the region is filled with the background without a
    /// ray.
    pub(super) fn open_region(
        &self,
        ctx: &mut TileCtx,
        s: &mut BeamScratch,
        r: Rect,
        level: usize,
        candidates: u64,
    ) -> bool {
        let bstats = &mut ctx.stats.beam;
        bstats.regions_per_depth[level.min(MAX_LEVELS - 1)] += 1;
        bstats.candidates += candidates;
        if candidates == 0 {
            bstats.uniform += 1;
            self.fill(ctx, s, r, None, Fill::Empty);
            return false;
        }
        true
    }

    /// Where the four corner rays meet the opaque surface they all see, when they do: the
    /// limit of the crossings that can matter ([`Front`]).
    pub(super) fn front(&self, c: &[Corner; 4]) -> Option<Front> {
        let k = c[0].key?;
        if !c[0].simple {
            return None;
        }
        let hits = c.map(|x| (x.point - x.ray.origin).dot(x.ray.dir) / x.ray.dir.length_squared());
        Some(Front {
            hits,
            strict: self.tr.settings.beam_occlusion && self.occludes(k),
        })
    }

    /// Fig. 2 (a)–(c): the four first surfaces differ (different objects, faces or sides), or
    /// another face of the one they all see may show between them.
    pub(super) fn corners_differ(&self, c: &[Corner; 4]) -> bool {
        c.iter()
            .any(|x| x.key != c[0].key || x.simple != c[0].simple)
            || self.cap_may_show(c)
    }

    /// The four corners see a frustum's side or a revolution's swept surface, and another face
    /// may show between them
    /// ([`Prepared::cap_may_show`]): Fig. 2's "same face" at the corners does not hold inside.
    ///
    /// [`Prepared::cap_may_show`]: crate::render::scene::Prepared::cap_may_show
    pub(super) fn cap_may_show(&self, c: &[Corner; 4]) -> bool {
        let Some(k) = c[0].key else {
            return false;
        };
        let cam = self.tr.camera;
        let eye = (cam.projection() == Projection::Perspective).then(|| cam.eye());
        self.tr
            .scene
            .cap_may_show(k.prim, k.face, k.cut, &c.map(|x| x.ray), eye)
    }

    /// The uniform test (Fig. 2), occlusion and the light test.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn test(
        &self,
        ctx: &mut TileCtx,
        s: &mut BeamScratch,
        beam: &Beam,
        c: &[Corner; 4],
        list: (usize, usize),
        light: Option<(usize, usize)>,
        caches: &[(Key, (usize, usize))],
        geo_ok: bool,
    ) -> Verdict {
        let split = |reason, list| Verdict::Split {
            reason,
            list,
            kids: list,
            light: None,
        };
        if self.corners_differ(c) {
            return split(SplitReason::Edge, list);
        }
        let given = list;
        let mut list = list;
        // Occlusion: the candidates behind the opaque flat face all four corners see. Only
        // for this region's verdict: when it is split the face may not cover it (a hole in
        // it shows what lies behind its plane), so the children start from the whole list.
        if !geo_ok
            && self.tr.settings.beam_occlusion
            && c[0].simple
            && let Some(k) = c[0].key
            && self.occludes(k)
        {
            list = self.occlude(ctx, &mut s.lists, beam, c, list, k.prim);
        }
        // Fig. 2 (d)–(f): along each corner ray, the bare candidates' crossings.
        let (t0, t1) = (self.tr.t_near, self.tr.t_far);
        let rays = c.map(|x| x.ray);
        if !geo_ok {
            // The visible leaf's far side (behind the opaque surface all four corners see) is not
            // compared face by face: a cube's back edges or a cylinder's exit through cap or side
            // are no edges of the image.
            let far_side = match c[0].key {
                Some(k) if c[0].simple && self.tr.scene.leaf_is_convex(k.prim) => s.lists
                    [list.0..list.1]
                    .iter()
                    .position(|&p| p == k.prim)
                    .map(|i| (i as u32, !k.cut)),
                _ => None,
            };
            let split = |reason| Verdict::Split {
                reason,
                list,
                kids: given,
                light: None,
            };
            match self.compare(
                &mut s.cross,
                &rays,
                &s.lists[list.0..list.1],
                t0,
                t1,
                false,
                far_side,
                self.front(c),
            ) {
                Crossing::Same => {}
                Crossing::Differ => return split(SplitReason::Edge),
                Crossing::Unmet => return split(SplitReason::SmallObject),
            }
        }
        self.light_verdict(ctx, s, c, list, light, caches, None)
    }

    /// The rest of the uniform test once the corners and crossings agree (§2.2): the light beam
    /// from the patch the four corners see.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn light_verdict(
        &self,
        ctx: &mut TileCtx,
        s: &mut BeamScratch,
        c: &[Corner; 4],
        list: (usize, usize),
        light: Option<(usize, usize)>,
        caches: &[(Key, (usize, usize))],
        pixel: Option<(u32, u32)>,
    ) -> Verdict {
        let Some(key) = c[0].key else {
            return Verdict::Uniform(Fill::Surface {
                key: None,
                lit: None,
            });
        };
        if !c[0].simple || !c.iter().any(|x| x.facing) {
            return Verdict::Uniform(Fill::Surface {
                key: Some(key),
                lit: None,
            });
        }
        // The light list to start from: the parent's (split for a shadow), or the latest one
        // made for this face over a larger region.
        let inherited = light.or_else(|| match pixel {
            Some(origin) => self.pixel_light(ctx, s, origin, key, caches),
            None => inherited_light(caches, key).map(|(_, r)| r),
        });
        match self.light_test(ctx, s, c, key, inherited) {
            Ok(lit) => Verdict::Uniform(Fill::Surface {
                key: Some(key),
                lit: Some(lit),
            }),
            Err(ll) => Verdict::Split {
                reason: SplitReason::Shadow,
                list,
                kids: list,
                light: Some(ll),
            },
        }
    }
}
