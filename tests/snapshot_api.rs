//! The snapshot API (`scadbeam::snapshot`) as a user's test suite would use it, on two of the
//! project's models: insta snapshots of the CSG tree and of the silhouette, and a PNG compared
//! with a committed reference within a tolerance (`tests/reference/snapshot/`;
//! `SCADBEAM_BLESS=1` rewrites them, to be looked at before committing).

use std::path::{Path, PathBuf};

use scadbeam::render::{Antialias, Facets, RenderSettings};
use scadbeam::snapshot::{Model, PngMismatch, View, compare_png};

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn model(name: &str) -> Model {
    Model::from_path(root().join("examples").join(name)).expect("the example loads")
}

/// The PNG check of a model: default look and antialiasing at 96×72, within 2 levels on all
/// but 0.5% of the pixels.
fn png_check(m: &Model, name: &str) -> Result<(), PngMismatch> {
    let img = m.render(
        &View::default_view(96, 72),
        &RenderSettings {
            threads: 1,
            ..RenderSettings::default()
        },
        Facets::Auto,
    );
    let reference = root()
        .join("tests/reference/snapshot")
        .join(format!("{name}.png"));
    if std::env::var("SCADBEAM_BLESS").as_deref() == Ok("1") {
        std::fs::create_dir_all(reference.parent().unwrap()).unwrap();
        std::fs::write(&reference, img.to_png(true).unwrap()).unwrap();
    }
    compare_png(&img, &reference, 2, 0.005)
}

#[test]
fn csg_example_snapshots() {
    let m = model("csg.scad");
    assert!(!m.aborted());
    insta::assert_snapshot!("csg_tree", m.csg_tree());
    insta::assert_snapshot!("csg_mask", m.ascii_mask(&View::default_view(48, 24)));
    png_check(&m, "csg").unwrap();
}

#[test]
fn modules_example_snapshots() {
    let m = model("modules.scad");
    insta::assert_snapshot!("modules_tree", m.csg_tree());
    insta::assert_snapshot!("modules_mask", m.ascii_mask(&View::top(48, 24)));
    png_check(&m, "modules").unwrap();
}

/// The PNG comparison fails on another model's picture, says by how much, and writes the
/// picture beside the reference.
#[test]
fn a_different_picture_fails_the_png_check() {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("snapshot-api");
    std::fs::create_dir_all(&dir).unwrap();
    let reference = dir.join("csg.png");
    std::fs::copy(root().join("tests/reference/snapshot/csg.png"), &reference).unwrap();
    let other = model("modules.scad").render(
        &View::default_view(96, 72),
        &RenderSettings {
            aa: Antialias::None,
            ..RenderSettings::default()
        },
        Facets::Auto,
    );
    match compare_png(&other, &reference, 2, 0.005) {
        Err(PngMismatch::Pixels {
            differing, actual, ..
        }) => {
            assert!(differing > 500, "{differing}");
            assert!(actual.is_file());
        }
        other => panic!("expected a pixel mismatch, got {other:?}"),
    }
    // A size mismatch is its own error.
    let small = model("csg.scad").render(
        &View::default_view(10, 10),
        &RenderSettings::default(),
        Facets::Auto,
    );
    assert!(matches!(
        compare_png(&small, &reference, 2, 0.005),
        Err(PngMismatch::Size { .. })
    ));
}

/// A syntax error comes back as the command line draws it, with file, line and column.
#[test]
fn a_syntax_error_is_a_drawn_diagnostic() {
    let Err(e) = Model::from_source("cube(;") else {
        panic!("parsed");
    };
    let text = e.to_string();
    assert!(text.contains("model.scad:1:6"), "{text}");
}
