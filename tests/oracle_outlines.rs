//! The 2D stage against OpenSCAD 2021.01's own outlines: for every file of the 2D selection
//! (`tests/oracle/2d-files.txt`) whose top level is 2D, `openscad -o x.svg` writes the outline
//! its geometry evaluator computes, and scadbeam's region of the same top level (the union of
//! its 2D objects, through `scadbeam::geom2d`) must cover the same area: the area of the
//! symmetric difference over OpenSCAD's perimeter (the mean gap between the boundaries) at
//! most [`MAX_GAP`] of what the grid and the printing allow. The share of files whose
//! vertex sets are identical too (as OpenSCAD prints them, six digits) is reported: it measures the polygon engine's
//! agreement with OpenSCAD's Clipper (same 2⁻¹⁶ grid, truncation, fill rules).
//!
//! Needs the corpus and `openscad` (skips without, fails with `SCADBEAM_REQUIRE_CORPUS=1` /
//! `SCADBEAM_REQUIRE_ORACLE=1`). Files that differ are listed in
//! `tests/oracle/outline-known-differences.tsv` with a reason; the test fails on any other and
//! on a listed file that now agrees.

mod common;

use std::collections::{BTreeMap, BTreeSet};
use std::fs;
use std::path::Path;
use std::process::{Command, Stdio};
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

use common::oracle::{env_is, oracle_program, say};
use glam::DVec2;
use scadbeam::geom2d::clip::{self, Fill, Op};
use scadbeam::geom2d::text::Fonts;
use scadbeam::geom2d::tree::{self, Context, Dim};
use scadbeam::geom2d::{Region, signed_area};
use scadbeam::pipeline::Job;

/// How far the two boundaries may lie apart on average (the symmetric difference's area over
/// OpenSCAD's perimeter), in units of [`allowed_gap`]: two cells of the 2⁻¹⁶ grid (Clipper's
/// rounding of offsets and crossings) plus the six significant digits OpenSCAD prints.
const MAX_GAP: f64 = 1.0;
const LIST: &str = "tests/oracle/2d-files.txt";
const KNOWN: &str = "tests/oracle/outline-known-differences.tsv";

/// The outlines of an SVG file as OpenSCAD 2021.01 writes it: `<path d="M x,y L x,y ... z">`,
/// y down (so negated here).
fn parse_svg(text: &str) -> Region {
    let mut outlines = Vec::new();
    for chunk in text.split("d=\"").skip(1) {
        let d = chunk.split('"').next().unwrap_or("");
        let mut cur: Vec<DVec2> = Vec::new();
        for tok in d.split_whitespace() {
            match tok {
                "M" | "L" => {}
                "z" | "Z" => {
                    if cur.len() >= 3 {
                        outlines.push(std::mem::take(&mut cur));
                    }
                    cur.clear();
                }
                xy => {
                    if let Some((x, y)) = xy.split_once(',')
                        && let (Ok(x), Ok(y)) = (x.parse::<f64>(), y.parse::<f64>())
                    {
                        cur.push(DVec2::new(x, -y));
                    }
                }
            }
        }
    }
    Region { outlines }
}

/// Our region of the model's top level, if it is 2D.
fn ours(path: &Path) -> Option<Region> {
    let ev = Job::from_path(path).load().ok()?.evaluate();
    let top = &ev.result().top;
    let dims: Vec<Dim> = top
        .iter()
        .filter(|n| !n.tags.background)
        .map(tree::dim)
        .collect();
    if dims.contains(&Dim::Three) || !dims.contains(&Dim::Two) {
        return None;
    }
    let fonts = Fonts::new(&ev.program().fonts);
    let mut ctx = Context {
        fonts: &fonts,
        warnings: Vec::new(),
    };
    let span = top[0].span;
    Some(tree::children(top, span, &mut ctx))
}

fn area(r: &Region) -> f64 {
    r.outlines.iter().map(|o| signed_area(o)).sum()
}

/// The area of the symmetric difference, computed on both regions scaled up so that the
/// comparison's own 2⁻¹⁶ grid is negligible.
fn xor_area(a: &Region, b: &Region) -> f64 {
    let m = a
        .outlines
        .iter()
        .chain(&b.outlines)
        .flatten()
        .map(|p| p.abs().max_element())
        .fold(1e-9, f64::max);
    let s = (2f64).powi((20.0 - m.log2()).floor() as i32);
    let up = |r: &Region| Region {
        outlines: r
            .outlines
            .iter()
            .map(|o| o.iter().map(|p| *p * s).collect())
            .collect(),
    };
    let (a, b) = (up(a), up(b));
    let u = clip::apply(Op::Union, &[a.clone(), b.clone()], Fill::NonZero);
    let i = clip::apply(Op::Intersection, &[a, b], Fill::NonZero);
    (area(&u) - area(&i)) / (s * s)
}

fn perimeter(r: &Region) -> f64 {
    r.outlines
        .iter()
        .map(|o| {
            (0..o.len())
                .map(|i| o[i].distance(o[(i + 1) % o.len()]))
                .sum::<f64>()
        })
        .sum()
}

/// The gap the grid and the printing allow: two grid cells, and 5e-6 of the largest coordinate
/// (half a unit of the sixth significant digit).
fn allowed_gap(r: &Region) -> f64 {
    let m = r
        .outlines
        .iter()
        .flatten()
        .map(|p| p.abs().max_element())
        .fold(0.0, f64::max);
    2.0 / 65536.0 + 5e-6 * m
}

/// A number as OpenSCAD's SVG export prints it (`%g`: six significant digits), read back.
fn g6(x: f64) -> u64 {
    let v: f64 = format!("{x:.5e}").parse().unwrap_or(x);
    // -0 and 0 are one value.
    (v + 0.0).to_bits()
}

/// The vertices as printed, as a set.
fn vertex_set(r: &Region) -> BTreeSet<(u64, u64)> {
    r.outlines
        .iter()
        .flatten()
        .map(|p| (g6(p.x), g6(p.y)))
        .collect()
}

/// A file's comparison: the gap in allowed units and whether the vertices are identical, or why
/// there was nothing to compare.
type Outcome = Result<(f64, bool), String>;

#[test]
fn outlines_match_openscad() {
    let Some(corpus) = common::corpus_dir() else {
        return;
    };
    if !common::have_openscad() {
        if env_is("SCADBEAM_REQUIRE_ORACLE", "1") {
            panic!("SCADBEAM_REQUIRE_ORACLE=1 but openscad cannot be run");
        }
        say("SKIPPED: openscad cannot be run");
        return;
    }
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let files: Vec<String> = fs::read_to_string(root.join(LIST))
        .unwrap()
        .lines()
        .filter(|l| !l.trim().is_empty() && !l.starts_with('#'))
        .map(String::from)
        .collect();
    let known: BTreeMap<String, String> = fs::read_to_string(root.join(KNOWN))
        .unwrap()
        .lines()
        .filter(|l| !l.trim().is_empty() && !l.starts_with('#') && *l != "file\treason")
        .filter_map(|l| l.split_once('\t'))
        .map(|(a, b)| (a.to_string(), b.to_string()))
        .collect();
    let tmp = Path::new(env!("CARGO_TARGET_TMPDIR")).join("oracle-outlines");
    let _ = fs::remove_dir_all(&tmp);
    let next = AtomicUsize::new(0);
    let results: Mutex<Vec<(String, Outcome)>> = Mutex::new(Vec::new());
    std::thread::scope(|s| {
        for _ in 0..2 {
            s.spawn(|| {
                loop {
                    let i = next.fetch_add(1, Ordering::Relaxed);
                    let Some(rel) = files.get(i) else { break };
                    let model = corpus.join(rel);
                    let Some(ours) = ours(&model) else { continue };
                    let out = tmp.join(rel).with_extension("svg");
                    fs::create_dir_all(out.parent().unwrap()).unwrap();
                    let ok = Command::new(oracle_program())
                        .arg("-o")
                        .arg(&out)
                        .arg(model.file_name().unwrap())
                        .current_dir(model.parent().unwrap())
                        .env("LC_ALL", "C.UTF-8")
                        .env_remove("OPENSCADPATH")
                        .stdin(Stdio::null())
                        .stdout(Stdio::null())
                        .stderr(Stdio::null())
                        .status()
                        .is_ok_and(|s| s.success());
                    let theirs = fs::read_to_string(&out).ok().filter(|_| ok);
                    let r = match theirs {
                        // OpenSCAD writes no SVG for an empty top level; neither is ours then.
                        None if ours.is_empty() => continue,
                        None => Err("openscad wrote no SVG but ours is not empty".to_string()),
                        Some(t) => {
                            let theirs = parse_svg(&t);
                            let gap = xor_area(&ours, &theirs) / perimeter(&theirs).max(1e-12);
                            let x = gap / allowed_gap(&theirs);
                            Ok((x, vertex_set(&ours) == vertex_set(&theirs)))
                        }
                    };
                    results.lock().unwrap().push((rel.clone(), r));
                }
            });
        }
    });
    let mut results = results.into_inner().unwrap();
    results.sort_by(|a, b| a.0.cmp(&b.0));
    let (mut agree, mut same_vertices, mut problems) = (0, 0, Vec::new());
    for (rel, r) in &results {
        let bad = match r {
            Ok((x, same)) => {
                same_vertices += usize::from(*same);
                (*x > MAX_GAP).then(|| format!("boundaries {x:.3e} of the allowed gap apart"))
            }
            Err(e) => Some(e.clone()),
        };
        match (bad, known.get(rel)) {
            (None, None) => agree += 1,
            (None, Some(why)) => problems.push(format!("{rel} now agrees (listed: {why})")),
            (Some(_), Some(_)) => {}
            (Some(b), None) => problems.push(format!("{rel}: {b}")),
        }
    }
    say(&format!(
        "outlines: {agree}/{} 2D top levels agree with OpenSCAD's, {same_vertices} with identical vertices",
        results.len()
    ));
    assert!(!results.is_empty(), "no 2D top level compared");
    assert!(problems.is_empty(), "{}", problems.join("\n"));
}
