//! Fig. 2 (d)–(f): how the four corner rays of a region (or the four shadow rays of a patch)
//! cross the bare candidates of a list, compared crossing by crossing: the same leaves in the
//! same order through the same faces, every candidate crossed by all four ([`Crossing`]).

use crate::render::ray::Ray;
use crate::render::span::Span;

use super::region::BeamTracer;

/// One crossing of a candidate's surface by a ray.
#[derive(Clone, Copy, Debug)]
pub(super) struct Event {
    /// Where along the ray.
    pub(super) t: f64,
    /// The candidate's position in the list.
    pub(super) idx: u32,
    /// The candidate's face crossed.
    pub(super) face: u32,
    /// Leaving the candidate (else entering it).
    pub(super) exit: bool,
}

/// How four rays cross a list.
pub(super) enum Crossing {
    /// In the same order through the same faces, every candidate by all four.
    Same,
    /// Differently.
    Differ,
    /// Some candidate is missed by some ray (by all of them: a small object).
    Unmet,
}

/// The crossings' scratch space, per worker.
#[derive(Default)]
pub(super) struct Crossings {
    /// Per ray: its crossings of the list, in canonical order.
    pub(super) events: [Vec<Event>; 4],
    /// One leaf's spans along one ray.
    pub(super) spans: Vec<Span>,
    /// Per candidate of the last list compared: whether it was crossed (by all four rays
    /// after [`BeamTracer::compare`] returns [`Crossing::Unmet`] past its order test, else by
    /// any of them).
    pub(super) crossed: Vec<bool>,
    /// Per candidate: how many of the rays start inside it (shadow rays).
    pub(super) touched: Vec<u8>,
}

impl BeamTracer<'_, '_> {
    /// Compares the crossings of the candidates `list` along the four rays within
    /// `(t0, t1)`. With `touch` (shadow rays, which start on a surface), a candidate that
    /// holds a ray's origin (within `t0`) counts as met by that ray, and one that holds all
    /// four origins as met by all: a convex leaf the patch lies on, which a ray leaving the
    /// surface leaves at once.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn compare(
        &self,
        x: &mut Crossings,
        rays: &[Ray; 4],
        list: &[u32],
        t0: f64,
        t1: f64,
        touch: bool,
        far_side: Option<(u32, bool)>,
        front: Option<Front>,
    ) -> Crossing {
        let n = list.len();
        let bs = x;
        bs.touched.clear();
        bs.touched.resize(n, 0);
        for (k, ray) in rays.iter().enumerate() {
            let mut ev = std::mem::take(&mut bs.events[k]);
            ev.clear();
            for (i, &p) in list.iter().enumerate() {
                let Some(shape) = self.tr.scene.leaf_shape(p) else {
                    continue;
                };
                bs.spans.clear();
                shape.local_spans_into(ray, &mut bs.spans);
                if touch
                    && bs
                        .spans
                        .iter()
                        .any(|sp| sp.enter.t <= t0 && sp.exit.t >= -t0)
                {
                    bs.touched[i] += 1;
                }
                for sp in &bs.spans {
                    for (b, exit) in [(sp.enter, false), (sp.exit, true)] {
                        if b.t > t0 && b.t < t1 {
                            ev.push(Event {
                                t: b.t,
                                idx: i as u32,
                                face: b.face,
                                exit,
                            });
                        }
                        if sp.is_surface() {
                            break;
                        }
                    }
                }
            }
            canonical_order(&mut ev);
            bs.events[k] = ev;
        }
        bs.crossed.clear();
        bs.crossed.extend(bs.touched.iter().map(|&t| t == 4));
        for ev in &bs.events {
            for e in ev {
                bs.crossed[e.idx as usize] = true;
            }
        }
        if bs.crossed.iter().any(|x| !x) {
            return Crossing::Unmet;
        }
        // Only what lies in front of the opaque surface the four rays end on ([`Front`]).
        if let Some(f) = front {
            let ev = &bs.events;
            bs.crossed.fill(false);
            let crossed = &mut bs.crossed;
            let seqs = [&ev[0][..], &ev[1][..], &ev[2][..], &ev[3][..]];
            let mut met = |i: u32| crossed[i as usize] = true;
            let same = front_same(seqs, f, |_| true, far_side, &mut met);
            // Unmet: `crossed` says which candidates the rays cross in front of the surface.
            if let Some(v) = f.verdict(same, crossed.iter().all(|&x| x)) {
                return v;
            }
        }
        // `far_side`: the crossings of one leaf on one side (its exit, or its entry) whose face
        // does not matter (the visible leaf's side behind the visible point); their place in
        // the order still does.
        let loose = |e: &Event| far_side.is_some_and(|(p, exit)| e.idx == p && e.exit == exit);
        let same = |a: &[Event], b: &[Event]| {
            a.len() == b.len()
                && a.iter().zip(b).all(|(x, y)| {
                    x.idx == y.idx && x.exit == y.exit && (x.face == y.face || loose(x))
                })
        };
        let ev = &bs.events;
        if !(1..4).all(|k| same(&ev[0], &ev[k])) {
            return Crossing::Differ;
        }
        // Every candidate crossed by all four rays: the first ray crosses all of them (or all
        // four hold it).
        for (c, &t) in bs.crossed.iter_mut().zip(&bs.touched) {
            *c = t == 4;
        }
        for e in &ev[0] {
            bs.crossed[e.idx as usize] = true;
        }
        if bs.crossed.iter().any(|x| !x) {
            Crossing::Unmet
        } else {
            Crossing::Same
        }
    }
}

/// Where the four rays of a region end on the one opaque surface they all see, for the
/// CSG-aware test ([`front_same`]).
#[derive(Clone, Copy, Debug)]
pub(super) struct Front {
    /// The rays' `t` at the surface.
    pub(super) hits: [f64; 4],
    /// The surface can hide what lies behind it (occlusion applies: a flat face, or the
    /// outside of a convex leaf). Then the crossings in front decide alone: a candidate crossed
    /// only behind the surface, and not hidden, is a small object that may poke through it.
    /// Otherwise (a cut wall, a curved face of a non-convex leaf) they can only prove the
    /// region uniform, and the whole crossings are compared when they do not.
    pub(super) strict: bool,
}

impl Front {
    /// How far along ray `k` a crossing still counts as in front: its hit, with a rounding
    /// margin (the surface's own crossing included).
    pub(super) fn limit(&self, k: usize) -> f64 {
        self.hits[k] + 1e-7 * (1.0 + self.hits[k].abs())
    }

    /// The verdict from the crossings in front: whether the four rays cross them alike
    /// (`same`) and whether every candidate is crossed there (`all`). Same when both hold; on
    /// a strict surface they decide alone (a candidate crossed only behind it is unmet);
    /// otherwise `None`: the whole crossings are compared.
    pub(super) fn verdict(&self, same: bool, all: bool) -> Option<Crossing> {
        match (same, all) {
            (true, true) => Some(Crossing::Same),
            (true, false) if self.strict => Some(Crossing::Unmet),
            (false, _) if self.strict => Some(Crossing::Differ),
            _ => None,
        }
    }
}

/// The CSG-aware uniform test (issue 19): when the four rays end on the same opaque surface
/// (`front`), only what lies in front of it can change the picture, and
/// which leaves hold the surface's point is told by the crossings before it. Whether the four
/// rays' crossings up to and including their hits (of the candidates `keep` holds, compared
/// as in [`BeamTracer::compare`], `far_side` loose) are the same; `met` then gets the
/// candidates crossed there (by all four alike). A candidate crossed only behind the surface
/// may still poke through it between the rays (a ball pressed against a wall from behind):
/// the caller treats it as a small object, unless occlusion shows it hidden.
pub(super) fn front_same(
    seqs: [&[Event]; 4],
    front: Front,
    keep: impl Fn(u32) -> bool,
    far_side: Option<(u32, bool)>,
    met: &mut impl FnMut(u32),
) -> bool {
    let front = |k: usize| {
        let limit = front.limit(k);
        seqs[k]
            .iter()
            .take_while(move |e| e.t <= limit)
            .filter(|e| keep(e.idx))
    };
    let loose = |e: &Event| far_side.is_some_and(|(p, exit)| e.idx == p && e.exit == exit);
    for k in 1..4 {
        let (mut a, mut b) = (front(0), front(k));
        loop {
            match (a.next(), b.next()) {
                (None, None) => break,
                (Some(x), Some(y))
                    if x.idx == y.idx && x.exit == y.exit && (x.face == y.face || loose(x)) => {}
                _ => return false,
            }
        }
    }
    for e in front(0) {
        met(e.idx);
    }
    true
}

/// Sorts crossings by `t`, crossings closer than a relative `1e-9` in a fixed order (two
/// leaves sharing a face are crossed there in one order on every ray).
pub(super) fn canonical_order(ev: &mut [Event]) {
    ev.sort_by(|a, b| a.t.total_cmp(&b.t));
    let mut i = 0;
    while i < ev.len() {
        let mut j = i + 1;
        while j < ev.len() && ev[j].t - ev[j - 1].t <= 1e-9 * (1.0 + ev[j].t.abs()) {
            j += 1;
        }
        if j - i > 1 {
            ev[i..j].sort_by_key(|e| (e.idx, e.face, e.exit));
        }
        i = j;
    }
}
