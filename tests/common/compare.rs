//! Comparing two renders of the same model, ours and theirs (an oracle's: OpenSCAD, POV-Ray),
//! as `image::RgbaImage`s of the same size:
//!
//! - [`compare`]: OpenSCAD's own rule (`tests/image_compare.py`, `Compare3x3`): the images match
//!   unless some 3x3 block is brighter, or darker, by at least [`PIXEL_TOLERANCE`] in the same
//!   channel in all nine pixels. `tests/oracle_png.rs` documents the rule and where it comes
//!   from; [`diff_image`] draws what it found.
//! - [`silhouette`] and [`iou`]: which pixels show the object, not the background, and how well
//!   two such masks overlap (intersection over union).
//! - [`compare_images`]: all of these at once, with the mean and the largest colour error, as
//!   [`Stats`].
//! - [`three_panel`] and [`write_failure`]: ours, theirs and their difference side by side, as a
//!   PNG to look at when a comparison fails.

use std::path::{Path, PathBuf};

use image::{Rgba, RgbaImage};

// ---------------------------------------------------------------------------------------------
// OpenSCAD's 3x3-block rule

/// OpenSCAD's `PIXEL_TOLERANCE`: per-channel differences below it are ignored by [`compare`]
/// (a difference of exactly 8 counts).
pub const PIXEL_TOLERANCE: i16 = 8;

/// What OpenSCAD's 3x3-block rule ([`compare`]) says about two images of the same size.
#[derive(Clone, Debug, PartialEq)]
pub struct Comparison {
    /// 3x3 blocks (by top-left corner, overlapping) in which some channel differs by at least
    /// [`PIXEL_TOLERANCE`] in the same direction in all nine pixels. The images match when it is
    /// 0.
    pub failing_blocks: usize,
    /// Pixels in which some channel (alpha included) differs by at least [`PIXEL_TOLERANCE`].
    pub differing_pixels: usize,
    /// Per pixel (row-major): 0 equal within tolerance, 1 differs, 2 lies in a failing block.
    pub marks: Vec<u8>,
    /// Whether there is at least one 3x3 block (OpenSCAD fails images smaller than 3x3).
    pub has_blocks: bool,
}

impl Comparison {
    /// Whether the images match under OpenSCAD's rule: there are blocks and none fails.
    pub fn matches(&self) -> bool {
        self.has_blocks && self.failing_blocks == 0
    }
}

/// OpenSCAD's `Compare3x3` on two RGBA images, all four channels: the difference `theirs - ours`
/// per pixel and channel, cut to 0 where its magnitude is below [`PIXEL_TOLERANCE`]; a 3x3 block
/// fails when one channel's difference has the same non-zero sign in all nine pixels. `Err` when
/// the sizes differ (a failure for OpenSCAD too).
pub fn compare(ours: &RgbaImage, theirs: &RgbaImage) -> Result<Comparison, String> {
    size_check(ours, theirs)?;
    let (w, h) = (ours.width() as usize, ours.height() as usize);
    // The sign of each channel's difference after the tolerance cut: -1, 0 or 1.
    let sign: Vec<[i8; 4]> = theirs
        .pixels()
        .zip(ours.pixels())
        .map(|(t, o)| {
            std::array::from_fn(|c| {
                let d = i16::from(t.0[c]) - i16::from(o.0[c]);
                if d.abs() >= PIXEL_TOLERANCE {
                    d.signum() as i8
                } else {
                    0
                }
            })
        })
        .collect();
    let mut marks: Vec<u8> = sign.iter().map(|s| u8::from(s != &[0; 4])).collect();
    let differing_pixels = marks.iter().filter(|&&m| m != 0).count();
    let mut failing_blocks = 0;
    for y in 0..h.saturating_sub(2) {
        for x in 0..w.saturating_sub(2) {
            let fails = (0..4).any(|c| {
                let sum: i32 = (0..3)
                    .flat_map(|dy| (0..3).map(move |dx| (y + dy) * w + x + dx))
                    .map(|i| i32::from(sign[i][c]))
                    .sum();
                sum.abs() == 9
            });
            if fails {
                failing_blocks += 1;
                for dy in 0..3 {
                    for dx in 0..3 {
                        marks[(y + dy) * w + x + dx] = 2;
                    }
                }
            }
        }
    }
    Ok(Comparison {
        failing_blocks,
        differing_pixels,
        marks,
        has_blocks: w >= 3 && h >= 3,
    })
}

/// The difference image of [`compare`]'s result `cmp` (of the same size as `theirs`): pixels of
/// failing blocks red (OpenSCAD's mask colour), other pixels that differ by at least the
/// tolerance yellow, the rest theirs in light grey.
pub fn diff_image(theirs: &RgbaImage, cmp: &Comparison) -> RgbaImage {
    let mut out = RgbaImage::new(theirs.width(), theirs.height());
    for ((o, t), &m) in out.pixels_mut().zip(theirs.pixels()).zip(&cmp.marks) {
        *o = match m {
            2 => Rgba([255, 40, 40, 255]),
            1 => Rgba([255, 220, 0, 255]),
            _ => {
                let [r, g, b, _] = t.0.map(u32::from);
                let luma = (299 * r + 587 * g + 114 * b) / 1000;
                let v = (150 + luma * 90 / 255) as u8;
                Rgba([v, v, v, 255])
            }
        };
    }
    out
}

fn size_check(ours: &RgbaImage, theirs: &RgbaImage) -> Result<(), String> {
    if ours.dimensions() == theirs.dimensions() {
        return Ok(());
    }
    Err(format!(
        "size: ours {}x{}, theirs {}x{}",
        ours.width(),
        ours.height(),
        theirs.width(),
        theirs.height()
    ))
}

// ---------------------------------------------------------------------------------------------
// Silhouettes

/// What the background of a render is, to tell the object's pixels from it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Background {
    /// A transparent background (scadbeam `--transparent`, POV-Ray `+UA`): a pixel shows the
    /// object when its alpha is above 0.
    Alpha,
    /// A transparent background in an antialiased render: a pixel shows the object when its
    /// alpha (its coverage) is at least the given value; `AlphaAtLeast(128)` counts the pixels
    /// more than half covered.
    AlphaAtLeast(u8),
    /// A plain colour, and a tolerance: a pixel shows the object when one of its red, green and
    /// blue channels differs from the colour's by more than the tolerance. Alpha is ignored.
    Color([u8; 3], u8),
}

impl Background {
    /// Whether the pixel `p` shows the object rather than this background.
    pub fn is_object(self, p: Rgba<u8>) -> bool {
        match self {
            Background::Alpha => p.0[3] > 0,
            Background::AlphaAtLeast(a) => p.0[3] >= a,
            Background::Color(bg, tolerance) => (0..3).any(|c| p.0[c].abs_diff(bg[c]) > tolerance),
        }
    }
}

/// The object's silhouette in `img`, per pixel (row-major): `true` where the pixel shows the
/// object, `false` where it shows the background.
pub fn silhouette(img: &RgbaImage, background: Background) -> Vec<bool> {
    img.pixels().map(|&p| background.is_object(p)).collect()
}

/// Intersection over union of two silhouettes of the same length: the pixels that are object in
/// both over the pixels that are object in either. 1.0 when neither has any object pixel (two
/// empty silhouettes agree). Panics when the lengths differ.
pub fn iou(a: &[bool], b: &[bool]) -> f64 {
    assert_eq!(a.len(), b.len(), "silhouettes of different sizes");
    let (mut both, mut either) = (0usize, 0usize);
    for (&x, &y) in a.iter().zip(b) {
        both += usize::from(x && y);
        either += usize::from(x || y);
    }
    if either == 0 {
        1.0
    } else {
        both as f64 / either as f64
    }
}

// ---------------------------------------------------------------------------------------------
// All the measures at once

/// How two images of the same size differ ([`compare_images`]).
#[derive(Clone, Debug, PartialEq)]
pub struct Stats {
    /// Intersection over union of the two silhouettes ([`silhouette`], [`iou`]).
    pub iou: f64,
    /// Mean absolute colour error, in 0..=1 (bytes / 255): the mean over all pixels and the red,
    /// green and blue channels of |ours - theirs|, on the bytes as stored (not composited over
    /// the background, alpha not compared). 0 for an empty image.
    pub mae: f64,
    /// The largest absolute difference of a red, green or blue byte, 0..=255.
    pub max: u8,
    /// Pixels in which some red, green or blue byte differs at all.
    pub differing_pixels: usize,
    /// OpenSCAD's 3x3-block rule ([`compare`], which compares alpha too).
    pub block_rule: Comparison,
}

/// The silhouettes' IoU (with `background` for both images), the mean and the largest colour
/// error, the pixels that differ and OpenSCAD's 3x3-block rule, of `ours` against `theirs`.
/// `Err` when the sizes differ.
pub fn compare_images(
    ours: &RgbaImage,
    theirs: &RgbaImage,
    background: Background,
) -> Result<Stats, String> {
    let block_rule = compare(ours, theirs)?;
    let iou = iou(
        &silhouette(ours, background),
        &silhouette(theirs, background),
    );
    let (mut sum, mut max, mut differing_pixels) = (0u64, 0u8, 0usize);
    for (o, t) in ours.pixels().zip(theirs.pixels()) {
        let mut differs = false;
        for c in 0..3 {
            let d = o.0[c].abs_diff(t.0[c]);
            sum += u64::from(d);
            max = max.max(d);
            differs |= d != 0;
        }
        differing_pixels += usize::from(differs);
    }
    let samples = u64::from(ours.width()) * u64::from(ours.height()) * 3;
    let mae = if samples == 0 {
        0.0
    } else {
        sum as f64 / (samples as f64 * 255.0)
    };
    Ok(Stats {
        iou,
        mae,
        max,
        differing_pixels,
        block_rule,
    })
}

// ---------------------------------------------------------------------------------------------
// The picture of a failure

/// The side of a square of the checkerboard behind transparent pixels in [`three_panel`].
const CHECKER: u32 = 8;
/// The checkerboard's two greys.
const CHECKER_LIGHT: u8 = 238;
const CHECKER_DARK: u8 = 204;

/// The checkerboard's grey at (x, y).
fn checker(x: u32, y: u32) -> u8 {
    if (x / CHECKER + y / CHECKER).is_multiple_of(2) {
        CHECKER_LIGHT
    } else {
        CHECKER_DARK
    }
}

/// `p` composited over the checkerboard at (x, y), opaque.
fn over_checker(p: Rgba<u8>, x: u32, y: u32) -> Rgba<u8> {
    let bg = u32::from(checker(x, y));
    let a = u32::from(p.0[3]);
    let mix = |c: u8| ((u32::from(c) * a + bg * (255 - a) + 127) / 255) as u8;
    Rgba([mix(p.0[0]), mix(p.0[1]), mix(p.0[2]), 255])
}

/// Ours, theirs and their difference side by side, each panel as large as the larger image
/// (so 3w x h for two w x h images), opaque:
///
/// 1. ours and 2. theirs, composited over a light grey checkerboard (where they are
///    transparent, the checkerboard shows; where an image does not reach, only the
///    checkerboard);
/// 3. the difference, on black: per red, green and blue channel
///    `min(255, 4 * max(|ours - theirs|, |alpha ours - alpha theirs|))` on the bytes as stored,
///    so black exactly where the two pixels are equal; white where one of the images does not
///    reach.
pub fn three_panel(ours: &RgbaImage, theirs: &RgbaImage) -> RgbaImage {
    let w = ours.width().max(theirs.width());
    let h = ours.height().max(theirs.height());
    let mut out = RgbaImage::new(3 * w, h);
    for y in 0..h {
        for x in 0..w {
            let o = ours.get_pixel_checked(x, y).copied();
            let t = theirs.get_pixel_checked(x, y).copied();
            let plain = Rgba([0, 0, 0, 0]);
            out.put_pixel(x, y, over_checker(o.unwrap_or(plain), x, y));
            out.put_pixel(w + x, y, over_checker(t.unwrap_or(plain), x, y));
            let diff = match (o, t) {
                (Some(o), Some(t)) => {
                    let da = o.0[3].abs_diff(t.0[3]);
                    let amplify =
                        |c: usize| (u16::from(o.0[c].abs_diff(t.0[c]).max(da)) * 4).min(255) as u8;
                    Rgba([amplify(0), amplify(1), amplify(2), 255])
                }
                _ => Rgba([255, 255, 255, 255]),
            };
            out.put_pixel(2 * w + x, y, diff);
        }
    }
    out
}

/// Writes [`three_panel`] of `ours` and `theirs` to `<dir>/<name>.diff.png`, creating the
/// folders it needs (`name` may hold `/`), and returns that path. Panics when it cannot.
pub fn write_failure(dir: &Path, name: &str, ours: &RgbaImage, theirs: &RgbaImage) -> PathBuf {
    let path = dir.join(format!("{name}.diff.png"));
    if let Some(parent) = path.parent() {
        std::fs::create_dir_all(parent)
            .unwrap_or_else(|e| panic!("cannot create {}: {e}", parent.display()));
    }
    three_panel(ours, theirs)
        .save(&path)
        .unwrap_or_else(|e| panic!("cannot write {}: {e}", path.display()));
    path
}

// ---------------------------------------------------------------------------------------------
// Synthetic inputs for the tests of comparisons

/// The grey of [`plain`] images.
pub const GREY: Rgba<u8> = Rgba([100, 100, 100, 255]);

/// A `w`×`h` image of opaque [`GREY`].
pub fn plain(w: u32, h: u32) -> RgbaImage {
    RgbaImage::from_pixel(w, h, GREY)
}

/// `base` with `delta` added to the channel `c` of the pixels at `points`.
pub fn changed(base: &RgbaImage, points: &[(u32, u32)], c: usize, delta: i16) -> RgbaImage {
    let mut img = base.clone();
    for &(x, y) in points {
        let p = img.get_pixel_mut(x, y);
        p.0[c] = (i16::from(p.0[c]) + delta) as u8;
    }
    img
}
