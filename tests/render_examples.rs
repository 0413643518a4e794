//! Reference images of the project's `examples/`: each is rendered as `scadbeam EXAMPLE -o x.png
//! --imgsize=200,150 --aa beam` would (default look with shadows, `--facets auto`) and compared
//! with the committed `tests/reference/<name>.png`.
//!
//! Tolerance: every channel of every pixel within 2 levels, except that up to 0.5% of the
//! pixels may differ more (a ray grazing an edge can land on either side when the last bit of a
//! `sin` differs between machines). On failure the test writes `target/tmp/reference/<name>.ours.png`
//! and `<name>.diff.png` (differing pixels red, the rest greyed) and says where.
//! `SCADBEAM_BLESS=1 cargo test --test render_examples` rewrites the references; look at every
//! one before committing it.

mod common;

use std::path::{Path, PathBuf};

use scadbeam::pipeline::Job;
use scadbeam::render::camera::CameraSpec;
use scadbeam::render::{Antialias, Facets, Image, RenderSettings, render};

const W: u32 = 200;
const H: u32 = 150;
/// Largest per-channel difference that counts as equal.
const CHANNEL_TOLERANCE: i32 = 2;
/// Share of pixels that may exceed it.
const MAX_DIFFERING: f64 = 0.005;

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn render_example(path: &Path) -> Image {
    let lowered = Job::from_path(path)
        .load()
        .unwrap_or_else(|_| panic!("{} loads", path.display()))
        .evaluate()
        .lower();
    assert!(
        !lowered.evaluated().aborted(),
        "{} evaluates",
        path.display()
    );
    let spec = CameraSpec {
        width: W,
        height: H,
        ..CameraSpec::default()
    };
    let camera = lowered.camera(&spec);
    let prepared = lowered.prepared(Facets::Auto);
    let settings = RenderSettings {
        aa: Antialias::Beam(8),
        ..RenderSettings::default()
    };
    render(&prepared, &camera, &settings).0
}

fn write_png(path: &Path, img: &Image) {
    std::fs::create_dir_all(path.parent().unwrap()).unwrap();
    std::fs::write(path, img.to_png(false).unwrap()).unwrap();
}

#[test]
fn examples_match_their_reference_images() {
    let mut examples: Vec<PathBuf> = std::fs::read_dir(root().join("examples"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "scad"))
        .collect();
    examples.sort();
    assert!(!examples.is_empty());
    let bless = std::env::var("SCADBEAM_BLESS").as_deref() == Ok("1");
    let out_dir = root().join("target/tmp/reference");
    let mut failures = Vec::new();
    for ex in &examples {
        let name = ex.file_stem().unwrap().to_string_lossy().into_owned();
        let ours = render_example(ex);
        let reference = root().join("tests/reference").join(format!("{name}.png"));
        if bless {
            write_png(&reference, &ours);
            continue;
        }
        let Ok(theirs) = image::open(&reference) else {
            failures.push(format!(
                "{name}: no reference image at {}",
                reference.display()
            ));
            continue;
        };
        let theirs = theirs.to_rgb8();
        if theirs.dimensions() != (W, H) {
            failures.push(format!("{name}: reference is {:?}", theirs.dimensions()));
            continue;
        }
        let mut diff = Image {
            width: W,
            height: H,
            pixels: Vec::with_capacity((W * H) as usize),
        };
        let mut differing = 0usize;
        let mut worst = 0;
        for (p, q) in ours.pixels.iter().zip(theirs.pixels()) {
            let d = (0..3)
                .map(|i| (p[i] as i32 - q.0[i] as i32).abs())
                .max()
                .unwrap();
            worst = worst.max(d);
            if d > CHANNEL_TOLERANCE {
                differing += 1;
                diff.pixels.push([255, 0, 0, 255]);
            } else {
                let g = ((p[0] as u32 + p[1] as u32 + p[2] as u32) / 6 + 128) as u8;
                diff.pixels.push([g, g, g, 255]);
            }
        }
        let share = differing as f64 / (W * H) as f64;
        if share > MAX_DIFFERING {
            write_png(&out_dir.join(format!("{name}.ours.png")), &ours);
            write_png(&out_dir.join(format!("{name}.diff.png")), &diff);
            failures.push(format!(
                "{name}: {differing} pixels ({:.2}%) differ by more than {CHANNEL_TOLERANCE} \
                 (worst {worst}); see {}",
                share * 100.0,
                out_dir.join(format!("{name}.diff.png")).display()
            ));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// The comparison can fail: a reference compared with a different model's image does.
#[test]
fn a_wrong_image_fails_the_tolerance() {
    let a = render_example(&root().join("examples/csg.scad"));
    let b = render_example(&root().join("examples/modules.scad"));
    let differing = a
        .pixels
        .iter()
        .zip(&b.pixels)
        .filter(|(p, q)| (0..3).any(|i| (p[i] as i32 - q[i] as i32).abs() > CHANNEL_TOLERANCE))
        .count();
    assert!(differing as f64 / (W * H) as f64 > MAX_DIFFERING);
}
