//! Issue 20's geometry through the whole pipeline: `hull()`, `minkowski()`, `resize()`,
//! `import()` of mesh files and `surface()` lowered from source, each checked against closed
//! forms (volumes and boxes), and 2D `resize()` and `minkowski()` against areas and boxes.

use std::path::PathBuf;

use glam::DVec3;
use scadbeam::csg::{Csg, Leaf, Primitive, Scene};

fn scene_in(dir: &str, src: &str) -> Scene {
    scadbeam::pipeline::Job::from_text(format!("{dir}/m.scad"), "m.scad", src)
        .load()
        .expect("parses")
        .evaluate()
        .lower()
        .into_scene()
}

fn scene(src: &str) -> Scene {
    scene_in("/nonexistent", src)
}

fn leaves(c: &Csg, out: &mut Vec<Leaf>) {
    match c {
        Csg::Leaf(l) => out.push((**l).clone()),
        Csg::Union(k, _) | Csg::Difference(k, _) | Csg::Intersection(k, _) => {
            k.iter().for_each(|k| leaves(k, out))
        }
    }
}

/// The one polyhedron leaf of a scene, its volume and its box (in the world).
fn polyhedron(src: &str) -> (f64, DVec3, DVec3) {
    polyhedron_of(&scene(src))
}

fn polyhedron_of(s: &Scene) -> (f64, DVec3, DVec3) {
    assert!(s.warnings.is_empty(), "{:?}", s.warnings);
    let mut ls = Vec::new();
    leaves(s.root.as_ref().expect("a model"), &mut ls);
    assert_eq!(ls.len(), 1, "one leaf");
    let Primitive::Polyhedron(m) = &ls[0].primitive else {
        panic!("not a polyhedron: {:?}", ls[0].primitive)
    };
    let m = m.transformed(&ls[0].transform);
    let (lo, hi) = m.bounds().expect("faces");
    (m.volume(), lo, hi)
}

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * b.abs().max(1.0)
}

#[test]
fn hull_of_solids_is_their_convex_hull() {
    // Two unit cubes 3 apart: the box [0, 4] × [0, 1] × [0, 1].
    let (v, lo, hi) = polyhedron("hull() { cube(1); translate([3, 0, 0]) cube(1); }");
    assert!(close(v, 4.0, 1e-12), "{v}");
    assert_eq!((lo, hi), (DVec3::ZERO, DVec3::new(4.0, 1.0, 1.0)));
    // Under a transform, with a cone's apex: a square pyramid of height 3 on a unit cube.
    let (v, lo, hi) = polyhedron(
        "translate([10, 0, 0]) hull() { cube(1); translate([0.5, 0.5, 4]) sphere(0.001, $fn = 4); }",
    );
    // The tiny sphere adds a 1e-3 square's worth; within 1e-3 of 1 + 1/3 · 3. Its top ring
    // (of two, at polar angle 45°) is the apex: 4 + 0.001 · cos 45°.
    assert!(close(v, 2.0, 2e-3), "{v}");
    let apex = 4.0 + 0.001 * (45f64).to_radians().cos();
    assert!(
        close(lo.x, 10.0, 1e-12) && close(hi.z, apex, 1e-12),
        "{lo} {hi}"
    );
    // A difference inside: hull of a cube with a bore through its middle is the whole cube.
    let (v, ..) = polyhedron(
        "hull() difference() { cube(10); translate([5, 5, -1]) cylinder(r = 2, h = 12); }",
    );
    assert!(close(v, 1000.0, 1e-6), "{v}");
}

#[test]
fn minkowski_of_boxes_adds_their_sizes() {
    let (v, lo, hi) = polyhedron("minkowski() { cube([20, 10, 2]); cube(1); }");
    assert!(close(v, 21.0 * 11.0 * 3.0, 1e-12), "{v}");
    assert_eq!((lo, hi), (DVec3::ZERO, DVec3::new(21.0, 11.0, 3.0)));
    // A rounded box: a cube and an 8-gon sphere's polygon; its box grows by the polygon's
    // extent (the rings of `sphere($fn = 8)` reach 1 · sin(67.5°) in x and y, cos(22.5°) in z).
    let (_, lo, hi) = polyhedron("minkowski() { cube(10); sphere(1, $fn = 8); }");
    let z = (22.5f64).to_radians().cos();
    assert!(
        close(hi.z, 10.0 + z, 1e-12) && close(lo.z, -z, 1e-12),
        "{lo} {hi}"
    );
    // A non-convex operand (an L of two boxes, a difference) summed with a cube: the volume of
    // the L grown by 1 on its +x, +y, +z sides: a 3 × 3 L of arm 2, 2 high.
    let (v, ..) = polyhedron(
        "minkowski() { difference() { cube([2, 2, 1]); translate([1, 1, -1]) cube(3); } cube(1); }",
    );
    assert!(close(v, (9.0 - 1.0) * 2.0, 1e-5), "{v}");
}

#[test]
fn resize_scales_the_evaluated_box() {
    let s = scene("resize([10, 20, 30]) cube(1);");
    let b = s.root.as_ref().expect("a model").bounds();
    assert_eq!((b.min, b.max), (DVec3::ZERO, DVec3::new(10.0, 20.0, 30.0)));
    // 2021.01's examples: auto scales the other axes by the largest requested one.
    let b = scene("resize([20, 0], auto = true) cube([10, 5, 2]);")
        .root
        .expect("a model")
        .bounds();
    assert_eq!(b.max, DVec3::new(20.0, 10.0, 4.0));
    let b = scene("resize([0, 0, 20], auto = true) cube([10, 5, 2]);")
        .root
        .expect("a model")
        .bounds();
    assert_eq!(b.max, DVec3::new(100.0, 50.0, 20.0));
    // The box is the evaluated one: a sphere's polygon, not its true radius (`$fn = 6`: rings
    // at polar angles 30°, 90°, 150°, points at 0°, 60°, ...: it reaches 1 in x, sin 60° in y
    // and cos 30° in z).
    let s = scene("resize([2, 2, 2]) sphere(1, $fn = 6);");
    let mut ls = Vec::new();
    leaves(s.root.as_ref().expect("a model"), &mut ls);
    let k = 1.0 / (60f64).to_radians().sin();
    let m = ls[0].transform.matrix3;
    assert!(close(m.x_axis.x, 1.0, 1e-12), "{m}");
    assert!(
        close(m.y_axis.y, k, 1e-12) && close(m.z_axis.z, k, 1e-12),
        "{m}"
    );
}

fn tmp(name: &str) -> PathBuf {
    let d = PathBuf::from(env!("CARGO_TARGET_TMPDIR"))
        .join("mesh-ops")
        .join(name);
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn imported_meshes_keep_their_volume() {
    let d = tmp("import");
    // A unit tetrahedron's corner at the origin, as OFF and as an ASCII STL.
    std::fs::write(
        d.join("t.off"),
        "OFF\n4 4 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n",
    )
    .unwrap();
    let tri = |a: [f64; 3], b: [f64; 3], c: [f64; 3]| {
        format!(
            "facet normal 0 0 0\nouter loop\nvertex {} {} {}\nvertex {} {} {}\nvertex {} {} {}\nendloop\nendfacet\n",
            a[0], a[1], a[2], b[0], b[1], b[2], c[0], c[1], c[2]
        )
    };
    let (o, x, y, z) = ([0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]);
    let stl = format!(
        "solid t\n{}{}{}{}endsolid t\n",
        tri(o, y, x),
        tri(o, x, z),
        tri(o, z, y),
        tri(x, y, z)
    );
    std::fs::write(d.join("t.stl"), stl).unwrap();
    let dir = d.to_str().unwrap();
    for f in ["t.off", "t.stl"] {
        let s = scene_in(dir, &format!("scale(2) import(\"{f}\");"));
        let (v, lo, hi) = polyhedron_of(&s);
        assert!(close(v, 8.0 / 6.0, 1e-12), "{f}: {v}");
        assert_eq!((lo, hi), (DVec3::ZERO, DVec3::splat(2.0)), "{f}");
    }
    // A missing file warns and imports nothing.
    let s = scene_in(dir, "import(\"missing.stl\");");
    assert!(s.root.is_none());
    assert!(
        s.warnings[0].message.contains("Can't open import file"),
        "{:?}",
        s.warnings
    );
}

#[test]
fn surface_of_a_dat_file() {
    let d = tmp("surface");
    // A 3 × 3 grid of height 2 with a 4 in the middle: each quarter cell's centre is the mean
    // of its corners (2.5), so the top is four pyramids' worth above the flat 2: the solid is
    // the 2 × 2 × 2 block plus the fans' volume.
    std::fs::write(d.join("h.dat"), "2 2 2\n2 4 2\n2 2 2\n").unwrap();
    let s = scene_in(d.to_str().unwrap(), "surface(\"h.dat\", center = true);");
    let (v, lo, hi) = polyhedron_of(&s);
    assert_eq!(
        (lo, hi),
        (DVec3::new(-1.0, -1.0, 0.0), DVec3::new(1.0, 1.0, 4.0))
    );
    // Each cell: corners 2, 2, 2, 4, centre 2.5; its four triangles' prisms above z = 2 have
    // volumes (1/4 area each) × mean height: two triangles touch the 4 corner: (0+2+0.5)/3,
    // two do not: (0+0+0.5)/3. Cell: 0.25 · (2 · 2.5 + 2 · 0.5) / 3 = 0.5; four cells: 2.
    assert!(close(v, 8.0 + 2.0, 1e-12), "{v}");
}

#[test]
fn two_d_resize_and_minkowski() {
    // 2D objects become slabs; their regions' boxes say the size.
    let b = scene("resize([30, 0], auto = true) square([10, 5]);")
        .root
        .expect("a model")
        .bounds();
    assert!(
        close(b.max.x, 30.0, 1e-12) && close(b.max.y, 15.0, 1e-12),
        "{b:?}"
    );
    let b = scene("minkowski() { square([10, 4]); square(2, center = true); }")
        .root
        .expect("a model")
        .bounds();
    assert!(
        close(b.min.x, -1.0, 1e-9) && close(b.max.x, 11.0, 1e-9),
        "{b:?}"
    );
    assert!(
        close(b.min.y, -1.0, 1e-9) && close(b.max.y, 5.0, 1e-9),
        "{b:?}"
    );
}
