//! The beam tracer's two claims (issue 5), on generated scenes seen from above through an
//! orthogonal camera, one pixel per world unit:
//!
//! - **Small objects**: 500 spheres of 0.1–0.6 px across and 50 cylinders 0.2 px wide in front
//!   of a dark backdrop. With `--aa beam` every sphere's pixel and every pixel a cylinder's
//!   axis crosses for at least half a pixel changes colour, and no pixel differs from an
//!   `ss:16` reference by more than 0.15 (colours in 0..1). How many `none` and `ss:4` miss
//!   is printed (`cargo test --test render_beam_aa -- --nocapture`).
//! - **Small shadows**: thin poles and small spheres over a floor, their shadows under a pixel
//!   wide: every floor pixel that the `ss:16` reference shows darker than the bare floor is
//!   darker with the beam tracer too.
//! - **Thin things carved by CSG**: walls 0.1–0.3 px thick and pillars 0.06–0.12 px across left
//!   by differences of wide boxes (no leaf is thin): every pixel a wall's top crosses changes,
//!   and every floor pixel `ss:16` shows in a pillar's shadow is darker with the beam tracer.
//!
//! On failure the images go to `target/tmp/beam-aa/`.

mod common;

use std::path::{Path, PathBuf};

use common::scenes::{
    BACKDROP, FLOOR, SIDE, crossed_pixels, differs, hash, lost_shadow, misses, shadow_pixels,
    small_objects, small_shadows, top_camera,
};
use glam::DVec3;
use scadbeam::csg::Scene;
use scadbeam::render::{Antialias, Facets, Image, Look, Prepared, RenderSettings, render};

fn scene(src: &str) -> Scene {
    scadbeam::pipeline::Job::from_text("/nonexistent/beam.scad", "beam.scad", src)
        .load()
        .expect("parses")
        .evaluate()
        .lower()
        .into_scene()
}

fn draw(src: &str, settings: &RenderSettings) -> Image {
    let s = scene(src);
    let p = Prepared::new(&s, Facets::Auto);
    render(&p, &top_camera(), settings).0
}

fn settings(look: Look, aa: Antialias, shadows: bool) -> RenderSettings {
    RenderSettings {
        look,
        aa,
        shadows,
        ..RenderSettings::default()
    }
}

/// The beam tracers under test: the default (edge pixels where nothing small can hide sampled
/// inside, the contrast stop) and the paper's subdivision to 1/8 pixel with corners alone.
/// Coarser finest regions do not keep these claims: `beam:2` and `beam:1` (sampled inside
/// their finest regions) lose 3 of the carved walls' pixels and 30 of the carved pillars'
/// shadow pixels, `beam:2` misjudges a small sphere's pixel by 83/255 and `beam:1` two bumps'
/// amounts by more than 2x (measured 2026-12-25 with this file's modes extended).
const BEAMS: [&str; 2] = ["default", "beam:8-corners"];

fn beam(mode: &str, look: Look, shadows: bool) -> RenderSettings {
    let s = settings(look, Antialias::default(), shadows);
    match mode {
        "default" => s,
        _ => RenderSettings {
            aa: Antialias::Beam(8),
            beam_samples: 0,
            beam_refine: 0.0,
            beam_contrast: 0.0,
            ..s
        },
    }
}

fn out_dir() -> PathBuf {
    let d = Path::new(env!("CARGO_MANIFEST_DIR")).join("target/tmp/beam-aa");
    let _ = std::fs::create_dir_all(&d);
    d
}

fn save(img: &Image, name: &str) {
    if let Ok(b) = img.to_png(false) {
        let _ = std::fs::write(out_dir().join(name), b);
    }
}

#[test]
fn beam_finds_every_small_object() {
    for mode in BEAMS {
        small_objects_in(mode);
    }
}

fn small_objects_in(mode: &str) {
    let sc = small_objects();
    let cam = top_camera();
    let look = Look::OpenScad;
    let beam = draw(&sc.src, &self::beam(mode, look, false));
    let bare = draw(BACKDROP, &self::beam(mode, look, false));
    let reference = draw(&sc.src, &settings(look, Antialias::Supersample(16), false));
    let none = draw(&sc.src, &settings(look, Antialias::None, false));
    let ss4 = draw(&sc.src, &settings(look, Antialias::Supersample(4), false));
    let (bs, bc, pixels) = misses(&beam, &bare, &sc, &cam);
    let (ns, nc, _) = misses(&none, &bare, &sc, &cam);
    let (ss, sc4, _) = misses(&ss4, &bare, &sc, &cam);
    eprintln!(
        "small objects at {SIDE}x{SIDE}: 500 spheres, 50 cylinders crossing {pixels} pixels; \
         missed spheres / cylinder pixels: none {ns} / {nc}, ss:4 {ss} / {sc4}, {mode} {bs} / {bc}"
    );
    let worst = beam
        .pixels
        .iter()
        .zip(&reference.pixels)
        .map(|(a, b)| (0..3).map(|i| a[i].abs_diff(b[i])).max().unwrap_or(0))
        .max()
        .unwrap_or(0);
    if bs + bc > 0 || f64::from(worst) / 255.0 > 0.15 {
        save(&beam, &format!("small-{mode}.png"));
        save(&reference, "small-ss16.png");
        save(&bare, "small-bare.png");
    }
    assert_eq!(bs, 0, "{mode} lost {bs} spheres");
    assert_eq!(bc, 0, "{mode} left {bc} cylinder pixels unchanged");
    assert!(
        f64::from(worst) / 255.0 <= 0.15,
        "{mode}: a pixel differs from ss:16 by {worst}/255"
    );
    // The scene is a real test: one ray per pixel loses most of it.
    assert!(ns > 250, "none misses only {ns} spheres");
}

/// The floor pixels that `ss:16` shows darker than the bare floor (not counting the casters'
/// own pixels), and those of them the beam tracer leaves as light as the bare floor.
fn shadow_losses(src: &str, floor: &str, name: &str, mode: &str) -> (usize, Vec<(u32, u32)>) {
    let look = Look::Shaded;
    let reference = draw(src, &settings(look, Antialias::Supersample(16), true));
    let beam = draw(src, &self::beam(mode, look, true));
    let bare = draw(floor, &self::beam(mode, look, true));
    // The casters themselves: where the scene without shadows differs from the bare floor.
    let unshadowed = draw(src, &settings(look, Antialias::Supersample(16), false));
    let bare_unshadowed = draw(floor, &settings(look, Antialias::Supersample(16), false));
    let shadow = shadow_pixels(&reference, &bare, &unshadowed, &bare_unshadowed);
    let lost = lost_shadow(&beam, &bare, &shadow);
    let shadow = shadow.len();
    if !lost.is_empty() {
        save(&beam, &format!("{name}-{mode}.png"));
        save(&reference, &format!("{name}-ss16.png"));
    }
    (shadow, lost)
}

#[test]
fn beam_finds_every_small_shadow() {
    for mode in BEAMS {
        let (floor, src) = (FLOOR, small_shadows());
        let (shadow, lost) = shadow_losses(&src, floor, "shadow", mode);
        eprintln!(
            "small shadows: {shadow} darkened floor pixels in ss:16, {mode} misses {}",
            lost.len()
        );
        assert!(shadow > 100, "the scene casts shadows ({shadow} pixels)");
        assert!(lost.is_empty(), "{mode} lost shadow pixels {lost:?}");
    }
}

/// Walls 0.1–0.3 px thick left by a difference of two wide boxes: thinner than a pixel although
/// no leaf is.
fn carved_walls() -> (String, Vec<(DVec3, DVec3)>) {
    let mut src = String::new();
    let mut tops = Vec::new();
    for i in 0..12u64 {
        let c = DVec3::new(-54.0 + 9.5 * i as f64, -30.0 + 40.0 * hash(8000 + i), 0.0);
        let a = 180.0 * hash(8100 + i);
        let t = 0.1 + 0.2 * hash(8200 + i);
        src += &format!(
            "color([1, 0.9, 0.6]) translate([{}, {}, 0]) rotate([0, 0, {a}]) difference() {{ \
             cube([6, 8, 5]); translate([{t}, -1, -1]) cube([6, 10, 7]); }}\n",
            c.x, c.y
        );
        // The wall's top, along its middle, a little in from its ends.
        let (ca, sa) = (a.to_radians().cos(), a.to_radians().sin());
        let at = |x: f64, y: f64| c + DVec3::new(x * ca - y * sa, x * sa + y * ca, 5.0);
        tops.push((at(t / 2.0, 0.5), at(t / 2.0, 7.5)));
    }
    (src, tops)
}

#[test]
fn beam_finds_thin_carved_walls_and_carved_shadows() {
    for mode in BEAMS {
        carved_in(mode);
    }
}

fn carved_in(mode: &str) {
    let (walls, tops) = carved_walls();
    let cam = top_camera();
    // The walls' tops before a dark backdrop: every pixel a top crosses changes.
    let backdrop = BACKDROP;
    let look = Look::OpenScad;
    let beam = draw(
        &format!("{backdrop}{walls}"),
        &self::beam(mode, look, false),
    );
    let bare = draw(backdrop, &self::beam(mode, look, false));
    let mut pixels = 0;
    let mut unchanged = Vec::new();
    for &(a, b) in &tops {
        for (x, y) in crossed_pixels(&cam, a, b) {
            pixels += 1;
            if !differs(beam.get(x, y), bare.get(x, y)) {
                unchanged.push((x, y));
            }
        }
    }
    if !unchanged.is_empty() {
        save(&beam, &format!("walls-{mode}.png"));
    }
    // Thin pillars carved out of wide boxes, over a floor: their shadows are thinner than a
    // finest region, though every leaf that casts them is wide.
    let floor = FLOOR;
    let mut pillars = String::new();
    for i in 0..12u64 {
        let (x, y) = (-54.0 + 9.5 * i as f64, 20.0 + 20.0 * hash(8300 + i));
        let t = 0.06 + 0.06 * hash(8400 + i);
        let (lo, hi) = (2.0 - t / 2.0, 2.0 + t / 2.0);
        pillars += &format!(
            "translate([{x}, {y}, 0]) difference() {{ cube([4, 4, 6]); \
             translate([-1, -1, -1]) cube([1 + {lo}, 6, 8]); translate([{hi}, -1, -1]) cube([3, 6, 8]); \
             translate([-1, -1, -1]) cube([6, 1 + {lo}, 8]); translate([-1, {hi}, -1]) cube([6, 3, 8]); }}\n"
        );
    }
    let (shadow, lost) = shadow_losses(&format!("{floor}{pillars}"), floor, "pillars-shadow", mode);
    eprintln!(
        "carved walls: 12 walls 0.1-0.3 px thick crossing {pixels} pixels, {mode} leaves {} \
         unchanged; carved pillars: {shadow} darkened floor pixels in ss:16, {mode} misses {}",
        unchanged.len(),
        lost.len()
    );
    assert!(pixels > 60, "the walls cross pixels ({pixels})");
    assert!(
        unchanged.is_empty(),
        "{mode} lost wall pixels {unchanged:?}"
    );
    assert!(shadow > 30, "the pillars cast shadows ({shadow} pixels)");
    assert!(lost.is_empty(), "{mode} lost shadow pixels {lost:?}");
}

/// Spheres pressed against a wall from behind, each bulging through its face in a disc 0.3–0.8
/// px across: every corner ray of the wall's regions crosses the sphere behind the face, the
/// same way, and sees the face, so a test of the whole crossings finds nothing between them.
/// The bump lies in front of the face (issue 19's test of what lies in front).
#[test]
fn beam_finds_bumps_through_a_wall() {
    for mode in BEAMS {
        bumps_in(mode);
    }
}

fn bumps_in(mode: &str) {
    let cam = top_camera();
    let wall = "color([0.3, 0.5, 0.8]) translate([-100, -100, -5]) cube([200, 200, 5]);\n";
    let r_big = 20.0;
    let mut src = wall.to_string();
    let mut centres = Vec::new();
    for i in 0..12u64 {
        let c = DVec3::new(
            -54.0 + 9.5 * i as f64 + hash(8500 + i),
            -30.0 + 60.0 * hash(8600 + i),
            0.0,
        );
        // The bump's disc on the face has radius r: the sphere's top is h = r² / 2R above it.
        let r = 0.15 + 0.25 * hash(8700 + i);
        let h = r * r / (2.0 * r_big);
        src += &format!(
            "color([1, 0.2, 0.1]) translate([{}, {}, {}]) sphere({r_big}, $fn = 200);\n",
            c.x,
            c.y,
            h - r_big
        );
        centres.push(c);
    }
    let s = self::beam(mode, Look::OpenScad, false);
    let beam = draw(&src, &s);
    let bare = draw(wall, &s);
    let mut lost = Vec::new();
    for c in &centres {
        let (x, y) = common::scenes::pixel_of(&cam, *c);
        if !differs(beam.get(x, y), bare.get(x, y)) {
            lost.push((x, y));
        }
    }
    // And by the right amount: each bump's colour change summed over the pixels around it
    // within a factor of 2 of ss:16's.
    let fine = draw(
        &src,
        &settings(Look::OpenScad, Antialias::Supersample(16), false),
    );
    let change = |img: &Image, (x, y): (u32, u32)| {
        let mut sum = 0.0;
        for yy in y.saturating_sub(2)..=(y + 2).min(SIDE - 1) {
            for xx in x.saturating_sub(2)..=(x + 2).min(SIDE - 1) {
                let (a, b) = (img.get(xx, yy), bare.get(xx, yy));
                sum += (0..3)
                    .map(|i| (a[i] as f64 - b[i] as f64).abs())
                    .sum::<f64>();
            }
        }
        sum
    };
    let mut off = Vec::new();
    for c in &centres {
        let p = common::scenes::pixel_of(&cam, *c);
        let (ours, want) = (change(&beam, p), change(&fine, p));
        eprintln!("{mode}: bump at {p:?}: change {ours:.0} against ss:16's {want:.0}");
        if !(ours <= 2.0 * want && want <= 2.0 * ours) {
            off.push((p, ours, want));
        }
    }
    if !lost.is_empty() || !off.is_empty() {
        save(&beam, &format!("bumps-{mode}.png"));
    }
    assert!(
        lost.is_empty(),
        "{mode}: bumps lost at {lost:?} (target/tmp/beam-aa/bumps-{mode}.png)"
    );
    assert!(
        off.is_empty(),
        "{mode}: bumps' amounts off by more than 2x: {off:?}"
    );
}
