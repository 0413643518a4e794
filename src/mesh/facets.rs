//! OpenSCAD 2021.01's polygon meshes of the round primitives (`primitives.cc`): the sphere's
//! rings and the frustum's polygons, each in the tree's canonical local frame, and the
//! polygon helpers they share with the renderer.

use glam::DVec3;

use super::Mesh;

/// OpenSCAD's polygonal unit sphere for `fragments` as an indexed mesh: `(fragments + 1) / 2`
/// rings of `fragments` points at polar angles `180 (i + 0.5) / rings`, closed by two ring
/// caps. Faces are counter-clockwise seen from outside; a face's index is its face id (the top
/// cap 0, the band quads, the bottom cap last).
pub fn faceted_sphere_mesh(fragments: u32) -> Mesh {
    let n = fragments.max(3);
    let rings = n.div_ceil(2);
    let mut points = Vec::with_capacity((rings * n) as usize);
    for i in 0..rings {
        let phi = 180.0 * (i as f64 + 0.5) / rings as f64;
        let (s, c) = sin_cos_deg(phi);
        for j in 0..n {
            let (sj, cj) = sin_cos_deg(360.0 * j as f64 / n as f64);
            points.push(DVec3::new(s * cj, s * sj, c));
        }
    }
    let at = |ring: u32, j: u32| ring * n + j % n;
    let mut faces = vec![(0..n).map(|j| at(0, j)).collect::<Vec<u32>>()];
    for r in 0..rings - 1 {
        for j in 0..n {
            faces.push(vec![at(r, j), at(r, j + 1), at(r + 1, j + 1), at(r + 1, j)]);
        }
    }
    faces.push((0..n).map(|j| at(rings - 1, j)).collect());
    outward(Mesh { points, faces }, DVec3::ZERO)
}

/// OpenSCAD's polygonal frustum as an indexed mesh: `fragments`-gons at angles
/// `360 i / fragments` at z = 0 (radius `r_bottom`) and z = 1 (radius `r_top`); a zero radius
/// is an apex point. Faces counter-clockwise from outside, face id = index: the sides, then
/// the bottom cap, then the top cap (a cap of radius 0 does not exist).
pub fn faceted_frustum_mesh(r_bottom: f64, r_top: f64, fragments: u32) -> Mesh {
    let n = fragments.max(3);
    let mut points = Vec::new();
    let mut circle = |r: f64, z: f64| -> Vec<u32> {
        if r > 0.0 {
            (0..n)
                .map(|j| {
                    let (s, c) = sin_cos_deg(360.0 * j as f64 / n as f64);
                    points.push(DVec3::new(r * c, r * s, z));
                    points.len() as u32 - 1
                })
                .collect()
        } else {
            points.push(DVec3::new(0.0, 0.0, z));
            vec![points.len() as u32 - 1; n as usize]
        }
    };
    let (bot, top) = (circle(r_bottom, 0.0), circle(r_top, 1.0));
    let mut faces = Vec::with_capacity(n as usize + 2);
    for j in 0..n as usize {
        let k = (j + 1) % n as usize;
        let mut f = vec![bot[j]];
        if r_bottom > 0.0 {
            f.push(bot[k]);
        }
        f.push(top[k]);
        if r_top > 0.0 {
            f.push(top[j]);
        }
        faces.push(f);
    }
    if r_bottom > 0.0 {
        faces.push(bot);
    }
    if r_top > 0.0 {
        faces.push(top);
    }
    outward(Mesh { points, faces }, DVec3::new(0.0, 0.0, 0.5))
}

/// Turns every face of a mesh that is convex about `centre` to run counter-clockwise seen from
/// outside.
pub fn outward(mut m: Mesh, centre: DVec3) -> Mesh {
    for f in &mut m.faces {
        let c = f.iter().map(|&i| m.points[i as usize]).sum::<DVec3>() / f.len() as f64;
        if newell(&m.points, f).dot(c - centre) < 0.0 {
            f.reverse();
        }
    }
    m
}

/// The unit cube [0, 1]³ as six quads, counter-clockwise seen from outside.
pub fn cube_mesh() -> Mesh {
    let points = (0..8)
        .map(|i| DVec3::new((i & 1) as f64, ((i >> 1) & 1) as f64, ((i >> 2) & 1) as f64))
        .collect();
    let faces = vec![
        vec![0, 2, 3, 1],
        vec![4, 5, 7, 6],
        vec![0, 1, 5, 4],
        vec![2, 6, 7, 3],
        vec![0, 4, 6, 2],
        vec![1, 3, 7, 5],
    ];
    outward(Mesh { points, faces }, DVec3::splat(0.5))
}

/// Newell's normal of a polygon (length = twice its area), zero if degenerate.
pub fn newell(points: &[DVec3], face: &[u32]) -> DVec3 {
    let mut n = DVec3::ZERO;
    for (i, &a) in face.iter().enumerate() {
        let p = points[a as usize];
        let q = points[face[(i + 1) % face.len()] as usize];
        n += DVec3::new(
            (p.y - q.y) * (p.z + q.z),
            (p.z - q.z) * (p.x + q.x),
            (p.x - q.x) * (p.y + q.y),
        );
    }
    n
}

/// Sine and cosine of an angle in degrees, exact at multiples of 90° as OpenSCAD's
/// `sin_degrees`/`cos_degrees` are.
fn sin_cos_deg(a: f64) -> (f64, f64) {
    let r = a.rem_euclid(360.0);
    if r % 90.0 == 0.0 {
        match (r / 90.0) as u32 {
            0 => (0.0, 1.0),
            1 => (1.0, 0.0),
            2 => (0.0, -1.0),
            _ => (-1.0, 0.0),
        }
    } else {
        r.to_radians().sin_cos()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn meshes_are_closed_and_outward() {
        assert!((cube_mesh().volume() - 1.0).abs() < 1e-12);
        // A 4-gon prism of circumradius 1: a square of side sqrt 2, height 1.
        assert!((faceted_frustum_mesh(1.0, 1.0, 4).volume() - 2.0).abs() < 1e-12);
        // A cone: a third of the prism.
        assert!((faceted_frustum_mesh(1.0, 0.0, 4).volume() - 2.0 / 3.0).abs() < 1e-12);
        let s = faceted_sphere_mesh(60).volume();
        assert!(
            s > 0.98 * 4.0 / 3.0 * std::f64::consts::PI && s < 4.0 / 3.0 * std::f64::consts::PI
        );
    }
}
