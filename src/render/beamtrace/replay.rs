//! The floor under the beam tracer's time (feature `replay-floor`, for `benches/beam.rs`):
//! after each tile, the sub-pixel lattice points it traced (those that are not pixel corners)
//! are traced again, each as one supersampling sample (`Tracer::sample`: the tile's node
//! mask, the shading, the shadow ray), and the time it takes is summed. No beam tracer that
//! traces a ray per lattice point at these points can take less. The replay's time is part
//! of the render's time while the feature is on.

use std::sync::atomic::{AtomicU64, Ordering};

use crate::render::sampler::Tracer;
use crate::render::stats::RenderStats;

use super::region::TileCtx;
use super::scratch::BeamScratch;

static NANOS: AtomicU64 = AtomicU64::new(0);
static POINTS: AtomicU64 = AtomicU64::new(0);

/// The replay's total time (seconds) and points since the last call, and resets them.
pub fn take() -> (f64, u64) {
    let ns = NANOS.swap(0, Ordering::Relaxed);
    (ns as f64 * 1e-9, POINTS.swap(0, Ordering::Relaxed))
}

/// Traces the tile's sub-pixel lattice points again as plain samples, timed.
pub(super) fn tile(tr: &Tracer<'_>, ctx: &TileCtx, scratch: &mut BeamScratch) {
    let d = ctx.d;
    let mut pts = Vec::new();
    for b in 0..=ctx.th * d {
        for a in 0..=ctx.tw * d {
            let slot = scratch.corners.slots[ctx.index(a, b) as usize];
            if slot.0 == scratch.corners.stamp && (a % d != 0 || b % d != 0) {
                pts.push((ctx.px(a), ctx.py(b)));
            }
        }
    }
    let mut stats = RenderStats::default();
    let t = std::time::Instant::now();
    let mut acc = 0.0;
    for &(x, y) in &pts {
        acc += tr.sample(x, y, &mut scratch.sample, &mut stats)[0];
    }
    std::hint::black_box(acc);
    NANOS.fetch_add(t.elapsed().as_nanos() as u64, Ordering::Relaxed);
    POINTS.fetch_add(pts.len() as u64, Ordering::Relaxed);
}
