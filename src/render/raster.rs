//! Turning a prepared scene and a camera into pixels: the image is cut into [`TILE`]-pixel
//! tiles, which rayon hands to workers, one kind per antialiasing mode, each with its own
//! scratch space: the point sampler's worker (`--aa none`, one ray through each pixel centre,
//! or `--aa ss:N`, N×N stratified samples) and the beam tracer's (`--aa beam`).
//!
//! Every pixel is a pure function of the scene, the camera, the settings and its own
//! coordinates: tiles are rendered in any order on any number of threads and copied into the
//! image by position, so the bits never depend on `--threads`.

use rayon::prelude::*;

use super::beamtrace::{self, BeamScratch, Split, draw_subdivision};
use super::camera::Camera;
use super::image::Image;
use super::sampler::{SampleScratch, Tracer};
use super::scene::{NodeMask, Prepared};
use super::settings::{Antialias, RenderSettings};
use super::shade::Rgba;
use super::stats::RenderStats;

use super::settings::MAX_THREADS;

/// Tiles are this many pixels square (the last row and column may be smaller).
pub const TILE: u32 = 32;

/// Renders `scene` through `camera`.
pub fn render(
    scene: &Prepared,
    camera: &Camera,
    settings: &RenderSettings,
) -> (Image, RenderStats) {
    let (img, stats, _) = render_tiles(scene, camera, settings, false, None);
    (img, stats)
}

/// [`render`], calling `progress(done, total)` (in tiles) after each tile, from any worker.
/// The picture is the same.
pub fn render_with_progress(
    scene: &Prepared,
    camera: &Camera,
    settings: &RenderSettings,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> (Image, RenderStats) {
    let (img, stats, _) = render_tiles(scene, camera, settings, false, Some(progress));
    (img, stats)
}

/// [`render`], and with the beam tracer a picture of its region tree over the image (the
/// paper's Image 2), [`super::beamtrace::DEBUG_SCALE`] times larger, each split region
/// outlined in the colour of why it was split. `None` for the other modes.
pub fn render_with_subdivision(
    scene: &Prepared,
    camera: &Camera,
    settings: &RenderSettings,
) -> (Image, RenderStats, Option<Image>) {
    let (img, stats, splits) = render_tiles(scene, camera, settings, true, None);
    let debug = matches!(settings.aa, Antialias::Beam(_)).then(|| draw_subdivision(&img, &splits));
    (img, stats, debug)
}

/// One tile's pixels (straight 8-bit RGBA, row by row), what it counted, and the regions the
/// beam tracer split in it (when it records them).
type TileOut = (Vec<[u8; 4]>, RenderStats, Vec<Split>);

/// Renders tiles in one antialiasing mode; each rayon worker holds one, with its scratch space.
trait Worker {
    /// Renders the tile whose top-left pixel is `(x0, y0)`.
    fn tile(&mut self, tr: &Tracer<'_>, x0: u32, y0: u32) -> TileOut;
}

/// `--aa none` and `--aa ss:N`: point samples through each pixel.
#[derive(Default)]
struct SampleWorker {
    scratch: SampleScratch,
}

impl Worker for SampleWorker {
    fn tile(&mut self, tr: &Tracer<'_>, x0: u32, y0: u32) -> TileOut {
        let scratch = &mut self.scratch;
        let (x1, y1) = tile_mask(tr, x0, y0, &mut scratch.mask);
        let mut out = Vec::with_capacity(((x1 - x0) * (y1 - y0)) as usize);
        let mut stats = RenderStats::default();
        for y in y0..y1 {
            for x in x0..x1 {
                let c = pixel(tr, x, y, scratch, &mut stats);
                out.push(tr.finish(c));
            }
        }
        (out, stats, Vec::new())
    }
}

/// `--aa beam:D`: the beam tracer, with regions down to `1/finest` pixel.
struct BeamWorker {
    finest: u32,
    scratch: BeamScratch,
}

impl Worker for BeamWorker {
    fn tile(&mut self, tr: &Tracer<'_>, x0: u32, y0: u32) -> TileOut {
        // The tile's node mask, for tracing corner rays through the CSG tree (as the other modes).
        let (x1, y1) = tile_mask(tr, x0, y0, &mut self.scratch.sample.mask);
        beamtrace::tile(tr, self.finest, (x0, y0, x1, y1), &mut self.scratch)
    }
}

fn render_tiles(
    scene: &Prepared,
    camera: &Camera,
    settings: &RenderSettings,
    record: bool,
    progress: Option<&(dyn Fn(usize, usize) + Sync)>,
) -> (Image, RenderStats, Vec<Split>) {
    let (w, h) = (camera.width(), camera.height());
    let tiles: Vec<(u32, u32)> = (0..h.div_ceil(TILE))
        .flat_map(|ty| (0..w.div_ceil(TILE)).map(move |tx| (tx * TILE, ty * TILE)))
        .collect();
    let mut tracer = Tracer::new(scene, camera, settings);
    tracer.record = record;
    let tracer = tracer;
    let results = match settings.aa {
        Antialias::Beam(d) => run_tiles(&tracer, &tiles, progress, || BeamWorker {
            finest: d,
            scratch: BeamScratch::default(),
        }),
        Antialias::None | Antialias::Supersample(_) => {
            run_tiles(&tracer, &tiles, progress, SampleWorker::default)
        }
    };
    let mut img = Image {
        width: w,
        height: h,
        pixels: vec![[0; 4]; (w as usize) * (h as usize)],
    };
    let mut stats = RenderStats::default();
    let mut splits = Vec::new();
    for (&(x0, y0), (px, st, sp)) in tiles.iter().zip(results) {
        stats += st;
        splits.extend(sp);
        let tw = TILE.min(w - x0);
        for (i, row) in px.chunks(tw as usize).enumerate() {
            let y = y0 + i as u32;
            let at = (y * w + x0) as usize;
            img.pixels[at..at + row.len()].copy_from_slice(row);
        }
    }
    (img, stats, splits)
}

/// Renders `tiles` with workers made by `make` (one per rayon worker, or one for
/// `--threads 1`), in the order of `tiles`.
fn run_tiles<W: Worker>(
    tracer: &Tracer<'_>,
    tiles: &[(u32, u32)],
    progress: Option<&(dyn Fn(usize, usize) + Sync)>,
    make: impl Fn() -> W + Sync + Send,
) -> Vec<TileOut> {
    let settings = tracer.settings;
    let done = std::sync::atomic::AtomicUsize::new(0);
    let total = tiles.len();
    let one = |worker: &mut W, x0: u32, y0: u32| {
        let out = worker.tile(tracer, x0, y0);
        if let Some(p) = progress {
            let n = done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
            p(n, total);
        }
        out
    };
    let run = |tiles: &[(u32, u32)]| -> Vec<TileOut> {
        tiles
            .par_iter()
            .map_init(&make, |worker, &(x0, y0)| one(worker, x0, y0))
            .collect()
    };
    if settings.threads == 1 {
        let mut worker = make();
        tiles
            .iter()
            .map(|&(x0, y0)| one(&mut worker, x0, y0))
            .collect()
    } else if settings.threads == 0 {
        run(tiles)
    } else {
        match rayon::ThreadPoolBuilder::new()
            .num_threads(settings.threads.min(MAX_THREADS))
            .build()
        {
            Ok(pool) => pool.install(|| run(tiles)),
            Err(_) => run(tiles),
        }
    }
}

/// Marks in `mask` the tile's candidate nodes: those whose boxes meet the rays through the
/// tile at `(x0, y0)`, with one pixel of margin all round so that every sample position is
/// well inside. Returns the tile's far corner (the last tiles may be smaller).
fn tile_mask(tr: &Tracer<'_>, x0: u32, y0: u32, mask: &mut NodeMask) -> (u32, u32) {
    let (w, h) = (tr.camera.width(), tr.camera.height());
    let (x1, y1) = ((x0 + TILE).min(w), (y0 + TILE).min(h));
    let frustum = tr.camera.frustum(
        x0 as f64 - 1.0,
        y0 as f64 - 1.0,
        x1 as f64 + 1.0,
        y1 as f64 + 1.0,
    );
    tr.scene.cull(&frustum, mask);
    (x1, y1)
}

/// The premultiplied colour of pixel `(x, y)`: one sample at its centre, or N×N stratified
/// ones (`--aa ss:N`).
fn pixel(
    tr: &Tracer<'_>,
    x: u32,
    y: u32,
    scratch: &mut SampleScratch,
    stats: &mut RenderStats,
) -> Rgba {
    match tr.settings.aa {
        Antialias::None | Antialias::Beam(_) => {
            tr.sample(x as f64 + 0.5, y as f64 + 0.5, scratch, stats)
        }
        Antialias::Supersample(n) => {
            let mut acc = [0.0; 4];
            for s in 0..n * n {
                let (jx, jy) = jitter(x, y, s, tr.settings.ss_seed);
                let sx = x as f64 + ((s % n) as f64 + jx) / n as f64;
                let sy = y as f64 + ((s / n) as f64 + jy) / n as f64;
                let c = tr.sample(sx, sy, scratch, stats);
                for i in 0..4 {
                    acc[i] += c[i];
                }
            }
            let k = 1.0 / (n * n) as f64;
            acc.map(|c| c * k)
        }
    }
}

/// A position in `[0, 1)²` from a pixel, a sample index and a seed: a hash, the same on every
/// run (seed `0`: the default pattern).
fn jitter(x: u32, y: u32, s: u32, seed: u64) -> (f64, f64) {
    let mut z = ((x as u64) | ((y as u64) << 24) | ((s as u64) << 48))
        ^ seed.wrapping_mul(0xd1b5_4a32_d192_ed03);
    let mut next = || {
        // splitmix64
        z = z.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut v = z;
        v = (v ^ (v >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        v = (v ^ (v >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        v ^= v >> 31;
        (v >> 11) as f64 / (1u64 << 53) as f64
    };
    (next(), next())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn jitter_is_in_the_cell_and_repeatable() {
        for s in 0..64 {
            let (a, b) = jitter(7, 9, s, 0);
            assert!((0.0..1.0).contains(&a) && (0.0..1.0).contains(&b));
            assert_eq!(jitter(7, 9, s, 0), (a, b));
            assert_ne!(jitter(7, 9, s, 1), (a, b));
        }
        assert_ne!(jitter(7, 9, 0, 0), jitter(9, 7, 0, 0));
    }
}
