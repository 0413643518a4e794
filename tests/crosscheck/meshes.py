#!/usr/bin/env python3
"""Mesh side of the cross-check (docs/crosscheck.md): two mesh boolean engines build the model,
and POV-Ray renders their meshes with scadbeam's camera and lights.

  meshes.py manifold TREE.json OUT.stl
      Builds the model of `scadbeam -o TREE.json` (the normalised CSG tree, format
      "scadbeam-csg-tree" version 1) with manifold3d: every leaf's mesh (OpenSCAD's polygons for
      round primitives) transformed by its matrix, then the unions, differences and
      intersections of the tree. Writes a binary STL. The `%` and `#` lists are not part of the
      model and are left out.

  meshes.py scene SCENE.pov MESH.stl OUT.pov
      Copies `scadbeam -o SCENE.pov` with the part between `// scadbeam:model-begin` and
      `// scadbeam:model-end` replaced by the mesh of MESH.stl (ASCII or binary) as a POV-Ray
      `mesh2` in the scene's plain material (`SB_Material`): the same camera, lights and
      background, another geometry (and without the `%` and `#` overlays, which a mesh export
      does not hold).

Needs python3 with numpy and manifold3d (PyPI).
"""

import json
import struct
import sys

BEGIN = "// scadbeam:model-begin"
END = "// scadbeam:model-end"


def build(node, m3d, np):
    """The manifold of a tree node."""
    if "union" in node:
        kids = [build(k, m3d, np) for k in node["union"]]
        return m3d.Manifold.batch_boolean(kids, m3d.OpType.Add) if kids else m3d.Manifold()
    if "intersection" in node:
        kids = [build(k, m3d, np) for k in node["intersection"]]
        return (
            m3d.Manifold.batch_boolean(kids, m3d.OpType.Intersect) if kids else m3d.Manifold()
        )
    if "difference" in node:
        kids = [build(k, m3d, np) for k in node["difference"]]
        if not kids:
            return m3d.Manifold()
        if len(kids) == 1:
            return kids[0]
        rest = m3d.Manifold.batch_boolean(kids[1:], m3d.OpType.Add)
        return kids[0] - rest
    mesh = node["mesh"]
    pts = np.asarray(mesh["points"], dtype=np.float64).reshape(-1, 3)
    tris = np.asarray(mesh["triangles"], dtype=np.uint32).reshape(-1, 3)
    if len(tris) == 0:
        return m3d.Manifold()
    # Place the points in the world here, in double precision, then merge what coincides:
    # OpenSCAD's polygons repeat no point, but a polyhedron may.
    mat = np.asarray(node["matrix"], dtype=np.float64)
    world = pts @ mat[:, :3].T + mat[:, 3]
    if np.linalg.det(mat[:, :3]) < 0:
        tris = tris[:, ::-1].copy()
    m = m3d.Mesh(vert_properties=world.astype(np.float32), tri_verts=tris)
    m.merge()
    try:
        solid = m3d.Manifold(m)
    except Exception:
        # Merging glued two outlines that touch at a corner (an extrusion's walls then share a
        # vertical edge four times); our mesh is closed by its own indices, so take it as is.
        m = m3d.Mesh(vert_properties=world.astype(np.float32), tri_verts=tris)
        solid = m3d.Manifold(m)
    if solid.status() != m3d.Error.NoError:
        sys.stderr.write(f"manifold: a {node.get('primitive')} leaf is not a manifold: {solid.status()}\n")
    return solid


def write_stl(path, verts, tris):
    with open(path, "wb") as f:
        f.write(b"scadbeam cross-check: manifold3d".ljust(80, b" "))
        f.write(struct.pack("<I", len(tris)))
        for t in tris:
            a, b, c = (verts[i] for i in t)
            f.write(struct.pack("<3f", 0.0, 0.0, 0.0))
            for p in (a, b, c):
                f.write(struct.pack("<3f", *p))
            f.write(b"\0\0")


def cmd_manifold(tree_path, out_path):
    import manifold3d as m3d
    import numpy as np

    with open(tree_path) as f:
        tree = json.load(f)
    if tree.get("format") != "scadbeam-csg-tree" or tree.get("version") != 1:
        sys.exit(f"{tree_path}: not a scadbeam-csg-tree version 1")
    root = tree.get("root")
    model = build(root, m3d, np) if root is not None else m3d.Manifold()
    mesh = model.to_mesh()
    verts = np.asarray(mesh.vert_properties)[:, :3].tolist()
    tris = np.asarray(mesh.tri_verts).tolist()
    write_stl(out_path, verts, tris)


def read_stl(path):
    """Triangles of an ASCII or binary STL as lists of three points."""
    with open(path, "rb") as f:
        data = f.read()
    tris = []
    if data[:5] == b"solid" and b"facet" in data[:1024]:
        pts = []
        for line in data.decode("ascii", "replace").splitlines():
            w = line.split()
            if w and w[0] == "vertex":
                pts.append(tuple(float(x) for x in w[1:4]))
                if len(pts) == 3:
                    tris.append(pts)
                    pts = []
        return tris
    (n,) = struct.unpack_from("<I", data, 80)
    for i in range(n):
        v = struct.unpack_from("<12f", data, 84 + 50 * i)
        tris.append([tuple(v[3:6]), tuple(v[6:9]), tuple(v[9:12])])
    return tris


def mesh2(tris):
    index = {}
    verts = []
    faces = []
    for t in tris:
        f = []
        for p in t:
            k = index.get(p)
            if k is None:
                k = index[p] = len(verts)
                verts.append(p)
            f.append(k)
        if len(set(f)) == 3:
            faces.append(f)
    if not faces:
        return "// (no triangles)\n"
    out = ["mesh2 {", "  vertex_vectors { %d" % len(verts)]
    out += [",<%r,%r,%r>" % v for v in verts]
    out += ["  }", "  face_indices { %d" % len(faces)]
    out += [",<%d,%d,%d>" % tuple(f) for f in faces]
    out += ["  }", "  texture { SB_Material }", "}"]
    return "\n".join(out) + "\n"


def cmd_scene(scene_path, stl_path, out_path):
    with open(scene_path) as f:
        text = f.read()
    a = text.find(BEGIN)
    b = text.find(END)
    if a < 0 or b < a:
        sys.exit(f"{scene_path}: no model markers")
    model = mesh2(read_stl(stl_path))
    with open(out_path, "w") as f:
        # What follows the model is the `%` and `#` overlays, which no mesh export holds.
        f.write(text[: a + len(BEGIN)] + "\n" + model + END + "\n")


def main(argv):
    if len(argv) == 4 and argv[1] == "manifold":
        cmd_manifold(argv[2], argv[3])
    elif len(argv) == 5 and argv[1] == "scene":
        cmd_scene(argv[2], argv[3], argv[4])
    else:
        sys.exit(__doc__)


if __name__ == "__main__":
    main(sys.argv)
