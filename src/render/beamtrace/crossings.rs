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
