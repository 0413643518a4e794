//! The exact ray-tracing core: rays and hits ([`ray`]), span lists and their booleans
//! ([`span`]), exact ray–primitive intersection ([`intersect`]), BVHs ([`bvh`]), beams and the
//! primitive-vs-beam test ([`beam`]) and the render-ready scene that traces rays through the
//! CSG tree ([`scene`]); OpenSCAD's PNG camera ([`camera`]) and its colours and lighting
//! ([`shade`]); what to render ([`settings`]); one ray shaded (`sampler`); the beam tracer
//! ([`beamtrace`]); pixels from all of it, tile by tile ([`raster`]), into an [`Image`]
//! ([`image`]) with what it counted ([`stats`]).
//!
//! The whole render API is [`Prepared::new`], [`camera::Camera::resolve`] and
//! [`raster::render`].

// `!(a < b)` is deliberate throughout: it also rejects NaN, which no input may turn into a hit.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod beam;
pub mod beamtrace;
pub mod bvh;
pub mod camera;
pub mod image;
pub mod intersect;
pub mod raster;
pub mod ray;
mod sampler;
pub mod scene;
pub mod settings;
pub mod shade;
pub mod span;
pub mod stats;

pub use self::image::Image;
pub use intersect::Facets;
pub use raster::{render, render_with_progress};
pub use ray::{Hit, Ray};
pub use scene::{NodeId, Prepared};
pub use settings::{Antialias, Look, RenderSettings};
pub use span::{Span, Spans};
pub use stats::RenderStats;
