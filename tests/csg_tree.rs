//! The normalised CSG tree: analytic checks of the lowering rules, and snapshots of the tree of
//! every model in `examples/`.

mod common;

use common::scene;
use scadbeam::csg::{self, Csg, Primitive};
use scadbeam::pipeline::Job;

fn only_leaf(s: &csg::Scene) -> &csg::Leaf {
    match s.root.as_ref().expect("a model") {
        Csg::Leaf(l) => l,
        other => panic!("not a leaf: {other:?}"),
    }
}

#[test]
fn centred_cube_bounds() {
    let s = scene("cube(10, center = true);");
    let b = only_leaf(&s).bounds;
    assert_eq!(b.min.to_array(), [-5.0; 3]);
    assert_eq!(b.max.to_array(), [5.0; 3]);
}

#[test]
fn fragment_counts_follow_openscad_2021() {
    // sphere(r=10) with the defaults: 30 fragments; $fn=3.7 truncates to 3; tiny radius: 3.
    let cases = [
        ("sphere(10);", 30),
        ("sphere(1, $fn = 3.7);", 3),
        ("sphere(1, $fn = 64);", 64),
        ("sphere(1e-9);", 3),
        ("sphere(1, $fa = 1, $fs = 0.01);", 360),
    ];
    for (src, want) in cases {
        let s = scene(src);
        let got = match only_leaf(&s).primitive {
            Primitive::Sphere { fragments } => fragments,
            _ => panic!("not a sphere"),
        };
        assert_eq!(got, want, "{src}");
    }
}

#[test]
fn transforms_compose_into_the_leaf() {
    let s = scene("translate([1, 2, 3]) scale(2) cube(1);");
    let l = only_leaf(&s);
    assert_eq!(l.transform.translation.to_array(), [1.0, 2.0, 3.0]);
    assert_eq!(l.bounds.max.to_array(), [3.0, 4.0, 5.0]);
}

#[test]
fn outermost_colour_wins() {
    let s = scene("color(\"red\") color(\"blue\") cube();");
    assert_eq!(only_leaf(&s).color, Some([1.0, 0.0, 0.0, 1.0]));
}

/// `%` leaves the model; `#` follows OpenSCAD 2021.01's `CSGTreeEvaluator::applyToChildren`:
/// a highlighted operand of a union beside plain ones leaves the model (drawn only as a
/// highlight, as its PNG shows), a highlighted subtracted operand still cuts, and a highlighted
/// root stays the model.
#[test]
fn background_leaves_the_model_and_highlight_follows_openscad() {
    let s = scene("cube(); %sphere(); #translate([3, 0, 0]) cube();");
    assert_eq!(s.background.len(), 1);
    assert_eq!(s.highlight.len(), 1);
    let root = s.root.expect("model");
    assert_eq!(root.leaf_count(), 1, "the # cube left the union");
    let Csg::Leaf(l) = &s.highlight[0] else {
        panic!()
    };
    assert!(l.flags.highlight);
    assert_eq!(l.bounds.min.x, 3.0);

    let s = scene("difference() { cube(4); #translate([1, 1, -1]) cylinder(r=1, h=6); }");
    assert_eq!(s.highlight.len(), 1);
    let Some(Csg::Difference(kids, _)) = &s.root else {
        panic!()
    };
    assert_eq!(kids.len(), 2, "the # cylinder still cuts");

    let s = scene("#cube(); #sphere();");
    assert_eq!(
        s.highlight.len(),
        1,
        "a highlighted root is drawn highlighted"
    );
    assert_eq!(s.root.expect("and stays the model").leaf_count(), 2);

    let s = scene("#difference() { cube(4); sphere(1); } cube(1);");
    assert_eq!(s.highlight.len(), 1);
    assert_eq!(s.root.expect("model").leaf_count(), 1);
}

/// The default camera's box: products' positive leaves, extended rather than intersected
/// (OpenSCAD's `CSGProduct::getBoundingBox`), pruned when they do not overlap; subtracted
/// leaves never count; `#` and `%` trees do; spheres by their polygon's box.
#[test]
fn preview_bounds_follow_openscad() {
    let b = |src: &str| {
        let bb = csg::preview_bounds(&scene(src));
        (bb.min.to_array(), bb.max.to_array())
    };
    assert_eq!(
        b("intersection() { cube(1); cube(10); }"),
        ([0.0; 3], [10.0; 3])
    );
    assert_eq!(
        b("difference() { cube(1); translate([5, 0, 0]) cube(1); }"),
        ([0.0; 3], [1.0; 3])
    );
    assert!(
        csg::preview_bounds(&scene(
            "intersection() { cube(1); translate([5, 0, 0]) cube(1); }"
        ))
        .is_empty()
    );
    assert_eq!(
        b("cube(1); %translate([5, 0, 0]) cube(1);"),
        ([0.0; 3], [6.0, 1.0, 1.0])
    );
    // $fn = 4: rings at polar 45° and 135°, vertices on the axes: x, y in [-sin 45°, sin 45°].
    let (lo, hi) = b("sphere(1, $fn=4);");
    let s = std::f64::consts::FRAC_1_SQRT_2;
    for (got, want) in lo.iter().chain(&hi).zip([-s, -s, -s, s, s, s]) {
        assert!((got - want).abs() < 1e-12, "{lo:?} {hi:?}");
    }
    // $fn = 3: the triangle reaches x = 1 but only x = -1/2 on the other side.
    let (lo, hi) = b("cylinder(r=2, h=1, $fn=3);");
    assert!(
        (lo[0] + 1.0).abs() < 1e-12 && (hi[0] - 2.0).abs() < 1e-12,
        "{lo:?} {hi:?}"
    );
    assert!((hi[1] - 3f64.sqrt()).abs() < 1e-12);
}

#[test]
fn degenerate_input_is_dropped() {
    for src in [
        "cube(0);",
        "cube([1, -1, 1]);",
        "sphere(0);",
        "cylinder(h = 0);",
        "cylinder(r = 0);",
        "scale([1, 0, 1]) cube();",
        "sphere(0/0);",
        "polyhedron(points = [[0, 0, 0]], faces = [[0, 5, 7]]);",
    ] {
        assert!(scene(src).root.is_none(), "{src}");
    }
}

#[test]
fn difference_bounds_are_the_first_childs() {
    let s = scene("difference() { cube(10); translate([5, 5, 5]) cube(20); }");
    let b = s.root.unwrap().bounds();
    assert_eq!(b.max.to_array(), [10.0; 3]);
}

#[test]
fn cone_is_a_frustum_with_a_zero_radius() {
    let s = scene("cylinder(h = 4, r1 = 2, r2 = 0);");
    let l = only_leaf(&s);
    let Primitive::Frustum {
        r_bottom, r_top, ..
    } = l.primitive
    else {
        panic!()
    };
    assert_eq!((r_bottom, r_top), (1.0, 0.0));
    assert_eq!(l.bounds.max.z, 4.0);
}

#[test]
fn examples_tree_snapshots() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("examples");
    let mut names: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "scad"))
        .collect();
    names.sort();
    assert!(names.len() >= 3);
    for p in names {
        let lowered = Job::from_path(&p)
            .load()
            .expect("example loads")
            .evaluate()
            .lower();
        assert!(!lowered.evaluated().aborted());
        let s = lowered.scene();
        let name = p.file_stem().unwrap().to_string_lossy().into_owned();
        insta::assert_snapshot!(format!("example_{name}"), csg::dump(s));
    }
}
