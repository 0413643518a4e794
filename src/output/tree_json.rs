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
//! [`MAX_FACET_FRAGMENTS`]), whatever `--facets` says, since mesh engines see nothing else.

use serde_json::{Value, json};

use crate::csg::{Csg, Leaf, Mesh, Primitive, Scene};
use crate::render::intersect::{
    MAX_FACET_FRAGMENTS, faceted_frustum_mesh, faceted_sphere_mesh, triangulate,
};

/// The JSON text of `scene`'s tree.
pub fn to_json(scene: &Scene) -> String {
    let trees = |v: &[Csg]| Value::Array(v.iter().map(|t| node(t, false)).collect());
    let doc = json!({
        "format": "scadbeam-csg-tree",
        "version": 1,
        "root": scene.root.as_ref().map(|r| node(r, false)),
        "background": trees(&scene.background),
        "highlight": trees(&scene.highlight),
    });
    let mut s = serde_json::to_string(&doc).unwrap_or_default();
    s.push('\n');
    s
}

fn node(n: &Csg, cut: bool) -> Value {
    stacker::maybe_grow(64 * 1024, 1024 * 1024, || match n {
        Csg::Leaf(l) => leaf(l, cut),
        Csg::Union(k, _) => json!({ "union": k.iter().map(|c| node(c, cut)).collect::<Vec<_>>() }),
        Csg::Intersection(k, _) => {
            json!({ "intersection": k.iter().map(|c| node(c, cut)).collect::<Vec<_>>() })
        }
        Csg::Difference(k, _) => json!({
            "difference": k
                .iter()
                .enumerate()
                .map(|(i, c)| node(c, cut ^ (i > 0)))
                .collect::<Vec<_>>()
        }),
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
/// renderer flips it.
fn mesh_json(m: &Mesh) -> Value {
    let mut tris: Vec<[u32; 3]> = triangulate(m).into_iter().map(|(_, t)| t).collect();
    let p = &m.points;
    let volume: f64 = tris
        .iter()
        .map(|&[a, b, c]| {
            let [a, b, c] = [a, b, c].map(|i| p[i as usize]);
            a.dot(b.cross(c))
        })
        .sum();
    if volume < 0.0 {
        for t in &mut tris {
            t.swap(1, 2);
        }
    }
    let points: Vec<[f64; 3]> = p.iter().map(|q| q.to_array()).collect();
    json!({ "points": points, "triangles": tris })
}
