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

use super::region::{BeamTracer, Corner, Key, Rect, TileCtx, key_of};
use super::scratch::BeamScratch;

/// Bisection steps on a side: the crossing is bracketed to `2^-6` pixel and taken at the
/// bracket's middle (within `2^-7` pixel).
pub(super) const SIDE_STEPS: u32 = 6;

/// The least width in the image (pixels) every candidate of the pixel must have: a leaf at
/// least this wide cannot lie between the corners and probes, nor bend its outline back
/// through a side between them (its curvature radius along a smooth outline is at least half
/// its width).
pub(super) const WIDE: f64 = 2.0;

/// At most this many candidates in the pixel's list.
pub(super) const MAX_CANDIDATES: usize = 3;

/// The curvature probes' distance from the chord's middle (pixels): an edge whose sagitta is
/// less than this is taken as straight.
pub(super) const PROBE: f64 = 1.0 / 64.0;

/// Bisection steps along the chord's normal for a curved edge's sagitta.
const BULGE_STEPS: u32 = 5;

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
        let change: [bool; 4] = std::array::from_fn(|i| keys[i] != keys[(i + 1) % 4]);
        if change.iter().filter(|&&b| b).count() != 2 {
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
        // The light: on each surface, the corners agree, and nothing can shadow it anywhere
        // in the pixel (its light list for the pixel is empty) where the light falls on it.
        // When wide casters can shadow it, the light is checked again at the edge's ends.
        let origin = (r.a0, r.b0);
        let a_key = keys[0];
        let mut verify: smallvec::SmallVec<[(Key, bool); 2]> = smallvec::SmallVec::new();
        for key in distinct(keys) {
            let Some(k) = key else { continue };
            let mine: smallvec::SmallVec<[&Corner; 4]> =
                c.iter().filter(|x| x.key == Some(k)).collect();
            let facing = mine[0].facing;
            if mine.iter().any(|x| x.facing != facing || x.lit != mine[0].lit) {
                return false;
            }
            if facing && !self.pixel_unshadowed(ctx, s, origin, k, caches) {
                if !self.pixel_casters_wide(ctx, s, origin, k, caches, mine[0], WIDE) {
                    return false;
                }
                verify.push((k, mine[0].lit));
            }
        }
        // Where the edge crosses the two sides.
        let (x0, y0) = (ctx.px(r.a0), ctx.py(r.b0));
        let mut ends: smallvec::SmallVec<[(usize, DVec2); 2]> = smallvec::SmallVec::new();
        for i in 0..4 {
            if !change[i] {
                continue;
            }
            let Some(u) = self.side_crossing(ctx, s, r, i, (keys[i], keys[(i + 1) % 4])) else {
                ctx.stats.beam.coverage_fallbacks += 1;
                return false;
            };
            ends.push((i, UNIT[i].lerp(UNIT[(i + 1) % 4], u)));
        }
        // The light at the edge's ends, on each surface that wide casters can shadow: the
        // corners and the ends are the vertices of that surface's part of the pixel (up to
        // the bulge), so a straight shadow edge that cuts it separates two of them.
        for &(k, lit) in &verify {
            for &(i, e) in &ends {
                // Just inside the surface's part: towards the corner of side i that sees it.
                let toward = if keys[i] == Some(k) { UNIT[i] } else { UNIT[(i + 1) % 4] };
                let p = e + (toward - e) * (PROBE / (toward - e).length().max(PROBE));
                if self.lit_at(ctx, s, origin, (x0 + p.x, y0 + p.y), k, caches) != Some(lit) {
                    ctx.stats.beam.coverage_fallbacks += 1;
                    return false;
                }
            }
        }
        // The polygon of the first corner's surface: its corners and the two crossings.
        let mut poly: smallvec::SmallVec<[DVec2; 6]> = smallvec::SmallVec::new();
        for i in 0..4 {
            if keys[i] == a_key {
                poly.push(UNIT[i]);
            }
            if let Some(&(_, e)) = ends.iter().find(|(j, _)| *j == i) {
                poly.push(e);
            }
        }
        let mut area = shoelace(&poly);
        // The bulge: probes beside the chord's middle, on the normal towards the first surface.
        let (e1, e2) = (ends[0].1, ends[1].1);
        let chord = e2 - e1;
        let len = chord.length();
        if len > 1e-6 {
            let mid = (e1 + e2) * 0.5;
            let mut nrm = chord.perp() / len;
            if poly
                .iter()
                .map(|p| (*p - mid).dot(nrm))
                .sum::<f64>()
                < 0.0
            {
                nrm = -nrm;
            }
            let room_a = room(mid, nrm);
            let room_b = room(mid, -nrm);
            if room_a > PROBE && room_b > PROBE {
                let b_key = keys[(ends[0].0 + 1) % 4];
                let at = |p: DVec2| (x0 + p.x, y0 + p.y);
                let pa = self.probe(ctx, s, at(mid + nrm * PROBE));
                let pb = self.probe(ctx, s, at(mid - nrm * PROBE));
                let third = |k: Option<Key>| k != a_key && k != b_key;
                if third(pa) || third(pb) {
                    ctx.stats.beam.coverage_fallbacks += 1;
                    return false;
                }
                match (pa == a_key, pb == b_key) {
                    (true, true) => {}
                    (false, true) => {
                        // The second surface bulges into the first's side by more than PROBE.
                        let Some(sag) =
                            self.sagitta(ctx, s, (x0, y0), mid, nrm, room_a, (b_key, a_key))
                        else {
                            ctx.stats.beam.coverage_fallbacks += 1;
                            return false;
                        };
                        area -= 2.0 / 3.0 * len * sag;
                    }
                    (true, false) => {
                        let Some(sag) =
                            self.sagitta(ctx, s, (x0, y0), mid, -nrm, room_b, (a_key, b_key))
                        else {
                            ctx.stats.beam.coverage_fallbacks += 1;
                            return false;
                        };
                        area += 2.0 / 3.0 * len * sag;
                    }
                    (false, false) => {
                        ctx.stats.beam.coverage_fallbacks += 1;
                        return false;
                    }
                }
            }
        }
        let area = area.clamp(0.0, 1.0);
        let side_colour = |want: Option<Key>| {
            let mut acc = [0.0; 4];
            let mut k = 0.0;
            for x in c.iter().filter(|x| x.key == want) {
                for i in 0..4 {
                    acc[i] += x.color[i];
                }
                k += 1.0;
            }
            acc.map(|v| v / k)
        };
        let b_key = keys[(ends[0].0 + 1) % 4];
        let (ca, cb) = (side_colour(a_key), side_colour(b_key));
        let d = ctx.d;
        let (px, py) = (r.a0 / d, r.b0 / d);
        let acc = &mut s.colour.accum[(py * ctx.tw + px) as usize];
        for i in 0..4 {
            acc[i] = ca[i] * area + cb[i] * (1.0 - area);
        }
        ctx.stats.beam.coverage_pixels += 1;
        true
    }

    /// Where the edge between `ends` (the keys at side `i`'s two corners, in corner order)
    /// crosses side `i` of pixel `r`, from corner `i` (0..1); `None` when a ray on it sees a
    /// third surface. Found once per side and tile.
    fn side_crossing(
        &self,
        ctx: &mut TileCtx,
        s: &mut BeamScratch,
        r: Rect,
        i: usize,
        ends: (Option<Key>, Option<Key>),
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
        let slot = ((lo.1 * s.sides.row + lo.0) * 2 + dir) as usize;
        let (from, to) = if reversed { (ends.1, ends.0) } else { ends };
        let cached = s.sides.slots[slot];
        let at = if cached.stamp == s.sides.stamp {
            cached.at
        } else {
            let (x, y) = (ctx.x0 as f64 + lo.0 as f64, ctx.y0 as f64 + lo.1 as f64);
            let (dx, dy) = if dir == 0 { (1.0, 0.0) } else { (0.0, 1.0) };
            let (mut a, mut b) = (0.0f64, 1.0f64);
            let mut found = true;
            for _ in 0..SIDE_STEPS {
                let m = 0.5 * (a + b);
                let k = self.probe(ctx, s, (x + dx * m, y + dy * m));
                if k == from {
                    a = m;
                } else if k == to {
                    b = m;
                } else {
                    found = false;
                    break;
                }
            }
            let at = if found { 0.5 * (a + b) } else { f64::NAN };
            s.sides.slots[slot] = SideSlot {
                stamp: s.sides.stamp,
                at,
            };
            at
        };
        if at.is_nan() {
            return None;
        }
        Some(if reversed { 1.0 - at } else { at })
    }

    /// How far the edge bulges along `dir` from `mid` (pixel units, within `room`): the probe
    /// at `PROBE` saw `keys.0`, the surface that bulges; bisected to where `keys.1` starts.
    /// `None` when `keys.1` is not found within the pixel, or a third surface is.
    #[allow(clippy::too_many_arguments)]
    fn sagitta(
        &self,
        ctx: &mut TileCtx,
        s: &mut BeamScratch,
        origin: (f64, f64),
        mid: DVec2,
        dir: DVec2,
        room: f64,
        keys: (Option<Key>, Option<Key>),
    ) -> Option<f64> {
        let at = |t: f64| {
            let p = mid + dir * t;
            (origin.0 + p.x, origin.1 + p.y)
        };
        let far = room * (1.0 - 1e-6);
        if self.probe(ctx, s, at(far)) != keys.1 {
            return None;
        }
        let (mut a, mut b) = (PROBE, far);
        for _ in 0..BULGE_STEPS {
            let m = 0.5 * (a + b);
            let k = self.probe(ctx, s, at(m));
            if k == keys.0 {
                a = m;
            } else if k == keys.1 {
                b = m;
            } else {
                return None;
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
        ctx.stats.primary_rays += 1;
        ctx.stats.beam.coverage_rays += 1;
        let tr = self.tr;
        let ray = tr.camera.ray(x, y);
        let h = tr
            .scene
            .trace_masked(&ray, tr.t_near, tr.t_far, &s.pixel.mask)?;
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
    fn probe(&self, ctx: &mut TileCtx, s: &BeamScratch, (x, y): (f64, f64)) -> Option<Key> {
        ctx.stats.primary_rays += 1;
        ctx.stats.beam.coverage_rays += 1;
        let tr = self.tr;
        let ray = tr.camera.ray(x, y);
        tr.scene
            .trace_masked(&ray, tr.t_near, tr.t_far, &s.pixel.mask)
            .map(|h| key_of(&h))
    }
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

/// The area of a polygon (either orientation).
fn shoelace(p: &[DVec2]) -> f64 {
    let mut a = 0.0;
    for i in 0..p.len() {
        let (u, v) = (p[i], p[(i + 1) % p.len()]);
        a += u.x * v.y - v.x * u.y;
    }
    0.5 * a.abs()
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

