//! Conservative beam culling (issue 5): whenever a ray inside a beam hits a primitive, the
//! primitive's beam test keeps it; checked with proptest over random primitives, affine
//! transforms and beams, perspective and parallel.

use glam::{DAffine3, DQuat, DVec3};
use proptest::prelude::*;
use scadbeam::csg::Primitive;
use scadbeam::render::Ray;
use scadbeam::render::beam::Frustum;
use scadbeam::render::intersect::{LeafShape, Shape};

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

    fn frustum(&self) -> Frustum {
        let (u, v) = self.basis();
        let c = [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)];
        if self.parallel {
            let o = c.map(|(x, y)| self.apex + u * (x * self.a * 5.0) + v * (y * self.b * 5.0));
            Frustum::from_parallel(o, self.axis)
        } else {
            let d = c.map(|(x, y)| self.axis + u * (x * self.a) + v * (y * self.b));
            Frustum::from_point(self.apex, d)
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
        let mut spec = spec;
        if aimed {
            let target = tf.translation + aim * 2.0;
            if (target - spec.apex).length() > 1e-6 {
                spec.axis = (target - spec.apex).normalize();
            }
        }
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

/// The test is not vacuous: most random beams aimed away from a unit sphere at the origin are
/// culled, and a beam aimed at it never is.
#[test]
fn beams_that_miss_are_culled() {
    let p = Primitive::Sphere { fragments: 30 };
    let away = Frustum::from_point(
        DVec3::new(0.0, 0.0, 10.0),
        [
            DVec3::new(-0.1, -0.1, 1.0),
            DVec3::new(0.1, -0.1, 1.0),
            DVec3::new(0.1, 0.1, 1.0),
            DVec3::new(-0.1, 0.1, 1.0),
        ],
    );
    assert!(away.to_local(&DAffine3::IDENTITY).misses_primitive(&p));
    let beside = Frustum::from_point(
        DVec3::new(5.0, 0.0, 10.0),
        [
            DVec3::new(-0.1, -0.1, -1.0),
            DVec3::new(0.1, -0.1, -1.0),
            DVec3::new(0.1, 0.1, -1.0),
            DVec3::new(-0.1, 0.1, -1.0),
        ],
    );
    assert!(beside.to_local(&DAffine3::IDENTITY).misses_primitive(&p));
    let at = Frustum::from_point(
        DVec3::new(0.0, 0.0, 10.0),
        [
            DVec3::new(-0.1, -0.1, -1.0),
            DVec3::new(0.1, -0.1, -1.0),
            DVec3::new(0.1, 0.1, -1.0),
            DVec3::new(-0.1, 0.1, -1.0),
        ],
    );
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
    let planes_only = Frustum {
        kind: scadbeam::render::beam::BeamKind::Planes,
        ..at.to_local(&off(1.45))
    };
    assert!(
        !planes_only.misses_primitive(&p),
        "side planes alone keep it"
    );
    // A diamond beam (|x| + |y| <= 1.4 at z = 0) and a box just past its tip: no side plane
    // separates them (x + y over the box goes down to 1.25), the box's own face normal does
    // (the box starts at x = 1.45, the beam ends at 1.4): the separating-axis test drops it.
    let diamond = Frustum::from_point(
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
    let planes_only = Frustum {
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
