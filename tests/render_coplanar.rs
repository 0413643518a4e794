//! Coplanar faces (issue 21's rule, `docs/csg-tree.md`): a subtracted solid flush with the face
//! of the solid it cuts (the usual idiom: a counterbore whose top is the plate's top) removes
//! that face on every ray. Before the rule some rays kept a sliver of the face, and a plate with
//! flush counterbores showed lit lines across its holes (948 such pixels at 512×512 below).

use scadbeam::render::{Antialias, Facets, Image, RenderSettings};
use scadbeam::snapshot::{Model, View};

/// A plate with a 4 × 4 grid of counterbores whose tops are flush with its top (z = 4), and
/// the same counterbores standing 0.5 above it (not flush: nothing to decide).
fn plates() -> (Model, Model) {
    let src = |lift: f64| {
        format!(
            "$fn = 80; difference() {{ cube([40, 40, 4]); \
             for (i = [0 : 3], j = [0 : 3]) translate([8 + i * 8, 8 + j * 8, 2]) \
             cylinder(d = 6, h = {}); }}",
            2.0 + lift
        )
    };
    (
        Model::from_source(&src(0.0)).expect("the flush plate evaluates"),
        Model::from_source(&src(0.5)).expect("the plate evaluates"),
    )
}

/// Pixels of the lit top face's colour with darker pixels above and below them: a face left
/// in a hole along a line of rays.
fn lines(img: &Image, top: [u8; 4]) -> usize {
    // The inside of a hole is shaded and shadowed: far darker in red than the lit top.
    let dark = |p: [u8; 4]| u16::from(p[0]) + 100 < u16::from(top[0]);
    let mut n = 0;
    for y in 1..img.height - 1 {
        for x in 0..img.width {
            if img.get(x, y) == top && dark(img.get(x, y - 1)) && dark(img.get(x, y + 1)) {
                n += 1;
            }
        }
    }
    n
}

#[test]
fn a_flush_cut_leaves_a_clean_hole() {
    let (flush, raised) = plates();
    let view = View::default_view(512, 512);
    for aa in [
        Antialias::None,
        Antialias::Supersample(2),
        Antialias::default(),
    ] {
        let settings = RenderSettings {
            aa,
            threads: 2,
            ..RenderSettings::default()
        };
        let a = flush.render(&view, &settings, Facets::Auto);
        let b = raised.render(&view, &settings, Facets::Auto);
        // The lit top face: the colour at the plate's middle between holes, the same in both.
        let top = b.get(256, 256).max(a.get(256, 256));
        let (la, lb) = (lines(&a, top), lines(&b, top));
        eprintln!("{aa:?}: lines of lit face in the holes: flush {la}, raised {lb}");
        assert_eq!(
            lb, 0,
            "{aa:?}: the raised counterbores leave no face in the holes"
        );
        assert_eq!(
            la, 0,
            "{aa:?}: the flush counterbores leave no face in the holes"
        );
    }
}
