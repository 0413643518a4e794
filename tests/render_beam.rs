//! Conservative beam culling (issue 5): whenever a ray inside a beam hits a primitive, the
//! primitive's beam test keeps it; checked with proptest over random primitives, affine
//! transforms and beams, perspective and parallel.

use glam::{DAffine3, DQuat, DVec3};
use proptest::prelude::*;
use scadbeam::csg::Primitive;
use scadbeam::render::beam::Beam;
use scadbeam::render::intersect::{LeafShape, Shape};
use scadbeam::render::ray::Ray;

fn v3() -> impl Strategy<Value = DVec3> {
    (-1.0f64..1.0, -1.0f64..1.0, -1.0f64..1.0).prop_map(|(x, y, z)| DVec3::new(x, y, z))
}

/// A random primitive: its csg form and its exact shape.
fn primitive() -> impl Strategy<Value = (Primitive, Shape)> {
    prop_oneof![
        Just((Primitive::Sphere { fragments: 30 }, Shape::Sphere)),
        Just((Primitive::Cube, Shape::Cube)),
        (0.0f64..1.0, any::<bool>()).prop_map(|(r, top)| {
            let (rb, rt) = if top { (1.0, r) } else { (r, 1.0) };
            (
                Primitive::Frustum {
                    r_bottom: rb,
                    r_top: rt,
                    fragments: 30,
                },
                Shape::Frustum {
                    r_bottom: rb,
                    r_top: rt,
                },
            )
        }),
    ]
}

fn transform() -> impl Strategy<Value = DAffine3> {
    (v3(), 0.0f64..6.3, v3(), v3()).prop_map(|(axis, angle, scale, t)| {
        let axis = if axis.length() > 1e-3 {
            axis.normalize()
        } else {
            DVec3::Z
        };
        let s = DVec3::new(0.2, 0.2, 0.2) + scale.abs() * 2.0;
        DAffine3::from_scale_rotation_translation(s, DQuat::from_axis_angle(axis, angle), t * 4.0)
    })
}

/// A beam: apex (or, parallel, the centre of the start quad), axis and half-extents.
#[derive(Debug, Clone)]
struct BeamSpec {
    parallel: bool,
    apex: DVec3,
    axis: DVec3,
    a: f64,
    b: f64,
}

fn beam() -> impl Strategy<Value = BeamSpec> {
    (any::<bool>(), v3(), v3(), 0.001f64..0.6, 0.001f64..0.6).prop_map(
        |(parallel, apex, axis, a, b)| {
            let axis = if axis.length() > 1e-3 {
                axis.normalize()
            } else {
                DVec3::X
            };
            BeamSpec {
                parallel,
                apex: apex * 10.0,
                axis,
                a,
                b,
            }
        },
    )
}

impl BeamSpec {
    fn basis(&self) -> (DVec3, DVec3) {
        let u = self.axis.any_orthonormal_vector();
        (u, self.axis.cross(u))
    }

    fn frustum(&self) -> Beam {
        let (u, v) = self.basis();
        let c = [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)];
        if self.parallel {
            let o = c.map(|(x, y)| self.apex + u * (x * self.a * 5.0) + v * (y * self.b * 5.0));
            Beam::from_parallel(o, self.axis)
        } else {
            let d = c.map(|(x, y)| self.axis + u * (x * self.a) + v * (y * self.b));
            Beam::from_point(self.apex, d)
        }
    }

    /// The ray at `(s, t)` in [0, 1]² across the beam.
    fn ray(&self, s: f64, t: f64) -> Ray {
        let (u, v) = self.basis();
        let (x, y) = (2.0 * s - 1.0, 2.0 * t - 1.0);
        if self.parallel {
            Ray::new(
                self.apex + u * (x * self.a * 5.0) + v * (y * self.b * 5.0),
                self.axis,
            )
        } else {
            Ray::new(self.apex, self.axis + u * (x * self.a) + v * (y * self.b))
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2000))]

    #[test]
    fn a_primitive_any_ray_of_the_beam_hits_is_kept(
        (prim, shape) in primitive(),
        tf in transform(),
        spec in beam(),
        aim in v3(),
        aimed in any::<bool>(),
        samples in proptest::collection::vec((0.0f64..=1.0, 0.0f64..=1.0), 64),
    ) {
        // Half the beams are aimed near the primitive, so that they graze it often.
        let spec = aim_at(spec, &tf, aim, aimed);
        let leaf = LeafShape::new(&tf, shape, 0);
        let culled = spec.frustum().to_local(&tf).misses_primitive(&prim);
        for (s, t) in samples.iter().copied().chain([(0.0, 0.0), (1.0, 1.0), (0.5, 0.5)]) {
            let r = spec.ray(s, t);
            // Perspective rays start at the apex; parallel beams extend both ways.
            let hit = leaf
                .spans(&r)
                .iter()
                .any(|sp| spec.parallel || sp.exit.t >= 0.0);
            prop_assert!(!(hit && culled), "ray {r:?} hits {prim:?} under {tf:?} but the beam test dropped it");
        }
    }
}

/// A random extrusion or revolution (prisms, scaled, twisted; full and partial sweeps, some
/// with holes) with the shape drawn for it under random facets.
fn extruded() -> impl Strategy<Value = (Primitive, Shape)> {
    use scadbeam::csg::{Extrusion, Revolution};
    use scadbeam::geom2d::Region;
    use scadbeam::render::Facets;
    use scadbeam::render::extruded::{extrusion_shape, revolution_shape};
    use std::sync::Arc;
    let outline = (3usize..9, 0.2f64..1.0, any::<u64>()).prop_map(|(n, r0, seed)| {
        // A star-ish polygon around the origin (counter-clockwise), radii from the seed.
        let mut x = seed | 1;
        (0..n)
            .map(|k| {
                x ^= x << 13;
                x ^= x >> 7;
                x ^= x << 17;
                let r = r0 + (x % 1000) as f64 / 1000.0;
                let a = std::f64::consts::TAU * k as f64 / n as f64;
                glam::DVec2::new(r * a.cos(), r * a.sin())
            })
            .collect::<Vec<_>>()
    });
    let facets = prop_oneof![
        Just(Facets::Smooth),
        Just(Facets::Auto),
        Just(Facets::Exact)
    ];
    prop_oneof![
        (
            outline.clone(),
            any::<bool>(),
            0.0f64..2.0,
            0.0f64..2.0,
            -400.0f64..400.0,
            0u8..4,
            facets.clone()
        )
            .prop_map(|(o, hole, sx, sy, twist, kind, f)| {
                let mut outlines = vec![o.clone()];
                if hole {
                    outlines.push(o.iter().rev().map(|p| *p * 0.15).collect());
                }
                let (scale, twist) = match kind {
                    0 => (glam::DVec2::ONE, 0.0),
                    1 => (glam::DVec2::splat(sx), 0.0),
                    2 => (glam::DVec2::new(sx, sy), 0.0),
                    _ => (glam::DVec2::new(sx, sy), twist),
                };
                let e = Extrusion::new(Region { outlines }, scale, twist, 3);
                let shape = extrusion_shape(&e, f);
                (Primitive::Extrusion(Arc::new(e)), shape)
            }),
        (outline, any::<bool>(), 1.0f64..360.0, any::<bool>(), facets).prop_map(
            |(o, hole, angle, full, f)| {
                // Shifted into x ≥ 0 wholly (touching the axis when it reached past it).
                let shift = o.iter().map(|p| p.x).fold(f64::INFINITY, f64::min).min(0.0);
                let o: Vec<glam::DVec2> = o.iter().map(|p| *p - glam::DVec2::X * shift).collect();
                let mut outlines = vec![o.clone()];
                if hole {
                    let c = o.iter().sum::<glam::DVec2>() / o.len() as f64;
                    outlines.push(o.iter().rev().map(|p| c + (*p - c) * 0.2).collect());
                }
                let r = Revolution::new(Region { outlines }, if full { 360.0 } else { angle }, 24);
                let shape = revolution_shape(&r, f);
                (Primitive::Revolution(Arc::new(r)), shape)
            },
        ),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(1500))]

    #[test]
    fn an_extruded_leaf_any_ray_of_the_beam_hits_is_kept(
        (prim, shape) in extruded(),
        tf in transform(),
        spec in beam(),
        aim in v3(),
        aimed in any::<bool>(),
        samples in proptest::collection::vec((0.0f64..=1.0, 0.0f64..=1.0), 64),
    ) {
        let spec = aim_at(spec, &tf, aim, aimed);
        let leaf = LeafShape::new(&tf, shape, 0);
        let culled = spec.frustum().to_local(&tf).misses_primitive(&prim);
        let mut hint = None;
        let hinted = spec.frustum().to_local(&tf).misses_primitive_axis(&prim, &mut hint);
        for (s, t) in samples.iter().copied().chain([(0.0, 0.0), (1.0, 1.0), (0.5, 0.5)]) {
            let r = spec.ray(s, t);
            let hit = leaf
                .spans(&r)
                .iter()
                .any(|sp| spec.parallel || sp.exit.t >= 0.0);
            prop_assert!(!(hit && (culled || hinted)), "ray {r:?} hits {prim:?} under {tf:?} but the beam test dropped it");
        }
    }
}

/// The beam turned towards a point near the leaf's origin when `aimed` (so that it grazes the
/// leaf often).
fn aim_at(mut spec: BeamSpec, tf: &DAffine3, aim: DVec3, aimed: bool) -> BeamSpec {
    if aimed {
        let target = tf.translation + aim * 2.0;
        if (target - spec.apex).length() > 1e-6 {
            spec.axis = (target - spec.apex).normalize();
        }
    }
    spec
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(800))]

    /// The face-by-face culling of an exactly drawn revolution (its shell of triangles, as
    /// `scene::cull` uses it on unbounded beams) keeps every beam a ray of which hits it.
    #[test]
    fn a_revolution_any_ray_of_the_beam_hits_meets_its_shell(
        (prim, shape) in extruded(),
        tf in transform(),
        spec in beam(),
        aim in v3(),
        aimed in any::<bool>(),
        samples in proptest::collection::vec((0.0f64..=1.0, 0.0f64..=1.0), 64),
    ) {
        let Shape::Revolution(rv) = &shape else {
            return Ok(());
        };
        let Some(shell) = rv.shell.clone() else {
            return Ok(());
        };
        let spec = aim_at(spec, &tf, aim, aimed);
        let local = spec.frustum().to_local(&tf);
        if matches!(local.kind, scadbeam::render::beam::BeamKind::Hull { .. } | scadbeam::render::beam::BeamKind::Planes) {
            return Ok(());
        }
        let met = shell.meets_beam(&local);
        let leaf = LeafShape::new(&tf, shape.clone(), 0);
        for (s, t) in samples.iter().copied().chain([(0.0, 0.0), (1.0, 1.0), (0.5, 0.5)]) {
            let r = spec.ray(s, t);
            let hit = leaf
                .spans(&r)
                .iter()
                .any(|sp| spec.parallel || sp.exit.t >= 0.0);
            prop_assert!(!hit || met, "ray {r:?} hits {prim:?} under {tf:?} but its shell misses the beam");
        }
    }
}

/// The pyramid from `apex` through the square of half-side 0.1 at `z = ±1` (direction sign `z`)
/// around the z axis.
fn square_beam(apex: DVec3, z: f64) -> Beam {
    Beam::from_point(
        apex,
        [(-0.1, -0.1), (0.1, -0.1), (0.1, 0.1), (-0.1, 0.1)].map(|(x, y)| DVec3::new(x, y, z)),
    )
}

/// The test is not vacuous: most random beams aimed away from a unit sphere at the origin are
/// culled, and a beam aimed at it never is.
#[test]
fn beams_that_miss_are_culled() {
    let p = Primitive::Sphere { fragments: 30 };
    let away = square_beam(DVec3::new(0.0, 0.0, 10.0), 1.0);
    assert!(away.to_local(&DAffine3::IDENTITY).misses_primitive(&p));
    let beside = square_beam(DVec3::new(5.0, 0.0, 10.0), -1.0);
    assert!(beside.to_local(&DAffine3::IDENTITY).misses_primitive(&p));
    let at = square_beam(DVec3::new(0.0, 0.0, 10.0), -1.0);
    assert!(!at.to_local(&DAffine3::IDENTITY).misses_primitive(&p));
    // Off a corner of the beam (the square [-1, 1]² at z = 0): no single side plane separates a
    // sphere of radius 0.5 at (1.45, 1.45, 0) from the beam (each is 0.45 away), but the beam
    // edge is 0.63 away, so the exact test drops it; a little closer in, it stays.
    let off = |c: f64| {
        DAffine3::from_scale_rotation_translation(
            DVec3::splat(0.5),
            DQuat::IDENTITY,
            DVec3::new(c, c, 0.0),
        )
    };
    assert!(at.to_local(&off(1.45)).misses_primitive(&p));
    assert!(!at.to_local(&off(1.3)).misses_primitive(&p));
    // No single plane separates them (in the sphere's frame: the unit sphere's lowest value
    // along each plane's normal is inside it)...
    let local = at.to_local(&off(1.45));
    assert!(
        local.planes.iter().all(|&(n, d)| -n.length() <= d),
        "a side plane alone separates them"
    );
    // ...and a beam of those planes alone drops it too, by the distance to their region.
    let planes_only = Beam {
        kind: scadbeam::render::beam::BeamKind::Planes,
        ..local
    };
    assert!(planes_only.misses_primitive(&p));
    // A diamond beam (|x| + |y| <= 1.4 at z = 0) and a box just past its tip: no side plane
    // separates them (x + y over the box goes down to 1.25), the box's own face normal does
    // (the box starts at x = 1.45, the beam ends at 1.4): the separating-axis test drops it.
    let diamond = Beam::from_point(
        DVec3::new(0.0, 0.0, 10.0),
        [
            DVec3::new(0.14, 0.0, -1.0),
            DVec3::new(0.0, 0.14, -1.0),
            DVec3::new(-0.14, 0.0, -1.0),
            DVec3::new(0.0, -0.14, -1.0),
        ],
    );
    let box_at = |x: f64| {
        DAffine3::from_scale_rotation_translation(
            DVec3::new(0.45, 0.4, 0.2),
            DQuat::IDENTITY,
            DVec3::new(x, -0.2, -0.1),
        )
    };
    assert!(
        diamond
            .to_local(&box_at(1.45))
            .misses_primitive(&Primitive::Cube)
    );
    assert!(
        !diamond
            .to_local(&box_at(1.3))
            .misses_primitive(&Primitive::Cube)
    );
    let planes_only = Beam {
        kind: scadbeam::render::beam::BeamKind::Planes,
        ..diamond.to_local(&box_at(1.45))
    };
    assert!(
        !planes_only.misses_primitive(&Primitive::Cube),
        "side planes alone keep it"
    );
    // Scaled and moved: the unit cube scaled by 0.1 at x = 5 is missed by the beam at the origin.
    let small = DAffine3::from_scale_rotation_translation(
        DVec3::splat(0.1),
        DQuat::IDENTITY,
        DVec3::new(5.0, 0.0, 0.0),
    );
    assert!(at.to_local(&small).misses_primitive(&Primitive::Cube));
    assert!(
        !at.to_local(&DAffine3::IDENTITY)
            .misses_primitive(&Primitive::Cube)
    );
}

/// The kinds of beam the beam tracer builds: vision pyramids, orthogonal prisms (both ways),
/// light beams (half prisms, forwards from their quad) and the hull of a beam in front of an
/// occluding face (from a near quad to a far one).
#[derive(Debug, Clone, Copy)]
enum Kind {
    Pyramid,
    Prism,
    HalfPrism,
    Hull,
}

fn kind() -> impl Strategy<Value = Kind> {
    prop_oneof![
        Just(Kind::Pyramid),
        Just(Kind::Prism),
        Just(Kind::HalfPrism),
        Just(Kind::Hull)
    ]
}

/// A random leaf as OpenSCAD source (exact shapes, `$fn` high so `auto` keeps them smooth),
/// including a convex and a non-convex polyhedron.
fn leaf_source() -> impl Strategy<Value = String> {
    prop_oneof![
        Just("sphere(1, $fn = 64);".to_string()),
        Just("cube(1);".to_string()),
        (0.0f64..1.0, 0.05f64..1.0)
            .prop_map(|(r1, r2)| format!("cylinder(r1 = {r1}, r2 = {r2}, h = 1, $fn = 64);")),
        Just(
            "polyhedron([[1,0,0],[-1,0,0],[0,1,0],[0,-1,0],[0,0,1],[0,0,-1]], \
             [[0,2,4],[2,1,4],[1,3,4],[3,0,4],[2,0,5],[1,2,5],[3,1,5],[0,3,5]]);"
                .to_string()
        ),
        // An L-shaped block: not convex, so a mesh with its own BVH.
        Just(
            "polyhedron([[0,0,0],[2,0,0],[2,1,0],[1,1,0],[1,2,0],[0,2,0],\
             [0,0,1],[2,0,1],[2,1,1],[1,1,1],[1,2,1],[0,2,1]], \
             [[5,4,3,2,1,0],[6,7,8,9,10,11],[0,1,7,6],[1,2,8,7],[2,3,9,8],[3,4,10,9],\
             [4,5,11,10],[5,0,6,11]]);"
                .to_string()
        ),
    ]
}

fn scene_of(src: &str) -> scadbeam::render::Prepared {
    scadbeam::pipeline::Job::from_text("/nonexistent/leaf.scad", "leaf.scad", src)
        .load()
        .expect("parses")
        .evaluate()
        .lower()
        .prepared(scadbeam::render::Facets::Auto)
}

/// The scene of `src` (one leaf) under the `multmatrix` of `tf`.
fn scene_under(tf: &DAffine3, src: &str) -> scadbeam::render::Prepared {
    scene_of(&format!("{} {src}", multmatrix(tf)))
}

impl BeamSpec {
    /// The beam of `kind` and the ray (origin, direction, parameter range) at `(s, t)`.
    fn of_kind(&self, kind: Kind, near: f64, far: f64) -> Beam {
        let (u, v) = self.basis();
        let c = [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)];
        let quad = c.map(|(x, y)| self.apex + u * (x * self.a * 5.0) + v * (y * self.b * 5.0));
        let dirs = c.map(|(x, y)| self.axis + u * (x * self.a) + v * (y * self.b));
        match kind {
            Kind::Pyramid => Beam::from_point(self.apex, dirs),
            Kind::Prism => Beam::from_parallel(quad, self.axis),
            Kind::HalfPrism => Beam::from_parallel_forward(quad, self.axis),
            Kind::Hull => {
                let p = Beam::from_point(self.apex, dirs);
                let n = dirs.map(|d| self.apex + d * near);
                let f = dirs.map(|d| self.apex + d * far);
                p.front_part(n, f, (self.axis, self.axis.dot(self.apex) + far))
            }
        }
    }

    fn ray_of_kind(&self, kind: Kind, s: f64, t: f64, near: f64, far: f64) -> (Ray, f64, f64) {
        let (u, v) = self.basis();
        let (x, y) = (2.0 * s - 1.0, 2.0 * t - 1.0);
        let o = self.apex + u * (x * self.a * 5.0) + v * (y * self.b * 5.0);
        let d = self.axis + u * (x * self.a) + v * (y * self.b);
        match kind {
            Kind::Pyramid => (Ray::new(self.apex, d), 0.0, f64::INFINITY),
            Kind::Prism => (Ray::new(o, self.axis), f64::NEG_INFINITY, f64::INFINITY),
            Kind::HalfPrism => (Ray::new(o, self.axis), 0.0, f64::INFINITY),
            Kind::Hull => (Ray::new(self.apex + d * near, d * (far - near)), 0.0, 1.0),
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(1500))]

    /// The scene-level candidate test the beam tracer uses (`Prepared::leaf_misses` and
    /// `Prepared::leaves_in`: box, middle-ray accept, exact shape, polyhedra face by face and
    /// through their BVH) keeps every leaf a ray of the beam crosses, for every kind of beam.
    #[test]
    fn a_leaf_any_ray_of_any_beam_crosses_is_in_the_list(
        src in leaf_source(),
        tf in transform(),
        spec in beam(),
        kind in kind(),
        near in 0.0f64..3.0,
        depth in 0.1f64..12.0,
        aim in v3(),
        aimed in any::<bool>(),
        samples in proptest::collection::vec((0.0f64..=1.0, 0.0f64..=1.0), 48),
        hint_shift in v3(),
    ) {
        let p = scene_under(&tf, &src);
        prop_assume!(p.leaf_count() == 1);
        let spec = aim_at(spec, &tf, aim, aimed);
        let far = near + depth;
        let f = spec.of_kind(kind, near, far);
        let dropped = p.leaf_misses(0, &f);
        // The same test with a separating-axis hint left by another beam (a neighbour: the
        // same beam moved a little, or any other), as the beam tracer's siblings use it.
        let mut hint = None;
        let mut other = spec.clone();
        other.apex += hint_shift;
        let _ = p.leaf_misses_hinted(0, &other.of_kind(kind, near, far), &mut hint);
        let dropped_hinted = p.leaf_misses_hinted(0, &f, &mut hint);
        let mut list = Vec::new();
        p.leaves_in(p.root().expect("a root"), &f, &mut list);
        for (s, t) in samples.iter().copied().chain([(0.0, 0.0), (1.0, 1.0), (0.5, 0.5)]) {
            let (r, t0, t1) = spec.ray_of_kind(kind, s, t, near, far);
            let hit = p.leaf_spans(0, &r).iter().any(|sp| sp.exit.t >= t0 && sp.enter.t <= t1);
            prop_assert!(!(hit && dropped), "{kind:?} ray {r:?} crosses `{src}` but leaf_misses dropped it");
            prop_assert!(!(hit && dropped_hinted), "{kind:?} ray {r:?} crosses `{src}` but leaf_misses_hinted dropped it (hint {hint:?})");
            prop_assert!(!hit || list == [0], "{kind:?} ray {r:?} crosses `{src}` but leaves_in left it out");
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]

    /// `Prepared::leaf_min_width`, which lets the finest level skip the light test when every
    /// possible caster is wide, never claims more than the leaf's thinnest width: the longest
    /// chord along any direction is at least that width. Random leaves, round and faceted,
    /// under random rotations, scales and (sometimes) shears.
    #[test]
    fn a_leafs_least_width_is_at_most_its_width_across_any_direction(
        src in prop_oneof![
            leaf_source(),
            // Faceted: coarse spheres and prisms are thinner than their boxes.
            (3u32..8).prop_map(|n| format!("sphere(1, $fn = {n});")),
            (3u32..8).prop_map(|n| format!("cylinder(r1 = 1, r2 = 0.5, h = 0.4, $fn = {n});")),
            // Extrusions: a convex section claims its width, others nothing.
            (0.05f64..2.0, 0.05f64..2.0, 0.05f64..2.0)
                .prop_map(|(w, d, h)| format!("linear_extrude({h}) square([{w}, {d}]);")),
            (3u32..9, 0.05f64..2.0).prop_map(|(n, h)| format!("linear_extrude({h}) circle(1, $fn = {n});")),
            Just("linear_extrude(1) difference() { square(2); translate([0.1, 0.1]) square(2); }".to_string()),
            Just("rotate_extrude($fn = 24) translate([1, 0]) square([0.1, 2]);".to_string()),
        ],
        tf in transform(),
        shear in -1.5f64..1.5,
        sheared in any::<bool>(),
        dirs in proptest::collection::vec(v3(), 12),
    ) {
        let tf = if sheared {
            tf * DAffine3::from_mat3(glam::DMat3::from_cols(
                DVec3::X,
                DVec3::new(shear, 1.0, 0.0),
                DVec3::Z,
            ))
        } else {
            tf
        };
        let p = scene_under(&tf, &src);
        prop_assume!(p.leaf_count() == 1);
        let claim = p.leaf_min_width(0);
        prop_assert!(claim >= 0.0 && claim.is_finite());
        if claim == 0.0 {
            return Ok(());
        }
        let v = p.leaf_hull_box(0).expect("a hull box");
        let mid = (v[0] + v[7]) * 0.5;
        let reach = v.iter().map(|q| (*q - mid).length()).fold(0.0, f64::max);
        for d in dirs.iter().filter(|d| d.length() > 1e-3) {
            let u = d.normalize();
            // The longest chord along `u`: lines through the middle and a grid across `u`
            // over the box (the least of the longest chords over all directions is the
            // thinnest width, so no direction's longest chord is shorter than that).
            let (a, b) = u.any_orthonormal_pair();
            let mut chord = 0.0f64;
            for i in -12..=12 {
                for j in -12..=12 {
                    let q = mid + (a * i as f64 + b * j as f64) * (reach / 12.0);
                    let ray = Ray::new(q - u * 1e3, u);
                    for sp in p.leaf_spans(0, &ray).iter() {
                        chord = chord.max(sp.exit.t - sp.enter.t);
                    }
                }
            }
            prop_assert!(
                claim <= chord * 1.02 + 1e-9,
                "claimed {claim} but the chord along {u:?} is {chord}"
            );
        }
    }
}

/// `tf` as an OpenSCAD `multmatrix` prefix.
fn multmatrix(tf: &DAffine3) -> String {
    let (m, t) = (tf.matrix3, tf.translation);
    format!(
        "multmatrix([[{}, {}, {}, {}], [{}, {}, {}, {}], [{}, {}, {}, {}], [0, 0, 0, 1]])",
        m.x_axis.x,
        m.y_axis.x,
        m.z_axis.x,
        t.x,
        m.x_axis.y,
        m.y_axis.y,
        m.z_axis.y,
        t.y,
        m.x_axis.z,
        m.y_axis.z,
        m.z_axis.z,
        t.z,
    )
}

/// `spec` turned towards `aim / 2`: near the origin, where the CSG operands overlap.
fn aimed(mut spec: BeamSpec, aim: DVec3) -> BeamSpec {
    let to = aim * 0.5 - spec.apex;
    if to.length() > 1e-6 {
        spec.axis = to.normalize();
    }
    spec
}

/// A random CSG operation of two or three leaves, each under its own transform.
fn csg_source() -> impl Strategy<Value = String> {
    (
        prop_oneof![Just("union"), Just("difference"), Just("intersection")],
        // Near the origin, so that the operands overlap.
        proptest::collection::vec(
            (
                leaf_source(),
                transform().prop_map(|mut tf| {
                    tf.translation *= 0.25;
                    tf
                }),
            ),
            2..=3,
        ),
    )
        .prop_map(|(op, leaves)| {
            let kids: Vec<String> = leaves
                .iter()
                .map(|(src, tf)| format!("{} {src}", multmatrix(tf)))
                .collect();
            format!("{op}() {{ {} }}", kids.join(" "))
        })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(600))]

    /// Under CSG (issue 19: the candidate lists are pruned by clip boxes and by dropping what is
    /// subtracted from nothing in the beam), the list the beam tracer starts a beam from
    /// (`leaves_in` of the root, then `prune_subtracted`) holds the leaf of every surface a ray
    /// of the beam sees: random unions, differences and intersections of two or three leaves.
    #[test]
    fn the_list_holds_every_surface_a_ray_of_the_beam_sees_under_csg(
        src in csg_source(),
        spec in beam(),
        aim in v3(),
        samples in proptest::collection::vec((0.0f64..=1.0, 0.0f64..=1.0), 64),
    ) {
        let p = scene_of(&src);
        let Some(root) = p.root() else { return Ok(()) };
        let spec = aimed(spec, aim);
        let kind = Kind::Pyramid;
        let f = spec.of_kind(kind, 0.0, 1.0);
        let mut list = Vec::new();
        p.leaves_in(root, &f, &mut list);
        list.sort_unstable();
        list.dedup();
        p.prune_subtracted(&mut list, 0, None);
        for (s, t) in samples.iter().copied().chain([(0.0, 0.0), (1.0, 1.0), (0.5, 0.5)]) {
            let (r, t0, t1) = spec.ray_of_kind(kind, s, t, 0.0, 1.0);
            if let Some(h) = p.trace(&r, t0, t1) {
                prop_assert!(
                    list.contains(&h.prim),
                    "ray {r:?} sees leaf {} of `{src}`, the list {list:?} left it out",
                    h.prim
                );
            }
        }
    }
}

/// The CSG property above is not vacuous: with the same generators, at least a tenth of the
/// rays meet a surface.
#[test]
fn csg_beams_see_surfaces() {
    use proptest::strategy::ValueTree;
    let mut runner = proptest::test_runner::TestRunner::deterministic();
    let strategy = (csg_source(), beam(), v3());
    let mut rays = 0usize;
    let mut seen = 0usize;
    for _ in 0..200 {
        let (src, spec, aim) = strategy.new_tree(&mut runner).expect("a case").current();
        let p = scene_of(&src);
        if p.root().is_none() {
            continue;
        }
        let spec = aimed(spec, aim);
        for k in 0..16 {
            let (s, t) = ((k % 4) as f64 / 3.0, (k / 4) as f64 / 3.0);
            let (r, t0, t1) = spec.ray_of_kind(Kind::Pyramid, s, t, 0.0, 1.0);
            rays += 1;
            seen += usize::from(p.trace(&r, t0, t1).is_some());
        }
    }
    eprintln!("csg beams: {seen} of {rays} rays see a surface");
    assert!(
        seen * 10 >= rays,
        "only {seen} of {rays} rays see a surface"
    );
}
