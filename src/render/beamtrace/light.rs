//! §2.2, light beams: a patch whose four corners see the same surface is uniform only if
//! its light beam (parallel rays from the patch towards the key light, Figs. 4–5) is too:
//! fully lit or fully shadowed by what crosses all four shadow rays alike. The light list
//! (what can shadow the patch) is filtered from the parent's, from a flat face's over a larger
//! region, or from the tile's; it is pushed on the candidate stack like a region's list.

use glam::DVec3;

use crate::render::beam::{Beam, BeamKind};
use crate::render::ray::Ray;
use crate::render::settings::Look;

use super::crossings::Crossing;
use super::region::{BeamTracer, Corner, Key, TileCtx};
use super::scratch::BeamScratch;

impl BeamTracer<'_, '_> {
    /// The light list of a whole tile (see `tree::tile`), as the inherited list of every face
    /// (`Key::ANY`); none when shadows are off or the list would be long (then the model's
    /// tree, with its BVHs, is the faster start).
    pub(super) fn tile_light_list(
        &self,
        s: &mut BeamScratch,
        list: (usize, usize),
    ) -> smallvec::SmallVec<[(Key, (usize, usize)); 8]> {
        let tr = self.tr;
        let mut out = smallvec::SmallVec::new();
        if !(tr.settings.shadows && tr.settings.look == Look::Shaded) || list.0 == list.1 {
            return out;
        }
        let mut b = crate::csg::Aabb::EMPTY;
        for k in list.0..list.1 {
            if let Some(l) = tr.scene.leaf(s.lists[k]) {
                b = b.union(l.bounds);
            }
        }
        if b.is_empty() || !(b.min.is_finite() && b.max.is_finite()) {
            return out;
        }
        let l = tr.light;
        let (u, v) = l.any_orthonormal_pair();
        let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
        for i in 0..8 {
            let p = DVec3::new(
                if i & 1 == 0 { b.min.x } else { b.max.x },
                if i & 2 == 0 { b.min.y } else { b.max.y },
                if i & 4 == 0 { b.min.z } else { b.max.z },
            );
            for (j, a) in [u, v, l].iter().enumerate() {
                lo[j] = lo[j].min(a.dot(p));
                hi[j] = hi[j].max(a.dot(p));
            }
        }
        let pad = 1e-7 * tr.size;
        let base = lo[2] - pad;
        let at = |a: f64, c: f64| u * a + v * c + l * base;
        let (a0, a1, b0, b1) = (lo[0] - pad, hi[0] + pad, lo[1] - pad, hi[1] + pad);
        let lb = Beam::from_parallel_forward([at(a0, b0), at(a1, b0), at(a1, b1), at(a0, b1)], l);
        let start = s.lists.len();
        if let Some(root) = tr.scene.root() {
            tr.scene.leaves_in(root, &lb, &mut s.lists);
        }
        if s.lists.len() - start > 256 {
            s.lists.truncate(start);
            return out;
        }
        out.push((Key::ANY, (start, s.lists.len())));
        out
    }

    /// For each flat face a corner of this region sees (lit side, simple), the light list of
    /// the face's plane within the region's beam: a patch on that face in any sub-region lies
    /// in it. Appended to `out` (later entries win).
    pub(super) fn face_light_lists(
        &self,
        ctx: &mut TileCtx,
        s: &mut BeamScratch,
        c: &[Corner; 4],
        out: &mut smallvec::SmallVec<[(Key, (usize, usize)); 8]>,
    ) {
        let tr = self.tr;
        if !(tr.settings.shadows && tr.settings.look == Look::Shaded) {
            return;
        }
        let mut done: smallvec::SmallVec<[Key; 4]> = smallvec::SmallVec::new();
        for x in c {
            let Some(k) = x.key else { continue };
            if !x.simple
                || !x.facing
                || done.contains(&k)
                || !tr.scene.face_is_planar(k.prim, k.face)
            {
                continue;
            }
            done.push(k);
            let (n, d) = (x.normal, x.normal.dot(x.point));
            let mut pts = [DVec3::ZERO; 4];
            let mut ok = true;
            for (i, y) in c.iter().enumerate() {
                let den = n.dot(y.ray.dir);
                let t = (d - n.dot(y.ray.origin)) / den;
                if !(den.abs() > 1e-300 && t > tr.t_near && t.is_finite()) {
                    ok = false;
                    break;
                }
                pts[i] = y.ray.at(t);
            }
            if !ok {
                continue;
            }
            let base = inherited_light(out, k).map(|(_, r)| r);
            let lb = self.light_beam(&pts, k, false);
            let ll = self.light_list(ctx, s, &lb, k, base);
            out.push((k, ll));
        }
    }

    /// The light beam of a patch whose four corners see the same surface (§2.2, Figs. 4–5):
    /// `Ok(lit)` when it is uniform, else the light list for the children.
    pub(super) fn light_test(
        &self,
        ctx: &mut TileCtx,
        s: &mut BeamScratch,
        c: &[Corner; 4],
        key: Key,
        parent: Option<(usize, usize)>,
    ) -> Result<bool, (usize, usize)> {
        let mut lb = None;
        let ll = match parent {
            // Nothing could shadow the larger patch this one lies in.
            Some(pl) if pl.0 == pl.1 => pl,
            _ => {
                let (b, rise) = self.light_beam_rise(&c.map(|x| x.point), key, self.dome(c, key));
                let ll = self.light_list(ctx, s, &b, key, parent);
                lb = Some((b, rise));
                ll
            }
        };
        // The terminator (where the light grazes the surface) is the edge of its own shadow:
        // the shading has a kink there that the corners' mean does not follow.
        if c.iter().any(|x| x.facing != c[0].facing) {
            return Err(ll);
        }
        let mut facing = c.iter().filter(|x| x.facing);
        let lit = facing.next().is_some_and(|x| x.lit);
        if facing.any(|x| x.lit != lit) {
            return Err(ll);
        }
        if ll.0 == ll.1 {
            // Nothing can shadow the patch.
            return if lit { Ok(true) } else { Err(ll) };
        }
        let rays = c.map(|x| Ray::new(self.tr.shadow_origin(x.point, x.normal), self.tr.light));
        if let Crossing::Same = self.compare(
            &mut s.cross,
            &rays,
            &s.lists[ll.0..ll.1],
            self.origin_eps(),
            f64::INFINITY,
            true,
            None,
            None,
        ) {
            return Ok(lit);
        }
        // Full shadow: a convex leaf wholly in the model that the light beam's four edge rays
        // all cross above the patch. By convexity every ray of the beam crosses it there, so
        // the whole patch is shadowed, whatever else lies beyond.
        if let Some((b, rise)) = &lb
            && let BeamKind::HalfPrism { corners, dir } = b.kind
            && c.iter().all(|x| !x.facing || !x.lit)
        {
            let scene = self.tr.scene;
            let covered = s.lists[ll.0..ll.1].iter().any(|&p| {
                scene.leaf_is_solid(p)
                    && scene.leaf_is_convex(p)
                    && scene.leaf_shape(p).is_some_and(|sh| {
                        corners.iter().all(|&o| {
                            sh.local_spans(&Ray::new(o, dir))
                                .iter()
                                .any(|sp| sp.enter.t >= *rise && sp.exit.t > sp.enter.t)
                        })
                    })
            });
            if covered {
                return Ok(false);
            }
        }
        Err(ll)
    }

    /// The leaves that can shadow a patch on `key`'s surface from the light beam `lb`: those
    /// of `base` (a larger patch's list) or of the whole model that meet it, without the
    /// receiver when it is convex and what is subtracted only from it. Pushed as a new list.
    pub(super) fn light_list(
        &self,
        ctx: &mut TileCtx,
        s: &mut BeamScratch,
        lb: &Beam,
        key: Key,
        base: Option<(usize, usize)>,
    ) -> (usize, usize) {
        ctx.stats.beam.light_beams += 1;
        let start = s.lists.len();
        match base {
            Some(pl) => {
                let scene = self.tr.scene;
                self.size_hints(&mut s.leaves);
                for k in pl.0..pl.1 {
                    let p = s.lists[k];
                    let bs = &mut *s;
                    if !scene.leaf_misses_hinted(p, lb, &mut bs.leaves.axis_hints[p as usize]) {
                        bs.lists.push(p);
                    }
                }
            }
            None => {
                if let Some(root) = self.tr.scene.root() {
                    self.tr.scene.leaves_in(root, lb, &mut s.lists);
                }
            }
        }
        // A convex leaf does not shadow its own outside (a shadow ray leaving it never meets
        // it again); the inside of a subtracted one (a cut wall) it can bound.
        let receiver = (self.tr.scene.leaf_is_convex(key.prim) && !key.cut).then_some(key.prim);
        if let Some(r) = receiver {
            let mut w = start;
            for k in start..s.lists.len() {
                if s.lists[k] != r {
                    s.lists[w] = s.lists[k];
                    w += 1;
                }
            }
            s.lists.truncate(w);
        }
        // What is subtracted only from the receiver (or from nothing here) casts no shadow.
        self.tr
            .scene
            .prune_subtracted(&mut s.lists, start, receiver);
        let ll = (start, s.lists.len());
        ctx.stats.beam.light_candidates += (ll.1 - ll.0) as u64;
        ll
    }

    /// The light beam of the patch the four corners see: parallel rays towards the key light
    /// through a rectangle (across the light) holding the corners' hit points, closed by a base
    /// plane across the light just below the patch. Flat faces get a tight beam; curved ones
    /// a quarter of the patch's size more all round and half its size below, for the patch's
    /// bulge between its corners.
    pub(super) fn light_beam(&self, c: &[DVec3; 4], key: Key, dome: bool) -> Beam {
        self.light_beam_rise(c, key, dome).0
    }

    /// [`BeamTracer::light_beam`], and how far above its base (along the light) the patch
    /// certainly ends.
    fn light_beam_rise(&self, c: &[DVec3; 4], key: Key, dome: bool) -> (Beam, f64) {
        let l = self.tr.light;
        let (u, v) = l.any_orthonormal_pair();
        let mut lo = [f64::INFINITY; 3];
        let mut hi = [f64::NEG_INFINITY; 3];
        for x in c {
            for (i, a) in [u, v, l].iter().enumerate() {
                let t = a.dot(*x);
                lo[i] = lo[i].min(t);
                hi[i] = hi[i].max(t);
            }
        }
        let ext = (hi[0] - lo[0]).max(hi[1] - lo[1]).max(hi[2] - lo[2]);
        let planar = self.tr.scene.face_is_planar(key.prim, key.face);
        let tiny = 1e-7 * self.tr.size;
        let (grow, below) = if planar {
            (0.02 * ext + tiny, tiny)
        } else if dome {
            // The lit side of a convex leaf bulges towards the light between its corners: its
            // lowest point (along the light) is a corner's.
            (0.25 * ext + tiny, tiny)
        } else {
            (0.25 * ext + tiny, 0.5 * ext + tiny)
        };
        let base = lo[2] - below;
        let at = |a: f64, b: f64| u * a + v * b + l * base;
        let (a0, a1, b0, b1) = (lo[0] - grow, hi[0] + grow, lo[1] - grow, hi[1] + grow);
        // A dome's middle may rise above its corners: by at most its grown size.
        let rise = hi[2] - base + if planar { tiny } else { grow };
        (
            Beam::from_parallel_forward([at(a0, b0), at(a1, b0), at(a1, b1), at(a0, b1)], l),
            rise,
        )
    }

    /// The four corners see the outside of a convex leaf, all from the light's side.
    pub(super) fn dome(&self, c: &[Corner; 4], key: Key) -> bool {
        !key.cut && self.tr.scene.leaf_is_convex(key.prim) && c.iter().all(|x| x.facing)
    }

    /// Shadow-ray crossings this close to the origin are the receiving surface's own.
    pub(super) fn origin_eps(&self) -> f64 {
        1e-6 * self.tr.size
    }
}

/// The latest light list in `caches` that a patch on surface `key` may start from: one made
/// for that surface, or a tile's (`Key::ANY`); with the key it was made for.
pub(super) fn inherited_light(
    caches: &[(Key, (usize, usize))],
    key: Key,
) -> Option<(Key, (usize, usize))> {
    caches
        .iter()
        .rev()
        .find(|(k, _)| *k == key || *k == Key::ANY)
        .copied()
}
