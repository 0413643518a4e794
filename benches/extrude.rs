//! A text-like prism (issue 18): 48 stars of 40 edges with a 16-edge hole each (2 688 edges),
//! traced ray by ray through a 200×100 grid of rays, as the exact prism (`Shape::Prism`, its
//! edge BVH) and as OpenSCAD's mesh of it (`Shape::Mesh`, a triangle BVH): criterion's
//! `extrude_prism/{exact,mesh}`.
//!
//! And two whole models (`benches/models/vase.scad`: `rotate_extrude` of a 120-point profile,
//! hollowed, `$fn = 96`; `benches/models/plate.scad`: `linear_extrude` of offset outlines with
//! holes and a gear, a scaled and a twisted extrusion), rendered at 320×240 on one thread with
//! `--aa none`, drawn from OpenSCAD's faceted mesh
//! (`--facets exact`) and from the exact primitives (`--facets smooth`):
//! `extrude_models/{model}/{aa}/{facets}`. The images' difference (mean absolute error of the
//! mesh's picture against the exact one) is printed once.

use std::hint::black_box;
use std::path::Path;

use criterion::{Criterion, criterion_group, criterion_main};
use glam::{DAffine3, DVec2, DVec3};
use scadbeam::csg::Extrusion;
use scadbeam::geom2d::Region;
use scadbeam::render::Facets;
use scadbeam::render::extruded::extrusion_shape;
use scadbeam::render::intersect::{LeafShape, prepare_mesh};
use scadbeam::render::ray::Ray;

fn text_like() -> Extrusion {
    let mut outlines = Vec::new();
    for i in 0..12 {
        for j in 0..4 {
            let c = DVec2::new(f64::from(i) * 2.0, f64::from(j) * 2.0);
            let star = (0..40)
                .map(|k| {
                    let a = std::f64::consts::TAU * f64::from(k) / 40.0;
                    let r = if k % 2 == 0 { 0.9 } else { 0.5 };
                    c + DVec2::new(a.cos(), a.sin()) * r
                })
                .collect();
            let hole = (0..16)
                .rev()
                .map(|k| {
                    let a = std::f64::consts::TAU * f64::from(k) / 16.0;
                    c + DVec2::new(a.cos(), a.sin()) * 0.2
                })
                .collect();
            outlines.push(star);
            outlines.push(hole);
        }
    }
    Extrusion::new(Region { outlines }, DVec2::ONE, 0.0, 1)
}

fn rays() -> Vec<Ray> {
    let mut out = Vec::new();
    for i in 0..200 {
        for j in 0..100 {
            let o = DVec3::new(-1.0 + f64::from(i) * 0.12, -1.0 + f64::from(j) * 0.08, 5.0);
            out.push(Ray::new(o, DVec3::new(0.3, 0.2, -1.0)));
        }
    }
    out
}

fn bench(c: &mut Criterion) {
    let e = text_like();
    let exact = LeafShape::new(&DAffine3::IDENTITY, extrusion_shape(&e, Facets::Exact), 0);
    let mesh = LeafShape::new(&DAffine3::IDENTITY, prepare_mesh(&e.faceted).shape, 0);
    let rays = rays();
    let mut g = c.benchmark_group("extrude_prism");
    for (name, leaf) in [("exact", &exact), ("mesh", &mesh)] {
        g.bench_function(name, |b| {
            b.iter(|| {
                let mut n = 0usize;
                for r in &rays {
                    n += leaf.spans(black_box(r)).len();
                }
                n
            })
        });
    }
    g.finish();
}

/// The prepared model and its default camera at 320×240.
fn model(
    name: &str,
    facets: Facets,
) -> (scadbeam::render::Prepared, scadbeam::render::camera::Camera) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("benches/models")
        .join(name);
    let lowered = scadbeam::pipeline::Job::from_path(&path)
        .load()
        .expect("parses")
        .evaluate()
        .lower();
    let spec = scadbeam::render::camera::CameraSpec {
        width: 320,
        height: 240,
        ..Default::default()
    };
    let cam = lowered.camera(&spec);
    (lowered.prepared(facets), cam)
}

fn models(c: &mut Criterion) {
    use scadbeam::render::{Antialias, RenderSettings, render};
    let mut g = c.benchmark_group("extrude_models");
    g.sample_size(10);
    for name in ["vase.scad", "plate.scad"] {
        // The beam tracer's renders take seconds each: its comparison is timed with the binary
        // (docs/benchmarks.md).
        for (aa_name, aa) in [("none", Antialias::None)] {
            let settings = RenderSettings {
                aa,
                threads: 1,
                ..RenderSettings::default()
            };
            let mut images = Vec::new();
            for (f_name, facets) in [("exact", Facets::Exact), ("smooth", Facets::Smooth)] {
                let (p, cam) = model(name, facets);
                images.push(render(&p, &cam, &settings).0);
                g.bench_function(format!("{name}/{aa_name}/{f_name}"), |b| {
                    b.iter(|| render(black_box(&p), &cam, &settings).0.width)
                });
            }
            let (a, b) = (&images[0], &images[1]);
            let n = a.pixels.len().max(1) as f64;
            let mae: f64 = a
                .pixels
                .iter()
                .zip(&b.pixels)
                .map(|(x, y)| (0..3).map(|i| f64::from(x[i].abs_diff(y[i]))).sum::<f64>() / 3.0)
                .sum::<f64>()
                / n
                / 255.0;
            eprintln!("{name} {aa_name}: mesh picture against the exact one: MAE {mae:.5}");
        }
    }
    g.finish();
}

criterion_group!(benches, bench, models);
criterion_main!(benches);
