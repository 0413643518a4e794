//! OpenSCAD's colours and lighting: the three face colours of the default view of a cube
//! (byte-exact against OpenSCAD 2021.01's PNG), the colour schemes and the preview colours of
//! `#`, `%`, cut and coloured surfaces.

mod common;

use common::scene;
use glam::DVec3;
use scadbeam::csg::{self, Aabb};
use scadbeam::render::camera::{Camera, CameraSpec};
use scadbeam::render::shade::{
    BACKGROUND_MODIFIER, ColorScheme, HIGHLIGHT, Rgba, Role, openscad_look, over, parse_hex,
    preview_color, to_hex, to_rgba8, unit_to_u8,
};
use scadbeam::render::{Facets, Prepared};

fn bbox(s: &csg::Scene) -> Option<Aabb> {
    s.root.as_ref().map(|r| r.bounds())
}

/// The default PNG camera of `cube(10, center=true)` and the lit colour of its face with world
/// normal `n`.
fn cube_face(n: DVec3) -> Rgba {
    let s = scene("cube(10, center=true);");
    let cam = Camera::resolve(&CameraSpec::default(), bbox(&s));
    openscad_look(ColorScheme::CORNFIELD.face_front, cam.eye_normal(n))
}

/// Must-show: OpenSCAD 2021.01's `openscad -o cube.png` of `cube(10, center=true)` has
/// exactly these three face colours (top, front −Y, right +X); see
/// `openscad-semantics.md` §4.4.
#[test]
fn default_cube_face_colours_are_byte_exact() {
    assert_eq!(to_hex(cube_face(DVec3::Z)), "#fad82c");
    assert_eq!(to_hex(cube_face(DVec3::NEG_Y)), "#8f7b19");
    assert_eq!(to_hex(cube_face(DVec3::X)), "#a58f1d");
    // Opaque, and as bytes.
    assert_eq!(to_rgba8(cube_face(DVec3::Z)), [0xfa, 0xd8, 0x2c, 0xff]);
}

/// The same colours from traced rays: the normals the tracer reports at the three visible
/// faces, hit through the pixels they project to.
#[test]
fn default_cube_face_colours_from_traced_rays() {
    let s = scene("cube(10, center=true);");
    let cam = Camera::resolve(&CameraSpec::default(), bbox(&s));
    let p = Prepared::new(&s, Facets::Smooth);
    let (t0, t1) = cam.clip();
    for (centre, want) in [
        (DVec3::new(0.0, 0.0, 5.0), "#fad82c"),
        (DVec3::new(0.0, -5.0, 0.0), "#8f7b19"),
        (DVec3::new(5.0, 0.0, 0.0), "#a58f1d"),
    ] {
        let (px, py) = cam.project(centre);
        let h = p.trace(&cam.ray(px, py), t0, t1).expect("hits the cube");
        let c = openscad_look(ColorScheme::CORNFIELD.face_front, cam.eye_normal(h.normal));
        assert_eq!(to_hex(c), want, "face at {centre}");
    }
}

/// The channels of the three faces times 255 are far from any rounding boundary (so float
/// precision, f32 in OpenGL, cannot change a byte).
#[test]
fn face_colours_are_far_from_rounding_boundaries() {
    for n in [DVec3::Z, DVec3::NEG_Y, DVec3::X] {
        let c = cube_face(n);
        for v in &c[..3] {
            let x = v * 255.0;
            let frac = x - x.floor();
            assert!((frac - 0.5).abs() > 0.01, "{n}: {x}");
        }
    }
}

/// Which rounding OpenGL's float → byte conversion is: only `round` gives all three.
#[test]
fn rounding_is_to_nearest_not_truncation() {
    let f = [DVec3::Z, DVec3::NEG_Y, DVec3::X].map(cube_face);
    let trunc: Vec<String> = f
        .iter()
        .map(|c| {
            let b = c.map(|v| (v * 255.0) as u8);
            format!("#{:02x}{:02x}{:02x}", b[0], b[1], b[2])
        })
        .collect();
    assert_ne!(trunc, ["#fad82c", "#8f7b19", "#a58f1d"]);
}

#[test]
fn lighting_formula() {
    let c = [0.5, 0.25, 1.0, 0.4];
    // Facing the light: 0.2 + 1, clamped; alpha kept.
    let l = DVec3::new(-1.0, 1.0, 1.0).normalize();
    let lit = openscad_look(c, l);
    for (a, b) in lit.iter().zip([0.6, 0.3, 1.0, 0.4]) {
        assert!((a - b).abs() < 1e-15, "{lit:?}");
    }
    // The back side is lit the same (the opposite light).
    assert_eq!(openscad_look(c, -l), openscad_look(c, l));
    // Perpendicular to the lights: ambient only.
    let p = DVec3::new(1.0, 1.0, 0.0).normalize();
    let a = openscad_look(c, p);
    for i in 0..3 {
        assert!((a[i] - 0.2 * c[i]).abs() < 1e-15);
    }
    // No panic, no NaN bytes on NaN input.
    let n = openscad_look(c, DVec3::NAN);
    assert_eq!(to_rgba8(n)[0], 0);
}

#[test]
fn schemes_by_name() {
    for (name, front, back, bg) in [
        ("Cornfield", "#f9d72c", "#9dcb51", "#ffffe5"),
        ("metallic", "#ddddff", "#dd22dd", "#aaaaff"),
        ("SUNSET", "#ffaaaa", "#882233", "#aa4444"),
        ("Starnight", "#ffffe0", "#00ffff", "#000000"),
        ("beforedawn", "#cccccc", "#5563dd", "#333333"),
        ("Nature", "#16a085", "#dbf4da", "#fafafa"),
        ("deepOcean", "#eeeeee", "#0babc8", "#333333"),
        ("Solarized", "#b58800", "#882233", "#fdf6e3"),
        ("tomorrow night", "#81a2be", "#de935f", "#1d1f21"),
        ("tomorrow-night", "#81a2be", "#de935f", "#1d1f21"),
        ("Tomorrow", "#4271ae", "#f5871f", "#f8f8f8"),
        ("Monotone", "#f9d72c", "#f9d72c", "#ffffe5"),
    ] {
        let s = ColorScheme::by_name(name).unwrap_or_else(|| panic!("{name}"));
        assert_eq!(to_hex(s.face_front), front, "{name}");
        assert_eq!(to_hex(s.face_back), back, "{name}");
        assert_eq!(to_hex(s.background), bg, "{name}");
        assert_eq!(s.highlight, HIGHLIGHT);
        assert_eq!(s.background_modifier, BACKGROUND_MODIFIER);
    }
    assert_eq!(ColorScheme::by_name("Nope"), None);
    assert_eq!(ColorScheme::by_name(""), None);
}

#[test]
fn preview_colours() {
    let cf = ColorScheme::CORNFIELD;
    let red = [1.0, 0.0, 0.0, 1.0];
    assert_eq!(preview_color(&cf, Role::Material, None), cf.face_front);
    assert_eq!(preview_color(&cf, Role::Cutout, None), cf.face_back);
    assert_eq!(preview_color(&cf, Role::Material, Some(red)), red);
    assert_eq!(preview_color(&cf, Role::Cutout, Some(red)), red);
    // `#` ignores color(); `%` takes it.
    assert_eq!(preview_color(&cf, Role::Highlight, Some(red)), HIGHLIGHT);
    assert_eq!(
        preview_color(&cf, Role::Background, None),
        BACKGROUND_MODIFIER
    );
    assert_eq!(preview_color(&cf, Role::Background, Some(red)), red);
    // A channel that is not ≥ 0 (OpenSCAD's "unset" −1, or NaN) takes the scheme's.
    let partial = [-1.0, 0.5, f64::NAN, -1.0];
    assert_eq!(
        preview_color(&cf, Role::Material, Some(partial)),
        [cf.face_front[0], 0.5, cf.face_front[2], 1.0]
    );
    assert_eq!(
        parse_hex("#ff5151").map(|c| c[..3].to_vec()),
        Some(HIGHLIGHT[..3].to_vec())
    );
    assert_eq!(unit_to_u8(HIGHLIGHT[3]), 128);
    assert_eq!(to_hex(BACKGROUND_MODIFIER), "#b4b4b4");
}

/// Premultiplied `over` is OpenGL's `SRC_ALPHA, ONE_MINUS_SRC_ALPHA` blend over an opaque
/// colour, and composes associatively over a transparent one.
#[test]
fn blending() {
    let bg = ColorScheme::CORNFIELD.background;
    let pm = |c: Rgba| [c[0] * c[3], c[1] * c[3], c[2] * c[3], c[3]];
    assert_eq!(over(pm([0.2, 0.4, 0.6, 1.0]), bg), [0.2, 0.4, 0.6, 1.0]);
    assert_eq!(over(pm([0.2, 0.4, 0.6, 0.0]), bg), bg);
    let h = over(pm(HIGHLIGHT), [0.0, 0.0, 0.0, 1.0]);
    let a = 128.0 / 255.0;
    assert!((h[0] - a).abs() < 1e-15 && (h[1] - 81.0 / 255.0 * a).abs() < 1e-15);
    // OpenGL's formula on straight colours, over the opaque background.
    let g =
        |s: Rgba, d: Rgba| -> Rgba { std::array::from_fn(|i| s[i] * s[3] + d[i] * (1.0 - s[3])) };
    let x = over(pm(HIGHLIGHT), bg);
    let y = g(HIGHLIGHT, bg);
    for i in 0..3 {
        assert!((x[i] - y[i]).abs() < 1e-15);
    }
    // Two layers over a transparent background, then over the scheme's: the same as both
    // layers over the scheme's background directly.
    let (l1, l2) = (pm([1.0, 0.0, 0.0, 0.5]), pm([0.0, 0.0, 1.0, 0.25]));
    let a = over(over(l2, over(l1, [0.0; 4])), bg);
    let b = over(l2, over(l1, bg));
    for i in 0..4 {
        assert!((a[i] - b[i]).abs() < 1e-15, "{a:?} {b:?}");
    }
}
