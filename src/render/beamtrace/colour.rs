//! §2.4, pixel colours: a uniform region of a pixel or more gives each of its pixels the mean
//! of that pixel's corners; a sub-pixel region adds the mean of its corners weighted by its
//! area. At the finest level an ambiguous region also aims a ray at each candidate no corner
//! ray met, and a shadow ray at each light candidate no corner's shadow ray met, and weights
//! what they see by an estimate of the area the candidate (or its shadow) covers, so that
//! nothing smaller than the finest region vanishes.

use glam::DVec3;

use crate::render::beam::Beam;
use crate::render::ray::Ray;
use crate::render::shade::Rgba;

use super::region::{BeamTracer, Corner, Fill, Key, Rect, SplitReason, TileCtx};
use super::scratch::BeamScratch;

impl BeamTracer<'_, '_> {
    /// Colours a uniform region.
    pub(super) fn fill(
        &self,
        ctx: &mut TileCtx,
        s: &mut BeamScratch,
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
            let acc = &mut s.colour.accum[(py * ctx.tw + px) as usize];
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
                s.colour.accum[(py * ctx.tw + px) as usize] = col;
            }
        }
    }

    /// Colours an ambiguous region of the finest level: its corners' mean, with what rays
    /// aimed at the candidates (or shadow casters) no corner ray met see, weighted by the area
    /// they are estimated to cover.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn finest(
        &self,
        ctx: &mut TileCtx,
        s: &mut BeamScratch,
        r: Rect,
        beam: Option<&Beam>,
        c: &[Corner; 4],
        list: (usize, usize),
        light: Option<(usize, usize)>,
        reason: SplitReason,
    ) {
        let d = ctx.d;
        let mut col = mean(c.iter().map(|x| x.color));
        // Which candidates no corner ray crossed (a small object's split): `test` returned
        // right after the `compare` that found them, on this same list, so `s.cross.crossed`
        // still says (read before any sample's shadow ray compares again).
        let mut unmet = std::mem::take(&mut s.colour.unmet);
        unmet.clear();
        if reason == SplitReason::SmallObject {
            unmet.extend(
                (list.0..list.1)
                    .filter(|&k| !s.cross.crossed[k - list.0])
                    .map(|k| s.lists[k]),
            );
        }
        // Finer regions than half a pixel are coloured from their corners alone: their
        // pixel was split to them for something small, thin or shadowed, which the tests
        // have resolved down there.
        if self.tr.settings.beam_samples > 0 && d <= 2 {
            let sums = self.sample_inside(ctx, s, r, c);
            col = sums.mean();
            // What a sample saw is in their mean already.
            unmet.retain(|p| !sums.seen.contains(p));
        }
        let region_area = 1.0 / (d * d) as f64; // in square pixels
        // Corners that disagree about a small object (under a pixel across): its disc may sit
        // around one lattice point, seen by one corner of each cell it touches; the cell's
        // centre is a fifth sample, so that its area is not halved and it cannot vanish.
        let small = c.map(|x| {
            x.key
                .is_some_and(|k| self.is_small_cached(&mut s.leaves, k.prim))
        });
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
                found(s, base, col, region_area);
            }
        }
        if reason == SplitReason::SmallObject {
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
                    // Its estimated share; the pixel is moved by at least one level once all
                    // its regions are in (`close_pixel`): a found object shows.
                    (cover / region_area).clamp(0.0, 1.0)
                };
                for i in 0..4 {
                    add[i] += seen[i] * w;
                }
                total += w;
            }
            if total > 0.0 {
                let base = col;
                let keep = (1.0 - total).max(0.0);
                let norm = if total > 1.0 { 1.0 / total } else { 1.0 };
                for i in 0..4 {
                    col[i] = col[i] * keep + add[i] * norm;
                }
                found(s, base, col, region_area);
            }
        } else if reason == SplitReason::Shadow
            && let Some(ll) = light
        {
            col = self.small_shadows(ctx, s, c, ll, col);
        }
        s.colour.unmet = unmet;
        let (px, py) = (r.a0 / d, r.b0 / d);
        let acc = &mut s.colour.accum[(py * ctx.tw + px) as usize];
        for i in 0..4 {
            acc[i] += col[i] * region_area;
        }
    }

    /// A region's corners' mean and the rays inside it: an `n × n` grid
    /// ([`RenderSettings::beam_samples`]), or `2n × 2n` where the corners, or they and the
    /// first grid, spread over [`RenderSettings::beam_refine`] levels.
    ///
    /// [`RenderSettings::beam_samples`]: crate::render::RenderSettings::beam_samples
    /// [`RenderSettings::beam_refine`]: crate::render::RenderSettings::beam_refine
    pub(super) fn sample_inside(
        &self,
        ctx: &mut TileCtx,
        s: &mut BeamScratch,
        r: Rect,
        c: &[Corner; 4],
    ) -> Sums {
        let n = self.tr.settings.beam_samples.min(crate::render::MAX_BEAM_SAMPLES);
        let area = (
            ctx.px(r.a0),
            ctx.py(r.b0),
            ctx.px(r.a1) - ctx.px(r.a0),
            ctx.py(r.b1) - ctx.py(r.b0),
        );
        let mut sums = Sums::of(mean(c.iter().map(|x| x.color)), c);
        // Corners that already spread that far go to the fine grid at once.
        let refine = self.tr.settings.beam_refine;
        let wide = |sums: &Sums| refine > 0.0 && sums.spread() * 255.0 > refine;
        if !wide(&sums) {
            self.sample_grid(ctx, s, area, n, &mut sums);
        }
        if wide(&sums) {
            ctx.stats.beam.refined += 1;
            self.sample_grid(ctx, s, area, 2 * n, &mut sums);
        }
        sums
    }

    /// Adds to `sums` the rays through the centres of an `n × n` grid over the image
    /// rectangle `(x, y, width, height)`, traced as corners are ([`BeamTracer::trace_point`])
    /// but with a plain shadow ray: making the pixel's light list for the surfaces a few
    /// samples see costs more than it saves them (the census at `beam:1`, 10% slower).
    fn sample_grid(
        &self,
        ctx: &mut TileCtx,
        s: &mut BeamScratch,
        (x0, y0, w, h): (f64, f64, f64, f64),
        n: u32,
        sums: &mut Sums,
    ) {
        for j in 0..n {
            for i in 0..n {
                let at = (
                    x0 + w * (i as f64 + 0.5) / n as f64,
                    y0 + h * (j as f64 + 0.5) / n as f64,
                );
                let x = self.trace_point(ctx, s, at, None, None);
                sums.add(x.color);
                if let Some(k) = x.key
                    && !sums.seen.contains(&k.prim)
                {
                    sums.seen.push(k.prim);
                }
            }
        }
    }

    /// The colour of a finest patch with the shadows of the light candidates that no corner's
    /// shadow ray met: a shadow ray aimed at each, from the patch point below it, and the
    /// caster's cross-section as the shadowed share of the patch.
    fn small_shadows(
        &self,
        ctx: &mut TileCtx,
        s: &mut BeamScratch,
        c: &[Corner; 4],
        ll: (usize, usize),
        col: Rgba,
    ) -> Rgba {
        let tr = self.tr;
        let l = tr.light;
        let rays = c.map(|x| Ray::new(tr.shadow_origin(x.point, x.normal), l));
        let _ = self.compare(
            &mut s.cross,
            &rays,
            &s.lists[ll.0..ll.1],
            self.origin_eps(),
            f64::INFINITY,
            true,
            None,
            None,
        );
        let unmet: smallvec::SmallVec<[u32; 8]> = (ll.0..ll.1)
            .filter(|&k| !s.cross.crossed[k - ll.0])
            .map(|k| s.lists[k])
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
}

/// The samples of a finest region: their sum, count and range per channel (the corners' mean
/// counts as one sample, the corners' range is in the range).
pub(super) struct Sums {
    acc: Rgba,
    count: u32,
    lo: Rgba,
    hi: Rgba,
    /// The leaves the samples saw first.
    seen: smallvec::SmallVec<[u32; 8]>,
}

impl Sums {
    /// The corners' mean as one sample, the corners' colours in the range.
    pub(super) fn of(corner_mean: Rgba, c: &[Corner; 4]) -> Sums {
        let mut s = Sums {
            acc: corner_mean,
            count: 1,
            lo: corner_mean,
            hi: corner_mean,
            seen: smallvec::SmallVec::new(),
        };
        for x in c {
            s.widen(x.color);
        }
        s
    }

    /// Widens the range to hold `col` (not a sample: the mean does not change).
    pub(super) fn widen(&mut self, col: Rgba) {
        for (k, v) in col.into_iter().enumerate() {
            self.lo[k] = self.lo[k].min(v);
            self.hi[k] = self.hi[k].max(v);
        }
    }

    fn add(&mut self, col: Rgba) {
        for (a, v) in self.acc.iter_mut().zip(col) {
            *a += v;
        }
        self.count += 1;
        self.widen(col);
    }

    /// The largest range over the channels.
    pub(super) fn spread(&self) -> f64 {
        (0..4).map(|k| self.hi[k] - self.lo[k]).fold(0.0, f64::max)
    }

    pub(super) fn mean(&self) -> Rgba {
        let k = 1.0 / self.count as f64;
        self.acc.map(|v| v * k)
    }
}

/// The least change (in 0..1) the sub-pixel objects found at the finest level make to their
/// pixel: just over one 8-bit level, which rounding cannot undo.
const VISIBLE: f64 = 1.0 / 255.0 + 1e-6;

/// Records a small object found in a finest region of the current pixel: `col` is the
/// region's colour with it, `base` without it.
fn found(s: &mut BeamScratch, base: Rgba, col: Rgba, region_area: f64) {
    let c = &mut s.colour;
    for i in 0..4 {
        c.found_change[i] += (col[i] - base[i]) * region_area;
    }
    c.found_area += region_area;
}

impl BeamTracer<'_, '_> {
    /// Ends pixel region `r`: when small objects were found in it and together they change it
    /// by less than [`VISIBLE`] in every channel, their change is scaled up until it does (at
    /// most to their full colour over the regions they were found in), so that no found object
    /// vanishes in rounding; once a pixel, not once a region, so that an object found in
    /// several regions is not raised in each.
    pub(super) fn close_pixel(&self, ctx: &mut TileCtx, s: &mut BeamScratch, r: Rect) {
        let c = &mut s.colour;
        if c.found_area > 0.0 {
            let diff = (0..3).map(|i| c.found_change[i].abs()).fold(0.0, f64::max);
            if diff > 0.0 && diff < VISIBLE {
                let k = (VISIBLE / diff).min(1.0 / c.found_area).max(1.0);
                let (px, py) = (r.a0 / ctx.d, r.b0 / ctx.d);
                let acc = &mut c.accum[(py * ctx.tw + px) as usize];
                for (a, d) in acc.iter_mut().zip(c.found_change) {
                    *a = (*a + d * (k - 1.0)).clamp(0.0, 1.0);
                }
                ctx.stats.beam.visibility_floor += 1;
            }
        }
        c.found_change = [0.0; 4];
        c.found_area = 0.0;
    }
}

/// The mean of some colours (zero for none).
pub(super) fn mean(it: impl Iterator<Item = Rgba>) -> Rgba {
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
