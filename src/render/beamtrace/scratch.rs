//! The beam worker's scratch space, in named parts: the point sampler's (corner rays are
//! shaded by it), the corner cache of the tile's lattice, the stack of candidate lists, the
//! crossings, the per-leaf caches, the sub-pixel regime's pixel (its list, lattice points and
//! masks), that pixel's light lists, and the tile's colours. Allocated once per worker and
//! reset for every tile ([`BeamScratch::start_tile`]).

use crate::render::sampler::SampleScratch;
use crate::render::scene::NodeMask;
use crate::render::shade::Rgba;

use super::crossings::{Crossings, Event};
use super::cull::Hull2;
use super::coverage::SideCache;
use super::leaves::LeafCaches;
use super::region::{Corner, Key, Split};

/// The beam tracer's scratch space, one per worker.
#[derive(Default)]
pub struct BeamScratch {
    /// The point sampler's: the tile's node mask and translucent layers.
    pub(in crate::render) sample: SampleScratch,
    /// The tile's traced lattice corners (`corners.rs`).
    pub(super) corners: CornerCache,
    /// Candidate lists, a stack: a region's children push theirs after it (`cull.rs`); light
    /// lists live on it too (`light.rs`).
    pub(super) lists: Vec<u32>,
    /// Crossings of a list by four rays (`crossings.rs`).
    pub(super) cross: Crossings,
    /// What is known of each leaf in the image (`leaves.rs`).
    pub(super) leaves: LeafCaches,
    /// The sub-pixel regime's pixel (`subpixel.rs`).
    pub(super) pixel: PixelScratch,
    /// That pixel's light lists (`pixel_light.rs`).
    pub(super) light: PixelLights,
    /// The tile's colours (`colour.rs`).
    pub(super) colour: Colours,
    /// The regions split in the tile, when the tracer records them (`debug.rs`).
    pub(super) splits: Vec<Split>,
    /// The pixel sides the coverage estimator bisected in the tile (`coverage.rs`).
    pub(super) sides: SideCache,
    /// The pixel sides bisected for shadow edges in the tile (`coverage.rs`).
    pub(super) shadow_sides: SideCache,
}

impl BeamScratch {
    /// Readies the scratch for a tile of `pixels` pixels whose lattice has `lattice` points.
    pub(super) fn start_tile(&mut self, lattice: usize, pixels: usize) {
        let cc = &mut self.corners;
        cc.traced.clear();
        if cc.slots.len() < lattice {
            cc.slots.resize(lattice, (0, 0));
        }
        // Room for every corner of the lattice, once per worker: the vector never grows mid-tile
        // (growing it copied megabytes into fresh pages).
        if cc.traced.capacity() < lattice {
            cc.traced.reserve_exact(lattice - cc.traced.len());
        }
        cc.stamp = cc.stamp.wrapping_add(1);
        if cc.stamp == 0 {
            cc.slots.fill((0, 0));
            cc.stamp = 1;
        }
        self.lists.clear();
        // Separating-axis hints start afresh in every tile: a hint can decide a test the full one
        // would not (for a curved leaf), so hints left by another tile would make the image depend
        // on which tiles a worker rendered before.
        self.leaves.axis_hints.clear();
        self.splits.clear();
        self.colour.accum.clear();
        self.colour.accum.resize(pixels, [0.0; 4]);
    }
}

/// The corner cache: every lattice point of the tile traced at most once.
#[derive(Default)]
pub(super) struct CornerCache {
    /// For each lattice index: the tile stamp it was traced in and where in `traced`.
    pub(super) slots: Vec<(u32, u32)>,
    /// The current tile's stamp.
    pub(super) stamp: u32,
    /// The current tile's traced corners.
    pub(super) traced: Vec<Corner>,
}

/// The sub-pixel regime's pixel: its candidate list, the crossings of its lattice points, and
/// the masks over its list.
#[derive(Default)]
pub(super) struct PixelScratch {
    /// The pixel's candidate list (bit `i` of a mask is `list[i]`).
    pub(super) list: Vec<u32>,
    /// Per point of the pixel's lattice: the stamp it was crossed in, where its crossings of
    /// the pixel's candidates start in `ev`, how many, and which candidates they cross.
    pub(super) pts: Vec<(u32, u32, u32, u64)>,
    /// The lattice points' crossings.
    pub(super) ev: Vec<Event>,
    /// The current pixel's stamp.
    pub(super) stamp: u32,
    /// Per candidate of the pixel's list: the stamp its projected box was made in, and it.
    pub(super) hulls: Vec<(u32, Option<Hull2>)>,
    /// The nodes holding the pixel's candidates, and whether its corners are traced under it.
    pub(super) mask: NodeMask,
    pub(super) masked: bool,
    /// Room for a mask's leaves.
    pub(super) tmp: Vec<u32>,
}

/// The light lists of the sub-pixel regime's pixel.
#[derive(Default)]
pub(super) struct PixelLights {
    /// The pixel's light lists per surface (ranges of `ll`), made when first needed.
    pub(super) keys: Vec<(Key, usize, usize)>,
    pub(super) ll: Vec<u32>,
    /// The nodes holding the pixel's light list, per surface: the first `mask_n` of `masks`
    /// are the current pixel's (the rest keep their room for later pixels).
    pub(super) masks: Vec<(Key, NodeMask)>,
    pub(super) mask_n: usize,
}

/// The tile's colours.
#[derive(Default)]
pub(super) struct Colours {
    /// Accumulated premultiplied colour per pixel of the tile.
    pub(super) accum: Vec<Rgba>,
    /// The candidates no corner ray met, at the finest level.
    pub(super) unmet: Vec<u32>,
    /// The small objects found in the current pixel's finest regions: the change they made to
    /// the pixel (premultiplied, weighted by area) and those regions' area, 0 when none was
    /// found (for the visibility floor, applied once a pixel by [`super::region::BeamTracer`]'s
    /// `close_pixel`).
    pub(super) found_change: Rgba,
    pub(super) found_area: f64,
}
