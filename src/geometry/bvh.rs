//! Bounding-volume hierarchy over axis-aligned boxes (triangles, tets, anything boxable).
//!
//! Built top-down with a binned surface-area heuristic along the widest centroid axis
//! (16 bins; median split when the bins cannot separate the items): O(n log n) build, O(n)
//! memory (2n nodes at most). Deterministic (no randomness, stable partitions). Queries visit only nodes whose box overlaps the query, so a box
//! query costs O(log n + k) in practice for k reported items.
//!
//! Boxes are `f64` and closed; a query that touches a box reports it. Callers that need
//! conservativeness against rounding (e.g. boxes derived from computed points) enlarge their
//! boxes before building; the boxes of input triangles are exact (min/max of coordinates).

use crate::math::{Aabb, Point};
use std::ops::ControlFlow;

/// One node: its box, and either two children or a range of `items`.
#[derive(Clone, Debug)]
pub struct Node {
    pub bbox: Aabb,
    /// For an inner node: index of the left child (the right child is `left + 1`).
    /// For a leaf: start of its range in [`Bvh::items`].
    pub first: u32,
    /// 0 for an inner node; the number of items for a leaf.
    pub count: u32,
}

/// A bounding-volume hierarchy. `items` holds the original box ids, leaf ranges index it.
#[derive(Clone, Debug, Default)]
pub struct Bvh {
    pub nodes: Vec<Node>,
    pub items: Vec<u32>,
    /// The box of each item, by original item id.
    pub boxes: Vec<Aabb>,
}

/// Maximum items per leaf.
pub const LEAF_SIZE: usize = 4;

impl Bvh {
    /// Build over `boxes` (item `i` has box `boxes[i]`).
    pub fn build(boxes: &[Aabb]) -> Bvh {
        let mut items: Vec<u32> = (0..boxes.len() as u32).collect();
        let centroids: Vec<[f64; 3]> = boxes.iter().map(|b| b.center()).collect();
        let mut nodes = Vec::with_capacity(2 * boxes.len() / LEAF_SIZE + 2);
        if boxes.is_empty() {
            return Bvh {
                nodes,
                items,
                boxes: Vec::new(),
            };
        }
        nodes.push(Node {
            bbox: Aabb::EMPTY,
            first: 0,
            count: 0,
        });
        // Explicit stack: (node index, item range).
        let mut stack = vec![(0usize, 0usize, items.len())];
        while let Some((ni, lo, hi)) = stack.pop() {
            let mut bbox = Aabb::EMPTY;
            let mut cbox = Aabb::EMPTY;
            for &it in &items[lo..hi] {
                bbox.union(&boxes[it as usize]);
                cbox.grow(&centroids[it as usize]);
            }
            nodes[ni].bbox = bbox;
            let n = hi - lo;
            let ext = [
                cbox.max[0] - cbox.min[0],
                cbox.max[1] - cbox.min[1],
                cbox.max[2] - cbox.min[2],
            ];
            let axis = if ext[0] >= ext[1] && ext[0] >= ext[2] {
                0
            } else if ext[1] >= ext[2] {
                1
            } else {
                2
            };
            if n <= LEAF_SIZE || ext[axis] <= 0.0 {
                nodes[ni].first = lo as u32;
                nodes[ni].count = n as u32;
                continue;
            }
            let mid = match sah_split(&mut items[lo..hi], boxes, &centroids, &cbox, axis) {
                Some(k) => lo + k,
                None => {
                    items[lo..hi].select_nth_unstable_by(n / 2, |&a, &b| {
                        centroids[a as usize][axis]
                            .total_cmp(&centroids[b as usize][axis])
                            .then(a.cmp(&b))
                    });
                    lo + n / 2
                }
            };
            let left = nodes.len();
            nodes.push(Node {
                bbox: Aabb::EMPTY,
                first: 0,
                count: 0,
            });
            nodes.push(Node {
                bbox: Aabb::EMPTY,
                first: 0,
                count: 0,
            });
            nodes[ni].first = left as u32;
            nodes[ni].count = 0;
            stack.push((left + 1, mid, hi));
            stack.push((left, lo, mid));
        }
        Bvh {
            nodes,
            items,
            boxes: boxes.to_vec(),
        }
    }

    /// Call `f(item)` for every item whose box overlaps `query` (closed boxes), until `f`
    /// returns `ControlFlow::Break`. Returns whether it was broken off.
    pub fn for_each_overlap<F>(&self, query: &Aabb, mut f: F) -> ControlFlow<()>
    where
        F: FnMut(u32) -> ControlFlow<()>,
    {
        self.traverse(
            |b| b.overlaps(query),
            |it| {
                if self.boxes[it as usize].overlaps(query) {
                    f(it)
                } else {
                    ControlFlow::Continue(())
                }
            },
        )
    }

    /// Generic traversal: descend into nodes for which `enter(box)` holds, call `leaf(item)`
    /// for each item in an entered leaf (the item's own box is *not* re-tested).
    pub fn traverse<E, F>(&self, mut enter: E, mut leaf: F) -> ControlFlow<()>
    where
        E: FnMut(&Aabb) -> bool,
        F: FnMut(u32) -> ControlFlow<()>,
    {
        if self.nodes.is_empty() {
            return ControlFlow::Continue(());
        }
        let mut stack: Vec<u32> = Vec::with_capacity(64);
        stack.push(0);
        while let Some(ni) = stack.pop() {
            let node = &self.nodes[ni as usize];
            if !enter(&node.bbox) {
                continue;
            }
            if node.count > 0 {
                let s = node.first as usize;
                for &it in &self.items[s..s + node.count as usize] {
                    leaf(it)?;
                }
            } else {
                stack.push(node.first + 1);
                stack.push(node.first);
            }
        }
        ControlFlow::Continue(())
    }
}

/// Number of bins of the SAH split.
const SAH_BINS: usize = 16;

#[inline]
fn half_area(b: &Aabb) -> f64 {
    b.extent()
        .map_or(0.0, |d| d[0] * d[1] + d[1] * d[2] + d[2] * d[0])
}

/// Binned surface-area-heuristic split of `items` along `axis` (centroid bounds `cbox`):
/// partitions `items` (stable, so deterministic) and returns the size of the left part, or
/// `None` when no bin boundary separates the items.
fn sah_split(
    items: &mut [u32],
    boxes: &[Aabb],
    centroids: &[[f64; 3]],
    cbox: &Aabb,
    axis: usize,
) -> Option<usize> {
    let (c0, c1) = (cbox.min[axis], cbox.max[axis]);
    let scale = SAH_BINS as f64 / (c1 - c0);
    if !scale.is_finite() {
        return None;
    }
    let bin_of = |it: u32| -> usize {
        (((centroids[it as usize][axis] - c0) * scale) as usize).min(SAH_BINS - 1)
    };
    let mut count = [0usize; SAH_BINS];
    let mut bb = [Aabb::EMPTY; SAH_BINS];
    for &it in items.iter() {
        let b = bin_of(it);
        count[b] += 1;
        bb[b].union(&boxes[it as usize]);
    }
    // Sweep from the right, then from the left.
    let mut right_area = [0.0f64; SAH_BINS];
    let mut acc = Aabb::EMPTY;
    for b in (1..SAH_BINS).rev() {
        acc.union(&bb[b]);
        right_area[b] = half_area(&acc);
    }
    let mut best: Option<(f64, usize)> = None;
    let mut left = Aabb::EMPTY;
    let mut nl = 0usize;
    for b in 0..SAH_BINS - 1 {
        left.union(&bb[b]);
        nl += count[b];
        let nr = items.len() - nl;
        if nl == 0 || nr == 0 {
            continue;
        }
        let cost = half_area(&left) * nl as f64 + right_area[b + 1] * nr as f64;
        if best.map_or(true, |(c, _)| cost < c) {
            best = Some((cost, b));
        }
    }
    let (_, split) = best?;
    let (mut l, mut r): (Vec<u32>, Vec<u32>) = (Vec::new(), Vec::new());
    for &it in items.iter() {
        if bin_of(it) <= split {
            l.push(it);
        } else {
            r.push(it);
        }
    }
    let k = l.len();
    items[..k].copy_from_slice(&l);
    items[k..].copy_from_slice(&r);
    Some(k)
}

/// A segment `p + t (q - p)`, `t` in `[0, 1]`, prepared for conservative box tests.
#[derive(Clone, Copy, Debug)]
pub struct SegmentRay {
    pub origin: Point,
    /// `q - p` (rounded; used for ordering only).
    pub dir: Point,
    pub inv_dir: Point,
    /// Per axis: the direction component is exactly zero.
    pub flat: [bool; 3],
}

/// Relative widening applied to slab parameters: covers the rounding of `(bound - o)`,
/// of `1 / d` and of their product (3 roundings, `gamma_3 = 3u / (1 - 3u)`), with margin,
/// plus the rounding of the widening itself.
const T_WIDEN: f64 = 8.0 * f64::EPSILON;

impl SegmentRay {
    /// Prepare the segment from `p` to `q`.
    #[inline]
    pub fn new(p: &Point, q: &Point) -> SegmentRay {
        let mut inv_dir = [0.0; 3];
        let mut flat = [false; 3];
        let dir = [q[0] - p[0], q[1] - p[1], q[2] - p[2]];
        for k in 0..3 {
            let d = q[k] - p[k];
            // `q[k] - p[k]` rounds to zero only when q[k] == p[k] (Sterbenz / gradual
            // underflow), so `flat` is exact.
            flat[k] = d == 0.0;
            inv_dir[k] = if flat[k] { 0.0 } else { 1.0 / d };
        }
        SegmentRay {
            origin: *p,
            dir,
            inv_dir,
            flat,
        }
    }

    /// Conservative test: `false` only if the closed segment certainly misses the closed box.
    /// (It may answer `true` for a box the segment misses by a few ulps.)
    #[inline]
    pub fn may_hit(&self, b: &Aabb) -> bool {
        let mut t0 = 0.0f64;
        let mut t1 = 1.0f64;
        for k in 0..3 {
            if self.flat[k] {
                if self.origin[k] < b.min[k] || self.origin[k] > b.max[k] {
                    return false;
                }
                continue;
            }
            let ta = (b.min[k] - self.origin[k]) * self.inv_dir[k];
            let tb = (b.max[k] - self.origin[k]) * self.inv_dir[k];
            let (lo, hi) = if ta <= tb { (ta, tb) } else { (tb, ta) };
            // Relative widening for the roundings, absolute for gradual underflow.
            let lo = lo - T_WIDEN * lo.abs() - f64::MIN_POSITIVE;
            let hi = hi + T_WIDEN * hi.abs() + f64::MIN_POSITIVE;
            t0 = t0.max(lo);
            t1 = t1.min(hi);
        }
        t0 <= t1
    }
}

impl Bvh {
    /// Visit every item in a leaf whose box the segment `[p, q]` may touch (conservative
    /// boxes test: never skips a box the exact segment touches), until `f` breaks.
    /// Children are visited nearer-first along the segment (by box centre), so any-hit
    /// queries tend to stop early; callers must not rely on the order.
    pub fn for_each_segment_candidate<F>(&self, ray: &SegmentRay, mut f: F) -> ControlFlow<()>
    where
        F: FnMut(u32) -> ControlFlow<()>,
    {
        if self.nodes.is_empty() {
            return ControlFlow::Continue(());
        }
        if !ray.may_hit(&self.nodes[0].bbox) {
            return ControlFlow::Continue(());
        }
        let mut stack: Vec<u32> = Vec::with_capacity(64);
        stack.push(0);
        while let Some(ni) = stack.pop() {
            let node = &self.nodes[ni as usize];
            if node.count > 0 {
                let s = node.first as usize;
                for &it in &self.items[s..s + node.count as usize] {
                    if ray.may_hit(&self.boxes[it as usize]) {
                        f(it)?;
                    }
                }
            } else {
                let l = node.first;
                let r = l + 1;
                let bl = &self.nodes[l as usize].bbox;
                let br = &self.nodes[r as usize].bbox;
                let hl = ray.may_hit(bl);
                let hr = ray.may_hit(br);
                let key = |b: &Aabb| {
                    let c = b.center();
                    (c[0] - ray.origin[0]) * ray.dir[0]
                        + (c[1] - ray.origin[1]) * ray.dir[1]
                        + (c[2] - ray.origin[2]) * ray.dir[2]
                };
                match (hl, hr) {
                    (true, true) => {
                        if key(bl) <= key(br) {
                            stack.push(r);
                            stack.push(l);
                        } else {
                            stack.push(l);
                            stack.push(r);
                        }
                    }
                    (true, false) => stack.push(l),
                    (false, true) => stack.push(r),
                    (false, false) => {}
                }
            }
        }
        ControlFlow::Continue(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Exact reference on integer coordinates: does the closed segment p + t d, t in [0, 1],
    /// touch the closed box? Slab intervals compared as rationals in i128.
    fn exact_segment_box(p: [i64; 3], q: [i64; 3], b: ([i64; 3], [i64; 3])) -> bool {
        // Interval [lo, hi] of t as fractions (num, den > 0).
        let mut lo = (0i128, 1i128);
        let mut hi = (1i128, 1i128);
        for k in 0..3 {
            let d = (q[k] - p[k]) as i128;
            let (a, c) = ((b.0[k] - p[k]) as i128, (b.1[k] - p[k]) as i128);
            if d == 0 {
                if a > 0 || c < 0 {
                    return false;
                }
                continue;
            }
            let (t0, t1) = if d > 0 {
                ((a, d), (c, d))
            } else {
                ((-c, -d), (-a, -d))
            };
            if t0.0 * lo.1 > lo.0 * t0.1 {
                lo = t0;
            }
            if t1.0 * hi.1 < hi.0 * t1.1 {
                hi = t1;
            }
        }
        lo.0 * hi.1 <= hi.0 * lo.1
    }

    #[test]
    fn segment_traversal_is_conservative_on_grid_degeneracies() {
        let mut s = 99u64;
        let mut rnd = |m: u64| {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            (s % m) as i64
        };
        let mut ib = Vec::new();
        for _ in 0..400 {
            let a = [rnd(20), rnd(20), rnd(20)];
            let e = [rnd(4), rnd(4), rnd(4)];
            ib.push((a, [a[0] + e[0], a[1] + e[1], a[2] + e[2]]));
        }
        let f = |v: [i64; 3]| [v[0] as f64, v[1] as f64, v[2] as f64];
        let boxes: Vec<Aabb> = ib
            .iter()
            .map(|b| Aabb {
                min: f(b.0),
                max: f(b.1),
            })
            .collect();
        let bvh = Bvh::build(&boxes);
        let mut touched = 0;
        for _ in 0..500 {
            let p = [rnd(24) - 2, rnd(24) - 2, rnd(24) - 2];
            let q = [rnd(24) - 2, rnd(24) - 2, rnd(24) - 2];
            let ray = SegmentRay::new(&f(p), &f(q));
            let mut got = Vec::new();
            let _ = bvh.for_each_segment_candidate(&ray, |it| {
                got.push(it);
                ControlFlow::Continue(())
            });
            for (i, b) in ib.iter().enumerate() {
                if exact_segment_box(p, q, *b) {
                    touched += 1;
                    assert!(
                        got.contains(&(i as u32)),
                        "box {i} {b:?} missed by {p:?}-{q:?}"
                    );
                }
            }
        }
        assert!(touched > 500, "{touched}");
    }

    #[test]
    fn box_query_matches_brute_force() {
        let mut boxes = Vec::new();
        let mut s = 12345u64;
        let mut rnd = || {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            (s % 10_000) as f64 / 100.0
        };
        for _ in 0..500 {
            let p = [rnd(), rnd(), rnd()];
            let q = [
                p[0] + rnd() / 10.0,
                p[1] + rnd() / 10.0,
                p[2] + rnd() / 10.0,
            ];
            boxes.push(Aabb { min: p, max: q });
        }
        let bvh = Bvh::build(&boxes);
        for qi in 0..50 {
            let q = boxes[qi];
            let mut got = Vec::new();
            let _ = bvh.for_each_overlap(&q, |it| {
                got.push(it);
                ControlFlow::Continue(())
            });
            got.sort_unstable();
            let want: Vec<u32> = (0..boxes.len() as u32)
                .filter(|&i| boxes[i as usize].overlaps(&q))
                .collect();
            assert_eq!(got, want);
        }
    }
}
