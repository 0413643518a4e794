//! 2D booleans through Clipper, with OpenSCAD 2021.01's conventions: coordinates truncated to
//! multiples of 2⁻¹⁶ (`CLIPPER_SCALE`, `IntPoint(v · 65536)` truncates), the fill rules of each
//! operation, and outputs cleaned of near-duplicate and near-collinear vertices (Clipper's
//! `CleanPolygon` at 1.415 units of 2⁻¹⁶).
//!
//! The engine is the `clipper2` crate (Clipper2, the successor of the Clipper 6.2 OpenSCAD
//! 2021.01 bundles, and what current OpenSCAD uses): integer coordinates make the booleans
//! exact on the quantised input, as OpenSCAD's are.

use clipper2::{Clipper, FillRule, Path, Paths, PointScaler};
use glam::DVec2;

use super::Region;

/// OpenSCAD 2021.01's Clipper scale: 2¹⁶ integer units per model unit.
pub const SCALE: f64 = 65536.0;

/// The `clipper2` scaler of [`SCALE`]. Inputs are truncated onto the grid before they reach
/// it, so its rounding leaves them unchanged.
#[derive(Clone, Copy, Debug, Default, PartialEq, Hash)]
pub struct OpenscadScale;

impl PointScaler for OpenscadScale {
    const MULTIPLIER: f64 = SCALE;
}

/// A value on OpenSCAD's grid: `trunc(v · 2¹⁶) / 2¹⁶` (`ClipperLib::cInt` of a double truncates).
pub fn quantise(v: f64) -> f64 {
    let q = (v * SCALE).trunc();
    // Clipper's range (±2⁶² / 2¹⁶ units) is far beyond any model; clamp what is not finite.
    if q.is_finite() {
        q.clamp(-4.0e18, 4.0e18) / SCALE
    } else {
        0.0
    }
}

/// What Clipper applies to its operands.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Op {
    /// Everything in any operand.
    Union,
    /// The first operand minus the others.
    Difference,
    /// What the operands share.
    Intersection,
}

fn to_paths(outlines: &[Vec<DVec2>]) -> Paths<OpenscadScale> {
    let v: Vec<Path<OpenscadScale>> = outlines
        .iter()
        .filter(|o| o.len() >= 3)
        .map(|o| {
            let pts: Vec<(f64, f64)> = o.iter().map(|p| (quantise(p.x), quantise(p.y))).collect();
            Path::from(pts)
        })
        .collect();
    Paths::new(v)
}

fn from_paths(p: &Paths<OpenscadScale>) -> Region {
    let outlines = p
        .iter()
        .map(|path| {
            let pts: Vec<DVec2> = path.iter().map(|q| DVec2::new(q.x(), q.y())).collect();
            clean(pts)
        })
        .filter(|o| o.len() >= 3)
        .collect();
    Region { outlines }
}

/// Clipper's `CleanPolygon(distance = 1.415 units)`: drops vertices closer than that to the
/// previous one, and vertices within that distance of the segment joining their neighbours.
fn clean(mut pts: Vec<DVec2>) -> Vec<DVec2> {
    let d = 1.415 / SCALE;
    let d2 = d * d;
    let mut changed = true;
    while changed && pts.len() >= 3 {
        changed = false;
        let n = pts.len();
        let mut keep = vec![true; n];
        let mut i = 0;
        while i < n {
            let prev = (0..n)
                .map(|k| (i + n - 1 - k) % n)
                .find(|&k| keep[k] && k != i);
            let next = (1..n).map(|k| (i + k) % n).find(|&k| keep[k] && k != i);
            let (Some(pv), Some(nx)) = (prev, next) else {
                break;
            };
            let (a, p, b) = (pts[pv], pts[i], pts[nx]);
            let near_prev = p.distance_squared(a) <= d2;
            let ab = b - a;
            let len2 = ab.length_squared();
            let on_segment = if len2 > 0.0 {
                let cross = ab.perp_dot(p - a);
                cross * cross / len2 <= d2
            } else {
                true
            };
            if near_prev || on_segment {
                keep[i] = false;
                changed = true;
            }
            i += 1;
        }
        let kept: Vec<DVec2> = pts
            .iter()
            .zip(&keep)
            .filter(|(_, k)| **k)
            .map(|(p, _)| *p)
            .collect();
        pts = kept;
    }
    pts
}

/// `op` over `operands` (each a set of outlines), with fill rule `rule` for every operand, as
/// `ClipperUtils::apply` does: the first operand is the subject and the others are clips for
/// union and difference; intersection folds pairwise from the left.
pub fn apply(op: Op, operands: &[Region], rule: FillRule) -> Region {
    let Some((first, rest)) = operands.split_first() else {
        return Region::default();
    };
    match op {
        Op::Union | Op::Difference => {
            let clips: Vec<Vec<DVec2>> = rest.iter().flat_map(|r| r.outlines.clone()).collect();
            let subject = to_paths(&first.outlines);
            let clip = to_paths(&clips);
            let c = Clipper::new().add_subject(subject).add_clip(clip);
            let r = match op {
                Op::Union => c.union(rule),
                _ => c.difference(rule),
            };
            r.map(|p| from_paths(&p)).unwrap_or_default()
        }
        Op::Intersection => {
            let mut acc = first.clone();
            for r in rest {
                let c = Clipper::new()
                    .add_subject(to_paths(&acc.outlines))
                    .add_clip(to_paths(&r.outlines));
                acc = c
                    .intersect(rule)
                    .map(|p| from_paths(&p))
                    .unwrap_or_default();
            }
            acc
        }
    }
}

/// OpenSCAD's `ClipperUtils::sanitize`: the outlines united under the even-odd rule (path order
/// and winding do not matter; overlaps cancel), giving outer outlines counter-clockwise and
/// holes clockwise.
pub fn sanitize(r: &Region) -> Region {
    apply(Op::Union, std::slice::from_ref(r), FillRule::EvenOdd)
}

/// The union of raw outlines under the positive rule (what an offset's raw contours become).
pub fn union_positive(r: &Region) -> Region {
    apply(Op::Union, std::slice::from_ref(r), FillRule::Positive)
}

/// `minkowski()` of 2D children, as 2021.01's `ClipperUtils::applyMinkowski`: folded left over
/// the operands, each pair of outlines convolved (Clipper's `MinkowskiSum` of closed paths), plus
/// each outline of one operand moved by the first point of each positive outline of the other,
/// all united under the non-zero rule.
pub fn minkowski(operands: &[Region]) -> Region {
    let Some((first, rest)) = operands.split_first() else {
        return Region::default();
    };
    let mut acc = first.clone();
    for b in rest {
        if b.is_empty() {
            continue;
        }
        if acc.is_empty() {
            acc = b.clone();
            continue;
        }
        let mut parts: Vec<Vec<DVec2>> = Vec::new();
        let (pa, pb) = (to_paths(&acc.outlines), to_paths(&b.outlines));
        for x in pa.iter() {
            for y in pb.iter() {
                parts.extend(from_paths(&x.minkowski_sum(y.clone(), true)).outlines);
            }
        }
        for (one, other) in [(&acc, b), (b, &acc)] {
            for o in other
                .outlines
                .iter()
                .filter(|o| super::signed_area(o) > 0.0)
            {
                parts.extend(
                    one.outlines
                        .iter()
                        .map(|p| p.iter().map(|&q| q + o[0]).collect::<Vec<DVec2>>()),
                );
            }
        }
        acc = apply(Op::Union, &[Region { outlines: parts }], FillRule::NonZero);
    }
    acc
}

/// Re-exported fill rules for the callers.
pub use clipper2::FillRule as Fill;
