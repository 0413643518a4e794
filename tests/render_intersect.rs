//! Ray–leaf and ray–CSG intersection against closed-form answers, and the BVH against brute
//! force.

mod common;

use common::{Rng, scene};
use glam::{DAffine3, DVec3};
use scadbeam::csg::{Csg, Mesh, Primitive};
use scadbeam::render::intersect::{LeafShape, prepare_mesh, prepare_polyhedron};
use scadbeam::render::ray::{Hit, Ray};
use scadbeam::render::{Facets, Prepared};

fn prepared(src: &str) -> Prepared {
    Prepared::new(&scene(src), Facets::Smooth)
}

fn trace(p: &Prepared, o: [f64; 3], d: [f64; 3]) -> Hit {
    let r = Ray::new(DVec3::from_array(o), DVec3::from_array(d));
    p.trace(&r, 0.0, f64::INFINITY)
        .unwrap_or_else(|| panic!("hit from {o:?} along {d:?}"))
}

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * (1.0 + a.abs().max(b.abs()))
}

fn assert_vec(a: DVec3, b: DVec3, tol: f64) {
    assert!((a - b).length() <= tol, "{a} != {b}");
}

#[test]
fn unit_sphere_hit_at_d_minus_1() {
    let p = prepared("sphere(1);");
    let mut rng = Rng(1);
    for _ in 0..1000 {
        let dir = rng.unit();
        let d = rng.range(1.5, 1000.0);
        let h = trace(&p, (-dir * d).to_array(), dir.to_array());
        assert!(close(h.t, d - 1.0, 1e-12), "t {} for d {d}", h.t);
        assert_vec(h.normal, -dir, 1e-9);
        assert_eq!((h.prim, h.face), (0, 0));
    }
}

#[test]
fn transformed_sphere_closed_form() {
    // Ellipsoid with semi-axes 2, 3, 4 centred at (10, 0, 0).
    let p = prepared("translate([10, 0, 0]) scale([2, 3, 4]) sphere(1);");
    let h = trace(&p, [0.0, 0.0, 0.0], [1.0, 0.0, 0.0]);
    assert!(close(h.t, 8.0, 1e-12));
    assert_vec(h.normal, -DVec3::X, 1e-12);
    let h = trace(&p, [10.0, 0.0, 10.0], [0.0, 0.0, -2.0]);
    assert!(close(h.t, 3.0, 1e-12), "t is in units of dir: {}", h.t);
    assert_vec(h.normal, DVec3::Z, 1e-12);
    // Rotated: the long axis along y.
    let p = prepared("rotate([0, 0, 90]) scale([2, 1, 1]) sphere(1);");
    let h = trace(&p, [0.0, -10.0, 0.0], [0.0, 1.0, 0.0]);
    assert!(close(h.t, 8.0, 1e-12));
    assert_vec(h.normal, -DVec3::Y, 1e-12);
    // General: the hit lies on the ellipsoid and the normal is its gradient there.
    let p = prepared("translate([1, 2, 3]) rotate([30, 40, 50]) scale([2, 3, 4]) sphere(1);");
    let m = match p.leaf(0).map(|l| (&l.primitive, l.transform)) {
        Some((Primitive::Sphere { .. }, t)) => t,
        _ => panic!("a sphere"),
    };
    let inv = m.inverse();
    let mut rng = Rng(2);
    for _ in 0..1000 {
        let dir = rng.unit();
        let target = DVec3::new(1.0, 2.0, 3.0) + rng.unit() * 1.5;
        let o = target - dir * 50.0;
        let h = trace(&p, o.to_array(), dir.to_array());
        let x = o + dir * h.t;
        let local = inv.transform_point3(x);
        assert!((local.length() - 1.0).abs() < 1e-12, "on the surface");
        let grad = inv.matrix3.transpose() * local;
        assert_vec(h.normal, grad.normalize(), 1e-9);
        assert!(h.normal.dot(dir) < 0.0);
    }
}

#[test]
fn cylinder_side_and_caps() {
    let p = prepared("cylinder(h = 10, r = 2);");
    let h = trace(&p, [-5.0, 0.0, 5.0], [1.0, 0.0, 0.0]);
    assert!(close(h.t, 3.0, 1e-12));
    assert_eq!(h.face, 0);
    assert_vec(h.normal, -DVec3::X, 1e-12);
    let h = trace(&p, [0.5, 0.0, 20.0], [0.0, 0.0, -1.0]);
    assert!(close(h.t, 10.0, 1e-12));
    assert_eq!(h.face, 2);
    assert_vec(h.normal, DVec3::Z, 1e-12);
    let r = Ray::new(DVec3::new(0.0, 1.0, -3.0), DVec3::Z);
    let s = p.spans(&r);
    assert_eq!(s.len(), 1);
    assert!(close(s[0].enter.t, 3.0, 1e-12) && close(s[0].exit.t, 13.0, 1e-12));
    assert_eq!((s[0].enter.face, s[0].exit.face), (1, 2));
    assert_vec(s[0].enter.normal, -DVec3::Z, 1e-12);
    assert_vec(s[0].exit.normal, DVec3::Z, 1e-12);
    // Along the axis direction outside the radius: nothing; parallel to the caps outside: nothing.
    assert!(
        p.trace(&Ray::new(DVec3::new(3.0, 0.0, -3.0), DVec3::Z), 0.0, 1e9)
            .is_none()
    );
    assert!(
        p.trace(&Ray::new(DVec3::new(-5.0, 0.0, 11.0), DVec3::X), 0.0, 1e9)
            .is_none()
    );
}

#[test]
fn cone_apex_and_side() {
    let p = prepared("cylinder(h = 10, r1 = 5, r2 = 0);");
    let r = Ray::new(DVec3::new(0.0, 0.0, 20.0), -DVec3::Z);
    let s = p.spans(&r);
    assert_eq!(s.len(), 1);
    assert!(close(s[0].enter.t, 10.0, 1e-12), "apex at t = 10");
    assert!(s[0].enter.normal.is_finite() && close(s[0].enter.normal.length(), 1.0, 1e-12));
    assert!(close(s[0].exit.t, 20.0, 1e-12));
    assert_eq!(s[0].exit.face, 1);
    // Side: radius 2.5 at z = 5; outward normal ∝ (−2, 0, 1).
    let h = trace(&p, [-10.0, 0.0, 5.0], [1.0, 0.0, 0.0]);
    assert!(close(h.t, 7.5, 1e-12));
    assert_eq!(h.face, 0);
    assert_vec(h.normal, DVec3::new(-2.0, 0.0, 1.0).normalize(), 1e-12);
    // Rays through the apex from many directions never give NaN.
    let mut rng = Rng(3);
    for _ in 0..1000 {
        let dir = rng.unit();
        let r = Ray::new(DVec3::new(0.0, 0.0, 10.0) - dir * 30.0, dir);
        for sp in p.spans(&r) {
            assert!(sp.enter.t.is_finite() && sp.exit.t.is_finite() && sp.enter.t < sp.exit.t);
            assert!(sp.enter.normal.is_finite() && sp.exit.normal.is_finite());
        }
    }
}

#[test]
fn cube_face_ids() {
    let p = prepared("cube([1, 2, 3]);");
    let c = [0.5, 1.0, 1.5];
    let cases = [
        (0, [-5.0, c[1], c[2]], [1.0, 0.0, 0.0], 5.0),
        (1, [5.0, c[1], c[2]], [-1.0, 0.0, 0.0], 4.0),
        (2, [c[0], -5.0, c[2]], [0.0, 1.0, 0.0], 5.0),
        (3, [c[0], 5.0, c[2]], [0.0, -1.0, 0.0], 3.0),
        (4, [c[0], c[1], -5.0], [0.0, 0.0, 1.0], 5.0),
        (5, [c[0], c[1], 5.0], [0.0, 0.0, -1.0], 2.0),
    ];
    for (face, o, d, t) in cases {
        let h = trace(&p, o, d);
        assert_eq!(h.face, face);
        assert!(close(h.t, t, 1e-12));
        assert_vec(h.normal, -DVec3::from_array(d), 1e-12);
    }
}

#[test]
fn convex_tetrahedron_equals_general_mesh() {
    let s = scene(
        "polyhedron(points = [[0,0,0],[2,0,0],[0,2,0],[0,0,2]],
                    faces = [[0,1,2],[0,3,1],[0,2,3],[1,3,2]]);",
    );
    let mesh: Mesh = match s.root {
        Some(Csg::Leaf(l)) => match &l.primitive {
            Primitive::Polyhedron(m) => (**m).clone(),
            _ => panic!("a polyhedron"),
        },
        _ => panic!("a leaf"),
    };
    let conv = prepare_polyhedron(&mesh);
    let general = prepare_mesh(&mesh);
    assert!(matches!(
        conv.shape,
        scadbeam::render::intersect::Shape::Convex(_)
    ));
    assert!(matches!(
        general.shape,
        scadbeam::render::intersect::Shape::Mesh(_)
    ));
    assert!(conv.warning.is_none() && general.warning.is_none());
    let a = LeafShape::new(&DAffine3::IDENTITY, conv.shape, 0);
    let b = LeafShape::new(&DAffine3::IDENTITY, general.shape, 0);
    let mut rng = Rng(4);
    let mut hits = 0;
    for _ in 0..10_000 {
        let o = DVec3::new(
            rng.range(-3.0, 3.0),
            rng.range(-3.0, 3.0),
            rng.range(-3.0, 3.0),
        );
        let target = DVec3::new(
            rng.range(0.0, 1.0),
            rng.range(0.0, 1.0),
            rng.range(0.0, 1.0),
        );
        let r = Ray::new(o, target - o);
        let (sa, sb) = (a.spans(&r), b.spans(&r));
        assert_eq!(sa.len(), sb.len(), "ray {r:?}: {sa:?} vs {sb:?}");
        for (x, y) in sa.iter().zip(&sb) {
            hits += 1;
            for (p, q) in [(x.enter, y.enter), (x.exit, y.exit)] {
                assert!(close(p.t, q.t, 1e-9), "{p:?} vs {q:?}");
                assert_eq!(p.face, q.face);
                assert_vec(p.normal, q.normal, 1e-9);
            }
        }
    }
    assert!(hits > 1000, "enough rays hit ({hits})");
}

#[test]
fn difference_cavity_has_flipped_normal() {
    let p = prepared("difference() { cube(10, center = true); sphere(6); }");
    // From the centre along the diagonal: the first surface is the cavity wall at |p| = 6,
    // bounding the result from inside the sphere, so its normal points back to the centre.
    let d = DVec3::ONE.normalize();
    let h = trace(&p, [0.0; 3], d.to_array());
    assert!(close(h.t, 6.0, 1e-12));
    assert_eq!(h.prim, 1, "the sphere's surface");
    assert_vec(h.normal, -d, 1e-12);
    // Along an axis the sphere swallows the cube: nothing.
    assert!(
        p.trace(&Ray::new(DVec3::new(-20.0, 0.0, 0.0), DVec3::X), 0.0, 1e9)
            .is_none()
    );
    // At y = z = 4: the cube face at x = −5 (|p|² = 57 > 36), then the cavity at x = −2.
    let h = trace(&p, [-20.0, 4.0, 4.0], [1.0, 0.0, 0.0]);
    assert!(close(h.t, 15.0, 1e-12));
    assert_eq!((h.prim, h.face), (0, 0));
    let r = Ray::new(DVec3::new(-20.0, 4.0, 4.0), DVec3::X);
    let h = p.trace(&r, 15.5, 1e9).expect("cavity wall");
    assert!(close(h.t, 18.0, 1e-12));
    assert_eq!(h.prim, 1);
    assert_vec(h.normal, DVec3::new(2.0, -4.0, -4.0) / 6.0, 1e-12);
}

#[test]
fn union_bvh_matches_brute_force() {
    // A `for` over a range stops at 10,000 elements (OpenSCAD's limit); over a list it does not.
    let src = "n = 10000; p = rands(-50, 50, 3 * n, 7); r = rands(0.2, 2, n, 8);
               for (q = [for (i = [0 : n - 1]) [p[3*i], p[3*i+1], p[3*i+2], r[i]]])
                   translate([q[0], q[1], q[2]]) sphere(q[3]);";
    let s = scene(src);
    assert!(
        matches!(&s.root, Some(Csg::Union(k, _)) if k.len() == 10_000),
        "one flat union"
    );
    let p = Prepared::new(&s, Facets::Smooth);
    assert_eq!(p.leaf_count(), 10_000);
    let mut rng = Rng(5);
    let mut hits = 0;
    for _ in 0..2000 {
        let o = rng.unit() * 200.0;
        let target = DVec3::new(
            rng.range(-50.0, 50.0),
            rng.range(-50.0, 50.0),
            rng.range(-50.0, 50.0),
        );
        let r = Ray::new(o, (target - o).normalize());
        let got = p.trace(&r, 0.0, f64::INFINITY);
        let mut want: Option<Hit> = None;
        for i in 0..p.leaf_count() as u32 {
            if let Some(s) = p.leaf_spans(i, &r).first()
                && want.is_none_or(|w| s.enter.t < w.t)
            {
                want = Some(s.enter);
            }
        }
        assert_eq!(got, want, "ray {r:?}");
        hits += got.is_some() as usize;
    }
    assert!(hits > 500, "enough rays hit ({hits})");
}

#[test]
fn faceted_cylinder_is_openscads_polygon() {
    // $fn = 4: a square with corners on the axes; the edge from (−1, 0) to (0, 1).
    let s = scene("cylinder(h = 1, r = 1, $fn = 4);");
    let p = Prepared::new(&s, Facets::Exact);
    let h = trace(&p, [-5.0, 0.2, 0.5], [1.0, 0.0, 0.0]);
    assert!(close(h.t, 4.2, 1e-12));
    assert_vec(h.normal, DVec3::new(-1.0, 1.0, 0.0).normalize(), 1e-12);
    // The same model smooth: the circle.
    let p = Prepared::new(&s, Facets::Smooth);
    let h = trace(&p, [-5.0, 0.0, 0.5], [1.0, 0.0, 0.0]);
    assert!(close(h.t, 4.0, 1e-12));
}

#[test]
fn faceted_sphere_rings() {
    // $fn = 4: 2 rings at polar angles 45° and 135°, radius sin 45°: a square prism from
    // z = −cos 45° to cos 45°, corners on the axes.
    let s = scene("sphere(1, $fn = 4);");
    let p = Prepared::new(&s, Facets::Exact);
    let c = std::f64::consts::FRAC_1_SQRT_2;
    let h = trace(&p, [0.0, 0.0, 5.0], [0.0, 0.0, -1.0]);
    assert!(close(h.t, 5.0 - c, 1e-12));
    assert_eq!(h.face, 0, "the top cap");
    assert_vec(h.normal, DVec3::Z, 1e-12);
    let h = trace(&p, [0.0, 0.0, -5.0], [0.0, 0.0, 1.0]);
    assert_eq!(h.face, 1 + 4, "the bottom cap after one band of 4 quads");
}

#[test]
fn degenerate_input_never_panics() {
    let p = prepared("sphere(1); cube(2); cylinder(h = 1, r1 = 0, r2 = 1);");
    let bad = [
        Ray::new(DVec3::NAN, DVec3::X),
        Ray::new(DVec3::ZERO, DVec3::NAN),
        Ray::new(DVec3::ZERO, DVec3::ZERO),
        Ray::new(DVec3::splat(f64::INFINITY), DVec3::X),
    ];
    for r in bad {
        assert!(p.trace(&r, 0.0, f64::INFINITY).is_none());
        assert!(p.spans(&r).is_empty());
    }
    assert!(
        p.trace(
            &Ray::new(DVec3::new(-5.0, 0.0, 0.0), DVec3::X),
            f64::NAN,
            1.0
        )
        .is_none()
    );
    // Tangent to the unit sphere: no span, never NaN.
    let p = prepared("sphere(1);");
    let r = Ray::new(DVec3::new(-5.0, 1.0, 0.0), DVec3::X);
    assert!(p.spans(&r).iter().all(|s| s.enter.t < s.exit.t));
    // Empty model.
    let p = prepared("");
    assert!(
        p.trace(&Ray::new(DVec3::ZERO, DVec3::X), 0.0, 1.0)
            .is_none()
    );
}

#[test]
fn open_mesh_is_a_surface_with_a_warning() {
    let p = prepared("polyhedron(points = [[0,0,0],[1,0,0],[0,1,0]], faces = [[0,1,2]]);");
    assert!(
        p.warnings()
            .iter()
            .any(|w| w.message.contains("not closed"))
    );
    let h = trace(&p, [0.2, 0.2, 5.0], [0.0, 0.0, -1.0]);
    assert!(close(h.t, 5.0, 1e-12));
    let s = p.spans(&Ray::new(DVec3::new(0.2, 0.2, 5.0), -DVec3::Z));
    assert_eq!(s.len(), 1);
    assert_eq!(s[0].enter.t, s[0].exit.t);
}

#[test]
fn ray_starting_inside_a_union_finds_its_exit() {
    let p = prepared("sphere(2); translate([3, 0, 0]) sphere(2);");
    // From the centre of the first sphere, through the overlap: the union's exit is at x = 5.
    let h = trace(&p, [0.0, 0.0, 0.0], [1.0, 0.0, 0.0]);
    assert!(close(h.t, 5.0, 1e-12));
    assert_eq!(h.prim, 1);
    assert_vec(h.normal, DVec3::X, 1e-12);
}

#[test]
fn non_convex_mesh_pairs_crossings() {
    // A unit cube whose top is a pyramid dent down to (0.5, 0.5, 0.5); faces clockwise from
    // outside, as OpenSCAD wants them.
    let p = prepared(
        "polyhedron(points = [[0,0,0],[1,0,0],[1,1,0],[0,1,0],[0,0,1],[1,0,1],[1,1,1],[0,1,1],
                              [0.5,0.5,0.5]],
                    faces = [[0,1,2,3],[0,3,7,4],[1,5,6,2],[0,4,5,1],[3,2,6,7],
                             [5,4,8],[6,5,8],[7,6,8],[4,7,8]]);",
    );
    assert!(p.warnings().is_empty(), "{:?}", p.warnings());
    // Straight down: the dent surface at height 0.5 + max(|x − 0.5|, |y − 0.5|).
    let mut rng = Rng(6);
    for _ in 0..1000 {
        let (x, y) = (rng.range(0.01, 0.99), rng.range(0.01, 0.99));
        let h = trace(&p, [x, y, 5.0], [0.0, 0.0, -1.0]);
        let want = 5.0 - (0.5 + (x - 0.5).abs().max((y - 0.5).abs()));
        assert!(close(h.t, want, 1e-12), "({x}, {y}): {} vs {want}", h.t);
        assert!(h.face >= 5 && h.normal.z > 0.0);
    }
    // Across the dent at z = 0.9: two pieces, x in [0, 0.1] and [0.9, 1].
    let s = p.spans(&Ray::new(DVec3::new(-1.0, 0.5, 0.9), DVec3::X));
    let got: Vec<(f64, f64)> = s.iter().map(|s| (s.enter.t, s.exit.t)).collect();
    assert_eq!(got.len(), 2, "{got:?}");
    for ((a, b), (c, d)) in got.iter().zip([(1.0, 1.1), (1.9, 2.0)]) {
        assert!(close(*a, c, 1e-12) && close(*b, d, 1e-12), "{got:?}");
    }
    // Through the apex vertex (four triangles meet): still one clean crossing.
    let s = p.spans(&Ray::new(DVec3::new(0.5, 0.5, 5.0), -DVec3::Z));
    assert_eq!(s.len(), 1, "{s:?}");
    assert!(close(s[0].enter.t, 4.5, 1e-12) && close(s[0].exit.t, 5.0, 1e-12));
}

#[test]
fn hundred_thousand_spheres_trace_fast() {
    let src = "n = 100000; p = rands(-100, 100, 3 * n, 1);
               for (q = [for (i = [0 : n - 1]) [p[3*i], p[3*i+1], p[3*i+2]]])
                   translate(q) sphere(0.5);";
    let s = scene(src);
    let t0 = std::time::Instant::now();
    let p = Prepared::new(&s, Facets::Smooth);
    let prep = t0.elapsed();
    let mut rng = Rng(7);
    let t1 = std::time::Instant::now();
    let mut hits = 0;
    for _ in 0..10_000 {
        let o = rng.unit() * 400.0;
        let r = Ray::new(o, -o.normalize());
        hits += p.trace(&r, 0.0, f64::INFINITY).is_some() as usize;
    }
    let tr = t1.elapsed();
    eprintln!("100k spheres: prepare {prep:?}, 10k rays {tr:?}, {hits} hits");
    assert!(hits > 0);
}

#[test]
fn intersection_of_sphere_and_cube() {
    let p = prepared("intersection() { sphere(2); cube(2); }");
    let r = Ray::new(DVec3::new(1.0, 1.0, -5.0), DVec3::Z);
    let s = p.spans(&r);
    assert_eq!(s.len(), 1);
    assert!(close(s[0].enter.t, 5.0, 1e-12));
    assert_eq!((s[0].enter.prim, s[0].enter.face), (1, 4));
    assert!(close(s[0].exit.t, 5.0 + 2f64.sqrt(), 1e-12));
    assert_eq!(s[0].exit.prim, 0);
    assert_vec(
        s[0].exit.normal,
        DVec3::new(1.0, 1.0, 2f64.sqrt()) / 2.0,
        1e-12,
    );
    let h = trace(&p, [1.0, 1.0, -5.0], [0.0, 0.0, 1.0]);
    assert_eq!(h, s[0].enter);
    // Beside the cube: nothing.
    assert!(
        p.trace(&Ray::new(DVec3::new(-1.0, -1.0, -5.0), DVec3::Z), 0.0, 1e9)
            .is_none()
    );
}

/// A faceted primitive with many faces is traced as a mesh with a BVH instead of half-spaces
/// (`scene::CONVEX_MAX_PLANES`): both give the same spans, the same faces and normals, on random
/// rays through OpenSCAD's polygonal sphere and cone, and the mesh is closed and needs no
/// flipping (no warning).
#[test]
fn faceted_mesh_matches_faceted_half_spaces() {
    use scadbeam::render::intersect::{
        Shape, faceted_frustum, faceted_frustum_mesh, faceted_sphere, faceted_sphere_mesh,
    };
    let cases: Vec<(Shape, scadbeam::render::intersect::PolyInfo, DVec3)> = vec![
        (
            Shape::Convex(std::sync::Arc::new(faceted_sphere(100))),
            prepare_mesh(&faceted_sphere_mesh(100)),
            DVec3::ZERO,
        ),
        (
            Shape::Convex(std::sync::Arc::new(faceted_frustum(1.0, 0.0, 90))),
            prepare_mesh(&faceted_frustum_mesh(1.0, 0.0, 90)),
            DVec3::new(0.0, 0.0, 0.5),
        ),
        (
            Shape::Convex(std::sync::Arc::new(faceted_frustum(0.4, 1.0, 70))),
            prepare_mesh(&faceted_frustum_mesh(0.4, 1.0, 70)),
            DVec3::new(0.0, 0.0, 0.5),
        ),
    ];
    let mut rng = Rng(11);
    for (convex, mesh, centre) in cases {
        assert_eq!(mesh.warning, None);
        let a = LeafShape::new(&DAffine3::IDENTITY, convex, 0);
        let b = LeafShape::new(&DAffine3::IDENTITY, mesh.shape, 0);
        let (mut hits, mut same_face) = (0, 0);
        for _ in 0..2000 {
            let o = centre + rng.unit() * 3.0;
            let target = centre + rng.vec(-0.8, 0.8);
            let r = Ray::new(o, target - o);
            let (sa, sb) = (a.spans(&r), b.spans(&r));
            assert_eq!(sa.len(), sb.len(), "ray {r:?}");
            for (x, y) in sa.iter().zip(&sb) {
                hits += 1;
                assert!(close(x.enter.t, y.enter.t, 1e-9) && close(x.exit.t, y.exit.t, 1e-9));
                if x.enter.face == y.enter.face && x.exit.face == y.exit.face {
                    same_face += 1;
                    assert_vec(x.enter.normal, y.enter.normal, 1e-9);
                    assert_vec(x.exit.normal, y.exit.normal, 1e-9);
                }
            }
        }
        assert!(hits > 1000, "{hits}");
        // Only rays through an edge may name the neighbouring face.
        assert!(same_face * 100 >= hits * 99, "{same_face} of {hits}");
    }
}
