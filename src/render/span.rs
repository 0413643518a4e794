//! The set of a line that lies inside a solid, as sorted disjoint intervals, and the booleans
//! on such sets.
//!
//! A [`Span`] is a closed interval `[enter.t, exit.t]` of the ray parameter with the surfaces
//! that bound it. Lists ([`Spans`]) are sorted by `t` and disjoint. A span of positive length
//! is solid; a span of length zero is a bare surface (an open mesh) and has no volume:
//!
//! - union merges overlapping and touching spans (`exit.t == enter.t`);
//! - intersection keeps the overlap of two spans when it has positive length, or when one of
//!   them is a surface lying on the other (a surface inside a solid is still drawn); two solids
//!   that only touch share nothing;
//! - difference keeps the parts of the first list outside every later one, and the surfaces
//!   contributed by a subtracted solid get their normal flipped (they bound the result from the
//!   other side) but keep their primitive and face. Surfaces (zero-length spans) subtract
//!   nothing.
//!
//! Two-list operations are linear merges; the n-ary union of many lists sorts once
//! ([`union_in_place`], which the tracer also uses on its span stack).

use smallvec::SmallVec;

use super::ray::Hit;

/// One interval of the ray inside a solid.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Span {
    /// Where the ray enters (smaller `t`).
    pub enter: Hit,
    /// Where it leaves (`exit.t >= enter.t`).
    pub exit: Hit,
}

impl Span {
    /// `exit.t - enter.t`.
    pub fn len(&self) -> f64 {
        self.exit.t - self.enter.t
    }

    /// A bare surface: zero length.
    pub fn is_surface(&self) -> bool {
        self.exit.t <= self.enter.t
    }
}

/// A sorted list of disjoint spans.
pub type Spans = SmallVec<[Span; 2]>;

/// The union of two span lists (linear merge; touching spans merge).
#[cfg_attr(not(feature = "internals"), allow(dead_code))] // used by the tests only
pub fn union2(a: &[Span], b: &[Span]) -> Spans {
    let mut out = Spans::new();
    let (mut i, mut j) = (0, 0);
    while i < a.len() || j < b.len() {
        let next = if j >= b.len() || (i < a.len() && a[i].enter.t <= b[j].enter.t) {
            i += 1;
            a[i - 1]
        } else {
            j += 1;
            b[j - 1]
        };
        push_merged(&mut out, next);
    }
    out
}

#[cfg_attr(not(feature = "internals"), allow(dead_code))] // used by the tests only
fn push_merged(out: &mut Spans, s: Span) {
    if let Some(last) = out.last_mut()
        && s.enter.t <= last.exit.t
    {
        if s.exit.t > last.exit.t {
            last.exit = s.exit;
        }
        return;
    }
    out.push(s);
}

/// The union of any number of span lists.
#[cfg_attr(not(feature = "internals"), allow(dead_code))] // used by the tests only
pub fn union(lists: &[Spans]) -> Spans {
    match lists.len() {
        0 => Spans::new(),
        1 => lists[0].clone(),
        2 => union2(&lists[0], &lists[1]),
        _ => {
            let mut all: Vec<Span> = lists.iter().flat_map(|l| l.iter().copied()).collect();
            union_in_place(&mut all, 0);
            all.into_iter().collect()
        }
    }
}

/// The union of the spans in `buf[start..]` (several sorted lists one after another, in any
/// order), in place: `buf[start..]` becomes their sorted, merged union.
pub fn union_in_place(buf: &mut Vec<Span>, start: usize) {
    let tail = &mut buf[start..];
    if tail.len() <= 16 {
        // Insertion sort: few spans, often nearly sorted.
        for i in 1..tail.len() {
            let mut j = i;
            while j > 0 && tail[j - 1].enter.t > tail[j].enter.t {
                tail.swap(j - 1, j);
                j -= 1;
            }
        }
    } else {
        tail.sort_unstable_by(|x, y| x.enter.t.total_cmp(&y.enter.t));
    }
    let mut w = start;
    for r in start..buf.len() {
        let s = buf[r];
        if w > start && s.enter.t <= buf[w - 1].exit.t {
            if s.exit.t > buf[w - 1].exit.t {
                buf[w - 1].exit = s.exit;
            }
        } else {
            buf[w] = s;
            w += 1;
        }
    }
    buf.truncate(w);
}

/// The intersection of two span lists (linear merge).
pub fn intersection2(a: &[Span], b: &[Span]) -> Spans {
    let mut out = Spans::new();
    intersection_with(a, b, |s| out.push(s));
    out
}

/// [`intersection2`] into `out` (appended), for callers that keep their own buffer.
pub fn intersection_into(a: &[Span], b: &[Span], out: &mut Vec<Span>) {
    intersection_with(a, b, |s| out.push(s));
}

fn intersection_with(a: &[Span], b: &[Span], mut push: impl FnMut(Span)) {
    let (mut i, mut j) = (0, 0);
    while i < a.len() && j < b.len() {
        let (x, y) = (&a[i], &b[j]);
        let enter = if x.enter.t >= y.enter.t {
            x.enter
        } else {
            y.enter
        };
        let exit = if x.exit.t <= y.exit.t { x.exit } else { y.exit };
        if enter.t < exit.t || (enter.t == exit.t && (x.is_surface() || y.is_surface())) {
            push(Span { enter, exit });
        }
        if x.exit.t <= y.exit.t {
            i += 1;
        } else {
            j += 1;
        }
    }
}

/// The intersection of any number of span lists (empty for none).
#[cfg_attr(not(feature = "internals"), allow(dead_code))] // used by the tests only
pub fn intersection(lists: &[Spans]) -> Spans {
    fold(lists, intersection2)
}

/// `op` applied from the left: the first list, then with each of the others, stopping once
/// nothing is left (empty for no lists).
#[cfg_attr(not(feature = "internals"), allow(dead_code))] // used by the tests only
fn fold(lists: &[Spans], op: fn(&[Span], &[Span]) -> Spans) -> Spans {
    let Some((first, rest)) = lists.split_first() else {
        return Spans::new();
    };
    let mut acc = first.clone();
    for l in rest {
        if acc.is_empty() {
            break;
        }
        acc = op(&acc, l);
    }
    acc
}

/// `a` minus `b` (linear merge); `b`'s surfaces are flipped where they bound the result.
pub fn difference2(a: &[Span], b: &[Span]) -> Spans {
    let mut out = Spans::new();
    difference_with(a, b, |s| out.push(s));
    out
}

/// [`difference2`] into `out` (appended), for callers that keep their own buffer.
pub fn difference_into(a: &[Span], b: &[Span], out: &mut Vec<Span>) {
    difference_with(a, b, |s| out.push(s));
}

/// How close (relative to the ray parameter) a subtracted solid's entry or exit must be to the
/// solid's own to count as flush with it: far above the rounding of two transforms of the same
/// plane (about 1e-15 relative), far below any wall a model means (1e-9 of the distance).
const FLUSH: f64 = 1e-9;

fn flush(t: f64) -> f64 {
    FLUSH * t.abs()
}

fn difference_with(a: &[Span], b: &[Span], mut push: impl FnMut(Span)) {
    let mut j = 0;
    for s in a {
        if s.is_surface() {
            // A bare surface survives unless it lies inside a subtracted solid.
            while j < b.len() && b[j].exit.t < s.enter.t {
                j += 1;
            }
            let inside = b[j..]
                .iter()
                .take_while(|x| x.enter.t <= s.enter.t)
                .any(|x| !x.is_surface() && x.enter.t < s.enter.t && s.enter.t < x.exit.t);
            if !inside {
                push(*s);
            }
            continue;
        }
        let mut cur = *s;
        let mut alive = true;
        // Whether `cur` still starts at a face of the solid's own (not a cut wall, here or in
        // an earlier difference: a wall between two cuts is the model's, however thin).
        let mut own = !cur.enter.cut;
        // The same at the span's exit, which no cut moves.
        let tol_exit = if cur.exit.cut { 0.0 } else { flush(cur.exit.t) };
        // Skip subtrahends that end before this span starts; they may still matter to the next.
        while j < b.len() && b[j].exit.t <= cur.enter.t {
            j += 1;
        }
        let mut k = j;
        while k < b.len() && b[k].enter.t < cur.exit.t {
            let x = &b[k];
            k += 1;
            if x.is_surface() {
                continue;
            }
            // A cut flush with the solid's own face (the usual idiom: a hole whose top is the
            // plate's top) removes the face: within `FLUSH` of each other the subtracted
            // solid wins, instead of leaving a sliver that shows on some rays and not others.
            // Between two cuts the comparison is exact (OpenSCAD's issue 1165 test leaves a
            // wall 8.8e-11 thick between two subtracted cubes, and 2021.01 draws it).
            let tol = if own { flush(cur.enter.t) } else { 0.0 };
            if x.enter.t > cur.enter.t + tol {
                push(Span {
                    enter: cur.enter,
                    exit: x.enter.flipped(),
                });
            }
            if x.exit.t < cur.exit.t - tol_exit {
                cur.enter = x.exit.flipped();
                own = false;
            } else {
                alive = false;
                break;
            }
        }
        if alive && cur.enter.t < cur.exit.t {
            push(cur);
        }
    }
}

/// The first list minus all the others (empty for none).
#[cfg_attr(not(feature = "internals"), allow(dead_code))] // used by the tests only
pub fn difference(lists: &[Spans]) -> Spans {
    fold(lists, difference2)
}
