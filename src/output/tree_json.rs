//! `-o x.json`: the normalised CSG tree as JSON, for mesh boolean engines (the cross-check
//! builds it with manifold3d: `tests/crosscheck/manifold_mesh.py`).
//!
//! The format (`"format": "scadbeam-csg-tree"`, `"version": 1`) is specified in
//! `docs/crosscheck.md`, "The tree as JSON". In short: `root` (a node or `null`),
//! `background` and `highlight` (lists of nodes); a node is `{"union": [...]}`,
//! `{"difference": [...]}` (the first minus the others), `{"intersection": [...]}` or a leaf.
//! A leaf has its `primitive` (`sphere`, `frustum`, `cube`, `polyhedron`) with its parameters
//! in the canonical frame, `matrix` (3 rows of 4: local → world), `color` (RGBA or `null`),
//! `cut` (an odd number of subtractions deep) and `mesh`: the closed triangle mesh a mesh
//! engine should build, in the local frame, counter-clockwise seen from outside. Round
//! primitives are OpenSCAD's polygons for their fragment count (at most
//! `MAX_FACET_FRAGMENTS`), whatever `--facets` says, since mesh engines see nothing else.

use serde_json::{Value, json};

use crate::csg::{Csg, Leaf, Mesh, Primitive, Scene};
use crate::render::intersect::{
    MAX_FACET_FRAGMENTS, faceted_frustum_mesh, faceted_sphere_mesh, triangulate,
};

/// The JSON text of `scene`'s tree. Written node by node (with the stack guard the tree's
/// other walks use), so that a tree of any depth is written; each leaf's object is small.
pub fn to_json(scene: &Scene) -> String {
    let mut out = String::from("{\"format\":\"scadbeam-csg-tree\",\"version\":1,\"root\":");
    match &scene.root {
        Some(r) => node(r, false, &mut out),
        None => out.push_str("null"),
    }
    for (key, trees) in [
        ("background", &scene.background),
        ("highlight", &scene.highlight),
    ] {
        out.push_str(&format!(",\"{key}\":["));
        for (i, t) in trees.iter().enumerate() {
            if i > 0 {
                out.push(',');
            }
            node(t, false, &mut out);
        }
        out.push(']');
    }
    out.push_str("}\n");
    out
}

fn node(n: &Csg, cut: bool, out: &mut String) {
    stacker::maybe_grow(64 * 1024, 1024 * 1024, || {
        let (key, kids) = match n {
            Csg::Leaf(l) => {
                out.push_str(&leaf(l, cut).to_string());
                return;
            }
            Csg::Union(k, _) => ("union", k),
            Csg::Intersection(k, _) => ("intersection", k),
            Csg::Difference(k, _) => ("difference", k),
        };
        out.push_str(&format!("{{\"{key}\":["));
        for (i, c) in kids.iter().enumerate() {
            if i > 0 {
                out.push(',');
            }
            let sub = matches!(n, Csg::Difference(..)) && i > 0;
            node(c, cut ^ sub, out);
        }
        out.push_str("]}");
    })
}

fn leaf(l: &Leaf, cut: bool) -> Value {
    let frag = |n: u32| n.clamp(3, MAX_FACET_FRAGMENTS);
    let (mut v, mesh) = match &l.primitive {
        Primitive::Sphere { fragments } => (
            json!({ "primitive": "sphere", "fragments": fragments }),
            faceted_sphere_mesh(frag(*fragments)),
        ),
        Primitive::Frustum {
            r_bottom,
            r_top,
            fragments,
        } => (
            json!({ "primitive": "frustum", "r_bottom": r_bottom, "r_top": r_top,
                    "fragments": fragments }),
            faceted_frustum_mesh(*r_bottom, *r_top, frag(*fragments)),
        ),
        Primitive::Cube => (json!({ "primitive": "cube" }), unit_cube()),
        Primitive::Polyhedron(m) => (json!({ "primitive": "polyhedron" }), (**m).clone()),
        Primitive::Extrusion(e) => (
            json!({ "primitive": "extrusion", "scale": [e.scale.x, e.scale.y],
                    "twist": e.twist, "slices": e.slices }),
            (*e.faceted).clone(),
        ),
        Primitive::Revolution(r) => (
            json!({ "primitive": "revolution", "angle": r.angle, "fragments": r.fragments }),
            (*r.faceted).clone(),
        ),
    };
    let t = &l.transform;
    let m = &t.matrix3;
    let rows: Vec<[f64; 4]> = (0..3)
        .map(|r| [m.x_axis[r], m.y_axis[r], m.z_axis[r], t.translation[r]])
        .collect();
    v["matrix"] = json!(rows);
    v["color"] = json!(l.color);
    v["cut"] = json!(cut);
    v["mesh"] = mesh_json(&mesh);
    v
}

/// The unit cube [0, 1]³ with outward, counter-clockwise faces.
fn unit_cube() -> Mesh {
    let points = (0..8)
        .map(|i| glam::DVec3::new((i & 1) as f64, ((i >> 1) & 1) as f64, ((i >> 2) & 1) as f64))
        .collect();
    let faces = vec![
        vec![0, 2, 3, 1], // z = 0
        vec![4, 5, 7, 6], // z = 1
        vec![0, 1, 5, 4], // y = 0
        vec![2, 6, 7, 3], // y = 1
        vec![0, 4, 6, 2], // x = 0
        vec![1, 3, 7, 5], // x = 1
    ];
    Mesh { points, faces }
}

/// Points and triangles; a closed mesh that is inside out (negative volume) is flipped, as the
/// renderer flips it (an open mesh has no inside, and is left as it is).
fn mesh_json(m: &Mesh) -> Value {
    let mut tris: Vec<[u32; 3]> = triangulate(m).into_iter().map(|(_, t)| t).collect();
    let p = &m.points;
    let mut edges: std::collections::HashMap<(u32, u32), i32> = std::collections::HashMap::new();
    for t in &tris {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            let (key, s) = if a < b { ((a, b), 1) } else { ((b, a), -1) };
            *edges.entry(key).or_insert(0) += s;
        }
    }
    let closed = edges.values().all(|&c| c == 0);
    let volume: f64 = tris
        .iter()
        .map(|&[a, b, c]| {
            let [a, b, c] = [a, b, c].map(|i| p[i as usize]);
            a.dot(b.cross(c))
        })
        .sum();
    if closed && volume < 0.0 {
        for t in &mut tris {
            t.swap(1, 2);
        }
    }
    let points: Vec<[f64; 3]> = p.iter().map(|q| q.to_array()).collect();
    json!({ "points": points, "triangles": tris })
}
