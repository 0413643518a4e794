//! The DXF and SVG readers (`formats::dxf`, `formats::svg`): small files written here, with
//! areas and bounding boxes worked out by hand, and `dxf_dim`/`dxf_cross` on corpus files with
//! the values OpenSCAD 2021.01 prints for them.
//!
//! `oracle_agreement_table` (ignored: it needs `openscad` and takes a while) compares every
//! corpus DXF and SVG file with OpenSCAD's outline (`openscad -o x.svg` of `import("file")`):
//! `cargo test --release --test formats -- --ignored --nocapture`.

mod common;

use std::path::{Path, PathBuf};

use glam::DVec2;
use scadbeam::eval::evaluate;
use scadbeam::eval::node::Fragments;
use scadbeam::formats::{dxf, svg};

fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("scadbeam-formats-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

const FRAG: Fragments = Fragments {
    fn_: 0.0,
    fa: 12.0,
    fs: 2.0,
};

/// A DXF file: an ENTITIES section around `entities` (groups as "code\nvalue\n" lines), after
/// an optional BLOCKS section.
fn dxf_file(blocks: &str, entities: &str) -> String {
    let mut s = String::new();
    if !blocks.is_empty() {
        s += &format!("0\nSECTION\n2\nBLOCKS\n{blocks}0\nENDSEC\n");
    }
    s += &format!("0\nSECTION\n2\nENTITIES\n{entities}0\nENDSEC\n0\nEOF\n");
    s
}

fn line(layer: &str, a: (f64, f64), b: (f64, f64)) -> String {
    format!(
        "0\nLINE\n8\n{layer}\n10\n{}\n20\n{}\n11\n{}\n21\n{}\n",
        a.0, a.1, b.0, b.1
    )
}

fn square(layer: &str, x: f64, y: f64, s: f64) -> String {
    [
        line(layer, (x, y), (x + s, y)),
        line(layer, (x + s, y + s), (x + s, y)), // reversed on purpose
        line(layer, (x + s, y + s), (x, y + s)),
        line(layer, (x, y + s), (x, y)),
    ]
    .concat()
}

/// Shoelace area (absolute) of one outline.
fn area(p: &[DVec2]) -> f64 {
    let mut a = 0.0;
    for i in 0..p.len() {
        let (u, v) = (p[i], p[(i + 1) % p.len()]);
        a += u.x * v.y - v.x * u.y;
    }
    (a / 2.0).abs()
}

fn bbox(ps: &[Vec<DVec2>]) -> (DVec2, DVec2) {
    let mut lo = DVec2::splat(f64::INFINITY);
    let mut hi = DVec2::splat(f64::NEG_INFINITY);
    for v in ps.iter().flatten() {
        lo = lo.min(*v);
        hi = hi.max(*v);
    }
    (lo, hi)
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() < 1e-6
}

#[test]
fn lines_chain_into_one_closed_path() {
    let d = temp_dir("chain");
    let p = write(&d, "sq.dxf", &dxf_file("", &square("0", 0.0, 0.0, 10.0)));
    let o = dxf::read_outlines(&p, "", DVec2::ZERO, 1.0, &FRAG).unwrap();
    assert_eq!(o.outlines.len(), 1);
    assert_eq!(o.outlines[0].len(), 4);
    assert!(close(area(&o.outlines[0]), 100.0));
    assert!(o.warnings.is_empty());
    // origin and scale: (v − origin) · scale.
    let o = dxf::read_outlines(&p, "", DVec2::new(5.0, 5.0), 2.0, &FRAG).unwrap();
    let (lo, hi) = bbox(&o.outlines);
    assert_eq!((lo, hi), (DVec2::new(-10.0, -10.0), DVec2::new(10.0, 10.0)));
    // An open chain is closed: three sides give the triangle-less square's 3 segments + 1.
    let open = [
        line("0", (0.0, 0.0), (4.0, 0.0)),
        line("0", (4.0, 0.0), (4.0, 3.0)),
    ]
    .concat();
    let p = write(&d, "open.dxf", &dxf_file("", &open));
    let o = dxf::read_outlines(&p, "", DVec2::ZERO, 1.0, &FRAG).unwrap();
    assert_eq!(o.outlines.len(), 1);
    assert_eq!(o.outlines[0].len(), 3);
    assert!(close(area(&o.outlines[0]), 6.0));
}

#[test]
fn endpoints_snap_to_the_coarse_grid() {
    // 1/1024 grid: a gap of 1e-4 closes the square; points land on multiples of 2^-10.
    let d = temp_dir("grid");
    let e = [
        line("0", (0.0, 0.0), (10.0, 0.0)),
        line("0", (10.0001, 0.0), (10.0, 10.0)),
        line("0", (10.0, 10.0), (0.0, 10.0)),
        line("0", (0.0, 10.0), (0.0, 0.0001)),
    ]
    .concat();
    let p = write(&d, "gap.dxf", &dxf_file("", &e));
    let o = dxf::read_outlines(&p, "", DVec2::ZERO, 1.0, &FRAG).unwrap();
    assert_eq!(o.outlines.len(), 1);
    assert_eq!(o.outlines[0].len(), 4);
    for v in &o.outlines[0] {
        assert_eq!((v.x * 1024.0).fract(), 0.0);
    }
}

#[test]
fn circle_fragments_count_the_scaled_radius() {
    // r = 3, $fa = 12, $fs = 2: ceil(max(min(30, 2π·3/2), 5)) = 10; scale 2 → r = 6 → 19.
    let d = temp_dir("circle");
    let c = "0\nCIRCLE\n8\n0\n10\n1\n20\n1\n40\n3\n";
    let p = write(&d, "c.dxf", &dxf_file("", c));
    let o = dxf::read_outlines(&p, "", DVec2::ZERO, 1.0, &FRAG).unwrap();
    assert_eq!(o.outlines.len(), 1);
    assert_eq!(o.outlines[0].len(), 10);
    let o = dxf::read_outlines(&p, "", DVec2::ZERO, 2.0, &FRAG).unwrap();
    assert_eq!(o.outlines[0].len(), 19);
    let (lo, hi) = bbox(&o.outlines);
    assert!(
        (hi.x - 8.0).abs() < 1e-3 && (lo.x + 4.0).abs() < 0.1,
        "{lo} {hi}"
    );
}

#[test]
fn arc_takes_its_share_of_the_fragments() {
    // r = 3 (10 fragments), 0..90°: ceil(10 · 90/360) = 3 segments, closed by a chord.
    let d = temp_dir("arc");
    let a = "0\nARC\n8\n0\n10\n0\n20\n0\n40\n3\n50\n0\n51\n90\n";
    let p = write(&d, "a.dxf", &dxf_file("", a));
    let o = dxf::read_outlines(&p, "", DVec2::ZERO, 1.0, &FRAG).unwrap();
    assert_eq!(o.outlines.len(), 1);
    assert_eq!(o.outlines[0].len(), 4);
    // Start angle above the stop angle: 270..90 goes on through 360 (180°: 5 segments of
    // 36°, so the rightmost points are at ±18°).
    let a = "0\nARC\n8\n0\n10\n0\n20\n0\n40\n3\n50\n270\n51\n90\n";
    let p = write(&d, "b.dxf", &dxf_file("", a));
    let o = dxf::read_outlines(&p, "", DVec2::ZERO, 1.0, &FRAG).unwrap();
    assert_eq!(o.outlines[0].len(), 6);
    let (lo, hi) = bbox(&o.outlines);
    let right = 3.0 * 18f64.to_radians().cos();
    assert!(close(lo.x, 0.0) && (hi.x - right).abs() < 1e-3, "{lo} {hi}");
    assert!(close(lo.y, -3.0) && close(hi.y, 3.0), "{lo} {hi}");
}

#[test]
fn layer_filters_entities() {
    let d = temp_dir("layer");
    let e = [square("A", 0.0, 0.0, 1.0), square("B", 5.0, 0.0, 2.0)].concat();
    let p = write(&d, "l.dxf", &dxf_file("", &e));
    let all = dxf::read_outlines(&p, "", DVec2::ZERO, 1.0, &FRAG).unwrap();
    assert_eq!(all.outlines.len(), 2);
    let b = dxf::read_outlines(&p, "B", DVec2::ZERO, 1.0, &FRAG).unwrap();
    assert_eq!(b.outlines.len(), 1);
    assert!(close(area(&b.outlines[0]), 4.0));
    let none = dxf::read_outlines(&p, "C", DVec2::ZERO, 1.0, &FRAG).unwrap();
    assert!(none.outlines.is_empty());
}

#[test]
fn insert_places_a_block_scaled_and_rotated() {
    // Block: unit square; INSERT at (10, 0), x scale 2, y scale 3, rotated 90°: the square
    // becomes [7, 10] × [0, 2] (x' = −3y + 10, y' = 2x).
    let d = temp_dir("insert");
    let block = format!(
        "0\nBLOCK\n2\nsq\n10\n0\n20\n0\n{}0\nENDBLK\n",
        square("0", 0.0, 0.0, 1.0)
    );
    let ins = "0\nINSERT\n8\n0\n2\nsq\n10\n10\n20\n0\n41\n2\n42\n3\n50\n90\n";
    let p = write(&d, "i.dxf", &dxf_file(&block, ins));
    let o = dxf::read_outlines(&p, "", DVec2::ZERO, 1.0, &FRAG).unwrap();
    assert_eq!(o.outlines.len(), 1, "{o:?}");
    assert!(close(area(&o.outlines[0]), 6.0));
    let (lo, hi) = bbox(&o.outlines);
    assert!(close(lo.x, 7.0) && close(hi.x, 10.0) && close(lo.y, 0.0) && close(hi.y, 2.0));
}

#[test]
fn unsupported_entities_and_bad_values_warn() {
    let d = temp_dir("warn");
    let e = format!(
        "{}0\nSPLINE\n8\n0\n0\nSPLINE\n8\nX\n10\n1,5\n",
        square("0", 0.0, 0.0, 1.0)
    );
    let p = write(&d, "w.dxf", &dxf_file("", &e));
    let o = dxf::read_outlines(&p, "", DVec2::ZERO, 1.0, &FRAG).unwrap();
    assert_eq!(o.outlines.len(), 1);
    let name = dxf_rel(&p);
    assert_eq!(
        o.warnings,
        [
            format!("Illegal value '1,5'in `{}'", p.display()),
            format!("Unsupported DXF Entity 'SPLINE' (2) in \"{name}\"."),
        ]
    );
    let o = dxf::read_outlines(&p, "0", DVec2::ZERO, 1.0, &FRAG).unwrap();
    assert_eq!(
        o.warnings[1],
        format!("Unsupported DXF Entity 'SPLINE' (1) in layer '0' of {name}")
    );
    // Not a DXF file at all, and no file: no panic.
    let p = write(&d, "junk.dxf", "\u{0}\u{1}garbage\n\n\n");
    let o = dxf::read_outlines(&p, "", DVec2::ZERO, 1.0, &FRAG).unwrap();
    assert!(o.outlines.is_empty());
    assert!(dxf::read_outlines(&d.join("nothere.dxf"), "", DVec2::ZERO, 1.0, &FRAG).is_err());
    // A LINE without its end: 2021.01's "Not enough input values".
    let p = write(
        &d,
        "short.dxf",
        &dxf_file("", "0\nLINE\n8\n0\n10\n1\n20\n1\n"),
    );
    let o = dxf::read_outlines(&p, "", DVec2::ZERO, 1.0, &FRAG).unwrap();
    assert!(o.outlines.is_empty());
    // The failed LINE is not reset, so the next code 0 fails again (`openscad -o s.svg` of
    // the same file prints both lines).
    let f = p.display();
    assert_eq!(
        o.warnings,
        [
            format!("Not enough input values for ENDSEC. in '{f}'"),
            format!("Not enough input values for EOF. in '{f}'"),
        ]
    );
}

/// The file's name relative to the working folder, as the warning names it.
fn dxf_rel(p: &Path) -> String {
    let cwd = std::env::current_dir().unwrap();
    let a: Vec<_> = p.components().collect();
    let b: Vec<_> = cwd.components().collect();
    let common = a.iter().zip(&b).take_while(|(x, y)| x == y).count();
    let mut out = PathBuf::new();
    for _ in common..b.len() {
        out.push("..");
    }
    for c in &a[common..] {
        out.push(c);
    }
    out.display().to_string()
}

fn svg_shapes(text: &str, dpi: f64, center: bool) -> Vec<Vec<Vec<DVec2>>> {
    svg::parse(text, dpi, center).unwrap().shapes
}

#[test]
fn svg_rect_with_viewbox_dpi_and_the_y_offset_quirk() {
    // 100 × 100 mm page, viewBox 0 10 100 100: scale 1; rect y ∈ [10, 20] maps to
    // y = (−10 − vy) + 100 ∈ [70, 80] (the viewBox y offset is added: 2021.01).
    let s = r#"<svg xmlns="http://www.w3.org/2000/svg" width="100mm" height="100mm" viewBox="0 10 100 100"><rect x="10" y="10" width="20" height="10"/></svg>"#;
    let sh = svg_shapes(s, 72.0, false);
    assert_eq!(sh.len(), 1);
    let (lo, hi) = bbox(&sh[0]);
    assert_eq!((lo, hi), (DVec2::new(10.0, 70.0), DVec2::new(30.0, 80.0)));
    // Unitless size: 25.4 · v / dpi mm; no viewBox: one user unit is one mm (checked with
    // `openscad -o x.svg`: width 100, height 50 → y = 25.4·50/72 − vy).
    let s = r#"<svg xmlns="http://www.w3.org/2000/svg" width="100" height="50"><rect x="10" y="10" width="20" height="10"/></svg>"#;
    let sh = svg_shapes(s, 72.0, false);
    let (lo, hi) = bbox(&sh[0]);
    let h = 25.4 * 50.0 / 72.0;
    assert!(close(lo.y, h - 20.0) && close(hi.y, h - 10.0) && close(lo.x, 10.0));
    // dpi 144 halves the page height.
    let sh = svg_shapes(s, 144.0, false);
    let (lo, _) = bbox(&sh[0]);
    assert!(close(lo.y, h / 2.0 - 20.0));
    // A viewBox with a unitless size scales by 25.4/dpi.
    let s = r#"<svg xmlns="http://www.w3.org/2000/svg" width="72" height="72" viewBox="0 0 72 72"><rect x="0" y="0" width="72" height="36"/></svg>"#;
    let sh = svg_shapes(s, 72.0, false);
    let (lo, hi) = bbox(&sh[0]);
    assert!(close(lo.x, 0.0) && close(hi.x, 25.4) && close(lo.y, 12.7) && close(hi.y, 25.4));
}

#[test]
fn svg_center_moves_the_bounding_box_to_the_origin() {
    let s = r#"<svg xmlns="http://www.w3.org/2000/svg" width="100mm" height="100mm" viewBox="0 0 100 100"><rect x="10" y="10" width="20" height="10"/><circle cx="50" cy="50" r="10"/></svg>"#;
    let sh = svg_shapes(s, 72.0, true);
    assert_eq!(sh.len(), 2);
    assert_eq!(sh[1][0].len(), 40);
    let all: Vec<Vec<DVec2>> = sh.iter().flatten().cloned().collect();
    let (lo, hi) = bbox(&all);
    assert!(close(lo.x, -25.0) && close(hi.x, 25.0) && close(lo.y + hi.y, 0.0));
}

#[test]
fn svg_open_paths_are_stroked_and_curves_have_fixed_counts() {
    // An open L, stroke-width 4 (half width 2), square caps and a miter corner (the same as
    // `openscad -o x.svg` gave: x ∈ [−2, 52], y ∈ [−52, 2] flipped onto the page).
    let s = r#"<svg xmlns="http://www.w3.org/2000/svg" width="100mm" height="100mm" viewBox="0 0 100 100"><path d="M 0 0 L 50 0 L 50 50" stroke-width="4"/></svg>"#;
    let sh = svg_shapes(s, 72.0, false);
    let (lo, hi) = bbox(&sh[0]);
    assert!(close(lo.x, -2.0) && close(hi.x, 52.0), "{lo} {hi}");
    assert!(close(lo.y, 48.0) && close(hi.y, 102.0), "{lo} {hi}");
    // A closed cubic: 20 points per curve.
    let s = r#"<svg xmlns="http://www.w3.org/2000/svg" width="10mm" height="10mm" viewBox="0 0 10 10"><path d="M0,0 C 0,5 5,5 5,0 z"/></svg>"#;
    let sh = svg_shapes(s, 72.0, false);
    assert_eq!(sh[0][0].len(), 21);
    // Half a circle as an arc: int(π·10/π + 4) = 14 steps, 15 points.
    let s = r#"<svg xmlns="http://www.w3.org/2000/svg" width="10mm" height="10mm" viewBox="0 0 10 10"><path d="M0,5 A 5 5 0 0 1 10,5 z"/></svg>"#;
    let sh = svg_shapes(s, 72.0, false);
    assert_eq!(sh[0][0].len(), 16);
    // Bad files: no panic.
    assert!(svg::parse("<svg", 72.0, false).is_none());
    assert!(
        svg_shapes(
            r#"<svg><path d="M 1 -e5 L"/><rect width="x"/></svg>"#,
            72.0,
            false
        )
        .len()
            <= 2
    );
}

fn echoes(src: &str) -> Vec<String> {
    let log = evaluate(&common::program("formats-test.scad", src)).log;
    log.into_iter()
        .filter(|l| !l.starts_with("WARNING: Unsupported"))
        .collect()
}

/// `dxf_dim` and `dxf_cross` of corpus files, with the values 2021.01 prints: the same lines
/// with `file` the absolute path, run as `openscad -o x.echo t.scad`.
#[test]
fn dxf_dim_and_cross_on_corpus_files() {
    let Some(corpus) = common::corpus_dir() else {
        return;
    };
    let dim_all = corpus.join("tests/data/scad/misc/dim-all.dxf");
    let src: String = [
        "linearX",
        "linearY",
        "aligned",
        "ordinateX",
        "ordinateY",
        "radius",
        "diameter",
        "arc",
    ]
    .iter()
    .map(|n| {
        format!(
            "echo(dxf_dim(file={:?}, name=\"{n}\"));\n",
            dim_all.display().to_string()
        )
    })
    .collect();
    assert_eq!(
        echoes(&src),
        [
            "ECHO: 51.4496",
            "ECHO: 29.1303",
            "ECHO: 60",
            "ECHO: -49.1754",
            "ECHO: 30.8697",
            "ECHO: 60",
            "ECHO: 120",
            "ECHO: 59.0362",
        ]
    );
    let e9 = format!(
        "{:?}",
        corpus
            .join("examples/Old/example009.dxf")
            .display()
            .to_string()
    );
    let src = format!(
        "echo(dxf_dim(file={e9}, name=\"bodywidth\"));\n\
         echo(dxf_dim(file={e9}, name=\"fanrot\"));\n\
         echo(dxf_dim(file={e9}, name=\"platewidth\"));\n\
         echo(dxf_cross(file={e9}, layer=\"fan_side_center\"));\n\
         echo(dxf_cross(file={e9}, layer=\"fan_side_center\", origin=[1,2], scale=2));\n\
         echo(dxf_dim(file={e9}, name=\"fanrot\", scale=2));\n\
         echo(dxf_cross(file={e9}, layer=\"fan_top\"));\n"
    );
    let log = echoes(&src);
    assert_eq!(
        log[..6],
        [
            "ECHO: 22",
            "ECHO: 57.5288",
            "ECHO: 2",
            "ECHO: [0, -40]",
            "ECHO: [-2, -84]",
            "ECHO: 57.5288",
        ]
    );
    assert!(
        log[6].starts_with("WARNING: Can't find cross in '"),
        "{log:?}"
    );
    assert!(
        log[6].ends_with("example009.dxf', layer 'fan_top'! in file formats-test.scad, line 7")
    );
    assert_eq!(log[7], "ECHO: undef");
}

/// The warnings of a file with decimal commas, as 2021.01 gives them (`openscad -o t.svg t.scad`
/// with `import("<corpus>/tests/data/dxf/nothing-decimal-comma-separated.dxf")`; the corpus
/// path shortened to `tests/...` here).
#[test]
fn dxf_illegal_values_warn_as_openscad_does() {
    let Some(corpus) = common::corpus_dir() else {
        return;
    };
    let p = corpus.join("tests/data/dxf/nothing-decimal-comma-separated.dxf");
    let o = dxf::read_outlines(&p, "", DVec2::ZERO, 1.0, &FRAG).unwrap();
    let prefix = format!("{}/", corpus.display());
    let got: Vec<String> = o.warnings.iter().map(|w| w.replace(&prefix, "")).collect();
    let want = [
        "Illegal value '-6,63671875'in `tests/data/dxf/nothing-decimal-comma-separated.dxf'",
        "Illegal value '-0,0244140625'in `tests/data/dxf/nothing-decimal-comma-separated.dxf'",
        "Illegal value '7,1357421875'in `tests/data/dxf/nothing-decimal-comma-separated.dxf'",
        "Illegal value '0,921875'in `tests/data/dxf/nothing-decimal-comma-separated.dxf'",
        "Illegal value '0,1'in `tests/data/dxf/nothing-decimal-comma-separated.dxf'",
        "Illegal value '0,1'in `tests/data/dxf/nothing-decimal-comma-separated.dxf'",
        "Illegal value '2,5'in `tests/data/dxf/nothing-decimal-comma-separated.dxf'",
        "Not enough input values for LINE. in 'tests/data/dxf/nothing-decimal-comma-separated.dxf'",
        "Illegal value '2,5'in `tests/data/dxf/nothing-decimal-comma-separated.dxf'",
        "Illegal value '2,5'in `tests/data/dxf/nothing-decimal-comma-separated.dxf'",
        "Illegal value '2,5'in `tests/data/dxf/nothing-decimal-comma-separated.dxf'",
        "Not enough input values for LINE. in 'tests/data/dxf/nothing-decimal-comma-separated.dxf'",
        "Illegal value '2,5'in `tests/data/dxf/nothing-decimal-comma-separated.dxf'",
        "Illegal value '2,5'in `tests/data/dxf/nothing-decimal-comma-separated.dxf'",
        "Illegal value '2,5'in `tests/data/dxf/nothing-decimal-comma-separated.dxf'",
        "Not enough input values for LINE. in 'tests/data/dxf/nothing-decimal-comma-separated.dxf'",
        "Illegal value '2,5'in `tests/data/dxf/nothing-decimal-comma-separated.dxf'",
        "Illegal value '0,1'in `tests/data/dxf/nothing-decimal-comma-separated.dxf'",
        "Illegal value '0,1'in `tests/data/dxf/nothing-decimal-comma-separated.dxf'",
    ];
    assert_eq!(got, want);
}

/// Area, bounding box and vertex count of outlines unioned by `rule` (OpenSCAD's sanitising).
fn union_stats(
    shapes: &[Vec<Vec<DVec2>>],
    per_shape: clipper2::FillRule,
) -> (f64, DVec2, DVec2, usize) {
    let to_paths = |s: &Vec<Vec<DVec2>>| -> clipper2::Paths {
        s.iter()
            .map(|p| p.iter().map(|v| (v.x, v.y)).collect::<Vec<_>>())
            .collect::<Vec<_>>()
            .into()
    };
    let mut all: Vec<clipper2::Path> = Vec::new();
    for s in shapes {
        let u =
            clipper2::union(to_paths(s), clipper2::Paths::default(), per_shape).unwrap_or_default();
        all.extend(u.iter().cloned());
    }
    let u = clipper2::union(
        clipper2::Paths::new(all),
        clipper2::Paths::default(),
        clipper2::FillRule::NonZero,
    )
    .unwrap_or_default();
    let pts: Vec<Vec<DVec2>> = u
        .iter()
        .map(|p| p.iter().map(|q| DVec2::new(q.x(), q.y())).collect())
        .collect();
    let (lo, hi) = bbox(&pts);
    (
        u.signed_area().abs(),
        lo,
        hi,
        pts.iter().map(Vec::len).sum(),
    )
}

/// OpenSCAD's outline of `import(file)`: its SVG export (absolute M/L/z paths, y flipped).
fn oracle_outline(file: &Path, dir: &Path) -> Option<Vec<Vec<DVec2>>> {
    let scad = dir.join("t.scad");
    std::fs::write(
        &scad,
        format!("import({:?});\n", file.display().to_string()),
    )
    .ok()?;
    let out = dir.join("t.svg");
    let _ = std::fs::remove_file(&out);
    std::process::Command::new("openscad")
        .arg("-o")
        .arg(&out)
        .arg(&scad)
        .output()
        .ok()?;
    let text = std::fs::read_to_string(&out).ok()?;
    let mut paths = Vec::new();
    for d in text.split("d=\"").skip(1) {
        let d = &d[..d.find('"')?];
        let mut cur: Vec<DVec2> = Vec::new();
        for tok in d.split_whitespace() {
            match tok {
                "M" | "L" => {}
                "z" => paths.push(std::mem::take(&mut cur)),
                xy => {
                    let mut it = xy.split(',');
                    let x: f64 = it.next()?.parse().ok()?;
                    let y: f64 = it.next()?.parse().ok()?;
                    cur.push(DVec2::new(x, -y));
                }
            }
        }
    }
    Some(paths)
}

/// Prints the agreement of both readers with OpenSCAD 2021.01 on every corpus DXF and SVG file
/// (area, bounding box and vertex count of the unioned outline; OpenSCAD's side from `openscad
/// -o x.svg` of `import("FILE")`).
#[test]
#[ignore]
fn oracle_agreement_table() {
    let Some(corpus) = common::corpus_dir() else {
        return;
    };
    let mut files = Vec::new();
    for sub in [
        "tests/data/dxf",
        "tests/data/svg",
        "tests/data/svg/svg-spec",
        "examples",
        "tests/data/scad",
    ] {
        let mut stack = vec![corpus.join(sub)];
        while let Some(d) = stack.pop() {
            let Ok(rd) = std::fs::read_dir(&d) else {
                continue;
            };
            for e in rd.flatten() {
                let p = e.path();
                if p.is_dir()
                    && sub != "tests/data/dxf"
                    && sub != "tests/data/svg"
                    && sub != "tests/data/svg/svg-spec"
                {
                    stack.push(p);
                } else if p.extension().is_some_and(|x| x == "dxf" || x == "svg") {
                    files.push(p);
                }
            }
        }
    }
    files.sort();
    files.dedup();
    let dir = temp_dir("oracle");
    let frag = Fragments {
        fn_: 0.0,
        fa: 12.0,
        fs: 2.0,
    };
    println!(
        "| file | ours area | OpenSCAD area | ours bbox | OpenSCAD bbox | ours verts | OpenSCAD verts | agree |"
    );
    println!("|---|---|---|---|---|---|---|---|");
    let (mut n, mut ok) = (0, 0);
    for f in &files {
        let ours = if f.extension().is_some_and(|x| x == "dxf") {
            dxf::read_outlines(f, "", DVec2::ZERO, 1.0, &frag)
                .map(|o| union_stats(&[o.outlines], clipper2::FillRule::EvenOdd))
        } else {
            svg::read_shapes(f, 72.0, false)
                .map(|s| union_stats(&s.shapes, clipper2::FillRule::EvenOdd))
        };
        let Some(theirs) = oracle_outline(f, &dir) else {
            continue;
        };
        let theirs = union_stats(&[theirs], clipper2::FillRule::EvenOdd);
        let Ok(ours) = ours else { continue };
        let rel = f.strip_prefix(&corpus).unwrap_or(f).display().to_string();
        let tol = 1e-3 * theirs.0.max(1.0);
        let agree = (ours.0 - theirs.0).abs() <= tol
            && ((ours.1 - theirs.1).abs().max_element() < 1e-2 || ours.0 == 0.0)
            && ((ours.2 - theirs.2).abs().max_element() < 1e-2 || ours.0 == 0.0);
        n += 1;
        ok += agree as usize;
        println!(
            "| {rel} | {:.4} | {:.4} | {:.3},{:.3} {:.3},{:.3} | {:.3},{:.3} {:.3},{:.3} | {} | {} | {} |",
            ours.0,
            theirs.0,
            ours.1.x,
            ours.1.y,
            ours.2.x,
            ours.2.y,
            theirs.1.x,
            theirs.1.y,
            theirs.2.x,
            theirs.2.y,
            ours.3,
            theirs.3,
            if agree { "yes" } else { "NO" }
        );
    }
    println!("{ok} of {n} files agree");
}
