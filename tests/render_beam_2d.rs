//! Small things made of 2D outlines stay found (issue 18): strips 0.3 px wide extruded from
//! `square`, thin rings from `rotate_extrude` and thin extruded text, in front of a dark
//! backdrop, seen from above (one pixel per world unit). Every pixel where the `ss:16`
//! reference differs from the bare backdrop by at least 1/255 also differs with `--aa beam`:
//! the beam tracer misses nothing that supersampling shows. On failure the images go to
//! `target/tmp/beam-2d/`.

mod common;

use std::path::Path;

use common::scenes::{BACKDROP, differs, hash, top_camera};
use scadbeam::render::{Antialias, Facets, Image, Look, Prepared, RenderSettings, render};

fn draw(src: &str, aa: Antialias) -> Image {
    let s = scadbeam::pipeline::Job::from_text("/nonexistent/beam2d.scad", "beam2d.scad", src)
        .load()
        .expect("parses")
        .evaluate()
        .lower()
        .into_scene();
    let p = Prepared::new(&s, Facets::Auto);
    let settings = RenderSettings {
        look: Look::OpenScad,
        aa,
        shadows: false,
        ..RenderSettings::default()
    };
    render(&p, &top_camera(), &settings).0
}

/// 40 strips 0.3 px wide and 10 px long at assorted angles, 12 rings 0.25 px thick, and, when a
/// font is found, a line of text 0.8 px high.
fn scene(with_text: bool) -> String {
    let mut src = String::from(BACKDROP);
    for i in 0..40u64 {
        let (col, row) = ((i % 8) as f64, (i / 8) as f64);
        let x = -56.0 + col * 14.0 + 2.0 * hash(9000 + i);
        let y = 56.0 - row * 12.0 - 2.0 * hash(9100 + i);
        let a = 180.0 * hash(9200 + i);
        src += &format!(
            "color([1, 1, 1]) translate([{x}, {y}, 0]) rotate([0, 0, {a}]) \
             linear_extrude(height = 2, center = true) square([0.3, 10], center = true);\n"
        );
    }
    for i in 0..12u64 {
        let x = -55.0 + 10.0 * i as f64 + hash(9300 + i);
        let r = 1.5 + 2.0 * hash(9400 + i);
        src += &format!(
            "color([1, 0.9, 0.6]) translate([{x}, -10, 0]) rotate_extrude($fn = 48) \
             translate([{r}, 0]) square([0.25, 1]);\n"
        );
    }
    if with_text {
        src += "color([0.7, 1, 0.7]) translate([-60, -40, 0]) linear_extrude(1) \
                text(\"scadbeam finds thin text 0123456789\", size = 0.8);\n";
    }
    src
}

#[test]
fn beam_finds_thin_extruded_things() {
    let with_text = scadbeam::geom2d::text::glyph_outlines(
        &scadbeam::eval::node::TextParams {
            text: "H".into(),
            ..Default::default()
        },
        &scadbeam::geom2d::text::Fonts::new(&[]),
    )
    .is_ok_and(|g| !g.is_empty());
    if !with_text {
        // CI installs fonts-liberation; elsewhere the scene goes without its text.
        assert!(
            std::env::var("SCADBEAM_REQUIRE_CORPUS").as_deref() != Ok("1"),
            "SCADBEAM_REQUIRE_CORPUS=1 but text() finds no font (install fonts-liberation)"
        );
        eprintln!("no font for text(): the scene has no text");
    }
    let src = scene(with_text);
    let beam = draw(&src, Antialias::Beam(8));
    let reference = draw(&src, Antialias::Supersample(16));
    let bare = draw(BACKDROP, Antialias::Beam(8));
    let none = draw(&src, Antialias::None);
    let mut shown = 0;
    let mut lost = Vec::new();
    let mut none_lost = 0;
    for y in 0..reference.height {
        for x in 0..reference.width {
            let (r, b) = (reference.get(x, y), bare.get(x, y));
            if !differs(r, b) {
                continue;
            }
            shown += 1;
            if !differs(beam.get(x, y), b) {
                lost.push((x, y));
            }
            if !differs(none.get(x, y), b) {
                none_lost += 1;
            }
        }
    }
    eprintln!(
        "thin 2D things: ss:16 shows {shown} pixels, beam loses {}, none loses {none_lost}",
        lost.len()
    );
    if !lost.is_empty() {
        let d = Path::new(env!("CARGO_MANIFEST_DIR")).join("target/tmp/beam-2d");
        let _ = std::fs::create_dir_all(&d);
        for (img, name) in [(&beam, "beam.png"), (&reference, "ss16.png")] {
            if let Ok(bytes) = img.to_png(false) {
                let _ = std::fs::write(d.join(name), bytes);
            }
        }
    }
    assert!(shown > 500, "the scene shows {shown} pixels");
    // The scene is a real test: one ray per pixel loses much of it.
    assert!(
        none_lost > shown / 4,
        "none loses only {none_lost} of {shown}"
    );
    assert!(
        lost.is_empty(),
        "the beam tracer lost {} pixels: {:?}",
        lost.len(),
        &lost[..lost.len().min(20)]
    );
}
