//! Lowering of the 2D half of OpenSCAD: `linear_extrude` and `rotate_extrude` of their 2D
//! children (or of a DXF file) become one [`Extrusion`] or [`Revolution`] leaf, as OpenSCAD's
//! preview draws each extrusion as one mesh leaf; 2D objects outside an extrusion become
//! slabs, as the preview draws them: 1 unit thick about z = 0 in their own frame (1.1 when
//! subtracted), under their whole 3D transform.

use std::sync::Arc;

use glam::{DAffine3, DQuat, DVec2, DVec3};

use super::{Aabb, Csg, Extrusion, Lowering, Primitive, Revolution, State, leaf};
use crate::diag::{Diagnostic, Severity};
use crate::eval::node::{Fragments, Node, NodeKind, Params};
use crate::geom2d::Region;
use crate::geom2d::tree::{self, Context};

/// Runs the 2D stage on `f`, passing its warnings to the scene.
fn with_context<T>(scene: &mut Lowering, f: impl FnOnce(&mut Context) -> T) -> T {
    let mut ctx = Context {
        fonts: scene.fonts,
        warnings: Vec::new(),
    };
    let r = f(&mut ctx);
    for (span, w) in ctx.warnings {
        scene.warn_once(span, w);
    }
    r
}

/// The region a 2D node stands for.
fn region_of(n: &Node, scene: &mut Lowering) -> Region {
    with_context(scene, |ctx| tree::region(n, ctx))
}

/// A 2D object outside any extrusion: the slab OpenCSG draws it as.
pub(super) fn slab(n: &Node, st: State, scene: &mut Lowering) -> Option<Csg> {
    let region = region_of(n, scene);
    if region.is_empty() {
        return None;
    }
    let t = if st.subtracted { 1.1 } else { 1.0 };
    let local = DAffine3::from_scale_rotation_translation(
        DVec3::new(1.0, 1.0, t),
        DQuat::IDENTITY,
        DVec3::new(0.0, 0.0, -t / 2.0),
    );
    let b = extrusion_box(&region, DVec2::ONE, 0.0);
    let e = Extrusion::slab(region);
    Some(leaf(
        Primitive::Extrusion(Arc::new(e)),
        local,
        b,
        st,
        n.span,
    ))
}

/// The 2D children of an extrusion, or its DXF file.
fn source_region(
    n: &Node,
    file: Option<&crate::eval::node::ImportParams>,
    scene: &mut Lowering,
) -> Region {
    with_context(scene, |ctx| match file {
        Some(p) => tree::dxf_region(p, n.span, ctx),
        None => tree::children(&n.children, n.span, ctx),
    })
}

/// The canonical box of an extrusion of `region`: its 2D box, and the scaled top's, from z = 0
/// to 1 (a twisted one: the disc of its farthest vertex).
fn extrusion_box(region: &Region, scale: DVec2, twist: f64) -> Aabb {
    let pts = region.outlines.iter().flatten();
    if twist != 0.0 {
        let r = pts.map(|p| p.length()).fold(0.0, f64::max) * scale.x.max(scale.y).max(1.0);
        return Aabb {
            min: DVec3::new(-r, -r, 0.0),
            max: DVec3::new(r, r, 1.0),
        };
    }
    let (mut lo, mut hi) = (DVec2::splat(f64::INFINITY), DVec2::splat(f64::NEG_INFINITY));
    for p in pts {
        lo = lo.min(*p).min(*p * scale);
        hi = hi.max(*p).max(*p * scale);
    }
    Aabb {
        min: lo.extend(0.0),
        max: hi.extend(1.0),
    }
}

/// `linear_extrude()`.
pub(super) fn linear_extrude(n: &Node, st: State, scene: &mut Lowering) -> Option<Csg> {
    let NodeKind::Other {
        params: Params::LinearExtrude(p),
        ..
    } = &n.kind
    else {
        return None;
    };
    if !(p.height > 0.0 && p.height.is_finite()) {
        return None;
    }
    let region = source_region(n, p.file.as_ref(), scene);
    if region.is_empty() {
        return None;
    }
    let scale = DVec2::from_array(p.scale);
    let slices = if p.slices > 0 {
        p.slices
    } else {
        extrude_slices(&region, p.height, p.twist, scale, &p.frag)
    };
    let z0 = if p.center { -p.height / 2.0 } else { 0.0 };
    let local = DAffine3::from_scale_rotation_translation(
        DVec3::new(1.0, 1.0, p.height),
        DQuat::IDENTITY,
        DVec3::new(0.0, 0.0, z0),
    );
    let b = extrusion_box(&region, scale, p.twist);
    let e = Extrusion::new(region, scale, p.twist, slices);
    Some(leaf(
        Primitive::Extrusion(Arc::new(e)),
        local,
        b,
        st,
        n.span,
    ))
}

/// OpenSCAD 2021.01's number of slices of an extrusion without `slices` (`calc.cc`): along the
/// helix (or the conical spiral of a uniformly scaled twist) by `$fn`, `$fa` and `$fs`, along
/// the diagonal of a non-uniform scale, else one.
pub fn extrude_slices(region: &Region, h: f64, twist: f64, scale: DVec2, f: &Fragments) -> u32 {
    const GRID_FINE: f64 = 0.000_000_953_674_316_406_25;
    let pts = || region.outlines.iter().flatten();
    let clamp = |x: f64| {
        if x.is_finite() {
            x.clamp(1.0, 1.0e6) as u32
        } else {
            1
        }
    };
    if twist != 0.0 {
        let r = pts().map(|p| p.length_squared()).fold(0.0, f64::max).sqrt();
        let tw = twist.abs();
        let min = (tw / 120.0).ceil().max(1.0);
        if r < GRID_FINE || !f.fn_.is_finite() {
            return clamp(min);
        }
        if f.fn_ > 0.0 {
            return clamp((tw / 360.0 * f.fn_).ceil().max(min));
        }
        let t = tw.to_radians();
        let len = if scale.x == scale.y && scale.x != 1.0 {
            // An Archimedean spiral r = aθ from θs to θe, and the height, by Pythagoras.
            let s = scale.x;
            let (theta_e, r_max) = if s > 1.0 {
                (t * s / (s - 1.0), r * s)
            } else {
                (t / (1.0 - s), r)
            };
            let theta_s = theta_e - t;
            let a = r_max / theta_e;
            let arc = |th: f64| 0.5 * a * (th * (1.0 + th * th).sqrt() + th.asinh());
            (arc(theta_e) - arc(theta_s)).hypot(h)
        } else {
            (t * r).hypot(h)
        };
        let fa = (tw / f.fa.max(0.01)).ceil();
        let fs = (len / f.fs.max(0.01)).ceil();
        return clamp(fa.min(fs).max(min));
    }
    if scale.x != scale.y {
        if f.fn_ > 0.0 && f.fn_.is_finite() {
            return clamp(f.fn_.trunc());
        }
        let d2 = pts()
            .map(|p| (*p - *p * scale).length_squared())
            .fold(0.0, f64::max);
        return clamp(((d2 + h * h).sqrt() / f.fs.max(0.01)).ceil());
    }
    1
}

/// `rotate_extrude()`.
pub(super) fn rotate_extrude(n: &Node, st: State, scene: &mut Lowering) -> Option<Csg> {
    let NodeKind::Other {
        params: Params::RotateExtrude(p),
        ..
    } = &n.kind
    else {
        return None;
    };
    if p.angle == 0.0 || !p.angle.is_finite() {
        return None;
    }
    let mut region = source_region(n, p.file.as_ref(), scene);
    if region.is_empty() {
        return None;
    }
    // The x range, from 0 (2021.01 starts both ends there).
    let (lo, hi) = region
        .outlines
        .iter()
        .flatten()
        .fold((0.0f64, 0.0f64), |(lo, hi), q| (lo.min(q.x), hi.max(q.x)));
    if lo < 0.0 && hi > 0.0 {
        let msg = format!(
            "all points for rotate_extrude() must have the same X coordinate sign (range is {lo:.2} -> {hi:.2})"
        );
        if !scene.warnings.iter().any(|d| d.message == msg) {
            scene
                .warnings
                .push(Diagnostic::at(Severity::Error, n.span, msg));
        }
        return None;
    }
    let n_frag = (f64::from(p.frag.for_radius(hi - lo)) * p.angle.abs() / 360.0).max(1.0) as u32;
    // An outline left of the axis is the mirror of one right of it, half a turn on; a negative
    // angle sweeps clockwise, i.e. counter-clockwise from `angle`.
    let mut turn = 0.0;
    if lo < 0.0 {
        for o in &mut region.outlines {
            for q in o.iter_mut() {
                q.x = -q.x;
            }
            o.reverse();
        }
        turn += 180.0;
    }
    let angle = p.angle.abs().min(360.0);
    if p.angle < 0.0 && angle < 360.0 {
        turn += p.angle;
    }
    let local = DAffine3::from_rotation_z(turn.to_radians());
    let local = if turn == 0.0 {
        DAffine3::IDENTITY
    } else if turn == 180.0 {
        DAffine3::from_scale(DVec3::new(-1.0, -1.0, 1.0))
    } else {
        local
    };
    let rmax = hi.max(-lo);
    let (zlo, zhi) = region
        .outlines
        .iter()
        .flatten()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), q| {
            (a.min(q.y), b.max(q.y))
        });
    let b = Aabb {
        min: DVec3::new(-rmax, -rmax, zlo),
        max: DVec3::new(rmax, rmax, zhi),
    };
    let r = Revolution::new(region, angle, n_frag);
    Some(leaf(
        Primitive::Revolution(Arc::new(r)),
        local,
        b,
        st,
        n.span,
    ))
}

/// A subtracted subtree as OpenCSG draws it highlighted, by itself: its 2D slabs 1 unit thick
/// instead of the 1.1 of a cut (every slab of a subtracted subtree was lowered 1.1 thick).
pub(super) fn unsubtracted(c: Csg) -> Csg {
    match c {
        Csg::Leaf(mut l) => {
            if let Primitive::Extrusion(e) = &l.primitive
                && e.flat
            {
                // local z ↦ 1.1 z − 0.55 becomes z ↦ z − 0.5: compose with z ↦ (z + 0.05) / 1.1.
                let m = DAffine3::from_scale_rotation_translation(
                    DVec3::new(1.0, 1.0, 1.0 / 1.1),
                    DQuat::IDENTITY,
                    DVec3::new(0.0, 0.0, 0.05 / 1.1),
                );
                l.transform *= m;
                let r = &e.region;
                l.bounds = extrusion_box(r, DVec2::ONE, 0.0).transformed(&l.transform);
            }
            Csg::Leaf(l)
        }
        // The children of a node are never empty, so the node stays.
        Csg::Union(k, b) => Csg::Union(k.into_iter().map(unsubtracted).collect(), b),
        Csg::Difference(k, b) => Csg::Difference(k.into_iter().map(unsubtracted).collect(), b),
        Csg::Intersection(k, b) => Csg::Intersection(k.into_iter().map(unsubtracted).collect(), b),
    }
}
