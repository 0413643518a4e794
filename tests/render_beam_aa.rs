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

use std::path::{Path, PathBuf};

use glam::DVec3;
use scadbeam::csg::{self, Scene};
use scadbeam::eval::{Program, evaluate};
use scadbeam::render::camera::{Camera, CameraSpec, CameraView, Projection};
use scadbeam::render::{Antialias, Facets, Image, Look, Prepared, RenderSettings, render};

const SIDE: u32 = 128;

fn scene(src: &str) -> Scene {
    let prog = Program::from_text(Path::new("/nonexistent/beam.scad"), "beam.scad", src.into())
        .expect("parses");
    csg::lower(&evaluate(&prog).top)
}

/// Looking straight down at the origin, orthogonal, `SIDE` pixels for `SIDE` world units.
fn top_camera() -> Camera {
    let half = SIDE as f64 / 2.0;
    let d = half / (scadbeam::render::camera::DEFAULT_FOV.to_radians() / 2.0).tan();
    let spec = CameraSpec {
        view: CameraView::Gimbal {
            translate: DVec3::ZERO,
            rotate: DVec3::ZERO,
            distance: d,
        },
        projection: Projection::Orthogonal,
        width: SIDE,
        height: SIDE,
        ..CameraSpec::default()
    };
    Camera::resolve(&spec, None)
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

/// A repeatable number in `[0, 1)`.
fn hash(i: u64) -> f64 {
    let mut v = i
        .wrapping_mul(0x9e37_79b9_7f4a_7c15)
        .wrapping_add(0x632b_e59b_d9b4_e019);
    v = (v ^ (v >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    v = (v ^ (v >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    v ^= v >> 31;
    (v >> 11) as f64 / (1u64 << 53) as f64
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

fn differs(a: [u8; 4], b: [u8; 4]) -> bool {
    a[..3] != b[..3]
}

/// The pixel (column, row) a world point seen from above falls in.
fn pixel_of(cam: &Camera, p: DVec3) -> (u32, u32) {
    let (x, y) = cam.project(p);
    (x.floor() as u32, y.floor() as u32)
}

struct SmallScene {
    src: String,
    backdrop: String,
    spheres: Vec<DVec3>,
    cylinders: Vec<(DVec3, DVec3)>,
}

fn small_objects() -> SmallScene {
    let backdrop = "color([0.1, 0.1, 0.12]) translate([-100, -100, -20]) cube([200, 200, 1]);\n";
    let mut src = String::from(backdrop);
    let mut spheres = Vec::new();
    // 500 spheres, one per 5×4-pixel cell of a 25×20 grid over the upper part of the image,
    // at sub-pixel positions; diameters from 0.1 to 0.6 px.
    for i in 0..500u64 {
        let (col, row) = ((i % 25) as f64, (i / 25) as f64);
        let x = -62.5 + col * 5.0 + 1.0 + 3.0 * hash(2 * i);
        let y = 62.0 - row * 4.0 - 1.0 - 2.0 * hash(2 * i + 1);
        let d = 0.1 + 0.5 * hash(1000 + i);
        src += &format!("color([1, 1, 1]) translate([{x}, {y}, 0]) sphere(d = {d}, $fn = 16);\n");
        spheres.push(DVec3::new(x, y, 0.0));
    }
    // 50 cylinders 0.2 px wide and 9 px long, at assorted angles, below the spheres.
    let mut cylinders = Vec::new();
    for i in 0..50u64 {
        let (col, row) = ((i % 10) as f64, (i / 10) as f64);
        let c = DVec3::new(-58.0 + col * 12.0, -24.0 - row * 8.0, 0.0);
        let a = 180.0 * hash(5000 + i);
        src += &format!(
            "color([1, 0.9, 0.6]) translate([{}, {}, 0]) rotate([0, 0, {a}]) rotate([0, 90, 0]) \
             cylinder(d = 0.2, h = 9, center = true, $fn = 8);\n",
            c.x, c.y
        );
        let dir = DVec3::new(a.to_radians().cos(), a.to_radians().sin(), 0.0);
        cylinders.push((c - dir * 4.5, c + dir * 4.5));
    }
    SmallScene {
        src,
        backdrop: backdrop.to_string(),
        spheres,
        cylinders,
    }
}

/// The pixels a segment crosses for at least half a pixel of its length.
fn crossed_pixels(cam: &Camera, a: DVec3, b: DVec3) -> Vec<(u32, u32)> {
    let steps = 2000;
    let len = {
        let (pa, pb) = (cam.project(a), cam.project(b));
        ((pa.0 - pb.0).powi(2) + (pa.1 - pb.1).powi(2)).sqrt()
    };
    let mut count = std::collections::BTreeMap::new();
    for k in 0..steps {
        let p = a + (b - a) * ((k as f64 + 0.5) / steps as f64);
        *count.entry(pixel_of(cam, p)).or_insert(0usize) += 1;
    }
    count
        .into_iter()
        .filter(|&(_, n)| n as f64 * len / steps as f64 >= 0.5)
        .map(|(p, _)| p)
        .collect()
}

/// How many spheres and crossed cylinder pixels an image leaves unchanged from the backdrop.
fn misses(img: &Image, bare: &Image, sc: &SmallScene, cam: &Camera) -> (usize, usize, usize) {
    let sphere_miss = sc
        .spheres
        .iter()
        .filter(|&&p| {
            let (x, y) = pixel_of(cam, p);
            !differs(img.get(x, y), bare.get(x, y))
        })
        .count();
    let mut pixels = 0;
    let mut cyl_miss = 0;
    for &(a, b) in &sc.cylinders {
        for (x, y) in crossed_pixels(cam, a, b) {
            pixels += 1;
            if !differs(img.get(x, y), bare.get(x, y)) {
                cyl_miss += 1;
            }
        }
    }
    (sphere_miss, cyl_miss, pixels)
}

#[test]
fn beam_finds_every_small_object() {
    let sc = small_objects();
    let cam = top_camera();
    let look = Look::OpenScad;
    let beam = draw(&sc.src, &settings(look, Antialias::Beam(8), false));
    let bare = draw(&sc.backdrop, &settings(look, Antialias::Beam(8), false));
    let reference = draw(&sc.src, &settings(look, Antialias::Supersample(16), false));
    let none = draw(&sc.src, &settings(look, Antialias::None, false));
    let ss4 = draw(&sc.src, &settings(look, Antialias::Supersample(4), false));
    let (bs, bc, pixels) = misses(&beam, &bare, &sc, &cam);
    let (ns, nc, _) = misses(&none, &bare, &sc, &cam);
    let (ss, sc4, _) = misses(&ss4, &bare, &sc, &cam);
    eprintln!(
        "small objects at {SIDE}x{SIDE}: 500 spheres, 50 cylinders crossing {pixels} pixels; \
         missed spheres / cylinder pixels: none {ns} / {nc}, ss:4 {ss} / {sc4}, beam {bs} / {bc}"
    );
    let worst = beam
        .pixels
        .iter()
        .zip(&reference.pixels)
        .map(|(a, b)| (0..3).map(|i| a[i].abs_diff(b[i])).max().unwrap_or(0))
        .max()
        .unwrap_or(0);
    if bs + bc > 0 || f64::from(worst) / 255.0 > 0.15 {
        save(&beam, "small-beam.png");
        save(&reference, "small-ss16.png");
        save(&bare, "small-bare.png");
    }
    assert_eq!(bs, 0, "the beam tracer lost {bs} spheres");
    assert_eq!(bc, 0, "the beam tracer left {bc} cylinder pixels unchanged");
    assert!(
        f64::from(worst) / 255.0 <= 0.15,
        "a pixel differs from ss:16 by {worst}/255"
    );
    // The scene is a real test: one ray per pixel loses most of it.
    assert!(ns > 250, "none misses only {ns} spheres");
}

/// The floor pixels that `ss:16` shows darker than the bare floor (not counting the casters'
/// own pixels), and those of them the beam tracer leaves as light as the bare floor.
fn shadow_losses(src: &str, floor: &str, name: &str) -> (usize, Vec<(u32, u32)>) {
    let look = Look::Shaded;
    let reference = draw(src, &settings(look, Antialias::Supersample(16), true));
    let beam = draw(src, &settings(look, Antialias::Beam(8), true));
    let bare = draw(floor, &settings(look, Antialias::Beam(8), true));
    // The casters themselves: where the scene without shadows differs from the bare floor.
    let unshadowed = draw(src, &settings(look, Antialias::Supersample(16), false));
    let bare_unshadowed = draw(floor, &settings(look, Antialias::Supersample(16), false));
    let darker = |a: [u8; 4], b: [u8; 4]| (0..3).any(|i| a[i] < b[i]);
    let mut shadow = 0;
    let mut lost = Vec::new();
    for y in 0..SIDE {
        for x in 0..SIDE {
            if differs(unshadowed.get(x, y), bare_unshadowed.get(x, y)) {
                continue; // a caster, not its shadow
            }
            if darker(reference.get(x, y), bare.get(x, y)) {
                shadow += 1;
                if !darker(beam.get(x, y), bare.get(x, y)) {
                    lost.push((x, y));
                }
            }
        }
    }
    if !lost.is_empty() {
        save(&beam, &format!("{name}-beam.png"));
        save(&reference, &format!("{name}-ss16.png"));
    }
    (shadow, lost)
}

#[test]
fn beam_finds_every_small_shadow() {
    let floor = "color([0.9, 0.9, 0.85]) translate([-100, -100, -1]) cube([200, 200, 1]);\n";
    let mut src = String::from(floor);
    // Thin poles and small raised spheres: shadows 0.2 to 0.6 px wide.
    for i in 0..12u64 {
        let x = -50.0 + 9.0 * i as f64 + hash(7000 + i);
        let y = 30.0 + 10.0 * hash(7100 + i);
        let d = 0.2 + 0.3 * hash(7200 + i);
        src += &format!("translate([{x}, {y}, 0]) cylinder(d = {d}, h = 6, $fn = 8);\n");
        let y = -20.0 - 10.0 * hash(7300 + i);
        let d = 0.25 + 0.3 * hash(7400 + i);
        src += &format!("translate([{x}, {y}, 3]) sphere(d = {d}, $fn = 12);\n");
    }
    let (shadow, lost) = shadow_losses(&src, floor, "shadow");
    eprintln!(
        "small shadows: {shadow} darkened floor pixels in ss:16, beam misses {}",
        lost.len()
    );
    assert!(shadow > 100, "the scene casts shadows ({shadow} pixels)");
    assert!(
        lost.is_empty(),
        "the beam tracer lost shadow pixels {lost:?}"
    );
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
    let (walls, tops) = carved_walls();
    let cam = top_camera();
    // The walls' tops before a dark backdrop: every pixel a top crosses changes.
    let backdrop = "color([0.1, 0.1, 0.12]) translate([-100, -100, -20]) cube([200, 200, 1]);\n";
    let look = Look::OpenScad;
    let beam = draw(
        &format!("{backdrop}{walls}"),
        &settings(look, Antialias::Beam(8), false),
    );
    let bare = draw(backdrop, &settings(look, Antialias::Beam(8), false));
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
        save(&beam, "walls-beam.png");
    }
    // Thin pillars carved out of wide boxes, over a floor: their shadows are thinner than a
    // finest region, though every leaf that casts them is wide.
    let floor = "color([0.9, 0.9, 0.85]) translate([-100, -100, -1]) cube([200, 200, 1]);\n";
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
    let (shadow, lost) = shadow_losses(&format!("{floor}{pillars}"), floor, "pillars-shadow");
    eprintln!(
        "carved walls: 12 walls 0.1-0.3 px thick crossing {pixels} pixels, beam leaves {} \
         unchanged; carved pillars: {shadow} darkened floor pixels in ss:16, beam misses {}",
        unchanged.len(),
        lost.len()
    );
    assert!(pixels > 60, "the walls cross pixels ({pixels})");
    assert!(
        unchanged.is_empty(),
        "the beam tracer lost wall pixels {unchanged:?}"
    );
    assert!(shadow > 30, "the pillars cast shadows ({shadow} pixels)");
    assert!(
        lost.is_empty(),
        "the beam tracer lost shadow pixels {lost:?}"
    );
}
