//! Whole images: the PNG command line (`-o x.png` and its flags), the cube's three face
//! colours in a rendered image, a sphere's silhouette radius against the projection formula in
//! both projections, identical bits for any thread count, supersampling, translucency and the
//! `#`/`%` overlays, and the statistics file.

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

use common::scene;
use scadbeam::csg;
use scadbeam::render::camera::{Camera, CameraSpec, Projection, parse_camera};
use scadbeam::render::shade::ColorScheme;
use scadbeam::render::{Antialias, Facets, Image, Look, Prepared, RenderSettings, render};

fn bin() -> &'static str {
    env!("CARGO_BIN_EXE_scadbeam")
}

fn tmp(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join("render_image");
    std::fs::create_dir_all(&d).unwrap();
    d.join(name)
}

fn image_of(src: &str, spec: &CameraSpec, settings: &RenderSettings, facets: Facets) -> Image {
    let s = scene(src);
    let p = Prepared::new(&s, facets);
    let cam = Camera::resolve(spec, Some(csg::preview_bounds(&s)));
    render(&p, &cam, settings).0
}

/// OpenSCAD's look, one ray per pixel centre (what these tests measure against).
fn openscad_settings() -> RenderSettings {
    RenderSettings {
        look: Look::OpenScad,
        shadows: false,
        aa: Antialias::None,
        ..RenderSettings::default()
    }
}

/// The default look, one ray per pixel centre.
fn plain() -> RenderSettings {
    RenderSettings {
        aa: Antialias::None,
        ..RenderSettings::default()
    }
}

/// Runs the binary; returns its exit code and stderr.
fn run(args: &[&str], dir: &Path) -> (i32, String) {
    let out = Command::new(bin())
        .args(args)
        .current_dir(dir)
        .output()
        .expect("runs");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn decode(path: &Path) -> image::RgbaImage {
    image::open(path).expect("a PNG").to_rgba8()
}

/// Must-show: the three face colours of `cube(10, center=true)` in the PNG that
/// `scadbeam cube.scad -o cube.png --look openscad` writes are OpenSCAD's, and they are the
/// image's three most frequent colours after the background.
#[test]
fn cube_png_has_openscads_face_colours() {
    let scad = tmp("cube.scad");
    std::fs::write(&scad, "cube(10, center=true);\n").unwrap();
    let png = tmp("cube.png");
    let (code, err) = run(
        &[
            scad.to_str().unwrap(),
            "-o",
            png.to_str().unwrap(),
            "--look",
            "openscad",
            "--imgsize=256,256",
        ],
        Path::new("."),
    );
    assert_eq!(code, 0, "{err}");
    let img = image::open(&png).unwrap();
    assert_eq!(
        img.color(),
        image::ColorType::Rgb8,
        "RGB without --transparent"
    );
    let img = img.to_rgb8();
    let mut counts = std::collections::HashMap::<[u8; 3], usize>::new();
    for p in img.pixels() {
        *counts.entry(p.0).or_default() += 1;
    }
    let mut by_count: Vec<([u8; 3], usize)> = counts.into_iter().collect();
    by_count.sort_by(|a, b| b.1.cmp(&a.1).then(a.0.cmp(&b.0)));
    let hex = |c: [u8; 3]| format!("#{:02x}{:02x}{:02x}", c[0], c[1], c[2]);
    let top: Vec<String> = by_count.iter().take(4).map(|(c, _)| hex(*c)).collect();
    assert_eq!(top[0], "#ffffe5", "background first: {top:?}");
    let mut faces = top[1..].to_vec();
    faces.sort();
    assert_eq!(faces, ["#8f7b19", "#a58f1d", "#fad82c"], "{by_count:?}");
    // Each face covers thousands of pixels: these are faces, not edge pixels.
    assert!(by_count[3].1 > 2000, "{by_count:?}");
}

/// The coverage-weighted area of the non-background part of an image with a transparent
/// background: the sum of alpha over all pixels, in pixels.
fn covered_area(img: &Image) -> f64 {
    img.pixels.iter().map(|p| p[3] as f64 / 255.0).sum()
}

/// Must-show: a sphere's silhouette radius in pixels is what the projection predicts. A
/// sphere of radius `r` at distance `d` from a perspective eye subtends a half-angle
/// `asin(r / d)`, so its outline is a circle of radius `(h / 2) · tan(asin(r / d)) / tan(fov / 2)`
/// pixels; orthogonally it is `(h / 2) · r / (d · tan(fov / 2))`. Measured from 8×8 supersampled
/// coverage (alpha of a transparent background), to a hundredth of a pixel's worth of area.
#[test]
fn sphere_silhouette_radius_matches_projection() {
    let (w, h) = (200u32, 160u32);
    let fov = 22.5f64;
    for (r, d) in [(10.0f64, 80.0f64), (3.0, 20.0), (25.0, 140.0)] {
        for projection in [Projection::Perspective, Projection::Orthogonal] {
            let mut spec = parse_camera(&format!("0,0,0,55,0,25,{d}")).unwrap();
            spec.width = w;
            spec.height = h;
            spec.projection = projection;
            let settings = RenderSettings {
                aa: Antialias::Supersample(8),
                transparent: true,
                ..openscad_settings()
            };
            let img = image_of(&format!("sphere(r={r});"), &spec, &settings, Facets::Smooth);
            let measured = (covered_area(&img) / std::f64::consts::PI).sqrt();
            let half = (fov / 2.0).to_radians().tan();
            let want = match projection {
                Projection::Perspective => (h as f64 / 2.0) * (r / d).asin().tan() / half,
                Projection::Orthogonal => (h as f64 / 2.0) * r / (d * half),
            };
            assert!(
                (measured - want).abs() < 0.02 * want.max(1.0).sqrt(),
                "r={r} d={d} {projection:?}: measured {measured:.4} px, formula {want:.4} px"
            );
        }
    }
}

/// The same bits whatever the number of threads, for both looks and with supersampling.
#[test]
fn identical_bits_for_any_thread_count() {
    let src = "difference() { sphere(10); cube(12); } translate([12,0,0]) color([0,0,1,0.5]) \
               cylinder(r=4, h=10); %translate([-14,0,0]) cube(5); #translate([0,14,0]) sphere(3);";
    let mut spec = CameraSpec {
        width: 97,
        height: 71,
        ..CameraSpec::default()
    };
    spec.projection = Projection::Perspective;
    for look in [Look::Shaded, Look::OpenScad] {
        for aa in [
            Antialias::None,
            Antialias::Supersample(3),
            Antialias::Beam(8),
        ] {
            let settings = |threads| RenderSettings {
                look,
                aa,
                threads,
                ..RenderSettings::default()
            };
            let one = image_of(src, &spec, &settings(1), Facets::Auto);
            for t in [2, 3, 0] {
                assert!(
                    one == image_of(src, &spec, &settings(t), Facets::Auto),
                    "{look:?} {aa:?}: 1 thread and {t} differ"
                );
            }
        }
    }
}

/// Supersampling averages: an edge pixel of a cube is a mix of the face and the background,
/// and `ss:1` is the same as `none` but for the sample position within the pixel.
#[test]
fn supersampling_mixes_edges() {
    let spec = CameraSpec {
        width: 64,
        height: 64,
        ..CameraSpec::default()
    };
    let src = "cube(10, center=true);";
    let none = image_of(src, &spec, &openscad_settings(), Facets::Exact);
    let ss = image_of(
        src,
        &spec,
        &RenderSettings {
            aa: Antialias::Supersample(4),
            ..openscad_settings()
        },
        Facets::Exact,
    );
    let bg = [0xff, 0xff, 0xe5, 0xff];
    let face_colours = [
        [0xfa, 0xd8, 0x2c, 0xff],
        [0x8f, 0x7b, 0x19, 0xff],
        [0xa5, 0x8f, 0x1d, 0xff],
    ];
    let pure = |p: [u8; 4]| p == bg || face_colours.contains(&p);
    assert!(
        none.pixels.iter().all(|&p| pure(p)),
        "no AA: only pure colours"
    );
    let mixed = ss.pixels.iter().filter(|&&p| !pure(p)).count();
    assert!(
        mixed > 50,
        "ss:4 mixes colours along the edges ({mixed} pixels)"
    );
    // Away from edges both agree.
    assert_eq!(none.get(32, 32), ss.get(32, 32));
    assert_eq!(none.get(0, 0), bg);
    assert_eq!(ss.get(0, 0), bg);
}

/// The default look: shadows darken what the key light cannot reach, and `shadows: false`
/// lights it; a shadow ray is cast only from surfaces that face the light.
#[test]
fn shadows_darken_and_are_counted() {
    // A plate with a cube standing on it, seen from above: the cube shades part of the plate.
    let src = "translate([-30,-30,-1]) cube([60,60,1]); cube([8,8,20]);";
    let spec = CameraSpec {
        width: 120,
        height: 120,
        ..CameraSpec::default()
    };
    let s = scene(src);
    let p = Prepared::new(&s, Facets::Auto);
    let cam = Camera::resolve(&spec, Some(csg::preview_bounds(&s)));
    let with = render(&p, &cam, &plain());
    let without = render(
        &p,
        &cam,
        &RenderSettings {
            shadows: false,
            ..plain()
        },
    );
    assert_eq!(with.1.primary_rays, 120 * 120);
    assert!(with.1.shadow_rays > 0 && with.1.shadow_rays <= with.1.primary_rays);
    assert_eq!(without.1.shadow_rays, 0);
    let luma = |p: [u8; 4]| p[0] as u32 + p[1] as u32 + p[2] as u32;
    let darker = with
        .0
        .pixels
        .iter()
        .zip(&without.0.pixels)
        .filter(|(a, b)| luma(**a) + 30 < luma(**b))
        .count();
    let brighter = with
        .0
        .pixels
        .iter()
        .zip(&without.0.pixels)
        .filter(|(a, b)| luma(**a) > luma(**b))
        .count();
    assert!(darker > 100, "a visible shadow ({darker} pixels)");
    assert_eq!(brighter, 0, "shadows never brighten");
}

/// `%` objects are translucent grey over the background and never part of the model; a `#`
/// object next to others is drawn only translucent red (OpenSCAD 2021.01 takes it out of the
/// union); a translucent `color()` shows what is behind it.
#[test]
fn overlays_and_translucency() {
    let spec = |w| CameraSpec {
        width: w,
        height: w,
        ..CameraSpec::default()
    };
    let centre = |src: &str| {
        let img = image_of(src, &spec(41), &openscad_settings(), Facets::Exact);
        img.get(20, 20)
    };
    let yellow = centre("cube(10, center=true);");
    let bg = [0xff, 0xff, 0xe5, 0xff];
    // Background modifier: grey (180,180,180) at alpha 128/255 over the scheme's background,
    // on both faces of the cube (back, then front).
    let ghost = centre("%cube(10, center=true);");
    assert!(ghost[0] < bg[0] && ghost[0] > 100, "{ghost:?}");
    assert!(
        (ghost[0] as i32 - ghost[1] as i32).abs() < 3,
        "grey: {ghost:?}"
    );
    // Highlight alone next to another object: reddish, not yellow.
    let hl = centre(
        "#cube(10, center=true); translate([-20,0,0]) cube(1, center=true); \
         translate([20,0,0]) cube(1, center=true);",
    )
    .map(i32::from);
    assert!(hl[0] > hl[1] + 40 && hl[0] > hl[2] + 40, "red: {hl:?}");
    assert_ne!(hl, yellow.map(i32::from));
    // Translucent blue in front of the yellow cube: a mix of both.
    let mix = centre(
        "cube(10, center=true); translate([0,0,0]) color([0,0,1,0.5]) \
         translate([0,-20,0]) cube([30,1,30], center=true);",
    );
    // Two translucent faces (0.75 coverage) over the yellow face: a quarter of its red.
    assert!(mix[2] > 60 && mix[0] > 20, "blue over yellow: {mix:?}");
}

/// The command line: flags, the statistics file, RGBA with `--transparent`, usage errors
/// without an output file, a model error leaves no file either.
#[test]
fn png_command_line() {
    let scad = tmp("cli.scad");
    std::fs::write(&scad, "sphere(5); translate([8,0,0]) cube(4);\n").unwrap();
    let png = tmp("cli.png");
    let stats = tmp("cli.json");
    let _ = std::fs::remove_file(&png);
    let (code, err) = run(
        &[
            scad.to_str().unwrap(),
            "-o",
            png.to_str().unwrap(),
            "--imgsize=40,30",
            "--aa",
            "ss:2",
            "--projection=o",
            "--colorscheme",
            "Sunset",
            "--transparent",
            "--threads",
            "2",
            "--stats",
            stats.to_str().unwrap(),
            "--camera=0,0,0,55,0,25,60",
        ],
        Path::new("."),
    );
    assert_eq!(code, 0, "{err}");
    let img = image::open(&png).unwrap();
    assert_eq!(img.color(), image::ColorType::Rgba8);
    assert_eq!((img.width(), img.height()), (40, 30));
    assert_eq!(decode(&png).get_pixel(0, 0).0[3], 0, "transparent corner");
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&stats).unwrap()).unwrap();
    assert_eq!(json["width"], 40);
    assert_eq!(json["height"], 30);
    assert_eq!(json["primary_rays"], 40 * 30 * 4);
    assert_eq!(json["rays_per_pixel"], 4.0);
    assert_eq!(json["primitives"], 2);
    assert!(json["shadow_rays"].as_u64().unwrap() > 0);
    for stage in ["parse", "eval", "prepare", "render"] {
        assert!(json["seconds"][stage].as_f64().unwrap() >= 0.0, "{stage}");
        assert!(json[stage].as_f64().unwrap() >= 0.0, "{stage}");
    }
    // Usage errors: exit 2, nothing written.
    let bad = tmp("bad.png");
    let _ = std::fs::remove_file(&bad);
    for args in [
        vec!["--aa", "ss:0"],
        vec!["--aa", "beam:3"],
        vec!["--aa", "beam:32"],
        vec!["--debug-subdivision", "x.png", "--aa", "none"],
        vec!["--beam-occlusion", "sometimes"],
        vec!["--beam-samples", "5"],
        vec!["--beam-refine", "-1"],
        vec!["--beam-refine", "300"],
        vec!["--beam-contrast", "NaN"],
        vec!["--beam-contrast", "x"],
        vec!["--look", "pretty"],
        vec!["--facets", "round"],
        vec!["--colorscheme", "Nope"],
        vec!["--shadows", "maybe"],
        vec!["--imgsize=0,10"],
        vec!["--imgsize=100000,10"],
        vec!["--camera=1,2,3"],
        vec!["--projection=x"],
        vec!["--threads", "100000"],
    ] {
        let mut a = vec![scad.to_str().unwrap(), "-o", bad.to_str().unwrap()];
        a.extend(args.iter());
        let (code, err) = run(&a, Path::new("."));
        assert_eq!(code, 2, "{args:?}: {err}");
        assert!(!bad.exists(), "{args:?} wrote a file");
    }
    // A syntax error: exit 1, a located diagnostic, no file.
    let broken = tmp("broken.scad");
    std::fs::write(&broken, "cube(1;\n").unwrap();
    let (code, err) = run(
        &[broken.to_str().unwrap(), "-o", bad.to_str().unwrap()],
        Path::new("."),
    );
    assert_eq!(code, 1);
    assert!(err.contains("broken.scad:1:"), "{err}");
    assert!(!bad.exists());
}

/// Colour schemes change the background and the faces.
#[test]
fn colour_schemes_apply() {
    let spec = CameraSpec {
        width: 21,
        height: 21,
        ..CameraSpec::default()
    };
    for scheme in ColorScheme::ALL {
        let img = image_of(
            "cube(10, center=true);",
            &spec,
            &RenderSettings {
                scheme,
                ..openscad_settings()
            },
            Facets::Exact,
        );
        let bg = scadbeam::render::shade::to_rgba8(scheme.background);
        assert_eq!(img.get(0, 0), bg, "{}", scheme.name);
        assert_ne!(img.get(10, 10), bg, "{}", scheme.name);
    }
}

/// Per-tile culling is conservative: for rays through a tile, tracing with the tile's node mask
/// finds exactly what tracing the whole tree finds, in both projections, on a CSG scene whose
/// parts fall in different tiles.
#[test]
fn tile_culling_never_changes_a_hit() {
    use scadbeam::render::scene::NodeMask;
    let src = "difference() { cube([40,40,4], center=true); \
               for (i=[0:3]) rotate([0,0,90*i+45]) translate([14,0,-5]) cylinder(r=2,h=10); } \
               for (i=[0:5]) translate([-25+10*i, 28, 0]) intersection() { sphere(5); cube(8, center=true); } \
               translate([0,0,8]) union() { sphere(3); translate([0,0,4]) cube(2); }";
    let s = scene(src);
    let p = Prepared::new(&s, Facets::Auto);
    for projection in [Projection::Perspective, Projection::Orthogonal] {
        let spec = CameraSpec {
            width: 96,
            height: 64,
            projection,
            ..CameraSpec::default()
        };
        let cam = Camera::resolve(&spec, Some(csg::preview_bounds(&s)));
        let (t0, t1) = cam.clip();
        let mut mask = NodeMask::default();
        let mut hits = 0;
        for (x0, y0) in [(0, 0), (16, 16), (32, 8), (48, 32), (80, 48), (40, 24)] {
            let (x1, y1) = (x0 + 16, y0 + 16);
            let f = cam.frustum(
                x0 as f64 - 1.0,
                y0 as f64 - 1.0,
                x1 as f64 + 1.0,
                y1 as f64 + 1.0,
            );
            p.cull(&f, &mut mask);
            for j in 0..16 {
                for i in 0..16 {
                    let r = cam.ray(x0 as f64 + i as f64 + 0.5, y0 as f64 + j as f64 + 0.5);
                    let a = p.trace(&r, t0, t1);
                    let b = p.trace_masked(&r, t0, t1, &mask);
                    assert_eq!(a, b, "{projection:?} tile ({x0},{y0}) pixel ({i},{j})");
                    hits += a.is_some() as usize;
                }
            }
        }
        assert!(hits > 300, "the tiles see the model ({hits} hits)");
        // The check can fail: the mask of a corner tile, used for rays through the centre
        // tile, hides the model there.
        let f = cam.frustum(-1.0, -1.0, 17.0, 17.0);
        p.cull(&f, &mut mask);
        let wrong = (0..16 * 16)
            .filter(|k| {
                let r = cam.ray(40.5 + (k % 16) as f64, 24.5 + (k / 16) as f64);
                p.trace(&r, t0, t1) != p.trace_masked(&r, t0, t1, &mask)
            })
            .count();
        assert!(wrong > 100, "a wrong mask is noticed ({wrong} rays)");
    }
}

/// The deepest trees a model can build (a recursive module thousands of calls deep, each level a
/// boolean) prepare and render without overflowing the stack, on a small test thread.
#[test]
fn deep_trees_render() {
    let src = "module m(n) { if (n > 0) difference() { union() { m(n - 1); \
               translate([n * 0.001, 0, 0]) cube(1); } translate([0, 0, 5]) cube(0.5); } \
               else sphere(1); } m(4000);";
    let s = scene(src);
    let handle = std::thread::Builder::new()
        .stack_size(2 * 1024 * 1024)
        .spawn(move || {
            let p = Prepared::new(&s, Facets::Auto);
            let spec = CameraSpec {
                width: 24,
                height: 24,
                ..CameraSpec::default()
            };
            let cam = Camera::resolve(&spec, Some(csg::preview_bounds(&s)));
            let (img, stats) = render(&p, &cam, &plain());
            assert_eq!(stats.primary_rays, 24 * 24);
            // The beam tracer on the same small stack: its region tree is shallow, and its
            // walks over the CSG tree guard their depth as tracing does.
            let (beam, _) = render(&p, &cam, &RenderSettings::default());
            assert_eq!(beam.pixels.len(), img.pixels.len());
            img.pixels
                .iter()
                .filter(|p| p[..3] != [0xff, 0xff, 0xe5])
                .count()
        })
        .unwrap();
    let drawn = handle.join().expect("no stack overflow");
    assert!(drawn > 20, "the model is drawn ({drawn} pixels)");
}
