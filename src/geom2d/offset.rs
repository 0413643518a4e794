//! `offset()` as OpenSCAD 2021.01 computes it with Clipper 6.2's `ClipperOffset`: each outline
//! is offset vertex by vertex on the 2⁻¹⁶ grid (round joins in OpenSCAD's arc steps, mitres with
//! the limit 10⁶ OpenSCAD passes, chamfers as Clipper's square joins), and the raw contours are
//! united under the positive rule, which removes the loops concave corners and shrinking leave.
//!
//! The per-vertex rules follow Clipper 6.2's documented behaviour (`DoRound`, `DoMiter`,
//! `DoSquare`); the union is `clipper2`'s.

use glam::DVec2;

use super::Region;
use super::clip::{SCALE, quantise, union_positive};
use crate::eval::builtins::cos_degrees;
use crate::eval::node::{Fragments, OffsetJoin};

/// Clipper 6.2's `Round`: to the nearest integer, halves away from zero.
fn round(v: f64) -> f64 {
    if v < 0.0 {
        (v - 0.5).trunc()
    } else {
        (v + 0.5).trunc()
    }
}

/// The unit normal of the edge a → b, to its right (outwards for a counter-clockwise outline).
fn unit_normal(a: DVec2, b: DVec2) -> DVec2 {
    let d = b - a;
    let len = d.length();
    if len == 0.0 {
        DVec2::ZERO
    } else {
        DVec2::new(d.y / len, -d.x / len)
    }
}

/// `offset(r | delta, chamfer)` of `region` (already the sanitized union of the children).
pub fn offset(region: &Region, join: OffsetJoin, amount: f64, frag: &Fragments) -> Region {
    if !amount.is_finite() {
        return Region::default();
    }
    let delta = amount * SCALE;
    if delta == 0.0 {
        return super::clip::sanitize(region);
    }
    // OpenSCAD's arc tolerance: the sagitta of its fragments of radius |r|.
    let n = frag.for_radius(amount.abs()).max(3);
    let arc_tol = amount.abs() * (1.0 - cos_degrees(180.0 / f64::from(n))) * SCALE;
    let y = if arc_tol <= 0.0 {
        0.25
    } else if arc_tol > delta.abs() * 0.25 {
        delta.abs() * 0.25
    } else {
        arc_tol
    };
    let mut steps = std::f64::consts::PI / (1.0 - y / delta.abs()).acos();
    if steps > delta.abs() * std::f64::consts::PI {
        steps = delta.abs() * std::f64::consts::PI;
    }
    let (mut sin_s, cos_s) = (2.0 * std::f64::consts::PI / steps).sin_cos();
    let steps_per_rad = steps / (2.0 * std::f64::consts::PI);
    if delta < 0.0 {
        sin_s = -sin_s;
    }
    let mut raw = Region::default();
    for o in &region.outlines {
        // On the grid, in integer units, without repeated points.
        let mut pts: Vec<DVec2> = o
            .iter()
            .map(|p| DVec2::new(quantise(p.x), quantise(p.y)) * SCALE)
            .collect();
        pts.dedup();
        while pts.len() > 1 && pts.first() == pts.last() {
            pts.pop();
        }
        if pts.len() < 3 {
            continue;
        }
        let m = pts.len();
        let normals: Vec<DVec2> = (0..m)
            .map(|j| unit_normal(pts[j], pts[(j + 1) % m]))
            .collect();
        let mut out: Vec<DVec2> = Vec::new();
        let mut add = |p: DVec2| out.push(DVec2::new(round(p.x), round(p.y)));
        for j in 0..m {
            let k = (j + m - 1) % m;
            let (nk, nj, p) = (normals[k], normals[j], pts[j]);
            let mut sin_a = nk.x * nj.y - nj.x * nk.y;
            let cos_a = nk.dot(nj);
            if (sin_a * delta).abs() < 1.0 {
                // Nearly straight on: one point (or, doubling back, the full join below).
                if cos_a > 0.0 {
                    add(p + nk * delta);
                    continue;
                }
            } else {
                sin_a = sin_a.clamp(-1.0, 1.0);
            }
            if sin_a * delta < 0.0 {
                // A concave corner: the loop through the vertex is removed by the union.
                add(p + nk * delta);
                add(p);
                add(p + nj * delta);
                continue;
            }
            match join {
                OffsetJoin::Miter => {
                    // The limit OpenSCAD passes (10⁶) never squares a corner off.
                    let r = 1.0 + nj.dot(nk);
                    let q = delta / r;
                    add(p + (nk + nj) * q);
                }
                OffsetJoin::Chamfer => {
                    let dx = (sin_a.atan2(cos_a) / 4.0).tan();
                    add(DVec2::new(
                        p.x + delta * (nk.x - nk.y * dx),
                        p.y + delta * (nk.y + nk.x * dx),
                    ));
                    add(DVec2::new(
                        p.x + delta * (nj.x + nj.y * dx),
                        p.y + delta * (nj.y - nj.x * dx),
                    ));
                }
                OffsetJoin::Round => {
                    let a = sin_a.atan2(cos_a);
                    let count = (round(steps_per_rad * a.abs()) as i64).max(1);
                    let (mut x, mut y) = (nk.x, nk.y);
                    for _ in 0..count {
                        add(DVec2::new(p.x + x * delta, p.y + y * delta));
                        let x2 = x;
                        x = x * cos_s - sin_s * y;
                        y = x2 * sin_s + y * cos_s;
                    }
                    add(p + nj * delta);
                }
            }
        }
        raw.outlines
            .push(out.into_iter().map(|p| p / SCALE).collect());
    }
    union_positive(&raw)
}
