//! The beam tracer (`--aa beam`): Hasenfratz & Ghazanfarpour, *Rendering CSG scenes with
//! general antialiasing* (CSG 96), §2, on top of the exact ray tracer.
//!
//! Every root tile ([`super::raster::TILE`] pixels square) is a region with a vision beam
//! ([`super::beam::Beam`]) and a conservative list of the leaves that can meet it. A region
//! is split in four (pixel-aligned while it is larger than a pixel, in halves below) until it
//! is *uniform* or `1/D` pixel wide. Each child's list is its parent's, filtered by the child's
//! beam (the same list when nothing was culled). A region is uniform when its list is empty, or
//! when its four corner rays see the same first surface (leaf, face, side), cross the bare
//! candidates in the same order through the same faces, every candidate crossed by all four
//! (so a candidate in the beam that no corner ray meets, a small object, splits the region),
//! and, for a surface the key light falls on, the light beam from the patch is uniform too
//! (§2.2): fully lit or fully shadowed by what crosses all four shadow rays alike.
//!
//! Pixels (§2.4): rays through pixel and sub-pixel corners, cached per tile on the `1/D`
//! lattice and shared by neighbouring regions; a uniform region of a pixel or more gives each
//! of its pixels the mean of that pixel's corners (traced, but with the light's verdict in
//! place of shadow rays, and with no ray at all where the list is empty); a sub-pixel region
//! adds the mean of its corners weighted by its area. At the finest level an ambiguous region
//! also aims a ray at each candidate no corner ray met, and a shadow ray at each light
//! candidate no corner's shadow ray met, and weights what they see by an estimate of the area
//! the candidate (or its shadow) covers, so that nothing smaller than the finest region
//! vanishes.
//!
//! Occlusion (beyond the paper): when all four corners see the same opaque flat face, a
//! candidate lying wholly behind that face's plane within the beam is dropped.
//!
//! Every tile is a pure function of the scene, the camera, the settings and its position; the
//! image does not depend on the number of threads.

use glam::DVec3;

use super::beam::Beam;
use super::image::Image;
use super::sampler::{SampleScratch, Tracer};
use super::settings::Look;
use super::stats::{MAX_LEVELS, RenderStats};

pub use super::settings::{DEFAULT_FINEST, MAX_FINEST};
pub use super::stats::BeamStats;
use super::ray::{Hit, Ray};
use super::shade::Rgba;
use super::span::Span;
use crate::csg::Primitive;

/// Below the pixel, a corner's shadow ray is traced through the nodes of its surface's light
/// list when the list has at most this many leaves (else through the whole model).
const PIXEL_SHADOW_LIST_MAX: usize = 64;
/// `--debug-subdivision` draws its picture this many times larger than the image.
pub const DEBUG_SCALE: u32 = 4;

/// Why a region was split (the colours of `--debug-subdivision`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SplitReason {
    /// The corners see different surfaces, or cross the candidates differently (red).
    Edge,
    /// A candidate in the beam is met by no corner ray (green).
    SmallObject,
    /// The light beam is not uniform (blue).
    Shadow,
}

/// A split region, in pixel coordinates (for `--debug-subdivision`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Split {
    /// Left, top, right, bottom.
    pub rect: [f64; 4],
    /// Why.
    pub reason: SplitReason,
}

/// The first model surface a corner ray sees.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct Key {
    prim: u32,
    face: u32,
    cut: bool,
}

impl Key {
    /// Stands for every surface in a list of inherited light lists (the tile's).
    const ANY: Key = Key {
        prim: u32::MAX,
        face: u32::MAX,
        cut: false,
    };
}

/// A traced corner of the lattice.
#[derive(Clone, Copy, Debug)]
struct Corner {
    ray: Ray,
    /// Premultiplied colour.
    color: Rgba,
    /// The colour with the key light shadowed (simple corners).
    unlit: Rgba,
    key: Option<Key>,
    /// The colour is the first surface's alone (it is opaque and there are no overlays).
    simple: bool,
    /// The first surface's point and its normal towards the viewer.
    point: DVec3,
    normal: DVec3,
    /// The key light falls on this side of the surface (and shadows are drawn).
    facing: bool,
    /// Facing and not shadowed.
    lit: bool,
}

/// What the region's test says the inside of a uniform region is.
#[derive(Clone, Copy, Debug)]
enum Fill {
    /// Nothing can be there: the background, no ray needed.
    Empty,
    /// Every ray sees this surface; `lit` is the light's verdict when it is known.
    Surface { key: Option<Key>, lit: Option<bool> },
}

/// One crossing of a candidate's surface by a ray.
#[derive(Clone, Copy, Debug)]
struct Event {
    t: f64,
    /// The candidate's position in the list.
    idx: u32,
    face: u32,
    exit: bool,
}

/// A rectangle of the tile's lattice (`D` units per pixel), half-open.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct Rect {
    a0: u32,
    b0: u32,
    a1: u32,
    b1: u32,
}

/// The beam tracer's worker scratch: the point sampler's and the tracer's own.
#[derive(Default)]
pub struct BeamScratch {
    /// The point sampler's (corner rays are shaded by it).
    pub(super) sample: SampleScratch,
    beam: TileState,
}

type Scratch = BeamScratch;

/// Per-worker state of the beam tracer (reset for every tile).
#[derive(Default)]
struct TileState {
    /// For each lattice index: the tile stamp it was traced in and where in `corners`.
    slots: Vec<(u32, u32)>,
    /// The current tile's stamp.
    stamp: u32,
    /// The current tile's traced corners.
    corners: Vec<Corner>,
    /// Candidate lists, a stack: a region's children push theirs after it.
    lists: Vec<u32>,
    /// Accumulated premultiplied colour per pixel of the tile.
    accum: Vec<Rgba>,
    events: [Vec<Event>; 4],
    spans: Vec<Span>,
    crossed: Vec<bool>,
    touched: Vec<u8>,
    unmet: Vec<u32>,
    splits: Vec<Split>,
    /// The sub-pixel regime's pixel: its candidate list (bit `i` of a mask is `pix_list[i]`).
    pix_list: Vec<u32>,
    /// Per point of the pixel's lattice: the stamp it was crossed in, where its crossings of
    /// the pixel's candidates start in `pix_ev`, how many, and which candidates they cross.
    pix_pts: Vec<(u32, u32, u32, u64)>,
    pix_ev: Vec<Event>,
    pix_stamp: u32,
    tmp: Vec<u32>,
    /// Per leaf: 0 not yet known, 1 smaller than a pixel, 2 not (the render's camera).
    small: Vec<u8>,
    /// Per leaf: a lower bound on its thinnest width in the image (pixels; 0 for a leaf that
    /// is not solid and convex), NaN until needed.
    view_widths: Vec<f64>,
    /// Per leaf: the axis (in its own frame) that last separated it from a beam, tried first
    /// on the next one (sibling regions' beams are alike). A hint only: a stale one costs a
    /// test, never a wrong answer.
    axis_hints: Vec<Option<DVec3>>,
    /// The nodes holding the sub-pixel regime's pixel's candidates, and whether its corners
    /// are traced under it.
    pix_mask: super::scene::NodeMask,
    pix_masked: bool,
    /// The pixel's light lists per surface (ranges of `pix_ll`), made when first needed.
    pix_keys: Vec<(Key, usize, usize)>,
    pix_ll: Vec<u32>,
    /// Per candidate of the pixel's list: the stamp its projected box was made in, and it.
    pix_hulls: Vec<(u32, Option<Hull2>)>,
    /// The nodes holding the pixel's light list, per surface: the first `pix_lmask_n` of
    /// `pix_lmasks` are the current pixel's (the rest keep their room for later pixels).
    pix_lmasks: Vec<(Key, super::scene::NodeMask)>,
    pix_lmask_n: usize,
}

/// The tile being rendered.
struct TileCtx {
    /// Its top-left pixel.
    x0: u32,
    y0: u32,
    /// Its size in pixels.
    tw: u32,
    th: u32,
    /// Lattice units per pixel.
    d: u32,
    stats: RenderStats,
}

impl TileCtx {
    fn px(&self, a: u32) -> f64 {
        self.x0 as f64 + a as f64 / self.d as f64
    }
    fn py(&self, b: u32) -> f64 {
        self.y0 as f64 + b as f64 / self.d as f64
    }
    fn index(&self, a: u32, b: u32) -> u32 {
        b * (self.tw * self.d + 1) + a
    }
}

/// Renders one tile with the beam tracer: its pixels row by row, what it counted, and the
/// regions it split when the tracer records them.
pub(super) fn tile(
    tr: &Tracer<'_>,
    d: u32,
    (x0, y0, x1, y1): (u32, u32, u32, u32),
    scratch: &mut Scratch,
) -> (Vec<[u8; 4]>, RenderStats, Vec<Split>) {
    let d = d.clamp(1, MAX_FINEST);
    let mut ctx = TileCtx {
        x0,
        y0,
        tw: x1 - x0,
        th: y1 - y0,
        d,
        stats: RenderStats::default(),
    };
    let bs = &mut scratch.beam;
    bs.corners.clear();
    let lattice = ((ctx.tw * d + 1) * (ctx.th * d + 1)) as usize;
    if bs.slots.len() < lattice {
        bs.slots.resize(lattice, (0, 0));
    }
    // Room for every corner of the lattice, once per worker: the vector never grows mid-tile
    // (growing it copied megabytes into fresh pages).
    if bs.corners.capacity() < lattice {
        bs.corners.reserve_exact(lattice - bs.corners.len());
    }
    bs.stamp = bs.stamp.wrapping_add(1);
    if bs.stamp == 0 {
        bs.slots.fill((0, 0));
        bs.stamp = 1;
    }
    bs.lists.clear();
    // Separating-axis hints start afresh in every tile: a hint can decide a test the full one
    // would not (for a curved leaf), so hints left by another tile would make the image depend
    // on which tiles a worker rendered before.
    bs.axis_hints.clear();
    bs.splits.clear();
    bs.accum.clear();
    bs.accum.resize((ctx.tw * ctx.th) as usize, [0.0; 4]);
    // The root list: every leaf of the model and the overlays that can meet the tile's beam.
    let root = Rect {
        a0: 0,
        b0: 0,
        a1: ctx.tw * d,
        b1: ctx.th * d,
    };
    let beam = tr
        .camera
        .frustum(x0 as f64, y0 as f64, x1 as f64, y1 as f64);
    let nodes = tr
        .scene
        .root()
        .into_iter()
        .chain(tr.scene.background().iter().copied())
        .chain(tr.scene.highlight().iter().copied());
    for n in nodes {
        tr.scene.leaves_in(n, &beam, &mut bs.lists);
    }
    bs.lists.sort_unstable();
    bs.lists.dedup();
    let len = bs.lists.len();
    let bt = BeamTracer { tr };
    // The tile's light list: every surface the tile shows lies in the box of its candidates;
    // what can shadow any of them meets that box swept towards the light.
    let tile_light = bt.tile_light_list(scratch, (0, len));
    bt.region(
        &mut ctx,
        scratch,
        root,
        &beam,
        (0, len),
        None,
        &tile_light,
        false,
        0,
    );
    #[cfg(feature = "replay-floor")]
    replay::tile(tr, &ctx, scratch);
    let out = scratch.beam.accum.iter().map(|c| tr.finish(*c)).collect();
    let splits = std::mem::take(&mut scratch.beam.splits);
    (out, ctx.stats, splits)
}

struct BeamTracer<'t, 'a> {
    tr: &'t Tracer<'a>,
}

/// What a corner ray below the pixel needs to find its pixel's light lists: the inherited
/// lists and the pixel's lattice origin.
type PixelLight<'c> = (&'c [(Key, (usize, usize))], (u32, u32));

/// The uniform test's answer.
enum Verdict {
    Uniform(Fill),
    /// Ambiguous: why, the list the children start from (occlusion may have shortened it),
    /// and the light list when the light beam was what failed.
    Split {
        reason: SplitReason,
        list: (usize, usize),
        /// The list the children start from (without what occlusion dropped).
        kids: (usize, usize),
        light: Option<(usize, usize)>,
    },
}

impl BeamTracer<'_, '_> {
    /// Visits one region: tests it and fills it, or splits it.
    #[allow(clippy::too_many_arguments)]
    fn region(
        &self,
        ctx: &mut TileCtx,
        s: &mut Scratch,
        r: Rect,
        beam: &Beam,
        list: (usize, usize),
        light: Option<(usize, usize)>,
        caches: &[(Key, (usize, usize))],
        geo_ok: bool,
        level: usize,
    ) {
        let given = list;
        if !self.open_region(ctx, s, r, level, (list.1 - list.0) as u64) {
            return;
        }
        let c = self.corners_of(ctx, s, r, None);
        let top = s.beam.lists.len();
        let verdict = self.test(ctx, s, beam, &c, list, light, caches, geo_ok);
        match verdict {
            Verdict::Uniform(fill) => {
                ctx.stats.beam.uniform += 1;
                self.fill(ctx, s, r, Some(&c), fill);
            }
            Verdict::Split {
                reason,
                list,
                kids: kid_list,
                light,
            } => {
                ctx.stats.beam.ambiguous += 1;
                let finest = r.a1 - r.a0 == 1 && r.b1 - r.b0 == 1;
                if finest {
                    ctx.stats.beam.finest_ambiguous += 1;
                    self.finest(ctx, s, r, Some(beam), &c, list, light, reason);
                } else {
                    self.count_split(ctx, s, r, reason);
                    // Children test only the light sub-beams when the light was the reason.
                    let light = if reason == SplitReason::Shadow {
                        light
                    } else {
                        None
                    };
                    // Light lists for the flat faces the corners see, over the whole region,
                    // for the children on them (after those inherited).
                    let mut mine: smallvec::SmallVec<[(Key, (usize, usize)); 8]> =
                        smallvec::SmallVec::from_slice(caches);
                    if reason != SplitReason::Shadow {
                        self.face_light_lists(ctx, s, &c, &mut mine);
                    }
                    let base = s.beam.lists.len();
                    let (kids, count) = children(r, ctx.d);
                    let n = kid_list.1 - kid_list.0;
                    if r.a1 - r.a0 == ctx.d && r.b1 - r.b0 == ctx.d && n <= 64 {
                        // Below the pixel: lists as masks over the pixel's, crossings per point.
                        self.enter_pixel(ctx, s, kid_list, given);
                        let m = if n == 64 { u64::MAX } else { (1u64 << n) - 1 };
                        let shadow_only = reason == SplitReason::Shadow;
                        for &child in &kids[..count] {
                            self.sub(
                                ctx,
                                s,
                                (r.a0, r.b0),
                                child,
                                m,
                                light,
                                &mine,
                                shadow_only,
                                level + 1,
                            );
                            s.beam.lists.truncate(base);
                        }
                        s.beam.pix_masked = false;
                        s.beam.lists.truncate(top);
                        return;
                    }
                    for &child in &kids[..count] {
                        let cb = self.tr.camera.frustum(
                            ctx.px(child.a0),
                            ctx.py(child.b0),
                            ctx.px(child.a1),
                            ctx.py(child.b1),
                        );
                        // Inside a region that was uniform but for its shadow every child is
                        // uniform too: only the light is tested again.
                        let shadow_only = reason == SplitReason::Shadow;
                        let sub = if shadow_only {
                            list
                        } else {
                            self.filter(s, kid_list, &cb)
                        };
                        self.region(
                            ctx,
                            s,
                            child,
                            &cb,
                            sub,
                            light,
                            &mine,
                            shadow_only,
                            level + 1,
                        );
                        s.beam.lists.truncate(base);
                    }
                }
            }
        }
        s.beam.lists.truncate(top);
    }

    /// Counts region `r` (at `level`, with `candidates` in its list); `false` when the list is
    /// empty: nothing can meet the beam, so the region is filled with the background without a
    /// ray.
    fn open_region(
        &self,
        ctx: &mut TileCtx,
        s: &mut Scratch,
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

    /// The four corners of region `r`, traced once per tile. An array literal returned as it
    /// is: each corner is written in place (`map`, or an `Option` around the array, copied
    /// every corner several times through temporaries, a tenth of the render).
    fn corners_of(
        &self,
        ctx: &mut TileCtx,
        s: &mut Scratch,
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

    /// Counts a split of region `r` for `reason`, and records it for `--debug-subdivision`.
    fn count_split(&self, ctx: &mut TileCtx, s: &mut Scratch, r: Rect, reason: SplitReason) {
        match reason {
            SplitReason::Edge => ctx.stats.beam.split_edge += 1,
            SplitReason::SmallObject => ctx.stats.beam.split_small += 1,
            SplitReason::Shadow => ctx.stats.beam.split_shadow += 1,
        }
        if self.tr.record {
            s.beam.splits.push(Split {
                rect: [ctx.px(r.a0), ctx.py(r.b0), ctx.px(r.a1), ctx.py(r.b1)],
                reason,
            });
        }
    }

    /// Makes `list` (a pixel's, at most 64 leaves) the sub-pixel regime's list, with no point
    /// crossed yet.
    fn enter_pixel(
        &self,
        ctx: &TileCtx,
        s: &mut Scratch,
        list: (usize, usize),
        given: (usize, usize),
    ) {
        let bs = &mut s.beam;
        // Corner rays inside the pixel trace only the nodes that hold its candidates (the list
        // it was given, before occlusion: what is hidden behind a face may show through a
        // hole in it).
        bs.pix_masked = !self.tr.overlays;
        if bs.pix_masked {
            self.tr
                .scene
                .mask_leaves(&bs.lists[given.0..given.1], &mut bs.pix_mask);
        }
        bs.pix_list.clear();
        bs.pix_list.extend_from_slice(&bs.lists[list.0..list.1]);
        bs.pix_ev.clear();
        bs.pix_keys.clear();
        bs.pix_lmask_n = 0;
        bs.pix_ll.clear();
        if bs.pix_hulls.len() < 64 {
            bs.pix_hulls.resize(64, (0, None));
        }
        let side = (ctx.d + 1) as usize;
        if bs.pix_pts.len() < side * side {
            bs.pix_pts.resize(side * side, (0, 0, 0, 0));
        }
        bs.pix_stamp = bs.pix_stamp.wrapping_add(1);
        if bs.pix_stamp == 0 {
            bs.pix_pts.fill((0, 0, 0, 0));
            bs.pix_stamp = 1;
        }
    }

    /// A region inside a pixel (the sub-pixel regime): as [`BeamTracer::region`], with the
    /// candidate list a mask `m` over the pixel's list and each lattice point's crossings of
    /// that list found once. A child's mask is its parent's; a candidate no corner crosses is
    /// tested against the child's beam when the child is tested (one a corner ray crosses
    /// meets the beam, so the parent's filter could not have dropped it either).
    #[allow(clippy::too_many_arguments)]
    fn sub(
        &self,
        ctx: &mut TileCtx,
        s: &mut Scratch,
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
        let top = s.beam.lists.len();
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
                        let bs = &mut s.beam;
                        let or = pts.iter().fold(0, |a, &i| a | bs.pix_pts[i].3);
                        let start = bs.lists.len();
                        bs.crossed.clear();
                        for i in bits(finest_m) {
                            bs.lists.push(bs.pix_list[i as usize]);
                            bs.crossed.push(or >> i & 1 == 1);
                        }
                        list = (start, bs.lists.len());
                    }
                    self.finest(ctx, s, r, None, &c, list, light, reason);
                } else {
                    self.count_split(ctx, s, r, reason);
                    let shadow_only = reason == SplitReason::Shadow;
                    let light = if shadow_only { light } else { None };
                    let mine = caches;
                    let base = s.beam.lists.len();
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
                        s.beam.lists.truncate(base);
                    }
                }
            }
        }
        s.beam.lists.truncate(top);
    }

    /// The uniform test of a sub-pixel region ([`BeamTracer::test`] on masks), and the mask
    /// its children start from.
    #[allow(clippy::too_many_arguments)]
    fn sub_test(
        &self,
        ctx: &mut TileCtx,
        s: &mut Scratch,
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
            let far_side = match c[0].key {
                Some(k) if c[0].simple && self.tr.scene.leaf_is_convex(k.prim) => s
                    .beam
                    .pix_list
                    .iter()
                    .position(|&p| p == k.prim)
                    .filter(|&i| m >> i & 1 == 1)
                    .map(|i| (i as u32, !k.cut)),
                _ => None,
            };
            let mut res = self.mask_compare(ctx, s, r, &pts, &mut m, far_side);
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
                    res = self.mask_compare(ctx, s, r, &pts, &mut kept, far_side);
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

    /// A finest region whose four corners agree on the light needs no light test when nothing
    /// that can shadow it is thin: a solid convex leaf at least two finest regions across
    /// (seen on this surface) cannot cast a shadow that slips between the corners, only cut a
    /// sliver off one side, which the finest level colours from its corners (§2.4). Then the
    /// corners' verdict (`Some(lit)`).
    fn wide_shadows_only(
        &self,
        ctx: &mut TileCtx,
        s: &mut Scratch,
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

    /// A lower bound on leaf `p`'s thinnest width in the image, in pixels (its least width
    /// times the fewest pixels per unit at any corner of its box); 0 unless it is solid and
    /// convex. Once per leaf and worker.
    fn view_width(&self, s: &mut Scratch, p: u32) -> f64 {
        let scene = self.tr.scene;
        let n = scene.leaf_count();
        if s.beam.view_widths.len() != n {
            s.beam.view_widths.clear();
            s.beam.view_widths.resize(n, f64::NAN);
        }
        let Some(&w) = s.beam.view_widths.get(p as usize) else {
            return 0.0;
        };
        if !w.is_nan() {
            return w;
        }
        let w = if scene.leaf_is_solid(p) && scene.leaf_is_convex(p) {
            let ppu = scene.leaf_hull_box(p).map_or(0.0, |v| {
                v.iter()
                    .map(|&q| self.pixels_per_unit(q))
                    .fold(f64::INFINITY, f64::min)
            });
            let w = scene.leaf_min_width(p) * ppu;
            if w.is_finite() { w } else { 0.0 }
        } else {
            0.0
        };
        s.beam.view_widths[p as usize] = w;
        w
    }

    /// Whether every leaf of `list` is solid, convex and at least two finest regions across on
    /// the surface the corners see.
    fn all_wide(&self, s: &Scratch, c: &[Corner; 4], d: u32, list: LightSource) -> bool {
        let scene = self.tr.scene;
        // World units per pixel on the surface, at its steepest: across the view, stretched by
        // the surface's slant.
        let slant = c[0].normal.dot(c[0].ray.dir).abs();
        let ppu = self.pixels_per_unit(c[0].point) * slant;
        if !(ppu > 0.0 && ppu.is_finite()) {
            return false;
        }
        // Two finest regions, in world units.
        let need = 2.0 / (d as f64 * ppu);
        list.of(&s.beam.lists, &s.beam.pix_ll).iter().all(|&p| {
            scene.leaf_is_solid(p) && scene.leaf_is_convex(p) && scene.leaf_min_width(p) >= need
        })
    }

    /// The light list a patch on `key`'s surface inside the sub-pixel regime's pixel starts
    /// from, pushed on the stack: one made for that face over the pixel or a larger region,
    /// or else one made once per pixel and surface for every patch of it the pixel can show
    /// (the leaf's box clipped by the pixel's beam, [`BeamTracer::pixel_key_beam`]), from the
    /// inherited one.
    fn pixel_light(
        &self,
        ctx: &mut TileCtx,
        s: &mut Scratch,
        origin: (u32, u32),
        key: Key,
        caches: &[(Key, (usize, usize))],
    ) -> Option<(usize, usize)> {
        match self.pixel_light_source(ctx, s, origin, key, caches)? {
            LightSource::Stack(r) => Some(r),
            LightSource::Pixel(a, b) => {
                let bs = &mut s.beam;
                let start = bs.lists.len();
                let (lists, pix_ll) = (&mut bs.lists, &bs.pix_ll);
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
        s: &mut Scratch,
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
    fn pixel_shadow(
        &self,
        ctx: &mut TileCtx,
        s: &mut Scratch,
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
        let len = list.of(&s.beam.lists, &s.beam.pix_ll).len();
        if len == 0 {
            return Some(true);
        }
        if len > PIXEL_SHADOW_LIST_MAX {
            return None;
        }
        let bs = &mut s.beam;
        let slot = match bs.pix_lmasks[..bs.pix_lmask_n]
            .iter()
            .position(|(k, _)| *k == key)
        {
            Some(i) => i,
            None => {
                let i = bs.pix_lmask_n;
                if bs.pix_lmasks.len() <= i {
                    bs.pix_lmasks.push((key, Default::default()));
                }
                // Light lists are sorted, as `mask_leaves` needs (`Prepared::leaves_in` sorts
                // what it finds; every list after it is filtered from one, in order).
                let l = list.of(&bs.lists, &bs.pix_ll);
                debug_assert!(l.is_sorted(), "light lists are sorted");
                bs.pix_lmasks[i].0 = key;
                tr.scene.mask_leaves(l, &mut bs.pix_lmasks[i].1);
                bs.pix_lmask_n += 1;
                i
            }
        };
        ctx.stats.shadow_rays += 1;
        let shadow = Ray::new(tr.shadow_origin(point, normal), tr.light);
        let mask = &s.beam.pix_lmasks[slot].1;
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

    /// The pixel's light list for `key` in `pix_ll`, made from `base` when first needed.
    fn pixel_light_cached(
        &self,
        ctx: &mut TileCtx,
        s: &mut Scratch,
        origin: (u32, u32),
        key: Key,
        base: Option<(usize, usize)>,
    ) -> Option<(usize, usize)> {
        let found = s
            .beam
            .pix_keys
            .iter()
            .find(|e| e.0 == key)
            .map(|e| (e.1, e.2));
        Some(match found {
            Some(x) => x,
            None => {
                let lb = self.pixel_key_beam(ctx, origin, key)?;
                let mark = s.beam.lists.len();
                let ll = self.light_list(ctx, s, &lb, key, base);
                let bs = &mut s.beam;
                let a = bs.pix_ll.len();
                let (lists, pix_ll) = (&bs.lists, &mut bs.pix_ll);
                pix_ll.extend_from_slice(&lists[ll.0..ll.1]);
                bs.lists.truncate(mark);
                let b = bs.pix_ll.len();
                bs.pix_keys.push((key, a, b));
                (a, b)
            }
        })
    }

    /// The light beam of everything of leaf `key.prim` that the sub-pixel regime's pixel can
    /// show: the parallelepiped holding the leaf ([`Prepared::leaf_hull_box`]) clipped by the
    /// pixel's beam (a convex polytope holding every such patch), swept towards the light.
    ///
    /// [`Prepared::leaf_hull_box`]: super::scene::Prepared::leaf_hull_box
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
        let apex_in =
            matches!(beam.kind, super::beam::BeamKind::Pyramid { apex, .. } if inside_box(apex));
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

    /// The pixel-lattice points of a region's four corners, each crossed with the pixel's
    /// list (once per pixel).
    fn pix_corners(
        &self,
        ctx: &TileCtx,
        s: &mut Scratch,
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
            let bs = &mut s.beam;
            if bs.pix_pts[i].0 == bs.pix_stamp {
                continue;
            }
            let start = bs.pix_ev.len();
            let mut mask = 0u64;
            let ray = &c[k].ray;
            let (t0, t1) = (self.tr.t_near, self.tr.t_far);
            for (j, &p) in bs.pix_list.iter().enumerate() {
                let Some(shape) = self.tr.scene.leaf_shape(p) else {
                    continue;
                };
                bs.spans.clear();
                shape.local_spans_into(ray, &mut bs.spans);
                for sp in &bs.spans {
                    for (h, exit) in [(sp.enter, false), (sp.exit, true)] {
                        if h.t > t0 && h.t < t1 {
                            bs.pix_ev.push(Event {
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
            canonical_order(&mut bs.pix_ev[start..]);
            bs.pix_pts[i] = (
                bs.pix_stamp,
                start as u32,
                (bs.pix_ev.len() - start) as u32,
                mask,
            );
        }
        out
    }

    /// [`BeamTracer::compare`] for the four points `pts` of the pixel lattice and the mask
    /// `m`; a candidate no ray crosses is first tested against the region's beam (and dropped
    /// from `m`, with what is subtracted only from dropped leaves, when it misses).
    fn mask_compare(
        &self,
        ctx: &TileCtx,
        s: &mut Scratch,
        r: Rect,
        pts: &[usize; 4],
        m: &mut u64,
        far_side: Option<(u32, bool)>,
    ) -> Crossing {
        let finest = r.a1 - r.a0 == 1 && r.b1 - r.b0 == 1;
        let masks = pts.map(|i| s.beam.pix_pts[i].3);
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
                    self.view_width(s, s.beam.pix_list[i as usize]) >= need
                };
                // First in the image: the candidate's projected box misses the region.
                let misses = wide
                    || match self.pix_hull(s, i) {
                        Some(h) if h.misses_rect(x0, y0, x1, y1) => true,
                        _ => {
                            let b =
                                beam.get_or_insert_with(|| self.tr.camera.frustum(x0, y0, x1, y1));
                            self.size_hints(s);
                            let p = s.beam.pix_list[i as usize];
                            scene.leaf_misses_hinted(p, b, &mut s.beam.axis_hints[p as usize])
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
        let and = masks.iter().fold(u64::MAX, |a, &b| a & b);
        if *m & !and != 0 {
            return Crossing::Differ;
        }
        let m = *m;
        let bs = &s.beam;
        let seq = |k: usize| {
            let (_, start, len, _) = bs.pix_pts[pts[k]];
            bs.pix_ev[start as usize..(start + len) as usize]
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
    fn pix_hull(&self, s: &mut Scratch, i: u32) -> Option<Hull2> {
        let bs = &mut s.beam;
        let slot = bs.pix_hulls[i as usize];
        if slot.0 == bs.pix_stamp {
            return slot.1;
        }
        let cam = self.tr.camera;
        let perspective = cam.projection() == super::camera::Projection::Perspective;
        let size = self.tr.size;
        let h = self
            .tr
            .scene
            .leaf_hull_box(bs.pix_list[i as usize])
            .and_then(|v| {
                if perspective && v.iter().any(|&p| !(-cam.to_eye(p).z > 1e-9 * size)) {
                    return None;
                }
                Hull2::of(&v.map(|p| cam.project(p)))
            });
        bs.pix_hulls[i as usize] = (bs.pix_stamp, h);
        h
    }

    /// Drops from `m` the subtracted leaves none of whose minuend's leaves is left in it.
    fn prune_mask(&self, s: &mut Scratch, m: &mut u64) {
        let bs = &mut s.beam;
        let mut tmp = std::mem::take(&mut bs.tmp);
        tmp.clear();
        tmp.extend(bits(*m).map(|i| bs.pix_list[i as usize]));
        let before = tmp.len();
        self.tr.scene.prune_subtracted(&mut tmp, 0, None);
        if tmp.len() != before {
            let mut kept = 0u64;
            let mut j = 0;
            for i in bits(*m) {
                if j < tmp.len() && tmp[j] == bs.pix_list[i as usize] {
                    kept |= 1 << i;
                    j += 1;
                }
            }
            *m = kept;
        }
        bs.tmp = tmp;
    }

    /// [`BeamTracer::occlude`] on a mask.
    fn mask_occlude(
        &self,
        ctx: &mut TileCtx,
        s: &mut Scratch,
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
            let p = s.beam.pix_list[i as usize];
            if p != keep && hulls.hides(scene, p) {
                kept &= !(1 << i);
                ctx.stats.beam.occluded += 1;
            }
        }
        kept
    }

    /// Fig. 2 (a)–(c): the four first surfaces differ (different objects, faces or sides), or
    /// another face of the one they all see may show between them.
    fn corners_differ(&self, c: &[Corner; 4]) -> bool {
        c.iter()
            .any(|x| x.key != c[0].key || x.simple != c[0].simple)
            || self.cap_may_show(c)
    }

    /// The four corners see a frustum's side, and one of its caps may show between them
    /// ([`Prepared::cap_may_show`]): Fig. 2's "same face" at the corners does not hold inside.
    ///
    /// [`Prepared::cap_may_show`]: super::scene::Prepared::cap_may_show
    fn cap_may_show(&self, c: &[Corner; 4]) -> bool {
        let Some(k) = c[0].key else {
            return false;
        };
        if k.face != 0 {
            return false;
        }
        let cam = self.tr.camera;
        let eye = (cam.projection() == super::camera::Projection::Perspective).then(|| cam.eye());
        self.tr
            .scene
            .cap_may_show(k.prim, k.cut, &c.map(|x| x.ray), eye)
    }

    /// The part of `beam` in front of what the four corners see (see
    /// [`BeamTracer::occluder`]), if it can hide anything.
    fn occlusion_hulls(
        &self,
        beam: &Beam,
        c: &[Corner; 4],
        keep: u32,
    ) -> Option<OcclusionHulls> {
        let (n, d, far) = self.occluder(c, keep)?;
        let near = c.map(|x| x.ray.at(self.tr.t_near));
        Some(OcclusionHulls::new(
            beam,
            near,
            far,
            n,
            d,
            1e-7 * self.tr.size,
        ))
    }

    /// Whether the surface `k` can hide candidates (see [`BeamTracer::occluder`]).
    fn occludes(&self, k: Key) -> bool {
        let scene = self.tr.scene;
        scene.face_is_planar(k.prim, k.face) || (!k.cut && scene.leaf_is_convex(k.prim))
    }

    /// The plane in front of which the opaque surface all four corners see (of leaf `prim`)
    /// hides the region's beam: `(n, d, far)`, "in front" being `n · x >= d`, and `far` the
    /// corner rays where they reach the plane.
    /// - A flat face: its own plane, through the corners' hits.
    /// - The outside of a convex leaf: the plane across the view at the deepest of the four
    ///   hits. Every ray of the region meets the leaf (its view from the eye is convex), and
    ///   the depth of its near side is largest at a corner (under the perspective map, which
    ///   keeps convexity, the near side's inverse depth is a concave function over the
    ///   image), so what lies wholly beyond that plane is behind the leaf's near side.
    fn occluder(&self, c: &[Corner; 4], prim: u32) -> Option<(DVec3, f64, [DVec3; 4])> {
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
            return Some((n, d, c.map(|x| x.point)));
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
        Some((-g / len, (z0 - zmax) / len, far))
    }

    /// The candidates of `list` that can meet `beam`, pushed as a new list (or `list` itself
    /// when nothing was culled).
    fn filter(&self, s: &mut Scratch, list: (usize, usize), beam: &Beam) -> (usize, usize) {
        let scene = self.tr.scene;
        sublist(
            s,
            list,
            |p| !scene.leaf_misses(p, beam),
            |l, start| scene.prune_subtracted(l, start, None),
        )
    }

    /// The corner at lattice point `(a, b)`, traced once per tile.
    fn corner(
        &self,
        ctx: &mut TileCtx,
        s: &mut Scratch,
        a: u32,
        b: u32,
        fill: Option<Fill>,
        pixel: Option<PixelLight<'_>>,
    ) -> Corner {
        let id = ctx.index(a, b) as usize;
        let (stamp, at) = s.beam.slots[id];
        if stamp == s.beam.stamp {
            return s.beam.corners[at as usize];
        }
        let tr = self.tr;
        let (px, py) = (ctx.px(a), ctx.py(b));
        ctx.stats.primary_rays += 1;
        let ray = tr.camera.ray(px, py);
        // Inside a uniform region every ray sees the region's surface first: intersect that
        // convex leaf alone (the full trace only if its face does not come out).
        let known = match fill {
            Some(Fill::Surface { key: Some(k), .. }) if !tr.overlays => self.on_leaf(&ray, k),
            _ => None,
        };
        let mask = if s.beam.pix_masked {
            &s.beam.pix_mask
        } else {
            &s.sample.mask
        };
        let first = match known {
            Some(h) => Some(h),
            None => tr.scene.trace_masked(&ray, tr.t_near, tr.t_far, mask),
        };
        // The pixel's mask traces what the tile's does (its list is conservative).
        debug_assert!(
            !s.beam.pix_masked || known.is_some() || {
                let full = tr.scene.trace_masked(&ray, tr.t_near, tr.t_far, &s.sample.mask);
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
        s.beam.slots[id] = (s.beam.stamp, s.beam.corners.len() as u32);
        s.beam.corners.push(c);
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

    /// The uniform test (Fig. 2), occlusion and the light test.
    #[allow(clippy::too_many_arguments)]
    fn test(
        &self,
        ctx: &mut TileCtx,
        s: &mut Scratch,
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
            list = self.occlude(ctx, s, beam, c, list, k.prim);
        }
        // Fig. 2 (d)–(f): along each corner ray, the bare candidates' crossings.
        let (t0, t1) = (self.tr.t_near, self.tr.t_far);
        let rays = c.map(|x| x.ray);
        if !geo_ok {
            // The visible leaf's far side (behind the opaque surface all four corners see) is not
            // compared face by face: a cube's back edges or a cylinder's exit through cap or side
            // are no edges of the image.
            let far_side = match c[0].key {
                Some(k) if c[0].simple && self.tr.scene.leaf_is_convex(k.prim) => s.beam.lists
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
            match self.compare(s, &rays, list, t0, t1, false, far_side) {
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
    fn light_verdict(
        &self,
        ctx: &mut TileCtx,
        s: &mut Scratch,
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

    /// The light list of a whole tile (see [`tile`]), as the inherited list of every face
    /// (`Key::ANY`); none when shadows are off or the list would be long (then the model's
    /// tree, with its BVHs, is the faster start).
    fn tile_light_list(
        &self,
        s: &mut Scratch,
        list: (usize, usize),
    ) -> smallvec::SmallVec<[(Key, (usize, usize)); 8]> {
        let tr = self.tr;
        let mut out = smallvec::SmallVec::new();
        if !(tr.settings.shadows && tr.settings.look == Look::Shaded)
            || list.0 == list.1
        {
            return out;
        }
        let mut b = crate::csg::Aabb::EMPTY;
        for k in list.0..list.1 {
            if let Some(l) = tr.scene.leaf(s.beam.lists[k]) {
                b = b.union(l.bounds);
            }
        }
        if b.is_empty() || !(b.min.is_finite() && b.max.is_finite()) {
            return out;
        }
        let l = tr.light;
        let (u, v) = l.any_orthonormal_pair();
        let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
        for i in 0..8 {
            let p = DVec3::new(
                if i & 1 == 0 { b.min.x } else { b.max.x },
                if i & 2 == 0 { b.min.y } else { b.max.y },
                if i & 4 == 0 { b.min.z } else { b.max.z },
            );
            for (j, a) in [u, v, l].iter().enumerate() {
                lo[j] = lo[j].min(a.dot(p));
                hi[j] = hi[j].max(a.dot(p));
            }
        }
        let pad = 1e-7 * tr.size;
        let base = lo[2] - pad;
        let at = |a: f64, c: f64| u * a + v * c + l * base;
        let (a0, a1, b0, b1) = (lo[0] - pad, hi[0] + pad, lo[1] - pad, hi[1] + pad);
        let lb =
            Beam::from_parallel_forward([at(a0, b0), at(a1, b0), at(a1, b1), at(a0, b1)], l);
        let start = s.beam.lists.len();
        if let Some(root) = tr.scene.root() {
            tr.scene.leaves_in(root, &lb, &mut s.beam.lists);
        }
        if s.beam.lists.len() - start > 256 {
            s.beam.lists.truncate(start);
            return out;
        }
        out.push((Key::ANY, (start, s.beam.lists.len())));
        out
    }

    /// For each flat face a corner of this region sees (lit side, simple), the light list of
    /// the face's plane within the region's beam: a patch on that face in any sub-region lies
    /// in it. Appended to `out` (later entries win).
    fn face_light_lists(
        &self,
        ctx: &mut TileCtx,
        s: &mut Scratch,
        c: &[Corner; 4],
        out: &mut smallvec::SmallVec<[(Key, (usize, usize)); 8]>,
    ) {
        let tr = self.tr;
        if !(tr.settings.shadows && tr.settings.look == Look::Shaded) {
            return;
        }
        let mut done: smallvec::SmallVec<[Key; 4]> = smallvec::SmallVec::new();
        for x in c {
            let Some(k) = x.key else { continue };
            if !x.simple
                || !x.facing
                || done.contains(&k)
                || !tr.scene.face_is_planar(k.prim, k.face)
            {
                continue;
            }
            done.push(k);
            let (n, d) = (x.normal, x.normal.dot(x.point));
            let mut pts = [DVec3::ZERO; 4];
            let mut ok = true;
            for (i, y) in c.iter().enumerate() {
                let den = n.dot(y.ray.dir);
                let t = (d - n.dot(y.ray.origin)) / den;
                if !(den.abs() > 1e-300 && t > tr.t_near && t.is_finite()) {
                    ok = false;
                    break;
                }
                pts[i] = y.ray.at(t);
            }
            if !ok {
                continue;
            }
            let base = inherited_light(out, k).map(|(_, r)| r);
            let lb = self.light_beam(&pts, k, false);
            let ll = self.light_list(ctx, s, &lb, k, base);
            out.push((k, ll));
        }
    }

    /// Drops from `list` the candidates (other than `keep`) wholly behind the plane of the
    /// face the four corners see, within `beam`.
    fn occlude(
        &self,
        ctx: &mut TileCtx,
        s: &mut Scratch,
        beam: &Beam,
        c: &[Corner; 4],
        list: (usize, usize),
        keep: u32,
    ) -> (usize, usize) {
        let Some(hulls) = self.occlusion_hulls(beam, c, keep) else {
            return list;
        };
        let scene = self.tr.scene;
        let kept = sublist(s, list, |p| p == keep || !hulls.hides(scene, p), |_, _| {});
        ctx.stats.beam.occluded += ((list.1 - list.0) - (kept.1 - kept.0)) as u64;
        kept
    }

    /// Compares the crossings of the candidates in `list` along the four rays within
    /// `(t0, t1)`. With `touch` (shadow rays, which start on a surface), a candidate that
    /// holds a ray's origin (within `t0`) counts as met by that ray, and one that holds all
    /// four origins as met by all: a convex leaf the patch lies on, which a ray leaving the
    /// surface leaves at once.
    #[allow(clippy::too_many_arguments)]
    fn compare(
        &self,
        s: &mut Scratch,
        rays: &[Ray; 4],
        list: (usize, usize),
        t0: f64,
        t1: f64,
        touch: bool,
        far_side: Option<(u32, bool)>,
    ) -> Crossing {
        let n = list.1 - list.0;
        let bs = &mut s.beam;
        bs.touched.clear();
        bs.touched.resize(n, 0);
        for (k, ray) in rays.iter().enumerate() {
            let mut ev = std::mem::take(&mut bs.events[k]);
            ev.clear();
            for (i, &p) in bs.lists[list.0..list.1].iter().enumerate() {
                let Some(shape) = self.tr.scene.leaf_shape(p) else {
                    continue;
                };
                bs.spans.clear();
                shape.local_spans_into(ray, &mut bs.spans);
                if touch
                    && bs
                        .spans
                        .iter()
                        .any(|sp| sp.enter.t <= t0 && sp.exit.t >= -t0)
                {
                    bs.touched[i] += 1;
                }
                for sp in &bs.spans {
                    for (b, exit) in [(sp.enter, false), (sp.exit, true)] {
                        if b.t > t0 && b.t < t1 {
                            ev.push(Event {
                                t: b.t,
                                idx: i as u32,
                                face: b.face,
                                exit,
                            });
                        }
                        if sp.is_surface() {
                            break;
                        }
                    }
                }
            }
            canonical_order(&mut ev);
            bs.events[k] = ev;
        }
        bs.crossed.clear();
        bs.crossed.extend(bs.touched.iter().map(|&t| t == 4));
        for ev in &bs.events {
            for e in ev {
                bs.crossed[e.idx as usize] = true;
            }
        }
        if bs.crossed.iter().any(|x| !x) {
            return Crossing::Unmet;
        }
        // `far_side`: the crossings of one leaf on one side (its exit, or its entry) whose face
        // does not matter (the visible leaf's side behind the visible point); their place in
        // the order still does.
        let loose = |e: &Event| far_side.is_some_and(|(p, exit)| e.idx == p && e.exit == exit);
        let same = |a: &[Event], b: &[Event]| {
            a.len() == b.len()
                && a.iter().zip(b).all(|(x, y)| {
                    x.idx == y.idx && x.exit == y.exit && (x.face == y.face || loose(x))
                })
        };
        let ev = &bs.events;
        if !(1..4).all(|k| same(&ev[0], &ev[k])) {
            return Crossing::Differ;
        }
        // Every candidate crossed by all four rays: the first ray crosses all of them (or all
        // four hold it).
        for (c, &t) in bs.crossed.iter_mut().zip(&bs.touched) {
            *c = t == 4;
        }
        for e in &ev[0] {
            bs.crossed[e.idx as usize] = true;
        }
        if bs.crossed.iter().any(|x| !x) {
            Crossing::Unmet
        } else {
            Crossing::Same
        }
    }

    /// The four corners see the outside of a convex leaf, all from the light's side.
    fn dome(&self, c: &[Corner; 4], key: Key) -> bool {
        !key.cut && self.tr.scene.leaf_is_convex(key.prim) && c.iter().all(|x| x.facing)
    }

    /// Shadow-ray crossings this close to the origin are the receiving surface's own.
    fn origin_eps(&self) -> f64 {
        1e-6 * self.tr.size
    }

    /// The light beam of a patch whose four corners see the same surface (§2.2, Figs. 4–5):
    /// `Ok(lit)` when it is uniform, else the light list for the children.
    fn light_test(
        &self,
        ctx: &mut TileCtx,
        s: &mut Scratch,
        c: &[Corner; 4],
        key: Key,
        parent: Option<(usize, usize)>,
    ) -> Result<bool, (usize, usize)> {
        let mut lb = None;
        let ll = match parent {
            // Nothing could shadow the larger patch this one lies in.
            Some(pl) if pl.0 == pl.1 => pl,
            _ => {
                let (b, rise) = self.light_beam_rise(&c.map(|x| x.point), key, self.dome(c, key));
                let ll = self.light_list(ctx, s, &b, key, parent);
                lb = Some((b, rise));
                ll
            }
        };
        // The terminator (where the light grazes the surface) is the edge of its own shadow:
        // the shading has a kink there that the corners' mean does not follow.
        if c.iter().any(|x| x.facing != c[0].facing) {
            return Err(ll);
        }
        let mut facing = c.iter().filter(|x| x.facing);
        let lit = facing.next().is_some_and(|x| x.lit);
        if facing.any(|x| x.lit != lit) {
            return Err(ll);
        }
        if ll.0 == ll.1 {
            // Nothing can shadow the patch.
            return if lit { Ok(true) } else { Err(ll) };
        }
        let rays = c.map(|x| Ray::new(self.tr.shadow_origin(x.point, x.normal), self.tr.light));
        if let Crossing::Same =
            self.compare(s, &rays, ll, self.origin_eps(), f64::INFINITY, true, None)
        {
            return Ok(lit);
        }
        // Full shadow: a convex leaf wholly in the model that the light beam's four edge rays
        // all cross above the patch. By convexity every ray of the beam crosses it there, so
        // the whole patch is shadowed, whatever else lies beyond.
        if let Some((b, rise)) = &lb
            && let super::beam::BeamKind::HalfPrism { corners, dir } = b.kind
            && c.iter().all(|x| !x.facing || !x.lit)
        {
            let scene = self.tr.scene;
            let covered = s.beam.lists[ll.0..ll.1].iter().any(|&p| {
                scene.leaf_is_solid(p)
                    && scene.leaf_is_convex(p)
                    && scene.leaf_shape(p).is_some_and(|sh| {
                        corners.iter().all(|&o| {
                            sh.local_spans(&Ray::new(o, dir))
                                .iter()
                                .any(|sp| sp.enter.t >= *rise && sp.exit.t > sp.enter.t)
                        })
                    })
            });
            if covered {
                return Ok(false);
            }
        }
        Err(ll)
    }

    /// The leaves that can shadow a patch on `key`'s surface from the light beam `lb`: those
    /// of `base` (a larger patch's list) or of the whole model that meet it, without the
    /// receiver when it is convex and what is subtracted only from it. Pushed as a new list.
    fn light_list(
        &self,
        ctx: &mut TileCtx,
        s: &mut Scratch,
        lb: &Beam,
        key: Key,
        base: Option<(usize, usize)>,
    ) -> (usize, usize) {
        ctx.stats.beam.light_beams += 1;
        let start = s.beam.lists.len();
        match base {
            Some(pl) => {
                let scene = self.tr.scene;
                self.size_hints(s);
                for k in pl.0..pl.1 {
                    let p = s.beam.lists[k];
                    let bs = &mut s.beam;
                    if !scene.leaf_misses_hinted(p, lb, &mut bs.axis_hints[p as usize]) {
                        bs.lists.push(p);
                    }
                }
            }
            None => {
                if let Some(root) = self.tr.scene.root() {
                    self.tr.scene.leaves_in(root, lb, &mut s.beam.lists);
                }
            }
        }
        // A convex leaf does not shadow its own outside (a shadow ray leaving it never meets
        // it again); the inside of a subtracted one (a cut wall) it can bound.
        let receiver = (self.tr.scene.leaf_is_convex(key.prim) && !key.cut).then_some(key.prim);
        if let Some(r) = receiver {
            let mut w = start;
            for k in start..s.beam.lists.len() {
                if s.beam.lists[k] != r {
                    s.beam.lists[w] = s.beam.lists[k];
                    w += 1;
                }
            }
            s.beam.lists.truncate(w);
        }
        // What is subtracted only from the receiver (or from nothing here) casts no shadow.
        self.tr
            .scene
            .prune_subtracted(&mut s.beam.lists, start, receiver);
        let ll = (start, s.beam.lists.len());
        ctx.stats.beam.light_candidates += (ll.1 - ll.0) as u64;
        ll
    }

    /// The light beam of the patch the four corners see: parallel rays towards the key light
    /// through a rectangle (across the light) holding the corners' hit points, closed by a base
    /// plane across the light just below the patch. Flat faces get a tight beam; curved ones
    /// a quarter of the patch's size more all round and half its size below, for the patch's
    /// bulge between its corners.
    fn light_beam(&self, c: &[DVec3; 4], key: Key, dome: bool) -> Beam {
        self.light_beam_rise(c, key, dome).0
    }

    /// [`BeamTracer::light_beam`], and how far above its base (along the light) the patch
    /// certainly ends.
    fn light_beam_rise(&self, c: &[DVec3; 4], key: Key, dome: bool) -> (Beam, f64) {
        let l = self.tr.light;
        let (u, v) = l.any_orthonormal_pair();
        let mut lo = [f64::INFINITY; 3];
        let mut hi = [f64::NEG_INFINITY; 3];
        for x in c {
            for (i, a) in [u, v, l].iter().enumerate() {
                let t = a.dot(*x);
                lo[i] = lo[i].min(t);
                hi[i] = hi[i].max(t);
            }
        }
        let ext = (hi[0] - lo[0]).max(hi[1] - lo[1]).max(hi[2] - lo[2]);
        let planar = self.tr.scene.face_is_planar(key.prim, key.face);
        let tiny = 1e-7 * self.tr.size;
        let (grow, below) = if planar {
            (0.02 * ext + tiny, tiny)
        } else if dome {
            // The lit side of a convex leaf bulges towards the light between its corners: its
            // lowest point (along the light) is a corner's.
            (0.25 * ext + tiny, tiny)
        } else {
            (0.25 * ext + tiny, 0.5 * ext + tiny)
        };
        let base = lo[2] - below;
        let at = |a: f64, b: f64| u * a + v * b + l * base;
        let (a0, a1, b0, b1) = (lo[0] - grow, hi[0] + grow, lo[1] - grow, hi[1] + grow);
        // A dome's middle may rise above its corners: by at most its grown size.
        let rise = hi[2] - base + if planar { tiny } else { grow };
        (
            Beam::from_parallel_forward([at(a0, b0), at(a1, b0), at(a1, b1), at(a0, b1)], l),
            rise,
        )
    }

    /// Colours a uniform region.
    fn fill(
        &self,
        ctx: &mut TileCtx,
        s: &mut Scratch,
        r: Rect,
        c: Option<&[Corner; 4]>,
        fill: Fill,
    ) {
        let d = ctx.d;
        if r.a1 - r.a0 < d || r.b1 - r.b0 < d {
            // A sub-pixel region: its corners' mean, weighted by its area.
            let col = match (fill, c) {
                (Fill::Empty, _) | (_, None) => self.tr.background,
                (_, Some(c)) => mean(c.iter().map(|x| x.color)),
            };
            let wgt = ((r.a1 - r.a0) * (r.b1 - r.b0)) as f64 / (d * d) as f64;
            let (px, py) = (r.a0 / d, r.b0 / d);
            let acc = &mut s.beam.accum[(py * ctx.tw + px) as usize];
            for i in 0..4 {
                acc[i] += col[i] * wgt;
            }
            return;
        }
        // A pixel or more: each pixel the mean of its four corners.
        for py in r.b0 / d..r.b1 / d {
            for px in r.a0 / d..r.a1 / d {
                let col = match fill {
                    Fill::Empty => self.tr.background,
                    Fill::Surface { .. } => {
                        let (a, b) = (px * d, py * d);
                        let k = [(a, b), (a + d, b), (a + d, b + d), (a, b + d)]
                            .map(|(a, b)| self.corner(ctx, s, a, b, Some(fill), None).color);
                        mean(k.into_iter())
                    }
                };
                s.beam.accum[(py * ctx.tw + px) as usize] = col;
            }
        }
    }

    /// Colours an ambiguous region of the finest level: its corners' mean, with what rays
    /// aimed at the candidates (or shadow casters) no corner ray met see, weighted by the area
    /// they are estimated to cover.
    #[allow(clippy::too_many_arguments)]
    fn finest(
        &self,
        ctx: &mut TileCtx,
        s: &mut Scratch,
        r: Rect,
        beam: Option<&Beam>,
        c: &[Corner; 4],
        list: (usize, usize),
        light: Option<(usize, usize)>,
        reason: SplitReason,
    ) {
        let d = ctx.d;
        let mut col = mean(c.iter().map(|x| x.color));
        let region_area = 1.0 / (d * d) as f64; // in square pixels
        // Corners that disagree about a small object (under a pixel across): its disc may sit
        // around one lattice point, seen by one corner of each cell it touches; the cell's
        // centre is a fifth sample, so that its area is not halved and it cannot vanish.
        let small = c.map(|x| x.key.is_some_and(|k| self.is_small_cached(s, k.prim)));
        if reason == SplitReason::Edge
            && c.iter().any(|x| x.key != c[0].key)
            && small.iter().any(|&b| b)
        {
            ctx.stats.beam.extra_rays += 1;
            let (cx, cy) = (
                0.5 * (ctx.px(r.a0) + ctx.px(r.a1)),
                0.5 * (ctx.py(r.b0) + ctx.py(r.b1)),
            );
            let centre = self.tr.sample(cx, cy, &mut s.sample, &mut ctx.stats);
            // The colour without the small object: the corners that do not see one.
            let others: smallvec::SmallVec<[Rgba; 4]> = c
                .iter()
                .zip(small)
                .filter(|(_, small)| !small)
                .map(|(x, _)| x.color)
                .collect();
            for i in 0..4 {
                col[i] = (col[i] * 4.0 + centre[i]) / 5.0;
            }
            if !others.is_empty() {
                let base = mean(others.into_iter());
                col = visible(base, col, region_area);
            }
        }
        if reason == SplitReason::SmallObject {
            // Which candidates no corner ray crossed: `test` returned right after the
            // `compare` that found them, on this same list, so `s.beam.crossed` still says.
            let mut unmet = std::mem::take(&mut s.beam.unmet);
            unmet.clear();
            unmet.extend(
                (list.0..list.1)
                    .filter(|&k| !s.beam.crossed[k - list.0])
                    .map(|k| s.beam.lists[k]),
            );
            let owned;
            let beam = match beam {
                Some(b) => b,
                None => {
                    owned = self.tr.camera.frustum(
                        ctx.px(r.a0),
                        ctx.py(r.b0),
                        ctx.px(r.a1),
                        ctx.py(r.b1),
                    );
                    &owned
                }
            };
            let mut total = 0.0;
            let mut add = [0.0; 4];
            for &p in &unmet {
                let Some((point, r_w, len_w)) = self.core(p, beam) else {
                    continue;
                };
                let (qx, qy) = self.tr.camera.project(point);
                let (x0, y0, x1, y1) = (ctx.px(r.a0), ctx.py(r.b0), ctx.px(r.a1), ctx.py(r.b1));
                let (qx, qy) = (qx.clamp(x0, x1), qy.clamp(y0, y1));
                if !(qx.is_finite() && qy.is_finite()) {
                    continue;
                }
                ctx.stats.beam.extra_rays += 1;
                // Only what the aimed ray shows is there: it must cross the candidate.
                let ray = self.tr.camera.ray(qx, qy);
                let crosses = self.tr.scene.leaf_shape(p).is_some_and(|sh| {
                    sh.local_spans(&ray)
                        .iter()
                        .any(|sp| sp.exit.t > self.tr.t_near && sp.enter.t < self.tr.t_far)
                });
                if !crosses {
                    continue;
                }
                // Its share of the region: the projected area of something smaller than the
                // region; a larger thing that meets no corner passes through with a sliver of
                // itself, counted as one sample of five.
                let px_per = self.pixels_per_unit(point);
                let (rp, lp) = (r_w * px_per, len_w * px_per);
                let side = 1.0 / d as f64;
                let seen = self.tr.sample(qx, qy, &mut s.sample, &mut ctx.stats);
                let w = if 2.0 * rp >= side {
                    0.2
                } else {
                    let cover = if lp > 0.0 {
                        2.0 * rp * lp.min(side * std::f64::consts::SQRT_2)
                    } else {
                        std::f64::consts::PI * rp * rp
                    };
                    // At least enough to move the pixel by one level: a found object shows.
                    let contrast = (0..3).map(|i| (seen[i] - col[i]).abs()).fold(0.0, f64::max);
                    let floor = if contrast > 0.0 {
                        VISIBLE / (region_area * contrast)
                    } else {
                        0.0
                    };
                    (cover / region_area).max(floor).clamp(0.0, 1.0)
                };
                for i in 0..4 {
                    add[i] += seen[i] * w;
                }
                total += w;
            }
            s.beam.unmet = unmet;
            if total > 0.0 {
                let keep = (1.0 - total).max(0.0);
                let norm = if total > 1.0 { 1.0 / total } else { 1.0 };
                for i in 0..4 {
                    col[i] = col[i] * keep + add[i] * norm;
                }
            }
        } else if reason == SplitReason::Shadow
            && let Some(ll) = light
        {
            col = self.small_shadows(ctx, s, c, ll, col);
        }
        let (px, py) = (r.a0 / d, r.b0 / d);
        let acc = &mut s.beam.accum[(py * ctx.tw + px) as usize];
        for i in 0..4 {
            acc[i] += col[i] * region_area;
        }
    }

    /// The colour of a finest patch with the shadows of the light candidates that no corner's
    /// shadow ray met: a shadow ray aimed at each, from the patch point below it, and the
    /// caster's cross-section as the shadowed share of the patch.
    fn small_shadows(
        &self,
        ctx: &mut TileCtx,
        s: &mut Scratch,
        c: &[Corner; 4],
        ll: (usize, usize),
        col: Rgba,
    ) -> Rgba {
        let tr = self.tr;
        let l = tr.light;
        let rays = c.map(|x| Ray::new(tr.shadow_origin(x.point, x.normal), l));
        let _ = self.compare(s, &rays, ll, self.origin_eps(), f64::INFINITY, true, None);
        let unmet: smallvec::SmallVec<[u32; 8]> = (ll.0..ll.1)
            .filter(|&k| !s.beam.crossed[k - ll.0])
            .map(|k| s.beam.lists[k])
            .collect();
        if unmet.is_empty() {
            return col;
        }
        let p0 = c.iter().map(|x| x.point).sum::<DVec3>() / 4.0;
        let n0 = c
            .iter()
            .map(|x| x.normal)
            .sum::<DVec3>()
            .normalize_or_zero();
        let ln = l.dot(n0);
        if !(ln > 1e-6) {
            return col;
        }
        // The patch across the light: its rectangle and area.
        let (u, v) = l.any_orthonormal_pair();
        let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        for x in c {
            for (i, a) in [u, v].iter().enumerate() {
                lo[i] = lo[i].min(a.dot(x.point));
                hi[i] = hi[i].max(a.dot(x.point));
            }
        }
        // The patch's area seen from the light (its corners' quad, projected).
        let q = c.map(|x| (u.dot(x.point), v.dot(x.point)));
        let mut area = 0.0;
        for i in 0..4 {
            let (a, b) = (q[i], q[(i + 1) % 4]);
            area += a.0 * b.1 - b.0 * a.1;
        }
        let area = (area.abs() * 0.5).max(1e-300);
        let key = c[0].key.unwrap_or(Key {
            prim: 0,
            face: 0,
            cut: false,
        });
        let lb = self.light_beam(&c.map(|x| x.point), key, self.dome(c, key));
        let unlit = mean(c.iter().map(|x| x.unlit));
        let mut shadowed = 0.0;
        for p in unmet {
            let Some((point, r_w, len_w)) = self.core(p, &lb) else {
                continue;
            };
            // The patch point whose shadow ray passes through the caster's core.
            let mut o = point - l * ((point - p0).dot(n0) / ln);
            let (a, b) = (u.dot(o), v.dot(o));
            let (ca, cb) = (a.clamp(lo[0], hi[0]), b.clamp(lo[1], hi[1]));
            o += u * (ca - a) + v * (cb - b);
            // Back onto the patch's plane along the light.
            o -= l * ((o - p0).dot(n0) / ln);
            ctx.stats.beam.extra_shadow_rays += 1;
            ctx.stats.shadow_rays += 1;
            let ray = Ray::new(tr.shadow_origin(o, n0), l);
            if tr.scene.trace(&ray, 0.0, f64::INFINITY).is_none() {
                continue;
            }
            let side = area.sqrt();
            shadowed += if 2.0 * r_w >= side {
                0.2
            } else {
                let cover = if len_w > 0.0 {
                    2.0 * r_w * len_w.min(side * std::f64::consts::SQRT_2)
                } else {
                    std::f64::consts::PI * r_w * r_w
                };
                (cover / area).clamp(0.0, 1.0)
            };
        }
        // The casters no corner saw shade that share of the patch; the rest is as the
        // corners say.
        let w = shadowed.clamp(0.0, 1.0);
        let mut out = [0.0; 4];
        for i in 0..4 {
            out[i] = col[i] * (1.0 - w) + unlit[i] * w;
        }
        out
    }

    /// A point of candidate `p` inside (or near) `beam`, its cross radius and its length in
    /// the beam (0 for a round or compact one), in world units: what a ray is aimed at and how
    /// much it covers.
    fn core(&self, p: u32, beam: &Beam) -> Option<(DVec3, f64, f64)> {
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
            Primitive::Polyhedron(_) => {
                let b = leaf.bounds;
                let e = b.max - b.min;
                let mut ext = [e.x, e.y, e.z];
                ext.sort_by(f64::total_cmp);
                Some(((b.min + b.max) * 0.5, 0.5 * ext[1], 0.0))
            }
        }
    }

    /// Makes room for a separating-axis hint per leaf (`axis_hints`).
    fn size_hints(&self, s: &mut Scratch) {
        let n = self.tr.scene.leaf_count();
        if s.beam.axis_hints.len() != n {
            s.beam.axis_hints.clear();
            s.beam.axis_hints.resize(n, None);
        }
    }

    /// [`BeamTracer::is_small`], found once per leaf and worker (it depends on the camera and
    /// the leaf alone).
    fn is_small_cached(&self, s: &mut Scratch, prim: u32) -> bool {
        let cache = &mut s.beam.small;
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
                s.beam.small[prim as usize] = if small { 1 } else { 2 };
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
    fn pixels_per_unit(&self, p: DVec3) -> f64 {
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
}

/// The least change (in 0..1) a sub-pixel object found at the finest level makes to its
/// pixel: just over one 8-bit level, which rounding cannot undo.
const VISIBLE: f64 = 1.0 / 255.0 + 1e-6;

/// `col` (a finest region's colour with a small object) moved away from `base` (without it)
/// until the region changes its pixel by at least [`VISIBLE`] in some channel, if it does not
/// yet (never past the object's full colour: `col` is scaled about `base`).
fn visible(base: Rgba, col: Rgba, region_area: f64) -> Rgba {
    let diff = (0..3).map(|i| (col[i] - base[i]).abs()).fold(0.0, f64::max) * region_area;
    if !(diff > 0.0) || diff >= VISIBLE {
        return col;
    }
    let k = (VISIBLE / diff).min(1.0 / region_area);
    let mut out = col;
    for i in 0..4 {
        out[i] = (base[i] + (col[i] - base[i]) * k).clamp(0.0, 1.0);
    }
    out
}

/// How four rays cross a list.
enum Crossing {
    /// In the same order through the same faces, every candidate by all four.
    Same,
    /// Differently.
    Differ,
    /// Some candidate is missed by some ray (by all of them: a small object).
    Unmet,
}

/// Pushes the entries of `list` that `keep` accepts as a new list on the stack, lets `then`
/// edit it (given the stack and its start), and returns it; or `list` itself when it kept
/// everything (nothing is copied then).
fn sublist(
    s: &mut Scratch,
    list: (usize, usize),
    mut keep: impl FnMut(u32) -> bool,
    then: impl FnOnce(&mut Vec<u32>, usize),
) -> (usize, usize) {
    let lists = &mut s.beam.lists;
    let start = lists.len();
    for k in list.0..list.1 {
        let p = lists[k];
        if keep(p) {
            lists.push(p);
        }
    }
    then(lists, start);
    if lists.len() - start == list.1 - list.0 {
        lists.truncate(start);
        list
    } else {
        (start, lists.len())
    }
}

/// Sorts crossings by `t`, crossings closer than a relative `1e-9` in a fixed order (two
/// leaves sharing a face are crossed there in one order on every ray).
fn canonical_order(ev: &mut [Event]) {
    ev.sort_by(|a, b| a.t.total_cmp(&b.t));
    let mut i = 0;
    while i < ev.len() {
        let mut j = i + 1;
        while j < ev.len() && ev[j].t - ev[j - 1].t <= 1e-9 * (1.0 + ev[j].t.abs()) {
            j += 1;
        }
        if j - i > 1 {
            ev[i..j].sort_by_key(|e| (e.idx, e.face, e.exit));
        }
        i = j;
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

/// The part of a region's beam in front of the opaque flat face all four corners see (the
/// hull of the corner rays from the near clip to their hits, cut by the face's plane), for
/// occlusion.
struct OcclusionHulls {
    /// What lies in front of the plane by more than the margin. A leaf of the model's solid
    /// (only unions above it) that misses it is hidden: touching the plane from behind (a
    /// union's member tangent to it) it cannot show.
    strict: Beam,
    /// What reaches the plane within the margin. A leaf under a difference or an
    /// intersection is hidden only when it misses this one: a subtracted leaf touching the
    /// plane from behind carves the face away (adjacent holes of a Menger sponge).
    touching: Beam,
}

impl OcclusionHulls {
    fn new(
        beam: &Beam,
        near: [DVec3; 4],
        far: [DVec3; 4],
        n: DVec3,
        d: f64,
        margin: f64,
    ) -> OcclusionHulls {
        OcclusionHulls {
            strict: beam.front_part(near, far, (-n, -(d + margin))),
            // Its far points pushed behind the plane too (the hull holds the margin's slab).
            touching: beam.front_part(
                near,
                far.map(|p| p - n * (2.0 * margin)),
                (-n, -(d - margin)),
            ),
        }
    }

    /// Whether leaf `p` lies wholly behind the face.
    fn hides(&self, scene: &super::scene::Prepared, p: u32) -> bool {
        if scene.leaf_is_solid(p) {
            scene.leaf_misses(p, &self.strict)
        } else {
            scene.leaf_misses(p, &self.touching)
        }
    }
}

/// A convex polygon in pixel coordinates (a candidate's projected box), for culling in the
/// image before any test in space.
#[derive(Clone, Copy, Debug)]
struct Hull2 {
    /// In order around (counter-clockwise with y up), `n` of them.
    pts: [(f64, f64); 16],
    n: u8,
    lo: (f64, f64),
    hi: (f64, f64),
}

impl Hull2 {
    /// The convex hull of up to 16 finite points (Andrew's monotone chain).
    fn of(points: &[(f64, f64)]) -> Option<Hull2> {
        if points.is_empty()
            || points.len() > 16
            || points.iter().any(|p| !(p.0.is_finite() && p.1.is_finite()))
        {
            return None;
        }
        let mut p: smallvec::SmallVec<[(f64, f64); 16]> = points.iter().copied().collect();
        p.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
        let cross = |o: (f64, f64), a: (f64, f64), b: (f64, f64)| {
            (a.0 - o.0) * (b.1 - o.1) - (a.1 - o.1) * (b.0 - o.0)
        };
        let mut h: smallvec::SmallVec<[(f64, f64); 32]> = smallvec::SmallVec::new();
        for &q in &p {
            while h.len() >= 2 && cross(h[h.len() - 2], h[h.len() - 1], q) <= 0.0 {
                h.pop();
            }
            h.push(q);
        }
        let lower = h.len() + 1;
        for &q in p.iter().rev().skip(1) {
            while h.len() >= lower && cross(h[h.len() - 2], h[h.len() - 1], q) <= 0.0 {
                h.pop();
            }
            h.push(q);
        }
        h.pop();
        if h.is_empty() {
            h.push(p[0]);
        }
        let mut out = Hull2 {
            pts: [(0.0, 0.0); 16],
            n: h.len().min(16) as u8,
            lo: (f64::INFINITY, f64::INFINITY),
            hi: (f64::NEG_INFINITY, f64::NEG_INFINITY),
        };
        for (i, q) in h.iter().take(16).enumerate() {
            out.pts[i] = *q;
        }
        for q in &p {
            out.lo = (out.lo.0.min(q.0), out.lo.1.min(q.1));
            out.hi = (out.hi.0.max(q.0), out.hi.1.max(q.1));
        }
        Some(out)
    }

    /// Whether the rectangle `[x0, x1] × [y0, y1]` lies wholly outside, by more than a
    /// rounding margin (separating axes: the box's, then the polygon's edges).
    fn misses_rect(&self, x0: f64, y0: f64, x1: f64, y1: f64) -> bool {
        let scale = 1.0
            + self
                .hi
                .0
                .abs()
                .max(self.hi.1.abs())
                .max(self.lo.0.abs())
                .max(self.lo.1.abs());
        let eps = 1e-7 * scale;
        if self.hi.0 < x0 - eps
            || self.lo.0 > x1 + eps
            || self.hi.1 < y0 - eps
            || self.lo.1 > y1 + eps
        {
            return true;
        }
        let n = self.n as usize;
        if n < 3 {
            return false;
        }
        let corners = [(x0, y0), (x1, y0), (x1, y1), (x0, y1)];
        (0..n).any(|i| {
            let (a, b) = (self.pts[i], self.pts[(i + 1) % n]);
            let (ex, ey) = (b.0 - a.0, b.1 - a.1);
            let len = (ex * ex + ey * ey).sqrt();
            corners
                .iter()
                .all(|c| ex * (c.1 - a.1) - ey * (c.0 - a.0) < -eps * len)
        })
    }
}

/// The latest light list in `caches` that a patch on surface `key` may start from: one made
/// for that surface, or a tile's (`Key::ANY`); with the key it was made for.
fn inherited_light(caches: &[(Key, (usize, usize))], key: Key) -> Option<(Key, (usize, usize))> {
    caches
        .iter()
        .rev()
        .find(|(k, _)| *k == key || *k == Key::ANY)
        .copied()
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

/// The set bits of `m`, lowest first.
fn bits(m: u64) -> impl Iterator<Item = u32> {
    let mut m = m;
    std::iter::from_fn(move || {
        (m != 0).then(|| {
            let i = m.trailing_zeros();
            m &= m - 1;
            i
        })
    })
}

fn key_of(h: &Hit) -> Key {
    Key {
        prim: h.prim,
        face: h.face,
        cut: h.cut,
    }
}

fn mean(it: impl Iterator<Item = Rgba>) -> Rgba {
    let mut acc = [0.0; 4];
    let mut n = 0.0;
    for c in it {
        for i in 0..4 {
            acc[i] += c[i];
        }
        n += 1.0;
    }
    if n > 0.0 { acc.map(|x| x / n) } else { acc }
}

/// The children of a region: pixel-aligned halves of each side longer than a pixel, or
/// halves of each side longer than one lattice unit inside a pixel (up to four, and how many).
fn children(r: Rect, d: u32) -> ([Rect; 4], usize) {
    let (w, h) = (r.a1 - r.a0, r.b1 - r.b0);
    let big = w > d || h > d;
    let cut = |lo: u32, hi: u32| -> [(u32, u32); 2] {
        let len = hi - lo;
        let m = if big {
            (len > d).then(|| lo + (len / d / 2) * d)
        } else {
            (len > 1).then(|| lo + len / 2)
        };
        match m {
            Some(m) => [(lo, m), (m, hi)],
            None => [(lo, hi), (hi, hi)],
        }
    };
    let (xs, ys) = (cut(r.a0, r.a1), cut(r.b0, r.b1));
    let mut out = [r; 4];
    let mut n = 0;
    for &(b0, b1) in &ys {
        for &(a0, a1) in &xs {
            if a1 > a0 && b1 > b0 {
                out[n] = Rect { a0, b0, a1, b1 };
                n += 1;
            }
        }
    }
    (out, n)
}

/// The picture of `--debug-subdivision`: the image, dimmed and [`DEBUG_SCALE`] times larger,
/// with every split region outlined in the colour of its reason (edge red, small object green,
/// shadow blue); finer regions are drawn over coarser ones.
pub fn draw_subdivision(img: &Image, splits: &[Split]) -> Image {
    let k = DEBUG_SCALE;
    let (w, h) = (img.width * k, img.height * k);
    let mut px = vec![[0u8; 4]; (w as usize) * (h as usize)];
    for y in 0..h {
        for x in 0..w {
            let p = img.get(x / k, y / k);
            let dim = |c: u8| (c as u32 * 3 / 5 + 255 * 2 / 5) as u8;
            px[(y * w + x) as usize] = [dim(p[0]), dim(p[1]), dim(p[2]), 255];
        }
    }
    let mut order: Vec<&Split> = splits.iter().collect();
    order.sort_by(|a, b| {
        let area = |s: &Split| (s.rect[2] - s.rect[0]) * (s.rect[3] - s.rect[1]);
        area(b).total_cmp(&area(a))
    });
    for s in order {
        let color = match s.reason {
            SplitReason::Edge => [220, 30, 30, 255],
            SplitReason::SmallObject => [20, 170, 40, 255],
            SplitReason::Shadow => [40, 70, 230, 255],
        };
        let f = k as f64;
        let x0 = ((s.rect[0] * f).floor() as i64).clamp(0, w as i64 - 1) as u32;
        let y0 = ((s.rect[1] * f).floor() as i64).clamp(0, h as i64 - 1) as u32;
        let x1 = (((s.rect[2] * f).ceil() as i64) - 1).clamp(x0 as i64, w as i64 - 1) as u32;
        let y1 = (((s.rect[3] * f).ceil() as i64) - 1).clamp(y0 as i64, h as i64 - 1) as u32;
        for x in x0..=x1 {
            px[(y0 * w + x) as usize] = color;
            px[(y1 * w + x) as usize] = color;
        }
        for y in y0..=y1 {
            px[(y * w + x0) as usize] = color;
            px[(y * w + x1) as usize] = color;
        }
    }
    Image {
        width: w,
        height: h,
        pixels: px,
    }
}

/// The floor under the beam tracer's time (feature `replay-floor`, for `benches/beam.rs`):
/// after each tile, the sub-pixel lattice points it traced (those that are not pixel corners)
/// are traced again, each as one supersampling sample ([`Tracer::sample`]: the tile's node
/// mask, the shading, the shadow ray), and the time it takes is summed. No beam tracer that
/// traces a ray per lattice point at these points can take less. The replay's time is part
/// of the render's time while the feature is on.
#[cfg(feature = "replay-floor")]
pub mod replay {
    use std::sync::atomic::{AtomicU64, Ordering};

    static NANOS: AtomicU64 = AtomicU64::new(0);
    static POINTS: AtomicU64 = AtomicU64::new(0);

    /// The replay's total time (seconds) and points since the last call, and resets them.
    pub fn take() -> (f64, u64) {
        let ns = NANOS.swap(0, Ordering::Relaxed);
        (ns as f64 * 1e-9, POINTS.swap(0, Ordering::Relaxed))
    }

    pub(super) fn tile(tr: &super::Tracer<'_>, ctx: &super::TileCtx, scratch: &mut super::Scratch) {
        let d = ctx.d;
        let mut pts = Vec::new();
        for b in 0..=ctx.th * d {
            for a in 0..=ctx.tw * d {
                let slot = scratch.beam.slots[ctx.index(a, b) as usize];
                if slot.0 == scratch.beam.stamp && (a % d != 0 || b % d != 0) {
                    pts.push((ctx.px(a), ctx.py(b)));
                }
            }
        }
        let mut stats = super::RenderStats::default();
        let t = std::time::Instant::now();
        let mut acc = 0.0;
        for &(x, y) in &pts {
            acc += tr.sample(x, y, &mut scratch.sample, &mut stats)[0];
        }
        std::hint::black_box(acc);
        NANOS.fetch_add(t.elapsed().as_nanos() as u64, Ordering::Relaxed);
        POINTS.fetch_add(pts.len() as u64, Ordering::Relaxed);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::camera::{Camera, CameraSpec, Projection};
    use proptest::prelude::*;

    fn pt() -> impl Strategy<Value = (f64, f64)> {
        (0.0f64..100.0, 0.0f64..100.0)
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(2000))]

        /// A convex combination of the points that lies in the rectangle means the hull
        /// meets it.
        #[test]
        fn a_hull_meets_every_rectangle_its_points_reach(
            points in proptest::collection::vec(pt(), 1..16),
            weights in proptest::collection::vec(0.0f64..1.0, 16),
            corner in pt(),
            size in (0.01f64..30.0, 0.01f64..30.0),
        ) {
            let h = Hull2::of(&points).expect("finite points");
            let (x0, y0) = corner;
            let (x1, y1) = (x0 + size.0, y0 + size.1);
            // Each point, and a random mix of them.
            let total: f64 = weights[..points.len()].iter().sum::<f64>().max(1e-12);
            let mix = points.iter().zip(&weights).fold((0.0, 0.0), |a, (p, w)| {
                (a.0 + p.0 * w / total, a.1 + p.1 * w / total)
            });
            for q in points.iter().chain(std::iter::once(&mix)) {
                if (x0..=x1).contains(&q.0) && (y0..=y1).contains(&q.1) {
                    prop_assert!(!h.misses_rect(x0, y0, x1, y1), "{q:?} in the rect");
                }
            }
        }
    }

    fn camera(projection: Projection) -> Camera {
        let spec = CameraSpec {
            projection,
            width: 64,
            height: 64,
            ..CameraSpec::default()
        };
        Camera::resolve(
            &spec,
            Some(crate::csg::Aabb {
                min: DVec3::splat(-3.0),
                max: DVec3::splat(3.0),
            }),
        )
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(1500))]

        /// The image-space cull of the sub-pixel regime is conservative: whenever a ray
        /// through a rectangle of the image crosses a leaf in front of the eye, the leaf's
        /// projected box does not miss the rectangle.
        #[test]
        fn the_projected_box_holds_every_ray_that_crosses_the_leaf(
            which in 0usize..4,
            m in proptest::collection::vec(-1.5f64..1.5, 12),
            ortho in any::<bool>(),
            corner in (0.0f64..64.0, 0.0f64..64.0),
            size in (0.05f64..8.0, 0.05f64..8.0),
            samples in proptest::collection::vec((0.0f64..=1.0, 0.0f64..=1.0), 24),
        ) {
            let leaf = ["sphere(1, $fn = 64);", "cube([1, 2, 0.5]);",
                "cylinder(r1 = 1, r2 = 0.2, h = 2, $fn = 64);",
                "polyhedron([[0,0,0],[1,0,0],[0,1,0],[0,0,1]], [[0,1,2],[0,3,1],[0,2,3],[1,3,2]]);"][which];
            let src = format!(
                "multmatrix([[{},{},{},{}],[{},{},{},{}],[{},{},{},{}],[0,0,0,1]]) {leaf}",
                1.0 + m[0], m[1], m[2], m[3], m[4], 1.0 + m[5], m[6], m[7], m[8], m[9],
                1.0 + m[10], m[11]
            );
            let prog = crate::eval::Program::from_text(
                std::path::Path::new("/nonexistent/leaf.scad"),
                "leaf.scad",
                src,
            )
            .expect("parses");
            let scene = crate::csg::lower(&crate::eval::evaluate(&prog).top);
            let prepared = crate::render::Prepared::new(&scene, crate::render::Facets::Auto);
            prop_assume!(prepared.leaf_count() == 1);
            let cam = camera(if ortho { Projection::Orthogonal } else { Projection::Perspective });
            let v = prepared.leaf_hull_box(0).expect("a box");
            prop_assume!(ortho || v.iter().all(|&p| -cam.to_eye(p).z > 1e-6));
            let h = Hull2::of(&v.map(|p| cam.project(p))).expect("finite");
            let (x0, y0) = corner;
            let (x1, y1) = (x0 + size.0, y0 + size.1);
            if h.misses_rect(x0, y0, x1, y1) {
                for (s, t) in samples {
                    let ray = cam.ray(x0 + s * size.0, y0 + t * size.1);
                    let crosses = prepared
                        .leaf_spans(0, &ray)
                        .iter()
                        .any(|sp| ortho || sp.exit.t > 0.0);
                    prop_assert!(!crosses, "a ray at ({s}, {t}) of the rectangle crosses the leaf");
                }
            }
        }
    }
}
