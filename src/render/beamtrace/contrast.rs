//! The contrast stop (beyond the paper, issue 19, after Mitchell's adaptive sampling): a
//! sub-pixel region split because its corners see different surfaces, or the light on one
//! surface changes, is coloured from its corners' mean instead of split further when the
//! spread of their colours times the region's share of its pixel is at most
//! [`RenderSettings::beam_contrast`] 8-bit levels. Nothing small can be lost by it: it applies
//! only when every candidate of the region is a convex leaf at least a pixel wide in the image
//! (so none lies inside the region, whose diagonal is under a pixel), and every leaf that can
//! shadow a surface the corners see is convex, wider on that surface than the region, and
//! neither subtracted nor intersected (so no shadow lies inside it either: a difference of
//! wide leaves can cast a thin one), and a ray through the region's middle keeps the spread
//! within the bound. What it can leave out is a part of a wide shape that pokes in between the
//! corners and misses the middle, within one region's share of the pixel.
//!
//! [`RenderSettings::beam_contrast`]: crate::render::RenderSettings::beam_contrast

use super::colour::{Sums, mean};
use super::region::{BeamTracer, Corner, Key, Rect, SplitReason, TileCtx};
use super::scratch::BeamScratch;
use super::subpixel::bits;

/// The least width in the image (pixels) of every candidate of a region the stop applies to:
/// wider than any sub-pixel region's diagonal (`√2 / 2`).
const WIDE: f64 = 1.0;

impl BeamTracer<'_, '_> {
    /// Whether the sub-pixel region `r` (candidates: mask `m` over the pixel's list), split
    /// for `reason`, stops here by its contrast (see the module's comment).
    #[allow(clippy::too_many_arguments)]
    pub(super) fn contrast_stop(
        &self,
        ctx: &mut TileCtx,
        s: &mut BeamScratch,
        origin: (u32, u32),
        r: Rect,
        c: &[Corner; 4],
        m: u64,
        caches: &[(Key, (usize, usize))],
        reason: SplitReason,
    ) -> bool {
        let levels = self.tr.settings.beam_contrast;
        if levels <= 0.0 || self.tr.overlays || reason == SplitReason::SmallObject {
            return false;
        }
        if c.iter().any(|x| !x.simple) {
            return false;
        }
        // An edge split must come from what the corners see, not from crossings behind it
        // or a cap that may show between them.
        if reason == SplitReason::Edge && c.iter().all(|x| x.key == c[0].key) {
            return false;
        }
        let d = ctx.d as f64;
        let share = ((r.a1 - r.a0) * (r.b1 - r.b0)) as f64 / (d * d);
        let within = |sums: &Sums| sums.spread() * share * 255.0 <= levels;
        let mut sums = Sums::of(mean(c.iter().map(|x| x.color)), c);
        if !within(&sums) {
            return false;
        }
        for i in bits(m) {
            let p = s.pixel.list[i as usize];
            if self.shape_width(&mut s.leaves, p) < WIDE {
                return false;
            }
        }
        // What can shadow each lit surface the corners see is wider than the region.
        let side = (r.a1 - r.a0).max(r.b1 - r.b0) as f64 / d;
        if !self.plain_wide_casters(ctx, s, origin, c, caches, 2.0 * side) {
            return false;
        }
        // A probe at the middle: a wide shape's corner can still poke in between the corners
        // and cover much of the region (on example019 the stop without it left a pixel 71
        // levels off); the middle must keep the spread within the bound too. It is the
        // lattice point the children share (a region inside a pixel is a square whose side, a
        // power of two, is at least 2 here), so if they are made they find it traced.
        debug_assert!((r.a1 - r.a0).is_multiple_of(2) && (r.b1 - r.b0).is_multiple_of(2));
        let mid = self.corner(
            ctx,
            s,
            (r.a0 + r.a1) / 2,
            (r.b0 + r.b1) / 2,
            None,
            Some((caches, origin)),
        );
        sums.widen(mid.color);
        within(&sums)
    }
}
