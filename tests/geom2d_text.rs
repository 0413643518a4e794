//! `text()` outlines (`geom2d::text`) against OpenSCAD 2021.01.
//!
//! The expected boxes were measured with Debian's `openscad 2021.01` exporting SVG:
//!
//! ```text
//! printf 'use <LiberationSans-Regular.ttf>\n$fn=0;$fa=12;$fs=2;\ntext("Hello", size=10);\n' > m.scad
//! openscad -o m.svg m.scad      # then the min/max of the path's vertices (y negated)
//! ```
//!
//! with the corpus' Liberation Sans 2.00.1 (`tests/data/ttf/liberation-2.00.1`, registered
//! with `use <…>` as OpenSCAD's own text tests do), or the system's Liberation fonts (Debian's
//! fonts-liberation 2.1) for Bold, Serif and Mono. OpenSCAD's SVG has 6 significant digits and
//! its vertices are truncated to 2⁻¹⁶ by Clipper, and it hints the glyphs (1/64 pixel at
//! 2170 ppem, 1e-5·size); the tolerance, 2e-4, covers the three.
//!
//! Without the corpus' font (or the system's, for the tests that need them) a test says so and
//! passes, unless `SCADBEAM_REQUIRE_CORPUS=1` makes it fail.

use std::path::{Path, PathBuf};

use glam::DVec2;
use scadbeam::eval::node::TextParams;
use scadbeam::geom2d::signed_area;
use scadbeam::geom2d::text::{Fonts, glyph_outlines, text_outlines};

const TOL: f64 = 2e-4;

fn corpus_ttf(rel: &str) -> Option<PathBuf> {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../shared/corpus/openscad/tests/data/ttf")
        .join(rel);
    if p.is_file() {
        return Some(p);
    }
    skip(&format!("{} is missing", p.display()));
    None
}

fn skip(why: &str) {
    if std::env::var("SCADBEAM_REQUIRE_CORPUS").as_deref() == Ok("1") {
        panic!("SCADBEAM_REQUIRE_CORPUS=1 but {why}");
    }
    println!("SKIPPED: {why}");
}

/// Only the corpus' Liberation Sans 2.00.1: the font of OpenSCAD's text tests.
fn liberation_2001() -> Option<Fonts> {
    corpus_ttf("liberation-2.00.1/LiberationSans-Regular.ttf").map(|f| Fonts::only(&[f]))
}

/// The system's fonts, when `font` resolves to a Liberation file.
fn system_with(font: &str, file: &str) -> Option<Fonts> {
    let fonts = Fonts::new(&[]);
    match fonts.resolve(font) {
        Some((path, _, _)) if path.file_name().is_some_and(|n| n == file) => Some(fonts),
        other => {
            skip(&format!(
                "{font} is not the system's {file} (found {other:?})"
            ));
            None
        }
    }
}

fn params(text: &str, size: f64) -> TextParams {
    TextParams {
        text: text.into(),
        size,
        ..TextParams::default()
    }
}

fn outlines(p: &TextParams, fonts: &Fonts) -> Vec<Vec<DVec2>> {
    glyph_outlines(p, fonts).expect("a font")
}

fn bbox(o: &[Vec<DVec2>]) -> [f64; 4] {
    let mut b = [f64::MAX, f64::MAX, f64::MIN, f64::MIN];
    for v in o.iter().flatten() {
        b = [b[0].min(v.x), b[1].min(v.y), b[2].max(v.x), b[3].max(v.y)];
    }
    b
}

fn vertices(o: &[Vec<DVec2>]) -> usize {
    o.iter().map(Vec::len).sum()
}

#[track_caller]
fn assert_box(o: &[Vec<DVec2>], want: [f64; 4]) {
    let b = bbox(o);
    for k in 0..4 {
        assert!(
            (b[k] - want[k]).abs() < TOL,
            "box {b:?}, OpenSCAD's {want:?} (coordinate {k})"
        );
    }
}

#[test]
fn hello_matches_openscad() {
    let Some(fonts) = liberation_2001() else {
        return;
    };
    // OpenSCAD: 7 contours, 140 vertices, box 1.1393 -0.13559 30.5057 10.0634, area 99.5366.
    let o = outlines(&params("Hello", 10.0), &fonts);
    assert_eq!(o.len(), 7);
    assert_eq!(vertices(&o), 140);
    assert_box(&o, [1.1393, -0.13559, 30.5057, 10.0634]);
    let area: f64 = o.iter().map(|c| signed_area(c)).sum();
    assert!((area.abs() - 99.5366).abs() < 2e-3, "area {area}");
    // `text("Hello", 4, $fn = 5)`: 2-point curves; 82 vertices, 0.45572 -0.05423 12.2023 4.02534.
    let mut p = params("Hello", 4.0);
    p.frag.fn_ = 5.0;
    let o = outlines(&p, &fonts);
    assert_eq!(vertices(&o), 82);
    assert_box(&o, [0.45572, -0.05423, 12.2023, 4.02534]);
}

#[test]
fn scale_and_pitch_of_h() {
    let Some(fonts) = liberation_2001() else {
        return;
    };
    // 'H': stem at 168 font units → 1.1393, cap 1409 units → 9.5548
    // (OpenSCAD's SVG: 9.55479 after Clipper's truncation to 2⁻¹⁶).
    let o = outlines(&params("H", 10.0), &fonts);
    assert_eq!(vertices(&o), 12);
    assert_box(&o, [1.1393, 0.0, 8.89699, 9.55479]);
    // 'HH': the advance (1479 units) is divided by 1.024e5, not 1e5: pitch 9.795.
    let hh = outlines(&params("HH", 10.0), &fonts);
    let pitch = bbox(&hh)[2] - bbox(&o)[2];
    assert!((pitch - 9.795).abs() < TOL, "pitch {pitch}");
    // spacing = 1.5 multiplies the advance only: box right at 23.5895.
    let mut p = params("HH", 10.0);
    p.spacing = 1.5;
    assert_box(&outlines(&p, &fonts), [1.1393, 0.0, 23.5895, 9.55479]);
}

#[test]
fn curve_points_follow_the_fragments() {
    let Some(fonts) = liberation_2001() else {
        return;
    };
    // Liberation 2.00.1's 'o' is 15 quadratic segments (and no line); each becomes
    // max(floor(fragments(10)/8) + 1, 2) points: $fn = 0 → 30 fragments → 4 points.
    // OpenSCAD: 60, 30, 45, 90 vertices.
    for (fn_, want) in [(0.0, 60), (8.0, 30), (16.0, 45), (40.0, 90)] {
        let mut p = params("o", 10.0);
        p.frag.fn_ = fn_;
        let o = outlines(&p, &fonts);
        assert_eq!(o.len(), 2, "$fn = {fn_}");
        assert_eq!(vertices(&o), want, "$fn = {fn_}");
        assert_box(&o, [0.58319, -0.13559, 7.14069, 7.47289]);
    }
}

#[test]
fn halign_and_valign_shift_as_2021_01() {
    let Some(fonts) = liberation_2001() else {
        return;
    };
    let shifted = |text: &str, h: &str, v: &str| {
        let mut p = params(text, 10.0);
        p.halign = h.into();
        p.valign = v.into();
        outlines(&p, &fonts)
    };
    // halign: right −width, center −width/2 (width = Σ advances / 1.024e5).
    assert_box(
        &shifted("scadbeam 123", "right", "baseline"),
        [-88.5899, -0.13559, -0.42975, 10.0634],
    );
    assert_box(
        &shifted("scadbeam 123", "center", "baseline"),
        [-44.1017, -0.13559, 44.0584, 10.0634],
    );
    // valign from the grid-fitted boxes / 1.024e5: 'Hg' top leaves 0.2235 above y = 0.
    assert_box(
        &shifted("Hg", "left", "top"),
        [1.1393, -12.2132, 16.6237, 0.22354],
    );
    assert_box(
        &shifted("Hg", "left", "center"),
        [1.1393, -6.13824, 16.6237, 6.29854],
    );
    assert_box(
        &shifted("Hg", "left", "bottom"),
        [1.1393, -0.06325, 16.6237, 12.3735],
    );
}

#[test]
fn unknown_alignment_is_left_baseline_with_messages() {
    let Some(fonts) = liberation_2001() else {
        return;
    };
    let mut p = params("Hg", 10.0);
    p.halign = "middle".into();
    p.valign = "mid".into();
    let t = text_outlines(&p, &fonts).unwrap();
    assert_eq!(t.outlines, outlines(&params("Hg", 10.0), &fonts));
    // 2021.01's words.
    assert_eq!(
        t.warnings,
        [
            "Unknown value for the halign parameter (use \"left\", \"right\" or \"center\"): 'middle'",
            "Unknown value for the valign parameter (use \"baseline\", \"bottom\", \"top\" or \"center\"): 'mid'",
        ]
    );
}

#[test]
fn top_to_bottom_uses_freetypes_vertical_metrics() {
    let Some(fonts) = liberation_2001() else {
        return;
    };
    // Liberation has no vmtx: FreeType's made-up vertical metrics.
    // OpenSCAD `direction = "ttb"`: -3.75815 -60.9986 3.99953 -1.47205.
    let mut p = params("Hello", 10.0);
    p.direction = "ttb".into();
    assert_box(
        &outlines(&p, &fonts),
        [-3.75815, -60.9986, 3.99953, -1.47205],
    );
}

#[test]
fn missing_family_falls_back() {
    let Some(fonts) = liberation_2001() else {
        return;
    };
    // An unknown family is Liberation Sans (OpenSCAD's fonts.conf alias for sans-serif).
    // Debian's 2021.01, whose fontconfig lacks that alias, picks DejaVu Sans instead.
    let mut p = params("Hg", 10.0);
    p.font = "No Such Family:style=Bold".into();
    let want = outlines(&params("Hg", 10.0), &fonts);
    assert_eq!(outlines(&p, &fonts), want);
    // Family names compare without case and spaces, as fontconfig compares them.
    p.font = "liberationsans".into();
    assert_eq!(outlines(&p, &fonts), want);
    // With neither Liberation nor DejaVu, any font.
    let Some(amiri) = corpus_ttf("amiri-0.106/amiri-regular.ttf") else {
        return;
    };
    let only_amiri = Fonts::only(&[amiri]);
    assert_eq!(
        only_amiri
            .resolve("Liberation Sans")
            .map(|r| r.2)
            .as_deref(),
        Some("Amiri")
    );
    assert!(!outlines(&params("Hg", 10.0), &only_amiri).is_empty());
}

#[test]
fn no_font_is_an_error() {
    let fonts = Fonts::only(&[]);
    assert!(glyph_outlines(&params("Hg", 10.0), &fonts).is_err());
    // Nothing to draw needs no font.
    assert_eq!(glyph_outlines(&params("", 10.0), &fonts), Ok(vec![]));
}

#[test]
fn bad_input_draws_nothing() {
    let Some(fonts) = liberation_2001() else {
        return;
    };
    for size in [f64::NAN, f64::INFINITY, 0.0] {
        let o = outlines(&params("Hg", size), &fonts);
        assert!(o.is_empty(), "size {size}: {o:?}");
    }
    let mut p = params("Hg", 10.0);
    p.spacing = f64::NAN;
    assert!(outlines(&p, &fonts).is_empty());
    // A glyph the font lacks draws its .notdef; control characters and odd tags don't panic.
    let mut p = params("\u{1F600}\u{0}\t\u{10FFFF}", 10.0);
    p.direction = "sideways".into();
    p.script = "??".into();
    p.language = String::new();
    p.frag.fn_ = 1e12;
    let _ = outlines(&p, &fonts);
    // Negative sizes mirror through the origin, as in OpenSCAD.
    let b = bbox(&outlines(&params("H", -10.0), &fonts));
    assert!(
        (b[0] + 8.897).abs() < TOL && (b[1] + 9.5548).abs() < TOL,
        "{b:?}"
    );
}

#[test]
fn system_styles_and_families() {
    // Debian fonts-liberation 2.1, no `use <>`: OpenSCAD's boxes of "Hello", size 10.
    let cases = [
        (
            "Liberation Sans:style=Bold",
            "LiberationSans-Bold.ttf",
            248,
            [0.92899, -0.13559, 32.8158, 10.0634],
        ),
        (
            "Liberation Serif",
            "LiberationSerif-Regular.ttf",
            269,
            [0.40009, -0.13559, 29.767, 9.6362],
        ),
        (
            "Liberation Mono",
            "LiberationMono-Regular.ttf",
            276,
            [1.09859, -0.13559, 39.9964, 10.0634],
        ),
        (
            "liberation sans:bold:italic",
            "LiberationSans-BoldItalic.ttf",
            303,
            [0.2441, -0.13559, 32.9108, 10.0634],
        ),
    ];
    for (font, file, n, want) in cases {
        let Some(fonts) = system_with(font, file) else {
            continue;
        };
        let mut p = params("Hello", 10.0);
        p.font = font.into();
        let o = outlines(&p, &fonts);
        assert_eq!(vertices(&o), n, "{font}");
        assert_box(&o, want);
    }
}
