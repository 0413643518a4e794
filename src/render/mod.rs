//! The exact ray-tracing core: rays and hits ([`ray`]), span lists and their booleans
//! ([`span`]), exact ray–primitive intersection ([`intersect`]), BVHs ([`bvh`]) and the
//! render-ready scene that traces rays through the CSG tree ([`scene`]); OpenSCAD's PNG camera
//! ([`camera`]) and its colours and lighting ([`shade`]); pixels from all of it ([`raster`]).
//!
//! The whole render API is [`Prepared::new`], [`camera::Camera::resolve`] and
//! [`raster::render`].

// `!(a < b)` is deliberate throughout: it also rejects NaN, which no input may turn into a hit.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod beam;
pub mod beamtrace;
pub mod bvh;
pub mod camera;
pub mod intersect;
pub mod raster;
pub mod ray;
pub mod scene;
pub mod shade;
pub mod span;

pub use intersect::Facets;
pub use raster::{
    Antialias, Image, Look, RenderSettings, RenderStats, render, render_with_progress,
};
pub use ray::{Hit, Ray};
pub use scene::{NodeId, Prepared};
pub use span::{Span, Spans};
