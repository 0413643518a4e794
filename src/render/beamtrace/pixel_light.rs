//! §2.2 below the pixel: the light lists of the sub-pixel regime's pixel, one per surface it
//! shows (made once per pixel from the inherited list, over everything of the leaf the pixel
//! can show), the shadow rays of its corner rays traced through those lists' nodes alone, and
//! the finest regions whose casters are all too wide to slip a shadow between the corners.

use glam::DVec3;

use crate::render::beam::{Beam, BeamKind};
use crate::render::ray::Ray;
use crate::render::settings::Look;

use super::light::inherited_light;
use super::region::{BeamTracer, Corner, Key, TileCtx};
use super::scratch::BeamScratch;

/// Below the pixel, a corner's shadow ray is traced through the nodes of its surface's light
/// list when the list has at most this many leaves (else through the whole model).
const PIXEL_SHADOW_LIST_MAX: usize = 64;

impl BeamTracer<'_, '_> {
    /// The light list a patch on `key`'s surface inside the sub-pixel regime's pixel starts
    /// from, pushed on the stack: one made for that face over the pixel or a larger region,
    /// or else one made once per pixel and surface for every patch of it the pixel can show
    /// (the leaf's box clipped by the pixel's beam, [`BeamTracer::pixel_key_beam`]), from the
    /// inherited one.
    pub(super) fn pixel_light(
        &self,
        ctx: &mut TileCtx,
        s: &mut BeamScratch,
        origin: (u32, u32),
        key: Key,
        caches: &[(Key, (usize, usize))],
    ) -> Option<(usize, usize)> {
        match self.pixel_light_source(ctx, s, origin, key, caches)? {
            LightSource::Stack(r) => Some(r),
            LightSource::Pixel(a, b) => {
                let bs = &mut *s;
                let start = bs.lists.len();
                let (lists, pix_ll) = (&mut bs.lists, &bs.light.ll);
                lists.extend_from_slice(&pix_ll[a..b]);
                Some((start, bs.lists.len()))
            }
        }
    }

    /// Where [`BeamTracer::pixel_light`]'s list is: an inherited one on the stack (made for
    /// this face over the pixel or a larger region, or an empty one), or the pixel's own for
    /// this surface in `pix_ll`, made from the inherited one when first needed.
    fn pixel_light_source(
        &self,
        ctx: &mut TileCtx,
        s: &mut BeamScratch,
        origin: (u32, u32),
        key: Key,
        caches: &[(Key, (usize, usize))],
    ) -> Option<LightSource> {
        let base = inherited_light(caches, key);
        if let Some((k, r)) = base
            && (k == key || r.0 == r.1)
        {
            return Some(LightSource::Stack(r));
        }
        self.pixel_light_cached(ctx, s, origin, key, base.map(|(_, r)| r))
            .map(|(a, b)| LightSource::Pixel(a, b))
    }

    /// Whether the light reaches `point` (with `normal` towards the viewer) on surface `key`
    /// below the pixel: lit without a ray when the pixel's light list for the surface is
    /// empty, else by a shadow ray traced through the nodes that hold that list alone (what
    /// can shadow the surface anywhere in the pixel). `None` (the shading decides, with a ray
    /// through the whole model) when shadows are not drawn, the light is behind the surface,
    /// or the list is long.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn pixel_shadow(
        &self,
        ctx: &mut TileCtx,
        s: &mut BeamScratch,
        origin: (u32, u32),
        key: Key,
        caches: &[(Key, (usize, usize))],
        point: DVec3,
        normal: DVec3,
    ) -> Option<bool> {
        let tr = self.tr;
        let drawn = tr.settings.shadows && tr.settings.look == Look::Shaded;
        // The light on this side (NaN-safe: a normal that is not finite says no).
        if !(drawn && normal.dot(tr.light) > 0.0) {
            return None;
        }
        let list = self.pixel_light_source(ctx, s, origin, key, caches)?;
        let len = list.of(&s.lists, &s.light.ll).len();
        if len == 0 {
            return Some(true);
        }
        if len > PIXEL_SHADOW_LIST_MAX {
            return None;
        }
        let bs = &mut *s;
        let slot = match bs.light.masks[..bs.light.mask_n]
            .iter()
            .position(|(k, _)| *k == key)
        {
            Some(i) => i,
            None => {
                let i = bs.light.mask_n;
                if bs.light.masks.len() <= i {
                    bs.light.masks.push((key, Default::default()));
                }
                // Light lists are sorted, as `mask_leaves` needs (`Prepared::leaves_in` sorts
                // what it finds; every list after it is filtered from one, in order).
                let l = list.of(&bs.lists, &bs.light.ll);
                debug_assert!(l.is_sorted(), "light lists are sorted");
                bs.light.masks[i].0 = key;
                tr.scene.mask_leaves(l, &mut bs.light.masks[i].1);
                bs.light.mask_n += 1;
                i
            }
        };
        ctx.stats.shadow_rays += 1;
        let shadow = Ray::new(tr.shadow_origin(point, normal), tr.light);
        let mask = &s.light.masks[slot].1;
        let lit = tr
            .scene
            .trace_masked(&shadow, 0.0, f64::INFINITY, mask)
            .is_none();
        debug_assert_eq!(
            lit,
            tr.scene.trace(&shadow, 0.0, f64::INFINITY).is_none(),
            "the pixel's light list changed what the shadow ray from {point} meets"
        );
        Some(lit)
    }

    /// What can shadow surface `key` anywhere in the sub-pixel regime's pixel (its light list
    /// for the pixel): nothing, only leaves that are convex and, seen from the light, at least
    /// `need_px` pixels across on the surface `corner` sees, at its steepest (as shapes: under
    /// a difference or an intersection too, whose shadows' outlines are made of such leaves'
    /// outlines; with `plain`, only leaves neither subtracted nor intersected, whose shadows
    /// a difference cannot carve thin), or anything else (also when the list cannot be made).
    #[allow(clippy::too_many_arguments)]
    pub(super) fn pixel_casters(
        &self,
        ctx: &mut TileCtx,
        s: &mut BeamScratch,
        origin: (u32, u32),
        key: Key,
        caches: &[(Key, (usize, usize))],
        corner: &Corner,
        need_px: f64,
        plain: bool,
    ) -> Casters {
        let Some(list) = self.pixel_light_source(ctx, s, origin, key, caches) else {
            return Casters::Other;
        };
        let bs = &mut *s;
        let leaves = list.of(&bs.lists, &bs.light.ll);
        if leaves.is_empty() {
            return Casters::None;
        }
        let Some(need) = self.world_across(corner, need_px) else {
            return Casters::Other;
        };
        let scene = self.tr.scene;
        let wide = leaves.iter().all(|&p| {
            scene.leaf_is_convex(p)
                && (!plain || scene.leaf_is_plain(p))
                && self.light_width(&mut bs.leaves, p) >= need
        });
        if wide { Casters::Wide } else { Casters::Other }
    }

    /// Whether what can shadow each lit surface the corners `c` see anywhere in the pixel is
    /// only plain convex leaves at least `need_px` pixels across on it ([`Casters::Wide`] with
    /// `plain`, or nothing): no shadow thinner than that can lie on them there.
    pub(super) fn plain_wide_casters(
        &self,
        ctx: &mut TileCtx,
        s: &mut BeamScratch,
        origin: (u32, u32),
        c: &[Corner; 4],
        caches: &[(Key, (usize, usize))],
        need_px: f64,
    ) -> bool {
        c.iter().enumerate().all(|(i, x)| {
            let Some(k) = x.key else { return true };
            if !x.facing || c[..i].iter().any(|y| y.key == x.key) {
                return true;
            }
            self.pixel_casters(ctx, s, origin, k, caches, x, need_px, true) != Casters::Other
        })
    }

    /// `px` pixels in world units on the surface `corner` sees, at its steepest: across the
    /// view, stretched by the surface's slant (`None` when that is not finite).
    fn world_across(&self, corner: &Corner, px: f64) -> Option<f64> {
        let slant = corner.normal.dot(corner.ray.dir).abs();
        let ppu = self.pixels_per_unit(corner.point) * slant;
        (ppu > 0.0 && ppu.is_finite()).then(|| px / ppu)
    }

    /// The pixel's light list for `key` in `pix_ll`, made from `base` when first needed.
    fn pixel_light_cached(
        &self,
        ctx: &mut TileCtx,
        s: &mut BeamScratch,
        origin: (u32, u32),
        key: Key,
        base: Option<(usize, usize)>,
    ) -> Option<(usize, usize)> {
        let found = s.light.keys.iter().find(|e| e.0 == key).map(|e| (e.1, e.2));
        Some(match found {
            Some(x) => x,
            None => {
                let lb = self.pixel_key_beam(ctx, origin, key)?;
                let mark = s.lists.len();
                let ll = self.light_list(ctx, s, &lb, key, base);
                let bs = &mut *s;
                let a = bs.light.ll.len();
                let (lists, pix_ll) = (&bs.lists, &mut bs.light.ll);
                pix_ll.extend_from_slice(&lists[ll.0..ll.1]);
                bs.lists.truncate(mark);
                let b = bs.light.ll.len();
                bs.light.keys.push((key, a, b));
                (a, b)
            }
        })
    }

    /// The light beam of everything of leaf `key.prim` that the sub-pixel regime's pixel can
    /// show: the parallelepiped holding the leaf ([`Prepared::leaf_hull_box`]) clipped by the
    /// pixel's beam (a convex polytope holding every such patch), swept towards the light.
    ///
    /// [`Prepared::leaf_hull_box`]: crate::render::scene::Prepared::leaf_hull_box
    fn pixel_key_beam(&self, ctx: &TileCtx, origin: (u32, u32), key: Key) -> Option<Beam> {
        let tr = self.tr;
        let v = tr.scene.leaf_hull_box(key.prim)?;
        let (x0, y0) = (ctx.px(origin.0), ctx.py(origin.1));
        let beam = tr.camera.frustum(x0, y0, x0 + 1.0, y0 + 1.0);
        // The beam's apex (a perspective eye) inside the box would be a vertex of the clipped
        // solid that no clipped face holds: keep the whole box then.
        let inside_box = |p: DVec3| {
            let ax = [v[1] - v[0], v[2] - v[0], v[4] - v[0]];
            (0..3).all(|i| {
                let t = (p - v[0]).dot(ax[i]) / ax[i].length_squared();
                (-1e-9..=1.0 + 1e-9).contains(&t)
            })
        };
        let apex_in = matches!(beam.kind, BeamKind::Pyramid { apex, .. } if inside_box(apex));
        const FACES: [[usize; 4]; 6] = [
            [0, 1, 3, 2],
            [4, 5, 7, 6],
            [0, 1, 5, 4],
            [2, 3, 7, 6],
            [0, 2, 6, 4],
            [1, 3, 7, 5],
        ];
        let mut pts: smallvec::SmallVec<[DVec3; 64]> = smallvec::SmallVec::new();
        if apex_in {
            pts.extend_from_slice(&v);
        } else {
            let mut poly: smallvec::SmallVec<[DVec3; 12]> = smallvec::SmallVec::new();
            let mut next: smallvec::SmallVec<[DVec3; 12]> = smallvec::SmallVec::new();
            for f in FACES {
                poly.clear();
                poly.extend(f.iter().map(|&i| v[i]));
                for &(n, d) in beam.planes.iter() {
                    next.clear();
                    for i in 0..poly.len() {
                        let (a, b) = (poly[i], poly[(i + 1) % poly.len()]);
                        let (fa, fb) = (n.dot(a) - d, n.dot(b) - d);
                        if fa <= 0.0 {
                            next.push(a);
                        }
                        if (fa < 0.0) != (fb < 0.0) && fa != fb {
                            next.push(a + (b - a) * (fa / (fa - fb)));
                        }
                    }
                    std::mem::swap(&mut poly, &mut next);
                    if poly.is_empty() {
                        break;
                    }
                }
                pts.extend_from_slice(&poly);
            }
        }
        if pts.is_empty() {
            return None;
        }
        let l = tr.light;
        let (u, w) = l.any_orthonormal_pair();
        let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
        for p in &pts {
            for (j, a) in [u, w, l].iter().enumerate() {
                lo[j] = lo[j].min(a.dot(*p));
                hi[j] = hi[j].max(a.dot(*p));
            }
        }
        if !(lo.iter().chain(&hi).all(|x| x.is_finite())) {
            return None;
        }
        // A little room for the clipping's rounding.
        let pad = 1e-7 * tr.size + 1e-6 * (hi[0] - lo[0]).max(hi[1] - lo[1]);
        let base = lo[2] - 1e-7 * tr.size;
        let at = |a: f64, c: f64| u * a + w * c + l * base;
        let (a0, a1, b0, b1) = (lo[0] - pad, hi[0] + pad, lo[1] - pad, hi[1] + pad);
        Some(Beam::from_parallel_forward(
            [at(a0, b0), at(a1, b0), at(a1, b1), at(a0, b1)],
            l,
        ))
    }

    /// A finest region whose four corners agree on the light needs no light test when nothing
    /// that can shadow it is thin: a solid convex leaf at least two finest regions across
    /// (seen on this surface) cannot cast a shadow that slips between the corners, only cut a
    /// sliver off one side, which the finest level colours from its corners (§2.4). Then the
    /// corners' verdict (`Some(lit)`).
    pub(super) fn wide_shadows_only(
        &self,
        ctx: &mut TileCtx,
        s: &mut BeamScratch,
        c: &[Corner; 4],
        light: Option<(usize, usize)>,
        caches: &[(Key, (usize, usize))],
        origin: (u32, u32),
    ) -> Option<bool> {
        let key = c[0].key?;
        if !c[0].simple || !c.iter().all(|x| x.facing == c[0].facing) || !c[0].facing {
            return None;
        }
        let lit = c[0].lit;
        if c.iter().any(|x| x.lit != lit) {
            return None;
        }
        let list = match light {
            Some(r) => LightSource::Stack(r),
            None => self.pixel_light_source(ctx, s, origin, key, caches)?,
        };
        self.all_wide(s, c, ctx.d, list).then_some(lit)
    }

    /// Whether every leaf of `list` is solid, convex and at least two finest regions across on
    /// the surface the corners see.
    fn all_wide(&self, s: &BeamScratch, c: &[Corner; 4], d: u32, list: LightSource) -> bool {
        let scene = self.tr.scene;
        // Two finest regions, in world units.
        let Some(need) = self.world_across(&c[0], 2.0 / d as f64) else {
            return false;
        };
        list.of(&s.lists, &s.light.ll).iter().all(|&p| {
            scene.leaf_is_solid(p) && scene.leaf_is_convex(p) && scene.leaf_min_width(p) >= need
        })
    }
}

/// What can shadow a surface in a pixel ([`BeamTracer::pixel_casters`]).
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub(super) enum Casters {
    /// Nothing: the surface is lit wherever the light falls on it.
    None,
    /// Only wide convex leaves.
    Wide,
    /// Something else, or it cannot be said.
    Other,
}

/// Where a pixel's light list for a surface lives (see [`BeamTracer::pixel_light_source`]).
#[derive(Clone, Copy)]
enum LightSource {
    /// A range of the list stack.
    Stack((usize, usize)),
    /// A range of `pix_ll`.
    Pixel(usize, usize),
}

impl LightSource {
    /// The list itself, from the stack (`lists`) or `pix_ll`.
    fn of<'a>(self, lists: &'a [u32], pix_ll: &'a [u32]) -> &'a [u32] {
        match self {
            LightSource::Stack((a, b)) => &lists[a..b],
            LightSource::Pixel(a, b) => &pix_ll[a..b],
        }
    }
}
