//! The beam tracer's coverage estimator on simple edges (issue 19, `docs/beam-tracing.md`,
//! "Coverage on simple edges"), against exact areas: discs (flat cylinders seen from above),
//! polygons (rotated boxes and a triangle, their corners inside pixels) and a shadow edge,
//! through the orthogonal top camera of the small-object tests (one pixel per world unit).
//!
//! For every pixel the exact covered fraction `a` of the shape is known, so the pixel's colour
//! must be `bg + a · (fg − bg)`, where `fg` and `bg` are the colours of pixels wholly inside
//! and outside. The error on a pixel is how far the drawn colour is from that, as a share of
//! the contrast (8-bit rounding taken off). The bounds asserted are those of the document:
//! 0.02 of a pixel on edges without a corner of the outline in the pixel, 0.08 with one.
//! `cargo test --release --test render_beam_coverage -- --nocapture` prints the errors of
//! `beam`, `beam` without the estimator and `ss:4`. On failure the images go to
//! `target/tmp/beam-coverage/`.

mod common;

use std::path::{Path, PathBuf};

use common::scenes::{BACKDROP, SIDE, top_camera};
use glam::DVec2;
use scadbeam::render::{
    Antialias, Facets, Image, Look, Prepared, RenderSettings, RenderStats, render,
};

/// The bound on edges whose outline has no corner in the pixel (a share of the pixel).
const BOUND_EDGE: f64 = 0.02;
/// The bound where a corner of the outline lies in the pixel (Simpson's rule over the bulge's
/// five offsets taken for a corner: `chord · sagitta / 12` at worst, for a corner at a chord's
/// end).
const BOUND_CORNER: f64 = 0.08;

fn draw(src: &str, aa: Antialias, coverage: bool, look: Look) -> (Image, RenderStats) {
    let scene = common::scene(src);
    let p = Prepared::new(&scene, Facets::Auto);
    // The pixels coverage does not take are subdivided as the paper does (no sampled edge
    // pixels, no contrast stop), so that what is measured is the estimator and its fallback.
    let settings = RenderSettings {
        look,
        aa,
        beam_coverage: coverage,
        beam_samples: 0,
        beam_refine: 0.0,
        beam_contrast: 0.0,
        threads: 1,
        ..RenderSettings::default()
    };
    render(&p, &top_camera(), &settings)
}

fn out_dir() -> PathBuf {
    let d = Path::new(env!("CARGO_MANIFEST_DIR")).join("target/tmp/beam-coverage");
    let _ = std::fs::create_dir_all(&d);
    d
}

/// An outline in pixel coordinates: discs and convex polygons.
enum Outline {
    Disc { c: DVec2, r: f64 },
    Polygon(Vec<DVec2>),
}

impl Outline {
    /// The exact share of pixel `(x, y)` the outline covers.
    fn coverage(&self, x: u32, y: u32) -> f64 {
        let (x0, y0) = (x as f64, y as f64);
        match self {
            Outline::Disc { c, r } => {
                // The chord's overlap with the pixel's rows, integrated across it (Simpson's
                // rule on 4,000 strips: far below the bounds tested).
                let n = 4000;
                let h = 1.0 / n as f64;
                let f = |u: f64| {
                    let dx = x0 + u - c.x;
                    let q = r * r - dx * dx;
                    if q <= 0.0 {
                        return 0.0;
                    }
                    let w = q.sqrt();
                    ((c.y + w).min(y0 + 1.0) - (c.y - w).max(y0)).max(0.0)
                };
                let mut sum = f(0.0) + f(1.0);
                for i in 1..n {
                    sum += f(i as f64 * h) * if i % 2 == 1 { 4.0 } else { 2.0 };
                }
                sum * h / 3.0
            }
            Outline::Polygon(p) => {
                let sq = [
                    DVec2::new(x0, y0),
                    DVec2::new(x0 + 1.0, y0),
                    DVec2::new(x0 + 1.0, y0 + 1.0),
                    DVec2::new(x0, y0 + 1.0),
                ];
                area(&clip(p, &sq))
            }
        }
    }

    /// Whether a corner of the outline lies in pixel `(x, y)`.
    fn corner_in(&self, x: u32, y: u32) -> bool {
        match self {
            Outline::Disc { .. } => false,
            Outline::Polygon(p) => p.iter().any(|v| {
                v.x >= x as f64 - 1e-9
                    && v.x <= x as f64 + 1.0 + 1e-9
                    && v.y >= y as f64 - 1e-9
                    && v.y <= y as f64 + 1.0 + 1e-9
            }),
        }
    }
}

/// Sutherland–Hodgman: convex polygon `p` clipped by convex polygon `by` (both either way
/// round, `by` counter-clockwise in the y-down frame as built above).
fn clip(p: &[DVec2], by: &[DVec2]) -> Vec<DVec2> {
    let mut out = p.to_vec();
    let orient = signed(by).signum();
    for i in 0..by.len() {
        let (a, b) = (by[i], by[(i + 1) % by.len()]);
        let inside = |q: DVec2| orient * (b - a).perp_dot(q - a) >= 0.0;
        let input = std::mem::take(&mut out);
        for j in 0..input.len() {
            let (s, e) = (input[j], input[(j + 1) % input.len()]);
            let (si, ei) = (inside(s), inside(e));
            if si {
                out.push(s);
            }
            if si != ei {
                let (ds, de) = ((b - a).perp_dot(s - a), (b - a).perp_dot(e - a));
                out.push(s + (e - s) * (ds / (ds - de)));
            }
        }
        if out.is_empty() {
            break;
        }
    }
    out
}

fn signed(p: &[DVec2]) -> f64 {
    (0..p.len())
        .map(|i| p[i].perp_dot(p[(i + 1) % p.len()]))
        .sum::<f64>()
        * 0.5
}

fn area(p: &[DVec2]) -> f64 {
    if p.len() < 3 { 0.0 } else { signed(p).abs() }
}

/// The error of `img` on each pixel `cover` measures (`Some` of the covered share and whether
/// an outline corner lies in the pixel), as a share of the contrast between pixels `full_at`
/// (wholly covered) and `none_at` (not at all) on their channel of largest contrast, which
/// must exceed `min_contrast` levels; 8-bit rounding (half a level) taken off.
fn errors(
    img: &Image,
    full_at: (u32, u32),
    none_at: (u32, u32),
    min_contrast: f64,
    cover: impl Fn(u32, u32) -> Option<(f64, bool)>,
) -> Vec<(f64, bool)> {
    let px = |x: u32, y: u32| img.pixels[(y * img.width + x) as usize];
    let (full, none) = (px(full_at.0, full_at.1), px(none_at.0, none_at.1));
    let ch = (0..3)
        .max_by_key(|&i| (full[i] as i32 - none[i] as i32).abs())
        .unwrap_or(0);
    let contrast = full[ch] as f64 - none[ch] as f64;
    assert!(
        contrast.abs() > min_contrast,
        "the test needs contrast ({contrast} levels)"
    );
    let mut out = Vec::new();
    for y in 0..img.height {
        for x in 0..img.width {
            if let Some((a, corner)) = cover(x, y) {
                let seen = (px(x, y)[ch] as f64 - none[ch] as f64) / contrast;
                out.push((((seen - a).abs() - 0.5 / contrast.abs()).max(0.0), corner));
            }
        }
    }
    out
}

/// Whether a covered share is strictly between none and all.
fn partial(a: f64) -> bool {
    a > 1e-9 && a < 1.0 - 1e-9
}

/// Prints the errors of `beam`, `beam --beam-coverage off` and `ss:4` (in that order), writes
/// their images on failure, and asserts the bounds, that `beam`'s mean error is under half of
/// `ss:4`'s, and that the estimator coloured (`used`) at least 70% of the pixels measured.
fn check(what: &str, runs: [(&Image, &[(f64, bool)]); 3], used: u64, fallbacks: u64) {
    let names = ["beam", "beam, no coverage", "ss:4"];
    let e = &runs[0].1;
    eprintln!(
        "{what}: {} pixels measured ({} with an outline corner), {SIDE}x{SIDE}; the estimator \
         coloured {used}, gave up on {fallbacks}",
        e.len(),
        e.iter().filter(|x| x.1).count()
    );
    let sums = runs.map(|(_, e)| summary(e));
    for (name, (m, edge, corner)) in names.iter().zip(sums) {
        eprintln!("  {name:<18} mean {m:.4}, largest {edge:.4} on edges, {corner:.4} at corners");
    }
    let ((mb, eb, cb), (m4, _, _)) = (sums[0], sums[2]);
    if eb > BOUND_EDGE || cb > BOUND_CORNER || mb > m4 / 2.0 {
        for (name, (img, _)) in ["beam", "off", "ss4"].iter().zip(runs) {
            if let Ok(b) = img.to_png(false) {
                let _ = std::fs::write(out_dir().join(format!("{what}-{name}.png")), b);
            }
        }
    }
    assert!(
        used as f64 >= 0.7 * e.len() as f64,
        "{what}: the estimator coloured {used} of {} pixels",
        e.len()
    );
    assert!(
        eb <= BOUND_EDGE,
        "{what}: largest error on an edge {eb} > {BOUND_EDGE}"
    );
    assert!(
        cb <= BOUND_CORNER,
        "{what}: largest error at a corner {cb} > {BOUND_CORNER}"
    );
    assert!(
        mb <= m4 / 2.0,
        "{what}: mean error {mb} not under half of ss:4's {m4}"
    );
}

fn summary(e: &[(f64, bool)]) -> (f64, f64, f64) {
    let mean = e.iter().map(|x| x.0).sum::<f64>() / e.len().max(1) as f64;
    let edge = e.iter().filter(|x| !x.1).map(|x| x.0).fold(0.0, f64::max);
    let corner = e.iter().filter(|x| x.1).map(|x| x.0).fold(0.0, f64::max);
    (mean, edge, corner)
}

/// Discs and polygons in the top view: `(source, outlines in pixel coordinates)`.
fn shapes() -> (String, Vec<Outline>) {
    let cam = top_camera();
    let to_px = |x: f64, y: f64| {
        let (a, b) = cam.project(glam::DVec3::new(x, y, 0.0));
        DVec2::new(a, b)
    };
    let mut src = String::from(BACKDROP);
    let mut outlines = Vec::new();
    // Discs from 2.6 to 18 px across, centred off the lattice.
    let discs = [
        (-40.3, -35.7, 9.1),
        (-10.45, -38.2, 5.35),
        (22.7, -30.15, 3.3),
        (45.1, -44.6, 1.3),
    ];
    for (x, y, r) in discs {
        src += &format!(
            "color([0.95, 0.8, 0.3]) translate([{x}, {y}, 0]) cylinder(r = {r}, h = 1, $fn = 96);\n"
        );
        let c = to_px(x, y);
        let rp = (to_px(x + r, y) - c).length();
        outlines.push(Outline::Disc { c, r: rp });
    }
    // Boxes turned by several angles, and a triangle.
    let boxes = [
        (-45.0, 5.0, 17.0, 11.0, 17.0),
        (-12.3, 8.8, 9.5, 14.2, 41.0),
        (18.6, 3.1, 20.0, 6.3, 3.5),
        (42.2, 12.7, 8.0, 8.0, 60.0),
    ];
    for (x, y, w, h, deg) in boxes {
        src += &format!(
            "color([0.95, 0.8, 0.3]) translate([{x}, {y}, 0]) rotate([0, 0, {deg}]) cube([{w}, {h}, 1]);\n"
        );
        let (s, c) = f64::to_radians(deg).sin_cos();
        let pts = [(0.0, 0.0), (w, 0.0), (w, h), (0.0, h)]
            .map(|(u, v)| to_px(x + c * u - s * v, y + s * u + c * v));
        outlines.push(Outline::Polygon(pts.to_vec()));
    }
    let tri = [(-40.2, 35.3), (-12.9, 44.1), (-30.7, 58.6)];
    src += &format!(
        "color([0.95, 0.8, 0.3]) linear_extrude(1) polygon([{}]);\n",
        tri.iter()
            .map(|(x, y)| format!("[{x}, {y}]"))
            .collect::<Vec<_>>()
            .join(", ")
    );
    outlines.push(Outline::Polygon(
        tri.iter().map(|&(x, y)| to_px(x, y)).collect(),
    ));
    (src, outlines)
}

#[test]
fn coverage_meets_its_bound_on_discs_and_polygons() {
    let (src, outlines) = shapes();
    let cam = top_camera();
    let inside = {
        let (a, b) = cam.project(glam::DVec3::new(-40.3, -35.7, 0.0));
        (a as u32, b as u32)
    };
    let outside = (2, 2);
    let look = Look::OpenScad;
    let (beam, st) = draw(&src, Antialias::Beam(8), true, look);
    let (off, _) = draw(&src, Antialias::Beam(8), false, look);
    let (ss4, _) = draw(&src, Antialias::Supersample(4), true, look);
    let cover = |x, y| {
        let a: f64 = outlines.iter().map(|o: &Outline| o.coverage(x, y)).sum();
        partial(a).then(|| (a, outlines.iter().any(|o| o.corner_in(x, y))))
    };
    let measure = |img: &Image| errors(img, inside, outside, 100.0, cover);
    let (e_beam, e_off, e_ss4) = (measure(&beam), measure(&off), measure(&ss4));
    // The estimator is what drew most of these edges (not those of the 2.6 px disc, whose
    // inscribed square is under 2 px across, nor pixels a disc pokes into through one side).
    let runs = [(&beam, &e_beam[..]), (&off, &e_off[..]), (&ss4, &e_ss4[..])];
    check(
        "discs-and-polygons",
        runs,
        st.beam.coverage_pixels,
        st.beam.coverage_fallbacks,
    );
}

#[test]
fn coverage_meets_its_bound_on_a_shadow_edge() {
    // A turned plate over the floor; its shadow's edge on the floor, away from the plate.
    let cam = top_camera();
    let light = cam
        .inverse_modelview()
        .transform_vector3(scadbeam::render::shade::KEY_LIGHT)
        .normalize();
    assert!(light.z > 0.1, "the key light comes from above ({light})");
    let (x, y, w, h, deg, z0) = (-20.3, -14.9, 34.0, 22.0, 23.0, 6.0);
    let src = format!(
        "{}color([0.9, 0.9, 0.85]) translate([{x}, {y}, {z0}]) rotate([0, 0, {deg}]) cube([{w}, {h}, 1]);\n",
        common::scenes::FLOOR
    );
    let (sn, cs) = f64::to_radians(deg).sin_cos();
    let corner =
        |u: f64, v: f64, z: f64| glam::DVec3::new(x + cs * u - sn * v, y + sn * u + cs * v, z);
    let to_px = |p: glam::DVec3| {
        let (a, b) = cam.project(p);
        DVec2::new(a, b)
    };
    let rect = [(0.0, 0.0), (w, 0.0), (w, h), (0.0, h)];
    // The plate as seen (its top), and its shadow on the floor's top (z = 0): the hull of its
    // eight corners moved along the light.
    let plate: Vec<DVec2> = rect
        .iter()
        .map(|&(u, v)| to_px(corner(u, v, z0 + 1.0)))
        .collect();
    let mut pts: Vec<DVec2> = Vec::new();
    for z in [z0, z0 + 1.0] {
        for &(u, v) in &rect {
            let p = corner(u, v, z);
            pts.push(to_px(p - light * (p.z / light.z)));
        }
    }
    let shadow = Outline::Polygon(hull(&pts));
    let plate = Outline::Polygon(plate);
    let (beam, st) = draw(&src, Antialias::Beam(8), true, Look::Shaded);
    let (ss4, _) = draw(&src, Antialias::Supersample(4), true, Look::Shaded);
    let (off, _) = draw(&src, Antialias::Beam(8), false, Look::Shaded);
    // Floor pixels wholly lit and wholly in shadow, away from the plate.
    let mut lit_at = None;
    let mut dark_at = None;
    for py in 0..SIDE {
        for px in 0..SIDE {
            if plate.coverage(px, py) > 0.0
                || !(4..SIDE - 4).contains(&px)
                || !(4..SIDE - 4).contains(&py)
            {
                continue;
            }
            let a = shadow.coverage(px, py);
            if a >= 1.0 - 1e-9 && dark_at.is_none() {
                dark_at = Some((px, py));
            } else if a <= 0.0 && lit_at.is_none() {
                lit_at = Some((px, py));
            }
        }
    }
    let (lit_at, dark_at) = (
        lit_at.expect("a lit pixel"),
        dark_at.expect("a shadowed pixel"),
    );
    // Floor pixels along the shadow's edge, away from the plate (and its neighbours, for the
    // spread of its own edge).
    let cover = |x: u32, y: u32| {
        let inner = (1..SIDE - 1).contains(&x) && (1..SIDE - 1).contains(&y);
        let near_plate =
            || (x - 1..=x + 1).any(|a| (y - 1..=y + 1).any(|b| plate.coverage(a, b) > 0.0));
        let a = shadow.coverage(x, y);
        (inner && partial(a) && !near_plate()).then(|| (a, shadow.corner_in(x, y)))
    };
    let measure = |img: &Image| errors(img, dark_at, lit_at, 40.0, cover);
    let (e_beam, e_off, e_ss4) = (measure(&beam), measure(&off), measure(&ss4));
    assert!(
        e_beam.len() > 40,
        "the shadow's edge crosses {} pixels",
        e_beam.len()
    );
    // Counted apart from the plate's own edges, which the estimator colours too.
    let runs = [(&beam, &e_beam[..]), (&off, &e_off[..]), (&ss4, &e_ss4[..])];
    check(
        "shadow-edge",
        runs,
        st.beam.coverage_shadow_pixels,
        st.beam.coverage_fallbacks,
    );
}

/// The convex hull of some points (Andrew's monotone chain).
fn hull(points: &[DVec2]) -> Vec<DVec2> {
    let mut p = points.to_vec();
    p.sort_by(|a, b| a.x.total_cmp(&b.x).then(a.y.total_cmp(&b.y)));
    let mut h: Vec<DVec2> = Vec::new();
    for pass in 0..2 {
        let start = h.len();
        let it: Vec<DVec2> = if pass == 0 {
            p.clone()
        } else {
            p.iter().rev().copied().collect()
        };
        for q in it {
            while h.len() >= start + 2
                && (h[h.len() - 1] - h[h.len() - 2]).perp_dot(q - h[h.len() - 2]) <= 0.0
            {
                h.pop();
            }
            h.push(q);
        }
        h.pop();
    }
    h
}
