//! The sub-pixel regime: inside a pixel whose list has at most 64 candidates, a region's list
//! is a mask over the pixel's, each lattice point's crossings of that list are found once,
//! candidates are culled in the image by their projected boxes first, and the pixel's corner
//! rays trace only the nodes that hold its candidates.

use crate::render::camera::Projection;

use super::crossings::{Crossing, Event, Front, canonical_order, front_same};
use super::cull::Hull2;
use super::region::{BeamTracer, Corner, Fill, Key, Rect, SplitReason, TileCtx, Verdict, children};
use super::scratch::BeamScratch;

impl BeamTracer<'_, '_> {
    /// Makes `list` (a pixel's, at most 64 leaves) the sub-pixel regime's list, with no point
    /// crossed yet.
    pub(super) fn enter_pixel(
        &self,
        ctx: &TileCtx,
        s: &mut BeamScratch,
        list: (usize, usize),
        given: (usize, usize),
    ) {
        let bs = &mut *s;
        // Corner rays inside the pixel trace only the nodes that hold its candidates (the list
        // it was given, before occlusion: what is hidden behind a face may show through a
        // hole in it).
        bs.pixel.masked = !self.tr.overlays;
        if bs.pixel.masked {
            self.tr
                .scene
                .mask_leaves(&bs.lists[given.0..given.1], &mut bs.pixel.mask);
        }
        bs.pixel.list.clear();
        bs.pixel.list.extend_from_slice(&bs.lists[list.0..list.1]);
        bs.pixel.ev.clear();
        bs.light.keys.clear();
        bs.light.mask_n = 0;
        bs.light.ll.clear();
        if bs.pixel.hulls.len() < 64 {
            bs.pixel.hulls.resize(64, (0, None));
        }
        let side = (ctx.d + 1) as usize;
        if bs.pixel.pts.len() < side * side {
            bs.pixel.pts.resize(side * side, (0, 0, 0, 0));
        }
        bs.pixel.stamp = bs.pixel.stamp.wrapping_add(1);
        if bs.pixel.stamp == 0 {
            bs.pixel.pts.fill((0, 0, 0, 0));
            bs.pixel.stamp = 1;
        }
    }

    /// A region inside a pixel (the sub-pixel regime): as [`BeamTracer::region`], with the
    /// candidate list a mask `m` over the pixel's list and each lattice point's crossings of
    /// that list found once. A child's mask is its parent's; a candidate no corner crosses is
    /// tested against the child's beam when the child is tested (one a corner ray crosses
    /// meets the beam, so the parent's filter could not have dropped it either).
    #[allow(clippy::too_many_arguments)]
    pub(super) fn sub(
        &self,
        ctx: &mut TileCtx,
        s: &mut BeamScratch,
        origin: (u32, u32),
        r: Rect,
        m: u64,
        light: Option<(usize, usize)>,
        caches: &[(Key, (usize, usize))],
        geo_ok: bool,
        level: usize,
    ) {
        let px = Some((caches, origin));
        if !self.open_region(ctx, s, r, level, m.count_ones() as u64) {
            return;
        }
        let c = self.corners_of(ctx, s, r, px);
        let top = s.lists.len();
        match self.sub_test(ctx, s, origin, r, &c, m, light, caches, geo_ok) {
            (Verdict::Uniform(fill), _, _) => {
                ctx.stats.beam.uniform += 1;
                self.fill(ctx, s, r, Some(&c), fill);
            }
            (Verdict::Split { reason, light, .. }, m, finest_m) => {
                ctx.stats.beam.ambiguous += 1;
                if r.a1 - r.a0 == 1 && r.b1 - r.b0 == 1 {
                    ctx.stats.beam.finest_ambiguous += 1;
                    // `finest` reads the unmet candidates from a list and `crossed`.
                    let mut list = (0, 0);
                    if reason == SplitReason::SmallObject {
                        let pts = self.pix_corners(ctx, s, origin, r, &c);
                        let bs = &mut *s;
                        let or = match self.front(&c) {
                            // Crossed in front of the surface the corners see.
                            Some(f) if f.strict => front_mask(bs, &pts, f),
                            _ => pts.iter().fold(0, |a, &i| a | bs.pixel.pts[i].3),
                        };
                        let start = bs.lists.len();
                        bs.cross.crossed.clear();
                        for i in bits(finest_m) {
                            bs.lists.push(bs.pixel.list[i as usize]);
                            bs.cross.crossed.push(or >> i & 1 == 1);
                        }
                        list = (start, bs.lists.len());
                    }
                    self.finest(ctx, s, r, None, &c, list, light, reason);
                } else if self.contrast_stop(ctx, s, origin, r, &c, m, caches, reason) {
                    ctx.stats.beam.contrast_stops += 1;
                    let fill = Fill::Surface {
                        key: c[0].key,
                        lit: None,
                    };
                    self.fill(ctx, s, r, Some(&c), fill);
                } else {
                    self.count_split(ctx, &mut s.splits, r, reason);
                    let shadow_only = reason == SplitReason::Shadow;
                    let light = if shadow_only { light } else { None };
                    let mine = caches;
                    let base = s.lists.len();
                    let (kids, count) = children(r, ctx.d);
                    for &child in &kids[..count] {
                        self.sub(
                            ctx,
                            s,
                            origin,
                            child,
                            m,
                            light,
                            mine,
                            shadow_only,
                            level + 1,
                        );
                        s.lists.truncate(base);
                    }
                }
            }
        }
        s.lists.truncate(top);
    }

    /// The uniform test of a sub-pixel region ([`BeamTracer::test`] on masks), and the mask
    /// its children start from.
    #[allow(clippy::too_many_arguments)]
    fn sub_test(
        &self,
        ctx: &mut TileCtx,
        s: &mut BeamScratch,
        origin: (u32, u32),
        r: Rect,
        c: &[Corner; 4],
        m: u64,
        light: Option<(usize, usize)>,
        caches: &[(Key, (usize, usize))],
        geo_ok: bool,
    ) -> (Verdict, u64, u64) {
        let split = |reason, m| {
            (
                Verdict::Split {
                    reason,
                    list: (0, 0),
                    kids: (0, 0),
                    light: None,
                },
                m,
                m,
            )
        };
        if self.corners_differ(c) {
            return split(SplitReason::Edge, m);
        }
        let mut m = m;
        if !geo_ok {
            let pts = self.pix_corners(ctx, s, origin, r, c);
            let front = self.front(c);
            let far_side = match c[0].key {
                Some(k) if c[0].simple && self.tr.scene.leaf_is_convex(k.prim) => s
                    .pixel
                    .list
                    .iter()
                    .position(|&p| p == k.prim)
                    .filter(|&i| m >> i & 1 == 1)
                    .map(|i| (i as u32, !k.cut)),
                _ => None,
            };
            let mut res = self.mask_compare(ctx, s, r, &pts, &mut m, far_side, front);
            // Occlusion, as in `test`, but only when it can change the answer: what is
            // uniform with the hidden candidates is uniform without them.
            if !matches!(res, Crossing::Same)
                && self.tr.settings.beam_occlusion
                && c[0].simple
                && let Some(k) = c[0].key
                && self.occludes(k)
            {
                let mut kept = self.mask_occlude(ctx, s, r, c, m, k.prim);
                if kept != m {
                    res = self.mask_compare(ctx, s, r, &pts, &mut kept, far_side, front);
                    // As in `test`: the children start from what the beam holds, occluded or
                    // not; the finest level reads the occluded verdict.
                    if matches!(res, Crossing::Same) {
                        m = kept;
                    } else {
                        let reason = match res {
                            Crossing::Differ => SplitReason::Edge,
                            _ => SplitReason::SmallObject,
                        };
                        let (v, _, _) = split(reason, m);
                        return (v, m, kept);
                    }
                }
            }
            match res {
                Crossing::Same => {}
                Crossing::Differ => return split(SplitReason::Edge, m),
                Crossing::Unmet => return split(SplitReason::SmallObject, m),
            }
        }
        if r.a1 - r.a0 == 1
            && r.b1 - r.b0 == 1
            && let Some(lit) = self.wide_shadows_only(ctx, s, c, light, caches, origin)
        {
            let key = c[0].key;
            return (
                Verdict::Uniform(Fill::Surface {
                    key,
                    lit: Some(lit),
                }),
                m,
                m,
            );
        }
        let v = self.light_verdict(ctx, s, c, (0, 0), light, caches, Some(origin));
        (v, m, m)
    }

    /// The pixel-lattice points of a region's four corners, each crossed with the pixel's
    /// list (once per pixel).
    pub(super) fn pix_corners(
        &self,
        ctx: &TileCtx,
        s: &mut BeamScratch,
        origin: (u32, u32),
        r: Rect,
        c: &[Corner; 4],
    ) -> [usize; 4] {
        let side = ctx.d + 1;
        let at = [(r.a0, r.b0), (r.a1, r.b0), (r.a1, r.b1), (r.a0, r.b1)];
        let mut out = [0; 4];
        for k in 0..4 {
            let (a, b) = at[k];
            let i = ((a - origin.0) + (b - origin.1) * side) as usize;
            out[k] = i;
            let bs = &mut *s;
            if bs.pixel.pts[i].0 == bs.pixel.stamp {
                continue;
            }
            let start = bs.pixel.ev.len();
            let mut mask = 0u64;
            let ray = &c[k].ray;
            let (t0, t1) = (self.tr.t_near, self.tr.t_far);
            for (j, &p) in bs.pixel.list.iter().enumerate() {
                let Some(shape) = self.tr.scene.leaf_shape(p) else {
                    continue;
                };
                bs.cross.spans.clear();
                shape.local_spans_into(ray, &mut bs.cross.spans);
                for sp in &bs.cross.spans {
                    for (h, exit) in [(sp.enter, false), (sp.exit, true)] {
                        if h.t > t0 && h.t < t1 {
                            bs.pixel.ev.push(Event {
                                t: h.t,
                                idx: j as u32,
                                face: h.face,
                                exit,
                            });
                            mask |= 1 << j;
                        }
                        if sp.is_surface() {
                            break;
                        }
                    }
                }
            }
            canonical_order(&mut bs.pixel.ev[start..]);
            bs.pixel.pts[i] = (
                bs.pixel.stamp,
                start as u32,
                (bs.pixel.ev.len() - start) as u32,
                mask,
            );
        }
        out
    }

    /// [`BeamTracer::compare`] for the four points `pts` of the pixel lattice and the mask
    /// `m`; a candidate no ray crosses is first tested against the region's beam (and dropped
    /// from `m`, with what is subtracted only from dropped leaves, when it misses). `front`:
    /// where the corners' rays meet the opaque surface they all see ([`Front`]).
    #[allow(clippy::too_many_arguments)]
    fn mask_compare(
        &self,
        ctx: &TileCtx,
        s: &mut BeamScratch,
        r: Rect,
        pts: &[usize; 4],
        m: &mut u64,
        far_side: Option<(u32, bool)>,
        front: Option<Front>,
    ) -> Crossing {
        let finest = r.a1 - r.a0 == 1 && r.b1 - r.b0 == 1;
        let masks = pts.map(|i| s.pixel.pts[i].3);
        let or = masks.iter().fold(0, |a, &b| a | b);
        if *m & !or != 0 {
            let (x0, y0, x1, y1) = (ctx.px(r.a0), ctx.py(r.b0), ctx.px(r.a1), ctx.py(r.b1));
            let mut beam = None;
            let scene = self.tr.scene;
            let mut culled = false;
            for i in bits(*m & !or) {
                // At the finest level a solid convex candidate at least two regions across in
                // the image that no corner crosses can only cut a sliver off one side: the
                // corners colour the region (§2.4), as for wide casters' shadows.
                let wide = finest && {
                    let need = 2.0 / ctx.d as f64;
                    self.view_width(&mut s.leaves, s.pixel.list[i as usize]) >= need
                };
                // First in the image: the candidate's projected box misses the region.
                let misses = wide
                    || match self.pix_hull(s, i) {
                        Some(h) if h.misses_rect(x0, y0, x1, y1) => true,
                        _ => {
                            let b =
                                beam.get_or_insert_with(|| self.tr.camera.frustum(x0, y0, x1, y1));
                            self.size_hints(&mut s.leaves);
                            let p = s.pixel.list[i as usize];
                            scene.leaf_misses_hinted(p, b, &mut s.leaves.axis_hints[p as usize])
                        }
                    };
                if misses {
                    *m &= !(1 << i);
                    culled = true;
                }
            }
            if culled {
                self.prune_mask(s, m);
            }
            if *m & !or != 0 {
                return Crossing::Unmet;
            }
        }
        if let Some(f) = front {
            let m = *m;
            let bs = &*s;
            let ev = |k: usize| {
                let (_, start, len, _) = bs.pixel.pts[pts[k]];
                &bs.pixel.ev[start as usize..(start + len) as usize]
            };
            let mut met = 0u64;
            let keep = |i: u32| m >> i & 1 == 1;
            let same = front_same([ev(0), ev(1), ev(2), ev(3)], f, keep, far_side, &mut |i| {
                met |= 1 << i
            });
            if let Some(v) = f.verdict(same, met == m) {
                return v;
            }
        }
        let and = masks.iter().fold(u64::MAX, |a, &b| a & b);
        if *m & !and != 0 {
            return Crossing::Differ;
        }
        let m = *m;
        let bs = &*s;
        let seq = |k: usize| {
            let (_, start, len, _) = bs.pixel.pts[pts[k]];
            bs.pixel.ev[start as usize..(start + len) as usize]
                .iter()
                .filter(move |e| m >> e.idx & 1 == 1)
        };
        let loose = |e: &Event| far_side.is_some_and(|(p, exit)| e.idx == p && e.exit == exit);
        for k in 1..4 {
            let (mut a, mut b) = (seq(0), seq(k));
            loop {
                match (a.next(), b.next()) {
                    (None, None) => break,
                    (Some(x), Some(y))
                        if x.idx == y.idx && x.exit == y.exit && (x.face == y.face || loose(x)) => {
                    }
                    _ => return Crossing::Differ,
                }
            }
        }
        Crossing::Same
    }

    /// The projected box of the pixel's candidate `i` (once per pixel), if every corner of
    /// the box is in front of the eye.
    fn pix_hull(&self, s: &mut BeamScratch, i: u32) -> Option<Hull2> {
        let bs = &mut *s;
        let slot = bs.pixel.hulls[i as usize];
        if slot.0 == bs.pixel.stamp {
            return slot.1;
        }
        let cam = self.tr.camera;
        let perspective = cam.projection() == Projection::Perspective;
        let size = self.tr.size;
        let h = self
            .tr
            .scene
            .leaf_hull_box(bs.pixel.list[i as usize])
            .and_then(|v| {
                if perspective && v.iter().any(|&p| !(-cam.to_eye(p).z > 1e-9 * size)) {
                    return None;
                }
                Hull2::of(&v.map(|p| cam.project(p)))
            });
        bs.pixel.hulls[i as usize] = (bs.pixel.stamp, h);
        h
    }

    /// Drops from `m` the subtracted leaves none of whose minuend's leaves is left in it.
    fn prune_mask(&self, s: &mut BeamScratch, m: &mut u64) {
        let bs = &mut *s;
        let mut tmp = std::mem::take(&mut bs.pixel.tmp);
        tmp.clear();
        tmp.extend(bits(*m).map(|i| bs.pixel.list[i as usize]));
        let before = tmp.len();
        self.tr.scene.prune_subtracted(&mut tmp, 0, None);
        if tmp.len() != before {
            let mut kept = 0u64;
            let mut j = 0;
            for i in bits(*m) {
                if j < tmp.len() && tmp[j] == bs.pixel.list[i as usize] {
                    kept |= 1 << i;
                    j += 1;
                }
            }
            *m = kept;
        }
        bs.pixel.tmp = tmp;
    }

    /// [`BeamTracer::occlude`] on a mask.
    fn mask_occlude(
        &self,
        ctx: &mut TileCtx,
        s: &mut BeamScratch,
        r: Rect,
        c: &[Corner; 4],
        m: u64,
        keep: u32,
    ) -> u64 {
        let beam = self
            .tr
            .camera
            .frustum(ctx.px(r.a0), ctx.py(r.b0), ctx.px(r.a1), ctx.py(r.b1));
        let Some(hulls) = self.occlusion_hulls(&beam, c, keep) else {
            return m;
        };
        let scene = self.tr.scene;
        let mut kept = m;
        for i in bits(m) {
            let p = s.pixel.list[i as usize];
            if p != keep && hulls.hides(scene, p) {
                kept &= !(1 << i);
                ctx.stats.beam.occluded += 1;
            }
        }
        kept
    }
}

/// The candidates any of the lattice points `pts` crosses in front of (or at) the surface
/// `front`.
fn front_mask(s: &BeamScratch, pts: &[usize; 4], front: Front) -> u64 {
    let mut out = 0u64;
    for (k, &i) in pts.iter().enumerate() {
        let (_, start, len, _) = s.pixel.pts[i];
        let limit = front.limit(k);
        for e in s.pixel.ev[start as usize..(start + len) as usize]
            .iter()
            .take_while(|e| e.t <= limit)
        {
            out |= 1 << e.idx;
        }
    }
    out
}

/// The set bits of `m`, lowest first.
pub(super) fn bits(m: u64) -> impl Iterator<Item = u32> {
    let mut m = m;
    std::iter::from_fn(move || {
        (m != 0).then(|| {
            let i = m.trailing_zeros();
            m &= m - 1;
            i
        })
    })
}
