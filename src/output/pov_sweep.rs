//! Extrusions and revolutions in a POV-Ray scene as POV-Ray's own sweeps, where the renderer
//! draws them exactly: a prism as `prism { linear_sweep … }`, a pyramid frustum as
//! `prism { conic_sweep … }`, a solid of revolution as `lathe`s (a partial one cut by its
//! wedge's planes). Each opens an object (the caller writes texture, leaf matrix and the
//! closing brace); `None` where the caller writes the mesh instead.
//!
//! POV-Ray sweeps its 2D shapes in its XZ plane along +Y: the map `(X, Y, Z) ↦ (X, Z, Y)`
//! takes them to the canonical frame (x, y: the region's plane, z: the height).

use std::fmt::Write;

use glam::{DAffine3, DMat3, DVec2, DVec3};

use super::pov::{matrix, num};
use crate::csg::{Extrusion, Revolution};
use crate::geom2d::{point_in_outline, signed_area};

/// POV-Ray's sweep frame → the canonical one: `(X, Y, Z) ↦ (X, Z, Y)`.
fn swap() -> DAffine3 {
    DAffine3::from_mat3(DMat3::from_cols(DVec3::X, DVec3::Z, DVec3::Y))
}

/// The points of every outline, each closed by repeating its first point (POV-Ray's rule for
/// several sub-polygons in one `linear_spline`, filled even-odd: a sanitized region's
/// non-zero fill).
fn closed_points(outlines: &[Vec<DVec2>], scale: f64) -> (usize, String) {
    let mut s = String::new();
    let mut n = 0;
    for o in outlines.iter().filter(|o| o.len() >= 3) {
        for p in o.iter().chain(std::iter::once(&o[0])) {
            let _ = write!(s, ", <{}, {}>", num(p.x * scale), num(p.y * scale));
            n += 1;
        }
    }
    (n, s)
}

/// A prism or pyramid frustum ([`Extrusion::is_prism`]) as a POV-Ray `prism`: a linear sweep
/// from 0 to 1 for a straight one; for a top scale `s ≠ 1` a conic sweep (POV-Ray's section at
/// height `h` is the points times `h`, so heights `s` to 1 with `z = (1 − h) / (1 − s)`).
pub(super) fn prism(e: &Extrusion) -> Option<String> {
    if !e.is_prism() || !e.region.outlines.iter().flatten().all(|p| p.is_finite()) {
        return None;
    }
    let (n, pts) = closed_points(&e.region.outlines, 1.0);
    if n < 4 {
        return None;
    }
    let s = e.scale.x;
    let mut out = String::new();
    if s == 1.0 {
        let _ = writeln!(out, "prism {{ linear_sweep linear_spline 0, 1, {n}{pts}");
        let _ = writeln!(out, "  {}", matrix(&swap()));
    } else {
        let (h0, h1) = (s.min(1.0), s.max(1.0));
        let _ = writeln!(
            out,
            "prism {{ conic_sweep linear_spline {}, {}, {n}{pts}",
            num(h0),
            num(h1)
        );
        // (X, Y, Z) ↦ (X, Z, (1 − Y) / (1 − s)).
        let k = 1.0 / (1.0 - s);
        let m = DAffine3 {
            matrix3: DMat3::from_cols(DVec3::X, DVec3::new(0.0, 0.0, -k), DVec3::Y),
            translation: DVec3::new(0.0, 0.0, k),
        };
        let _ = writeln!(out, "  {}", matrix(&m));
    }
    Some(out)
}

/// A solid of revolution as POV-Ray `lathe`s: the outer outlines' lathes united, less the
/// holes' (`None` when an outline lies inside a hole, which that cannot say, or for an outline
/// reaching x < 0); a partial sweep intersected with its wedge's half-spaces.
pub(super) fn lathe(r: &Revolution) -> Option<String> {
    let outlines: Vec<&Vec<DVec2>> = r.region.outlines.iter().filter(|o| o.len() >= 3).collect();
    if outlines.is_empty()
        || !outlines
            .iter()
            .flat_map(|o| o.iter())
            .all(|p| p.is_finite() && p.x >= 0.0)
    {
        return None;
    }
    let (outer, holes): (Vec<&Vec<DVec2>>, Vec<&Vec<DVec2>>) =
        outlines.iter().partition(|o| signed_area(o) > 0.0);
    if outer
        .iter()
        .any(|o| holes.iter().any(|h| point_in_outline(o[0], h)))
    {
        return None;
    }
    let one = |o: &Vec<DVec2>| {
        let mut s = format!("lathe {{ linear_spline {}", o.len() + 1);
        for p in o.iter().chain(std::iter::once(&o[0])) {
            let _ = write!(s, ", <{}, {}>", num(p.x), num(p.y));
        }
        let _ = write!(s, " {} }}", matrix(&swap()));
        s
    };
    let mut body = String::from("union { ");
    for o in &outer {
        body.push_str(&one(o));
        body.push(' ');
    }
    body.push('}');
    if !holes.is_empty() {
        let mut d = format!("difference {{ {body} ");
        for h in &holes {
            d.push_str(&one(h));
            d.push(' ');
        }
        d.push('}');
        body = d;
    }
    let mut out = String::new();
    if r.is_full() {
        let _ = writeln!(out, "union {{ {body}");
    } else {
        // The wedge 0 ≤ θ ≤ angle: y ≥ 0 and (−sin a, cos a, 0) · p ≤ 0, both for a ≤ 180°,
        // either above.
        let (sn, cs) = r.angle.to_radians().sin_cos();
        let planes = format!(
            "plane {{ <0, -1, 0>, 0 }} plane {{ <{}, {}, 0>, 0 }}",
            num(-sn),
            num(cs)
        );
        let wedge = if r.angle <= 180.0 {
            format!("intersection {{ {planes} }}")
        } else {
            format!("union {{ {planes} }}")
        };
        let _ = writeln!(out, "intersection {{ {body} {wedge}");
    }
    Some(out)
}
