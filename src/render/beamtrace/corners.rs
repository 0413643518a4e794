//! Corner rays (§2.4): rays through pixel and sub-pixel corners, traced once per tile on the
//! `1/D` lattice and shared by neighbouring regions. Inside a uniform region a corner ray
//! intersects the region's convex leaf alone, and takes the light's verdict in place of a
//! shadow ray; below the pixel it is traced through the nodes of the pixel's candidates and
//! its shadow ray through those of the pixel's light list.

use glam::DVec3;

use crate::render::ray::{Hit, Ray};

use super::region::{BeamTracer, Corner, Fill, Key, PixelLight, Rect, TileCtx, key_of};
use super::scratch::BeamScratch;

impl BeamTracer<'_, '_> {
    /// The four corners of region `r`, traced once per tile. An array literal returned as it
    /// is: each corner is written in place (`map`, or an `Option` around the array, copied
    /// every corner several times through temporaries, a tenth of the render).
    pub(super) fn corners_of(
        &self,
        ctx: &mut TileCtx,
        s: &mut BeamScratch,
        r: Rect,
        pixel: Option<PixelLight<'_>>,
    ) -> [Corner; 4] {
        [
            self.corner(ctx, s, r.a0, r.b0, None, pixel),
            self.corner(ctx, s, r.a1, r.b0, None, pixel),
            self.corner(ctx, s, r.a1, r.b1, None, pixel),
            self.corner(ctx, s, r.a0, r.b1, None, pixel),
        ]
    }

    /// The corner at lattice point `(a, b)`, traced once per tile.
    pub(super) fn corner(
        &self,
        ctx: &mut TileCtx,
        s: &mut BeamScratch,
        a: u32,
        b: u32,
        fill: Option<Fill>,
        pixel: Option<PixelLight<'_>>,
    ) -> Corner {
        let id = ctx.index(a, b) as usize;
        let (stamp, at) = s.corners.slots[id];
        if stamp == s.corners.stamp {
            return s.corners.traced[at as usize];
        }
        let c = self.trace_point(ctx, s, (ctx.px(a), ctx.py(b)), fill, pixel);
        s.corners.slots[id] = (s.corners.stamp, s.corners.traced.len() as u32);
        s.corners.traced.push(c);
        c
    }

    /// What the ray through image point `(px, py)` sees, as a corner: traced under the
    /// pixel's node mask in the sub-pixel regime (else the tile's), its shadow ray through the
    /// pixel's light list for the surface it sees when `pixel` gives one; not cached.
    pub(super) fn trace_point(
        &self,
        ctx: &mut TileCtx,
        s: &mut BeamScratch,
        (px, py): (f64, f64),
        fill: Option<Fill>,
        pixel: Option<PixelLight<'_>>,
    ) -> Corner {
        let tr = self.tr;
        ctx.stats.primary_rays += 1;
        let ray = tr.camera.ray(px, py);
        // Inside a uniform region every ray sees the region's surface first: intersect that
        // convex leaf alone (the full trace only if its face does not come out).
        let known = match fill {
            Some(Fill::Surface { key: Some(k), .. }) if !tr.overlays => self.on_leaf(&ray, k),
            _ => None,
        };
        let mask = if s.pixel.masked {
            &s.pixel.mask
        } else {
            &s.sample.mask
        };
        let first = match known {
            Some(h) => Some(h),
            None => tr.scene.trace_masked(&ray, tr.t_near, tr.t_far, mask),
        };
        // The pixel's mask traces what the tile's does (its list is conservative).
        debug_assert!(
            !s.pixel.masked || known.is_some() || {
                let full = tr
                    .scene
                    .trace_masked(&ray, tr.t_near, tr.t_far, &s.sample.mask);
                match (full, first) {
                    (None, None) => true,
                    (Some(a), Some(b)) => (a.t - b.t).abs() <= 1e-9 * (1.0 + a.t.abs()),
                    _ => false,
                }
            },
            "the pixel mask changed what corner ({px}, {py}) sees"
        );
        let mut c = Corner {
            ray,
            color: tr.background,
            unlit: tr.background,
            key: None,
            simple: true,
            point: DVec3::ZERO,
            normal: DVec3::ZERO,
            facing: false,
            lit: false,
        };
        if let Some(h) = first {
            let key = key_of(&h);
            c.key = Some(key);
            c.point = ray.at(h.t);
            c.normal = if h.normal.dot(ray.dir) > 0.0 {
                -h.normal
            } else {
                h.normal
            };
            let mut hint = match fill {
                Some(Fill::Surface {
                    key: Some(k),
                    lit: Some(l),
                }) if k == key => Some(l),
                _ => None,
            };
            // Below the pixel: the shadow ray meets only what the pixel's light list for this
            // surface holds (nothing else can shadow it anywhere in the pixel).
            if hint.is_none()
                && !tr.overlays
                && let Some((caches, origin)) = pixel
            {
                hint = self.pixel_shadow(ctx, s, origin, key, caches, c.point, c.normal);
            }
            let sh = tr.surface_detail(&ray, &h, tr.model_role(&h), &mut ctx.stats, hint);
            c.facing = sh.facing;
            c.lit = sh.lit;
            if sh.opaque && !tr.overlays {
                c.color = sh.color;
                c.unlit = sh.unlit;
            } else {
                c.simple = false;
            }
        } else if tr.overlays {
            c.simple = false;
        }
        if !c.simple {
            c.color = tr.compose(&ray, first, &mut s.sample, &mut ctx.stats);
            c.unlit = c.color;
        }
        c
    }

    /// Where `ray` crosses the surface `k` of its convex leaf: the entry of a positive leaf,
    /// the exit of a subtracted one (flipped, as the CSG tree reports it); `None` if that
    /// crossing is not on face `k.face` within the camera's range.
    fn on_leaf(&self, ray: &Ray, k: Key) -> Option<Hit> {
        let scene = self.tr.scene;
        if !scene.leaf_is_convex(k.prim) {
            return None;
        }
        let spans = scene.leaf_shape(k.prim)?.spans(ray);
        let sp = spans.first()?;
        let h = if k.cut { sp.exit.flipped() } else { sp.enter };
        (spans.len() == 1
            && h.face == k.face
            && h.cut == k.cut
            && h.t >= self.tr.t_near
            && h.t <= self.tr.t_far)
            .then_some(h)
    }
}
