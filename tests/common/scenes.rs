//! The generated scenes of the beam tracer's claims (issue 5), shared by
//! `tests/render_beam_aa.rs` and the POV-Ray peer benchmark (`benches/povray.rs`): sub-pixel
//! spheres and thin cylinders before a backdrop, thin poles and small spheres whose shadows fall
//! on a floor, all seen from above through an orthogonal camera at one pixel per world unit;
//! and how to count what a picture of them misses.

use glam::DVec3;
use scadbeam::render::Image;
use scadbeam::render::camera::{Camera, CameraSpec, CameraView, Projection};

/// The side, in pixels (and world units), of the generated scenes' images.
pub const SIDE: u32 = 128;

/// The small-objects scene's backdrop, alone.
pub const BACKDROP: &str =
    "color([0.1, 0.1, 0.12]) translate([-100, -100, -20]) cube([200, 200, 1]);\n";

/// The small-shadows scene's floor, alone.
pub const FLOOR: &str =
    "color([0.9, 0.9, 0.85]) translate([-100, -100, -1]) cube([200, 200, 1]);\n";

/// A repeatable number in `[0, 1)`.
pub fn hash(i: u64) -> f64 {
    let mut v = i
        .wrapping_mul(0x9e37_79b9_7f4a_7c15)
        .wrapping_add(0x632b_e59b_d9b4_e019);
    v = (v ^ (v >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    v = (v ^ (v >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    v ^= v >> 31;
    (v >> 11) as f64 / (1u64 << 53) as f64
}

/// Looking straight down at the origin, orthogonal, [`SIDE`] pixels for [`SIDE`] world units.
pub fn top_camera() -> Camera {
    let half = SIDE as f64 / 2.0;
    let d = half / (scadbeam::render::camera::DEFAULT_FOV.to_radians() / 2.0).tan();
    let spec = CameraSpec {
        view: CameraView::Gimbal {
            translate: DVec3::ZERO,
            rotate: DVec3::ZERO,
            distance: d,
        },
        projection: Projection::Orthogonal,
        width: SIDE,
        height: SIDE,
        ..CameraSpec::default()
    };
    Camera::resolve(&spec, None)
}

/// Whether two pixels differ in colour (alpha not counted).
pub fn differs(a: [u8; 4], b: [u8; 4]) -> bool {
    a[..3] != b[..3]
}

/// The pixel (column, row) a world point falls in.
pub fn pixel_of(cam: &Camera, p: DVec3) -> (u32, u32) {
    let (x, y) = cam.project(p);
    (x.floor() as u32, y.floor() as u32)
}

/// The small-objects scene: its source, and where its spheres and cylinders are.
pub struct SmallScene {
    /// The whole scene (backdrop included).
    pub src: String,
    /// The spheres' centres.
    pub spheres: Vec<DVec3>,
    /// The cylinders' axes, end to end.
    pub cylinders: Vec<(DVec3, DVec3)>,
}

/// 500 spheres of 0.1–0.6 px across and 50 cylinders 0.2 px wide before [`BACKDROP`].
pub fn small_objects() -> SmallScene {
    let mut src = String::from(BACKDROP);
    let mut spheres = Vec::new();
    // 500 spheres, one per 5×4-pixel cell of a 25×20 grid over the upper part of the image,
    // at sub-pixel positions; diameters from 0.1 to 0.6 px.
    for i in 0..500u64 {
        let (col, row) = ((i % 25) as f64, (i / 25) as f64);
        let x = -62.5 + col * 5.0 + 1.0 + 3.0 * hash(2 * i);
        let y = 62.0 - row * 4.0 - 1.0 - 2.0 * hash(2 * i + 1);
        let d = 0.1 + 0.5 * hash(1000 + i);
        src += &format!("color([1, 1, 1]) translate([{x}, {y}, 0]) sphere(d = {d}, $fn = 16);\n");
        spheres.push(DVec3::new(x, y, 0.0));
    }
    // 50 cylinders 0.2 px wide and 9 px long, at assorted angles, below the spheres.
    let mut cylinders = Vec::new();
    for i in 0..50u64 {
        let (col, row) = ((i % 10) as f64, (i / 10) as f64);
        let c = DVec3::new(-58.0 + col * 12.0, -24.0 - row * 8.0, 0.0);
        let a = 180.0 * hash(5000 + i);
        src += &format!(
            "color([1, 0.9, 0.6]) translate([{}, {}, 0]) rotate([0, 0, {a}]) rotate([0, 90, 0]) \
             cylinder(d = 0.2, h = 9, center = true, $fn = 8);\n",
            c.x, c.y
        );
        let dir = DVec3::new(a.to_radians().cos(), a.to_radians().sin(), 0.0);
        cylinders.push((c - dir * 4.5, c + dir * 4.5));
    }
    SmallScene {
        src,
        spheres,
        cylinders,
    }
}

/// The small-shadows scene: thin poles and small raised spheres over [`FLOOR`], their shadows
/// 0.2 to 0.6 px wide.
pub fn small_shadows() -> String {
    let mut src = String::from(FLOOR);
    for i in 0..12u64 {
        let x = -50.0 + 9.0 * i as f64 + hash(7000 + i);
        let y = 30.0 + 10.0 * hash(7100 + i);
        let d = 0.2 + 0.3 * hash(7200 + i);
        src += &format!("translate([{x}, {y}, 0]) cylinder(d = {d}, h = 6, $fn = 8);\n");
        let y = -20.0 - 10.0 * hash(7300 + i);
        let d = 0.25 + 0.3 * hash(7400 + i);
        src += &format!("translate([{x}, {y}, 3]) sphere(d = {d}, $fn = 12);\n");
    }
    src
}

/// The pixels a segment crosses for at least half a pixel of its length.
pub fn crossed_pixels(cam: &Camera, a: DVec3, b: DVec3) -> Vec<(u32, u32)> {
    let steps = 2000;
    let len = {
        let (pa, pb) = (cam.project(a), cam.project(b));
        ((pa.0 - pb.0).powi(2) + (pa.1 - pb.1).powi(2)).sqrt()
    };
    let mut count = std::collections::BTreeMap::new();
    for k in 0..steps {
        let p = a + (b - a) * ((k as f64 + 0.5) / steps as f64);
        *count.entry(pixel_of(cam, p)).or_insert(0usize) += 1;
    }
    count
        .into_iter()
        .filter(|&(_, n)| n as f64 * len / steps as f64 >= 0.5)
        .map(|(p, _)| p)
        .collect()
}

/// How many spheres, and how many of the pixels the cylinders cross, an image leaves
/// unchanged from the bare backdrop; and how many pixels the cylinders cross.
pub fn misses(img: &Image, bare: &Image, sc: &SmallScene, cam: &Camera) -> (usize, usize, usize) {
    let sphere_miss = sc
        .spheres
        .iter()
        .filter(|&&p| {
            let (x, y) = pixel_of(cam, p);
            !differs(img.get(x, y), bare.get(x, y))
        })
        .count();
    let mut pixels = 0;
    let mut cyl_miss = 0;
    for &(a, b) in &sc.cylinders {
        for (x, y) in crossed_pixels(cam, a, b) {
            pixels += 1;
            if !differs(img.get(x, y), bare.get(x, y)) {
                cyl_miss += 1;
            }
        }
    }
    (sphere_miss, cyl_miss, pixels)
}

/// Whether some channel of `a` is below `b`'s.
pub fn darker(a: [u8; 4], b: [u8; 4]) -> bool {
    (0..3).any(|i| a[i] < b[i])
}

/// The floor pixels that `reference` shows darker than `bare` (the floor alone), leaving out
/// the casters' own pixels: those where `unshadowed` (the scene without shadows) differs from
/// `bare_unshadowed` (the floor alone without shadows).
pub fn shadow_pixels(
    reference: &Image,
    bare: &Image,
    unshadowed: &Image,
    bare_unshadowed: &Image,
) -> Vec<(u32, u32)> {
    let mut out = Vec::new();
    for y in 0..reference.height {
        for x in 0..reference.width {
            if differs(unshadowed.get(x, y), bare_unshadowed.get(x, y)) {
                continue; // a caster, not its shadow
            }
            if darker(reference.get(x, y), bare.get(x, y)) {
                out.push((x, y));
            }
        }
    }
    out
}

/// Of the shadow `pixels`, those `img` leaves as light as `bare`.
pub fn lost_shadow(img: &Image, bare: &Image, pixels: &[(u32, u32)]) -> Vec<(u32, u32)> {
    pixels
        .iter()
        .copied()
        .filter(|&(x, y)| !darker(img.get(x, y), bare.get(x, y)))
        .collect()
}

/// The 8-connected groups of `pixels` (each group one shadow, where shadows do not touch).
pub fn groups(pixels: &[(u32, u32)]) -> Vec<Vec<(u32, u32)>> {
    let mut left: std::collections::BTreeSet<(u32, u32)> = pixels.iter().copied().collect();
    let mut out = Vec::new();
    while let Some(&start) = left.iter().next() {
        left.remove(&start);
        let mut group = vec![start];
        let mut i = 0;
        while i < group.len() {
            let (x, y) = group[i];
            i += 1;
            for dy in -1i64..=1 {
                for dx in -1i64..=1 {
                    let (nx, ny) = (x as i64 + dx, y as i64 + dy);
                    if nx < 0 || ny < 0 {
                        continue;
                    }
                    let n = (nx as u32, ny as u32);
                    if left.remove(&n) {
                        group.push(n);
                    }
                }
            }
        }
        out.push(group);
    }
    out
}
