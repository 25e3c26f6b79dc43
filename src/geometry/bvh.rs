//! Bounding-volume hierarchy over axis-aligned boxes (triangles, tets, anything boxable).
//!
//! Built top-down by median split along the widest centroid axis: O(n log n) build, O(n)
//! memory (2n nodes at most). Queries visit only nodes whose box overlaps the query, so a box
//! query costs O(log n + k) in practice for k reported items.
//!
//! Boxes are `f64` and closed; a query that touches a box reports it. Callers that need
//! conservativeness against rounding (e.g. boxes derived from computed points) enlarge their
//! boxes before building; the boxes of input triangles are exact (min/max of coordinates).

use crate::mesh::{Aabb, Point};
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
            let mid = lo + n / 2;
            items[lo..hi].select_nth_unstable_by(n / 2, |&a, &b| {
                centroids[a as usize][axis]
                    .total_cmp(&centroids[b as usize][axis])
                    .then(a.cmp(&b))
            });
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

/// A segment `p + t (q - p)`, `t` in `[0, 1]`, prepared for conservative box tests.
#[derive(Clone, Copy, Debug)]
pub struct SegmentRay {
    pub origin: Point,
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
        for k in 0..3 {
            let d = q[k] - p[k];
            // `q[k] - p[k]` rounds to zero only when q[k] == p[k] (Sterbenz / gradual
            // underflow), so `flat` is exact.
            flat[k] = d == 0.0;
            inv_dir[k] = if flat[k] { 0.0 } else { 1.0 / d };
        }
        SegmentRay {
            origin: *p,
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
    /// Visiting order is fixed (left child first); callers must not rely on it.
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
                let hl = ray.may_hit(&self.nodes[l as usize].bbox);
                let hr = ray.may_hit(&self.nodes[r as usize].bbox);
                if hr {
                    stack.push(r);
                }
                if hl {
                    stack.push(l);
                }
            }
        }
        ControlFlow::Continue(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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
