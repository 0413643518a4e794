//! scadbeam against POV-Ray as a peer (issue 6), in one run on the same cores, the same scenes
//! and the same sizes: the paper scene (`examples/small-things.scad`), the small-objects and
//! small-shadows scenes of the beam tracer's tests (`tests/common/scenes.rs`, 128×128) and
//! three core-only OpenSCAD examples (`CSG.scad`, `example005.scad`, `example019.scad`), the
//! others at 320×240.
//!
//! Each scene is written with `-o x.pov` (`--facets smooth`, so both draw the same analytic
//! shapes) and rendered by POV-Ray at `-A`, `+A0.3 +AM1` (method 1) and method 2 over a sweep
//! of `+A0.3` to `+A0.02` at `+R3` and `+R4` (issue 19: the setting that matches the default
//! beam's error, printed last with the ratio of the times), and by scadbeam with `--aa none`, `ss:4` and `beam` (and `beam:4`, `beam:2`:
//! finest regions of 1/4 and 1/2 pixel), both on 2 threads. The error
//! of each picture is its mean absolute difference (colours in 0..1) from POV-Ray's
//! `+A0.0 +AM2 +R5` picture of the same scene (286 rays a pixel). Rays per pixel: POV-Ray's
//! `Rays` statistic (camera rays: nothing reflects or refracts) and `Shadow Ray Tests`, ours
//! primary and shadow rays. Time: POV-Ray's own parse + trace time (its process start-up, about
//! half a second, is left out) against scadbeam's prepare + render, best of three each; the
//! `wall` column adds POV-Ray's whole process (start-up, parsing, writing the PNG).
//! Misses: spheres and cylinder pixels of the small-objects scene left as the backdrop, and
//! shadow pixels of the small-shadows scene (those POV-Ray's `+R5` shows darkened) left as
//! light as the bare floor, and shadows (8-connected groups of those pixels) of which no pixel
//! is darkened.
//!
//! Every picture stays in `target/tmp/povbench/` to look at. It prints the table and writes a plot of error against rays per pixel (SVG, plotters) to
//! `target/tmp/povbench/error-vs-rays.svg`, or to the file `SCADBEAM_POV_BENCH_PLOT` names.
//! Needs `povray` on the PATH and the corpus (`../shared/corpus/`).

#[path = "../tests/common/mod.rs"]
mod common;

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

use common::scenes::{self, BACKDROP, FLOOR, SmallScene};
use scadbeam::csg::Scene;
use scadbeam::output::pov::to_pov;
use scadbeam::render::camera::Camera;
use scadbeam::render::{Antialias, Facets, Image, Look, Prepared, RenderSettings, render};
use scadbeam::snapshot::{Model, View};

#[cfg(feature = "mimalloc")]
#[global_allocator]
static ALLOCATOR: scadbeam::alloc::Allocator = scadbeam::alloc::Allocator;

const THREADS: usize = 2;
/// POV-Ray's modes: none, method 1, and method 2 swept over the threshold `+A` (0.3 to 0.02)
/// and the recursion depth `+R` (3, 4), to find the setting of the default beam's error
/// (issue 19).
const POV_MODES: [(&str, &str); 12] = [
    ("pov -A", "-A"),
    ("pov +A0.3 +AM1", "+A0.3 +AM1"),
    ("pov +A0.3 +AM2 +R3", "+A0.3 +AM2 +R3"),
    ("pov +A0.3 +AM2 +R4", "+A0.3 +AM2 +R4"),
    ("pov +A0.2 +AM2 +R3", "+A0.2 +AM2 +R3"),
    ("pov +A0.2 +AM2 +R4", "+A0.2 +AM2 +R4"),
    ("pov +A0.1 +AM2 +R3", "+A0.1 +AM2 +R3"),
    ("pov +A0.1 +AM2 +R4", "+A0.1 +AM2 +R4"),
    ("pov +A0.05 +AM2 +R3", "+A0.05 +AM2 +R3"),
    ("pov +A0.05 +AM2 +R4", "+A0.05 +AM2 +R4"),
    ("pov +A0.02 +AM2 +R3", "+A0.02 +AM2 +R3"),
    ("pov +A0.02 +AM2 +R4", "+A0.02 +AM2 +R4"),
];
const REFERENCE: &str = "+A0.0 +AM2 +R5";
const OUR_MODES: [(&str, Antialias); 5] = [
    ("scadbeam none", Antialias::None),
    ("scadbeam ss:4", Antialias::Supersample(4)),
    ("scadbeam beam", Antialias::Beam(8)),
    ("scadbeam beam:4", Antialias::Beam(4)),
    ("scadbeam beam:2", Antialias::Beam(2)),
];

enum Kind {
    Plain,
    Objects(SmallScene),
    Shadows,
}

struct Case {
    name: &'static str,
    scene: Scene,
    camera: Camera,
    settings: RenderSettings,
    kind: Kind,
}

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn work_dir() -> PathBuf {
    let d = root().join("target/tmp/povbench");
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn file_case(name: &'static str, path: &Path) -> Case {
    let model = Model::from_path(path).unwrap_or_else(|e| panic!("{} loads: {e}", path.display()));
    Case {
        name,
        camera: model.camera(&View::default_view(320, 240)),
        scene: model.scene().clone(),
        settings: RenderSettings::default(),
        kind: Kind::Plain,
    }
}

fn cases() -> Vec<Case> {
    let corpus = common::corpus_dir().expect("the corpus");
    let objects = scenes::small_objects();
    let openscad_look = RenderSettings {
        look: Look::OpenScad,
        shadows: false,
        ..RenderSettings::default()
    };
    vec![
        file_case("paper scene", &root().join("examples/small-things.scad")),
        Case {
            name: "small objects",
            scene: common::scene(&objects.src),
            camera: scenes::top_camera(),
            settings: openscad_look,
            kind: Kind::Objects(objects),
        },
        Case {
            name: "small shadows",
            scene: common::scene(&scenes::small_shadows()),
            camera: scenes::top_camera(),
            settings: RenderSettings::default(),
            kind: Kind::Shadows,
        },
        file_case("CSG", &corpus.join("examples/Basics/CSG.scad")),
        file_case("example005", &corpus.join("examples/Old/example005.scad")),
        file_case("example019", &corpus.join("examples/Old/example019.scad")),
    ]
}

/// What one POV-Ray run gave.
struct PovRun {
    image: Image,
    seconds: f64,
    /// The whole process, start-up included.
    wall: f64,
    rays: u64,
    shadow_rays: u64,
}

fn seconds_after(log: &str, key: &str) -> f64 {
    log.lines()
        .filter(|l| l.trim_start().starts_with(key))
        .filter_map(|l| {
            let a = l.rfind('(')?;
            let b = l.rfind(" seconds)")?;
            l[a + 1..b].trim().parse::<f64>().ok()
        })
        .sum()
}

fn count_after(log: &str, key: &str) -> u64 {
    log.lines()
        .find_map(|l| {
            let rest = l.trim_start().strip_prefix(key)?;
            rest.split_whitespace().next()?.parse().ok()
        })
        .unwrap_or(0)
}

fn povray(pov: &Path, w: u32, h: u32, flags: &str) -> PovRun {
    let out = pov.with_extension(format!("{}.png", flags.replace([' ', '+', '.'], "")));
    let start = Instant::now();
    let o = Command::new("povray")
        .args([
            "-D",
            "-V",
            &format!("+WT{THREADS}"),
            &format!("+W{w}"),
            &format!("+H{h}"),
        ])
        .args(["+FN8", "-UA", "File_Gamma=1.0", "-J"])
        .args(flags.split_whitespace())
        .arg(format!("+I{}", pov.display()))
        .arg(format!("+O{}", out.display()))
        .output()
        .expect("povray runs");
    let wall = start.elapsed().as_secs_f64();
    let log = String::from_utf8_lossy(&o.stderr).into_owned();
    assert!(o.status.success(), "povray failed:\n{log}");
    let img = image::open(&out).expect("povray's picture").to_rgba8();
    PovRun {
        image: Image {
            width: img.width(),
            height: img.height(),
            pixels: img.pixels().map(|p| p.0).collect(),
        },
        seconds: seconds_after(&log, "Parse Time:") + seconds_after(&log, "Trace Time:"),
        wall,
        rays: count_after(&log, "Rays:"),
        shadow_rays: count_after(&log, "Shadow Ray Tests:"),
    }
}

/// POV-Ray's picture of `scene` with these flags (best time of `runs`).
fn pov_of(
    c: &Case,
    scene: &Scene,
    settings: &RenderSettings,
    tag: &str,
    flags: &str,
    runs: usize,
) -> PovRun {
    let text = to_pov(scene, &c.camera, settings, Facets::Smooth, c.name);
    let path = work_dir().join(format!("{}{tag}.pov", c.name.replace(' ', "-")));
    std::fs::write(&path, text).unwrap();
    let mut best: Option<PovRun> = None;
    for _ in 0..runs {
        let r = povray(&path, c.camera.width(), c.camera.height(), flags);
        if best.as_ref().is_none_or(|b| r.seconds < b.seconds) {
            best = Some(r);
        }
    }
    best.unwrap()
}

fn mae(a: &Image, b: &Image) -> f64 {
    let s: u64 = a
        .pixels
        .iter()
        .zip(&b.pixels)
        .map(|(p, q)| (0..3).map(|i| u64::from(p[i].abs_diff(q[i]))).sum::<u64>())
        .sum();
    s as f64 / (a.pixels.len() as f64 * 3.0 * 255.0)
}

/// The row of one renderer mode on one scene.
struct Row {
    mode: &'static str,
    rays: f64,
    shadow_rays: f64,
    err: f64,
    seconds: f64,
    wall: f64,
    misses: Option<(usize, usize)>,
    /// Small-shadows scene: shadows missed whole, of how many.
    shadows: Option<(usize, usize)>,
}

/// What a picture misses: (objects or pixels missed, of how many).
struct Truth {
    bare: Image,
    shadow: Vec<(u32, u32)>,
}

fn missed(c: &Case, t: &Truth, img: &Image) -> Option<(usize, usize)> {
    match &c.kind {
        Kind::Plain => None,
        Kind::Objects(sc) => {
            let (s, cyl, pixels) = scenes::misses(img, &t.bare, sc, &c.camera);
            Some((s + cyl, sc.spheres.len() + pixels))
        }
        Kind::Shadows => Some((
            scenes::lost_shadow(img, &t.bare, &t.shadow).len(),
            t.shadow.len(),
        )),
    }
}

/// Shadows (8-connected groups of the truth's shadow pixels) of which `img` darkens no pixel,
/// and how many shadows there are.
fn lost_shadows(c: &Case, t: &Truth, img: &Image) -> Option<(usize, usize)> {
    if !matches!(c.kind, Kind::Shadows) {
        return None;
    }
    let groups = scenes::groups(&t.shadow);
    let lost = groups
        .iter()
        .filter(|g| scenes::lost_shadow(img, &t.bare, g).len() == g.len())
        .count();
    Some((lost, groups.len()))
}

fn truth(c: &Case, reference: &Image) -> Truth {
    match c.kind {
        Kind::Plain => Truth {
            bare: Image {
                width: 0,
                height: 0,
                pixels: vec![],
            },
            shadow: vec![],
        },
        Kind::Objects(_) => Truth {
            bare: pov_of(
                c,
                &common::scene(BACKDROP),
                &c.settings,
                ".bare",
                REFERENCE,
                1,
            )
            .image,
            shadow: vec![],
        },
        Kind::Shadows => {
            let off = RenderSettings {
                shadows: false,
                ..c.settings
            };
            let bare = pov_of(c, &common::scene(FLOOR), &c.settings, ".bare", REFERENCE, 1).image;
            let unshadowed = pov_of(c, &c.scene, &off, ".unshadowed", REFERENCE, 1).image;
            let bare_off = pov_of(
                c,
                &common::scene(FLOOR),
                &off,
                ".bare-unshadowed",
                REFERENCE,
                1,
            )
            .image;
            let shadow = scenes::shadow_pixels(reference, &bare, &unshadowed, &bare_off);
            Truth { bare, shadow }
        }
    }
}

fn main() {
    if std::env::args().any(|a| a == "--list") {
        return; // `cargo bench -- --list` and `cargo test --benches` ask only for names
    }
    let cases = cases();
    let mut all: Vec<(&'static str, Vec<Row>)> = Vec::new();
    for c in &cases {
        let (w, h) = (c.camera.width(), c.camera.height());
        let pixels = f64::from(w) * f64::from(h);
        eprintln!("== {} ({w}x{h})", c.name);
        let reference = pov_of(c, &c.scene, &c.settings, "", REFERENCE, 1);
        let t = truth(c, &reference.image);
        let mut rows = Vec::new();
        for (mode, flags) in POV_MODES {
            let r = pov_of(c, &c.scene, &c.settings, "", flags, 3);
            rows.push(Row {
                mode,
                rays: r.rays as f64 / pixels,
                shadow_rays: r.shadow_rays as f64 / pixels,
                err: mae(&r.image, &reference.image),
                seconds: r.seconds,
                wall: r.wall,
                misses: missed(c, &t, &r.image),
                shadows: lost_shadows(c, &t, &r.image),
            });
        }
        for (mode, aa) in OUR_MODES {
            let settings = RenderSettings {
                aa,
                threads: THREADS,
                ..c.settings
            };
            let mut best = f64::INFINITY;
            let mut out = None;
            for _ in 0..3 {
                let start = Instant::now();
                let prepared = Prepared::new(&c.scene, Facets::Smooth);
                let r = render(&prepared, &c.camera, &settings);
                best = best.min(start.elapsed().as_secs_f64());
                out = Some(r);
            }
            let (img, stats) = out.unwrap();
            if let Ok(png) = img.to_png(false) {
                let file = format!(
                    "{}.{}.png",
                    c.name.replace(' ', "-"),
                    mode.replace([' ', ':'], "-")
                );
                let _ = std::fs::write(work_dir().join(file), png);
            }
            rows.push(Row {
                mode,
                rays: stats.primary_rays as f64 / pixels,
                shadow_rays: stats.shadow_rays as f64 / pixels,
                err: mae(&img, &reference.image),
                seconds: best,
                wall: best,
                misses: missed(c, &t, &img),
                shadows: lost_shadows(c, &t, &img),
            });
        }
        eprintln!(
            "  {:<20} {:>8} {:>9} {:>10} {:>9} {:>9} {:>12}",
            "mode", "rays/px", "shadow/px", "MAE", "time (s)", "wall (s)", "missed"
        );
        for r in &rows {
            let mut m = r
                .misses
                .map_or(String::new(), |(m, of)| format!("{m} of {of}"));
            if let Some((l, of)) = r.shadows {
                m += &format!(" px, {l} of {of} shadows");
            }
            eprintln!(
                "  {:<20} {:>8.2} {:>9.2} {:>10.6} {:>9.4} {:>9.4} {:>12}",
                r.mode, r.rays, r.shadow_rays, r.err, r.seconds, r.wall, m
            );
        }
        eprintln!(
            "  reference {REFERENCE}: {:.1} rays/px, {:.3} s",
            reference.rays as f64 / pixels,
            reference.seconds
        );
        all.push((c.name, rows));
    }
    // Over all scenes: mean error, total time, mean rays per pixel, per mode.
    eprintln!("== all scenes");
    eprintln!(
        "  {:<20} {:>8} {:>10} {:>9} {:>9}",
        "mode", "rays/px", "mean MAE", "time (s)", "wall (s)"
    );
    let modes: Vec<&str> = all[0].1.iter().map(|r| r.mode).collect();
    // Per mode over all scenes: (mode, mean rays, mean MAE, summed time).
    let mut totals = Vec::new();
    for (i, mode) in modes.iter().enumerate() {
        let n = all.len() as f64;
        let rays = all.iter().map(|(_, r)| r[i].rays).sum::<f64>() / n;
        let err = all.iter().map(|(_, r)| r[i].err).sum::<f64>() / n;
        let secs = all.iter().map(|(_, r)| r[i].seconds).sum::<f64>();
        let wall = all.iter().map(|(_, r)| r[i].wall).sum::<f64>();
        eprintln!("  {mode:<20} {rays:>8.2} {err:>10.6} {secs:>9.4} {wall:>9.4}");
        totals.push((*mode, rays, err, secs));
    }
    // The fastest mode of one renderer (`prefix`) with at most the error `max_err`.
    let fastest = |prefix: &str, max_err: f64| {
        totals
            .iter()
            .filter(|t| t.0.starts_with(prefix) && t.2 <= max_err)
            .min_by(|a, b| a.3.total_cmp(&b.3))
            .copied()
    };
    // Equal error: the cheapest POV-Ray setting of the sweep whose mean MAE is at most the
    // default beam's, and POV-Ray's time there against the beam's.
    if let Some(&(_, _, beam_err, beam_secs)) = totals.iter().find(|t| t.0 == "scadbeam beam") {
        match fastest("pov", beam_err) {
            Some((mode, _, err, secs)) => eprintln!(
                "equal error: {mode} (MAE {err:.6} <= beam's {beam_err:.6}) takes {secs:.4} s, \
                 beam {beam_secs:.4} s: beam/POV-Ray = {:.3}",
                beam_secs / secs
            ),
            None => eprintln!(
                "equal error: no POV-Ray setting of the sweep reaches beam's MAE {beam_err:.6}"
            ),
        }
    }
    // The other way: at the lowest error of POV-Ray's sweep, the fastest scadbeam mode at most
    // that error.
    if let Some(&(pov, _, pov_err, pov_secs)) = totals
        .iter()
        .filter(|t| t.0.starts_with("pov"))
        .min_by(|a, b| a.2.total_cmp(&b.2))
        && let Some((ours, _, err, secs)) = fastest("scadbeam", pov_err)
    {
        eprintln!(
            "at POV-Ray's lowest error ({pov}, MAE {pov_err:.6}, {pov_secs:.4} s): {ours} has \
             MAE {err:.6} in {secs:.4} s = {:.3} of POV-Ray's time",
            secs / pov_secs
        );
    }
    let plot = std::env::var_os("SCADBEAM_POV_BENCH_PLOT")
        .map(PathBuf::from)
        .unwrap_or_else(|| work_dir().join("error-vs-rays.svg"));
    let points: Vec<(&str, f64, f64)> = totals.iter().map(|t| (t.0, t.1, t.2)).collect();
    draw_plot(&plot, &points);
    eprintln!("plot: {}", plot.display());
}

/// Mean error against mean camera rays per pixel, both on log scales, one labelled point a
/// mode.
fn draw_plot(path: &Path, points: &[(&str, f64, f64)]) {
    use plotters::prelude::*;
    let root = SVGBackend::new(path, (720, 480)).into_drawing_area();
    root.fill(&WHITE).unwrap();
    let (x0, x1) = (0.5, 64.0);
    let ymin = points.iter().map(|p| p.2).fold(f64::INFINITY, f64::min) / 2.0;
    let ymax = points.iter().map(|p| p.2).fold(0.0, f64::max) * 2.0;
    let mut chart = ChartBuilder::on(&root)
        .caption(
            "error against POV-Ray +A0.0 +AM2 +R5, mean over 6 scenes",
            ("sans-serif", 18),
        )
        .margin(16)
        .x_label_area_size(40)
        .y_label_area_size(70)
        .build_cartesian_2d((x0..x1).log_scale(), (ymin..ymax).log_scale())
        .unwrap();
    chart
        .configure_mesh()
        .x_desc("camera rays per pixel")
        .y_desc("mean absolute error (0..1)")
        .x_label_formatter(&|x| format!("{x}"))
        .y_label_formatter(&|y| format!("{y:.4}"))
        .draw()
        .unwrap();
    for &(name, x, y) in points {
        let color = if name.starts_with("pov") { BLUE } else { RED };
        chart
            .draw_series(std::iter::once(Circle::new((x, y), 5, color.filled())))
            .unwrap();
        // POV-Ray's labels a little lower, so that `-A` and `none` (the same point) both read.
        let ly = if name.starts_with("pov") { y * 0.9 } else { y };
        chart
            .draw_series(std::iter::once(Text::new(
                name.to_string(),
                (x * 1.08, ly),
                ("sans-serif", 13),
            )))
            .unwrap();
    }
    root.present().unwrap();
}
