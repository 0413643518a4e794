//! Span-list booleans: algebraic laws checked with proptest, comparing results as interval sets.

use glam::DVec3;
use proptest::prelude::*;
use scadbeam::render::ray::Hit;
use scadbeam::render::span::{self, Span, Spans};

fn hit(t: f64, prim: u32) -> Hit {
    Hit {
        t,
        prim,
        face: 0,
        normal: DVec3::X,
        cut: false,
    }
}

/// A normalised span list from integer cut points (small integers make touching ends common).
fn spans_from(cuts: Vec<u8>, prim: u32) -> Spans {
    let mut c: Vec<f64> = cuts.into_iter().map(f64::from).collect();
    c.sort_by(f64::total_cmp);
    c.dedup();
    let raw: Vec<Span> = c
        .chunks_exact(2)
        .map(|w| Span {
            enter: hit(w[0], prim),
            exit: hit(w[1], prim),
        })
        .collect();
    // Pairs of distinct sorted cuts may touch (a, b), (b, c) only if cuts repeat, which dedup
    // removed; still normalise through a union with nothing.
    span::union2(&raw, &[])
}

fn arb(prim: u32) -> impl Strategy<Value = Spans> {
    proptest::collection::vec(0u8..40, 0..12).prop_map(move |c| spans_from(c, prim))
}

fn set(s: &[Span]) -> Vec<(f64, f64)> {
    s.iter().map(|s| (s.enter.t, s.exit.t)).collect()
}

fn sorted_disjoint(s: &[Span]) -> bool {
    s.iter().all(|s| s.enter.t < s.exit.t) && s.windows(2).all(|w| w[0].exit.t < w[1].enter.t)
}

fn window(lo: f64, hi: f64) -> Spans {
    let mut s = Spans::new();
    s.push(Span {
        enter: hit(lo, 99),
        exit: hit(hi, 99),
    });
    s
}

proptest! {
    #[test]
    fn union_commutes(a in arb(0), b in arb(1)) {
        prop_assert_eq!(set(&span::union2(&a, &b)), set(&span::union2(&b, &a)));
    }

    #[test]
    fn intersection_commutes(a in arb(0), b in arb(1)) {
        prop_assert_eq!(set(&span::intersection2(&a, &b)), set(&span::intersection2(&b, &a)));
    }

    #[test]
    fn union_associates(a in arb(0), b in arb(1), c in arb(2)) {
        let l = span::union2(&span::union2(&a, &b), &c);
        let r = span::union2(&a, &span::union2(&b, &c));
        prop_assert_eq!(set(&l), set(&r));
        let n = span::union(&[a, b, c]);
        prop_assert_eq!(set(&l), set(&n));
    }

    #[test]
    fn intersection_associates(a in arb(0), b in arb(1), c in arb(2)) {
        let l = span::intersection2(&span::intersection2(&a, &b), &c);
        let r = span::intersection2(&a, &span::intersection2(&b, &c));
        prop_assert_eq!(set(&l), set(&r));
        prop_assert_eq!(set(&l), set(&span::intersection(&[a, b, c])));
    }

    #[test]
    fn self_difference_is_empty(a in arb(0)) {
        prop_assert!(span::difference2(&a, &a).is_empty());
    }

    #[test]
    fn difference_is_intersection_with_complement(a in arb(0), b in arb(1)) {
        // Complement of B within a window covering everything: W − B.
        let w = window(-1.0, 50.0);
        let not_b = span::difference2(&w, &b);
        let l = span::difference2(&a, &b);
        let r = span::intersection2(&a, &not_b);
        prop_assert_eq!(set(&l), set(&r));
        // De Morgan: W − (A ∪ B) == (W − A) ∩ (W − B).
        let l = span::difference2(&w, &span::union2(&a, &b));
        let r = span::intersection2(&span::difference2(&w, &a), &not_b);
        prop_assert_eq!(set(&l), set(&r));
    }

    #[test]
    fn union_with_empty_is_identity(a in arb(0)) {
        prop_assert_eq!(set(&span::union2(&a, &[])), set(&a));
        prop_assert_eq!(set(&span::union2(&[], &a)), set(&a));
        prop_assert_eq!(set(&span::difference2(&a, &[])), set(&a));
        prop_assert!(span::intersection2(&a, &[]).is_empty());
    }

    #[test]
    fn results_sorted_and_disjoint(a in arb(0), b in arb(1), c in arb(2)) {
        prop_assert!(sorted_disjoint(&span::union(&[a.clone(), b.clone(), c.clone()])));
        prop_assert!(sorted_disjoint(&span::intersection(&[a.clone(), b.clone(), c.clone()])));
        prop_assert!(sorted_disjoint(&span::difference(&[a, b, c])));
    }

    #[test]
    fn difference_flips_subtracted_surfaces(a in arb(0), b in arb(1)) {
        for s in span::difference2(&a, &b) {
            for h in [s.enter, s.exit] {
                // prim 1 surfaces come from B and must be flipped; A's keep their normal.
                let want = if h.prim == 1 { -DVec3::X } else { DVec3::X };
                prop_assert_eq!(h.normal, want);
            }
        }
    }
}

#[test]
fn touching_spans_merge_in_a_union() {
    let a = window(0.0, 1.0);
    let b = window(1.0, 2.0);
    assert_eq!(set(&span::union2(&a, &b)), vec![(0.0, 2.0)]);
    // Two solids that only touch share nothing.
    assert!(span::intersection2(&a, &b).is_empty());
    assert_eq!(set(&span::difference2(&a, &b)), vec![(0.0, 1.0)]);
}

#[test]
fn surfaces_inside_and_outside() {
    let solid = window(0.0, 10.0);
    let mut surf = Spans::new();
    surf.push(Span {
        enter: hit(5.0, 1),
        exit: hit(5.0, 1),
    });
    surf.push(Span {
        enter: hit(20.0, 1),
        exit: hit(20.0, 1),
    });
    // A surface inside a solid survives an intersection; one outside does not.
    assert_eq!(set(&span::intersection2(&solid, &surf)), vec![(5.0, 5.0)]);
    // A surface subtracts nothing.
    assert_eq!(set(&span::difference2(&solid, &surf)), vec![(0.0, 10.0)]);
    // A surface inside a subtracted solid is gone, the one outside stays.
    assert_eq!(set(&span::difference2(&surf, &solid)), vec![(20.0, 20.0)]);
}

/// A subtracted span flush with the solid's entry or exit (within rounding) removes that end:
/// no zero-length sliver of the face is left; a wall a millionth of the distance thick stays.
#[test]
fn flush_cuts_leave_no_sliver() {
    let s = |a: f64, b: f64, prim| Span {
        enter: hit(a, prim),
        exit: hit(b, prim),
    };
    let solid = [s(10.0, 20.0, 0)];
    // Flush at the entry (a counterbore whose top is the plate's top), either side of it.
    for d in [-1e-13, 0.0, 1e-13] {
        let r = span::difference2(&solid, &[s(10.0 + d, 15.0, 1)]);
        assert_eq!(r.len(), 1, "{d}: {r:?}");
        assert_eq!(
            r[0].enter.prim, 1,
            "{d}: the face seen is the cut's, not a sliver"
        );
        assert!((r[0].enter.t - 15.0).abs() < 1e-12);
        // Flush at the exit.
        let r = span::difference2(&solid, &[s(15.0, 20.0 + d, 1)]);
        assert_eq!(r.len(), 1, "{d}: {r:?}");
        assert_eq!(r[0].exit.prim, 1);
        // Both: nothing is left.
        assert!(span::difference2(&solid, &[s(10.0 + d, 20.0 - d, 1)]).is_empty());
    }
    // A thin wall that is meant: 1e-6 of the distance.
    let r = span::difference2(&solid, &[s(10.0 + 1e-5, 15.0, 1)]);
    assert_eq!(r.len(), 2, "{r:?}");
    assert_eq!(r[0].enter.prim, 0);
    // A wall left between two cuts stays however thin (OpenSCAD's issue 1165: two cubes
    // 8.8e-11 apart): only the solid's own faces are matched with tolerance.
    let r = span::difference2(&solid, &[s(9.0, 15.0, 1), s(15.0 + 1e-12, 21.0, 2)]);
    assert_eq!(r.len(), 1, "{r:?}");
    assert_eq!((r[0].enter.prim, r[0].exit.prim), (1, 2));
    assert!(r[0].exit.t > r[0].enter.t);
    // The same two cuts as two differences in turn (as `difference() { a; b; c; }` is traced):
    // the second sees the first's cut wall, and keeps the wall too.
    let once = span::difference2(&solid, &[s(9.0, 15.0, 1)]);
    assert!(once[0].enter.cut, "a cut wall is marked");
    let r = span::difference2(&once, &[s(15.0 + 1e-12, 21.0, 2)]);
    assert_eq!(r.len(), 1, "{r:?}");
    assert!(r[0].exit.t > r[0].enter.t);
}
