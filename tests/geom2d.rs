//! The 2D stage and the extruded primitives against hand-computed areas and volumes: 2D
//! booleans, `offset` in its three kinds, `polygon`'s even-odd rule, `hull`, the slab of a
//! top-level 2D object, and the meshes OpenSCAD makes of `linear_extrude` and `rotate_extrude`
//! (their volumes by the prismatoid formula and by Pappus's theorem for a polygonal sweep).

mod common;

use std::f64::consts::PI;

use scadbeam::csg::{Csg, Leaf, Mesh, Primitive};

/// The leaves of a model, in order.
fn leaves(src: &str) -> Vec<Leaf> {
    fn walk(c: &Csg, out: &mut Vec<Leaf>) {
        match c {
            Csg::Leaf(l) => out.push((**l).clone()),
            Csg::Union(k, _) | Csg::Difference(k, _) | Csg::Intersection(k, _) => {
                k.iter().for_each(|c| walk(c, out))
            }
        }
    }
    let scene = common::scene(src);
    let mut out = Vec::new();
    if let Some(r) = &scene.root {
        walk(r, &mut out);
    }
    out
}

/// The area of the region of `shape` (a 2D expression), through `linear_extrude(1)`.
fn area(shape: &str) -> f64 {
    let l = leaves(&format!("linear_extrude(1) {shape}"));
    assert_eq!(l.len(), 1, "{shape}: one leaf");
    match &l[0].primitive {
        Primitive::Extrusion(e) => e.region.area(),
        p => panic!("{shape}: not an extrusion: {p:?}"),
    }
}

/// The region's vertex count.
fn vertices(shape: &str) -> usize {
    let l = leaves(&format!("linear_extrude(1) {shape}"));
    match &l[0].primitive {
        Primitive::Extrusion(e) => e.region.outlines.iter().map(Vec::len).sum(),
        p => panic!("{shape}: not an extrusion: {p:?}"),
    }
}

/// The signed volume of a closed mesh under a transform (divergence theorem over fans).
fn volume(m: &Mesh, l: &Leaf) -> f64 {
    let p = |i: u32| l.transform.transform_point3(m.points[i as usize]);
    m.faces
        .iter()
        .map(|f| {
            (1..f.len() - 1)
                .map(|k| p(f[0]).dot(p(f[k]).cross(p(f[k + 1]))) / 6.0)
                .sum::<f64>()
        })
        .sum()
}

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * b.abs().max(1.0)
}

/// The area of a regular n-gon of circumradius r.
fn ngon(n: f64, r: f64) -> f64 {
    0.5 * n * r * r * (2.0 * PI / n).sin()
}

#[test]
fn primitives_have_their_areas() {
    assert!(close(area("square([10, 4]);"), 40.0, 1e-12));
    assert!(close(area("circle(5, $fn = 12);"), ngon(12.0, 5.0), 1e-12));
    // Default fragments for r = 10: $fa = 12 and $fs = 2 give min(30, 31.4) = 30.
    assert_eq!(vertices("circle(10);"), 30);
    assert!(close(area("circle(10);"), ngon(30.0, 10.0), 1e-12));
    assert!(close(area("scale([2, 3]) square(1);"), 6.0, 1e-12));
    // A mirror keeps the outline counter-clockwise.
    assert!(close(area("mirror([1, 0]) square([2, 5]);"), 10.0, 1e-12));
}

#[test]
fn booleans_have_hand_computed_areas() {
    // Grid-aligned inputs: the 2^-16 quantisation is exact on them.
    let d = area("difference() { square(10); translate([3, 3]) square(4); }");
    assert!(close(d, 84.0, 1e-12), "{d}");
    let u = area("union() { square(10); translate([5, 5]) square(10); }");
    assert!(close(u, 175.0, 1e-12), "{u}");
    let i = area("intersection() { square(10); translate([5, 5]) square(10); }");
    assert!(close(i, 25.0, 1e-12), "{i}");
    // Three operands: sequential intersection, and a union of three.
    let i3 = area(
        "intersection() { square(10); translate([5, 0]) square(10); translate([0, 6]) square(10); }",
    );
    assert!(close(i3, 20.0, 1e-12), "{i3}");
    // A hole in a hole is an island: 100 - 36 + 4.
    let nested = area(
        "difference() { square(10); translate([2, 2]) difference() { square(6); translate([2, 2]) square(2); } }",
    );
    assert!(close(nested, 68.0, 1e-12), "{nested}");
    // Circles: quantised to 2^-16, so within ~1e-4 of the polygon's area.
    let ring = area("difference() { circle(10, $fn = 64); circle(5, $fn = 64); }");
    assert!(
        close(ring, ngon(64.0, 10.0) - ngon(64.0, 5.0), 1e-5),
        "{ring}"
    );
}

#[test]
fn polygon_uses_the_even_odd_rule() {
    // Two overlapping squares as two paths: the overlap cancels (whatever their winding).
    let pts = "[[0,0],[10,0],[10,10],[0,10],[5,5],[15,5],[15,15],[5,15]]";
    let xor = area(&format!("polygon({pts}, [[0,1,2,3],[7,6,5,4]]);"));
    assert!(close(xor, 150.0, 1e-12), "{xor}");
    // A path inside another is a hole, in either winding.
    let hole = area(
        "polygon([[0,0],[10,0],[10,10],[0,10],[2,2],[2,8],[8,8],[8,2]], [[0,1,2,3],[4,5,6,7]]);",
    );
    assert!(close(hole, 64.0, 1e-12), "{hole}");
    let hole2 = area(
        "polygon([[0,0],[10,0],[10,10],[0,10],[2,2],[8,2],[8,8],[2,8]], [[0,1,2,3],[4,5,6,7]]);",
    );
    assert!(close(hole2, 64.0, 1e-12), "{hole2}");
    // A clockwise outline is still filled.
    assert!(close(
        area("polygon([[0,0],[0,4],[4,4],[4,0]]);"),
        16.0,
        1e-12
    ));
}

#[test]
fn offset_matches_clipper_joins() {
    // delta: mitred corners, a 12 x 12 square.
    assert!(close(area("offset(delta = 1) square(10);"), 144.0, 1e-9));
    // chamfer: each corner cut at distance 1 along the bisector, legs 1 - tan(22.5°).
    let leg = 1.0 - (PI / 8.0).tan();
    let ch = area("offset(delta = 1, chamfer = true) square(10);");
    assert!(close(ch, 144.0 - 4.0 * 0.5 * leg * leg, 1e-6), "{ch}");
    // r with $fn = 32: 8 arc steps of 11.25° per right angle (36 vertices).
    assert_eq!(vertices("offset(r = 1, $fn = 32) square(10);"), 36);
    let r = area("offset(r = 1, $fn = 32) square(10);");
    let fan = 4.0 * 8.0 * 0.5 * (PI / 16.0).sin();
    assert!(close(r, 140.0 + fan, 1e-6), "{r}");
    // Default $fa/$fs at r = 1: 5 fragments, one step per corner: a bevelled 8-gon.
    assert_eq!(vertices("offset(r = 1) square(10);"), 8);
    assert!(close(area("offset(r = 1) square(10);"), 142.0, 1e-9));
    // Inwards: corners stay sharp on a convex outline.
    assert!(close(area("offset(r = -1) square(10);"), 64.0, 1e-9));
    assert!(close(area("offset(delta = -1) square(10);"), 64.0, 1e-9));
    // Shrinking past the middle leaves nothing.
    assert!(leaves("linear_extrude(1) offset(delta = -6) square(10);").is_empty());
}

#[test]
fn hull_is_convex() {
    // Two unit squares 5 apart: a 6 x 1 rectangle.
    let h = area("hull() { square(1); translate([5, 0]) square(1); }");
    assert!(close(h, 6.0, 1e-12), "{h}");
    // A triangle's hull with a point inside is the triangle.
    let t = area("hull() { polygon([[0,0],[4,0],[0,4]]); translate([1,1]) square(0.5); }");
    assert!(close(t, 8.0, 1e-12), "{t}");
}

#[test]
fn top_level_2d_is_a_slab() {
    let l = leaves("square(10);");
    assert_eq!(l.len(), 1);
    let Primitive::Extrusion(e) = &l[0].primitive else {
        panic!("not an extrusion");
    };
    assert!(e.flat);
    // 1 unit thick about z = 0.
    assert!((l[0].bounds.min.z + 0.5).abs() < 1e-12 && (l[0].bounds.max.z - 0.5).abs() < 1e-12);
    // Subtracted: 1.1 thick.
    let l = leaves("difference() { square(10); translate([2, 2]) square(3); }");
    assert_eq!(l.len(), 2);
    assert!(
        (l[1].bounds.max.z - 0.55).abs() < 1e-12,
        "{:?}",
        l[1].bounds
    );
    // The camera frames the flat region.
    let mb = leaves("square(10);")[0].mesh_bounds();
    assert!(mb.min.z.abs() < 1e-12 && mb.max.z.abs() < 1e-12, "{mb:?}");
}

#[test]
fn linear_extrude_volumes() {
    // A prism: area × height; centred.
    let l = leaves("linear_extrude(height = 7, center = true) square([2, 3]);");
    let Primitive::Extrusion(e) = &l[0].primitive else {
        panic!()
    };
    assert!(close(volume(&e.faceted, &l[0]), 42.0, 1e-12));
    assert!((l[0].bounds.min.z + 3.5).abs() < 1e-12);
    // A pyramid frustum, scale s: h·A·(1 + s + s²)/3.
    let l = leaves("linear_extrude(height = 6, scale = 0.5) square(4, center = true);");
    let Primitive::Extrusion(e) = &l[0].primitive else {
        panic!()
    };
    let v = volume(&e.faceted, &l[0]);
    assert!(
        close(v, 6.0 * 16.0 * (1.0 + 0.5 + 0.25) / 3.0, 1e-12),
        "{v}"
    );
    // A pyramid (scale 0): h·A/3, closed although the top is a point.
    let l = leaves("linear_extrude(height = 3, scale = 0) square(2, center = true);");
    let Primitive::Extrusion(e) = &l[0].primitive else {
        panic!()
    };
    assert!(close(volume(&e.faceted, &l[0]), 4.0, 1e-12));
    // A twist keeps the volume of a centred disc-like section (the slices turn about the axis).
    let l = leaves("linear_extrude(height = 10, twist = 90) circle(3, $fn = 24);");
    let Primitive::Extrusion(e) = &l[0].primitive else {
        panic!()
    };
    // 2021.01's helix slices: min(ceil(90/$fa), ceil(hypot(π/2 · 3, 10)/$fs)) = min(8, 6)
    // (openscad -o x.off: 6 layers).
    assert_eq!(e.slices, 6);
    let v = volume(&e.faceted, &l[0]);
    assert!(close(v, 10.0 * ngon(24.0, 3.0), 1e-3), "{v}");
    // A hole goes through.
    let l = leaves("linear_extrude(2) difference() { square(4); translate([1, 1]) square(2); }");
    let Primitive::Extrusion(e) = &l[0].primitive else {
        panic!()
    };
    assert!(close(volume(&e.faceted, &l[0]), 24.0, 1e-12));
}

#[test]
fn extrude_slice_counts_follow_2021_01() {
    let slices = |src: &str| match &leaves(src)[0].primitive {
        Primitive::Extrusion(e) => e.slices,
        _ => panic!(),
    };
    // Measured with openscad 2021.01 (-o x.off; layers of the mesh), per the geometry notes.
    assert_eq!(
        slices("linear_extrude(height = 10, twist = 90) square(5);"),
        8
    );
    assert_eq!(
        slices("linear_extrude(height = 10, twist = 90, $fn = 20) square(5);"),
        5
    );
    assert_eq!(
        slices("linear_extrude(height = 10, scale = [2, 1]) square(5);"),
        6
    );
    assert_eq!(
        slices("linear_extrude(height = 10, twist = 90, scale = [2, 1]) square(5);"),
        8
    );
    assert_eq!(
        slices("linear_extrude(height = 10, twist = 360, scale = 0.5) square(5);"),
        18
    );
    assert_eq!(
        slices("linear_extrude(height = 10, slices = 3, twist = 90) square(5);"),
        3
    );
    assert_eq!(slices("linear_extrude(height = 10) square(5);"), 1);
}

#[test]
fn rotate_extrude_volumes_and_errors() {
    // A rectangle [4, 6] × [0, 2] swept a full turn with n sections: the polygonal ring
    // between radii 4 and 6 scaled by the n-gon's area factor n·sin(2π/n)/(2π).
    let l = leaves("rotate_extrude($fn = 16) translate([4, 0]) square([2, 2]);");
    let Primitive::Revolution(r) = &l[0].primitive else {
        panic!("not a revolution")
    };
    assert_eq!(r.fragments, 16);
    let k = 16.0 * (2.0 * PI / 16.0).sin() / (2.0 * PI);
    let v = volume(&r.faceted, &l[0]);
    assert!(close(v, k * PI * (36.0 - 16.0) * 2.0, 1e-12), "{v}");
    // A quarter turn: 2021.01 truncates the sections (16 · 90/360 = 4).
    let l = leaves("rotate_extrude(angle = 90, $fn = 16) translate([4, 0]) square([2, 2]);");
    let Primitive::Revolution(r) = &l[0].primitive else {
        panic!()
    };
    assert_eq!(r.fragments, 4);
    let v = volume(&r.faceted, &l[0]);
    assert!(close(v, k * PI * 20.0 * 2.0 / 4.0, 1e-12), "{v}");
    // An outline touching the axis (a cone: triangle [0..3] × [0..4]).
    let l = leaves("rotate_extrude($fn = 32) polygon([[0, 0], [3, 0], [0, 4]]);");
    let Primitive::Revolution(r) = &l[0].primitive else {
        panic!()
    };
    let k = 32.0 * (2.0 * PI / 32.0).sin() / (2.0 * PI);
    let v = volume(&r.faceted, &l[0]);
    assert!(close(v, k * PI * 9.0 * 4.0 / 3.0, 1e-12), "{v}");
    // Left of the axis: the mirror image, same volume.
    let l = leaves("rotate_extrude($fn = 16) translate([-6, 0]) square([2, 2]);");
    let Primitive::Revolution(r) = &l[0].primitive else {
        panic!()
    };
    let k = 16.0 * (2.0 * PI / 16.0).sin() / (2.0 * PI);
    assert!(close(volume(&r.faceted, &l[0]), k * PI * 40.0, 1e-12));
    // Across the axis: OpenSCAD's error, nothing drawn.
    let scene = common::scene("rotate_extrude() translate([-1, 0]) square([3, 1]);");
    assert!(scene.root.is_none());
    let msg: Vec<&str> = scene.warnings.iter().map(|d| d.message.as_str()).collect();
    assert!(
        msg.contains(&"all points for rotate_extrude() must have the same X coordinate sign (range is -1.00 -> 2.00)"),
        "{msg:?}"
    );
}

#[test]
fn mixing_2d_and_3d_warns_inside_2d_operations() {
    let scene = common::scene("linear_extrude(1) union() { square(2); cube(1); }");
    let msg: Vec<&str> = scene.warnings.iter().map(|d| d.message.as_str()).collect();
    assert!(
        msg.contains(&"Mixing 2D and 3D objects is not supported"),
        "{msg:?}"
    );
    assert!(
        msg.contains(&"Ignoring 3D child object for 2D operation"),
        "{msg:?}"
    );
    // The 2D part is still extruded.
    assert_eq!(
        leaves("linear_extrude(1) union() { square(2); cube(1); }").len(),
        1
    );
    // A singular 2D transform removes the object.
    let scene = common::scene("linear_extrude(1) scale([0, 1]) square(2);");
    assert!(scene.root.is_none());
    assert!(
        scene
            .warnings
            .iter()
            .any(|d| d.message == "Scaling a 2D object with 0 - removing object")
    );
}

#[test]
fn meshes_are_closed() {
    // Every edge used twice, once each way: what the renderer needs to treat them as solids.
    for src in [
        "linear_extrude(height = 3, scale = [0, 1]) { translate([1, 0]) square(1, true); translate([-1, 0]) square(1, true); }",
        "linear_extrude(height = 5, twist = 180, scale = 0) square(2, true);",
        "rotate_extrude($fn = 12) polygon([[0, 0], [2, 1], [0, 3]]);",
        "rotate_extrude(angle = 200, $fn = 12) translate([1, 0]) circle(0.5, $fn = 8);",
        "linear_extrude(1) difference() { circle(5); square(3, center = true); }",
    ] {
        for l in leaves(src) {
            let m = l.primitive.mesh().expect("a mesh");
            let mut edges = std::collections::HashMap::new();
            for f in &m.faces {
                for i in 0..f.len() {
                    *edges.entry((f[i], f[(i + 1) % f.len()])).or_insert(0) += 1;
                }
            }
            for (&(a, b), &n) in &edges {
                assert_eq!(edges.get(&(b, a)).copied(), Some(n), "{src}: edge {a}-{b}");
            }
        }
    }
}

#[test]
fn caps_cover_a_region_whose_hole_is_collinear_with_outer_vertices() {
    // A pixel-font 'O' (MCAD's 8-bit font, example023): the hole's edges lie on the lines of
    // outer vertices, where earcut's bridges degenerate.
    use glam::DVec2;
    use scadbeam::geom2d::{Region, triangulate};
    let v = |p: &[(f64, f64)]| p.iter().map(|&(x, y)| DVec2::new(x, y)).collect::<Vec<_>>();
    let region = Region {
        outlines: vec![
            v(&[
                (6.0, 1.0),
                (6.0, 2.0),
                (7.0, 2.0),
                (7.0, 5.0),
                (6.0, 5.0),
                (6.0, 6.0),
                (2.0, 6.0),
                (2.0, 5.0),
                (1.0, 5.0),
                (1.0, 2.0),
                (2.0, 2.0),
                (2.0, 1.0),
            ]),
            v(&[(3.0, 5.0), (5.0, 5.0), (5.0, 2.0), (3.0, 2.0)]),
        ],
    };
    let tris = triangulate(&region);
    let p = |t: (u32, u32)| region.outlines[t.0 as usize][t.1 as usize];
    let area: f64 = tris
        .iter()
        .map(|t| 0.5 * (p(t[1]) - p(t[0])).perp_dot(p(t[2]) - p(t[0])))
        .sum();
    assert!(
        (area - region.area()).abs() < 1e-9,
        "{area} vs {}",
        region.area()
    );
    // Every outline edge is an edge of exactly one triangle, the same way round.
    let mut edges = std::collections::HashMap::new();
    for t in &tris {
        for i in 0..3 {
            *edges.entry((t[i], t[(i + 1) % 3])).or_insert(0) += 1;
        }
    }
    for (k, o) in region.outlines.iter().enumerate() {
        for i in 0..o.len() {
            let e = ((k as u32, i as u32), (k as u32, ((i + 1) % o.len()) as u32));
            assert_eq!(edges.get(&e), Some(&1), "edge {e:?}");
        }
    }
}
