//! The extruded primitives of the tree: [`Extrusion`] (`linear_extrude`, and the 1-unit slabs
//! OpenSCAD's preview draws 2D objects as) and [`Revolution`] (`rotate_extrude`), each in its
//! canonical frame, and the meshes OpenSCAD 2021.01 makes of them.

use std::sync::Arc;

use glam::DVec2;

use crate::geom2d::Region;

/// A region swept from z = 0 to z = 1, its section scaled by `scale` and turned by `twist`
/// from bottom to top (linearly). The transform carries the height and the centring.
#[derive(Clone, Debug, PartialEq)]
pub struct Extrusion {
    /// The section at z = 0.
    pub region: Region,
    /// The top section's scale against the bottom's, per axis (≥ 0).
    pub scale: DVec2,
    /// Degrees the top is turned, clockwise seen from +Z (OpenSCAD's positive twist).
    pub twist: f64,
    /// OpenSCAD's number of slices (1 for a prism).
    pub slices: u32,
    /// OpenSCAD's mesh of it ([`Extrusion::mesh`]), made once.
    pub faceted: Arc<Mesh>,
    /// A 2D object drawn as a slab: OpenSCAD frames its camera on the flat region (z = 1/2 in
    /// the canonical frame), not on the slab.
    pub flat: bool,
}

impl Extrusion {
    /// The extrusion of `region` with its mesh.
    pub fn new(region: Region, scale: DVec2, twist: f64, slices: u32) -> Extrusion {
        let mut e = Extrusion {
            region,
            scale,
            twist,
            slices: slices.max(1),
            faceted: Arc::new(Mesh {
                points: Vec::new(),
                faces: Vec::new(),
            }),
            flat: false,
        };
        e.faceted = Arc::new(e.mesh());
        e
    }

    /// The slab OpenSCAD's preview draws a 2D object as (a prism; the transform gives its
    /// thickness), marked [`Extrusion::flat`].
    pub fn slab(region: Region) -> Extrusion {
        let mut e = Extrusion::new(region, DVec2::ONE, 0.0, 1);
        e.flat = true;
        e
    }

    /// Whether the solid is a prism or a pyramid frustum: no twist and one scale for both
    /// axes, so that every wall is planar.
    pub fn is_prism(&self) -> bool {
        self.twist == 0.0 && self.scale.x == self.scale.y
    }
}

/// A region of the half-plane x ≥ 0 (x: the distance from the Z axis, y: the height) swept
/// about the Z axis, counter-clockwise from the +X axis by `angle` degrees: point (x, y) at
/// angle θ is (x·cos θ, x·sin θ, y).
#[derive(Clone, Debug, PartialEq)]
pub struct Revolution {
    /// The outline (x ≥ 0).
    pub region: Region,
    /// Degrees swept, in (0, 360]; 360 is a full turn without caps.
    pub angle: f64,
    /// OpenSCAD's number of sections for the sweep.
    pub fragments: u32,
    /// OpenSCAD's mesh of it ([`Revolution::mesh`]), made once.
    pub faceted: Arc<Mesh>,
}

impl Revolution {
    /// The revolution of `region` with its mesh.
    pub fn new(region: Region, angle: f64, fragments: u32) -> Revolution {
        let mut r = Revolution {
            region,
            angle,
            fragments: fragments.max(1),
            faceted: Arc::new(Mesh {
                points: Vec::new(),
                faces: Vec::new(),
            }),
        };
        r.faceted = Arc::new(r.mesh());
        r
    }

    /// Whether the sweep is a full turn.
    pub fn is_full(&self) -> bool {
        self.angle >= 360.0
    }
}

use super::Mesh;
use crate::eval::builtins::{cos_degrees, sin_degrees};
use crate::geom2d::triangulate;
use glam::DVec3;

/// Faces from triangles of (outline, vertex) pairs, through `index` (the mesh vertex of a pair).
fn cap_faces(
    tris: &[[(u32, u32); 3]],
    index: impl Fn((u32, u32)) -> u32,
    reversed: bool,
    faces: &mut Vec<Vec<u32>>,
) {
    for t in tris {
        let f = t.map(&index);
        if reversed {
            faces.push(vec![f[0], f[2], f[1]]);
        } else {
            faces.push(f.to_vec());
        }
    }
}

impl Extrusion {
    /// The mesh OpenSCAD 2021.01 makes (`extrudePolygon`): `slices` layers, each outline
    /// vertex scaled and turned linearly from bottom to top, each wall quad split along its
    /// shorter diagonal, the caps triangulated (no top when the top scale has a zero).
    pub fn mesh(&self) -> Mesh {
        let s = self.slices.max(1);
        let outlines = &self.region.outlines;
        let per: usize = outlines.iter().map(Vec::len).sum();
        let mut starts = Vec::with_capacity(outlines.len());
        let mut acc = 0u32;
        for o in outlines {
            starts.push(acc);
            acc += o.len() as u32;
        }
        let mut points = Vec::with_capacity(per * (s as usize + 1));
        for j in 0..=s {
            let f = f64::from(j) / f64::from(s);
            let rot = -self.twist * f;
            let (sn, cs) = (sin_degrees(rot), cos_degrees(rot));
            let sc = DVec2::ONE - (DVec2::ONE - self.scale) * f;
            for o in outlines {
                for p in o {
                    let r = DVec2::new(p.x * cs - p.y * sn, p.x * sn + p.y * cs);
                    points.push(DVec3::new(r.x * sc.x, r.y * sc.y, f));
                }
            }
        }
        let at = |j: u32, k: usize, i: usize| j * per as u32 + starts[k] + i as u32;
        let mut faces = Vec::new();
        // `add_slice`: the diagonal compared in the plane; equal ones (within 5e-6 of their
        // mean) split by the twist's direction and the outline's orientation; at a top scaled
        // to zero on an axis, the other diagonal.
        let any_zero = self.scale.x == 0.0 || self.scale.y == 0.0;
        let back_twist = self.twist <= 0.0;
        for j in 0..s {
            let top_zero = any_zero && j + 1 == s;
            for (k, o) in outlines.iter().enumerate() {
                let n = o.len();
                let positive = super::super::geom2d::signed_area(o) >= 0.0;
                let flip = !positive ^ back_twist;
                for i in 0..n {
                    let i1 = (i + 1) % n;
                    let (b0, b1) = (at(j, k, i), at(j, k, i1));
                    let (t0, t1) = (at(j + 1, k, i), at(j + 1, k, i1));
                    let p = |v: u32| points[v as usize];
                    let l1 = (p(b0) - p(t1)).truncate().length();
                    let l2 = (p(b1) - p(t0)).truncate().length();
                    let sign = if 2.0 * (l1 - l2).abs() * 1.0e5 > l1 + l2 {
                        if l1 < l2 { -1 } else { 1 }
                    } else {
                        0
                    };
                    let split_first = sign == -1 || (sign == 0 && !flip);
                    let tris = if split_first ^ top_zero {
                        [[b0, b1, t1], [b0, t1, t0]]
                    } else {
                        [[b0, b1, t0], [b1, t1, t0]]
                    };
                    for t in tris {
                        let (a, b, c) = (p(t[0]), p(t[1]), p(t[2]));
                        if (b - a).cross(c - a).length_squared() > 0.0 {
                            faces.push(t.to_vec());
                        }
                    }
                }
            }
        }
        let tris = triangulate(&self.region);
        cap_faces(
            &tris,
            |(k, i)| at(0, k as usize, i as usize),
            true,
            &mut faces,
        );
        if self.scale.x > 0.0 && self.scale.y > 0.0 {
            cap_faces(
                &tris,
                |(k, i)| at(s, k as usize, i as usize),
                false,
                &mut faces,
            );
        }
        // Only a top scaled to zero on an axis collapses distinct vertices onto one another.
        let top_collapses = self.scale.x == 0.0 || self.scale.y == 0.0;
        weld(Mesh { points, faces }, |p| top_collapses && p.z == 1.0)
    }
}

impl Revolution {
    /// The mesh OpenSCAD 2021.01 makes (`rotatePolygon`): `fragments` sections, rings at
    /// 180° + 360°·k/n for a full turn (2021.01 starts on −X), at angle·k/n otherwise with the
    /// outline as start and end caps.
    pub fn mesh(&self) -> Mesh {
        let n = self.fragments.max(1);
        let full = self.is_full();
        let outlines = &self.region.outlines;
        let per: usize = outlines.iter().map(Vec::len).sum();
        let rings = if full { n } else { n + 1 };
        let mut starts = Vec::with_capacity(outlines.len());
        let mut acc = 0u32;
        for o in outlines {
            starts.push(acc);
            acc += o.len() as u32;
        }
        let mut points = Vec::with_capacity(per * rings as usize);
        for k in 0..rings {
            let theta = if full {
                180.0 + 360.0 * f64::from(k) / f64::from(n)
            } else {
                self.angle * f64::from(k) / f64::from(n)
            };
            let (sn, cs) = (sin_degrees(theta), cos_degrees(theta));
            for o in outlines {
                for p in o {
                    points.push(DVec3::new(p.x * cs, p.x * sn, p.y));
                }
            }
        }
        let at = |r: u32, k: usize, i: usize| (r % rings) * per as u32 + starts[k] + i as u32;
        let mut faces = Vec::new();
        for r in 0..n {
            for (k, o) in outlines.iter().enumerate() {
                let m = o.len();
                for i in 0..m {
                    let i1 = (i + 1) % m;
                    let (a0, b0) = (at(r, k, i), at(r, k, i1));
                    let (a1, b1) = (at(r + 1, k, i), at(r + 1, k, i1));
                    let mut f = vec![a0, a1, b1, b0];
                    // A vertex on the axis is one point in every ring.
                    f.dedup_by(|x, y| points[*x as usize] == points[*y as usize]);
                    if f.len() > 1 && points[f[0] as usize] == points[*f.last().unwrap() as usize] {
                        f.pop();
                    }
                    if f.len() >= 3 {
                        faces.push(f);
                    }
                }
            }
        }
        if !full {
            let tris = triangulate(&self.region);
            cap_faces(
                &tris,
                |(k, i)| at(0, k as usize, i as usize),
                false,
                &mut faces,
            );
            cap_faces(
                &tris,
                |(k, i)| at(n, k as usize, i as usize),
                true,
                &mut faces,
            );
        }
        // A vertex on the axis is one point in every ring.
        weld(Mesh { points, faces }, |p| p.x == 0.0 && p.y == 0.0)
    }
}

/// One vertex for each position among the vertices `collapses` picks (a top scaled to zero, the
/// vertices of a revolution on its axis), faces through a vertex twice shortened, faces left
/// with fewer than three vertices dropped: the mesh is then closed where its surface is. Other
/// coincident vertices stay apart (outlines touching at a corner keep their own walls, so that
/// no edge has four faces).
fn weld(m: Mesh, collapses: impl Fn(DVec3) -> bool) -> Mesh {
    let mut index: std::collections::HashMap<[u64; 3], u32> = std::collections::HashMap::new();
    let mut points = Vec::with_capacity(m.points.len());
    let remap: Vec<u32> = m
        .points
        .iter()
        .map(|p| {
            if !collapses(*p) {
                points.push(*p);
                return (points.len() - 1) as u32;
            }
            // +0.0 and −0.0 are one position.
            let key = [p.x + 0.0, p.y + 0.0, p.z + 0.0].map(f64::to_bits);
            *index.entry(key).or_insert_with(|| {
                points.push(*p);
                (points.len() - 1) as u32
            })
        })
        .collect();
    let faces = m
        .faces
        .into_iter()
        .filter_map(|f| {
            let mut g: Vec<u32> = f.iter().map(|&v| remap[v as usize]).collect();
            g.dedup();
            while g.len() > 1 && g.first() == g.last() {
                g.pop();
            }
            let mut seen = g.clone();
            seen.sort_unstable();
            seen.dedup();
            (seen.len() >= 3 && seen.len() == g.len()).then_some(g)
        })
        .collect();
    Mesh { points, faces }
}
