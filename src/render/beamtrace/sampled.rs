//! Sampled edge pixels (beyond the paper, issue 19): a pixel split because its corners see
//! different surfaces, in which nothing thin or small can hide, is coloured from rays inside
//! it instead of subdivided with a uniform test at every level: its corners' mean and an
//! `n × n` grid of rays ([`RenderSettings::beam_samples`]), `2n × 2n` where they spread over
//! [`RenderSettings::beam_refine`] levels. The tests below the pixel cost more than the rays
//! they save on such pixels (`docs/benchmarks.md`, "Beam tracer v2").
//!
//! It applies when (beyond one simple edge, which coverage colours):
//! - the corners are simple (opaque, no overlays) and do not all see the same surface;
//! - every candidate of the pixel is a convex leaf at least two pixels wide in the image (no
//!   small object can lie between the rays);
//! - neighbouring corners that see the same surface cross the candidates alike (no wall
//!   carved thin by a difference of wide leaves between them), unless every candidate is
//!   plain (neither subtracted nor intersected: no wall can be carved);
//! - what can shadow a lit surface the corners see in the pixel is only convex leaves, two
//!   pixels wide on that surface seen from the light, neither subtracted nor intersected (a
//!   difference of wide leaves can cast a thin shadow).
//!
//! Everything else keeps the subdivision, so what the paper's method finds it still finds.
//!
//! [`RenderSettings::beam_samples`]: crate::render::RenderSettings::beam_samples
//! [`RenderSettings::beam_refine`]: crate::render::RenderSettings::beam_refine

use super::coverage::same_crossings;
use super::region::{BeamTracer, Corner, Key, Rect, TileCtx};
use super::scratch::BeamScratch;

/// The least width in the image (pixels) of every candidate: wider than the grid's spacing
/// with room to spare (a leaf a corner crosses may still be far narrower than the pixel, and
/// a few samples would misjudge its share).
const WIDE: f64 = 2.0;

impl BeamTracer<'_, '_> {
    /// Colours pixel region `r` (in the sub-pixel regime: `enter_pixel` has run, and
    /// `s.pixel.list` is the pixel's list) from rays inside it when that applies (see the
    /// module's comment); `false` (nothing written) when it does not.
    pub(super) fn sampled_pixel(
        &self,
        ctx: &mut TileCtx,
        s: &mut BeamScratch,
        r: Rect,
        c: &[Corner; 4],
        caches: &[(Key, (usize, usize))],
    ) -> bool {
        if self.tr.settings.beam_samples == 0 || self.tr.overlays || !s.pixel.masked {
            return false;
        }
        if c.iter().any(|x| !x.simple) || c.iter().all(|x| x.key == c[0].key) {
            return false;
        }
        let origin = (r.a0, r.b0);
        let pts = self.pix_corners(ctx, s, origin, r, c);
        for i in 0..s.pixel.list.len() {
            if self.shape_width(&mut s.leaves, s.pixel.list[i]) < WIDE {
                return false;
            }
        }
        // Carved walls need a subtracted or intersected leaf: with plain candidates alone (a
        // union's operands), corners that see the same convex surface have nothing between
        // them in front of it but the edges of wide leaves, whichever leaves they cross behind.
        let all_plain = s.pixel.list.iter().all(|&p| self.tr.scene.leaf_is_plain(p));
        for i in 0..4 {
            let j = (i + 1) % 4;
            if !all_plain && c[i].key == c[j].key && !same_crossings(s, pts[i], pts[j]) {
                return false;
            }
        }
        if !self.plain_wide_casters(ctx, s, origin, c, caches, WIDE) {
            return false;
        }
        let col = self.sample_inside(ctx, s, r, c).mean();
        let (px, py) = (r.a0 / ctx.d, r.b0 / ctx.d);
        s.colour.accum[(py * ctx.tw + px) as usize] = col;
        ctx.stats.beam.sampled_pixels += 1;
        true
    }
}
