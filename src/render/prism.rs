//! The exact prism: an [`Extrusion`] with planar walls ([`Extrusion::is_prism`]), a straight
//! prism or, for a uniform top scale `s ≠ 1`, a pyramid frustum (a pyramid for `s = 0`).
//!
//! The section at height z is the region scaled by `k(z) = 1 − (1 − s)·z`, so the solid is
//! `{0 ≤ z ≤ 1, (x, y) / k(z) ∈ region}`: the central projection from the apex (at
//! `z = 1 / (1 − s)`, at infinity for a straight prism) onto z = 0 maps it to the region. The
//! projection maps the ray to a line L of the plane, and the ray's part in the slab to a
//! segment of L, in the same order (with `X(t)` the image of the ray's point at t,
//! `X(t) − X(t') = D·(t − t') / (k(t)·k(t'))` for a fixed vector D, and k > 0 in the slab).
//!
//! The crossings of L with the region's edges decide everything: an edge crosses L iff its
//! endpoints' signed distances to L have different signs, a distance of 0 counting as positive
//! (every vertex is classified once, the same for both of its edges, so that the crossings along
//! L are consistent and never double- or under-counted at a vertex). Along L the winding number
//! (non-zero rule) starts at 0 outside the region's box; where it is non-zero in the slab the
//! ray is inside. A crossing's `t` is where the ray meets the edge's wall plane; the slab's ends
//! are the caps. Only the part of L from the box's near side to the slab's far end (or from the
//! slab's near end to the box's far side, whichever is shorter) is searched, through the
//! outline's edge BVH.
//!
//! Face ids: wall `i` is the outline edge `i` (in [`Outline::edges`] order); the bottom cap's
//! piece on cap triangle `j` is `edges + j`, the top cap's `edges + triangles + j` (caps are
//! reported by convex piece, so that a face's part of the view never has a hole).

use glam::{DVec2, DVec3};

use super::outline::Outline;
use super::ray::Hit;
use super::span::Span;
use crate::csg::Extrusion;

/// An extrusion with planar walls, prepared for intersection.
#[derive(Clone, Debug)]
pub struct Prism {
    /// The region's outlines.
    pub outline: Outline,
    /// The top section's scale against the bottom's (the same on both axes, ≥ 0).
    pub scale: f64,
    /// The region is one convex outline (so the prism is convex).
    pub convex: bool,
}

/// One crossing of L by an edge: its position along L, entering (+1) or leaving (−1), and the
/// edge.
#[derive(Clone, Copy, Debug)]
struct Cross {
    l: f64,
    sign: i32,
    edge: u32,
}

impl Prism {
    /// The prism of `e` (which should be [`Extrusion::is_prism`]; only `scale.x` is read).
    pub fn new(e: &Extrusion) -> Prism {
        let outline = Outline::new(&e.region);
        let convex = e.region.outlines.len() == 1 && {
            let o = &e.region.outlines[0];
            let n = o.len();
            n >= 3
                && crate::geom2d::signed_area(o) > 0.0
                && (0..n).all(|i| {
                    let (a, b, c) = (o[i], o[(i + 1) % n], o[(i + 2) % n]);
                    (b - a).perp_dot(c - b) >= 0.0
                })
        };
        let s = e.scale.x;
        Prism {
            outline,
            scale: if s.is_finite() && s >= 0.0 { s } else { 1.0 },
            convex,
        }
    }

    /// The number of faces: walls, then the bottom cap's pieces, then the top cap's.
    pub fn face_count(&self) -> u32 {
        self.outline.edges.len() as u32 + 2 * self.outline.tri_count()
    }

    /// k(z), the section's scale at height z.
    #[inline]
    fn k(&self, z: f64) -> f64 {
        1.0 - (1.0 - self.scale) * z
    }

    /// The local (unnormalised) outward normal of wall `edge`:
    /// `(e.y, −e.x, (s − 1)·(e.x·p.y − e.y·p.x))` for the edge p → q, e = q − p.
    pub fn wall_normal(&self, edge: u32) -> DVec3 {
        let (a, b) = self.outline.edges[edge as usize];
        let (p, q) = (self.outline.verts[a as usize], self.outline.verts[b as usize]);
        let e = q - p;
        DVec3::new(e.y, -e.x, (self.scale - 1.0) * (e.x * p.y - e.y * p.x))
    }

    /// The spans of the line `o + t·d` (local frame), local normals, appended to `out`.
    pub fn spans<E: Extend<Span>>(&self, o: DVec3, d: DVec3, prim: u32, out: &mut E) {
        if self.outline.is_empty() || !(self.outline.lo.x <= self.outline.hi.x) {
            return;
        }
        let s = self.scale;
        // The slab 0 ≤ z ≤ 1 (below the apex for a pyramid).
        let (s0, s1, f0, f1) = if d.z == 0.0 {
            if !(0.0..=1.0).contains(&o.z) || self.k(o.z) <= 0.0 {
                return;
            }
            (f64::NEG_INFINITY, f64::INFINITY, 0, 1)
        } else {
            let (ta, tb) = (-o.z / d.z, (1.0 - o.z) / d.z);
            if d.z > 0.0 {
                (ta, tb, 0, 1)
            } else {
                (tb, ta, 1, 0)
            }
        };
        if !(s0 < s1) {
            return;
        }
        let k1 = -(1.0 - s) * d.z; // dk/dt
        // A reference point of the ray inside the slab, its section scale and image B.
        let t_ref = if s0.is_finite() {
            0.5 * (s0 + s1)
        } else {
            let c = (self.outline.lo + self.outline.hi) * 0.5 * self.k(o.z);
            let dd = d.truncate();
            (c - o.truncate()).dot(dd) / dd.length_squared()
        };
        let p_ref = o + d * t_ref;
        let k_ref = self.k(p_ref.z);
        if !(k_ref > 0.0) || !p_ref.is_finite() {
            return;
        }
        let b = p_ref.truncate() / k_ref;
        let dv = d.truncate() * k_ref - p_ref.truncate() * k1;
        let dlen = dv.length();
        let bottom = DVec3::new(0.0, 0.0, -1.0);
        let top = DVec3::Z;
        let cap = |t: f64, f: u32| {
            let p = o + d * t;
            let kz = self.k(if f == 0 { 0.0 } else { 1.0 });
            let j = self.outline.triangle_at(if kz > 0.0 {
                p.truncate() / kz
            } else {
                DVec2::ZERO
            });
            let n = self.outline.edges.len() as u32;
            let face = n + j + if f == 0 { 0 } else { self.outline.tri_count() };
            hit(t, prim, face, if f == 0 { bottom } else { top })
        };
        if !(dlen > 0.0) || !dlen.is_finite() {
            // The ray's image is one point (a vertical ray, or one through the apex).
            if self.winding_at(b) != 0 && s0.is_finite() && s1.is_finite() {
                out.extend(std::iter::once(Span {
                    enter: cap(s0, f0),
                    exit: cap(s1, f1),
                }));
            }
            return;
        }
        let u = dv / dlen;
        // λ along L (unit u from B): λ(t) = |D|·(t − t_ref) / (k(t)·k_ref), increasing.
        let lam = |t: f64| -> f64 {
            if t.is_infinite() {
                return t;
            }
            let kt = self.k(o.z + d.z * t);
            if !(kt > 0.0) {
                return if t > t_ref {
                    f64::INFINITY
                } else {
                    f64::NEG_INFINITY
                };
            }
            dlen * (t - t_ref) / (kt * k_ref)
        };
        let (l0, l1) = (lam(s0), lam(s1));
        // The region's box (padded) along L.
        let Some((la, lb)) = self.box_along(b, u) else {
            return;
        };
        if l1 < la || l0 > lb {
            return;
        }
        let (q0, q1) = (l0.max(la), l1.min(lb));
        // Search the shorter of [la, q1] and [q0, lb].
        let from_start = q1 - la <= lb - q0;
        let pad = 1e-9 * (lb - la).abs().max(1e-300);
        let (qa, qb) = if from_start {
            (la - pad, q1 + pad)
        } else {
            (q0 - pad, lb + pad)
        };
        let mut xs: smallvec::SmallVec<[Cross; 16]> = smallvec::SmallVec::new();
        let verts = &self.outline.verts;
        let side = |v: DVec2| u.perp_dot(v - b) >= 0.0;
        let dist = |v: DVec2| u.perp_dot(v - b);
        self.outline.edges_near(b, u, qa, qb, |i| {
            let (ia, ib) = self.outline.edges[i as usize];
            let (p, q) = (verts[ia as usize], verts[ib as usize]);
            let (lp, lq) = (side(p), side(q));
            if lp == lq {
                return;
            }
            let (sp, sq) = (dist(p), dist(q));
            let w = sp / (sp - sq);
            let x = p + (q - p) * w.clamp(0.0, 1.0);
            let l = (x - b).dot(u);
            if l.is_finite() && l >= qa && l <= qb {
                // From the left of L to its right: the region (on the edge's left) lies ahead.
                xs.push(Cross {
                    l,
                    sign: if lp { 1 } else { -1 },
                    edge: i,
                });
            }
        });
        xs.sort_unstable_by(|x, y| x.l.total_cmp(&y.l).then(x.edge.cmp(&y.edge)));
        // The winding number at the slab's start (just after l0).
        let mut w: i32 = if from_start {
            xs.iter().filter(|c| c.l <= l0).map(|c| c.sign).sum()
        } else {
            -xs.iter().filter(|c| c.l > l0).map(|c| c.sign).sum::<i32>()
        };
        let mut enter = (w != 0).then(|| cap(s0, f0));
        let mut last_t = s0;
        let mut pending: Option<Span> = None;
        let mut emit = |sp: Span, pending: &mut Option<Span>| {
            if !(sp.enter.t < sp.exit.t && sp.enter.t.is_finite() && sp.exit.t.is_finite()) {
                return;
            }
            match pending {
                Some(p) if p.exit.t >= sp.enter.t => p.exit = sp.exit,
                Some(p) => {
                    out.extend(std::iter::once(*p));
                    *pending = Some(sp);
                }
                None => *pending = Some(sp),
            }
        };
        for c in xs.iter().filter(|c| c.l > l0 && c.l <= l1) {
            let w1 = w + c.sign;
            if (w == 0) != (w1 == 0) {
                let t = self.wall_t(o, d, c, t_ref, k_ref, dlen).clamp(last_t, s1);
                last_t = t;
                let mut n = self.wall_normal(c.edge);
                let entering = w == 0;
                if (n.dot(d) > 0.0) == entering {
                    n = -n;
                }
                let h = hit(t, prim, c.edge, n);
                if entering {
                    enter = Some(h);
                } else if let Some(e) = enter.take() {
                    emit(Span { enter: e, exit: h }, &mut pending);
                }
            }
            w = w1;
        }
        if w != 0
            && let Some(e) = enter
            && s1.is_finite()
        {
            emit(
                Span {
                    enter: e,
                    exit: cap(s1, f1),
                },
                &mut pending,
            );
        }
        if let Some(p) = pending {
            out.extend(std::iter::once(p));
        }
    }

    /// Where the ray meets the wall plane of crossing `c`: `g(o + t·d) = 0` with
    /// `g(x) = e.y·x − e.x·y + c·k(z)`; from λ when the ray runs along the plane.
    fn wall_t(&self, o: DVec3, d: DVec3, c: &Cross, t_ref: f64, k_ref: f64, dlen: f64) -> f64 {
        let (a, b) = self.outline.edges[c.edge as usize];
        let (p, q) = (self.outline.verts[a as usize], self.outline.verts[b as usize]);
        let e = q - p;
        let cc = e.x * p.y - e.y * p.x;
        let po = o + d * t_ref;
        let g0 = e.y * po.x - e.x * po.y + cc * self.k(po.z);
        let g1 = e.y * d.x - e.x * d.y - cc * (1.0 - self.scale) * d.z;
        let tau = -g0 / g1;
        if tau.is_finite() {
            return t_ref + tau;
        }
        // λ = |D|·τ / (k(t)·k_ref) with k(t) = k_ref + τ·k1, solved for τ.
        let k1 = -(1.0 - self.scale) * d.z;
        t_ref + c.l * k_ref * k_ref / (dlen - c.l * k_ref * k1)
    }

    /// The part `[λa, λb]` of the line `b + λ·u` in the region's box (padded).
    fn box_along(&self, b: DVec2, u: DVec2) -> Option<(f64, f64)> {
        let (lo, hi) = (self.outline.lo, self.outline.hi);
        let pad = 1e-9 * (hi - lo).max_element().max(lo.abs().max(hi.abs()).max_element()) + 1e-300;
        let (lo, hi) = (lo - pad, hi + pad);
        let (mut a, mut z) = (f64::NEG_INFINITY, f64::INFINITY);
        for i in 0..2 {
            if u[i] == 0.0 {
                if b[i] < lo[i] || b[i] > hi[i] {
                    return None;
                }
                continue;
            }
            let (x, y) = ((lo[i] - b[i]) / u[i], (hi[i] - b[i]) / u[i]);
            a = a.max(x.min(y));
            z = z.min(x.max(y));
        }
        (a <= z && a.is_finite() && z.is_finite()).then_some((a, z))
    }

    /// The winding number of the region about `p` (non-zero inside), by the crossings of the
    /// horizontal line through it on its right (the same vertex rule as the rays').
    pub fn winding_at(&self, p: DVec2) -> i32 {
        winding(&self.outline, p)
    }
}

/// The winding number of `outline` about `p` (see [`Prism::winding_at`]).
pub fn winding(outline: &Outline, p: DVec2) -> i32 {
    let u = DVec2::X;
    let verts = &outline.verts;
    let mut w = 0;
    outline.edges_near(p, u, 0.0, f64::INFINITY, |i| {
        let (ia, ib) = outline.edges[i as usize];
        let (a, b) = (verts[ia as usize], verts[ib as usize]);
        let (sa, sb) = (u.perp_dot(a - p), u.perp_dot(b - p));
        let (la, lb) = (sa >= 0.0, sb >= 0.0);
        if la == lb {
            return;
        }
        let x = a + (b - a) * (sa / (sa - sb)).clamp(0.0, 1.0);
        if x.x - p.x > 0.0 {
            // Crossing ahead along +x: it changes the winding behind it by −sign.
            w -= if la { 1 } else { -1 };
        }
    });
    w
}

pub(super) fn hit(t: f64, prim: u32, face: u32, normal: DVec3) -> Hit {
    Hit {
        t,
        prim,
        face,
        normal,
        cut: false,
    }
}
