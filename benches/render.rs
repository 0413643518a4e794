//! Renderer benchmarks (issue 4): rays per second per core on a CSG scene of 28 primitives at
//! 1024×768 with `--aa none`, with and without shadows, in the default (fitted) view and
//! filling the frame; the cost per ray at 100, 10,000 and
//! 100,000 primitives (a for-loop grid of spheres and cubes, seen whole); a sweep over image
//! size and thread count. Every group's throughput is in primary rays, so criterion prints
//! rays per second (`elem/s`); the per-core figures are the `threads=1` ones.
//!
//! Targets: at least 4 M rays/s per core with shadows off; per-ray cost at 100,000 primitives
//! at most 3× the cost at 100. Results go to `docs/benchmarks.md`.

use std::hint::black_box;
use std::path::Path;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use scadbeam::csg::{self, Scene};
use scadbeam::pipeline::Job;
use scadbeam::render::camera::{Camera, CameraSpec};
use scadbeam::render::{Antialias, Facets, Look, Prepared, RenderSettings, render};

#[cfg(feature = "mimalloc")]
#[global_allocator]
static ALLOCATOR: scadbeam::alloc::Allocator = scadbeam::alloc::Allocator;

fn scene_of(name: &str, src: &str) -> Scene {
    Job::from_text(Path::new("/nonexistent").join(name), name, src)
        .load()
        .expect("parses")
        .evaluate()
        .lower()
        .into_scene()
}

/// The default (fitted) camera at `w`×`h`.
fn camera(s: &Scene, w: u32, h: u32) -> Camera {
    let spec = CameraSpec {
        width: w,
        height: h,
        ..CameraSpec::default()
    };
    Camera::resolve(&spec, Some(csg::preview_bounds(s)))
}

fn settings(shadows: bool, threads: usize) -> RenderSettings {
    RenderSettings {
        look: Look::Shaded,
        aa: Antialias::None,
        shadows,
        threads,
        ..RenderSettings::default()
    }
}

/// `k`×`k` alternating spheres and cubes: `k²` primitives in one union.
fn grid(k: u32) -> String {
    format!(
        "k = {k}; for (i = [0:k-1], j = [0:k-1]) translate([i*3, j*3, 0]) \
         if ((i+j) % 2 == 0) sphere(1.2); else cube(2, center=true);"
    )
}

/// The `csg28` scene (`benches/models/render_csg.scad`), lowered and prepared.
fn csg28() -> (Scene, Prepared) {
    let src = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("benches/models/render_csg.scad"),
    )
    .expect("model");
    let s = scene_of("render_csg.scad", &src);
    let p = Prepared::new(&s, Facets::Auto);
    (s, p)
}

fn rays(c: &mut Criterion) {
    let (s, p) = csg28();
    // The default (fitted) view, where 13% of the rays hit the model, and the same scene
    // filling the frame (97% hit).
    let spec = CameraSpec {
        width: 1024,
        height: 768,
        ..scadbeam::render::camera::parse_camera("0,0,0,55,0,25,70").expect("camera")
    };
    let views = [
        ("rays/csg28_1024x768", camera(&s, 1024, 768)),
        (
            "rays/csg28_1024x768_filled",
            Camera::resolve(&spec, Some(csg::preview_bounds(&s))),
        ),
    ];
    for (group, cam) in &views {
        let mut g = c.benchmark_group(*group);
        g.sample_size(10);
        g.throughput(Throughput::Elements(1024 * 768));
        for (name, shadows) in [("shadows_off", false), ("shadows_on", true)] {
            let st = settings(shadows, 1);
            g.bench_function(name, |b| b.iter(|| black_box(render(&p, cam, &st))));
        }
        g.finish();
    }
}

fn per_ray(c: &mut Criterion) {
    let mut g = c.benchmark_group("per_ray/grid_1024x768");
    g.sample_size(10);
    g.throughput(Throughput::Elements(1024 * 768));
    for k in [10u32, 100, 316] {
        let s = scene_of("grid.scad", &grid(k));
        let p = Prepared::new(&s, Facets::Auto);
        let cam = camera(&s, 1024, 768);
        let st = settings(false, 1);
        g.bench_function(format!("{}_primitives", p.leaf_count()), |b| {
            b.iter(|| black_box(render(&p, &cam, &st)))
        });
    }
    g.finish();
}

fn sweep(c: &mut Criterion) {
    let (s, p) = csg28();
    let mut g = c.benchmark_group("sweep/csg28_shadows_on");
    g.sample_size(10);
    for side in [256u32, 512, 1024] {
        let cam = camera(&s, side, side);
        g.throughput(Throughput::Elements(u64::from(side) * u64::from(side)));
        for threads in [1usize, 2] {
            let st = settings(true, threads);
            g.bench_function(format!("{side}x{side}/threads={threads}"), |b| {
                b.iter(|| black_box(render(&p, &cam, &st)))
            });
        }
    }
    g.finish();
}

criterion_group!(benches, rays, per_ray, sweep);
criterion_main!(benches);
