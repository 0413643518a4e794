//! The vocabulary of the region tree (§2): rectangles of a tile's sub-pixel lattice and how
//! a region splits ([`Rect`], [`children`]), the tile being rendered ([`TileCtx`]), a traced
//! lattice corner and the surface it sees ([`Corner`], [`Key`]), what the uniform test says
//! ([`Verdict`], [`Fill`]) and why a region was split ([`SplitReason`], [`Split`]).

use glam::DVec3;

use crate::render::ray::{Hit, Ray};
use crate::render::sampler::Tracer;
use crate::render::shade::Rgba;
use crate::render::stats::RenderStats;

/// The beam tracer of one render: the point sampler's resolved settings, with the methods of
/// §2 spread over this folder's files (one `impl` block per concept).
pub(super) struct BeamTracer<'t, 'a> {
    /// What every ray needs, resolved once per render.
    pub(super) tr: &'t Tracer<'a>,
}

/// The tile being rendered.
pub(super) struct TileCtx {
    /// Its top-left pixel.
    pub(super) x0: u32,
    pub(super) y0: u32,
    /// Its size in pixels.
    pub(super) tw: u32,
    pub(super) th: u32,
    /// Lattice units per pixel.
    pub(super) d: u32,
    /// What the tile counted.
    pub(super) stats: RenderStats,
}

impl TileCtx {
    /// The pixel x coordinate of lattice column `a`.
    pub(super) fn px(&self, a: u32) -> f64 {
        self.x0 as f64 + a as f64 / self.d as f64
    }
    /// The pixel y coordinate of lattice row `b`.
    pub(super) fn py(&self, b: u32) -> f64 {
        self.y0 as f64 + b as f64 / self.d as f64
    }
    /// The index of lattice point `(a, b)` in the tile's corner cache.
    pub(super) fn index(&self, a: u32, b: u32) -> u32 {
        b * (self.tw * self.d + 1) + a
    }
}

/// A rectangle of the tile's lattice (`D` units per pixel), half-open.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) struct Rect {
    pub(super) a0: u32,
    pub(super) b0: u32,
    pub(super) a1: u32,
    pub(super) b1: u32,
}

/// The children of a region: pixel-aligned halves of each side longer than a pixel, or
/// halves of each side longer than one lattice unit inside a pixel (up to four, and how many).
pub(super) fn children(r: Rect, d: u32) -> ([Rect; 4], usize) {
    let (w, h) = (r.a1 - r.a0, r.b1 - r.b0);
    let big = w > d || h > d;
    let cut = |lo: u32, hi: u32| -> [(u32, u32); 2] {
        let len = hi - lo;
        let m = if big {
            (len > d).then(|| lo + (len / d / 2) * d)
        } else {
            (len > 1).then(|| lo + len / 2)
        };
        match m {
            Some(m) => [(lo, m), (m, hi)],
            None => [(lo, hi), (hi, hi)],
        }
    };
    let (xs, ys) = (cut(r.a0, r.a1), cut(r.b0, r.b1));
    let mut out = [r; 4];
    let mut n = 0;
    for &(b0, b1) in &ys {
        for &(a0, a1) in &xs {
            if a1 > a0 && b1 > b0 {
                out[n] = Rect { a0, b0, a1, b1 };
                n += 1;
            }
        }
    }
    (out, n)
}

/// The first model surface a corner ray sees.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) struct Key {
    /// The leaf.
    pub(super) prim: u32,
    /// Its face.
    pub(super) face: u32,
    /// Which side: a subtracted leaf's inside (a cut wall).
    pub(super) cut: bool,
}

impl Key {
    /// Stands for every surface in a list of inherited light lists (the tile's).
    pub(super) const ANY: Key = Key {
        prim: u32::MAX,
        face: u32::MAX,
        cut: false,
    };
}

/// The surface a hit is on.
pub(super) fn key_of(h: &Hit) -> Key {
    Key {
        prim: h.prim,
        face: h.face,
        cut: h.cut,
    }
}

/// A traced corner of the lattice.
#[derive(Clone, Copy, Debug)]
pub(super) struct Corner {
    /// The corner ray.
    pub(super) ray: Ray,
    /// Premultiplied colour.
    pub(super) color: Rgba,
    /// The colour with the key light shadowed (simple corners).
    pub(super) unlit: Rgba,
    /// The first model surface it sees, if any.
    pub(super) key: Option<Key>,
    /// The colour is the first surface's alone (it is opaque and there are no overlays).
    pub(super) simple: bool,
    /// The first surface's point and its normal towards the viewer.
    pub(super) point: DVec3,
    pub(super) normal: DVec3,
    /// The key light falls on this side of the surface (and shadows are drawn).
    pub(super) facing: bool,
    /// Facing and not shadowed.
    pub(super) lit: bool,
}

/// What the region's test says the inside of a uniform region is.
#[derive(Clone, Copy, Debug)]
pub(super) enum Fill {
    /// Nothing can be there: the background, no ray needed.
    Empty,
    /// Every ray sees this surface; `lit` is the light's verdict when it is known.
    Surface { key: Option<Key>, lit: Option<bool> },
}

/// The uniform test's answer.
pub(super) enum Verdict {
    /// Uniform, and what fills it.
    Uniform(Fill),
    /// Ambiguous: why, the list the children start from (occlusion may have shortened it),
    /// and the light list when the light beam was what failed.
    Split {
        reason: SplitReason,
        list: (usize, usize),
        /// The list the children start from (without what occlusion dropped).
        kids: (usize, usize),
        light: Option<(usize, usize)>,
    },
}

/// Why a region was split (the colours of `--debug-subdivision`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SplitReason {
    /// The corners see different surfaces, or cross the candidates differently (red).
    Edge,
    /// A candidate in the beam is met by no corner ray (green).
    SmallObject,
    /// The light beam is not uniform (blue).
    Shadow,
}

/// A split region, in pixel coordinates (for `--debug-subdivision`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Split {
    /// Left, top, right, bottom.
    pub rect: [f64; 4],
    /// Why.
    pub reason: SplitReason,
}

/// What a corner ray below the pixel needs to find its pixel's light lists: the inherited
/// lists and the pixel's lattice origin.
pub(super) type PixelLight<'c> = (&'c [(Key, (usize, usize))], (u32, u32));
