//! The box OpenSCAD 2021.01's preview frames its default camera on: the union of the boxes of
//! the normalised model's products, each the union of its positive leaves' mesh boxes
//! ([`Leaf::mesh_bounds`]: what OpenSCAD draws, not the exact shape).

use glam::DVec3;

use super::{Aabb, Csg, Leaf, Primitive, Scene};

/// The largest number of product boxes [`preview_bounds`] keeps for one intersection before it
/// merges them (the result is then a superset of OpenSCAD's box).
pub const MAX_PRODUCT_BOXES: usize = 4096;

/// The box OpenSCAD 2021.01's preview frames the default camera on
/// (`OpenCSGRenderer::getBoundingBox`): the union over the products of the normalised model,
/// of the `#` subtrees and of the `%` subtrees, of each product's box. A product's box is the
/// union (not the intersection: "FIXME: Should intersect rather than extend" in
/// `CSGProduct::getBoundingBox`) of its positive leaves' boxes; subtracted leaves do not
/// count, and a product whose leaves' boxes do not all overlap is pruned. Normalisation turns
/// a subtraction inside a subtraction into a positive product (`a − (b − c)` gives
/// `(a − b) ∪ (a ∩ c)`), so `c` counts where it overlaps `a`. Each leaf's box is the 8-corner
/// transform of its *mesh*'s box ([`Leaf::mesh_bounds`]).
pub fn preview_bounds(scene: &Scene) -> Aabb {
    let mut b = Aabb::EMPTY;
    let trees = scene
        .root
        .iter()
        .chain(&scene.highlight)
        .chain(&scene.background);
    for t in trees {
        for p in products(t) {
            b = b.union(p.extent);
        }
    }
    b
}

/// One product of a normal form, as far as its box goes.
#[derive(Clone)]
struct Product {
    /// The union of its positive leaves' boxes (what OpenSCAD frames).
    extent: Aabb,
    /// Their intersection (empty: the product is pruned).
    common: Aabb,
    /// The products of what it subtracts (they become positive when it is subtracted).
    holes: Vec<Product>,
}

/// The surviving products of `c`'s normal form.
fn products(c: &Csg) -> Vec<Product> {
    stacker::maybe_grow(128 * 1024, 4 * 1024 * 1024, || match c {
        Csg::Leaf(l) => {
            let b = l.mesh_bounds();
            if b.is_empty() {
                vec![]
            } else {
                vec![Product {
                    extent: b,
                    common: b,
                    holes: vec![],
                }]
            }
        }
        Csg::Union(k, _) => capped(k.iter().flat_map(products).collect()),
        Csg::Difference(k, _) => {
            let Some((first, rest)) = k.split_first() else {
                return vec![];
            };
            let subs: Vec<Product> = rest.iter().flat_map(products).collect();
            let mut out = Vec::new();
            for mut p in products(first) {
                // p − q = (p − q's positives) ∪ (p ∩ q's holes); a q whose box misses p's is
                // pruned (`CSGOperation::createCSGNode` returns p).
                let touching: Vec<&Product> = subs
                    .iter()
                    .filter(|q| !p.common.intersection(q.common).is_empty())
                    .collect();
                for q in &touching {
                    out.extend(q.holes.iter().filter_map(|h| meet(&p, h)));
                }
                p.holes.extend(touching.into_iter().cloned());
                out.push(p);
            }
            capped(out)
        }
        Csg::Intersection(k, _) => {
            let mut acc: Option<Vec<Product>> = None;
            for kid in k {
                let ps = products(kid);
                acc = Some(match acc {
                    None => ps,
                    Some(a) => {
                        let mut out = Vec::new();
                        for x in &a {
                            for y in &ps {
                                out.extend(meet(x, y));
                            }
                        }
                        capped(out)
                    }
                });
                if acc.as_ref().is_some_and(Vec::is_empty) {
                    break;
                }
            }
            acc.unwrap_or_default()
        }
    })
}

/// The product of two products, unless their boxes do not overlap (pruned).
fn meet(x: &Product, y: &Product) -> Option<Product> {
    let common = x.common.intersection(y.common);
    if common.is_empty() {
        return None;
    }
    let mut holes = x.holes.clone();
    holes.extend(y.holes.iter().cloned());
    Some(Product {
        extent: x.extent.union(y.extent),
        common,
        holes,
    })
}

/// Keeps a product list to [`MAX_PRODUCT_BOXES`]: beyond it, one product covering all (the box
/// is then a superset of OpenSCAD's).
fn capped(v: Vec<Product>) -> Vec<Product> {
    let size: usize = v.iter().map(|p| 1 + p.holes.len()).sum();
    if size <= MAX_PRODUCT_BOXES {
        return v;
    }
    let all = |v: &[Product]| v.iter().fold(Aabb::EMPTY, |b, p| b.union(p.extent));
    let extent = all(&v);
    let holes: Vec<Product> = v.iter().flat_map(|p| p.holes.iter().cloned()).collect();
    let hole = all(&holes);
    vec![Product {
        extent,
        common: extent,
        holes: if hole.is_empty() {
            vec![]
        } else {
            vec![Product {
                extent: hole,
                common: hole,
                holes: vec![],
            }]
        },
    }]
}

impl Leaf {
    /// The world box of the mesh OpenSCAD builds for this leaf: the 8-corner transform of the
    /// local polygon's box (a sphere's rings do not reach its poles; an n-gon's extent depends
    /// on where its vertices fall). Exact shapes and polyhedra: their own box.
    pub fn mesh_bounds(&self) -> Aabb {
        let local = match &self.primitive {
            Primitive::Sphere { fragments } => {
                let n = (*fragments).max(3);
                let rings = n.div_ceil(2);
                // Ring i at polar angle 180 (i + 0.5) / rings: the top ring is the highest
                // point, the ring nearest the equator the widest.
                let polar = |i: u32| 180.0 * (i as f64 + 0.5) / rings as f64;
                let z = cos_deg(polar(0));
                let mid = (rings - 1) / 2;
                let r = sin_deg(polar(mid)).max(sin_deg(polar((mid + 1).min(rings - 1))));
                let (lo, hi) = ngon_box(n);
                Aabb {
                    min: DVec3::new(lo.x * r, lo.y * r, -z),
                    max: DVec3::new(hi.x * r, hi.y * r, z),
                }
            }
            Primitive::Frustum {
                r_bottom,
                r_top,
                fragments,
            } => {
                let r = r_bottom.max(*r_top);
                let (lo, hi) = ngon_box((*fragments).max(3));
                Aabb {
                    min: DVec3::new(lo.x * r, lo.y * r, 0.0),
                    max: DVec3::new(hi.x * r, hi.y * r, 1.0),
                }
            }
            Primitive::Extrusion(e) if e.flat => {
                let (lo, hi) = e.region.outlines.iter().flatten().fold(
                    (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY)),
                    |(lo, hi), p| (lo.min(p.extend(0.5)), hi.max(p.extend(0.5))),
                );
                Aabb { min: lo, max: hi }
            }
            // OpenSCAD frames what it draws: the mesh of an extrusion or a revolution.
            Primitive::Extrusion(_) | Primitive::Revolution(_) => self
                .primitive
                .mesh()
                .map_or(&[][..], |m| &m.points[..])
                .iter()
                .fold(Aabb::EMPTY, |b, p| b.union(Aabb { min: *p, max: *p })),
            Primitive::Cube | Primitive::Polyhedron(_) => return self.bounds,
        };
        local.transformed(&self.transform)
    }
}

/// The box of the unit n-gon with vertices at `360 j / n` degrees (min and max corner in x, y).
fn ngon_box(n: u32) -> (DVec3, DVec3) {
    // The vertex nearest each axis direction bounds the polygon there.
    let near = |deg: f64| -> [f64; 2] {
        let j = (deg * n as f64 / 360.0).floor();
        let mut best = [f64::INFINITY, f64::NEG_INFINITY];
        for k in [j - 1.0, j, j + 1.0, j + 2.0] {
            let a = 360.0 * k / n as f64;
            let v = if deg == 0.0 || deg == 180.0 {
                cos_deg(a)
            } else {
                sin_deg(a)
            };
            best = [best[0].min(v), best[1].max(v)];
        }
        best
    };
    let lo = DVec3::new(near(180.0)[0], near(270.0)[0], 0.0);
    let hi = DVec3::new(near(0.0)[1], near(90.0)[1], 0.0);
    (lo, hi)
}

/// `sin` of degrees, exact at multiples of 90° (as OpenSCAD's `sin_degrees`).
fn sin_deg(a: f64) -> f64 {
    let r = a.rem_euclid(360.0);
    if r % 90.0 == 0.0 {
        [0.0, 1.0, 0.0, -1.0][(r / 90.0) as usize]
    } else {
        r.to_radians().sin()
    }
}

/// `cos` of degrees, exact at multiples of 90°.
fn cos_deg(a: f64) -> f64 {
    sin_deg(a + 90.0)
}
