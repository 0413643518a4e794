//! `--debug-subdivision`: the split regions counted and recorded ([`BeamTracer::count_split`])
//! and drawn over the image, the paper's Image 2 ([`draw_subdivision`]).

use crate::render::image::Image;

use super::region::{BeamTracer, Rect, Split, SplitReason, TileCtx};

/// `--debug-subdivision` draws its picture this many times larger than the image.
pub const DEBUG_SCALE: u32 = 4;

impl BeamTracer<'_, '_> {
    /// Counts a split of region `r` for `reason`, and records it for `--debug-subdivision`.
    pub(super) fn count_split(
        &self,
        ctx: &mut TileCtx,
        splits: &mut Vec<Split>,
        r: Rect,
        reason: SplitReason,
    ) {
        match reason {
            SplitReason::Edge => ctx.stats.beam.split_edge += 1,
            SplitReason::SmallObject => ctx.stats.beam.split_small += 1,
            SplitReason::Shadow => ctx.stats.beam.split_shadow += 1,
        }
        if self.tr.record {
            splits.push(Split {
                rect: [ctx.px(r.a0), ctx.py(r.b0), ctx.px(r.a1), ctx.py(r.b1)],
                reason,
            });
        }
    }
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
