//! The exact extruded shapes (prisms, pyramid frusta, solids of revolution) against closed
//! forms: hit parameters and normals, holes, partial sweeps, agreement with OpenSCAD's meshes
//! where they must agree, and degenerate input.

mod common;

use common::Rng;
use glam::{DAffine3, DQuat, DVec2, DVec3};
use scadbeam::csg::{Extrusion, Revolution};
use scadbeam::geom2d::Region;
use scadbeam::render::Facets;
use scadbeam::render::extruded::{extrusion_shape, revolution_shape, smooth_mesh};
use scadbeam::render::intersect::{LeafShape, Shape, prepare_mesh};
use scadbeam::render::ray::Ray;
use scadbeam::render::span::{Spans, difference2, union2};

fn region(outlines: &[&[(f64, f64)]]) -> Region {
    Region {
        outlines: outlines
            .iter()
            .map(|o| o.iter().map(|&(x, y)| DVec2::new(x, y)).collect())
            .collect(),
    }
}

fn prism(r: Region, scale: f64) -> Extrusion {
    Extrusion::new(r, DVec2::splat(scale), 0.0, 1)
}

fn leaf(shape: Shape, tf: DAffine3) -> LeafShape {
    LeafShape::new(&tf, shape, 0)
}

fn exact_prism(e: &Extrusion, tf: DAffine3) -> LeafShape {
    let s = extrusion_shape(e, Facets::Smooth);
    assert!(matches!(s, Shape::Prism(_)), "a prism is drawn exactly");
    leaf(s, tf)
}

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * (1.0 + a.abs().max(b.abs()))
}

/// The two span lists agree: same count, ends within `tol` (relative), normals within `ntol`.
fn same_spans(a: &Spans, b: &Spans, tol: f64, ntol: f64, what: &str) {
    assert_eq!(a.len(), b.len(), "{what}: {a:?} vs {b:?}");
    for (x, y) in a.iter().zip(b) {
        for (h, k) in [(x.enter, y.enter), (x.exit, y.exit)] {
            assert!(close(h.t, k.t, tol), "{what}: t {} vs {}", h.t, k.t);
            assert!(
                (h.normal - k.normal).length() <= ntol,
                "{what}: normal {} vs {} at t {}",
                h.normal,
                k.normal,
                h.t
            );
        }
    }
}

fn random_ray(rng: &mut Rng, centre: DVec3, spread: f64) -> Ray {
    let target = centre + rng.vec(-spread, spread);
    let from = target - rng.unit() * rng.range(3.0, 30.0);
    Ray::new(from, target - from)
}

const SQUARE: &[(f64, f64)] = &[(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)];

#[test]
fn square_prism_is_the_unit_cube() {
    let tf = DAffine3::from_scale_rotation_translation(
        DVec3::new(2.0, 0.5, 3.0),
        DQuat::from_euler(glam::EulerRot::XYZ, 0.3, -0.7, 1.1),
        DVec3::new(1.0, -2.0, 0.5),
    );
    let p = exact_prism(&prism(region(&[SQUARE]), 1.0), tf);
    let c = leaf(Shape::Cube, tf);
    let mut rng = Rng(7);
    let mut hits = 0;
    for _ in 0..4000 {
        let r = random_ray(&mut rng, tf.transform_point3(DVec3::splat(0.5)), 3.0);
        let (a, b) = (p.spans(&r), c.spans(&r));
        hits += b.len();
        same_spans(&a, &b, 1e-9, 1e-9, "prism vs cube");
    }
    assert!(hits > 300, "the rays hit often ({hits})");
}

#[test]
fn l_shape_is_two_boxes() {
    let l = region(&[&[
        (0.0, 0.0),
        (2.0, 0.0),
        (2.0, 1.0),
        (1.0, 1.0),
        (1.0, 2.0),
        (0.0, 2.0),
    ]]);
    let p = exact_prism(&prism(l, 1.0), DAffine3::IDENTITY);
    let box_a = leaf(Shape::Cube, DAffine3::from_scale(DVec3::new(2.0, 1.0, 1.0)));
    let box_b = leaf(Shape::Cube, DAffine3::from_scale(DVec3::new(1.0, 2.0, 1.0)));
    let mut rng = Rng(11);
    for _ in 0..4000 {
        let r = random_ray(&mut rng, DVec3::new(1.0, 1.0, 0.5), 1.5);
        let want = union2(&box_a.spans(&r), &box_b.spans(&r));
        same_spans(&p.spans(&r), &want, 1e-9, 1e-9, "L vs boxes");
    }
}

#[test]
fn square_with_a_hole() {
    let outer: &[(f64, f64)] = &[(-2.0, -2.0), (2.0, -2.0), (2.0, 2.0), (-2.0, 2.0)];
    let hole: &[(f64, f64)] = &[(-1.0, -1.0), (-1.0, 1.0), (1.0, 1.0), (1.0, -1.0)];
    let p = exact_prism(&prism(region(&[outer, hole]), 1.0), DAffine3::IDENTITY);
    // Down through the hole: nothing; down through the wall: the slab.
    for (x, y) in [(0.0, 0.0), (0.9, -0.5), (-0.99, 0.99)] {
        let r = Ray::new(DVec3::new(x, y, 5.0), DVec3::new(0.001, -0.001, -1.0));
        assert!(p.spans(&r).is_empty(), "through the hole at ({x}, {y})");
    }
    let r = Ray::new(DVec3::new(1.5, 0.3, 5.0), -DVec3::Z);
    let s = p.spans(&r);
    assert_eq!(s.len(), 1);
    assert!(close(s[0].enter.t, 4.0, 1e-12) && close(s[0].exit.t, 5.0, 1e-12));
    assert_eq!((s[0].enter.normal, s[0].exit.normal), (DVec3::Z, -DVec3::Z));
    // Across: into the outer wall, out into the hole, in again, out.
    let r = Ray::new(DVec3::new(-5.0, 0.25, 0.5), DVec3::X * 2.0);
    let s = p.spans(&r);
    let want = [(1.5, 2.0), (3.0, 3.5)];
    assert_eq!(s.len(), 2);
    for (sp, (a, b)) in s.iter().zip(want) {
        assert!(
            close(sp.enter.t, a, 1e-12) && close(sp.exit.t, b, 1e-12),
            "{sp:?}"
        );
        assert_eq!(sp.enter.normal, -DVec3::X);
        assert_eq!(sp.exit.normal, DVec3::X);
    }
    // Against the mesh of the same solid.
    let e = prism(region(&[outer, hole]), 1.0);
    let m = leaf(prepare_mesh(&e.faceted).shape, DAffine3::IDENTITY);
    let mut rng = Rng(5);
    for _ in 0..3000 {
        let r = random_ray(&mut rng, DVec3::new(0.0, 0.0, 0.5), 2.5);
        same_spans(
            &p.spans(&r),
            &m.spans(&r),
            1e-9,
            1e-9,
            "holed prism vs mesh",
        );
    }
}

#[test]
fn scaled_prism_is_a_pyramid_frustum() {
    let sq: &[(f64, f64)] = &[(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)];
    for s in [0.5, 0.0, 2.0] {
        let e = prism(region(&[sq]), s);
        let p = exact_prism(&e, DAffine3::IDENTITY);
        // Along +x at height z through y = 0: in at x = −k(z), out at x = k(z).
        for z in [0.1, 0.5, 0.9] {
            let k = 1.0 - (1.0 - s) * z;
            let r = Ray::new(DVec3::new(-5.0, 0.0, z), DVec3::X);
            let sp = p.spans(&r);
            assert_eq!(sp.len(), 1, "scale {s} z {z}");
            assert!(close(sp[0].enter.t, 5.0 - k, 1e-12), "{}", sp[0].enter.t);
            assert!(close(sp[0].exit.t, 5.0 + k, 1e-12), "{}", sp[0].exit.t);
            let n = DVec3::new(-1.0, 0.0, 1.0 - s).normalize();
            assert!((sp[0].enter.normal - n).length() < 1e-12);
            let n = DVec3::new(1.0, 0.0, 1.0 - s).normalize();
            assert!((sp[0].exit.normal - n).length() < 1e-12);
        }
        // Up the axis: the bottom cap to the top (the apex for a pyramid).
        let r = Ray::new(DVec3::new(0.0, 0.0, -2.0), DVec3::Z);
        let sp = p.spans(&r);
        assert_eq!(sp.len(), 1);
        assert!(close(sp[0].enter.t, 2.0, 1e-12) && close(sp[0].exit.t, 3.0, 1e-12));
        assert_eq!(sp[0].enter.normal, -DVec3::Z);
        // The same solid as OpenSCAD's mesh (a pyramid's is open at its apex).
        if s == 0.0 {
            continue;
        }
        let m = leaf(prepare_mesh(&e.faceted).shape, DAffine3::IDENTITY);
        let mut rng = Rng(3);
        for _ in 0..3000 {
            let r = random_ray(&mut rng, DVec3::new(0.0, 0.0, 0.5), 1.2);
            same_spans(&p.spans(&r), &m.spans(&r), 1e-9, 1e-9, "frustum vs mesh");
        }
    }
}

/// A text-like prism (many edges, a BVH over them) agrees with its mesh on a grid of rays.
#[test]
fn many_edged_prism_agrees_with_its_mesh() {
    let mut outlines: Vec<Vec<(f64, f64)>> = Vec::new();
    for i in 0..12 {
        for j in 0..4 {
            let (cx, cy) = (f64::from(i) * 2.0, f64::from(j) * 2.0);
            let n = 40;
            let star: Vec<(f64, f64)> = (0..n)
                .map(|k| {
                    let a = std::f64::consts::TAU * f64::from(k) / f64::from(n);
                    let r = if k % 2 == 0 { 0.9 } else { 0.5 };
                    (cx + r * a.cos(), cy + r * a.sin())
                })
                .collect();
            let hole: Vec<(f64, f64)> = (0..16)
                .rev()
                .map(|k| {
                    let a = std::f64::consts::TAU * f64::from(k) / 16.0;
                    (cx + 0.2 * a.cos(), cy + 0.2 * a.sin())
                })
                .collect();
            outlines.push(star);
            outlines.push(hole);
        }
    }
    let refs: Vec<&[(f64, f64)]> = outlines.iter().map(|o| o.as_slice()).collect();
    let e = prism(region(&refs), 1.0);
    let tf = DAffine3::from_rotation_x(0.4) * DAffine3::from_scale(DVec3::new(1.0, 1.0, 0.5));
    let p = exact_prism(&e, tf);
    let m = leaf(prepare_mesh(&e.faceted).shape, tf);
    let (mut hits, mut n) = (0, 0);
    for i in 0..120 {
        for j in 0..60 {
            let o = DVec3::new(
                -1.0 + f64::from(i) * 0.2 + 0.013,
                -1.0 + f64::from(j) * 0.15,
                10.0,
            );
            for d in [DVec3::new(0.05, 0.1, -1.0), DVec3::new(0.7, 0.0, -1.0)] {
                let r = Ray::new(tf.transform_point3(o) - d * 5.0, d);
                let (a, b) = (p.spans(&r), m.spans(&r));
                same_spans(&a, &b, 1e-9, 1e-9, "many-edged prism vs mesh");
                hits += usize::from(!a.is_empty());
                n += 1;
            }
        }
    }
    assert!(hits > n / 10 && hits < n, "{hits} of {n}");
}

fn revolution(r: Region, angle: f64) -> Revolution {
    Revolution::new(r, angle, 64)
}

fn exact_rev(r: &Revolution, tf: DAffine3) -> LeafShape {
    let s = revolution_shape(r, Facets::Smooth);
    assert!(matches!(s, Shape::Revolution(_)));
    leaf(s, tf)
}

const TUBE: &[(f64, f64)] = &[(1.0, 0.0), (2.0, 0.0), (2.0, 1.0), (1.0, 1.0)];

#[test]
fn rectangle_revolves_into_a_tube() {
    let tf = DAffine3::from_scale_rotation_translation(
        DVec3::new(1.5, 1.5, 2.0),
        DQuat::from_rotation_y(0.6),
        DVec3::new(0.5, 0.0, -1.0),
    );
    let p = exact_rev(&revolution(region(&[TUBE]), 360.0), tf);
    // Along +x through the axis at mid height: four walls.
    let local = exact_rev(&revolution(region(&[TUBE]), 360.0), DAffine3::IDENTITY);
    let r = Ray::new(DVec3::new(-5.0, 0.0, 0.5), DVec3::X);
    let s = local.spans(&r);
    assert_eq!(s.len(), 2);
    for (sp, (a, b)) in s.iter().zip([(3.0, 4.0), (6.0, 7.0)]) {
        assert!(
            close(sp.enter.t, a, 1e-12) && close(sp.exit.t, b, 1e-12),
            "{sp:?}"
        );
        assert!((sp.enter.normal + DVec3::X).length() < 1e-12);
        assert!((sp.exit.normal - DVec3::X).length() < 1e-12);
    }
    // Off the axis: the analytic chord of each cylinder, normals radial.
    let y = 1.3;
    let r = Ray::new(DVec3::new(-5.0, y, 0.25), DVec3::X);
    let s = local.spans(&r);
    let x2 = (4.0f64 - y * y).sqrt();
    assert_eq!(s.len(), 1, "only the outer cylinder at y = {y}");
    assert!(close(s[0].enter.t, 5.0 - x2, 1e-12) && close(s[0].exit.t, 5.0 + x2, 1e-12));
    assert!((s[0].enter.normal - DVec3::new(-x2, y, 0.0) / 2.0).length() < 1e-12);
    // Up the axis: through the hole; up the wall: the caps.
    assert!(
        local
            .spans(&Ray::new(DVec3::new(0.0, 0.0, -3.0), DVec3::Z))
            .is_empty()
    );
    let s = local.spans(&Ray::new(DVec3::new(1.5, 0.2, -3.0), DVec3::Z));
    assert_eq!(s.len(), 1);
    assert!(close(s[0].enter.t, 3.0, 1e-12) && close(s[0].exit.t, 4.0, 1e-12));
    assert_eq!((s[0].enter.normal, s[0].exit.normal), (-DVec3::Z, DVec3::Z));
    // Random rays against cylinder(2) minus cylinder(1).
    let outer = leaf(
        Shape::Frustum {
            r_bottom: 1.0,
            r_top: 1.0,
        },
        tf * DAffine3::from_scale(DVec3::new(2.0, 2.0, 1.0)),
    );
    let inner = leaf(
        Shape::Frustum {
            r_bottom: 1.0,
            r_top: 1.0,
        },
        tf,
    );
    let mut rng = Rng(9);
    let mut hits = 0;
    for _ in 0..4000 {
        let r = random_ray(
            &mut rng,
            tf.transform_point3(DVec3::new(0.0, 0.0, 0.5)),
            4.0,
        );
        let want = difference2(&outer.spans(&r), &inner.spans(&r));
        hits += want.len();
        same_spans(&p.spans(&r), &want, 1e-9, 1e-9, "tube vs cylinders");
    }
    assert!(hits > 1000);
}

#[test]
fn triangle_revolves_into_a_cone() {
    let tri: &[(f64, f64)] = &[(0.0, 0.0), (1.0, 0.0), (0.0, 1.0)];
    let tf = DAffine3::from_rotation_x(1.0) * DAffine3::from_scale(DVec3::new(2.0, 2.0, 3.0));
    let p = exact_rev(&revolution(region(&[tri]), 360.0), tf);
    let cone = leaf(
        Shape::Frustum {
            r_bottom: 1.0,
            r_top: 0.0,
        },
        tf,
    );
    let mut rng = Rng(13);
    let mut hits = 0;
    for i in 0..4000 {
        let mut r = random_ray(
            &mut rng,
            tf.transform_point3(DVec3::new(0.0, 0.0, 0.4)),
            2.0,
        );
        if i % 10 == 0 {
            // Along the axis, and through it.
            r = Ray::new(
                tf.transform_point3(DVec3::new(0.0, 0.0, -2.0)),
                tf.transform_vector3(DVec3::new(0.0, 0.0, 1.0)),
            );
        }
        let (a, b) = (p.spans(&r), cone.spans(&r));
        hits += b.len();
        // The apex's normal is a convention: compare it only away from the apex (and to 1e-8:
        // a glancing ray's t, so its point, is only good to about 1e-10 either way).
        assert_eq!(a.len(), b.len(), "{r:?}: {a:?} vs {b:?}");
        for (x, y) in a.iter().zip(&b) {
            for (h, k) in [(x.enter, y.enter), (x.exit, y.exit)] {
                assert!(close(h.t, k.t, 1e-9), "t {} vs {}", h.t, k.t);
                let local = tf.inverse().transform_point3(r.at(h.t));
                if local.z < 0.99 {
                    assert!(
                        (h.normal - k.normal).length() < 1e-8,
                        "{} vs {} at {local}, t {} vs {}",
                        h.normal,
                        k.normal,
                        h.t,
                        k.t
                    );
                }
            }
        }
    }
    assert!(hits > 1000);
}

#[test]
fn circle_revolves_into_a_torus() {
    let (big, small, n) = (2.0, 0.5, 4096);
    let circle: Vec<(f64, f64)> = (0..n)
        .map(|k| {
            let a = std::f64::consts::TAU * f64::from(k) / f64::from(n);
            (big + small * a.cos(), small * a.sin())
        })
        .collect();
    let p = exact_rev(&revolution(region(&[&circle]), 360.0), DAffine3::IDENTITY);
    // The polygon's chords are within small·(1 − cos(π/n)) of the circle.
    let chord = small * (1.0 - (std::f64::consts::PI / f64::from(n)).cos());
    let mut rng = Rng(17);
    let mut hits = 0;
    for _ in 0..3000 {
        let r = random_ray(&mut rng, DVec3::ZERO, 2.5);
        for sp in p.spans(&r) {
            hits += 1;
            for h in [sp.enter, sp.exit] {
                let q = r.at(h.t);
                let rr = q.truncate().length();
                let dist = ((rr - big).powi(2) + q.z * q.z).sqrt();
                assert!(
                    dist <= small + 1e-9 && dist >= small - chord - 1e-9,
                    "torus distance {dist} at {q}"
                );
                // The normal is the torus's (the tube's radial direction) within the chord angle.
                let c = DVec3::new(q.x / rr * big, q.y / rr * big, 0.0);
                let nt = (q - c).normalize();
                let step = std::f64::consts::TAU / f64::from(n);
                assert!((h.normal - nt).length() < step, "{} vs {nt}", h.normal);
            }
        }
    }
    assert!(hits > 500, "{hits}");
    // Through the hole along the axis: nothing; through the tube vertically: its height.
    assert!(
        p.spans(&Ray::new(DVec3::new(0.0, 0.0, 5.0), -DVec3::Z))
            .is_empty()
    );
    let s = p.spans(&Ray::new(DVec3::new(2.0, 0.0, 5.0), -DVec3::Z));
    assert_eq!(s.len(), 1);
    assert!(close(s[0].enter.t, 4.5, 1e-12) && close(s[0].exit.t, 5.5, 1e-12));
}

#[test]
fn quarter_turn_has_caps() {
    let local = exact_rev(&revolution(region(&[TUBE]), 90.0), DAffine3::IDENTITY);
    // Along +y at x = 1.5: in through the θ = 0 cap (normal −Y), out through the outer wall.
    let s = local.spans(&Ray::new(DVec3::new(1.5, -5.0, 0.5), DVec3::Y));
    assert_eq!(s.len(), 1, "{s:?}");
    let y = (4.0f64 - 2.25).sqrt();
    assert!(close(s[0].enter.t, 5.0, 1e-12) && close(s[0].exit.t, 5.0 + y, 1e-12));
    assert!((s[0].enter.normal + DVec3::Y).length() < 1e-12);
    assert!((s[0].exit.normal - DVec3::new(1.5, y, 0.0) / 2.0).length() < 1e-12);
    // Along −x at y = 1.5: in through the outer wall, out through the θ = 90° cap (normal −X).
    let s = local.spans(&Ray::new(DVec3::new(5.0, 1.5, 0.5), -DVec3::X));
    assert_eq!(s.len(), 1, "{s:?}");
    assert!(close(s[0].enter.t, 5.0 - y, 1e-12) && close(s[0].exit.t, 5.0, 1e-12));
    assert!((s[0].exit.normal + DVec3::X).length() < 1e-12);
    // The other quadrants are empty.
    for (x, y) in [(-1.5, 0.5), (-1.5, -0.5), (0.5, -1.5)] {
        assert!(
            local
                .spans(&Ray::new(DVec3::new(x, y, 5.0), -DVec3::Z))
                .is_empty()
        );
    }
    // 270°: the fourth quadrant is empty, the others full; agrees with a fine mesh.
    let rev = Revolution::new(region(&[TUBE]), 270.0, 4096);
    let three = exact_rev(&rev, DAffine3::IDENTITY);
    assert!(
        three
            .spans(&Ray::new(DVec3::new(1.0, -1.0, 5.0), -DVec3::Z))
            .is_empty()
    );
    for (x, y) in [(1.0, 1.0), (-1.0, 1.0), (-1.0, -1.0)] {
        assert_eq!(
            three
                .spans(&Ray::new(DVec3::new(x, y, 5.0), -DVec3::Z))
                .len(),
            1
        );
    }
    let m = leaf(prepare_mesh(&rev.faceted).shape, DAffine3::IDENTITY);
    let mut rng = Rng(21);
    for _ in 0..2000 {
        let r = random_ray(&mut rng, DVec3::new(0.0, 0.0, 0.5), 2.5);
        let (a, b) = (three.spans(&r), m.spans(&r));
        // Away from grazing rays both see the same spans (within the polygon's chord).
        if a.len() == b.len() {
            for (x, y) in a.iter().zip(&b) {
                assert!((x.enter.t - y.enter.t).abs() * r.dir.length() < 1e-2);
                assert!((x.exit.t - y.exit.t).abs() * r.dir.length() < 1e-2);
            }
        }
    }
}

#[test]
fn faceted_and_smooth_revolutions_are_chosen_by_facets() {
    let rev = Revolution::new(region(&[TUBE]), 360.0, 6);
    assert!(matches!(
        revolution_shape(&rev, Facets::Auto),
        Shape::Convex(_) | Shape::Mesh(_)
    ));
    assert!(matches!(
        revolution_shape(&rev, Facets::Smooth),
        Shape::Revolution(_)
    ));
    let fine = Revolution::new(region(&[TUBE]), 360.0, 64);
    assert!(matches!(
        revolution_shape(&fine, Facets::Auto),
        Shape::Revolution(_)
    ));
    assert!(!matches!(
        revolution_shape(&fine, Facets::Exact),
        Shape::Revolution(_)
    ));
}

#[test]
fn twisted_extrusion_is_resliced_finer() {
    let sq: &[(f64, f64)] = &[(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)];
    let e = Extrusion::new(region(&[sq]), DVec2::ONE, 90.0, 3);
    assert!(!e.is_prism());
    let m = smooth_mesh(&e).expect("a mesh");
    assert!(m.faces.len() > e.faceted.faces.len());
    // Its vertices lie on the true surface: every section a turned square.
    for p in &m.points {
        let a = (-90.0 * p.z).to_radians();
        let (s, c) = a.sin_cos();
        let q = DVec2::new(c * p.x + s * p.y, -s * p.x + c * p.y);
        assert!(q.x.abs().max(q.y.abs()) <= 1.0 + 1e-12, "{p}");
    }
    // Horizontal rays at any height meet the turned square where the smooth surface is, to
    // the tolerance.
    let l = leaf(extrusion_shape(&e, Facets::Smooth), DAffine3::IDENTITY);
    for i in 0..50 {
        let z = (f64::from(i) + 0.5) / 50.0;
        let r = Ray::new(DVec3::new(-5.0, 0.0, z), DVec3::X);
        let s = l.spans(&r);
        assert_eq!(s.len(), 1);
        let a = (90.0 * z).to_radians();
        // The section's extent along x through its centre: 1 / max(|cos a|, |sin a|).
        let want = 1.0 / a.cos().abs().max(a.sin().abs());
        assert!(
            (5.0 - s[0].enter.t - want).abs() < 3e-3,
            "z {z}: {}",
            5.0 - s[0].enter.t
        );
    }
    // `--facets exact` keeps OpenSCAD's mesh.
    assert!(matches!(
        extrusion_shape(&e, Facets::Exact),
        Shape::Mesh(_) | Shape::Convex(_)
    ));
}

#[test]
fn degenerate_input_gives_nothing_and_no_nan() {
    let empty = prism(Region::default(), 1.0);
    assert!(matches!(
        extrusion_shape(&empty, Facets::Smooth),
        Shape::Empty
    ));
    let flat = region(&[&[(0.0, 0.0), (1.0, 0.0), (2.0, 0.0)]]);
    let rays = [
        Ray::new(DVec3::new(0.5, 0.0, -1.0), DVec3::Z),
        Ray::new(DVec3::new(-1.0, 0.0, 0.5), DVec3::X),
        Ray::new(DVec3::new(0.5, 0.5, 0.5), DVec3::new(1e-300, 0.0, 1.0)),
        Ray::new(DVec3::new(0.0, 0.0, 0.0), DVec3::new(0.0, 1.0, 1e-17)),
        Ray::new(DVec3::new(0.0, 0.0, 5.0), -DVec3::Z),
        Ray::new(DVec3::new(1e300, 0.0, 0.5), -DVec3::X),
    ];
    let shapes = [
        extrusion_shape(&prism(flat.clone(), 1.0), Facets::Smooth),
        extrusion_shape(&prism(region(&[SQUARE]), 0.0), Facets::Smooth),
        extrusion_shape(&prism(region(&[SQUARE]), 1.0), Facets::Smooth),
        revolution_shape(&revolution(flat.clone(), 360.0), Facets::Smooth),
        revolution_shape(&revolution(region(&[SQUARE]), 360.0), Facets::Smooth),
        revolution_shape(&revolution(region(&[SQUARE]), 200.0), Facets::Smooth),
        revolution_shape(&revolution(Region::default(), 360.0), Facets::Smooth),
    ];
    for s in shapes {
        let l = leaf(s, DAffine3::IDENTITY);
        for r in &rays {
            for sp in l.spans(r) {
                assert!(sp.enter.t.is_finite() && sp.exit.t.is_finite() && sp.enter.t < sp.exit.t);
                assert!(!sp.enter.normal.is_nan() && !sp.exit.normal.is_nan());
            }
        }
    }
    // A ray along a wall of the square prism (in its plane) and one along the revolved
    // square's axis (which the solid holds): no panic; the axis ray hits.
    let sq = leaf(
        revolution_shape(&revolution(region(&[SQUARE]), 360.0), Facets::Smooth),
        DAffine3::IDENTITY,
    );
    let s = sq.spans(&Ray::new(DVec3::new(0.0, 0.0, -1.0), DVec3::Z));
    assert_eq!(s.len(), 1);
    assert!(close(s[0].enter.t, 1.0, 1e-12) && close(s[0].exit.t, 2.0, 1e-12));
}
