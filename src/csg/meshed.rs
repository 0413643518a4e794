//! Lowering of what OpenSCAD computes on evaluated geometry (issue 20): `hull()` and
//! `minkowski()` of solids become one polyhedron leaf (as OpenSCAD's preview draws them: one
//! mesh with the enclosing colour), `resize()` becomes the scale that brings its children's
//! evaluated box to the new size (the children stay analytic), and `import()` of a mesh file
//! and `surface()` become polyhedron leaves.
//!
//! A subtree's evaluated geometry is OpenSCAD's: every primitive as its polygon mesh
//! (`mesh::facets`, the fragments OpenSCAD uses), booleans by manifold (`mesh::Solid`). A
//! subtree of unions only needs no boolean for a hull or a box: its points are enough.

use std::borrow::Cow;
use std::sync::Arc;

use glam::{DAffine3, DVec3};

use super::{Aabb, Csg, Leaf, Lowering, Primitive, State, fold_union, leaf, lower_children};
use crate::eval::node::{ImportParams, Node, SurfaceParams};
use crate::formats::meshfile::{self, MeshFileError};
use crate::mesh::{self, Mesh, Solid, facets};

/// The polygon mesh OpenSCAD evaluates a leaf to, in the leaf's local frame (borrowed when the
/// leaf stores it); `None` for what takes no part in 3D geometry (a 2D object's slab).
fn local_mesh(l: &Leaf) -> Option<Cow<'_, Mesh>> {
    Some(match &l.primitive {
        Primitive::Sphere { fragments } => {
            Cow::Owned(facets::faceted_sphere_mesh((*fragments).max(3)))
        }
        Primitive::Frustum {
            r_bottom,
            r_top,
            fragments,
        } => Cow::Owned(facets::faceted_frustum_mesh(
            *r_bottom,
            *r_top,
            (*fragments).max(3),
        )),
        Primitive::Cube => Cow::Owned(facets::cube_mesh()),
        Primitive::Polyhedron(m) => Cow::Borrowed(&**m),
        Primitive::Extrusion(e) if e.flat => return None,
        Primitive::Extrusion(e) => Cow::Borrowed(&*e.faceted),
        Primitive::Revolution(r) => Cow::Borrowed(&*r.faceted),
    })
}

/// [`local_mesh`] in world coordinates.
fn leaf_mesh(l: &Leaf) -> Option<Mesh> {
    local_mesh(l).map(|m| m.transformed(&l.transform))
}

/// Whether the subtree has unions only (its evaluated geometry's points are its leaves').
fn unions_only(c: &Csg) -> bool {
    match c {
        Csg::Leaf(_) => true,
        Csg::Union(k, _) => k.iter().all(unions_only),
        Csg::Difference(..) | Csg::Intersection(..) => false,
    }
}

/// The points of a union-only subtree's leaves.
fn points(c: &Csg, out: &mut Vec<DVec3>) {
    match c {
        Csg::Leaf(l) => {
            if let Some(m) = local_mesh(l) {
                out.extend(
                    m.used_points()
                        .into_iter()
                        .map(|p| l.transform.transform_point3(p)),
                );
            }
        }
        Csg::Union(k, _) | Csg::Difference(k, _) | Csg::Intersection(k, _) => {
            k.iter().for_each(|k| points(k, out))
        }
    }
}

/// The subtree as a manifold solid (its leaves' meshes under its booleans); a leaf manifold
/// refuses (an open polyhedron) is left out with a warning.
fn solid(c: &Csg, said: &mut Vec<String>) -> Solid {
    match c {
        Csg::Leaf(l) => match leaf_mesh(l) {
            None => Solid::empty(),
            Some(m) => Solid::from_mesh(&m).unwrap_or_else(|| {
                said.push(
                    "a mesh that is not a closed solid takes no part in a mesh operation".into(),
                );
                Solid::empty()
            }),
        },
        Csg::Union(k, _) => Solid::union_all(k.iter().map(|k| solid(k, said)).collect()),
        Csg::Difference(k, _) => {
            let first = solid(&k[0], said);
            let rest = Solid::union_all(k[1..].iter().map(|k| solid(k, said)).collect());
            first.difference(&rest)
        }
        Csg::Intersection(k, _) => {
            let mut acc = solid(&k[0], said);
            for x in &k[1..] {
                acc = acc.intersection(&solid(x, said));
            }
            acc
        }
    }
}

/// The evaluated mesh of a subtree: a single polyhedron leaf as it is, anything else through
/// manifold.
fn mesh_of(c: &Csg, said: &mut Vec<String>) -> Mesh {
    if let Csg::Leaf(l) = c
        && let Some(m) = leaf_mesh(l)
    {
        return m;
    }
    solid(c, said).to_mesh()
}

/// The points of the evaluated geometry (for a hull or a box).
fn evaluated_points(c: &Csg, said: &mut Vec<String>) -> Vec<DVec3> {
    if unions_only(c) {
        let mut out = Vec::new();
        points(c, &mut out);
        out
    } else {
        mesh_of(c, said).used_points()
    }
}

/// `st` in the node's own frame (the transform reset).
fn local(st: State) -> State {
    State {
        transform: DAffine3::IDENTITY,
        ..st
    }
}

/// The children of `n` lowered in its own frame, as one term; what the lowering put beside
/// the model on the way (`%` and `#` subtrees) is moved to the world.
fn local_children(n: &Node, st: State, scene: &mut Lowering) -> Option<Csg> {
    let (nb, nh) = (scene.background.len(), scene.highlight.len());
    let kids = lower_children(&n.children, local(st), scene);
    let term = fold_union(kids, scene).and_then(|l| l.csg);
    to_world(scene, nb, nh, &st.transform);
    term
}

/// Moves what the lowering put beside the model since `nb` and `nh` (drawn in a node's own
/// frame) to the world.
fn to_world(scene: &mut Lowering, nb: usize, nh: usize, t: &DAffine3) {
    let s = &mut scene.scene;
    for c in s.background[nb..]
        .iter_mut()
        .chain(s.highlight[nh..].iter_mut())
    {
        *c = moved(std::mem::replace(c, Csg::Union(Vec::new(), Aabb::EMPTY)), t);
    }
}

/// A subtree under one more transform (leaf boxes grown to the moved boxes).
fn moved(c: Csg, t: &DAffine3) -> Csg {
    match c {
        Csg::Leaf(mut l) => {
            l.transform = *t * l.transform;
            l.bounds = l.bounds.transformed(t);
            Csg::Leaf(l)
        }
        Csg::Union(k, b) => Csg::Union(
            k.into_iter().map(|k| moved(k, t)).collect(),
            b.transformed(t),
        ),
        Csg::Difference(k, b) => Csg::Difference(
            k.into_iter().map(|k| moved(k, t)).collect(),
            b.transformed(t),
        ),
        Csg::Intersection(k, b) => Csg::Intersection(
            k.into_iter().map(|k| moved(k, t)).collect(),
            b.transformed(t),
        ),
    }
}

/// A polyhedron leaf of a mesh in the node's frame, with the node's colour and flags.
fn mesh_leaf(m: Mesh, st: State, n: &Node) -> Option<Csg> {
    let (lo, hi) = m.bounds()?;
    Some(leaf(
        Primitive::Polyhedron(Arc::new(m)),
        DAffine3::IDENTITY,
        Aabb { min: lo, max: hi },
        st,
        n.span,
    ))
}

/// `hull()` of solids: the convex hull of the children's evaluated points.
pub(super) fn hull(n: &Node, st: State, scene: &mut Lowering) -> Option<Csg> {
    let term = local_children(n, st, scene)?;
    let mut said = Vec::new();
    let pts = evaluated_points(&term, &mut said);
    said.into_iter().for_each(|w| scene.warn_once(n.span, w));
    mesh_leaf(mesh::hull(&pts)?, st, n)
}

/// `minkowski()` of solids: the children's evaluated meshes summed left to right.
pub(super) fn minkowski(n: &Node, st: State, scene: &mut Lowering) -> Option<Csg> {
    let mut said = Vec::new();
    let mut acc: Option<Mesh> = None;
    let (nb, nh) = (scene.background.len(), scene.highlight.len());
    for k in lower_children(&n.children, local(st), scene) {
        let Some(c) = k.csg else { continue };
        let m = mesh_of(&c, &mut said);
        if m.faces.is_empty() {
            continue;
        }
        acc = Some(match acc {
            None => m,
            Some(a) => match mesh::minkowski(&a, &m) {
                Ok(s) => s,
                Err(e) => {
                    scene.warn(n.span, e);
                    return None;
                }
            },
        });
    }
    to_world(scene, nb, nh, &st.transform);
    said.into_iter().for_each(|w| scene.warn_once(n.span, w));
    mesh_leaf(acc?, st, n)
}

/// `resize()` of solids: the children lowered again under the scale that takes their
/// evaluated box to the new size (so they stay analytic shapes).
pub(super) fn resize(
    n: &Node,
    newsize: [f64; 3],
    auto: [bool; 3],
    st: State,
    scene: &mut Lowering,
) -> Option<Csg> {
    // First pass: the box, in the node's frame; what it said and drew on the way is undone.
    let (nw, nb, nh) = (
        scene.warnings.len(),
        scene.background.len(),
        scene.highlight.len(),
    );
    let kids = lower_children(&n.children, local(st), scene);
    let term = fold_union(kids, scene).and_then(|l| l.csg);
    let mut said = Vec::new();
    let pts = term
        .as_ref()
        .map(|t| evaluated_points(t, &mut said))
        .unwrap_or_default();
    scene.warnings.truncate(nw);
    scene.background.truncate(nb);
    scene.highlight.truncate(nh);
    let (lo, hi) = pts
        .iter()
        .fold((DVec3::INFINITY, DVec3::NEG_INFINITY), |(lo, hi), &p| {
            (lo.min(p), hi.max(p))
        });
    let s = if lo.x <= hi.x {
        mesh::resize_scale(hi - lo, newsize, auto)
    } else {
        DVec3::ONE
    };
    let mut inner = st;
    inner.transform = st.transform * DAffine3::from_scale(s);
    // OpenSCAD's preview draws the resized subtree as one mesh: colours inside are lost.
    inner.flags.rendered = true;
    let kids = lower_children(&n.children, inner, scene);
    said.into_iter().for_each(|w| scene.warn_once(n.span, w));
    fold_union(kids, scene).and_then(|l| l.csg)
}

/// `import()` of a mesh file (STL, OFF, OBJ, AMF).
pub(super) fn import(n: &Node, p: &ImportParams, st: State, scene: &mut Lowering) -> Option<Csg> {
    match meshfile::read(&p.path, &p.extension().unwrap_or_default()) {
        Ok(m) => mesh_leaf(m, st, n),
        Err(MeshFileError::Unsupported) => {
            scene.warn_once(
                n.span,
                format!(
                    "Unsupported file format while trying to import file '\"{}\"'",
                    p.name
                ),
            );
            None
        }
        Err(e) => {
            scene.warn(n.span, e.to_string());
            None
        }
    }
}

/// `surface()` of a `.dat` file or a PNG image.
pub(super) fn surface(n: &Node, p: &SurfaceParams, st: State, scene: &mut Lowering) -> Option<Csg> {
    let Ok(bytes) = std::fs::read(&p.path) else {
        scene.warn(
            n.span,
            format!("The file '{}' couldn't be opened.", p.path.display()),
        );
        return None;
    };
    let name = p.path.display().to_string();
    match mesh::surface::heights(&bytes, p.invert, &name) {
        Ok((h, warning)) => {
            if let Some(w) = warning {
                scene.warn(n.span, w);
            }
            mesh_leaf(mesh::surface::mesh(&h, p.center)?, st, n)
        }
        Err(e) => {
            scene.warn(n.span, e);
            None
        }
    }
}
