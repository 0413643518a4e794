//! Coverage on simple edges (beyond the paper, issue 19): a split pixel whose four corners
//! see two surfaces in a contiguous pattern, and whose candidates are few and all wide, is
//! coloured by the area each surface covers instead of being subdivided. The two sides where
//! the corners change are bisected with rays under the pixel's node mask to find where the
//! edge crosses them; two probes beside the chord's middle tell a straight edge from a curved
//! one, and a bisection along the chord's normal measures the bulge of a curved one (a
//! parabolic segment, `2/3 · chord · sagitta`). Any ray that sees a third surface sends the
//! pixel back to subdivision. `docs/beam-tracing.md` ("Coverage on simple edges") states when
//! it applies and its error bound; `tests/render_beam_coverage.rs` checks the bound against
//! exact areas.

use glam::DVec2;

use crate::render::ray::{Hit, Ray};

use super::colour::mean;
use super::pixel_light::Casters;
use super::region::{BeamTracer, Corner, Key, Rect, SplitReason, TileCtx, key_of};
use super::scratch::BeamScratch;

/// Bisection steps on a side: the crossing is bracketed to `2^-6` pixel and taken at the
/// bracket's middle (within `2^-7` pixel).
const SIDE_STEPS: u32 = 6;

/// The least width in the image (pixels) every candidate of the pixel must have: a leaf at
/// least this wide cannot lie between the corners and probes, nor bend its outline back
/// through a side between them (its curvature radius along a smooth outline is at least half
/// its width).
const WIDE: f64 = 2.0;

/// At most this many candidates in the pixel's list: a hole's rim in a rounded plate (three
/// overlapping cubes, four corner cylinders, the hole and its counterbore) has five or six.
/// Every bisection ray is traced against them all, and any third surface it sees still sends
/// the pixel back to subdivision.
const MAX_CANDIDATES: usize = 6;

/// The curvature probes' distance from the chord's middle (pixels): an edge whose sagitta is
/// less than this is taken as straight.
const PROBE: f64 = 1.0 / 64.0;

/// Bisection steps along the chord's normal for a curved edge's sagitta.
const BULGE_STEPS: u32 = 5;

/// The area (pixels) by which a bulge's shape may change its segment before the estimator
/// measures that shape: a parabolic segment and a triangle of the same chord and sagitta differ
/// by a sixth of their product, so bulges with `chord · sagitta / 6` above this are also
/// measured at the chord's quarters.
const SHAPE_TOLERANCE: f64 = 0.005;

/// What the side cache holds for a pixel side in the current tile.
#[derive(Clone, Copy, Default)]
pub(super) struct SideSlot {
    /// The tile stamp it was found in.
    stamp: u32,
    /// Where the edge crosses the side (0..1 from its lower lattice end), or NaN when a third
    /// surface was seen there.
    at: f64,
}

/// The pixel sides bisected in the current tile: a side is shared by two pixels, which find
/// the same crossing (a pure function of the side), so the second reads it.
#[derive(Default)]
pub(super) struct SideCache {
    pub(super) slots: Vec<SideSlot>,
    pub(super) stamp: u32,
    /// Pixel-lattice points per row of the tile (its width in pixels plus one).
    pub(super) row: u32,
}

impl SideCache {
    /// Readies the cache for a tile of `tw × th` pixels.
    pub(super) fn start_tile(&mut self, tw: u32, th: u32) {
        self.row = tw + 1;
        let n = (2 * (tw + 1) * (th + 1)) as usize;
        if self.slots.len() < n {
            self.slots.resize(n, SideSlot::default());
        }
        self.stamp = self.stamp.wrapping_add(1);
        if self.stamp == 0 {
            self.slots.fill(SideSlot::default());
            self.stamp = 1;
        }
    }
}

/// The pixel's corners in its own unit square (x right, y down), in the order of
/// [`BeamTracer::corners_of`].
const UNIT: [DVec2; 4] = [
    DVec2::new(0.0, 0.0),
    DVec2::new(1.0, 0.0),
    DVec2::new(1.0, 1.0),
    DVec2::new(0.0, 1.0),
];

/// Where a boundary crosses a pixel's sides: the side's index and the point, in the unit square.
type Ends = smallvec::SmallVec<[(usize, DVec2); 2]>;

/// What [`BeamTracer::cover`] finds: the share of the pixel on its first corner's side, where
/// the boundary crosses the sides, and the centroid of that side's chord polygon (in the unit
/// square; the bulge left out).
struct Cover {
    area: f64,
    ends: Ends,
    centre: DVec2,
}

/// Below this share of the pixel, a side is coloured from its corners alone (its centroid's
/// sample would change the pixel by less than this times the shading's spread).
const SMALL_SIDE: f64 = 0.05;

/// A probe: which class a point of the pixel is in (`None`: neither can be said).
type Probe<'p, T> =
    &'p mut dyn FnMut(&BeamTracer<'_, '_>, &mut TileCtx, &mut BeamScratch, (f64, f64)) -> Option<T>;

impl BeamTracer<'_, '_> {
    /// Colours pixel region `r` (one pixel, in the sub-pixel regime: `enter_pixel` has run) by
    /// the area each of the two surfaces its corners see covers, when the estimator applies;
    /// `false` (nothing written) when it does not, or gives up.
    pub(super) fn edge_coverage(
        &self,
        ctx: &mut TileCtx,
        s: &mut BeamScratch,
        r: Rect,
        c: &[Corner; 4],
        list: (usize, usize),
        caches: &[(Key, (usize, usize))],
    ) -> bool {
        if !self.tr.settings.beam_coverage || self.tr.overlays || !s.pixel.masked {
            return false;
        }
        if c.iter().any(|x| !x.simple) {
            return false;
        }
        let keys = c.map(|x| x.key);
        if changes(&keys) != 2 {
            return false;
        }
        let n = list.1 - list.0;
        if n == 0 || n > MAX_CANDIDATES {
            return false;
        }
        for k in list.0..list.1 {
            let p = s.lists[k];
            if self.shape_width(&mut s.leaves, p) < WIDE {
                return false;
            }
        }
        // Neighbouring corners that see the same surface cross the candidates alike: else
        // something lies between them that no corner shows (a wall carved thin by a
        // difference of wide leaves, crossing the side twice).
        let origin = (r.a0, r.b0);
        let pts = self.pix_corners(ctx, s, origin, r, c);
        for i in 0..4 {
            let j = (i + 1) % 4;
            if keys[i] == keys[j] && !same_crossings(s, pts[i], pts[j]) {
                return false;
            }
        }
        // The light: on each surface, the corners agree, and nothing can shadow it anywhere
        // in the pixel (its light list for the pixel is empty) where the light falls on it.
        // When wide casters can shadow it, the light is checked again at the edge's ends.
        let mut verify: smallvec::SmallVec<[(Key, bool); 2]> = smallvec::SmallVec::new();
        for key in distinct(keys) {
            let Some(k) = key else { continue };
            let mine: smallvec::SmallVec<[&Corner; 4]> =
                c.iter().filter(|x| x.key == Some(k)).collect();
            let facing = mine[0].facing;
            if mine.iter().any(|x| x.facing != facing || x.lit != mine[0].lit) {
                return false;
            }
            if facing {
                match self.pixel_casters(ctx, s, origin, k, caches, mine[0], WIDE, false) {
                    Casters::None => {}
                    Casters::Wide => verify.push((k, mine[0].lit)),
                    Casters::Other => return false,
                }
            }
        }
        let mut probe = |bt: &BeamTracer<'_, '_>, ctx: &mut TileCtx, s: &mut BeamScratch, at| {
            Some(bt.probe(ctx, s, at))
        };
        let Some(Cover { area, ends, centre }) = self.cover(ctx, s, r, keys, false, &mut probe)
        else {
            ctx.stats.beam.coverage_fallbacks += 1;
            return false;
        };
        // The light at the edge's ends, on each surface that wide casters can shadow: the
        // corners and the ends are the vertices of that surface's part of the pixel (up to
        // the bulge), so a straight shadow edge that cuts it separates two of them.
        let (x0, y0) = (ctx.px(r.a0), ctx.py(r.b0));
        for &(k, lit) in &verify {
            for &(i, e) in &ends {
                // Just inside the surface's part: towards the corner of side i that sees it.
                let toward = if keys[i] == Some(k) {
                    UNIT[i]
                } else {
                    UNIT[(i + 1) % 4]
                };
                let p = e + (toward - e) * (PROBE / (toward - e).length().max(PROBE));
                if self.lit_at(ctx, s, origin, (x0 + p.x, y0 + p.y), k, caches) != Some(lit) {
                    ctx.stats.beam.coverage_fallbacks += 1;
                    return false;
                }
            }
        }
        let first = keys[0];
        let second = keys.into_iter().find(|k| *k != first).flatten();
        let lit_of = |k: Option<Key>| c.iter().find(|x| x.key == k).map(|x| x.lit);
        let sides = [
            (first, lit_of(first)),
            (second, lit_of(second)),
        ];
        self.write_coverage(ctx, s, r, (area, centre), c, |x| x.key == first, sides);
        true
    }

    /// The coverage estimator for a pixel split for `reason` (in the sub-pixel regime):
    /// [`BeamTracer::edge_coverage`] for an edge, [`BeamTracer::shadow_coverage`] for a
    /// shadow, never for a small object; `true` when it coloured the pixel.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn coverage(
        &self,
        ctx: &mut TileCtx,
        s: &mut BeamScratch,
        r: Rect,
        c: &[Corner; 4],
        list: (usize, usize),
        caches: &[(Key, (usize, usize))],
        reason: SplitReason,
    ) -> bool {
        match reason {
            SplitReason::Edge => self.edge_coverage(ctx, s, r, c, list, caches),
            SplitReason::Shadow => self.shadow_coverage(ctx, s, r, c, caches),
            SplitReason::SmallObject => false,
        }
    }

    /// [`BeamTracer::edge_coverage`] for a shadow edge: a pixel split for its light alone
    /// (its corners see one surface, which faces the light), whose corners are lit in a
    /// contiguous pattern and whose every possible caster is wide, coloured by the lit area,
    /// found with shadow rays through the pixel's light list for the surface.
    pub(super) fn shadow_coverage(
        &self,
        ctx: &mut TileCtx,
        s: &mut BeamScratch,
        r: Rect,
        c: &[Corner; 4],
        caches: &[(Key, (usize, usize))],
    ) -> bool {
        if !self.tr.settings.beam_coverage || self.tr.overlays || !s.pixel.masked {
            return false;
        }
        let Some(k) = c[0].key else {
            return false;
        };
        if c.iter().any(|x| !x.simple || x.key != Some(k) || !x.facing) {
            return false;
        }
        let lit = c.map(|x| x.lit);
        if changes(&lit) != 2 {
            return false;
        }
        let origin = (r.a0, r.b0);
        if self.pixel_casters(ctx, s, origin, k, caches, &c[0], WIDE, false) == Casters::Other {
            return false;
        }
        let mut probe = |bt: &BeamTracer<'_, '_>, ctx: &mut TileCtx, s: &mut BeamScratch, at| {
            bt.lit_at(ctx, s, origin, at, k, caches)
        };
        let Some(Cover { area, centre, .. }) = self.cover(ctx, s, r, lit, true, &mut probe) else {
            ctx.stats.beam.coverage_fallbacks += 1;
            return false;
        };
        let first = lit[0];
        let sides = [(Some(k), Some(first)), (Some(k), Some(!first))];
        self.write_coverage(ctx, s, r, (area, centre), c, |x| x.lit == first, sides);
        ctx.stats.beam.coverage_shadow_pixels += 1;
        true
    }

    /// The pixel's colour: `area` of the first side's colour, the rest the other's. Each
    /// side's colour is its surface shaded at the side's centroid (`centre` is the first
    /// side's; `sides` are the two sides' surfaces and whether the light reaches them), which
    /// is the side's mean for shading that varies linearly across the pixel (a small cone's
    /// side can change by 40 levels in one pixel, which its corners, all on the far edges of
    /// the two sides, do not see). A side too small to matter, the background, or a centroid
    /// ray that sees another surface takes the mean of the side's corners (`first` tells
    /// which corners are the first side's).
    #[allow(clippy::too_many_arguments)]
    fn write_coverage(
        &self,
        ctx: &mut TileCtx,
        s: &mut BeamScratch,
        r: Rect,
        (area, centre): (f64, DVec2),
        c: &[Corner; 4],
        first: impl Fn(&Corner) -> bool,
        sides: [(Option<Key>, Option<bool>); 2],
    ) {
        let corners = |want: bool| mean(c.iter().filter(|x| first(x) == want).map(|x| x.color));
        let other = if area < 1.0 - 1e-9 {
            (DVec2::splat(0.5) - centre * area) / (1.0 - area)
        } else {
            DVec2::splat(0.5)
        };
        let (x0, y0) = (ctx.px(r.a0), ctx.py(r.b0));
        let mut colour = |i: usize, share: f64, at: DVec2| {
            let (key, lit) = sides[i];
            let fallback = corners(i == 0);
            if share < SMALL_SIDE {
                return fallback;
            }
            let Some(k) = key else { return fallback };
            self.shade_at(ctx, s, (x0 + at.x, y0 + at.y), k, lit)
                .unwrap_or(fallback)
        };
        let ca = colour(0, area, centre);
        let cb = colour(1, 1.0 - area, other);
        let d = ctx.d;
        let (px, py) = (r.a0 / d, r.b0 / d);
        let acc = &mut s.colour.accum[(py * ctx.tw + px) as usize];
        for i in 0..4 {
            acc[i] = ca[i] * area + cb[i] * (1.0 - area);
        }
        ctx.stats.beam.coverage_pixels += 1;
    }

    /// Surface `k` shaded where the ray through pixel point `(x, y)` meets it, the light's
    /// verdict `lit` taken as known; `None` when that ray sees another surface first, or the
    /// surface is not simply opaque.
    fn shade_at(
        &self,
        ctx: &mut TileCtx,
        s: &mut BeamScratch,
        at: (f64, f64),
        k: Key,
        lit: Option<bool>,
    ) -> Option<crate::render::shade::Rgba> {
        let (ray, h) = self.trace_probe(ctx, s, at);
        let h = h?;
        if key_of(&h) != k {
            return None;
        }
        let tr = self.tr;
        let sh = tr.surface_detail(&ray, &h, tr.model_role(&h), &mut ctx.stats, lit);
        (sh.opaque && sh.lit == lit.unwrap_or(sh.lit)).then_some(sh.color)
    }

    /// The share of pixel `r` on the side of its first corner, whose corners are in classes
    /// `cls` (two, in a contiguous pattern), and where the boundary crosses the two sides
    /// that change (side index and point in the unit square); `None` when a probe answers
    /// neither class. `shadow` picks the side cache.
    fn cover<T: Copy + PartialEq>(
        &self,
        ctx: &mut TileCtx,
        s: &mut BeamScratch,
        r: Rect,
        cls: [T; 4],
        shadow: bool,
        probe: Probe<'_, T>,
    ) -> Option<Cover> {
        let (x0, y0) = (ctx.px(r.a0), ctx.py(r.b0));
        let first = cls[0];
        let mut ends = Ends::new();
        for i in 0..4 {
            let j = (i + 1) % 4;
            if cls[i] == cls[j] {
                continue;
            }
            let u = self.side_crossing(ctx, s, r, i, (cls[i], cls[j]), shadow, &mut *probe)?;
            ends.push((i, UNIT[i].lerp(UNIT[j], u)));
        }
        if ends.len() != 2 {
            return None;
        }
        // The polygon of the first corner's class: its corners and the two crossings.
        let mut poly: smallvec::SmallVec<[DVec2; 6]> = smallvec::SmallVec::new();
        for i in 0..4 {
            if cls[i] == first {
                poly.push(UNIT[i]);
            }
            if let Some(&(_, e)) = ends.iter().find(|(j, _)| *j == i) {
                poly.push(e);
            }
        }
        let mut area = crate::geom2d::signed_area(&poly).abs();
        let centre = centroid(&poly);
        // The bulge: probes beside the chord's middle, on the normal towards the first class.
        let (e1, e2) = (ends[0].1, ends[1].1);
        let chord = e2 - e1;
        let len = chord.length();
        if len > 1e-6 {
            let mid = (e1 + e2) * 0.5;
            let mut nrm = chord.perp() / len;
            if poly.iter().map(|p| (*p - mid).dot(nrm)).sum::<f64>() < 0.0 {
                nrm = -nrm;
            }
            let (room_a, room_b) = (room(mid, nrm), room(mid, -nrm));
            if room_a > PROBE && room_b > PROBE {
                let other = cls[(ends[0].0 + 1) % 4];
                let at = |p: DVec2| (x0 + p.x, y0 + p.y);
                let pa = probe(self, ctx, s, at(mid + nrm * PROBE))?;
                let pb = probe(self, ctx, s, at(mid - nrm * PROBE))?;
                let third = |k: T| k != first && k != other;
                if third(pa) || third(pb) {
                    return None;
                }
                // The bulge's side and classes (the bulging one first), when it bulges.
                let bulge = match (pa == first, pb == other) {
                    (true, true) => None,
                    (false, true) => Some((nrm, room_a, (other, first), -1.0)),
                    (true, false) => Some((-nrm, room_b, (first, other), 1.0)),
                    (false, false) => return None,
                };
                if let Some((dir, room_mid, pair, sign)) = bulge {
                    let line = ((x0, y0), mid, dir, room_mid);
                    let sag = self.sagitta(ctx, s, line, pair, &mut *probe)?;
                    // A parabolic segment, unless the bulge is big enough for its shape to
                    // matter (an outline's corner in the pixel is a triangle, a sixth of
                    // chord × sagitta less): then the offsets at the chord's quarters too,
                    // and Simpson's rule over the five.
                    let seg = if len * sag / 6.0 > SHAPE_TOLERANCE {
                        let mut h = [0.0; 2];
                        for (hq, t) in h.iter_mut().zip([0.25, 0.75]) {
                            let q = e1 + chord * t;
                            *hq = self.offset(ctx, s, (x0, y0), q, dir, pair, &mut *probe)?;
                        }
                        len * (4.0 * h[0] + 2.0 * sag + 4.0 * h[1]) / 12.0
                    } else {
                        2.0 / 3.0 * len * sag
                    };
                    area += sign * seg;
                }
            }
        }
        Some(Cover {
            area: area.clamp(0.0, 1.0),
            ends,
            centre,
        })
    }

    /// Where the boundary between `ends` (the classes at side `i`'s two corners, in corner
    /// order) crosses side `i` of pixel `r`, from corner `i` (0..1); `None` when a probe on
    /// it answers neither. Found once per side and tile.
    #[allow(clippy::too_many_arguments)]
    fn side_crossing<T: Copy + PartialEq>(
        &self,
        ctx: &mut TileCtx,
        s: &mut BeamScratch,
        r: Rect,
        i: usize,
        ends: (T, T),
        shadow: bool,
        probe: Probe<'_, T>,
    ) -> Option<f64> {
        let d = ctx.d;
        let (pa, pb) = (r.a0 / d, r.b0 / d);
        // The side in its lattice direction: from its lower point, along x (0) or y (1).
        let (lo, dir, reversed) = match i {
            0 => ((pa, pb), 0, false),
            1 => ((pa + 1, pb), 1, false),
            2 => ((pa, pb + 1), 0, true),
            _ => ((pa, pb), 1, true),
        };
        fn pick(s: &mut BeamScratch, shadow: bool) -> &mut SideCache {
            if shadow { &mut s.shadow_sides } else { &mut s.sides }
        }
        let (from, to) = if reversed { (ends.1, ends.0) } else { ends };
        let sc = pick(s, shadow);
        let slot = ((lo.1 * sc.row + lo.0) * 2 + dir) as usize;
        let cached = (sc.slots[slot].stamp == sc.stamp).then_some(sc.slots[slot].at);
        let at = match cached {
            Some(at) => at,
            None => {
                let (x, y) = (ctx.x0 as f64 + lo.0 as f64, ctx.y0 as f64 + lo.1 as f64);
                let (dx, dy) = if dir == 0 { (1.0, 0.0) } else { (0.0, 1.0) };
                let (mut a, mut b) = (0.0f64, 1.0f64);
                let mut found = true;
                for _ in 0..SIDE_STEPS {
                    let m = 0.5 * (a + b);
                    match probe(self, ctx, s, (x + dx * m, y + dy * m)) {
                        Some(k) if k == from => a = m,
                        Some(k) if k == to => b = m,
                        _ => {
                            found = false;
                            break;
                        }
                    }
                }
                let at = if found { 0.5 * (a + b) } else { f64::NAN };
                let sc = pick(s, shadow);
                sc.slots[slot] = SideSlot {
                    stamp: sc.stamp,
                    at,
                };
                at
            }
        };
        if at.is_nan() {
            return None;
        }
        Some(if reversed { 1.0 - at } else { at })
    }

    /// How far the boundary bulges along `dir` from chord point `q` (pixel units; `origin` is
    /// the pixel's): 0 when the probe just beside it already answers `cls.1`, else bisected as
    /// [`BeamTracer::sagitta`] does. `None` when a probe answers neither.
    #[allow(clippy::too_many_arguments)]
    fn offset<T: Copy + PartialEq>(
        &self,
        ctx: &mut TileCtx,
        s: &mut BeamScratch,
        origin: (f64, f64),
        q: DVec2,
        dir: DVec2,
        cls: (T, T),
        probe: Probe<'_, T>,
    ) -> Option<f64> {
        let room_q = room(q, dir);
        if room_q <= PROBE {
            return Some(0.0);
        }
        let p = q + dir * PROBE;
        let k = probe(self, ctx, s, (origin.0 + p.x, origin.1 + p.y))?;
        if k == cls.1 {
            return Some(0.0);
        }
        if k != cls.0 {
            return None;
        }
        self.sagitta(ctx, s, (origin, q, dir, room_q), cls, probe)
    }

    /// How far the boundary bulges along `dir` from `mid` (pixel units, within `room`; `line`
    /// is the pixel's origin, `mid`, `dir` and `room`): the probe at `PROBE` answered `cls.0`,
    /// the class that bulges; bisected to where `cls.1` starts. `None` when `cls.1` is not
    /// found within the pixel, or a probe answers neither.
    fn sagitta<T: Copy + PartialEq>(
        &self,
        ctx: &mut TileCtx,
        s: &mut BeamScratch,
        (origin, mid, dir, room): ((f64, f64), DVec2, DVec2, f64),
        cls: (T, T),
        probe: Probe<'_, T>,
    ) -> Option<f64> {
        let at = |t: f64| {
            let p = mid + dir * t;
            (origin.0 + p.x, origin.1 + p.y)
        };
        let far = room * (1.0 - 1e-6);
        if probe(self, ctx, s, at(far))? != cls.1 {
            return None;
        }
        let (mut a, mut b) = (PROBE, far);
        for _ in 0..BULGE_STEPS {
            let m = 0.5 * (a + b);
            match probe(self, ctx, s, at(m))? {
                k if k == cls.0 => a = m,
                k if k == cls.1 => b = m,
                _ => return None,
            }
        }
        Some(0.5 * (a + b))
    }

    /// Whether the key light reaches surface `k` where the ray through pixel point `(x, y)`
    /// meets it (through the pixel's light list for it); `None` when that ray sees another
    /// surface or the shadow cannot be decided so.
    fn lit_at(
        &self,
        ctx: &mut TileCtx,
        s: &mut BeamScratch,
        origin: (u32, u32),
        (x, y): (f64, f64),
        k: Key,
        caches: &[(Key, (usize, usize))],
    ) -> Option<bool> {
        let (ray, h) = self.trace_probe(ctx, s, (x, y));
        let h = h?;
        if key_of(&h) != k {
            return None;
        }
        let normal = if h.normal.dot(ray.dir) > 0.0 {
            -h.normal
        } else {
            h.normal
        };
        self.pixel_shadow(ctx, s, origin, k, caches, ray.at(h.t), normal)
    }

    /// The first surface the ray through pixel point `(x, y)` sees, traced under the pixel's
    /// node mask (no shading: the estimator needs the surface alone).
    fn probe(&self, ctx: &mut TileCtx, s: &BeamScratch, at: (f64, f64)) -> Option<Key> {
        self.trace_probe(ctx, s, at).1.map(|h| key_of(&h))
    }

    /// The ray through pixel point `(x, y)` and its first hit, traced under the pixel's node
    /// mask and counted as one of the estimator's rays.
    fn trace_probe(
        &self,
        ctx: &mut TileCtx,
        s: &BeamScratch,
        (x, y): (f64, f64),
    ) -> (Ray, Option<Hit>) {
        ctx.stats.primary_rays += 1;
        ctx.stats.beam.coverage_rays += 1;
        let tr = self.tr;
        let ray = tr.camera.ray(x, y);
        let hit = tr.scene.trace_masked(&ray, tr.t_near, tr.t_far, &s.pixel.mask);
        (ray, hit)
    }
}

/// Whether pixel-lattice points `a` and `b` (crossed by `pix_corners`) cross the pixel's
/// candidates in the same order, entering and leaving alike.
pub(super) fn same_crossings(s: &BeamScratch, a: usize, b: usize) -> bool {
    let seq = |i: usize| {
        let (_, start, len, _) = s.pixel.pts[i];
        s.pixel.ev[start as usize..(start + len) as usize]
            .iter()
            .map(|e| (e.idx, e.exit))
    };
    seq(a).eq(seq(b))
}

/// How many of the four sides join corners of different classes.
pub(super) fn changes<T: PartialEq>(c: &[T; 4]) -> usize {
    (0..4).filter(|&i| c[i] != c[(i + 1) % 4]).count()
}

/// The distinct values of four keys.
fn distinct(keys: [Option<Key>; 4]) -> smallvec::SmallVec<[Option<Key>; 4]> {
    let mut out = smallvec::SmallVec::new();
    for k in keys {
        if !out.contains(&k) {
            out.push(k);
        }
    }
    out
}

/// The centroid of a simple polygon (its vertices' mean when its area is nil).
fn centroid(poly: &[DVec2]) -> DVec2 {
    let (mut a, mut c) = (0.0, DVec2::ZERO);
    for i in 0..poly.len() {
        let (p, q) = (poly[i], poly[(i + 1) % poly.len()]);
        let w = p.perp_dot(q);
        a += w;
        c += (p + q) * w;
    }
    if a.abs() < 1e-12 {
        return poly.iter().copied().sum::<DVec2>() / poly.len().max(1) as f64;
    }
    c / (3.0 * a)
}

/// How far from `p` (inside the unit square) along unit `dir` the square's boundary is.
fn room(p: DVec2, dir: DVec2) -> f64 {
    let mut t = f64::INFINITY;
    for (pc, dc) in [(p.x, dir.x), (p.y, dir.y)] {
        if dc > 1e-12 {
            t = t.min((1.0 - pc) / dc);
        } else if dc < -1e-12 {
            t = t.min(-pc / dc);
        }
    }
    t.max(0.0)
}

