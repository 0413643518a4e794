//! The beam tracer's efficiency (issues 5 and 19), in one run: every model of `examples/` and
//! the core-only OpenSCAD examples of the corpus (`../shared/corpus/openscad/examples/`, those
//! that draw something), at 256×256, default look (shadows on), one thread, rendered with
//! `none`, `ss:2`, `ss:4`, `ss:8`, `beam` (the default: 1/8 pixel, sampled edge pixels),
//! `beam:2`, `beam:4` and the paper's `beam:8` with corners alone, against an `ss:16`
//! reference.
//!
//! First a table: per mode, all rays (primary + shadow) per pixel, the mean absolute error
//! against `ss:16` (colours in 0..1, averaged over pixels, channels and models), and the best of
//! three wall times for the whole set, with the ratios to `ss:4`; then per model the MAE, and
//! the 99th percentile and the largest of the per-pixel errors. Then criterion times the whole
//! set once per mode (`beam_efficiency/<mode>`). The claim checked by eye and recorded in
//! `docs/benchmarks.md`: `beam` has at most `ss:4`'s error, a third of its rays and a third of
//! its time. `SCADBEAM_BEAM_BENCH_SIZE=N` changes the image side; `SCADBEAM_BEAM_TABLE_ONLY=1`
//! prints the tables and skips criterion; `SCADBEAM_BEAM_THREADS=N` renders on N threads;
//! `SCADBEAM_BEAM_MODES=beam,ss4` measures only those modes (any `ssN`, and
//! `beam[:D][+cL][+sN][+rL]`: see [`parse_mode`]).
//! With `--features replay-floor` it also prints, for each beam mode, the time its sub-pixel
//! corner rays take when traced again as plain samples: a floor under any beam tracer that
//! traces a ray per lattice point (the beam modes' own times then include the replay).

use std::hint::black_box;
use std::path::{Path, PathBuf};
use std::time::Instant;

use criterion::{Criterion, criterion_group, criterion_main};
use scadbeam::pipeline::Job;
use scadbeam::render::camera::{Camera, CameraSpec};
use scadbeam::render::{Antialias, Facets, Image, Prepared, RenderSettings, RenderStats, render};

#[cfg(feature = "mimalloc")]
#[global_allocator]
static ALLOCATOR: scadbeam::alloc::Allocator = scadbeam::alloc::Allocator;

struct Model {
    name: String,
    prepared: Prepared,
    camera: Camera,
    reference: Image,
}

/// The modes measured when `SCADBEAM_BEAM_MODES` does not say: `beam` is the default (1/8
/// pixel, sampled edge pixels, the contrast stop), `beam:8+c0+s0+r0` the paper's subdivision
/// to 1/8 pixel with corners alone.
const MODES: [&str; 8] = [
    "none",
    "ss2",
    "ss4",
    "ss8",
    "beam",
    "beam:2",
    "beam:4",
    "beam:8+c0+s0+r0",
];

/// Worker threads: `SCADBEAM_BEAM_THREADS` (default 1), for every mode and the reference.
fn threads() -> usize {
    std::env::var("SCADBEAM_BEAM_THREADS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(1)
}

/// A mode's name as the bench spells it: `none`, `ssN`, `beam` (the default) or `beam:D`
/// with the default estimator settings, then optionally `+cL` (the contrast stop at `L`
/// levels), `+sN` (`N × N` rays inside each ambiguous finest region) and `+rL` (refined where
/// they spread over `L` levels): `beam:8+c0+s0+r0`, `beam:2+s1`.
fn parse_mode(name: &str) -> Option<RenderSettings> {
    let mut parts = name.split('+');
    let base = parts.next()?;
    let mut s = RenderSettings {
        threads: threads(),
        ..RenderSettings::default()
    };
    s.aa = match base {
        "none" => Antialias::None,
        "beam" => Antialias::default(),
        _ => {
            if let Some(n) = base.strip_prefix("ss") {
                Antialias::Supersample(n.parse().ok()?)
            } else {
                Antialias::Beam(base.strip_prefix("beam:")?.parse().ok()?)
            }
        }
    };
    for p in parts {
        if let Some(c) = p.strip_prefix('c') {
            s.beam_contrast = c.parse().ok()?;
        } else if let Some(r) = p.strip_prefix('r') {
            s.beam_refine = r.parse().ok()?;
        } else {
            s.beam_samples = p.strip_prefix('s')?.parse().ok()?;
        }
    }
    Some(s)
}

fn model_files() -> Vec<PathBuf> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut files: Vec<PathBuf> = std::fs::read_dir(root.join("examples"))
        .map(|d| {
            d.filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| p.extension().is_some_and(|x| x == "scad"))
                .collect()
        })
        .unwrap_or_default();
    files.sort();
    let corpus = root.join("../shared/corpus/openscad");
    match std::fs::read_to_string(corpus.join("core-only-2021.01-ok.txt")) {
        Ok(list) => files.extend(
            list.lines()
                .filter(|l| l.starts_with("examples/"))
                .map(|l| corpus.join(l.trim())),
        ),
        Err(_) => eprintln!(
            "beam bench: {} is missing; measuring examples/ only",
            corpus.display()
        ),
    }
    files
}

fn load(side: u32) -> Vec<Model> {
    let mut out = Vec::new();
    for path in model_files() {
        let Ok(src) = std::fs::read_to_string(&path) else {
            continue;
        };
        let name = path
            .file_stem()
            .unwrap_or_default()
            .to_string_lossy()
            .to_string();
        let Ok(loaded) = Job::from_text(&path, &name, src).load() else {
            continue;
        };
        let lowered = loaded.evaluate().lower();
        let spec = CameraSpec {
            width: side,
            height: side,
            ..CameraSpec::default()
        };
        let camera = lowered.camera(&spec);
        let prepared = lowered.prepared(Facets::Auto);
        if prepared.root().is_none() {
            continue; // draws nothing
        }
        let reference_mode = parse_mode("ss16").expect("ss16 is a mode");
        let (reference, _) = render(&prepared, &camera, &reference_mode);
        out.push(Model {
            name,
            prepared,
            camera,
            reference,
        });
    }
    out
}

/// Mean absolute difference of the RGB channels, 0..1.
fn mae(a: &Image, b: &Image) -> f64 {
    let mut sum = 0u64;
    for (p, q) in a.pixels.iter().zip(&b.pixels) {
        for i in 0..3 {
            sum += u64::from(p[i].abs_diff(q[i]));
        }
    }
    sum as f64 / (a.pixels.len() as f64 * 3.0 * 255.0)
}

/// The 99th percentile and the largest of the per-pixel errors (the largest channel's
/// difference, 8-bit levels).
fn tail(a: &Image, b: &Image) -> (u8, u8) {
    let mut e: Vec<u8> = a
        .pixels
        .iter()
        .zip(&b.pixels)
        .map(|(p, q)| (0..3).map(|i| p[i].abs_diff(q[i])).max().unwrap_or(0))
        .collect();
    e.sort_unstable();
    let p99 = e.get(e.len() * 99 / 100).copied().unwrap_or(0);
    (p99, e.last().copied().unwrap_or(0))
}

fn render_all(models: &[Model], aa: RenderSettings) -> (Vec<Image>, RenderStats) {
    let mut stats = RenderStats::default();
    let mut images = Vec::new();
    for m in models {
        let (img, st) = render(&m.prepared, &m.camera, &aa);
        stats += st;
        images.push(img);
    }
    (images, stats)
}

fn efficiency(c: &mut Criterion) {
    let side = std::env::var("SCADBEAM_BEAM_BENCH_SIZE")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(256u32);
    let models = load(side);
    let pixels = (side as f64) * (side as f64) * models.len() as f64;
    eprintln!(
        "beam bench: {} models at {side}x{side}, {} thread(s), reference ss:16",
        models.len(),
        threads()
    );
    let only = std::env::var("SCADBEAM_BEAM_MODES").ok();
    let names: Vec<String> = match &only {
        Some(o) => o.split(',').map(str::to_string).collect(),
        None => MODES.iter().map(|m| m.to_string()).collect(),
    };
    let modes: Vec<(&str, RenderSettings)> = names
        .iter()
        .filter_map(|n| match parse_mode(n) {
            Some(m) => Some((n.as_str(), m)),
            None => {
                eprintln!("beam bench: unknown mode `{n}`");
                None
            }
        })
        .collect();
    let mut rows = Vec::new();
    let mut floors: Vec<(&str, (f64, u64))> = Vec::new();
    for &(name, aa) in &modes {
        let mut best = f64::INFINITY;
        let mut out = None;
        #[cfg_attr(not(feature = "replay-floor"), allow(unused_mut))]
        let mut floor = (f64::INFINITY, 0u64);
        for _ in 0..3 {
            let t = Instant::now();
            let r = render_all(&models, aa);
            best = best.min(t.elapsed().as_secs_f64());
            out = Some(r);
            #[cfg(feature = "replay-floor")]
            {
                let f = scadbeam::render::beamtrace::replay::take();
                if f.1 > 0 && f.0 < floor.0 {
                    floor = f;
                }
            }
        }
        if floor.1 > 0 {
            floors.push((name, floor));
        }
        let (images, stats) = out.expect("three runs");
        let errs: Vec<f64> = models
            .iter()
            .zip(&images)
            .map(|(m, i)| mae(i, &m.reference))
            .collect();
        let tails: Vec<(u8, u8)> = models
            .iter()
            .zip(&images)
            .map(|(m, i)| tail(i, &m.reference))
            .collect();
        let err = errs.iter().sum::<f64>() / errs.len().max(1) as f64;
        let rays = (stats.primary_rays + stats.shadow_rays) as f64 / pixels;
        rows.push((name, rays, err, best, errs, tails));
    }
    let ss4 = rows.iter().find(|r| r.0 == "ss4").map(|r| (r.1, r.2, r.3));
    eprintln!("mode   rays/px   MAE vs ss:16   time (s)   rays/ss4  MAE/ss4  time/ss4");
    for (name, rays, err, t, _, _) in &rows {
        let (r4, e4, t4) = ss4.unwrap_or((1.0, 1.0, 1.0));
        eprintln!(
            "{name:<6} {rays:>8.2}   {err:>12.6}   {t:>8.3}   {:>8.3}  {:>7.3}  {:>8.3}",
            rays / r4,
            err / e4,
            t / t4
        );
    }
    for (name, (secs, points)) in &floors {
        let t4 = ss4.map_or(1.0, |r| r.2);
        eprintln!(
            "floor  {name}: its {points} sub-pixel corner rays traced again as samples take \
             {secs:.3} s = {:.3} of ss4's time (the times above include this replay)",
            secs / t4
        );
    }
    let measured: Vec<&str> = modes.iter().map(|m| m.0).collect();
    eprintln!("per model MAE ({}):", measured.join(" "));
    for (i, m) in models.iter().enumerate() {
        let e: Vec<String> = rows.iter().map(|r| format!("{:.5}", r.4[i])).collect();
        eprintln!("  {:<14} {}", m.name, e.join(" "));
    }
    eprintln!("per model 99th percentile / largest per-pixel error, 8-bit levels:");
    for (i, m) in models.iter().enumerate() {
        let e: Vec<String> = rows
            .iter()
            .map(|r| format!("{:>3}/{:<3}", r.5[i].0, r.5[i].1))
            .collect();
        eprintln!("  {:<14} {}", m.name, e.join(" "));
    }
    if std::env::var_os("SCADBEAM_BEAM_TABLE_ONLY").is_some() {
        return;
    }
    let mut g = c.benchmark_group("beam_efficiency");
    g.sample_size(10);
    for &(name, aa) in &modes {
        g.bench_function(name, |b| b.iter(|| black_box(render_all(&models, aa))));
    }
    g.finish();
}

criterion_group!(benches, efficiency);
criterion_main!(benches);
