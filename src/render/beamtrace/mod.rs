//! The beam tracer (`--aa beam`): Hasenfratz & Ghazanfarpour, *Rendering CSG scenes with
//! general antialiasing* (CSG 96), §2, on top of the exact ray tracer.
//!
//! Every root tile (`raster::TILE` pixels square) is a region with a vision beam
//! ([`super::beam::Beam`]) and a conservative list of the leaves that can meet it. A region
//! is split in four (pixel-aligned while it is larger than a pixel, in halves below) until it
//! is *uniform* or `1/D` pixel wide. Each child's list is its parent's, filtered by the child's
//! beam (the same list when nothing was culled). A region is uniform when its list is empty, or
//! when its four corner rays see the same first surface (leaf, face, side), cross the bare
//! candidates in the same order through the same faces, every candidate crossed by all four
//! (so a candidate in the beam that no corner ray meets, a small object, splits the region),
//! and, for a surface the key light falls on, the light beam from the patch is uniform too
//! (§2.2): fully lit or fully shadowed by what crosses all four shadow rays alike.
//!
//! Pixels (§2.4): rays through pixel and sub-pixel corners, cached per tile on the `1/D`
//! lattice and shared by neighbouring regions; a uniform region of a pixel or more gives each
//! of its pixels the mean of that pixel's corners (traced, but with the light's verdict in
//! place of shadow rays, and with no ray at all where the list is empty); a sub-pixel region
//! adds the mean of its corners weighted by its area. At the finest level an ambiguous region
//! also aims a ray at each candidate no corner ray met, and a shadow ray at each light
//! candidate no corner's shadow ray met, and weights what they see by an estimate of the area
//! the candidate (or its shadow) covers, so that nothing smaller than the finest region
//! vanishes.
//!
//! Occlusion (beyond the paper): when all four corners see the same opaque flat face, a
//! candidate lying wholly behind that face's plane within the beam is dropped.
//!
//! Every tile is a pure function of the scene, the camera, the settings and its position; the
//! image does not depend on the number of threads.

//!
//! The files follow the paper: `region` (rectangles, corners, verdicts), `tree` (a tile's
//! region tree), `uniform` (§2.1, Fig. 2), `crossings` (Fig. 2 (d)–(f)), `cull` (§2.3,
//! candidate lists), `occlusion`, `light` (§2.2) and `pixel_light` (§2.2 below the
//! pixel), `corners` (corner rays), `colour` (§2.4), `coverage` (coverage on simple edges),
//! `contrast` (the contrast stop), `sampled` (edge pixels sampled inside), `subpixel` (masks
//! below the pixel), `leaves` (per-leaf facts in the image), `scratch` (the worker's scratch)
//! and `debug` (`--debug-subdivision`).

mod colour;
mod contrast;
mod corners;
mod coverage;
mod crossings;
mod cull;
mod debug;
mod leaves;
mod light;
mod occlusion;
mod pixel_light;
mod region;
mod sampled;
#[cfg(feature = "replay-floor")]
pub mod replay;
mod scratch;
mod subpixel;
mod tree;
mod uniform;

// The beam tracer's vocabulary in one place, for the tests (not all of it is used inside).
#[allow(unused_imports)]
pub use super::settings::{DEFAULT_FINEST, MAX_FINEST};
#[allow(unused_imports)]
pub use super::stats::{BeamStats, MAX_LEVELS};
#[allow(unused_imports)]
pub use debug::{DEBUG_SCALE, draw_subdivision};
#[allow(unused_imports)]
pub use region::{Split, SplitReason};
pub use scratch::BeamScratch;
pub(super) use tree::tile;
