//! The exact solid of revolution: a [`Revolution`]'s region (x: the distance r from the Z
//! axis, y: the height z) swept about the Z axis, a partial sweep cut by its wedge.
//!
//! A point of the ray lies in the solid iff its image `(r(t), z(t))` in the half-plane lies in
//! the region. For a ray that is not horizontal, z is linear in t, so the image is the graph
//! `r = R(z)` of `R(z)² = x(t)² + y(t)²` (a branch of a hyperbola, or a vertical line) and the
//! winding number along it changes exactly where it crosses an edge. Each edge sweeps a cone
//! frustum, a cylinder (`r(z)` linear over the edge's z-range: a quadratic in t) or an annulus
//! (a horizontal edge: a plane z = const). Which crossings count is decided by a side rule that
//! is the same for both edges at a vertex: a vertex is on the curve's left when
//! `r_v² − R(z_v)² ≤ 0` (0 counting as left, so that the axis, r = 0, lies inside the solid
//! for a ray along it), and an edge crosses the curve an odd number of times iff its ends are
//! on different sides; the quadratic's roots inside the edge are kept, with one added or
//! dropped where rounding disagrees with the side rule. A horizontal ray's image runs along
//! z = const from r = ∞ in to its least radius and back out: the crossings of that line, met
//! twice.
//!
//! A partial sweep is the full solid intersected with the wedge `0 ≤ θ ≤ angle`: two
//! half-spaces through the axis, intersected for `angle ≤ 180°` and united otherwise (the
//! complement of a convex wedge); their planes are the caps.
//!
//! Face ids: the surface swept by edge `i` is `i`; the start cap's (θ = 0) piece on cap
//! triangle `j` is `edges + j`, the end cap's `edges + triangles + j`.

use std::sync::Arc;

use glam::{DVec2, DVec3};
use smallvec::SmallVec;

use super::beam::{Beam, BeamKind};
use super::outline::Outline;
use super::prism::hit;
use super::span::{Span, Spans, intersection2, union2};
use crate::csg::Revolution;
use crate::eval::builtins::{cos_degrees, sin_degrees};

/// A solid of revolution, prepared for intersection.
#[derive(Clone, Debug)]
pub struct Revolve {
    /// The outline in the (r, z) half-plane.
    pub outline: Outline,
    /// Degrees swept; 360 or more is a full turn.
    pub angle: f64,
    /// The outward normal of the end cap (θ = angle): `(−sin, cos, 0)`.
    pub end_normal: DVec3,
    /// The largest radius.
    pub r_max: f64,
    /// The smallest radius of the outline: the solid holds no point nearer the axis (a ring's
    /// hole, a cup's rim).
    pub r_min: f64,
    /// The height range.
    pub z_range: (f64, f64),
    /// Triangles whose union holds the whole surface (for culling): see
    /// [`super::extruded::revolution_shell`].
    pub shell: Option<Arc<super::intersect::TriMesh>>,
}

#[derive(Clone, Copy, Debug)]
struct Cross {
    t: f64,
    sign: i32,
    edge: u32,
}

impl Revolve {
    /// The solid of `r`.
    pub fn new(r: &Revolution) -> Revolve {
        let outline = Outline::new(&r.region);
        let a = r.angle.min(360.0);
        let (sn, cs) = (sin_degrees(a), cos_degrees(a));
        let (r_min, r_max) = outline
            .verts
            .iter()
            .map(|v| v.x.max(0.0))
            .fold((f64::INFINITY, 0.0f64), |(lo, hi), x| (lo.min(x), hi.max(x)));
        let z_range = (outline.lo.y, outline.hi.y);
        Revolve {
            outline,
            angle: r.angle,
            end_normal: DVec3::new(-sn, cs, 0.0),
            r_max,
            r_min: if r_min.is_finite() { r_min } else { 0.0 },
            z_range,
            shell: None,
        }
    }

    /// Whether the sweep is a full turn.
    pub fn is_full(&self) -> bool {
        self.angle >= 360.0
    }

    /// Whether face `face` is flat: the caps and the annuli of horizontal edges.
    pub fn face_is_planar(&self, face: u32) -> bool {
        match self.outline.edges.get(face as usize) {
            Some(&(a, b)) => self.outline.verts[a as usize].y == self.outline.verts[b as usize].y,
            None => true,
        }
    }

    /// The circles bounding face `face` (for a swept edge: its ends' `(r, z)`).
    pub fn face_circles(&self, face: u32) -> Option<[DVec2; 2]> {
        let &(a, b) = self.outline.edges.get(face as usize)?;
        Some([self.outline.verts[a as usize], self.outline.verts[b as usize]])
    }

    /// The spans of the line `o + t·d` (local frame), local normals, appended to `out`.
    pub fn spans<E: Extend<Span>>(&self, o: DVec3, d: DVec3, prim: u32, out: &mut E) {
        if self.outline.is_empty() || !(self.r_max > 0.0) {
            return;
        }
        let full = self.full_spans(o, d, prim);
        if full.is_empty() {
            return;
        }
        if self.is_full() {
            out.extend(full);
            return;
        }
        let n0 = DVec3::new(0.0, -1.0, 0.0);
        let n1 = self.end_normal;
        let e = self.outline.edges.len() as u32;
        let nt = self.outline.tri_count();
        let h0 = half_space(o, d, n0, prim, u32::MAX);
        let h1 = half_space(o, d, n1, prim, u32::MAX - 1);
        let wedge = if self.angle <= 180.0 {
            intersection2(&h0, &h1)
        } else {
            union2(&h0, &h1)
        };
        let mut cut = intersection2(&full, &wedge);
        for sp in cut.iter_mut() {
            for h in [&mut sp.enter, &mut sp.exit] {
                if h.face >= u32::MAX - 1 {
                    let p = o + d * h.t;
                    let (axis, base) = if h.face == u32::MAX {
                        (DVec2::X, e)
                    } else {
                        (DVec2::new(n1.y, -n1.x), e + nt)
                    };
                    let r = p.truncate().dot(axis);
                    h.face = base + self.outline.triangle_at(DVec2::new(r, p.z));
                }
            }
        }
        out.extend(cut.into_iter().filter(|s| {
            s.enter.t < s.exit.t && s.enter.t.is_finite() && s.exit.t.is_finite()
        }));
    }

    /// The spans of the full solid of revolution.
    fn full_spans(&self, o: DVec3, d: DVec3, prim: u32) -> Spans {
        let mut xs: SmallVec<[Cross; 16]> = SmallVec::new();
        let verts = &self.outline.verts;
        let a = d.x * d.x + d.y * d.y;
        // Quick reject: the bounding cylinder, and the hole (a line through a ring).
        if !self.meets_cylinder(o, d, a) || self.line_in_hole(o, d) {
            return Spans::new();
        }
        if d.z == 0.0 {
            // Horizontal: the line z = o.z in the half-plane, from r = ∞ in to r_min and out.
            let h = o.z;
            let tm = -(o.x * d.x + o.y * d.y) / a;
            let pm = o + d * tm;
            let rm2 = pm.x * pm.x + pm.y * pm.y;
            for (i, &(ia, ib)) in self.outline.edges.iter().enumerate() {
                let (p, q) = (verts[ia as usize], verts[ib as usize]);
                let (up_p, up_q) = (p.y - h >= 0.0, q.y - h >= 0.0);
                if up_p == up_q {
                    continue;
                }
                let w = ((h - p.y) / (q.y - p.y)).clamp(0.0, 1.0);
                let rx = p.x + (q.x - p.x) * w;
                if !(rx * rx > rm2) {
                    continue;
                }
                let delta = ((rx * rx - rm2) / a).sqrt();
                // Along +r an upward edge is left (the region on its left, at smaller r).
                let sign = if up_p { 1 } else { -1 };
                let edge = i as u32;
                xs.push(Cross {
                    t: tm - delta,
                    sign: -sign,
                    edge,
                });
                xs.push(Cross {
                    t: tm + delta,
                    sign,
                    edge,
                });
            }
        } else {
            // The side of each vertex: r_v² − R(z_v)² ≤ 0 is the curve's left.
            let tv: SmallVec<[f64; 64]> = verts.iter().map(|v| (v.y - o.z) / d.z).collect();
            let left: SmallVec<[bool; 64]> = verts
                .iter()
                .zip(&tv)
                .map(|(v, &t)| {
                    let p = o + d * t;
                    v.x * v.x - (p.x * p.x + p.y * p.y) <= 0.0
                })
                .collect();
            let up = d.z > 0.0;
            for (i, &(ia, ib)) in self.outline.edges.iter().enumerate() {
                let (ia, ib) = (ia as usize, ib as usize);
                let (p, q) = (verts[ia], verts[ib]);
                let (lp, lq) = (left[ia], left[ib]);
                let odd = lp != lq;
                let edge = i as u32;
                // Entering where the edge goes from the curve's left to its right (going up).
                let dir = |l2r: bool| if l2r == up { 1 } else { -1 };
                if p.y == q.y {
                    if odd {
                        xs.push(Cross {
                            t: tv[ia],
                            sign: dir(lp),
                            edge,
                        });
                    }
                    continue;
                }
                edge_roots(o, d, a, p, q, tv[ia], tv[ib], lp, odd, |t, l2r| {
                    xs.push(Cross {
                        t,
                        sign: dir(l2r),
                        edge,
                    })
                });
            }
        }
        xs.sort_unstable_by(|x, y| x.t.total_cmp(&y.t).then(x.edge.cmp(&y.edge)));
        let mut out = Spans::new();
        let mut w = 0i32;
        let mut enter: Option<super::ray::Hit> = None;
        for c in &xs {
            let w1 = w + c.sign;
            if (w == 0) != (w1 == 0) && c.t.is_finite() {
                let entering = w == 0;
                let mut n = self.normal(o + d * c.t, c.edge);
                if (n.dot(d) > 0.0) == entering {
                    n = -n;
                }
                let h = hit(c.t, prim, c.edge, n);
                if entering {
                    enter = Some(h);
                } else if let Some(e) = enter.take()
                    && e.t < h.t
                {
                    match out.last_mut() {
                        Some(l) if l.exit.t >= e.t => l.exit = h,
                        _ => out.push(Span { enter: e, exit: h }),
                    }
                }
            }
            w = w1;
        }
        out
    }

    /// [`Revolve::full_spans`] without the hole's quick reject (for the tests).
    #[cfg(test)]
    fn full_spans_unculled(&self, o: DVec3, d: DVec3) -> Spans {
        let mut me = self.clone();
        me.r_min = 0.0;
        me.full_spans(o, d, 0)
    }

    /// Whether the points `pts` lie nearer the axis than the solid does (inside its hole), with a
    /// margin: then so does their convex hull (the cylinder of radius `r_min` is convex).
    fn in_hole(&self, pts: &[DVec3]) -> bool {
        let r = self.r_min * (1.0 - 1e-9);
        r > 0.0 && pts.iter().all(|p| p.x * p.x + p.y * p.y < r * r)
    }

    /// Whether the line `o + t·d` passes the solid's height range inside its hole: its distance
    /// to the axis is convex along the line, so its two points on the range's planes tell.
    fn line_in_hole(&self, o: DVec3, d: DVec3) -> bool {
        if !(self.r_min > 0.0) || d.z == 0.0 {
            return false;
        }
        let (z0, z1) = self.z_range;
        let at = |z: f64| o + d * ((z - o.z) / d.z);
        self.in_hole(&[at(z0), at(z1)])
    }

    /// Whether the beam `b` (local frame) passes the solid's height range inside its hole, so
    /// that it misses the solid: the part of the beam between the range's planes is the hull
    /// of its edges' points on them, when every edge crosses both planes forwards (`false`
    /// when that cannot be told so simply).
    pub fn beam_in_hole(&self, b: &Beam) -> bool {
        if !(self.r_min > 0.0) {
            return false;
        }
        let (z0, z1) = self.z_range;
        let mut pts: SmallVec<[DVec3; 8]> = SmallVec::new();
        let mut edge = |o: DVec3, d: DVec3, forwards: bool| {
            if d.z == 0.0 {
                return false;
            }
            for z in [z0, z1] {
                let t = (z - o.z) / d.z;
                if forwards && !(t >= 0.0) {
                    return false;
                }
                pts.push(o + d * t);
            }
            true
        };
        let ok = match b.kind {
            BeamKind::Pyramid { apex, edges } => {
                !(z0..=z1).contains(&apex.z) && edges.iter().all(|&e| edge(apex, e, true))
            }
            BeamKind::Prism { corners, dir } => corners.iter().all(|&c| edge(c, dir, false)),
            BeamKind::HalfPrism { corners, dir } => corners
                .iter()
                .all(|&c| !(z0..=z1).contains(&c.z) && edge(c, dir, true)),
            _ => false,
        };
        ok && self.in_hole(&pts)
    }

    /// Whether the line may meet the cylinder `r ≤ r_max`, `z` in the outline's range.
    fn meets_cylinder(&self, o: DVec3, d: DVec3, a: f64) -> bool {
        let (z0, z1) = self.z_range;
        let pad = 1e-9 * (self.r_max + z1.abs().max(z0.abs()));
        let (mut lo, mut hi) = (f64::NEG_INFINITY, f64::INFINITY);
        if d.z == 0.0 {
            if o.z < z0 - pad || o.z > z1 + pad {
                return false;
            }
        } else {
            let (ta, tb) = ((z0 - pad - o.z) / d.z, (z1 + pad - o.z) / d.z);
            (lo, hi) = (ta.min(tb), ta.max(tb));
        }
        if a > 0.0 {
            let tm = -(o.x * d.x + o.y * d.y) / a;
            let pm = o + d * tm;
            let r = self.r_max + pad;
            let h2 = r * r - (pm.x * pm.x + pm.y * pm.y);
            if !(h2 >= 0.0) {
                return false;
            }
            let s = (h2 / a).sqrt();
            lo = lo.max(tm - s);
            hi = hi.min(tm + s);
        } else if o.x * o.x + o.y * o.y > (self.r_max + pad).powi(2) {
            return false;
        }
        lo <= hi
    }

    /// The outward normal (unnormalised) of edge `edge`'s surface at `p`:
    /// `Δz·(x, y)/r − Δr·ẑ` for the edge's `(Δr, Δz)`.
    fn normal(&self, p: DVec3, edge: u32) -> DVec3 {
        let (a, b) = self.outline.edges[edge as usize];
        let e = self.outline.verts[b as usize] - self.outline.verts[a as usize];
        let r = p.truncate().length();
        let radial = if r > 0.0 {
            p.truncate() / r
        } else {
            DVec2::ZERO
        };
        let n = DVec3::new(e.y * radial.x, e.y * radial.y, -e.x);
        if n.length_squared() > 0.0 {
            n
        } else {
            DVec3::Z
        }
    }
}

/// The crossings of the ray's image with the non-horizontal edge p → q (`tp`, `tq`: where the
/// ray is at their heights; `lp`: p on the curve's left; `odd`: the ends on different sides),
/// each reported as `(t, from left to right along p → q)`.
#[allow(clippy::too_many_arguments)]
fn edge_roots(
    o: DVec3,
    d: DVec3,
    a: f64,
    p: DVec2,
    q: DVec2,
    tp: f64,
    tq: f64,
    lp: bool,
    odd: bool,
    mut report: impl FnMut(f64, bool),
) {
    // τ = t − tp: r_ray² = |P + τ d_xy|², r_edge = p.r + m·d.z·τ.
    let m = (q.x - p.x) / (q.y - p.y);
    let pp = o + d * tp;
    let w1 = m * d.z;
    let qa = a - w1 * w1;
    let qb = pp.x * d.x + pp.y * d.y - p.x * w1;
    let qc = pp.x * pp.x + pp.y * pp.y - p.x * p.x;
    let span = tq - tp;
    let (lo, hi) = if span > 0.0 { (0.0, span) } else { (span, 0.0) };
    // The real roots (sorted) with q' at each: −sign(qa) at the first, +sign(qa) at the second.
    let mut roots: SmallVec<[(f64, f64); 2]> = SmallVec::new();
    if qa == 0.0 {
        if qb != 0.0 {
            roots.push((-qc / (2.0 * qb), qb));
        }
    } else {
        let disc = qb * qb - qa * qc;
        if disc >= 0.0 {
            let sq = disc.sqrt();
            let k = -(qb + sq.copysign(qb));
            let (mut r0, mut r1) = if k != 0.0 {
                (k / qa, qc / k)
            } else {
                (0.0, 0.0)
            };
            if r0 > r1 {
                std::mem::swap(&mut r0, &mut r1);
            }
            roots.push((r0, -qa));
            roots.push((r1, qa));
        }
    }
    // f = r_edge² − r_ray² = −q grows along p → q (left to right) where q'·span < 0.
    let l2r = |slope: f64| slope * span < 0.0;
    let inside: SmallVec<[(f64, f64); 2]> = roots
        .iter()
        .copied()
        .filter(|&(r, _)| r > lo && r < hi)
        .collect();
    if odd {
        // Exactly one crossing, its direction from the sides.
        let tau = match inside.len() {
            1 => inside[0].0,
            2 => {
                // Keep the one further from the ends.
                let dist = |r: f64| (r - lo).min(hi - r);
                if dist(inside[0].0) >= dist(inside[1].0) {
                    inside[0].0
                } else {
                    inside[1].0
                }
            }
            _ => roots
                .iter()
                .map(|&(r, _)| r.clamp(lo, hi))
                .min_by(|x, y| {
                    let dx = (x - lo).min(hi - x);
                    let dy = (y - lo).min(hi - y);
                    dx.total_cmp(&dy)
                })
                .unwrap_or(if qc.abs() <= (qc + span * (2.0 * qb + qa * span)).abs() {
                    0.0
                } else {
                    span
                }),
        };
        report(tp + tau, lp);
    } else if inside.len() == 2 {
        for (r, slope) in inside {
            report(tp + r, l2r(slope));
        }
    }
}

/// The half-space `n · x ≤ 0` along the line, as spans (ends possibly infinite) whose bounding
/// hits have face `face` and normal `n`.
fn half_space(o: DVec3, d: DVec3, n: DVec3, prim: u32, face: u32) -> Spans {
    let mut s = Spans::new();
    let (num, den) = (-n.dot(o), n.dot(d));
    let inf = f64::INFINITY;
    let h = |t: f64| hit(t, prim, face, n);
    if den == 0.0 {
        if num >= 0.0 {
            s.push(Span {
                enter: h(-inf),
                exit: h(inf),
            });
        }
        return s;
    }
    let t = num / den;
    if !t.is_finite() {
        return s;
    }
    s.push(if den > 0.0 {
        Span {
            enter: h(-inf),
            exit: h(t),
        }
    } else {
        Span {
            enter: h(t),
            exit: h(inf),
        }
    });
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geom2d::Region;

    /// A ring: a 24-gon of radius 1.5 at r = 10 swept a full turn, and a half turn of it.
    fn rings() -> [Revolve; 2] {
        let circle: Vec<DVec2> = (0..24)
            .map(|i| {
                let a = i as f64 * std::f64::consts::TAU / 24.0;
                DVec2::new(10.0 + 1.5 * a.cos(), 1.5 * a.sin())
            })
            .collect();
        let region = Region {
            outlines: vec![circle],
        };
        [360.0, 180.0].map(|a| Revolve::new(&Revolution::new(region.clone(), a, 24)))
    }

    /// The hole tests are conservative: a line or a beam they pass as inside the hole meets
    /// nothing (the spans found without the quick reject are empty), and they do pass lines
    /// through the hole (not vacuous).
    #[test]
    fn what_the_hole_tests_pass_misses_the_ring() {
        let mut z = 12345u64;
        let mut next = || {
            z = z.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (z >> 11) as f64 / (1u64 << 53) as f64
        };
        for rv in rings() {
            assert!((rv.r_min - 8.5).abs() < 0.02, "{}", rv.r_min);
            let (mut passed, mut beams) = (0, 0);
            for _ in 0..20_000 {
                let o = DVec3::new(next() * 24.0 - 12.0, next() * 24.0 - 12.0, 4.0 + next() * 6.0);
                let d = DVec3::new(next() - 0.5, next() - 0.5, -next()).normalize();
                if rv.line_in_hole(o, d) {
                    passed += 1;
                    let full = rv.full_spans_unculled(o, d);
                    assert!(full.is_empty(), "{o} {d}: {full:?}");
                }
                // A beam of four rays from `o` spread a little around `d`.
                let e = [(1.0, 0.0), (0.0, 1.0), (-1.0, 0.0), (0.0, -1.0)]
                    .map(|(a, b)| (d + DVec3::new(a, b, 0.0) * 0.02).normalize());
                let beam = Beam::from_point(o, e);
                if rv.beam_in_hole(&beam) {
                    beams += 1;
                    for k in 0..50 {
                        let (u, v) = (next(), next());
                        let dir = (e[0] * (1.0 - u) * (1.0 - v)
                            + e[1] * u * (1.0 - v)
                            + e[2] * u * v
                            + e[3] * (1.0 - u) * v)
                            .normalize();
                        let full = rv.full_spans_unculled(o, dir);
                        assert!(
                            full.iter().all(|s| s.exit.t < 0.0),
                            "{k}: a ray of a beam in the hole meets the ring: {full:?}"
                        );
                    }
                }
            }
            assert!(passed > 1000, "lines through the hole: {passed}");
            assert!(beams > 500, "beams through the hole: {beams}");
        }
    }
}
