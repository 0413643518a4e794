//! Sampled edge pixels (issue 19, `docs/beam-tracing.md`, "Sampled edge pixels"): where three
//! surfaces meet in a pixel (coverage does not apply) and nothing small or thin can hide, the
//! default beam tracer colours the pixel from rays inside it instead of subdividing it. On a
//! scene of overlapping wide boxes and spheres in three colours, seen from above with shadows,
//! the path must run on more than 50 pixels (600 on the chain below), and the default's edge pixels (the sampled ones
//! among them; they are not marked apart) must be at least as close to `ss:16` as `ss:4`'s
//! are, on average, and its worst pixel no worse than `ss:4`'s. The same holds on a chain of
//! 90 overlapping spheres in a union (a knot drawn as printable models draw it), where corners
//! that see the same sphere cross different spheres behind it: with only plain leaves in the
//! pixel (no difference or intersection can carve a thin wall) that does not stop the path.

mod common;

use common::scenes::{BACKDROP, top_camera};
use scadbeam::render::{Antialias, Facets, Image, Look, Prepared, RenderSettings, render};

fn draw(src: &str, settings: &RenderSettings) -> (Image, scadbeam::render::RenderStats) {
    let scene = common::scene(src);
    let p = Prepared::new(&scene, Facets::Auto);
    render(&p, &top_camera(), settings)
}

fn scene() -> String {
    let mut src = BACKDROP.to_string();
    let mut rng = common::Rng(19);
    let colours = ["[0.9, 0.3, 0.2]", "[0.2, 0.7, 0.3]", "[0.3, 0.4, 0.9]"];
    for i in 0..40 {
        let c = rng.vec(-50.0, 50.0);
        let col = colours[i % 3];
        if i % 2 == 0 {
            let (a, w, h) = (
                rng.range(0.0, 90.0),
                rng.range(6.0, 14.0),
                rng.range(6.0, 14.0),
            );
            src += &format!(
                "color({col}) translate([{}, {}, 2]) rotate([0, 0, {a}]) cube([{w}, {h}, {}]);\n",
                c.x,
                c.y,
                rng.range(2.0, 8.0)
            );
        } else {
            src += &format!(
                "color({col}) translate([{}, {}, 4]) sphere({}, $fn = 64);\n",
                c.x,
                c.y,
                rng.range(3.0, 7.0)
            );
        }
    }
    src
}

/// A ring of 90 overlapping spheres around a tilted circle, one colour.
fn chain() -> String {
    let mut src = BACKDROP.to_string();
    src += "color([0.9, 0.7, 0.2]) union() {\n";
    for i in 0..90 {
        let a = (i as f64 * 4.0).to_radians();
        let (x, y, z) = (40.0 * a.cos(), 30.0 * a.sin(), 4.0 + 6.0 * (3.0 * a).sin());
        src += &format!("  translate([{x}, {y}, {z}]) sphere(5, $fn = 48);\n");
    }
    src + "}\n"
}

#[test]
fn sampled_edge_pixels_are_as_good_as_ss4() {
    check(&scene(), "boxes and spheres", 50);
}

#[test]
fn sampled_union_pixels_are_as_good_as_ss4() {
    // 193 pixels when same-surface corners had to cross alike (measured 2026-12-25), 1,350 now.
    check(&chain(), "a chain of spheres", 600);
}

fn check(src: &str, name: &str, min_sampled: u64) {
    let base = RenderSettings {
        look: Look::Shaded,
        threads: 1,
        ..RenderSettings::default()
    };
    let (beam, stats) = draw(src, &base);
    let with = |aa| RenderSettings { aa, ..base };
    let (fine, _) = draw(src, &with(Antialias::Supersample(16)));
    let (ss4, _) = draw(src, &with(Antialias::Supersample(4)));
    // The pixels the sampled path coloured are not marked; compare on every pixel where
    // `ss:4` and the reference differ (the edges) and on the whole image.
    let err = |img: &Image, i: usize| {
        (0..3)
            .map(|c| img.pixels[i][c].abs_diff(fine.pixels[i][c]))
            .max()
            .unwrap_or(0)
    };
    let n = fine.pixels.len();
    let edges: Vec<usize> = (0..n)
        .filter(|&i| {
            let (x, y) = (
                (i % fine.width as usize) as u32,
                (i / fine.width as usize) as u32,
            );
            let here = fine.get(x, y);
            [(1i32, 0i32), (0, 1)].iter().any(|&(dx, dy)| {
                let (xx, yy) = (x as i32 + dx, y as i32 + dy);
                xx < fine.width as i32
                    && yy < fine.height as i32
                    && (0..3).any(|c| here[c].abs_diff(fine.get(xx as u32, yy as u32)[c]) > 16)
            })
        })
        .collect();
    let mean =
        |img: &Image| edges.iter().map(|&i| err(img, i) as f64).sum::<f64>() / edges.len() as f64;
    let worst = |img: &Image| (0..n).map(|i| err(img, i)).max().unwrap_or(0);
    let (mb, m4) = (mean(&beam), mean(&ss4));
    let (wb, w4) = (worst(&beam), worst(&ss4));
    eprintln!(
        "{name}: sampled pixels {}, refined {}, coverage pixels {}; on {} edge pixels mean error \
         beam {mb:.2} / ss:4 {m4:.2} levels, worst pixel beam {wb} / ss:4 {w4}",
        stats.beam.sampled_pixels,
        stats.beam.refined,
        stats.beam.coverage_pixels,
        edges.len()
    );
    assert!(
        stats.beam.sampled_pixels > min_sampled,
        "{name}: the sampled path ran on {} pixels",
        stats.beam.sampled_pixels
    );
    assert!(edges.len() > 500, "{name} has edges ({})", edges.len());
    assert!(
        mb <= m4,
        "{name}: beam's edge pixels are {mb:.2} levels off, ss:4's {m4:.2}"
    );
    assert!(
        wb <= w4,
        "{name}: beam's worst pixel is {wb} levels off, ss:4's {w4}"
    );
}
