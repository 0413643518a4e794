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

/// Antialiasing: the beam tracer (the default) and the baselines it is measured against.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Antialias {
    /// One ray through each pixel centre (`--aa none`).
    None,
    /// N×N stratified samples per pixel, one in each cell of an N×N grid at a position that is
    /// a pure function of the pixel and the sample index (`--aa ss:N`).
    Supersample(u32),
    /// The beam tracer (`--aa beam`, `--aa beam:D`): image regions are split until uniform,
    /// down to regions `1/D` pixel wide (`D` a power of two from 1 to
    /// [`super::beamtrace::MAX_FINEST`]; default [`super::beamtrace::DEFAULT_FINEST`]).
    Beam(u32),
}

impl Default for Antialias {
    fn default() -> Antialias {
        Antialias::Beam(super::beamtrace::DEFAULT_FINEST)
    }
}

impl Antialias {
    /// Parses `none`, `ss:N` (1 ≤ N ≤ [`MAX_SUPERSAMPLE`]), `beam`, `beam:D` or `beam:1/D`
    /// (D a power of two up to [`super::beamtrace::MAX_FINEST`]).
    pub fn parse(s: &str) -> Result<Antialias, String> {
        use super::beamtrace::{DEFAULT_FINEST, MAX_FINEST};
        let s = s.trim().to_ascii_lowercase();
        if s == "none" {
            return Ok(Antialias::None);
        }
        if s == "beam" {
            return Ok(Antialias::Beam(DEFAULT_FINEST));
        }
        if let Some(d) = s.strip_prefix("beam:") {
            let d = d.strip_prefix("1/").unwrap_or(d);
            return match d.parse::<u32>() {
                Ok(d) if (1..=MAX_FINEST).contains(&d) && d.is_power_of_two() => {
                    Ok(Antialias::Beam(d))
                }
                _ => Err(format!(
                    "`beam:{d}`: the finest region is 1/D pixel, D a power of two from 1 to {MAX_FINEST}"
                )),
            };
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
            "unknown antialiasing `{s}` (expected `beam`, `beam:D`, `none` or `ss:N`)"
        ))
    }

    /// Samples per pixel, for the limit on a render's work ([`MAX_SAMPLES`]): the beam
    /// tracer counts as 4 (it traces about one ray per pixel plus its subdivision; its worst
    /// case, every region split to the finest level, is bounded by the lattice of `(D·w + 1) ×
    /// (D·h + 1)` corner rays).
    pub fn samples(self) -> u32 {
        match self {
            Antialias::None => 1,
            Antialias::Supersample(n) => n * n,
            Antialias::Beam(_) => 4,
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
    /// The beam tracer drops candidates wholly behind the opaque face all four corners of a
    /// region see (issue 5 (b)); `false` measures what that saves.
    pub beam_occlusion: bool,
}

impl Default for RenderSettings {
    fn default() -> RenderSettings {
        RenderSettings {
            look: Look::Shaded,
            aa: Antialias::default(),
            shadows: true,
            scheme: ColorScheme::CORNFIELD,
            transparent: false,
            threads: 0,
            beam_occlusion: true,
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
    /// What the beam tracer counted (zero for the other modes).
    pub beam: super::beamtrace::BeamStats,
}

impl std::ops::AddAssign for RenderStats {
    fn add_assign(&mut self, o: RenderStats) {
        self.primary_rays += o.primary_rays;
        self.shadow_rays += o.shadow_rays;
        self.beam += o.beam;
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
    let (img, stats, _) = render_tiles(scene, camera, settings, false, None);
    (img, stats)
}

/// [`render`], calling `progress(done, total)` (in tiles) after each tile, from any worker.
/// The picture is the same.
pub fn render_with_progress(
    scene: &Prepared,
    camera: &Camera,
    settings: &RenderSettings,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> (Image, RenderStats) {
    let (img, stats, _) = render_tiles(scene, camera, settings, false, Some(progress));
    (img, stats)
}

/// [`render`], and with the beam tracer a picture of its region tree over the image (the
/// paper's Image 2), [`super::beamtrace::DEBUG_SCALE`] times larger, each split region
/// outlined in the colour of why it was split. `None` for the other modes.
pub fn render_with_subdivision(
    scene: &Prepared,
    camera: &Camera,
    settings: &RenderSettings,
) -> (Image, RenderStats, Option<Image>) {
    let (img, stats, splits) = render_tiles(scene, camera, settings, true, None);
    let debug = matches!(settings.aa, Antialias::Beam(_))
        .then(|| super::beamtrace::draw_subdivision(&img, &splits));
    (img, stats, debug)
}

fn render_tiles(
    scene: &Prepared,
    camera: &Camera,
    settings: &RenderSettings,
    record: bool,
    progress: Option<&(dyn Fn(usize, usize) + Sync)>,
) -> (Image, RenderStats, Vec<super::beamtrace::Split>) {
    let (w, h) = (camera.width(), camera.height());
    let tiles: Vec<(u32, u32)> = (0..h.div_ceil(TILE))
        .flat_map(|ty| (0..w.div_ceil(TILE)).map(move |tx| (tx * TILE, ty * TILE)))
        .collect();
    let mut tracer = Tracer::new(scene, camera, settings);
    tracer.record = record;
    let tracer = tracer;
    let done = std::sync::atomic::AtomicUsize::new(0);
    let total = tiles.len();
    let one = |scratch: &mut Scratch, x0: u32, y0: u32| {
        let out = match settings.aa {
            Antialias::Beam(d) => super::beamtrace::tile(&tracer, d, x0, y0, scratch),
            _ => {
                let (px, st) = tracer.tile(x0, y0, scratch);
                (px, st, Vec::new())
            }
        };
        if let Some(p) = progress {
            let n = done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
            p(n, total);
        }
        out
    };
    type TileOut = (Vec<[u8; 4]>, RenderStats, Vec<super::beamtrace::Split>);
    let run = |tiles: &[(u32, u32)]| -> Vec<TileOut> {
        tiles
            .par_iter()
            .map_init(Scratch::default, |scratch, &(x0, y0)| one(scratch, x0, y0))
            .collect()
    };
    let results: Vec<TileOut> = if settings.threads == 1 {
        let mut scratch = Scratch::default();
        tiles
            .iter()
            .map(|&(x0, y0)| one(&mut scratch, x0, y0))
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
    let mut splits = Vec::new();
    for (&(x0, y0), (px, st, sp)) in tiles.iter().zip(results) {
        stats += st;
        splits.extend(sp);
        let tw = TILE.min(w - x0);
        for (i, row) in px.chunks(tw as usize).enumerate() {
            let y = y0 + i as u32;
            let at = (y * w + x0) as usize;
            img.pixels[at..at + row.len()].copy_from_slice(row);
        }
    }
    (img, stats, splits)
}

/// Per-worker scratch space.
#[derive(Default)]
pub(super) struct Scratch {
    pub(super) layers: Vec<(f64, Rgba)>,
    /// The nodes that matter to the current tile's rays.
    pub(super) mask: NodeMask,
    /// The beam tracer's per-tile state.
    pub(super) beam: super::beamtrace::BeamScratch,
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
            size,
            background,
            overlays: !scene.background().is_empty() || !scene.highlight().is_empty(),
            record: false,
        }
    }

    fn tile(&self, x0: u32, y0: u32, scratch: &mut Scratch) -> (Vec<[u8; 4]>, RenderStats) {
        let (x1, y1) = self.tile_mask(x0, y0, &mut scratch.mask);
        let mut out = Vec::with_capacity(((x1 - x0) * (y1 - y0)) as usize);
        let mut stats = RenderStats::default();
        for y in y0..y1 {
            for x in x0..x1 {
                let c = self.pixel(x, y, scratch, &mut stats);
                out.push(self.finish(c));
            }
        }
        (out, stats)
    }

    /// Marks in `mask` the tile's candidate nodes: those whose boxes meet the rays through the
    /// tile at `(x0, y0)`, with one pixel of margin all round so that every sample position is
    /// well inside. Returns the tile's far corner (the last tiles may be smaller).
    pub(super) fn tile_mask(&self, x0: u32, y0: u32, mask: &mut NodeMask) -> (u32, u32) {
        let (w, h) = (self.camera.width(), self.camera.height());
        let (x1, y1) = ((x0 + TILE).min(w), (y0 + TILE).min(h));
        let frustum = self.camera.frustum(
            x0 as f64 - 1.0,
            y0 as f64 - 1.0,
            x1 as f64 + 1.0,
            y1 as f64 + 1.0,
        );
        self.scene.cull(&frustum, mask);
        (x1, y1)
    }

    /// The premultiplied colour of pixel `(x, y)`.
    fn pixel(&self, x: u32, y: u32, scratch: &mut Scratch, stats: &mut RenderStats) -> Rgba {
        match self.settings.aa {
            Antialias::None | Antialias::Beam(_) => {
                self.sample(x as f64 + 0.5, y as f64 + 0.5, scratch, stats)
            }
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
        scratch: &mut Scratch,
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
        scratch: &mut Scratch,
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
        assert_eq!(Antialias::parse("beam"), Ok(Antialias::Beam(8)));
        assert_eq!(Antialias::parse("beam:4"), Ok(Antialias::Beam(4)));
        assert_eq!(Antialias::parse("beam:1/16"), Ok(Antialias::Beam(16)));
        assert!(Antialias::parse("beam:3").is_err());
        assert!(Antialias::parse("beam:32").is_err());
        assert!(Antialias::parse("beam:0").is_err());
    }
}
