//! The point sampler: what one ray through the image sees, shaded in one of two looks, with
//! shadow rays towards the key light and translucent layers in depth order. The supersampler
//! and `--aa none` take one such sample per sub-pixel position or pixel centre; the beam
//! tracer shades its corner rays with it.
//!
//! What one sample sees, as OpenSCAD's preview draws it (`OpenCSGRenderer::renderCSGProducts`):
//! the model's first surface, and through it more of the model where that surface is
//! translucent (a `color()` alpha below 1); then the surfaces of the `%` trees and of the `#`
//! trees that lie in front of (or on) the first opaque surface, translucent, composited far to
//! near over it. The background is the scheme's, or transparent with
//! [`RenderSettings::transparent`].

use glam::DVec3;

use super::camera::Camera;
use super::ray::{Hit, Ray};
use super::scene::{NodeId, NodeMask, Prepared};
use super::settings::{Look, RenderSettings};
use super::shade::{self, AMBIENT_STRENGTH, KEY_LIGHT, KEY_STRENGTH, Rgba, Role, SKY_STRENGTH};
use super::stats::RenderStats;

/// The point sampler's scratch space, one per worker.
#[derive(Default)]
pub(super) struct SampleScratch {
    /// Translucent layers along the current ray: depth and premultiplied colour.
    pub(super) layers: Vec<(f64, Rgba)>,
    /// The nodes that matter to the current tile's rays.
    pub(super) mask: NodeMask,
}

/// A lit surface as [`Tracer::surface_detail`] reports it.
#[derive(Clone, Copy, Debug)]
pub(super) struct SurfaceShade {
    /// The colour, premultiplied.
    pub(super) color: Rgba,
    /// The colour without the key light (as in a shadow), premultiplied.
    pub(super) unlit: Rgba,
    /// Opaque (alpha 1).
    pub(super) opaque: bool,
    /// The key light falls on this side of the surface (and shadows are drawn).
    pub(super) facing: bool,
    /// Facing and not shadowed.
    pub(super) lit: bool,
}

/// Everything a sample needs, resolved once per render.
pub(super) struct Tracer<'a> {
    pub(super) scene: &'a Prepared,
    pub(super) camera: &'a Camera,
    pub(super) settings: &'a RenderSettings,
    pub(super) t_near: f64,
    pub(super) t_far: f64,
    /// The key light in world space (towards the light).
    pub(super) light: DVec3,
    /// Offset of shadow-ray origins along the normal (relative to the scene's size).
    pub(super) shadow_eps: f64,
    /// The scene's size (for relative tolerances).
    pub(super) size: f64,
    /// The background, premultiplied.
    pub(super) background: Rgba,
    /// Whether any surface can be translucent (else a sample stops at its first hit).
    pub(super) overlays: bool,
    /// The beam tracer records its split regions (for `--debug-subdivision`).
    pub(super) record: bool,
}

impl<'a> Tracer<'a> {
    pub(super) fn new(
        scene: &'a Prepared,
        camera: &'a Camera,
        settings: &'a RenderSettings,
    ) -> Tracer<'a> {
        let (t_near, t_far) = camera.clip();
        let size = scene.root().map_or(1.0, |r| {
            let b = scene.bounds(r);
            if b.is_empty() {
                1.0
            } else {
                (b.max - b.min)
                    .length()
                    .max(b.max.abs().max(b.min.abs()).max_element())
            }
        });
        let bg = settings.scheme.background;
        let background = if settings.transparent {
            [0.0; 4]
        } else {
            [bg[0], bg[1], bg[2], 1.0]
        };
        Tracer {
            scene,
            camera,
            settings,
            t_near,
            t_far,
            light: camera
                .inverse_modelview()
                .transform_vector3(KEY_LIGHT)
                .normalize(),
            shadow_eps: 1e-9 * size.max(1e-300),
            size,
            background,
            overlays: !scene.background().is_empty() || !scene.highlight().is_empty(),
            record: false,
        }
    }

    /// Straight 8-bit RGBA of a premultiplied colour.
    pub(super) fn finish(&self, c: Rgba) -> [u8; 4] {
        let a = c[3];
        if a <= 0.0 {
            return [0, 0, 0, 0];
        }
        let straight = if a >= 1.0 {
            c
        } else {
            [c[0] / a, c[1] / a, c[2] / a, a]
        };
        shade::to_rgba8(straight)
    }

    /// The premultiplied colour seen along the ray through pixel-coordinate point `(px, py)`.
    pub(super) fn sample(
        &self,
        px: f64,
        py: f64,
        scratch: &mut SampleScratch,
        stats: &mut RenderStats,
    ) -> Rgba {
        stats.primary_rays += 1;
        let ray = self.camera.ray(px, py);
        let (t0, t1) = (self.t_near, self.t_far);
        let first = self.scene.trace_masked(&ray, t0, t1, &scratch.mask);
        self.compose(&ray, first, scratch, stats)
    }

    /// The premultiplied colour seen along `ray`, whose first model surface is `first`.
    pub(super) fn compose(
        &self,
        ray: &Ray,
        first: Option<Hit>,
        scratch: &mut SampleScratch,
        stats: &mut RenderStats,
    ) -> Rgba {
        let ray = *ray;
        let t1 = self.t_far;
        if !self.overlays {
            match first {
                None => return self.background,
                Some(h) => {
                    let (c, _) = self.surface(&ray, &h, self.model_role(&h), stats);
                    if c[3] >= 1.0 {
                        return c;
                    }
                }
            }
        }
        // The general case: translucent model surfaces and overlays, far to near.
        let layers = &mut scratch.layers;
        layers.clear();
        let mut base = self.background;
        let mut t_opaque = t1;
        if let (Some(h), Some(root)) = (first, self.scene.root()) {
            let (c, opaque) = self.surface(&ray, &h, self.model_role(&h), stats);
            if opaque {
                base = c;
                t_opaque = h.t;
            } else {
                layers.push((h.t, c));
                // Further model surfaces behind it, until an opaque one.
                for sp in self.scene.spans_in(root, &ray, h.t, t1) {
                    for b in [sp.enter, sp.exit] {
                        if !(b.t > h.t) || b.t > t1 || b.t > t_opaque {
                            continue;
                        }
                        let (c, opaque) = self.surface(&ray, &b, self.model_role(&b), stats);
                        if opaque {
                            base = c;
                            t_opaque = b.t;
                            break;
                        }
                        layers.push((b.t, c));
                    }
                    if t_opaque < t1 {
                        break;
                    }
                }
                layers.retain(|l| l.0 < t_opaque);
            }
        }
        // `%` and `#` trees: translucent, drawn where they are not behind the model (OpenGL's
        // GL_LEQUAL depth test: a surface exactly on the model's is drawn).
        let limit = t_opaque + t_opaque.abs() * 1e-12;
        for (trees, role) in [
            (self.scene.background(), Role::Background),
            (self.scene.highlight(), Role::Highlight),
        ] {
            for &tree in trees {
                self.overlay(tree, role, &ray, limit, layers, stats);
            }
        }
        layers.sort_by(|a, b| b.0.total_cmp(&a.0));
        let mut acc = base;
        for (_, c) in layers.iter() {
            acc = shade::over(*c, acc);
        }
        acc
    }

    /// A model surface's role: cut walls take the cutout colour, except inside `render()`.
    pub(super) fn model_role(&self, h: &Hit) -> Role {
        let rendered = self.scene.leaf(h.prim).is_some_and(|l| l.flags.rendered);
        if h.cut && !rendered {
            Role::Cutout
        } else {
            Role::Material
        }
    }

    /// Adds the surfaces of `tree` along `ray` up to `limit` as translucent layers.
    fn overlay(
        &self,
        tree: NodeId,
        role: Role,
        ray: &Ray,
        limit: f64,
        layers: &mut Vec<(f64, Rgba)>,
        stats: &mut RenderStats,
    ) {
        for sp in self.scene.spans_in(tree, ray, self.t_near, limit) {
            for b in [sp.enter, sp.exit] {
                if b.t < self.t_near || b.t > limit {
                    continue;
                }
                let (c, _) = self.surface(ray, &b, role, stats);
                layers.push((b.t, c));
                if sp.is_surface() {
                    break;
                }
            }
        }
    }

    /// The lit, premultiplied colour of a surface and whether it is opaque.
    fn surface(&self, ray: &Ray, h: &Hit, role: Role, stats: &mut RenderStats) -> (Rgba, bool) {
        let s = self.surface_detail(ray, h, role, stats, None);
        (s.color, s.opaque)
    }

    /// The lit surface: colours with and without the key light, and whether it falls here.
    /// `lit_hint` (the beam tracer's light-uniform regions) stands in for the shadow ray.
    pub(super) fn surface_detail(
        &self,
        ray: &Ray,
        h: &Hit,
        role: Role,
        stats: &mut RenderStats,
        lit_hint: Option<bool>,
    ) -> SurfaceShade {
        let user = self.scene.leaf(h.prim).and_then(|l| l.color);
        let base = shade::preview_color(&self.settings.scheme, role, user);
        let alpha = base[3].clamp(0.0, 1.0);
        let (lit_c, unlit_c, facing, lit) = match self.settings.look {
            Look::OpenScad => {
                let c = shade::openscad_look(base, self.camera.eye_normal(h.normal));
                (c, c, false, true)
            }
            Look::Shaded => self.shaded(ray, h, base, role, stats, lit_hint),
        };
        let pm = |c: Rgba| [c[0] * alpha, c[1] * alpha, c[2] * alpha, alpha];
        SurfaceShade {
            color: pm(lit_c),
            unlit: pm(unlit_c),
            opaque: alpha >= 1.0,
            facing,
            lit,
        }
    }

    /// Where a shadow ray from the surface point `p` with normal `n` (facing the light) starts.
    pub(super) fn shadow_origin(&self, p: DVec3, n: DVec3) -> DVec3 {
        p + n * (self.shadow_eps * (1.0 + p.abs().max_element()))
    }

    /// [`Look::Shaded`]: ambient from the viewer's side and the sky, plus the key light where
    /// it is not shadowed by the model. Returns the lit and the unlit colour, whether the light
    /// falls on this side with shadows drawn, and whether it reaches the point.
    fn shaded(
        &self,
        ray: &Ray,
        h: &Hit,
        base: Rgba,
        role: Role,
        stats: &mut RenderStats,
        lit_hint: Option<bool>,
    ) -> (Rgba, Rgba, bool, bool) {
        let mut n = h.normal;
        if n.dot(ray.dir) > 0.0 {
            n = -n;
        }
        let n_eye = self.camera.eye_normal(n);
        let k0 = AMBIENT_STRENGTH + SKY_STRENGTH * n_eye.y.max(0.0);
        let mut k = k0;
        let diffuse = n.dot(self.light);
        let mut facing = false;
        let mut lit = false;
        if diffuse > 0.0 {
            lit = if self.settings.shadows && matches!(role, Role::Material | Role::Cutout) {
                facing = true;
                match lit_hint {
                    Some(l) => l,
                    None => {
                        stats.shadow_rays += 1;
                        let o = self.shadow_origin(ray.at(h.t), n);
                        let shadow = Ray::new(o, self.light);
                        self.scene.trace(&shadow, 0.0, f64::INFINITY).is_none()
                    }
                }
            } else {
                true
            };
            if lit {
                k += KEY_STRENGTH * diffuse;
            }
        }
        let ch = |c: f64, k: f64| (c * k).clamp(0.0, 1.0);
        (
            [ch(base[0], k), ch(base[1], k), ch(base[2], k), base[3]],
            [ch(base[0], k0), ch(base[1], k0), ch(base[2], k0), base[3]],
            facing,
            lit,
        )
    }
}
