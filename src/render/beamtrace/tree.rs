//! The region tree of a tile (§2): every root tile is a region with a vision beam and a
//! conservative list of the leaves that can meet it; a region is split in four
//! (pixel-aligned while it is larger than a pixel, in halves below) until it is uniform or
//! `1/D` pixel wide, each child's list its parent's filtered by the child's beam.

use crate::render::beam::Beam;
use crate::render::sampler::Tracer;
use crate::render::settings::MAX_FINEST;
use crate::render::stats::{PixelClass, RenderStats};

use super::region::{
    BeamTracer, Corner, Key, Rect, Split, SplitReason, TileCtx, Verdict, children,
};
use super::coverage::changes;
use super::scratch::BeamScratch;

/// Renders one tile with the beam tracer: its pixels row by row, what it counted, and the
/// regions it split when the tracer records them.
pub(in crate::render) fn tile(
    tr: &Tracer<'_>,
    d: u32,
    (x0, y0, x1, y1): (u32, u32, u32, u32),
    scratch: &mut BeamScratch,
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
    scratch.start_tile(
        ((ctx.tw * d + 1) * (ctx.th * d + 1)) as usize,
        (ctx.tw * ctx.th) as usize,
    );
    scratch.sides.start_tile(ctx.tw, ctx.th);
    scratch.shadow_sides.start_tile(ctx.tw, ctx.th);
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
        tr.scene.leaves_in(n, &beam, &mut scratch.lists);
    }
    scratch.lists.sort_unstable();
    scratch.lists.dedup();
    let len = scratch.lists.len();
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
    super::replay::tile(tr, &ctx, scratch);
    let out = scratch.colour.accum.iter().map(|c| tr.finish(*c)).collect();
    let splits = std::mem::take(&mut scratch.splits);
    (out, ctx.stats, splits)
}

impl BeamTracer<'_, '_> {
    /// Visits one region: tests it and fills it, or splits it.
    #[allow(clippy::too_many_arguments)]
    fn region(
        &self,
        ctx: &mut TileCtx,
        s: &mut BeamScratch,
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
        let top = s.lists.len();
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
                // The census: what kind of split pixel this is, and the time spent in it.
                let pixel = r.a1 - r.a0 == ctx.d && r.b1 - r.b0 == ctx.d;
                let started = pixel.then(|| (classify(&c, reason), std::time::Instant::now()));
                let finest = r.a1 - r.a0 == 1 && r.b1 - r.b0 == 1;
                let n = kid_list.1 - kid_list.0;
                if finest && pixel && reason != SplitReason::SmallObject && n <= 64 {
                    // A pixel that is a finest region (`beam:1`): coloured by coverage when
                    // it shows one simple edge, else from its corners and the rays inside it,
                    // under the pixel's node mask.
                    ctx.stats.beam.finest_ambiguous += 1;
                    self.enter_pixel(ctx, s, kid_list, given);
                    if !self.coverage(ctx, s, r, &c, kid_list, caches, reason) {
                        self.finest(ctx, s, r, Some(beam), &c, list, light, reason);
                    }
                    s.pixel.masked = false;
                } else if finest {
                    ctx.stats.beam.finest_ambiguous += 1;
                    self.finest(ctx, s, r, Some(beam), &c, list, light, reason);
                } else {
                    self.count_split(ctx, &mut s.splits, r, reason);
                    // Children test only the light sub-beams when the light was the reason.
                    let light = if reason == SplitReason::Shadow {
                        light
                    } else {
                        None
                    };
                    let below = pixel && n <= 64;
                    if below {
                        // Below the pixel: lists as masks over the pixel's, crossings per point.
                        self.enter_pixel(ctx, s, kid_list, given);
                    }
                    // One simple edge between two wide surfaces: coloured by the area each
                    // covers; other edges where nothing small can hide, from rays inside
                    // (both without subdivision and without the children's light lists).
                    let covered = below
                        && (self.coverage(ctx, s, r, &c, kid_list, caches, reason)
                            || reason == SplitReason::Edge
                                && self.sampled_pixel(ctx, s, r, &c, caches));
                    // Light lists for the flat faces the corners see, over the whole region,
                    // for the children on them (after those inherited).
                    let mut mine: smallvec::SmallVec<[(Key, (usize, usize)); 8]> =
                        smallvec::SmallVec::from_slice(caches);
                    if reason != SplitReason::Shadow && !covered {
                        self.face_light_lists(ctx, s, &c, &mut mine);
                    }
                    let base = s.lists.len();
                    let (kids, count) = children(r, ctx.d);
                    if below {
                        // Light lists the estimator made for the pixel from the inherited ones
                        // stay good: a surface with a face list in `mine` reads that list,
                        // and every other one has the same inherited list as before.
                        let m = if n == 64 { u64::MAX } else { (1u64 << n) - 1 };
                        let shadow_only = reason == SplitReason::Shadow;
                        for &child in &kids[..if covered { 0 } else { count }] {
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
                            s.lists.truncate(base);
                        }
                        s.pixel.masked = false;
                    } else {
                        let lists = (kid_list, list);
                        self.subdivide(ctx, s, &kids[..count], lists, light, &mine, reason, level);
                    }
                }
                if pixel {
                    self.close_pixel(ctx, s, r);
                }
                if let Some((class, t)) = started {
                    let i = class as usize;
                    ctx.stats.beam.split_pixels[i] += 1;
                    ctx.stats.beam.split_pixel_ns[i] += t.elapsed().as_nanos() as u64;
                }
            }
        }
        s.lists.truncate(top);
    }

    /// Visits the children of a split region of a pixel or more through the general path
    /// (each child's list its parent's filtered by the child's beam).
    #[allow(clippy::too_many_arguments)]
    fn subdivide(
        &self,
        ctx: &mut TileCtx,
        s: &mut BeamScratch,
        kids: &[Rect],
        (kid_list, list): ((usize, usize), (usize, usize)),
        light: Option<(usize, usize)>,
        mine: &[(Key, (usize, usize))],
        reason: SplitReason,
        level: usize,
    ) {
        let base = s.lists.len();
        for &child in kids {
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
                self.filter(&mut s.lists, kid_list, &cb)
            };
            self.region(
                ctx,
                s,
                child,
                &cb,
                sub,
                light,
                mine,
                shadow_only,
                level + 1,
            );
            s.lists.truncate(base);
        }
    }
}

/// The census class of a split pixel, from its corners and the reason it was split.
fn classify(c: &[Corner; 4], reason: SplitReason) -> PixelClass {
    match reason {
        SplitReason::SmallObject => PixelClass::Small,
        SplitReason::Shadow => PixelClass::Shadow,
        SplitReason::Edge => {
            match changes(&c.map(|x| (x.key, x.simple))) {
                0 => PixelClass::Hidden,
                2 if c.iter().any(|x| x.key.is_some_and(|k| k.cut)) => PixelClass::Csg,
                2 => PixelClass::Silhouette,
                _ => PixelClass::Several,
            }
        }
    }
}
