//! OpenSCAD 2021.01's PNG camera against closed forms: viewall distances OpenSCAD was seen to
//! produce, the vector → gimbal conversion, `project` as the inverse of `ray`, and the
//! silhouette of a traced sphere in both projections.

mod common;

use common::{Rng, scene};
use glam::DVec3;
use scadbeam::csg::{self, Aabb};
use scadbeam::render::camera::{
    Camera, CameraSpec, CameraView, Projection, VP_OVERRIDE_WARNING, ViewportVars, parse_camera,
    parse_imgsize, parse_projection,
};
use scadbeam::render::{Facets, Prepared};

/// The preview bbox of a scene: the model's box and the background objects' boxes.
fn bbox(s: &csg::Scene) -> Option<Aabb> {
    let b = s
        .root
        .iter()
        .chain(&s.background)
        .fold(Aabb::EMPTY, |b, c| b.union(c.bounds()));
    (!b.is_empty()).then_some(b)
}

fn default_camera(src: &str) -> Camera {
    Camera::resolve(&CameraSpec::default(), bbox(&scene(src)))
}

fn gimbal(t: [f64; 3], r: [f64; 3], d: f64) -> CameraSpec {
    CameraSpec {
        view: CameraView::Gimbal {
            translate: DVec3::from_array(t),
            rotate: DVec3::from_array(r),
            distance: d,
        },
        ..CameraSpec::default()
    }
}

fn assert_vec(a: DVec3, b: DVec3, tol: f64) {
    assert!((a - b).length() <= tol, "{a} != {b}");
}

/// §4.2, verified byte-identical: the default PNG of `cube(10, center=true)` equals
/// `--camera=0,0,0,55,0,25,44.3910`.
#[test]
fn default_camera_of_centred_cube() {
    let c = default_camera("cube(10, center=true);");
    let want = 300f64.sqrt() / 2.0 / 11.25f64.to_radians().sin();
    assert!((c.distance() - want).abs() < 1e-12, "{}", c.distance());
    assert!((c.distance() - 44.3910).abs() < 5e-5);
    assert_vec(c.vpt(), DVec3::ZERO, 0.0);
    assert_vec(c.vpr(), DVec3::new(55.0, 0.0, 25.0), 1e-12);
    assert_eq!(c.object_rot(), DVec3::new(35.0, 0.0, 335.0));
    assert!(c.viewall() && c.autocenter());
    assert_eq!(c.warning(), None);
    assert_eq!((c.width(), c.height(), c.fov()), (512, 512, 22.5));
    assert_eq!(c.projection(), Projection::Perspective);
    // The same rays as the explicit camera OpenSCAD's image matched.
    let e = Camera::resolve(&gimbal([0.0; 3], [55.0, 0.0, 25.0], want), None);
    for (px, py) in [(0.5, 0.5), (256.0, 256.0), (511.5, 100.25)] {
        let (a, b) = (c.ray(px, py), e.ray(px, py));
        assert_vec(a.origin, b.origin, 1e-12);
        assert_vec(a.dir, b.dir, 1e-12);
    }
}

/// §4.2: translating the cube moves `$vpt`, not the distance.
#[test]
fn autocenter_follows_the_model() {
    let c = default_camera("translate([20,0,0]) cube(10, center=true);");
    assert_vec(c.vpt(), DVec3::new(20.0, 0.0, 0.0), 1e-12);
    let want = 300f64.sqrt() / 2.0 / 11.25f64.to_radians().sin();
    assert!((c.distance() - want).abs() < 1e-12, "{}", c.distance());
    // The view axis goes through the box centre: the image centre sees it.
    let (px, py) = c.project(DVec3::new(20.0, 0.0, 0.0));
    assert!((px - 256.0).abs() < 1e-9 && (py - 256.0).abs() < 1e-9);
}

/// §5, verified byte-identical: `%` objects enlarge the auto camera's box
/// (`--camera=13,0,0,55,0,25,99.12885`).
#[test]
fn background_objects_enlarge_the_frame() {
    let c = default_camera("cube(10, center=true); %translate([30,0,0]) cube(1);");
    assert_vec(c.vpt(), DVec3::new(13.0, 0.0, 0.0), 1e-12);
    assert!((c.distance() - 99.12885).abs() < 5e-6, "{}", c.distance());
}

/// §5, verified byte-identical: subtracted leaves do not count.
#[test]
fn subtracted_objects_do_not_enlarge_the_frame() {
    let a = default_camera("difference(){cube(10,center=true); translate([30,0,0]) cube(1);}");
    let b = default_camera("cube(10, center=true);");
    assert_eq!(a, b);
}

#[test]
fn empty_model_gives_the_default_distance() {
    for bb in [None, Some(Aabb::EMPTY)] {
        let c = Camera::resolve(&CameraSpec::default(), bb);
        assert_eq!((c.vpt(), c.distance()), (DVec3::ZERO, 140.0));
    }
    let c = default_camera("");
    assert_eq!((c.vpt(), c.distance()), (DVec3::ZERO, 140.0));
    // viewall on an explicit camera also resets vpt for an empty model (Camera::viewAll).
    let mut s = gimbal([1.0, 2.0, 3.0], [10.0, 20.0, 30.0], 7.0);
    s.viewall = true;
    let c = Camera::resolve(&s, None);
    assert_eq!((c.vpt(), c.distance()), (DVec3::ZERO, 140.0));
}

#[test]
fn viewall_and_autocenter_on_an_explicit_camera() {
    let b = Some(Aabb {
        min: DVec3::new(0.0, 0.0, 0.0),
        max: DVec3::new(2.0, 4.0, 4.0),
    });
    let sin = 11.25f64.to_radians().sin();
    // Locked camera: used as given.
    let s = gimbal([1.0, 1.0, 1.0], [0.0, 0.0, 0.0], 7.0);
    let c = Camera::resolve(&s, b);
    assert_eq!((c.vpt(), c.distance()), (DVec3::ONE, 7.0));
    // --viewall keeps vpt and fits the distance: (|centre − vpt| + half diagonal) / sin.
    let c = Camera::resolve(&CameraSpec { viewall: true, ..s }, b);
    assert_eq!(c.vpt(), DVec3::ONE);
    let want = ((DVec3::new(1.0, 2.0, 2.0) - DVec3::ONE).length() + 3.0) / sin;
    assert!((c.distance() - want).abs() < 1e-12);
    // --autocenter alone does nothing in 2021.01 (viewAll is only called for viewall).
    let c = Camera::resolve(
        &CameraSpec {
            autocenter: true,
            ..s
        },
        b,
    );
    assert_eq!((c.vpt(), c.distance()), (DVec3::ONE, 7.0));
    // Both: centred, distance = half diagonal / sin.
    let c = Camera::resolve(
        &CameraSpec {
            autocenter: true,
            viewall: true,
            ..s
        },
        b,
    );
    assert_eq!(c.vpt(), DVec3::new(1.0, 2.0, 2.0));
    assert!((c.distance() - 3.0 / sin).abs() < 1e-12);
}

/// §4.1: the file's `$vp*` replace the default camera and switch viewall/autocenter off, but
/// not an explicit `--camera`.
#[test]
fn file_viewport_variables() {
    let b = bbox(&scene("cube(10, center=true);"));
    let vars = ViewportVars {
        vpd: Some(100.0),
        vpr: Some(DVec3::new(10.0, 20.0, 30.0)),
        ..ViewportVars::default()
    };
    let c = Camera::resolve(
        &CameraSpec {
            vars,
            ..CameraSpec::default()
        },
        b,
    );
    assert_eq!(c.distance(), 100.0);
    assert_vec(c.vpr(), DVec3::new(10.0, 20.0, 30.0), 1e-12);
    assert_eq!(c.vpt(), DVec3::ZERO);
    assert!(!c.viewall() && !c.autocenter());
    assert_eq!(c.warning(), Some(VP_OVERRIDE_WARNING));
    // $vpf alone changes the fov and disables the automatic camera too.
    let c = Camera::resolve(
        &CameraSpec {
            vars: ViewportVars {
                vpf: Some(40.0),
                ..ViewportVars::default()
            },
            ..CameraSpec::default()
        },
        b,
    );
    assert_eq!((c.fov(), c.distance()), (40.0, 140.0));
    // A locked camera ignores them.
    let s = CameraSpec {
        vars,
        ..gimbal([1.0, 2.0, 3.0], [55.0, 0.0, 25.0], 50.0)
    };
    let c = Camera::resolve(&s, b);
    assert_eq!(c.distance(), 50.0);
    assert_vec(c.vpr(), DVec3::new(55.0, 0.0, 25.0), 1e-12);
    assert_eq!(c.warning(), None);
}

/// §4.1: a 6-number camera is converted to the gimbal form; both give the same rays, and the
/// eye sits where it was given, looking at the centre.
#[test]
fn vector_camera_equals_its_gimbal_form() {
    let mut rng = Rng(7);
    let mut cases: Vec<(DVec3, DVec3)> = (0..200)
        .map(|_| (rng.vec(-100.0, 100.0), rng.vec(-10.0, 10.0)))
        .collect();
    // Straight down and straight up (dir.x = dir.y = 0).
    cases.push((DVec3::new(1.0, 2.0, 50.0), DVec3::new(1.0, 2.0, 3.0)));
    cases.push((DVec3::new(1.0, 2.0, -50.0), DVec3::new(1.0, 2.0, 3.0)));
    for (eye, center) in cases {
        for projection in [Projection::Perspective, Projection::Orthogonal] {
            let view = CameraView::Vector { eye, center };
            let (t, r, d) = view.to_gimbal().unwrap();
            let spec = CameraSpec {
                view,
                projection,
                width: 640,
                height: 480,
                ..CameraSpec::default()
            };
            let v = Camera::resolve(&spec, None);
            let g = Camera::resolve(
                &CameraSpec {
                    view: CameraView::Gimbal {
                        translate: t,
                        rotate: r,
                        distance: d,
                    },
                    ..spec
                },
                None,
            );
            let scale = eye.length() + center.length();
            assert_vec(v.eye(), eye, 1e-12 * scale);
            assert_vec(g.eye(), eye, 1e-12 * scale);
            assert_vec(v.forward(), (center - eye).normalize(), 1e-12);
            assert_vec(v.vpt(), center, 0.0);
            for (px, py) in [(0.0, 0.0), (320.0, 240.0), (639.5, 17.25), (3.0, 479.0)] {
                let (a, b) = (v.ray(px, py), g.ray(px, py));
                assert_vec(a.origin, b.origin, 1e-12 * scale);
                assert_vec(a.dir, b.dir, 1e-12);
            }
        }
    }
}

#[test]
fn pixel_orientation() {
    // vpr = (90,0,0): no model rotation; the eye at −y·d looks along +y, z up, x right.
    let c = Camera::resolve(&gimbal([0.0; 3], [90.0, 0.0, 0.0], 10.0), None);
    assert_vec(c.eye(), DVec3::new(0.0, -10.0, 0.0), 1e-12);
    let (x0, y0) = c.project(DVec3::ZERO);
    assert!((x0 - 256.0).abs() < 1e-9 && (y0 - 256.0).abs() < 1e-9);
    let (xr, _) = c.project(DVec3::X);
    let (_, yu) = c.project(DVec3::Z);
    assert!(xr > x0 && yu < y0);
    // Top-left corner ray: left and up of the axis by half the fov vertically.
    let r = c.ray(256.0, 0.0);
    let up = r.dir.normalize();
    assert!((up.z.atan2(up.y).to_degrees() - 11.25).abs() < 1e-12);
    assert_eq!(c.clip(), (1.0, 1000.0));
    // Orthogonal: parallel rays along the view, from the eye plane; half height d·tan(fov/2).
    let o = Camera::resolve(
        &CameraSpec {
            projection: Projection::Orthogonal,
            ..gimbal([0.0; 3], [90.0, 0.0, 0.0], 10.0)
        },
        None,
    );
    let r = o.ray(256.0, 0.0);
    assert_vec(r.dir, DVec3::Y, 1e-15);
    let h = 10.0 * 11.25f64.to_radians().tan();
    assert_vec(r.origin, DVec3::new(0.0, -10.0, h), 1e-12);
    assert_eq!(o.clip(), (-1000.0, 1000.0));
}

/// `project` inverts `ray` for random pixels and ray parameters, both projections.
#[test]
fn project_inverts_ray() {
    let mut rng = Rng(11);
    for i in 0..300 {
        let projection = if i % 2 == 0 {
            Projection::Perspective
        } else {
            Projection::Orthogonal
        };
        let spec = CameraSpec {
            projection,
            fov: rng.range(5.0, 90.0),
            width: 1 + (rng.next() * 2000.0) as u32,
            height: 1 + (rng.next() * 2000.0) as u32,
            ..gimbal(
                rng.vec(-50.0, 50.0).to_array(),
                rng.vec(-360.0, 360.0).to_array(),
                rng.range(1.0, 500.0),
            )
        };
        let c = Camera::resolve(&spec, None);
        for _ in 0..20 {
            let px = rng.range(0.0, c.width() as f64);
            let py = rng.range(0.0, c.height() as f64);
            let (t0, t1) = c.clip();
            let t = rng.range(t0.max(0.01), t1);
            let (qx, qy) = c.project(c.ray(px, py).at(t));
            assert!(
                (qx - px).abs() < 1e-9 && (qy - py).abs() < 1e-9,
                "({px}, {py}) → ({qx}, {qy}) at t {t}"
            );
        }
    }
}

/// The silhouette radius in pixels of a traced sphere of radius r seen from distance D on the
/// view axis: `(h/2)·tan(asin(r/D))/tan(fov/2)` in perspective, `(h/2)·r/(D·tan(fov/2))`
/// orthographic, found by bisection between a hit and a miss, in several image directions.
#[test]
fn sphere_silhouette_radius() {
    let centre = DVec3::new(3.0, -2.0, 5.0);
    for (r, dist, fov, vpr) in [
        (4.0, 40.0, 22.5, [55.0, 0.0, 25.0]),
        (10.0, 30.0, 22.5, [0.0, 0.0, 0.0]),
        (1.0, 100.0, 60.0, [123.0, 45.0, -70.0]),
    ] {
        let src = format!(
            "translate([{}, {}, {}]) sphere({r});",
            centre.x, centre.y, centre.z
        );
        let p = Prepared::new(&scene(&src), Facets::Smooth);
        for projection in [Projection::Perspective, Projection::Orthogonal] {
            let spec = CameraSpec {
                projection,
                fov,
                width: 640,
                height: 480,
                ..gimbal(centre.to_array(), vpr, dist)
            };
            let c = Camera::resolve(&spec, None);
            let half = c.height() as f64 / 2.0;
            let tan = (fov / 2.0f64).to_radians().tan();
            let want = match projection {
                Projection::Perspective => half * (r / dist).asin().tan() / tan,
                Projection::Orthogonal => half * r / (dist * tan),
            };
            let (t0, t1) = c.clip();
            let hits = |s: f64, a: f64| {
                let ray = c.ray(320.0 + s * a.cos(), 240.0 + s * a.sin());
                p.trace(&ray, t0, t1).is_some()
            };
            for k in 0..8 {
                let a = k as f64 * 0.785 + 0.1;
                let (mut lo, mut hi) = (0.0, 2.0 * want + 10.0);
                assert!(hits(lo, a) && !hits(hi, a));
                for _ in 0..60 {
                    let mid = 0.5 * (lo + hi);
                    if hits(mid, a) {
                        lo = mid;
                    } else {
                        hi = mid;
                    }
                }
                assert!(
                    (lo - want).abs() < 0.01,
                    "{projection:?} r {r} D {dist}: {lo} px, want {want}"
                );
            }
        }
    }
}

#[test]
fn eye_normals() {
    let c = default_camera("cube(10, center=true);");
    let mut rng = Rng(3);
    for _ in 0..100 {
        let n = rng.vec(-1.0, 1.0);
        let e = c.eye_normal(n);
        assert!((e.length() - 1.0).abs() < 1e-12 || n.length() == 0.0);
        // A rotation: the angle to the view direction is kept.
        if n.length() > 1e-3 {
            let cos_world = n.normalize().dot(-c.forward());
            assert!((e.z - cos_world).abs() < 1e-12);
        }
    }
    assert_eq!(c.eye_normal(DVec3::ZERO), DVec3::ZERO);
}

#[test]
fn parsing() {
    let s = parse_camera("1,2,3,4,5,6,7").unwrap();
    assert_eq!(s, gimbal([1.0, 2.0, 3.0], [4.0, 5.0, 6.0], 7.0));
    assert!(!s.viewall && !s.autocenter);
    let s = parse_camera("10, 20, 30, 0,0,-1.5e0").unwrap();
    assert_eq!(
        s.view,
        CameraView::Vector {
            eye: DVec3::new(10.0, 20.0, 30.0),
            center: DVec3::new(0.0, 0.0, -1.5),
        }
    );
    for bad in [
        "",
        "1,2,3,4,5",
        "1,2,3,4,5,6,7,8",
        "1,2,3,4,5,x",
        "1,2,3,,5,6",
        "a",
    ] {
        let e = parse_camera(bad).unwrap_err();
        assert!(e.starts_with("Camera setup requires"), "{bad}: {e}");
    }
    // NaN is a number to the parser; the camera it makes traces nothing.
    let s = parse_camera("nan,0,0,0,0,0,inf").unwrap();
    let c = Camera::resolve(&s, None);
    assert!(!c.ray(1.0, 1.0).is_valid());

    assert_eq!(parse_imgsize("800,600"), Ok((800, 600)));
    assert_eq!(parse_imgsize(" 1 , 2 "), Ok((1, 2)));
    for bad in ["", "800", "800,600,1", "800,x", "-1,5", "0,5", "1.5,2"] {
        assert!(parse_imgsize(bad).is_err(), "{bad}");
    }

    for (s, p) in [
        ("o", Projection::Orthogonal),
        ("ortho", Projection::Orthogonal),
        ("orthogonal", Projection::Orthogonal),
        ("p", Projection::Perspective),
        ("perspective", Projection::Perspective),
    ] {
        assert_eq!(parse_projection(s), Ok(p));
    }
    for bad in ["", "O", "persp", "orthographic"] {
        assert!(parse_projection(bad).is_err(), "{bad}");
    }
}

#[test]
fn degenerate_cameras_trace_nothing_and_do_not_panic() {
    let p = Prepared::new(&scene("sphere(5);"), Facets::Smooth);
    let specs = [
        CameraSpec {
            width: 0,
            height: 0,
            ..CameraSpec::default()
        },
        CameraSpec {
            width: 0,
            height: 10,
            ..CameraSpec::default()
        },
        gimbal([f64::NAN; 3], [0.0; 3], 10.0),
        gimbal([0.0; 3], [f64::NAN; 3], 10.0),
        gimbal([0.0; 3], [0.0; 3], 0.0),
        gimbal([0.0; 3], [0.0; 3], f64::INFINITY),
        CameraSpec {
            fov: f64::NAN,
            ..CameraSpec::default()
        },
        CameraSpec {
            view: CameraView::Vector {
                eye: DVec3::ONE,
                center: DVec3::ONE,
            },
            ..CameraSpec::default()
        },
        CameraSpec {
            vars: ViewportVars {
                vpt: Some(DVec3::NAN),
                vpd: Some(f64::NAN),
                ..ViewportVars::default()
            },
            ..CameraSpec::default()
        },
    ];
    for spec in specs {
        for projection in [Projection::Perspective, Projection::Orthogonal] {
            let c = Camera::resolve(
                &CameraSpec { projection, ..spec },
                p.root().map(|n| p.bounds(n)),
            );
            let (t0, t1) = c.clip();
            let ray = c.ray(0.5, 0.5);
            let _ = p.trace(&ray, t0, t1);
            let _ = c.project(DVec3::ONE);
            let _ = c.eye_normal(DVec3::X);
            let _ = c.eye();
        }
    }
}
