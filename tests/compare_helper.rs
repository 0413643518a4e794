//! The image comparison helpers of `tests/common/compare.rs`: OpenSCAD's 3x3-block rule
//! (`compare`, `diff_image`), silhouettes and their IoU, the colour errors of `compare_images`,
//! and the three-panel picture of a failure.

mod common;

use std::path::Path;

use common::compare::{
    Background, Comparison, GREY, changed, compare, compare_images, diff_image, iou, plain,
    silhouette, three_panel, write_failure,
};
use image::{Rgba, RgbaImage};

/// The nine pixels of the 3x3 block with top-left corner (x0, y0).
fn block(x0: u32, y0: u32) -> Vec<(u32, u32)> {
    (0..3)
        .flat_map(|dy| (0..3).map(move |dx| (x0 + dx, y0 + dy)))
        .collect()
}

fn cmp(a: &RgbaImage, b: &RgbaImage) -> Comparison {
    compare(a, b).unwrap()
}

/// A `w` x `h` image, transparent, with an opaque `size` x `size` square at (x0, y0).
fn square(w: u32, h: u32, x0: u32, y0: u32, size: u32) -> RgbaImage {
    RgbaImage::from_fn(w, h, |x, y| {
        if (x0..x0 + size).contains(&x) && (y0..y0 + size).contains(&y) {
            Rgba([200, 60, 30, 255])
        } else {
            Rgba([0, 0, 0, 0])
        }
    })
}

// ---------------------------------------------------------------------------------------------
// OpenSCAD's 3x3-block rule

#[test]
fn identical_images_match() {
    let a = plain(10, 8);
    let c = cmp(&a, &a);
    assert!(c.matches());
    assert_eq!((c.failing_blocks, c.differing_pixels), (0, 0));
}

#[test]
fn a_single_differing_pixel_matches() {
    let a = plain(10, 8);
    let b = changed(&a, &[(4, 4)], 0, 155);
    let c = cmp(&b, &a);
    assert!(c.matches());
    assert_eq!((c.failing_blocks, c.differing_pixels), (0, 1));
}

#[test]
fn a_brighter_3x3_block_fails() {
    let a = plain(10, 8);
    let b = changed(&a, &block(3, 2), 1, 20);
    let c = cmp(&b, &a);
    assert!(!c.matches());
    assert_eq!((c.failing_blocks, c.differing_pixels), (1, 9));
    // Its nine pixels are marked as a failing block, the others not at all.
    assert_eq!(c.marks.iter().filter(|&&m| m == 2).count(), 9);
    assert_eq!(c.marks[(3 * 10 + 4) as usize], 2);
    // Darker fails just the same, and the direction of the comparison does not matter.
    let d = changed(&a, &block(3, 2), 1, -20);
    assert_eq!(cmp(&d, &a).failing_blocks, 1);
    assert_eq!(cmp(&a, &d).failing_blocks, 1);
}

#[test]
fn a_block_with_mixed_directions_matches() {
    let a = plain(10, 8);
    let mut b = changed(&a, &block(3, 2), 2, 20);
    b.get_pixel_mut(4, 3).0[2] = 80; // the centre darker, the eight others brighter
    let c = cmp(&b, &a);
    assert!(c.matches());
    assert_eq!(c.differing_pixels, 9);
}

#[test]
fn directions_count_per_channel() {
    // Every pixel of the block differs in some channel, but no channel in all nine pixels.
    let a = plain(10, 8);
    let pts = block(3, 2);
    let b = changed(&a, &pts[..5], 0, 30);
    let b = changed(&b, &pts[5..], 1, 30);
    assert!(cmp(&b, &a).matches());
    // One channel brighter and another darker in all nine pixels: fails (per channel).
    let b = changed(&a, &pts, 0, 30);
    let b = changed(&b, &pts, 1, -30);
    assert_eq!(cmp(&b, &a).failing_blocks, 1);
}

#[test]
fn the_tolerance_is_8_inclusive() {
    let a = plain(10, 8);
    // |d| = 7 < 8 is cut to 0: a whole block 7 brighter matches.
    let b = changed(&a, &block(3, 2), 0, 7);
    let c = cmp(&b, &a);
    assert!(c.matches());
    assert_eq!(c.differing_pixels, 0);
    // |d| = 8 is kept (`d[abs(d) < 8] = 0`): a whole block 8 brighter or darker fails.
    assert_eq!(cmp(&changed(&a, &block(3, 2), 0, 8), &a).failing_blocks, 1);
    assert_eq!(cmp(&changed(&a, &block(3, 2), 0, -8), &a).failing_blocks, 1);
    // One pixel of the block within tolerance saves the block.
    let mut b = changed(&a, &block(3, 2), 0, 8);
    b.get_pixel_mut(5, 4).0[0] = 107;
    assert!(cmp(&b, &a).matches());
}

#[test]
fn blocks_overlap() {
    // A 4x3 region: two overlapping blocks (corners (3,2) and (4,2)).
    let a = plain(10, 8);
    let mut pts = block(3, 2);
    pts.extend([(6, 2), (6, 3), (6, 4)]);
    assert_eq!(cmp(&changed(&a, &pts, 0, 50), &a).failing_blocks, 2);
    // Blocks at the image's corners count too.
    let b = changed(&a, &block(0, 0), 0, 50);
    let b = changed(&b, &block(7, 5), 0, 50);
    assert_eq!(cmp(&b, &a).failing_blocks, 2);
    // A 3x2 strip is no block.
    let strip = [(0, 0), (1, 0), (2, 0), (0, 1), (1, 1), (2, 1)];
    assert!(cmp(&changed(&a, &strip, 0, 50), &a).matches());
}

#[test]
fn alpha_is_a_channel() {
    let a = plain(5, 5);
    let b = changed(&a, &block(1, 1), 3, -100);
    assert_eq!(cmp(&b, &a).failing_blocks, 1);
}

#[test]
fn sizes_must_agree() {
    let e = compare(&plain(10, 8), &plain(8, 10)).unwrap_err();
    assert_eq!(e, "size: ours 10x8, theirs 8x10");
}

#[test]
fn images_smaller_than_3x3_fail() {
    // OpenSCAD's script divides by the number of blocks, 0: NaN is not 0%, a failure.
    assert!(!cmp(&plain(2, 5), &plain(2, 5)).matches());
    assert!(cmp(&plain(3, 3), &plain(3, 3)).matches());
}

#[test]
fn the_diff_image_marks_blocks_and_pixels() {
    let a = plain(10, 8);
    let b = changed(&a, &block(3, 2), 0, 50);
    let b = changed(&b, &[(8, 7)], 0, 50);
    let b = changed(&b, &[(0, 7)], 0, 3);
    let d = diff_image(&a, &cmp(&b, &a));
    assert_eq!(*d.get_pixel(4, 3), Rgba([255, 40, 40, 255]));
    assert_eq!(*d.get_pixel(8, 7), Rgba([255, 220, 0, 255]));
    let grey = *d.get_pixel(0, 0);
    assert_eq!(grey.0[0], grey.0[1]);
    assert_eq!(*d.get_pixel(0, 7), grey); // within tolerance: as equal
}

// ---------------------------------------------------------------------------------------------
// Silhouettes and IoU

#[test]
fn silhouette_by_alpha() {
    let mut img = RgbaImage::from_pixel(3, 2, Rgba([50, 60, 70, 0]));
    img.put_pixel(1, 0, Rgba([0, 0, 0, 1])); // barely visible: object
    img.put_pixel(2, 1, Rgba([255, 255, 255, 255]));
    assert_eq!(
        silhouette(&img, Background::Alpha),
        [false, true, false, false, false, true]
    );
}

#[test]
fn silhouette_by_colour_with_tolerance() {
    let bg = [200, 210, 220];
    let mut img = RgbaImage::from_pixel(4, 2, Rgba([200, 210, 220, 255]));
    img.put_pixel(0, 0, Rgba([205, 210, 220, 255])); // 5 off: within tolerance 5
    img.put_pixel(1, 0, Rgba([200, 204, 220, 255])); // 6 off in green: object
    img.put_pixel(2, 0, Rgba([195, 215, 225, 255])); // 5 off in every channel: background
    img.put_pixel(3, 0, Rgba([200, 210, 226, 255])); // 6 off in blue: object
    img.put_pixel(0, 1, Rgba([200, 210, 220, 0])); // alpha is ignored: background
    img.put_pixel(1, 1, Rgba([0, 0, 0, 255]));
    let mask = silhouette(&img, Background::Color(bg, 5));
    assert_eq!(mask, [false, true, false, true, false, true, false, false]);
    // With no tolerance every changed pixel is object.
    let exact = silhouette(&img, Background::Color(bg, 0));
    assert_eq!(exact, [true, true, true, true, false, true, false, false]);
}

#[test]
fn iou_of_offset_squares() {
    // Two 10x10 squares, the second 5 px to the right: 50 pixels in both, 150 in either.
    let a = silhouette(&square(20, 12, 2, 1, 10), Background::Alpha);
    let b = silhouette(&square(20, 12, 7, 1, 10), Background::Alpha);
    assert_eq!(a.iter().filter(|&&p| p).count(), 100);
    assert!((iou(&a, &b) - 50.0 / 150.0).abs() < 1e-12);
    assert!((iou(&b, &a) - 50.0 / 150.0).abs() < 1e-12);
    // Offset diagonally by (5, 5): 25 in both, 175 in either.
    let c = silhouette(&square(20, 20, 0, 0, 10), Background::Alpha);
    let d = silhouette(&square(20, 20, 5, 5, 10), Background::Alpha);
    assert!((iou(&c, &d) - 25.0 / 175.0).abs() < 1e-12);
}

#[test]
fn iou_edge_cases() {
    let empty = [false; 6];
    let some = [false, true, true, false, false, false];
    assert_eq!(iou(&empty, &empty), 1.0);
    assert_eq!(iou(&[], &[]), 1.0);
    assert_eq!(iou(&empty, &some), 0.0);
    assert_eq!(iou(&some, &some), 1.0);
    let disjoint = [true, false, false, true, false, false];
    assert_eq!(iou(&some, &disjoint), 0.0);
}

#[test]
#[should_panic(expected = "silhouettes of different sizes")]
fn iou_wants_equal_lengths() {
    iou(&[true, false], &[true]);
}

// ---------------------------------------------------------------------------------------------
// compare_images

#[test]
fn identical_images_have_no_error() {
    let a = square(12, 9, 2, 2, 5);
    let s = compare_images(&a, &a, Background::Alpha).unwrap();
    assert_eq!(s.iou, 1.0);
    assert_eq!((s.mae, s.max, s.differing_pixels), (0.0, 0, 0));
    assert!(s.block_rule.matches());
}

#[test]
fn mean_and_largest_colour_error() {
    // 4x4 pixels, 48 colour samples; one pixel 51 redder, another 20 less green and 30 less
    // blue: 101 bytes in all.
    let a = plain(4, 4);
    let b = changed(&a, &[(1, 1)], 0, 51);
    let b = changed(&b, &[(3, 2)], 1, -20);
    let b = changed(&b, &[(3, 2)], 2, -30);
    let s = compare_images(&b, &a, Background::Color([100, 100, 100], 0)).unwrap();
    assert!((s.mae - 101.0 / (48.0 * 255.0)).abs() < 1e-12, "{}", s.mae);
    assert_eq!(s.max, 51);
    assert_eq!(s.differing_pixels, 2);
    // Two single pixels: OpenSCAD's rule lets them pass, and they count there too.
    assert!(s.block_rule.matches());
    assert_eq!(s.block_rule.differing_pixels, 2);
    // Against a grey background the changed pixels are the whole object of ours, none of theirs.
    assert_eq!(s.iou, 0.0);
    // Symmetric.
    let t = compare_images(&a, &b, Background::Color([100, 100, 100], 0)).unwrap();
    assert_eq!(
        (t.mae, t.max, t.differing_pixels),
        (s.mae, s.max, s.differing_pixels)
    );
}

#[test]
fn a_difference_of_one_byte_counts() {
    // Below OpenSCAD's tolerance, but a difference for the colour error.
    let a = plain(5, 5);
    let b = changed(&a, &[(0, 4)], 2, 1);
    let s = compare_images(&a, &b, Background::Alpha).unwrap();
    assert_eq!((s.max, s.differing_pixels), (1, 1));
    assert!((s.mae - 1.0 / (75.0 * 255.0)).abs() < 1e-15);
    assert_eq!(s.block_rule.differing_pixels, 0);
}

#[test]
fn a_whole_image_at_the_largest_error() {
    let black = RgbaImage::from_pixel(5, 4, Rgba([0, 0, 0, 255]));
    let white = RgbaImage::from_pixel(5, 4, Rgba([255, 255, 255, 255]));
    let s = compare_images(&black, &white, Background::Alpha).unwrap();
    assert_eq!((s.mae, s.max, s.differing_pixels), (1.0, 255, 20));
    assert_eq!(s.iou, 1.0); // both all object
    assert_eq!(s.block_rule.failing_blocks, 3 * 2);
}

#[test]
fn colour_errors_ignore_alpha_the_silhouette_and_the_rule_do_not() {
    // Theirs has the same colour bytes, but the square is transparent.
    let ours = square(10, 10, 2, 2, 5);
    let mut theirs = ours.clone();
    for p in theirs.pixels_mut() {
        p.0[3] = 0;
    }
    let s = compare_images(&ours, &theirs, Background::Alpha).unwrap();
    assert_eq!((s.mae, s.max, s.differing_pixels), (0.0, 0, 0));
    assert_eq!(s.iou, 0.0);
    assert!(!s.block_rule.matches());
    assert_eq!(s.block_rule.differing_pixels, 25);
}

#[test]
fn compare_images_wants_equal_sizes() {
    let e = compare_images(&plain(10, 8), &plain(10, 9), Background::Alpha).unwrap_err();
    assert_eq!(e, "size: ours 10x8, theirs 10x9");
}

#[test]
fn an_offset_render_has_the_squares_iou() {
    let ours = square(20, 12, 2, 1, 10);
    let theirs = square(20, 12, 7, 1, 10);
    let s = compare_images(&ours, &theirs, Background::Alpha).unwrap();
    assert!((s.iou - 1.0 / 3.0).abs() < 1e-12);
    // 100 pixels differ, 200 + 60 + 30 bytes each, over 240 pixels.
    assert_eq!(s.differing_pixels, 100);
    assert_eq!(s.max, 200);
    assert!((s.mae - 100.0 * 290.0 / (240.0 * 3.0 * 255.0)).abs() < 1e-12);
    assert!(!s.block_rule.matches());
}

// ---------------------------------------------------------------------------------------------
// The three-panel picture

#[test]
fn three_panels_side_by_side() {
    let a = plain(7, 5);
    let b = changed(&a, &[(2, 3)], 0, 60);
    let b = changed(&b, &[(4, 1)], 1, -100);
    let p = three_panel(&a, &b);
    assert_eq!(p.dimensions(), (21, 5));
    // Opaque images are copied as they are.
    assert_eq!(*p.get_pixel(2, 3), GREY);
    assert_eq!(*p.get_pixel(7 + 2, 3), Rgba([160, 100, 100, 255]));
    assert_eq!(*p.get_pixel(7 + 4, 1), Rgba([100, 0, 100, 255]));
    // The difference: black where the images agree, the difference times 4 (at most 255)
    // where they do not.
    for y in 0..5 {
        for x in 0..7 {
            let d = *p.get_pixel(14 + x, y);
            let want = match (x, y) {
                (2, 3) => Rgba([240, 0, 0, 255]),
                (4, 1) => Rgba([0, 255, 0, 255]),
                _ => Rgba([0, 0, 0, 255]),
            };
            assert_eq!(d, want, "difference at ({x}, {y})");
        }
    }
    // Every pixel is opaque.
    assert!(p.pixels().all(|q| q.0[3] == 255));
}

#[test]
fn three_panels_show_transparency_on_a_light_checkerboard() {
    let ours = square(20, 12, 2, 1, 10);
    let theirs = square(20, 12, 7, 1, 10);
    let p = three_panel(&ours, &theirs);
    assert_eq!(p.dimensions(), (60, 12));
    // Transparent pixels are light grey, in two shades, in both image panels.
    let back: Vec<Rgba<u8>> = [(0, 0), (0, 8), (8, 0), (15, 11)]
        .iter()
        .map(|&(x, y)| *p.get_pixel(x, y))
        .collect();
    for q in &back {
        assert!(
            q.0[0] == q.0[1] && q.0[1] == q.0[2] && q.0[0] >= 190,
            "{q:?}"
        );
        assert_eq!(q.0[3], 255);
    }
    assert_ne!(back[0], back[1]);
    assert_eq!(*p.get_pixel(20, 0), back[0]);
    // The squares as they are.
    assert_eq!(*p.get_pixel(3, 2), Rgba([200, 60, 30, 255]));
    assert_eq!(*p.get_pixel(20 + 16, 2), Rgba([200, 60, 30, 255]));
    // The difference: bright where only one square is (alpha 255 against 0, times 4), black
    // where both are or neither is.
    assert_eq!(*p.get_pixel(40 + 3, 5), Rgba([255, 255, 255, 255]));
    assert_eq!(*p.get_pixel(40 + 16, 5), Rgba([255, 255, 255, 255]));
    assert_eq!(*p.get_pixel(40 + 9, 5), Rgba([0, 0, 0, 255]));
    assert_eq!(*p.get_pixel(40, 0), Rgba([0, 0, 0, 255]));
}

#[test]
fn half_transparent_pixels_are_blended() {
    let img = RgbaImage::from_pixel(1, 1, Rgba([0, 0, 0, 128]));
    let p = three_panel(&img, &img);
    let q = *p.get_pixel(0, 0);
    // Half of the checkerboard's grey (238) shows through black.
    assert_eq!(q, Rgba([119, 119, 119, 255]));
    assert_eq!(*p.get_pixel(2, 0), Rgba([0, 0, 0, 255]));
}

#[test]
fn three_panels_of_different_sizes() {
    let a = plain(4, 3);
    let b = plain(2, 5);
    let p = three_panel(&a, &b);
    assert_eq!(p.dimensions(), (12, 5));
    // Where both reach and agree: black; where only one reaches: white.
    assert_eq!(*p.get_pixel(8 + 1, 1), Rgba([0, 0, 0, 255]));
    assert_eq!(*p.get_pixel(8 + 3, 1), Rgba([255, 255, 255, 255]));
    assert_eq!(*p.get_pixel(8 + 1, 4), Rgba([255, 255, 255, 255]));
    assert_eq!(*p.get_pixel(8 + 3, 4), Rgba([255, 255, 255, 255]));
}

#[test]
fn write_failure_writes_the_three_panels() {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("compare-helper");
    let _ = std::fs::remove_dir_all(&dir);
    let ours = square(20, 12, 2, 1, 10);
    let theirs = square(20, 12, 7, 1, 10);
    let path = write_failure(&dir, "sub/model.scad", &ours, &theirs);
    assert_eq!(path, dir.join("sub/model.scad.diff.png"));
    let back = image::open(&path).unwrap().to_rgba8();
    assert_eq!(back, three_panel(&ours, &theirs));
}
