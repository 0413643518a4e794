//! Tracing a ray through the prepared tree: the first hit ([`Prepared::trace`], or under a
//! tile's node mask, [`Prepared::trace_masked`]) and full span lists ([`Prepared::spans`]).
//! A union asks its children (near first, through its BVH) for their first entry and stops at
//! the nearest, as long as the ray starts outside every child; differences and intersections
//! combine full span lists, narrowing the interval to what their first operand covers. Every
//! node is skipped when the ray misses its box within the interval.

use super::{Kind, NodeId, NodeMask, Prepared, deep};
use crate::render::bvh::RayInv;
use crate::render::ray::{Hit, Ray};
use crate::render::span::{self, Spans};

/// One ray being traced, with its slab-test form.
struct Query<'r> {
    ray: &'r Ray,
    ri: RayInv,
}

/// What a node says about the start of an interval.
enum Probe {
    /// No surface in the interval, and the start is outside.
    Miss,
    /// The start is outside; the first surface is this entry.
    Enter(Hit),
    /// The start is inside (or on the boundary of) the solid: the caller needs spans.
    Inside,
}

impl Prepared {
    /// The first surface of the model in `[t_min, t_max]`.
    pub fn trace(&self, ray: &Ray, t_min: f64, t_max: f64) -> Option<Hit> {
        self.trace_node(self.root?, ray, t_min, t_max)
    }

    /// [`Prepared::trace`] for a ray inside the frustum `mask` was culled for: nodes the
    /// mask leaves out are not visited.
    pub fn trace_masked(&self, ray: &Ray, t_min: f64, t_max: f64, mask: &NodeMask) -> Option<Hit> {
        let root = self.root?;
        if mask.active.len() != self.nodes.len() || !mask.active(root.0) {
            return if mask.active.len() == self.nodes.len() {
                None
            } else {
                self.trace(ray, t_min, t_max)
            };
        }
        let target = NodeId(mask.target(root.0));
        self.trace_in(target, ray, t_min, t_max, Some(mask))
    }

    /// The first surface of the solid of `node` in `[t_min, t_max]`: an entry, or the exit if
    /// the ray starts inside.
    pub fn trace_node(&self, node: NodeId, ray: &Ray, t_min: f64, t_max: f64) -> Option<Hit> {
        self.trace_in(node, ray, t_min, t_max, None)
    }

    fn trace_in(
        &self,
        node: NodeId,
        ray: &Ray,
        t_min: f64,
        t_max: f64,
        mask: Option<&NodeMask>,
    ) -> Option<Hit> {
        if !ray.is_valid() || !(t_min <= t_max) || (node.0 as usize) >= self.nodes.len() {
            return None;
        }
        let q = Query {
            ray,
            ri: RayInv::new(ray.origin, ray.dir),
        };
        let h = match self.probe(node.0, &q, t_min, t_max, 0, mask) {
            Probe::Miss => return None,
            Probe::Enter(h) => h,
            Probe::Inside => {
                let s = self.node_spans(node.0, &q, t_min, t_max, 0, mask);
                let sp = s.iter().find(|s| s.exit.t >= t_min)?;
                let h = if sp.enter.t >= t_min {
                    sp.enter
                } else {
                    sp.exit
                };
                if h.t > t_max {
                    return None;
                }
                h
            }
        };
        Some(self.finish(h))
    }

    /// The model's spans along the whole line, world normals.
    pub fn spans(&self, ray: &Ray) -> Spans {
        match self.root {
            Some(r) => self.spans_in(r, ray, f64::NEG_INFINITY, f64::INFINITY),
            None => Spans::new(),
        }
    }

    /// The spans of `node` that overlap `[t_min, t_max]` (whole, not clipped), world normals.
    pub fn spans_in(&self, node: NodeId, ray: &Ray, t_min: f64, t_max: f64) -> Spans {
        if !ray.is_valid() || !(t_min <= t_max) || (node.0 as usize) >= self.nodes.len() {
            return Spans::new();
        }
        let q = Query {
            ray,
            ri: RayInv::new(ray.origin, ray.dir),
        };
        let mut s = self.node_spans(node.0, &q, t_min, t_max, 0, None);
        for sp in s.iter_mut() {
            sp.enter = self.finish(sp.enter);
            sp.exit = self.finish(sp.exit);
        }
        s
    }

    fn finish(&self, mut h: Hit) -> Hit {
        if let Some(s) = self.shapes.get(h.prim as usize) {
            h.normal = s.world_normal(h.normal);
        }
        h
    }

    fn probe(
        &self,
        ni: u32,
        q: &Query<'_>,
        t_min: f64,
        t_max: f64,
        depth: u32,
        mask: Option<&NodeMask>,
    ) -> Probe {
        deep(depth, || self.probe_inner(ni, q, t_min, t_max, depth, mask))
    }

    fn probe_inner(
        &self,
        ni: u32,
        q: &Query<'_>,
        t_min: f64,
        t_max: f64,
        depth: u32,
        mask: Option<&NodeMask>,
    ) -> Probe {
        let (ray, ri) = (q.ray, &q.ri);
        if mask.is_some_and(|m| !m.active(ni)) {
            return Probe::Miss;
        }
        let n = &self.nodes[ni as usize];
        if ri.slab(&n.bounds, t_min, t_max).is_none() {
            return Probe::Miss;
        }
        let mask = mask.and_then(|m| m.below(ni));
        match &n.kind {
            Kind::Leaf(p) => {
                let mut s = Spans::new();
                self.shapes[*p as usize].local_spans_valid(ray, &mut s);
                first(&s, t_min, t_max)
            }
            Kind::Union(bvh) => {
                let kids = mask.map_or_else(|| self.kids(n), |m| m.live_kids(ni));
                let mut best: Option<Hit> = None;
                let mut inside = false;
                let mut visit = |k: u32, lim: f64| -> f64 {
                    if inside {
                        return f64::NEG_INFINITY;
                    }
                    match self.probe(k, q, t_min, lim, depth + 1, mask) {
                        Probe::Enter(h) if best.is_none_or(|b| h.t < b.t) => {
                            best = Some(h);
                            h.t
                        }
                        Probe::Inside => {
                            inside = true;
                            f64::NEG_INFINITY
                        }
                        _ => lim,
                    }
                };
                match bvh {
                    // Under a tile mask the few children that matter are cheaper to scan than
                    // the BVH is to walk.
                    Some(b) if mask.is_none() => {
                        b.traverse(ri, t_min, t_max, |i, lim| visit(kids[i as usize], lim))
                    }
                    _ => {
                        let mut lim = t_max;
                        for &k in kids {
                            let k = match mask {
                                Some(m) if !m.active(k) => continue,
                                Some(m) => m.target(k),
                                None => k,
                            };
                            lim = visit(k, lim);
                            if lim == f64::NEG_INFINITY {
                                break;
                            }
                        }
                    }
                }
                if inside {
                    Probe::Inside
                } else {
                    best.map_or(Probe::Miss, Probe::Enter)
                }
            }
            Kind::Difference | Kind::Intersection => {
                // Read the first span straight from the stack (no copy of the list).
                self.with_spans(ni, q, t_min, t_max, depth, mask, |s| first(s, t_min, t_max))
            }
        }
    }

    /// The spans of `ni` (whose box and mask it checks itself), world normals not applied.
    fn node_spans(
        &self,
        ni: u32,
        q: &Query<'_>,
        t_min: f64,
        t_max: f64,
        depth: u32,
        mask: Option<&NodeMask>,
    ) -> Spans {
        if mask.is_some_and(|m| !m.active(ni))
            || q.ri
                .slab(&self.nodes[ni as usize].bounds, t_min, t_max)
                .is_none()
        {
            return Spans::new();
        }
        let mask = mask.and_then(|m| m.below(ni));
        self.with_spans(ni, q, t_min, t_max, depth, mask, |s| {
            s.iter().copied().collect()
        })
    }

    /// Runs `f` on the spans of `ni` (box and own mask checked by the caller; `mask` applies to
    /// its children), built on this thread's span stack.
    #[allow(clippy::too_many_arguments)]
    fn with_spans<R>(
        &self,
        ni: u32,
        q: &Query<'_>,
        t_min: f64,
        t_max: f64,
        depth: u32,
        mask: Option<&NodeMask>,
        f: impl FnOnce(&[span::Span]) -> R,
    ) -> R {
        SPAN_ARENA.with(|cell| {
            let mut arena = cell.take();
            arena.clear();
            self.spans_into(ni, q, t_min, t_max, depth, &mut arena, mask);
            let r = f(&arena);
            cell.set(arena);
            r
        })
    }

    /// Appends the spans of node `ni` that overlap `[t_min, t_max]` (sorted, disjoint) to
    /// `buf`, which is used as a stack: each node's result replaces what its children appended.
    /// A leaf is handled here, inline in its parent's loop (most visits are leaves).
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn spans_into(
        &self,
        ni: u32,
        q: &Query<'_>,
        t_min: f64,
        t_max: f64,
        depth: u32,
        buf: &mut Vec<span::Span>,
        mask: Option<&NodeMask>,
    ) {
        if let Kind::Leaf(p) = self.nodes[ni as usize].kind {
            return self.leaf_into(p, q.ray, t_min, t_max, buf);
        }
        deep(depth, || {
            self.spans_into_inner(ni, q, t_min, t_max, depth, buf, mask)
        })
    }

    /// Appends leaf `p`'s spans that overlap `[t_min, t_max]` to `buf`.
    #[inline(always)]
    fn leaf_into(&self, p: u32, ray: &Ray, t_min: f64, t_max: f64, buf: &mut Vec<span::Span>) {
        let start = buf.len();
        self.shapes[p as usize].local_spans_valid(ray, buf);
        // Keep only what overlaps the interval (in place; most leaves give one span).
        let overlaps = |s: &span::Span| s.exit.t >= t_min && s.enter.t <= t_max;
        match &buf[start..] {
            [] => {}
            [one] => {
                if !overlaps(one) {
                    buf.truncate(start);
                }
            }
            _ => {
                let mut w = start;
                for r in start..buf.len() {
                    let s = buf[r];
                    if overlaps(&s) {
                        buf[w] = s;
                        w += 1;
                    }
                }
                buf.truncate(w);
            }
        }
    }

    #[allow(clippy::too_many_arguments)]
    fn spans_into_inner(
        &self,
        ni: u32,
        q: &Query<'_>,
        t_min: f64,
        t_max: f64,
        depth: u32,
        buf: &mut Vec<span::Span>,
        mask: Option<&NodeMask>,
    ) {
        let (ray, ri) = (q.ray, &q.ri);
        // The caller has checked that the ray meets this node's box (once is enough).
        let n = &self.nodes[ni as usize];
        let start = buf.len();
        // A child is visited if the mask (for `ni`'s children) keeps it; its own children get
        // the mask below it.
        let keep = |k: u32| mask.is_none_or(|m| m.active(k));
        let to = |k: u32| mask.map_or(k, |m| m.target(k));
        let sub = |k: u32| mask.and_then(|m| m.below(k));
        // Under a mask, only the children it keeps (in order: a difference's first operand
        // stays first, as the difference is active only when it is).
        let kids = mask.map_or_else(|| self.kids(n), |m| m.live_kids(ni));
        match &n.kind {
            Kind::Leaf(p) => self.leaf_into(*p, ray, t_min, t_max, buf),
            Kind::Union(bvh) => {
                let mut lists = 0;
                let mut collect = |k: u32, buf: &mut Vec<span::Span>| {
                    if !keep(k) {
                        return;
                    }
                    let k = to(k);
                    let before = buf.len();
                    self.spans_into(k, q, t_min, t_max, depth + 1, buf, sub(k));
                    if buf.len() > before {
                        lists += 1;
                    }
                };
                match bvh {
                    Some(b) if mask.is_none() => b.traverse(ri, t_min, t_max, |i, lim| {
                        let k = kids[i as usize];
                        if ri
                            .slab(&self.nodes[k as usize].bounds, t_min, t_max)
                            .is_some()
                        {
                            collect(k, buf);
                        }
                        lim
                    }),
                    _ => {
                        for &k in kids {
                            if !keep(k) {
                                continue;
                            }
                            // Cull here: a call per missed child costs more than the test.
                            let b = &self.nodes[k as usize].bounds;
                            if ri.slab(b, t_min, t_max).is_some() {
                                collect(k, buf);
                            }
                        }
                    }
                }
                if lists > 1 {
                    span::union_in_place(buf, start);
                }
            }
            Kind::Intersection | Kind::Difference => {
                let diff = matches!(n.kind, Kind::Difference);
                let k0 = to(kids[0]);
                if keep(kids[0])
                    && ri
                        .slab(&self.nodes[k0 as usize].bounds, t_min, t_max)
                        .is_some()
                {
                    self.spans_into(k0, q, t_min, t_max, depth + 1, buf, sub(k0));
                }
                for &k in &kids[1..] {
                    if buf.len() == start {
                        break;
                    }
                    let lo = buf[start].enter.t.max(t_min);
                    let hi = buf[buf.len() - 1].exit.t.min(t_max);
                    let mid = buf.len();
                    if keep(k) {
                        let k = to(k);
                        if ri.slab(&self.nodes[k as usize].bounds, lo, hi).is_some() {
                            self.spans_into(k, q, lo, hi, depth + 1, buf, sub(k));
                        }
                    }
                    if buf.len() == mid {
                        if !diff {
                            buf.truncate(start);
                        }
                        continue;
                    }
                    // The result goes to a per-thread buffer (not a fresh list: a ray through
                    // a Menger sponge has dozens of spans) and back over the operands.
                    let mut r = SPAN_SCRATCH.take();
                    r.clear();
                    if diff {
                        span::difference_into(&buf[start..mid], &buf[mid..], &mut r);
                    } else {
                        span::intersection_into(&buf[start..mid], &buf[mid..], &mut r);
                    }
                    buf.truncate(start);
                    buf.extend_from_slice(&r);
                    SPAN_SCRATCH.set(r);
                }
            }
        }
    }
}

thread_local! {
    /// Per-thread span stack for [`Prepared::spans_into`].
    static SPAN_ARENA: std::cell::Cell<Vec<span::Span>> = const { std::cell::Cell::new(Vec::new()) };
    /// Per-thread buffer for one difference or intersection in [`Prepared::spans_into`].
    static SPAN_SCRATCH: std::cell::Cell<Vec<span::Span>> = const { std::cell::Cell::new(Vec::new()) };
}

/// What a span list says about the start of `[t_min, t_max]`.
fn first(s: &[span::Span], t_min: f64, t_max: f64) -> Probe {
    match s.iter().find(|s| s.exit.t >= t_min) {
        None => Probe::Miss,
        Some(sp) if sp.enter.t >= t_min => {
            if sp.enter.t <= t_max {
                Probe::Enter(sp.enter)
            } else {
                Probe::Miss
            }
        }
        Some(_) => Probe::Inside,
    }
}
