//! The beam tracer's two claims (issue 5), on generated scenes seen from above through an
//! orthogonal camera, one pixel per world unit:
//!
//! - **Small objects**: 500 spheres of 0.1–0.6 px across and 50 cylinders 0.2 px wide in front
//!   of a dark backdrop. With `--aa beam` every sphere's pixel and every pixel a cylinder's
//!   axis crosses for at least half a pixel changes colour, and no pixel differs from an
//!   `ss:16` reference by more than 0.15 (colours in 0..1). How many `none` and `ss:4` miss
//!   is printed (`cargo test --test render_beam_aa -- --nocapture`). And by the right amount
//!   (issue 19): each object's colour change over its pixels within 2x of `ss:16`'s (spheres
//!   of 0.25 px and more: `ss:16` cannot measure smaller ones), and every pixel away from the
//!   objects exactly the bare backdrop; how often the visibility floor fires is printed.
//! - **Small shadows**: thin poles and small spheres over a floor, their shadows under a pixel
//!   wide: every floor pixel that the `ss:16` reference shows darker than the bare floor is
//!   darker with the beam tracer too, and each shadow's darkening is within 2x of `ss:16`'s.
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
use scadbeam::render::{
    Antialias, Facets, Image, Look, Prepared, RenderSettings, RenderStats, render,
};

fn scene(src: &str) -> Scene {
    scadbeam::pipeline::Job::from_text("/nonexistent/beam.scad", "beam.scad", src)
        .load()
        .expect("parses")
        .evaluate()
        .lower()
        .into_scene()
}

fn draw(src: &str, settings: &RenderSettings) -> Image {
    draw_counted(src, settings).0
}

fn draw_counted(src: &str, settings: &RenderSettings) -> (Image, RenderStats) {
    let s = scene(src);
    let p = Prepared::new(&s, Facets::Auto);
    render(&p, &top_camera(), settings)
}

/// The colour change from `bare` summed over `pixels` (channels summed, 8-bit levels).
fn change(img: &Image, bare: &Image, pixels: &[(u32, u32)]) -> f64 {
    pixels
        .iter()
        .map(|&(x, y)| {
            let (a, b) = (img.get(x, y), bare.get(x, y));
            (0..3)
                .map(|i| (a[i] as f64 - b[i] as f64).abs())
                .sum::<f64>()
        })
        .sum()
}

/// The pixels whose squares come within `reach` of the image point `(cx, cy)`.
fn near(cx: f64, cy: f64, reach: f64) -> Vec<(u32, u32)> {
    let (x0, x1) = (
        (cx - reach).floor().max(0.0),
        (cx + reach).floor().min(SIDE as f64 - 1.0),
    );
    let (y0, y1) = (
        (cy - reach).floor().max(0.0),
        (cy + reach).floor().min(SIDE as f64 - 1.0),
    );
    let mut out = Vec::new();
    for y in y0 as u32..=y1 as u32 {
        for x in x0 as u32..=x1 as u32 {
            out.push((x, y));
        }
    }
    out
}

/// Whether `ours` is within a factor of 2 of `want` (both colour changes).
fn within_2x(ours: f64, want: f64) -> bool {
    ours <= 2.0 * want && want <= 2.0 * ours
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
    let (beam, stats) = draw_counted(&sc.src, &self::beam(mode, look, false));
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
    // By the right amount: each sphere's colour change over the pixels it can touch (it is
    // at most 0.6 px across, and the spheres are at least 2 px apart), and each cylinder's
    // over the pixels within a pixel of its axis, within a factor of 2 of ss:16's.
    // Spheres under 0.25 px across are left out of the assertion: ss:16 meets one with about
    // `256 · area` samples, under 13 of them, so its own amount is off by more than 2x
    // (counted and printed, not asserted).
    let mut off = Vec::new();
    let (mut tiny_off, mut checked) = (0, sc.cylinders.len());
    for (i, c) in sc.spheres.iter().enumerate() {
        let (x, y) = cam.project(*c);
        let px = near(x, y, 0.3);
        let (ours, want) = (change(&beam, &bare, &px), change(&reference, &bare, &px));
        // The diameter, as `small_objects` draws it.
        let d = 0.1 + 0.5 * hash(1000 + i as u64);
        checked += usize::from(d >= 0.25);
        if !within_2x(ours, want) {
            if d < 0.25 {
                tiny_off += 1;
            } else {
                off.push(format!(
                    "sphere {i} (d = {d:.2}): {ours:.0} against {want:.0}"
                ));
            }
        }
    }
    let mut around: std::collections::BTreeSet<(u32, u32)> = Default::default();
    for (i, &(a, b)) in sc.cylinders.iter().enumerate() {
        let ((ax, ay), (bx, by)) = (cam.project(a), cam.project(b));
        let mut px = std::collections::BTreeSet::new();
        for k in 0..=200 {
            let t = k as f64 / 200.0;
            px.extend(near(ax + (bx - ax) * t, ay + (by - ay) * t, 1.0));
        }
        around.extend(px.iter().copied());
        let px: Vec<_> = px.into_iter().collect();
        let (ours, want) = (change(&beam, &bare, &px), change(&reference, &bare, &px));
        if !within_2x(ours, want) {
            off.push(format!("cylinder {i}: {ours:.0} against {want:.0}"));
        }
    }
    // Away from every object the picture is the bare backdrop, exactly.
    for &c in &sc.spheres {
        let (x, y) = cam.project(c);
        around.extend(near(x, y, 1.0));
    }
    let stray: Vec<(u32, u32)> = (0..SIDE)
        .flat_map(|y| (0..SIDE).map(move |x| (x, y)))
        .filter(|p| !around.contains(p) && beam.get(p.0, p.1) != bare.get(p.0, p.1))
        .collect();
    eprintln!(
        "{mode}: {} of {checked} objects' amounts off by more than 2x (and {tiny_off} of the \
         spheres under 0.25 px); {} pixels away from every object differ from the backdrop; \
         the visibility floor fired {} times",
        off.len(),
        stray.len(),
        stats.beam.visibility_floor
    );
    assert!(off.is_empty(), "{mode}: amounts off: {off:?}");
    assert!(
        stray.is_empty(),
        "{mode}: pixels away from objects changed: {stray:?}"
    );
}

/// What [`shadow_losses`] finds: the floor pixels `ss:16` darkens, those the beam tracer
/// leaves light, and the shadows (8-connected groups of those pixels) whose darkening summed
/// over their pixels is not within a factor of 2 of `ss:16`'s (with both sums).
struct ShadowCheck {
    pixels: usize,
    lost: Vec<(u32, u32)>,
    groups: usize,
    off: Vec<(usize, f64, f64)>,
}

/// The floor pixels that `ss:16` shows darker than the bare floor (not counting the casters'
/// own pixels), those of them the beam tracer leaves as light as the bare floor, and the
/// shadows whose amounts are off ([`ShadowCheck`]).
fn shadow_losses(src: &str, floor: &str, name: &str, mode: &str) -> ShadowCheck {
    let look = Look::Shaded;
    let reference = draw(src, &settings(look, Antialias::Supersample(16), true));
    let beam = draw(src, &self::beam(mode, look, true));
    let bare = draw(floor, &self::beam(mode, look, true));
    // The casters themselves: where the scene without shadows differs from the bare floor.
    let unshadowed = draw(src, &settings(look, Antialias::Supersample(16), false));
    let bare_unshadowed = draw(floor, &settings(look, Antialias::Supersample(16), false));
    let shadow = shadow_pixels(&reference, &bare, &unshadowed, &bare_unshadowed);
    let lost = lost_shadow(&beam, &bare, &shadow);
    let groups = common::scenes::groups(&shadow);
    let off: Vec<(usize, f64, f64)> = groups
        .iter()
        .enumerate()
        .map(|(i, g)| (i, change(&beam, &bare, g), change(&reference, &bare, g)))
        .filter(|&(_, ours, want)| !within_2x(ours, want))
        .collect();
    if !lost.is_empty() || !off.is_empty() {
        save(&beam, &format!("{name}-{mode}.png"));
        save(&reference, &format!("{name}-ss16.png"));
    }
    ShadowCheck {
        pixels: shadow.len(),
        lost,
        groups: groups.len(),
        off,
    }
}

#[test]
fn beam_finds_every_small_shadow() {
    for mode in BEAMS {
        let (floor, src) = (FLOOR, small_shadows());
        let ShadowCheck {
            pixels: shadow,
            lost,
            groups,
            off,
        } = shadow_losses(&src, floor, "shadow", mode);
        eprintln!(
            "small shadows: {shadow} darkened floor pixels in ss:16 ({groups} shadows), {mode} \
             misses {}, {} shadows' amounts off by more than 2x",
            lost.len(),
            off.len()
        );
        assert!(shadow > 100, "the scene casts shadows ({shadow} pixels)");
        assert!(groups >= 20, "the shadows are apart ({groups} groups)");
        assert!(lost.is_empty(), "{mode} lost shadow pixels {lost:?}");
        assert!(
            off.is_empty(),
            "{mode}: shadows' amounts (ours, ss:16's) off: {off:?}"
        );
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
    let ShadowCheck {
        pixels: shadow,
        lost,
        ..
    } = shadow_losses(&format!("{floor}{pillars}"), floor, "pillars-shadow", mode);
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
    let mut off = Vec::new();
    for c in &centres {
        let p = common::scenes::pixel_of(&cam, *c);
        // The 5 × 5 pixels around it.
        let around = near(p.0 as f64 + 0.5, p.1 as f64 + 0.5, 2.0);
        let (ours, want) = (change(&beam, &bare, &around), change(&fine, &bare, &around));
        eprintln!("{mode}: bump at {p:?}: change {ours:.0} against ss:16's {want:.0}");
        if !within_2x(ours, want) {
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
