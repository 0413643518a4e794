//! `-o x.pov`: the normalised CSG tree as a POV-Ray 3.7 scene in native CSG, so that an
//! independent renderer draws the same analytic model (the cross-check of `docs/crosscheck.md`).
//!
//! What is written (specified in `docs/crosscheck.md`, "The POV-Ray scene"):
//! - every leaf as POV-Ray's own primitive in its canonical frame (`sphere`, `cylinder`/`cone`,
//!   `box`; `prism` for prisms and pyramid frusta and `lathe` for solids of revolution drawn
//!   exactly, see `pov_sweep`), or as a `mesh2` with an `inside_vector` (polyhedra, twisted
//!   extrusions, and round primitives that the `--facets` mode draws as OpenSCAD's polygons),
//!   then its `matrix` (local → world);
//! - unions (`merge` when the scene has a translucent leaf, so inner walls do not show), n-ary
//!   differences and intersections;
//! - each leaf's colour as the renderer picks it ([`preview_color`]: material, cutout for
//!   surfaces of subtracted leaves, the `#` and `%` colours), alpha below 1 as `transmit`;
//! - the camera of the PNG (explicit `location`/`direction`/`right`/`up` vectors, perspective
//!   or orthographic), so that pixel `(i, j)` sees along the same ray;
//! - the lights of the look: [`Look::Shaded`] is a constant ambient term, a shadowless
//!   parallel light along the eye-space up axis for the sky term, and the key light as a
//!   parallel light with shadows (unless `--shadows off`); [`Look::OpenScad`] is ambient 0.2
//!   and two shadowless parallel lights along `±(−1, 1, 1)` in eye space. POV-Ray's diffuse
//!   term `k · max(n·l, 0)` with the normal turned towards the viewer is the renderer's.
//!
//! The model lies between the lines `// scadbeam:model-begin` and `// scadbeam:model-end`, so
//! that the cross-check scripts can put a mesh in its place and keep camera and lights.

use std::fmt::Write;

use glam::{DAffine3, DVec3};

use crate::csg::{Csg, Leaf, Mesh, Primitive, Scene};
use crate::render::camera::{Camera, Projection};
use crate::render::intersect::{Facets, faceted_frustum_mesh, faceted_sphere_mesh, triangulate};
use crate::render::settings::{Look, RenderSettings};
use crate::render::shade::{
    self, AMBIENT_STRENGTH, KEY_LIGHT, KEY_STRENGTH, Rgba, Role, SKY_STRENGTH, preview_color,
};

/// The line before the model in a written scene.
pub const MODEL_BEGIN: &str = "// scadbeam:model-begin";
/// The line after the model in a written scene.
pub const MODEL_END: &str = "// scadbeam:model-end";

/// The direction POV-Ray casts its inside test along for `mesh2` solids: not parallel to any
/// axis or any face of the usual models, so that it rarely runs along an edge.
const INSIDE_VECTOR: [f64; 3] = [0.271_828, 0.577_215, 0.770_513];

/// The POV-Ray scene of `scene` seen through `camera`, lit and coloured as `settings` say,
/// with round primitives as `facets` draws them. `title` goes in the first comment line.
pub fn to_pov(
    scene: &Scene,
    camera: &Camera,
    settings: &RenderSettings,
    facets: Facets,
    title: &str,
) -> String {
    // `merge` (no inner walls) where translucency could show them: decided once for the
    // scene, so that the cost stays linear in the tree's size.
    let translucent = scene
        .root
        .iter()
        .chain(&scene.background)
        .chain(&scene.highlight)
        .any(any_translucent);
    let mut w = Writer {
        out: String::new(),
        facets,
        settings,
        translucent,
    };
    w.header(scene, camera, title);
    w.line(MODEL_BEGIN);
    if let Some(root) = &scene.root {
        w.node(root, Role::Material, false, 0);
    }
    w.line(MODEL_END);
    for (trees, role) in [
        (&scene.background, Role::Background),
        (&scene.highlight, Role::Highlight),
    ] {
        for t in trees {
            // Drawn over the model, translucent; they cast no shadow (the renderer's overlays
            // are not in the shadow rays' way).
            w.line("object {");
            w.node(t, role, false, 1);
            w.line("  no_shadow");
            w.line("}");
        }
    }
    w.out
}

struct Writer<'a> {
    out: String,
    facets: Facets,
    settings: &'a RenderSettings,
    /// Some leaf is translucent: unions are written as `merge`.
    translucent: bool,
}

/// Indentation stops growing past this depth (deep trees would otherwise be mostly spaces).
const MAX_INDENT: usize = 16;

/// A number as POV-Ray reads it: the shortest text that reads back as the same `f64`.
pub(super) fn num(x: f64) -> String {
    if !x.is_finite() {
        return "0".into();
    }
    if x == 0.0 {
        return "0".into();
    }
    let a = x.abs();
    if !(1e-6..1e15).contains(&a) {
        format!("{x:e}")
    } else {
        format!("{x}")
    }
}

fn vec3(v: DVec3) -> String {
    format!("<{}, {}, {}>", num(v.x), num(v.y), num(v.z))
}

/// POV-Ray's `matrix` (the images of the three axes, then the translation).
pub(super) fn matrix(t: &DAffine3) -> String {
    let m = &t.matrix3;
    let parts = [m.x_axis, m.y_axis, m.z_axis, t.translation]
        .iter()
        .flat_map(|v| [v.x, v.y, v.z])
        .map(num)
        .collect::<Vec<_>>();
    format!("matrix <{}>", parts.join(", "))
}

impl Writer<'_> {
    fn line(&mut self, s: &str) {
        self.out.push_str(s);
        self.out.push('\n');
    }

    fn header(&mut self, scene: &Scene, camera: &Camera, title: &str) {
        let s = self.settings;
        let title = title.replace(['\n', '\r'], " ");
        let _ = writeln!(
            self.out,
            "// {title}: written by scadbeam {} (`-o x.pov`)",
            env!("CARGO_PKG_VERSION")
        );
        self.line("// Render it as the cross-check does (docs/crosscheck.md):");
        let _ = writeln!(
            self.out,
            "//   povray -D +WT2 +W{} +H{} +FN8 File_Gamma=1.0 +A0.0 +AM2 +R5 -J +Ithis.pov +Oout.png",
            camera.width(),
            camera.height()
        );
        self.line("#version 3.7;");
        self.line(
            "global_settings { assumed_gamma 1.0 ambient_light rgb <1, 1, 1> max_trace_level 64 }",
        );
        // The camera: POV-Ray's ray through pixel (i, j) is
        // D + ((i + 0.5) / W − 0.5)·R + (0.5 − (j + 0.5) / H)·U, ours the same rays.
        let (w, h) = (camera.width() as f64, camera.height() as f64);
        let mid = camera.ray(w / 2.0, h / 2.0);
        let (left, right) = (camera.ray(0.0, h / 2.0), camera.ray(w, h / 2.0));
        let (top, bottom) = (camera.ray(w / 2.0, 0.0), camera.ray(w / 2.0, h));
        match camera.projection() {
            Projection::Perspective => {
                let _ = writeln!(
                    self.out,
                    "camera {{ perspective location {} direction {} right {} up {} }}",
                    vec3(mid.origin),
                    vec3(mid.dir),
                    vec3(right.dir - left.dir),
                    vec3(top.dir - bottom.dir)
                );
            }
            Projection::Orthogonal => {
                // OpenGL's orthogonal view starts 100·d behind the eye plane; so does this.
                let (_, far) = camera.clip();
                let loc = mid.origin - mid.dir * far;
                let _ = writeln!(
                    self.out,
                    "camera {{ orthographic location {} direction {} right {} up {} }}",
                    vec3(loc),
                    vec3(mid.dir),
                    vec3(right.origin - left.origin),
                    vec3(top.origin - bottom.origin)
                );
            }
        }
        let bg = s.scheme.background;
        // `--transparent`: the background lets everything through, which POV-Ray's alpha
        // output (`+UA`) writes as alpha 0.
        let _ = writeln!(
            self.out,
            "background {{ rgbt <{}, {}, {}, {}> }}",
            num(bg[0]),
            num(bg[1]),
            num(bg[2]),
            if s.transparent { 1 } else { 0 }
        );
        // Parallel lights from far outside the model.
        let b = crate::csg::preview_bounds(scene);
        let (centre, size) = if b.is_empty() {
            (DVec3::ZERO, 1.0)
        } else {
            ((b.min + b.max) / 2.0, (b.max - b.min).length().max(1e-9))
        };
        let far = 1000.0 * size + camera.distance().abs();
        let inv = camera.inverse_modelview();
        let world = |v: DVec3| inv.transform_vector3(v).normalize();
        let light = |out: &mut String, dir: DVec3, k: f64, shadows: bool| {
            let _ = writeln!(
                out,
                "light_source {{ {} color rgb <{k2}, {k2}, {k2}> parallel point_at {}{} }}",
                vec3(centre + dir * far),
                vec3(centre),
                if shadows { "" } else { " shadowless" },
                k2 = num(k)
            );
        };
        match s.look {
            Look::Shaded => {
                light(&mut self.out, world(KEY_LIGHT), KEY_STRENGTH, s.shadows);
                light(&mut self.out, world(DVec3::Y), SKY_STRENGTH, false);
                let _ = writeln!(
                    self.out,
                    "#declare SB_Finish = finish {{ ambient {} diffuse 1 brilliance 1 specular 0 phong 0 }}",
                    num(AMBIENT_STRENGTH)
                );
            }
            Look::OpenScad => {
                light(&mut self.out, world(shade::LIGHT0), 1.0, false);
                light(&mut self.out, world(-shade::LIGHT0), 1.0, false);
                let _ = writeln!(
                    self.out,
                    "#declare SB_Finish = finish {{ ambient {} diffuse 1 brilliance 1 specular 0 phong 0 }}",
                    num(shade::AMBIENT)
                );
            }
        }
        // The plain material, for the cross-check's meshes.
        let m = preview_color(&s.scheme, Role::Material, None);
        let _ = writeln!(
            self.out,
            "#declare SB_Material = texture {{ pigment {{ rgb <{}, {}, {}> }} finish {{ SB_Finish }} }}",
            num(m[0]),
            num(m[1]),
            num(m[2])
        );
    }

    fn indent(&mut self, depth: usize) {
        for _ in 0..depth.min(MAX_INDENT) {
            self.out.push_str("  ");
        }
    }

    /// Writes `node`; `cut`: an odd number of subtractions deep (its surfaces are cut walls).
    fn node(&mut self, node: &Csg, role: Role, cut: bool, depth: usize) {
        stacker::maybe_grow(64 * 1024, 1024 * 1024, || {
            self.node_inner(node, role, cut, depth)
        })
    }

    fn node_inner(&mut self, node: &Csg, role: Role, cut: bool, depth: usize) {
        let (kw, kids) = match node {
            Csg::Leaf(l) => return self.leaf(l, role, cut, depth),
            Csg::Union(k, _) if self.translucent => ("merge", k),
            Csg::Union(k, _) => ("union", k),
            Csg::Difference(k, _) => ("difference", k),
            Csg::Intersection(k, _) => ("intersection", k),
        };
        self.indent(depth);
        self.out.push_str(kw);
        self.out.push_str(" {\n");
        for (i, k) in kids.iter().enumerate() {
            let sub = matches!(node, Csg::Difference(..)) && i > 0;
            self.node(k, role, cut ^ sub, depth + 1);
        }
        self.indent(depth);
        self.out.push_str("}\n");
    }

    fn leaf(&mut self, l: &Leaf, role: Role, cut: bool, depth: usize) {
        let role = match role {
            Role::Material if cut && !l.flags.rendered => Role::Cutout,
            r => r,
        };
        let c = preview_color(&self.settings.scheme, role, l.color);
        self.indent(depth);
        let faceted = |n: u32| self.facets.faceted(n);
        match &l.primitive {
            Primitive::Sphere { fragments } if faceted(*fragments) => {
                let m = faceted_sphere_mesh((*fragments).max(3));
                self.mesh2(&m, depth);
            }
            Primitive::Sphere { .. } => self.out.push_str("sphere { <0, 0, 0>, 1\n"),
            Primitive::Frustum {
                r_bottom,
                r_top,
                fragments,
            } if faceted(*fragments) => {
                let m = faceted_frustum_mesh(*r_bottom, *r_top, (*fragments).max(3));
                self.mesh2(&m, depth);
            }
            Primitive::Frustum {
                r_bottom, r_top, ..
            } if r_bottom == r_top => {
                let _ = writeln!(
                    self.out,
                    "cylinder {{ <0, 0, 0>, <0, 0, 1>, {}",
                    num(*r_bottom)
                );
            }
            Primitive::Frustum {
                r_bottom, r_top, ..
            } => {
                let _ = writeln!(
                    self.out,
                    "cone {{ <0, 0, 0>, {}, <0, 0, 1>, {}",
                    num(*r_bottom),
                    num(*r_top)
                );
            }
            Primitive::Cube => self.out.push_str("box { <0, 0, 0>, <1, 1, 1>\n"),
            Primitive::Polyhedron(m) => self.mesh2(m, depth),
            Primitive::Extrusion(e) => match super::pov_sweep::prism(e) {
                Some(s) => self.out.push_str(&s),
                None if self.facets == Facets::Exact => self.mesh2(&e.faceted, depth),
                None => match crate::render::extruded::smooth_mesh(e) {
                    Some(m) => self.mesh2(&m, depth),
                    None => self.mesh2(&e.faceted, depth),
                },
            },
            Primitive::Revolution(r) => match (faceted(r.fragments), super::pov_sweep::lathe(r)) {
                (false, Some(s)) => self.out.push_str(&s),
                _ => self.mesh2(&r.faceted, depth),
            },
        }
        self.indent(depth + 1);
        let _ = writeln!(self.out, "{}", texture(c));
        self.indent(depth + 1);
        let _ = writeln!(self.out, "{}", matrix(&l.transform));
        self.indent(depth);
        self.out.push_str("}\n");
    }

    /// Opens a `mesh2` of `m` (its faces triangulated); a mesh without triangles is written as
    /// the empty set.
    fn mesh2(&mut self, m: &Mesh, depth: usize) {
        let tris = triangulate(m);
        if tris.is_empty() {
            // The empty set: the slab z ≥ 1 and z ≤ −1.
            self.out
                .push_str("intersection { plane { z, -1 } plane { -z, -1 }\n");
            return;
        }
        self.out.push_str("mesh2 {\n");
        self.indent(depth + 1);
        let _ = write!(self.out, "vertex_vectors {{ {}", m.points.len());
        for p in &m.points {
            let _ = write!(self.out, ", {}", vec3(*p));
        }
        self.out.push_str(" }\n");
        self.indent(depth + 1);
        let _ = write!(self.out, "face_indices {{ {}", tris.len());
        for (_, [a, b, c]) in &tris {
            let _ = write!(self.out, ", <{a}, {b}, {c}>");
        }
        self.out.push_str(" }\n");
        self.indent(depth + 1);
        let [x, y, z] = INSIDE_VECTOR;
        let _ = writeln!(self.out, "inside_vector <{x}, {y}, {z}>");
    }
}

/// A leaf's texture: its colour (alpha below 1 as `transmit`) with the look's finish.
fn texture(c: Rgba) -> String {
    let t = 1.0 - c[3].clamp(0.0, 1.0);
    let rgb = format!("{}, {}, {}", num(c[0]), num(c[1]), num(c[2]));
    if t > 0.0 {
        format!(
            "texture {{ pigment {{ rgbt <{rgb}, {}> }} finish {{ SB_Finish }} }}",
            num(t)
        )
    } else {
        format!("texture {{ pigment {{ rgb <{rgb}> }} finish {{ SB_Finish }} }}")
    }
}

/// Whether a leaf of `node` is translucent (its own colour's alpha below 1).
fn any_translucent(node: &Csg) -> bool {
    stacker::maybe_grow(64 * 1024, 1024 * 1024, || match node {
        Csg::Leaf(l) => l.color.is_some_and(|c| c[3] < 1.0),
        Csg::Union(k, _) | Csg::Difference(k, _) | Csg::Intersection(k, _) => {
            k.iter().any(any_translucent)
        }
    })
}
