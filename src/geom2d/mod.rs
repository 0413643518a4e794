//! The 2D stage: the geometry OpenSCAD computes in the plane before anything is extruded.
//!
//! [`Region`] is a 2D shape as OpenSCAD's sanitized `Polygon2d`: closed outlines under the
//! non-zero rule, outer ones counter-clockwise and holes clockwise. The stage turns a 2D subtree
//! of the evaluated node tree (`circle`, `square`, `polygon`, `text`, `import` of DXF and SVG,
//! 2D transforms, `union`/`difference`/`intersection`, `offset`) into one region, with
//! OpenSCAD 2021.01's fragment counts, its Clipper quantisation (2⁻¹⁶ units, truncated) and its
//! fill rules. The CSG stage extrudes regions into prisms and solids of revolution.

pub mod clip;
pub mod offset;
pub mod text;
pub mod tree;

use glam::DVec2;

/// A 2D shape: closed outlines (the last point joins the first), filled by the non-zero rule.
/// Outer outlines run counter-clockwise and holes clockwise once the region has been through
/// a boolean.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Region {
    /// The outlines.
    pub outlines: Vec<Vec<DVec2>>,
}

impl Region {
    /// Whether the region has no outline.
    pub fn is_empty(&self) -> bool {
        self.outlines.is_empty()
    }

    /// The signed area (positive for counter-clockwise outlines, holes subtracting).
    pub fn area(&self) -> f64 {
        self.outlines.iter().map(|o| signed_area(o)).sum()
    }
}

/// The signed area of one closed outline (positive when counter-clockwise).
pub fn signed_area(o: &[DVec2]) -> f64 {
    let n = o.len();
    (0..n)
        .map(|i| {
            let (a, b) = (o[i], o[(i + 1) % n]);
            a.x * b.y - a.y * b.x
        })
        .sum::<f64>()
        / 2.0
}

/// Whether `p` lies inside the closed outline `o` (even-odd crossing test; points on the
/// boundary fall either way).
pub fn point_in_outline(p: DVec2, o: &[DVec2]) -> bool {
    let mut inside = false;
    let n = o.len();
    for i in 0..n {
        let (a, b) = (o[i], o[(i + 1) % n]);
        if (a.y > p.y) != (b.y > p.y) {
            let x = a.x + (p.y - a.y) * (b.x - a.x) / (b.y - a.y);
            if x > p.x {
                inside = !inside;
            }
        }
    }
    inside
}

/// Triangles covering `region` (a sanitized one: outer outlines counter-clockwise, holes
/// clockwise), as triples of (outline, vertex) indices, counter-clockwise. Each hole goes with
/// the smallest outer outline holding it; earcut then triangulates each outer with its holes.
pub fn triangulate(region: &Region) -> Vec<[(u32, u32); 3]> {
    let outlines = &region.outlines;
    let areas: Vec<f64> = outlines.iter().map(|o| signed_area(o)).collect();
    let mut holes_of: Vec<Vec<usize>> = vec![Vec::new(); outlines.len()];
    for (h, o) in outlines.iter().enumerate() {
        if areas[h] >= 0.0 || o.is_empty() {
            continue;
        }
        // Any vertex of the hole tells which outer holds it: outlines of a sanitized region
        // do not cross.
        let probe = o[0];
        let owner = (0..outlines.len())
            .filter(|&k| areas[k] > 0.0 && point_in_outline(probe, &outlines[k]))
            .min_by(|&a, &b| areas[a].total_cmp(&areas[b]));
        if let Some(k) = owner {
            holes_of[k].push(h);
        }
    }
    let mut out = Vec::new();
    let mut ear = earcut::Earcut::new();
    let mut idx: Vec<u32> = Vec::new();
    for (k, o) in outlines.iter().enumerate() {
        if areas[k] <= 0.0 || o.len() < 3 {
            continue;
        }
        let mut map: Vec<(u32, u32)> = (0..o.len() as u32).map(|i| (k as u32, i)).collect();
        let mut flat: Vec<[f64; 2]> = o.iter().map(|p| [p.x, p.y]).collect();
        let mut starts: Vec<u32> = Vec::new();
        for &h in &holes_of[k] {
            starts.push(flat.len() as u32);
            let hole = &outlines[h];
            flat.extend(hole.iter().map(|p| [p.x, p.y]));
            map.extend((0..hole.len() as u32).map(|i| (h as u32, i)));
        }
        idx.clear();
        ear.earcut(flat.iter().copied(), &starts, &mut idx);
        for t in idx.chunks_exact(3) {
            let tri = [map[t[0] as usize], map[t[1] as usize], map[t[2] as usize]];
            // earcut's winding follows the input's; make each triangle counter-clockwise.
            let p = |v: (u32, u32)| outlines[v.0 as usize][v.1 as usize];
            let (a, b, c) = (p(tri[0]), p(tri[1]), p(tri[2]));
            if (b - a).perp_dot(c - a) < 0.0 {
                out.push([tri[0], tri[2], tri[1]]);
            } else {
                out.push(tri);
            }
        }
    }
    split_t_junctions(region, &mut out);
    out
}

/// Makes every outline edge an edge of the triangulation: earcut may leave an outline vertex
/// in the middle of a triangle's edge (where a hole's edge lies on the line of outer vertices),
/// which covers the right area but leaves a mesh built on it open. Each such triangle is split
/// at the vertex; only the triangles along missing edges are looked at.
fn split_t_junctions(region: &Region, tris: &mut Vec<[(u32, u32); 3]>) {
    let p = |v: (u32, u32)| region.outlines[v.0 as usize][v.1 as usize];
    // The vertex strictly inside edge x → y, if `v` is one.
    let inside = |x: (u32, u32), y: (u32, u32), v: (u32, u32)| {
        let (a, b, q) = (p(x), p(y), p(v));
        if v == x || v == y || q == a || q == b || (b - a).perp_dot(q - a) != 0.0 {
            return false;
        }
        let t = (q - a).dot(b - a);
        t > 0.0 && t < (b - a).length_squared()
    };
    for _round in 0..64 {
        let edges: std::collections::HashSet<((u32, u32), (u32, u32))> = tris
            .iter()
            .flat_map(|t| (0..3).map(move |i| (t[i], t[(i + 1) % 3])))
            .collect();
        let mut missing = Vec::new();
        for (k, o) in region.outlines.iter().enumerate() {
            let n = o.len() as u32;
            if signed_area(o) == 0.0 {
                continue;
            }
            for i in 0..n {
                let e = ((k as u32, i), (k as u32, (i + 1) % n));
                if !edges.contains(&e) {
                    missing.push(e);
                }
            }
        }
        if missing.is_empty() {
            return;
        }
        let mut split = false;
        for (a, b) in missing {
            for v in [a, b] {
                let hit = tris.iter().enumerate().find_map(|(ti, t)| {
                    (0..3).find_map(|i| inside(t[i], t[(i + 1) % 3], v).then_some((ti, i)))
                });
                if let Some((ti, i)) = hit {
                    let t = tris[ti];
                    let (x, y, c) = (t[i], t[(i + 1) % 3], t[(i + 2) % 3]);
                    tris[ti] = [x, v, c];
                    tris.push([v, y, c]);
                    split = true;
                }
            }
        }
        if !split {
            return;
        }
    }
}
