//! The normalised CSG tree: analytic checks of the lowering rules, and snapshots of the tree of
//! every model in `examples/`.

mod common;

use common::scene;
use scadbeam::csg::{self, Csg, Primitive};
use scadbeam::eval::{Program, evaluate};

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

#[test]
fn background_leaves_the_model_and_highlight_stays() {
    let s = scene("cube(); %sphere(); #translate([3, 0, 0]) cube();");
    assert_eq!(s.background.len(), 1);
    let root = s.root.expect("model");
    assert_eq!(root.leaf_count(), 2);
    let Csg::Union(kids, _) = root else { panic!() };
    let Csg::Leaf(l) = &kids[1] else { panic!() };
    assert!(l.flags.highlight);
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
        let prog = Program::load(&p).expect("example loads");
        let ev = evaluate(&prog);
        assert!(!ev.aborted);
        let s = csg::lower(&ev.top);
        let name = p.file_stem().unwrap().to_string_lossy().into_owned();
        insta::assert_snapshot!(format!("example_{name}"), csg::dump(&s));
    }
}
