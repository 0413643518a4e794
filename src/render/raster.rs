//! Turning a prepared scene and a camera into pixels: primary rays (one per pixel centre, or
//! N×N stratified samples), shading in one of two looks, shadow rays, translucent layers in
//! depth order, and rayon over image tiles.
//!
//! Every pixel is a pure function of the scene, the camera, the settings and its own
//! coordinates: tiles are rendered in any order on any number of threads and copied into the
//! image by position, so the bits never depend on `--threads`.
//!
//! What one sample sees, as OpenSCAD's preview draws it (`OpenCSGRenderer::renderCSGProducts`):
//! the model's first surface, and through it more of the model where that surface is
//! translucent (a `color()` alpha below 1); then the surfaces of the `%` trees and of the `#`
//! trees that lie in front of (or on) the first opaque surface, translucent, composited far to
//! near over it. The background is the scheme's, or transparent with
//! [`RenderSettings::transparent`].

use glam::DVec3;
use rayon::prelude::*;

use super::camera::Camera;
use super::ray::{Hit, Ray};
use super::scene::{NodeId, NodeMask, Prepared};
use super::shade::{self, ColorScheme, Rgba, Role};

/// Tiles are this many pixels square (the last row and column may be smaller).
pub const TILE: u32 = 32;

/// The largest `N` of `--aa ss:N` (N² samples per pixel).
pub const MAX_SUPERSAMPLE: u32 = 16;

/// The most worker threads a render starts (more is clamped; the command line refuses it).
pub const MAX_THREADS: usize = 256;

/// The largest image side accepted, in pixels.
pub const MAX_IMAGE_SIDE: u32 = 16384;

/// The most samples (pixels × samples per pixel) one render may take: 2³⁰, some minutes of
/// work, so that no flag combination turns into an endless run.
pub const MAX_SAMPLES: u64 = 1 << 30;

/// How surfaces are lit.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Look {
    /// scadbeam's look (the default): a key light with hard shadows, soft ambient light from
    /// above, so that depth reads at a glance.
    #[default]
    Shaded,
    /// OpenSCAD's preview lighting, `c·(0.2 + |n_eye·normalize(−1,1,1)|)`, no shadows
    /// (`--look openscad`).
    OpenScad,
}

impl Look {
    /// Parses `default`/`shaded` or `openscad`.
    pub fn parse(s: &str) -> Option<Look> {
        match s.to_ascii_lowercase().as_str() {
            "default" | "shaded" | "scadbeam" => Some(Look::Shaded),
            "openscad" => Some(Look::OpenScad),
            _ => None,
        }
    }
}

/// The baseline antialiasing modes (the beam tracer is measured against them).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Antialias {
    /// One ray through each pixel centre (`--aa none`).
    #[default]
    None,
    /// N×N stratified samples per pixel, one in each cell of an N×N grid at a position that is
    /// a pure function of the pixel and the sample index (`--aa ss:N`).
    Supersample(u32),
}

impl Antialias {
    /// Parses `none` or `ss:N` (1 ≤ N ≤ [`MAX_SUPERSAMPLE`]).
    pub fn parse(s: &str) -> Result<Antialias, String> {
        let s = s.trim().to_ascii_lowercase();
        if s == "none" {
            return Ok(Antialias::None);
        }
        if let Some(n) = s.strip_prefix("ss:") {
            return match n.parse::<u32>() {
                Ok(n) if (1..=MAX_SUPERSAMPLE).contains(&n) => Ok(Antialias::Supersample(n)),
                _ => Err(format!(
                    "`ss:{n}`: N must be a whole number from 1 to {MAX_SUPERSAMPLE}"
                )),
            };
        }
        Err(format!(
            "unknown antialiasing `{s}` (expected `none` or `ss:N`)"
        ))
    }

    /// Samples per pixel.
    pub fn samples(self) -> u32 {
        match self {
            Antialias::None => 1,
            Antialias::Supersample(n) => n * n,
        }
    }
}

/// How to render (independent of how the model was evaluated and of the camera).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RenderSettings {
    /// The lighting.
    pub look: Look,
    /// Antialiasing.
    pub aa: Antialias,
    /// Shadow rays towards the key light ([`Look::Shaded`] only).
    pub shadows: bool,
    /// The colours.
    pub scheme: ColorScheme,
    /// A transparent background (RGBA output) instead of the scheme's.
    pub transparent: bool,
    /// Worker threads; `0` means one per core; at most [`MAX_THREADS`].
    pub threads: usize,
}

impl Default for RenderSettings {
    fn default() -> RenderSettings {
        RenderSettings {
            look: Look::Shaded,
            aa: Antialias::None,
            shadows: true,
            scheme: ColorScheme::CORNFIELD,
            transparent: false,
            threads: 0,
        }
    }
}

/// What a render counted.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct RenderStats {
    /// Rays from the camera.
    pub primary_rays: u64,
    /// Rays towards the light.
    pub shadow_rays: u64,
}

impl std::ops::AddAssign for RenderStats {
    fn add_assign(&mut self, o: RenderStats) {
        self.primary_rays += o.primary_rays;
        self.shadow_rays += o.shadow_rays;
    }
}

/// A rendered image: straight (not premultiplied) RGBA, row-major from the top-left.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Image {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// `width * height` pixels.
    pub pixels: Vec<[u8; 4]>,
}

impl Image {
    /// The pixel at column `x`, row `y` (row 0 at the top).
    pub fn get(&self, x: u32, y: u32) -> [u8; 4] {
        self.pixels[(y * self.width + x) as usize]
    }

    /// Encodes the image as PNG: RGBA if `alpha`, else RGB (alpha dropped).
    pub fn to_png(&self, alpha: bool) -> Result<Vec<u8>, image::ImageError> {
        use image::ImageEncoder;
        let mut out = Vec::new();
        let enc = image::codecs::png::PngEncoder::new(&mut out);
        if alpha {
            let bytes: Vec<u8> = self.pixels.iter().flatten().copied().collect();
            enc.write_image(
                &bytes,
                self.width,
                self.height,
                image::ExtendedColorType::Rgba8,
            )?;
        } else {
            let bytes: Vec<u8> = self
                .pixels
                .iter()
                .flat_map(|p| [p[0], p[1], p[2]])
                .collect();
            enc.write_image(
                &bytes,
                self.width,
                self.height,
                image::ExtendedColorType::Rgb8,
            )?;
        }
        Ok(out)
    }
}

/// The key light of [`Look::Shaded`], in eye space (towards the light), unit length:
/// `normalize(−1, 1.6, 0.6)`, from the upper left of the picture and a little from the
/// viewer's side, so that shadows fall down and right, in front of what casts them.
pub const KEY_LIGHT: DVec3 = DVec3::new(
    -0.505_076_272_276_105_3,
    0.808_122_035_641_768_7,
    0.303_045_763_365_663_2,
);
/// [`Look::Shaded`]: the key light's strength.
pub const KEY_STRENGTH: f64 = 0.72;
/// [`Look::Shaded`]: ambient light on a surface facing the viewer; plus
/// [`SKY_STRENGTH`] times how much it faces up (eye space).
pub const AMBIENT_STRENGTH: f64 = 0.32;
/// [`Look::Shaded`]: the extra ambient light on surfaces facing up (a sky above).
pub const SKY_STRENGTH: f64 = 0.12;

/// Renders `scene` through `camera`.
pub fn render(
    scene: &Prepared,
    camera: &Camera,
    settings: &RenderSettings,
) -> (Image, RenderStats) {
    let (w, h) = (camera.width(), camera.height());
    let tiles: Vec<(u32, u32)> = (0..h.div_ceil(TILE))
        .flat_map(|ty| (0..w.div_ceil(TILE)).map(move |tx| (tx * TILE, ty * TILE)))
        .collect();
    let tracer = Tracer::new(scene, camera, settings);
    let run = |tiles: &[(u32, u32)]| -> Vec<(Vec<[u8; 4]>, RenderStats)> {
        tiles
            .par_iter()
            .map_init(Scratch::default, |scratch, &(x0, y0)| {
                tracer.tile(x0, y0, scratch)
            })
            .collect()
    };
    let results = if settings.threads == 1 {
        let mut scratch = Scratch::default();
        tiles
            .iter()
            .map(|&(x0, y0)| tracer.tile(x0, y0, &mut scratch))
            .collect()
    } else if settings.threads == 0 {
        run(&tiles)
    } else {
        match rayon::ThreadPoolBuilder::new()
            .num_threads(settings.threads.min(MAX_THREADS))
            .build()
        {
            Ok(pool) => pool.install(|| run(&tiles)),
            Err(_) => run(&tiles),
        }
    };
    let mut img = Image {
        width: w,
        height: h,
        pixels: vec![[0; 4]; (w as usize) * (h as usize)],
    };
    let mut stats = RenderStats::default();
    for (&(x0, y0), (px, st)) in tiles.iter().zip(results) {
        stats += st;
        let tw = TILE.min(w - x0);
        for (i, row) in px.chunks(tw as usize).enumerate() {
            let y = y0 + i as u32;
            let at = (y * w + x0) as usize;
            img.pixels[at..at + row.len()].copy_from_slice(row);
        }
    }
    (img, stats)
}

/// Per-worker scratch space.
#[derive(Default)]
struct Scratch {
    layers: Vec<(f64, Rgba)>,
    /// The nodes that matter to the current tile's rays.
    mask: NodeMask,
}

/// Everything a sample needs, resolved once per render.
struct Tracer<'a> {
    scene: &'a Prepared,
    camera: &'a Camera,
    settings: &'a RenderSettings,
    t_near: f64,
    t_far: f64,
    /// The key light in world space (towards the light).
    light: DVec3,
    /// Offset of shadow-ray origins along the normal (relative to the scene's size).
    shadow_eps: f64,
    /// The background, premultiplied.
    background: Rgba,
    /// Whether any surface can be translucent (else a sample stops at its first hit).
    overlays: bool,
}

impl<'a> Tracer<'a> {
    fn new(scene: &'a Prepared, camera: &'a Camera, settings: &'a RenderSettings) -> Tracer<'a> {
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
            background,
            overlays: !scene.background().is_empty() || !scene.highlight().is_empty(),
        }
    }

    fn tile(&self, x0: u32, y0: u32, scratch: &mut Scratch) -> (Vec<[u8; 4]>, RenderStats) {
        let (w, h) = (self.camera.width(), self.camera.height());
        let (x1, y1) = ((x0 + TILE).min(w), (y0 + TILE).min(h));
        let mut out = Vec::with_capacity(((x1 - x0) * (y1 - y0)) as usize);
        let mut stats = RenderStats::default();
        // The tile's candidate nodes: those whose boxes meet the rays through the tile (one
        // pixel of margin all round, so every sample position is well inside).
        let frustum = self.camera.frustum(
            x0 as f64 - 1.0,
            y0 as f64 - 1.0,
            x1 as f64 + 1.0,
            y1 as f64 + 1.0,
        );
        self.scene.cull(&frustum, &mut scratch.mask);
        for y in y0..y1 {
            for x in x0..x1 {
                let c = self.pixel(x, y, scratch, &mut stats);
                out.push(self.finish(c));
            }
        }
        (out, stats)
    }

    /// The premultiplied colour of pixel `(x, y)`.
    fn pixel(&self, x: u32, y: u32, scratch: &mut Scratch, stats: &mut RenderStats) -> Rgba {
        match self.settings.aa {
            Antialias::None => self.sample(x as f64 + 0.5, y as f64 + 0.5, scratch, stats),
            Antialias::Supersample(n) => {
                let mut acc = [0.0; 4];
                for s in 0..n * n {
                    let (jx, jy) = jitter(x, y, s);
                    let sx = x as f64 + ((s % n) as f64 + jx) / n as f64;
                    let sy = y as f64 + ((s / n) as f64 + jy) / n as f64;
                    let c = self.sample(sx, sy, scratch, stats);
                    for i in 0..4 {
                        acc[i] += c[i];
                    }
                }
                let k = 1.0 / (n * n) as f64;
                acc.map(|c| c * k)
            }
        }
    }

    /// Straight 8-bit RGBA of a premultiplied colour.
    fn finish(&self, c: Rgba) -> [u8; 4] {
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
    fn sample(&self, px: f64, py: f64, scratch: &mut Scratch, stats: &mut RenderStats) -> Rgba {
        stats.primary_rays += 1;
        let ray = self.camera.ray(px, py);
        let (t0, t1) = (self.t_near, self.t_far);
        let first = self.scene.trace_masked(&ray, t0, t1, &scratch.mask);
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
    fn model_role(&self, h: &Hit) -> Role {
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
        let user = self.scene.leaf(h.prim).and_then(|l| l.color);
        let base = shade::preview_color(&self.settings.scheme, role, user);
        let alpha = base[3].clamp(0.0, 1.0);
        let lit = match self.settings.look {
            Look::OpenScad => shade::openscad_look(base, self.camera.eye_normal(h.normal)),
            Look::Shaded => self.shaded(ray, h, base, role, stats),
        };
        let opaque = alpha >= 1.0;
        (
            [lit[0] * alpha, lit[1] * alpha, lit[2] * alpha, alpha],
            opaque,
        )
    }

    /// [`Look::Shaded`]: ambient from the viewer's side and the sky, plus the key light where
    /// it is not shadowed by the model.
    fn shaded(&self, ray: &Ray, h: &Hit, base: Rgba, role: Role, stats: &mut RenderStats) -> Rgba {
        let mut n = h.normal;
        if n.dot(ray.dir) > 0.0 {
            n = -n;
        }
        let n_eye = self.camera.eye_normal(n);
        let mut k = AMBIENT_STRENGTH + SKY_STRENGTH * n_eye.y.max(0.0);
        let diffuse = n.dot(self.light);
        if diffuse > 0.0 {
            let lit = if self.settings.shadows && matches!(role, Role::Material | Role::Cutout) {
                stats.shadow_rays += 1;
                let p = ray.at(h.t);
                let o = p + n * (self.shadow_eps * (1.0 + p.abs().max_element()));
                let shadow = Ray::new(o, self.light);
                self.scene.trace(&shadow, 0.0, f64::INFINITY).is_none()
            } else {
                true
            };
            if lit {
                k += KEY_STRENGTH * diffuse;
            }
        }
        let ch = |c: f64| (c * k).clamp(0.0, 1.0);
        [ch(base[0]), ch(base[1]), ch(base[2]), base[3]]
    }
}

/// A position in `[0, 1)²` from a pixel and a sample index: a hash, the same on every run.
fn jitter(x: u32, y: u32, s: u32) -> (f64, f64) {
    let mut z = (x as u64) | ((y as u64) << 24) | ((s as u64) << 48);
    let mut next = || {
        // splitmix64
        z = z.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut v = z;
        v = (v ^ (v >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        v = (v ^ (v >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        v ^= v >> 31;
        (v >> 11) as f64 / (1u64 << 53) as f64
    };
    (next(), next())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn key_light_is_unit() {
        let k = DVec3::new(-1.0, 1.6, 0.6).normalize();
        assert!((KEY_LIGHT - k).length() < 1e-15);
    }

    #[test]
    fn jitter_is_in_the_cell_and_repeatable() {
        for s in 0..64 {
            let (a, b) = jitter(7, 9, s);
            assert!((0.0..1.0).contains(&a) && (0.0..1.0).contains(&b));
            assert_eq!(jitter(7, 9, s), (a, b));
        }
        assert_ne!(jitter(7, 9, 0), jitter(9, 7, 0));
    }

    #[test]
    fn parse_aa() {
        assert_eq!(Antialias::parse("none"), Ok(Antialias::None));
        assert_eq!(Antialias::parse("ss:4"), Ok(Antialias::Supersample(4)));
        assert!(Antialias::parse("ss:0").is_err());
        assert!(Antialias::parse("ss:17").is_err());
        assert!(Antialias::parse("beam").is_err());
    }
}
