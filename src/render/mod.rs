//! Rendering: OpenSCAD's PNG camera ([`camera`]), its colours and lighting ([`shade`]), and
//! pictures of a prepared scene ([`Prepared`]) under [`RenderSettings`].
//!
//! The whole render API is [`Prepared::new`], [`camera::Camera::resolve`] and [`render`] (or
//! [`render_with_progress`]), giving an [`Image`] and the [`RenderStats`]; the pipeline
//! ([`crate::pipeline`]) calls them in order.
//!
//! Inside (not public; `docs/architecture.md` describes them): rays and hits (`ray`), span
//! lists and their booleans (`span`), exact ray–primitive intersection (`intersect`), BVHs
//! (`bvh`), beams and the primitive-vs-beam test (`beam`), the render-ready scene that traces
//! rays through the CSG tree (`scene`), what to render (`settings`), one ray shaded
//! (`sampler`), the beam tracer (`beamtrace`), and pixels tile by tile (`raster`) into an
//! `image` with what it counted (`stats`).

// `!(a < b)` is deliberate throughout: it also rejects NaN, which no input may turn into a hit.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

internal_mod!(beam);
internal_mod!(beamtrace);
internal_mod!(bvh);
pub mod camera;
internal_mod!(extruded);
internal_mod!(image);
internal_mod!(intersect);
internal_mod!(outline);
internal_mod!(prism);
internal_mod!(raster);
internal_mod!(ray);
mod sampler;
internal_mod!(revolve);
internal_mod!(scene);
internal_mod!(settings);
pub mod shade;
internal_mod!(span);
internal_mod!(stats);

pub use self::image::Image;
pub use intersect::{AUTO_MAX_FRAGMENTS, Facets};
pub use raster::{render, render_with_progress};
pub use scene::{NodeId, Prepared};
pub use settings::{
    Antialias, DEFAULT_FINEST, Look, MAX_BEAM_SAMPLES, MAX_FINEST, MAX_IMAGE_SIDE, MAX_SAMPLES,
    MAX_SUPERSAMPLE, MAX_THREADS, RenderSettings,
};
pub use stats::{BeamStats, PixelClass, RenderStats};
