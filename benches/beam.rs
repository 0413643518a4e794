//! The beam tracer's efficiency (issues 5 and 19), in one run: a set of models
//! (`SCADBEAM_BEAM_SET`, see [`model_files`]: by default every model of `examples/` and the
//! core-only OpenSCAD examples of the corpus that draw something), at 256×256, default look
//! (shadows on), one thread, rendered with `none`, every `ss:N` from 2 to 10, `beam` (the
//! default: 1/8 pixel, sampled edge pixels), `beam:1`, `beam:2`, `beam:4` and the paper's
//! `beam:8` with corners alone, against an `ss:16` reference (whose own noise is measured
//! against `ss:16` drawn with a second jitter seed).
//!
//! The modes are timed in interleaved rounds (`SCADBEAM_BEAM_ROUNDS`, default 3: every mode
//! once a round). First a table: per mode, all rays (primary + shadow) per pixel, the mean
//! absolute error against `ss:16` (colours in 0..1, averaged over pixels, channels and
//! models), the RMSE, the MAE on edge pixels alone (where `ss:16` differs from `none` by more
//! than two levels), the median and the best of the rounds' wall times for the whole set, with
//! the ratios to `ss:4`; then for each beam mode the `ss:N` of the same MAE (interpolated) and
//! how much longer it takes; then per model the MAE, the 99th percentile and the largest of
//! the per-pixel errors, and the median time. A plot of MAE against time goes to
//! `target/tmp/beam-bench/<set>-<side>-<threads>t.svg` (or `SCADBEAM_BEAM_PLOT`). Then criterion times the whole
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
    /// `ss:16` drawn with another jitter seed: the reference's own noise.
    reference2: Image,
    /// The pixels where antialiasing matters: the reference differs from `none` there by more
    /// than two levels in some channel.
    edges: Vec<bool>,
}

/// The modes measured when `SCADBEAM_BEAM_MODES` does not say: every `ssN` from 2 to 10,
/// `beam` (the default: 1/8 pixel, sampled edge pixels, the contrast stop), the coarser finest
/// regions and `beam:8+c0+s0+r0`, the paper's subdivision to 1/8 pixel with corners alone.
const MODES: [&str; 14] = [
    "none",
    "ss2",
    "ss3",
    "ss4",
    "ss5",
    "ss6",
    "ss7",
    "ss8",
    "ss10",
    "beam",
    "beam:1",
    "beam:2",
    "beam:4",
    "beam:8+c0+s0+r0",
];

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

/// The models of a set (`SCADBEAM_BEAM_SET`): `core` (the default: `examples/*.scad` and
/// the corpus's core-only OpenSCAD examples), `printable` (`benches/models/printable/`, written
/// the way printable models are), `dense` (`benches/models/dense/`: 1,000 small spheres) or
/// `paper` (`examples/small-things.scad`, the paper's kind of scene).
fn model_files(set: &str) -> Vec<PathBuf> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let scad_in = |dir: PathBuf| -> Vec<PathBuf> {
        let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
            .map(|d| {
                d.filter_map(|e| e.ok().map(|e| e.path()))
                    .filter(|p| p.extension().is_some_and(|x| x == "scad"))
                    .collect()
            })
            .unwrap_or_default();
        files.sort();
        files
    };
    match set {
        "printable" => return scad_in(root.join("benches/models/printable")),
        "dense" => return scad_in(root.join("benches/models/dense")),
        "paper" => return vec![root.join("examples/small-things.scad")],
        "core" => {}
        other => panic!("beam bench: unknown set `{other}` (core, printable, dense, paper)"),
    }
    let mut files = scad_in(root.join("examples"));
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

/// The set `SCADBEAM_BEAM_SET` names (`core` when it does not).
fn set_name() -> String {
    std::env::var("SCADBEAM_BEAM_SET").unwrap_or_else(|_| "core".to_string())
}

fn load(set: &str, side: u32) -> Vec<Model> {
    let mut out = Vec::new();
    for path in model_files(set) {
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
        let seed2 = RenderSettings {
            ss_seed: 1,
            ..reference_mode
        };
        let (reference2, _) = render(&prepared, &camera, &seed2);
        let (plain, _) = render(&prepared, &camera, &parse_mode("none").expect("a mode"));
        let edges = plain
            .pixels
            .iter()
            .zip(&reference.pixels)
            .map(|(p, q)| (0..3).any(|i| p[i].abs_diff(q[i]) > 2))
            .collect();
        out.push(Model {
            name,
            prepared,
            camera,
            reference,
            reference2,
            edges,
        });
    }
    out
}

/// Mean absolute difference of the RGB channels, 0..1, over the pixels `keep` holds.
fn mae_where(a: &Image, b: &Image, keep: impl Fn(usize) -> bool) -> (f64, usize) {
    let (mut sum, mut n) = (0u64, 0usize);
    for (i, (p, q)) in a.pixels.iter().zip(&b.pixels).enumerate() {
        if keep(i) {
            n += 1;
            for c in 0..3 {
                sum += u64::from(p[c].abs_diff(q[c]));
            }
        }
    }
    (sum as f64 / (n.max(1) as f64 * 3.0 * 255.0), n)
}

/// Mean absolute difference of the RGB channels, 0..1.
fn mae(a: &Image, b: &Image) -> f64 {
    mae_where(a, b, |_| true).0
}

/// Root mean square difference of the RGB channels, 0..1.
fn rmse(a: &Image, b: &Image) -> f64 {
    let mut sum = 0.0;
    for (p, q) in a.pixels.iter().zip(&b.pixels) {
        for i in 0..3 {
            let d = f64::from(p[i].abs_diff(q[i])) / 255.0;
            sum += d * d;
        }
    }
    (sum / (a.pixels.len() as f64 * 3.0)).sqrt()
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

/// Renders every model; the images, the summed statistics and each model's wall time.
fn render_all(models: &[Model], aa: RenderSettings) -> (Vec<Image>, RenderStats, Vec<f64>) {
    let mut stats = RenderStats::default();
    let mut images = Vec::new();
    let mut times = Vec::new();
    for m in models {
        let t = Instant::now();
        let (img, st) = render(&m.prepared, &m.camera, &aa);
        times.push(t.elapsed().as_secs_f64());
        stats += st;
        images.push(img);
    }
    (images, stats, times)
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n == 0 {
        return f64::NAN;
    }
    if n % 2 == 1 {
        v[n / 2]
    } else {
        (v[n / 2 - 1] + v[n / 2]) / 2.0
    }
}

/// One mode's measurements.
struct Row<'a> {
    name: &'a str,
    rays: f64,
    mae: f64,
    rmse: f64,
    edge_mae: f64,
    /// Median over the rounds of the whole set's time, and the best.
    time: f64,
    best: f64,
    per_model: Vec<(f64, (u8, u8), f64)>,
}

/// `ss:N`'s time at the MAE `err`, `N` interpolated between the measured `ss` modes whose
/// errors bracket it (linearly in both): `None` when `err` is not between two of them.
fn ss_time_at(rows: &[Row<'_>], err: f64) -> Option<(f64, f64)> {
    let mut ss: Vec<(u32, f64, f64)> = rows
        .iter()
        .filter_map(|r| Some((r.name.strip_prefix("ss")?.parse().ok()?, r.mae, r.time)))
        .collect();
    ss.sort_by_key(|x| x.0);
    ss.windows(2).find_map(|w| {
        let ((n0, e0, t0), (n1, e1, t1)) = (w[0], w[1]);
        (e0 >= err && err >= e1 && e0 > e1).then(|| {
            let f = (e0 - err) / (e0 - e1);
            (n0 as f64 + f * (n1 - n0) as f64, t0 + f * (t1 - t0))
        })
    })
}

fn efficiency(c: &mut Criterion) {
    let side = std::env::var("SCADBEAM_BEAM_BENCH_SIZE")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(256u32);
    let rounds: usize = std::env::var("SCADBEAM_BEAM_ROUNDS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(3)
        .max(1);
    let set = set_name();
    let models = load(&set, side);
    let pixels = (side as f64) * (side as f64) * models.len() as f64;
    let noise: Vec<f64> = models
        .iter()
        .map(|m| mae(&m.reference2, &m.reference))
        .collect();
    eprintln!(
        "beam bench: set {set}, {} models at {side}x{side}, {} thread(s), reference ss:16 \
         (its own noise: MAE {:.6} against ss:16 with a second seed), median of {rounds} \
         interleaved rounds",
        models.len(),
        threads(),
        noise.iter().sum::<f64>() / noise.len().max(1) as f64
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
    // Interleaved rounds: every mode once a round, so that the machine's drift falls on all.
    let mut totals = vec![Vec::new(); modes.len()];
    let mut model_times = vec![vec![Vec::new(); models.len()]; modes.len()];
    let mut outs: Vec<Option<(Vec<Image>, RenderStats)>> = modes.iter().map(|_| None).collect();
    // Per mode, the quickest round's replay floor (seconds, points); none without the feature.
    #[cfg_attr(not(feature = "replay-floor"), allow(unused_mut))]
    let mut floors: Vec<Option<(f64, u64)>> = vec![None; modes.len()];
    for _ in 0..rounds {
        for (k, &(_, aa)) in modes.iter().enumerate() {
            let (images, stats, times) = render_all(&models, aa);
            totals[k].push(times.iter().sum::<f64>());
            for (i, t) in times.into_iter().enumerate() {
                model_times[k][i].push(t);
            }
            outs[k] = Some((images, stats));
            #[cfg(feature = "replay-floor")]
            {
                let f = scadbeam::render::beamtrace::replay::take();
                if f.1 > 0 && floors[k].is_none_or(|b| f.0 < b.0) {
                    floors[k] = Some(f);
                }
            }
        }
    }
    let mut rows = Vec::new();
    for (k, &(name, _)) in modes.iter().enumerate() {
        let (images, stats) = outs[k].take().expect("one round at least");
        let n = models.len().max(1) as f64;
        let mut edge = (0.0, 0usize);
        let mut per_model = Vec::new();
        for (i, (m, img)) in models.iter().zip(&images).enumerate() {
            let (e, cnt) = mae_where(img, &m.reference, |j| m.edges[j]);
            edge = (edge.0 + e * cnt as f64, edge.1 + cnt);
            per_model.push((
                mae(img, &m.reference),
                tail(img, &m.reference),
                median(&mut model_times[k][i]),
            ));
        }
        rows.push(Row {
            name,
            rays: (stats.primary_rays + stats.shadow_rays) as f64 / pixels,
            mae: per_model.iter().map(|p| p.0).sum::<f64>() / n,
            rmse: models
                .iter()
                .zip(&images)
                .map(|(m, i)| rmse(i, &m.reference))
                .sum::<f64>()
                / n,
            edge_mae: edge.0 / edge.1.max(1) as f64,
            time: median(&mut totals[k]),
            best: totals[k].iter().copied().fold(f64::INFINITY, f64::min),
            per_model,
        });
    }
    let ss4 = rows
        .iter()
        .find(|r| r.name == "ss4")
        .map(|r| (r.rays, r.mae, r.time));
    eprintln!(
        "mode              rays/px   MAE vs ss:16   RMSE      edge MAE   median (s)   best (s)   \
         rays/ss4  MAE/ss4  time/ss4"
    );
    for r in &rows {
        let (r4, e4, t4) = ss4.unwrap_or((1.0, 1.0, 1.0));
        eprintln!(
            "{:<16} {:>8.2}   {:>12.6}   {:>8.6}  {:>8.6}   {:>10.3}   {:>8.3}   {:>8.3}  {:>7.3}  {:>8.3}",
            r.name,
            r.rays,
            r.mae,
            r.rmse,
            r.edge_mae,
            r.time,
            r.best,
            r.rays / r4,
            r.mae / e4,
            r.time / t4
        );
    }
    eprintln!("Pareto: each beam mode against ss:N at the same MAE (N interpolated):");
    for r in rows.iter().filter(|r| r.name.starts_with("beam")) {
        match ss_time_at(&rows, r.mae) {
            Some((n, t)) => eprintln!(
                "  {:<16} MAE {:.6} = ss:{n:.2}'s, which takes {t:.3} s: {:.2}x the beam's time",
                r.name,
                r.mae,
                t / r.time
            ),
            None => eprintln!(
                "  {:<16} MAE {:.6}: outside the measured ss range",
                r.name, r.mae
            ),
        }
    }
    for (&(name, _), (secs, points)) in modes
        .iter()
        .zip(&floors)
        .filter_map(|(m, f)| Some((m, (*f)?)))
    {
        let t4 = ss4.map_or(1.0, |r| r.2);
        eprintln!(
            "floor  {name}: its {points} sub-pixel corner rays traced again as samples take \
             {secs:.3} s = {:.3} of ss4's time (the times above include this replay)",
            secs / t4
        );
    }
    let measured: Vec<&str> = modes.iter().map(|m| m.0).collect();
    eprintln!(
        "per model MAE ({}), and ss:16's own noise:",
        measured.join(" ")
    );
    for (i, m) in models.iter().enumerate() {
        let e: Vec<String> = rows
            .iter()
            .map(|r| format!("{:.5}", r.per_model[i].0))
            .collect();
        eprintln!("  {:<16} {}  noise {:.5}", m.name, e.join(" "), noise[i]);
    }
    eprintln!("per model 99th percentile / largest per-pixel error, 8-bit levels:");
    for (i, m) in models.iter().enumerate() {
        let e: Vec<String> = rows
            .iter()
            .map(|r| format!("{:>3}/{:<3}", r.per_model[i].1.0, r.per_model[i].1.1))
            .collect();
        eprintln!("  {:<16} {}", m.name, e.join(" "));
    }
    eprintln!("per model median time (s):");
    for (i, m) in models.iter().enumerate() {
        let e: Vec<String> = rows
            .iter()
            .map(|r| format!("{:.4}", r.per_model[i].2))
            .collect();
        eprintln!("  {:<16} {}", m.name, e.join(" "));
    }
    let plot = std::env::var_os("SCADBEAM_BEAM_PLOT")
        .map(PathBuf::from)
        .unwrap_or_else(|| {
            let d = Path::new(env!("CARGO_MANIFEST_DIR")).join("target/tmp/beam-bench");
            let _ = std::fs::create_dir_all(&d);
            d.join(format!("{set}-{side}-{}t.svg", threads()))
        });
    let title = format!(
        "{set} ({} models), {side}x{side}, {} thread(s): MAE against ss:16 and time",
        models.len(),
        threads()
    );
    draw_plot(&plot, &title, &rows);
    eprintln!("plot: {}", plot.display());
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

/// MAE against median time, both on log scales: the `ss:N` modes joined in order of `N`
/// (blue), every other mode a labelled point (red).
fn draw_plot(path: &Path, title: &str, rows: &[Row<'_>]) {
    use plotters::prelude::*;
    let pts: Vec<&Row<'_>> = rows
        .iter()
        .filter(|r| r.mae > 0.0 && r.time > 0.0)
        .collect();
    if pts.is_empty() {
        return;
    }
    let fold = |f: fn(&Row<'_>) -> f64| {
        pts.iter()
            .map(|r| f(r))
            .fold((f64::INFINITY, 0.0f64), |(a, b), v| (a.min(v), b.max(v)))
    };
    let (t0, t1) = fold(|r| r.time);
    let (e0, e1) = fold(|r| r.mae);
    let root = SVGBackend::new(path, (760, 500)).into_drawing_area();
    root.fill(&WHITE).unwrap();
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 16))
        .margin(16)
        .x_label_area_size(40)
        .y_label_area_size(80)
        .build_cartesian_2d(
            (t0 / 1.5..t1 * 1.5).log_scale(),
            (e0 / 1.5..e1 * 1.5).log_scale(),
        )
        .unwrap();
    chart
        .configure_mesh()
        .x_desc("median wall time of the set (s)")
        .y_desc("mean absolute error against ss:16 (0..1)")
        .x_label_formatter(&|x| format!("{x:.2}"))
        .y_label_formatter(&|y| format!("{y:.4}"))
        .draw()
        .unwrap();
    let mut ss: Vec<(u32, f64, f64)> = pts
        .iter()
        .filter_map(|r| Some((r.name.strip_prefix("ss")?.parse().ok()?, r.time, r.mae)))
        .collect();
    ss.sort_by_key(|x| x.0);
    chart
        .draw_series(LineSeries::new(ss.iter().map(|x| (x.1, x.2)), BLUE))
        .unwrap();
    for r in &pts {
        let color = if r.name.starts_with("ss") { BLUE } else { RED };
        chart
            .draw_series(std::iter::once(Circle::new(
                (r.time, r.mae),
                4,
                color.filled(),
            )))
            .unwrap();
        chart
            .draw_series(std::iter::once(Text::new(
                r.name.to_string(),
                (r.time * 1.04, r.mae),
                ("sans-serif", 12),
            )))
            .unwrap();
    }
    root.present().unwrap();
}

criterion_group!(benches, efficiency);
criterion_main!(benches);
