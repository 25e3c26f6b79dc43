//! Exact visibility from points (candidates, guards) to boundary vertices and arbitrary target
//! points (paper §3.1, Definition 1): `p` sees `v` iff the open segment `(p, v)` touches the
//! closed boundary surface nowhere. Touching anywhere except at the endpoints — through a
//! vertex, along an edge, grazing a concave edge, lying in a face — blocks.
//!
//! What it computes: [`compute`] builds the whole [`VisibilityMatrix`] (every candidate against
//! every surface vertex, parallel over candidates); [`Scene`] answers single queries and
//! batches for one viewpoint (`sees_vertex`, `visible_vertices`, `visible_points`,
//! `segment_is_clear`) for later stages (the decomposition asks whether a guard sees a
//! tet-mesh vertex, interior or boundary).
//!
//! Guarantee: exact. Every decision is [`crate::geometry::segment::touches`] (signs of exact
//! predicates) on the input coordinates; the BVH only discards triangles whose box the
//! segment provably misses (conservative slab test). Results do not depend on the thread
//! count or on query order (each query is independent; rows are combined in candidate order).
//!
//! Semantics at the edges of the definition: an empty open segment (`p == v`) is clear; the
//! triangles incident to the target vertex are still tested (the open segment can lie in
//! them). Definition 1 alone does not say on which side of the surface a clear segment runs:
//! from a point strictly inside the solid it runs inside; from a point *on* the surface a
//! clear segment may run outside (callers that query from surface points and need interior
//! segments must check that themselves).
//!
//! Cost: building the scene is O(n log n) for n triangles; a query is one any-hit BVH
//! traversal, O(log n + k) for the k triangles whose boxes the segment crosses (stopping at
//! the first blocker); the matrix costs O(#candidates × #vertices) queries and
//! 8 bytes per visible pair (two u32 CSR orientations) plus the row offsets.

use crate::geometry::bvh::{Bvh, SegmentRay};
use crate::geometry::predicates::{orient3d, Sign};
use crate::geometry::segment;
use crate::mesh::{Aabb, Csr, Point, Surface};
use crate::progress::Progress;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::ops::ControlFlow;

/// Sparse boolean matrix: which candidates see which boundary vertices.
///
/// Stored in both orientations (4 bytes per visible pair each, 8 in all): `by_candidate`
/// (row = candidate, sorted vertex ids) for covering, `by_vertex` (row = boundary vertex,
/// sorted candidate ids) for constraints.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct VisibilityMatrix {
    pub n_vertices: usize,
    pub n_candidates: usize,
    pub by_candidate: Csr,
    pub by_vertex: Csr,
}

impl VisibilityMatrix {
    /// Build from one sorted list of visible vertex ids per candidate.
    pub fn from_candidate_rows<R: AsRef<[u32]>>(n_vertices: usize, rows: &[R]) -> Self {
        let by_candidate = Csr::from_rows(rows.iter().map(|r| r.as_ref()));
        let by_vertex = by_candidate.transpose(n_vertices);
        VisibilityMatrix {
            n_vertices,
            n_candidates: rows.len(),
            by_candidate,
            by_vertex,
        }
    }

    /// Vertex ids seen by candidate `c` (sorted).
    #[inline]
    pub fn seen_by(&self, c: usize) -> &[u32] {
        self.by_candidate.row(c)
    }

    /// Candidate ids that see vertex `v` (sorted).
    #[inline]
    pub fn seers_of(&self, v: usize) -> &[u32] {
        self.by_vertex.row(v)
    }

    /// Number of visible pairs.
    pub fn nnz(&self) -> usize {
        self.by_candidate.nnz()
    }

    /// Boundary vertices seen by no candidate.
    pub fn unseen_vertices(&self) -> Vec<u32> {
        (0..self.n_vertices as u32)
            .filter(|&v| self.seers_of(v as usize).is_empty())
            .collect()
    }

    /// True when the candidates `chosen` together see every vertex.
    pub fn covers(&self, chosen: &[u32]) -> bool {
        let mut seen = vec![false; self.n_vertices];
        for &c in chosen {
            for &v in self.seen_by(c as usize) {
                seen[v as usize] = true;
            }
        }
        seen.iter().all(|&s| s)
    }
}

/// Options of [`compute`].
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Options {
    /// Process each candidate's targets in an order sorted by direction, so that consecutive
    /// queries are coherent (speed only; the result is the same).
    pub coherent_order: bool,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            coherent_order: true,
        }
    }
}

/// The boundary surface prepared for exact segment queries: triangle corners and a BVH.
#[derive(Clone, Debug)]
pub struct Scene {
    positions: Vec<Point>,
    triangles: Vec<[u32; 3]>,
    bvh: Bvh,
}

impl Scene {
    /// Prepare `surface` (any triangle soup works; the definition of visibility is about the
    /// closed point set of the triangles). O(n log n).
    pub fn new(surface: &Surface) -> Scene {
        let boxes: Vec<Aabb> = surface
            .triangles
            .iter()
            .map(|t| Aabb::of_points(surface.tri(t)))
            .collect();
        Scene {
            positions: surface.positions.clone(),
            triangles: surface.triangles.clone(),
            bvh: Bvh::build(&boxes),
        }
    }

    /// Number of surface vertices (valid ids for [`Scene::sees_vertex`]).
    pub fn n_vertices(&self) -> usize {
        self.positions.len()
    }

    /// Does the open segment `(p, q)` touch no triangle?
    pub fn segment_is_clear(&self, p: &Point, q: &Point) -> bool {
        let mut hint = u32::MAX;
        self.clear_impl(p, q, None, &mut hint)
    }

    /// Does `p` see surface vertex `v` (the open segment `(p, positions[v])` touches no
    /// triangle)? Panics if `v` is out of range (a programming error, not a data error).
    pub fn sees_vertex(&self, p: &Point, v: u32) -> bool {
        let mut hint = u32::MAX;
        self.clear_impl(p, &self.positions[v as usize], Some(v), &mut hint)
    }

    /// For each id in `vertices`, whether `p` sees that surface vertex.
    pub fn visible_vertices(&self, p: &Point, vertices: &[u32]) -> Vec<bool> {
        let order = direction_order(p, vertices.iter().map(|&v| &self.positions[v as usize]));
        let mut out = vec![false; vertices.len()];
        let mut hint = u32::MAX;
        for i in order {
            let v = vertices[i as usize];
            out[i as usize] = self.clear_impl(p, &self.positions[v as usize], Some(v), &mut hint);
        }
        out
    }

    /// For each target point (anywhere: interior, on the surface, a surface vertex), whether
    /// the open segment from `p` to it touches no triangle.
    pub fn visible_points(&self, p: &Point, targets: &[Point]) -> Vec<bool> {
        let order = direction_order(p, targets.iter());
        let mut out = vec![false; targets.len()];
        let mut hint = u32::MAX;
        for i in order {
            out[i as usize] = self.clear_impl(p, &targets[i as usize], None, &mut hint);
        }
        out
    }

    /// Sorted ids of all surface vertices that `p` sees.
    pub fn visible_from(&self, p: &Point, opts: &Options) -> Vec<u32> {
        let n = self.positions.len() as u32;
        let mut hint = u32::MAX;
        let mut seen = Vec::new();
        if opts.coherent_order {
            let order = direction_order(p, self.positions.iter());
            for v in order {
                if self.clear_impl(p, &self.positions[v as usize], Some(v), &mut hint) {
                    seen.push(v);
                }
            }
            seen.sort_unstable();
        } else {
            for v in 0..n {
                if self.clear_impl(p, &self.positions[v as usize], Some(v), &mut hint) {
                    seen.push(v);
                }
            }
        }
        seen
    }

    /// Exact test of the open segment `(p, q)` against triangle `t`; `target` is the vertex id
    /// of `q` when `q` is a surface vertex (then `orient3d(t, q)` is known to be zero for the
    /// triangles around it).
    #[inline]
    fn blocks(&self, t: u32, p: &Point, q: &Point, target: Option<u32>) -> bool {
        let tri = &self.triangles[t as usize];
        let a = &self.positions[tri[0] as usize];
        let b = &self.positions[tri[1] as usize];
        let c = &self.positions[tri[2] as usize];
        match target {
            Some(v) if tri.contains(&v) => {
                // q is a corner: it lies in the plane exactly.
                let sp = orient3d(a, b, c, p);
                sp == Sign::Zero && segment::coplanar_touches(p, q, a, b, c)
            }
            _ => segment::touches(p, q, a, b, c),
        }
    }

    fn clear_impl(&self, p: &Point, q: &Point, target: Option<u32>, hint: &mut u32) -> bool {
        if p == q {
            return true;
        }
        if (*hint as usize) < self.triangles.len() && self.blocks(*hint, p, q, target) {
            return false;
        }
        let ray = SegmentRay::new(p, q);
        let mut blocker = u32::MAX;
        let r = self.bvh.for_each_segment_candidate(&ray, |t| {
            if self.blocks(t, p, q, target) {
                blocker = t;
                ControlFlow::Break(())
            } else {
                ControlFlow::Continue(())
            }
        });
        if r.is_break() {
            *hint = blocker;
            false
        } else {
            true
        }
    }
}

/// Indices of `targets` sorted by the direction from `p` (octahedral map, quantised, Morton
/// order; ties by index), so that consecutive queries are coherent. Order only affects speed.
fn direction_order<'a>(p: &Point, targets: impl Iterator<Item = &'a Point>) -> Vec<u32> {
    let mut keyed: Vec<(u64, u32)> = targets
        .enumerate()
        .map(|(i, t)| (direction_key(p, t), i as u32))
        .collect();
    keyed.sort_unstable();
    keyed.into_iter().map(|(_, i)| i).collect()
}

fn direction_key(p: &Point, t: &Point) -> u64 {
    let d = [t[0] - p[0], t[1] - p[1], t[2] - p[2]];
    let l1 = d[0].abs() + d[1].abs() + d[2].abs();
    if l1 <= 0.0 || !l1.is_finite() {
        return 0;
    }
    let (mut u, mut v) = (d[0] / l1, d[1] / l1);
    if d[2] < 0.0 {
        let (pu, pv) = (u, v);
        u = (1.0 - pv.abs()) * pu.signum();
        v = (1.0 - pu.abs()) * pv.signum();
    }
    let q = |x: f64| (((x + 1.0) * 0.5).clamp(0.0, 1.0) * 65535.0) as u64;
    let (qu, qv) = (q(u), q(v));
    let mut key = 0u64;
    for bit in 0..16 {
        key |= ((qu >> bit) & 1) << (2 * bit);
        key |= ((qv >> bit) & 1) << (2 * bit + 1);
    }
    key
}

/// The whole visibility matrix: for each candidate (row), the sorted ids of the surface
/// vertices it sees. Parallel over candidates (rayon), deterministic.
pub fn compute(
    surface: &Surface,
    candidates: &[Point],
    opts: &Options,
    progress: &Progress,
) -> VisibilityMatrix {
    let scene = Scene::new(surface);
    compute_with_scene(&scene, candidates, opts, progress)
}

/// [`compute`] on a prepared [`Scene`].
pub fn compute_with_scene(
    scene: &Scene,
    candidates: &[Point],
    opts: &Options,
    progress: &Progress,
) -> VisibilityMatrix {
    let bar = progress.stage("visibility", candidates.len() as u64);
    let rows: Vec<Vec<u32>> = candidates
        .par_iter()
        .with_max_len(1)
        .map(|c| {
            let row = scene.visible_from(c, opts);
            bar.inc(1);
            row
        })
        .collect();
    bar.finish();
    VisibilityMatrix::from_candidate_rows(scene.n_vertices(), &rows)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Axis-aligned box [0, 2]^3 split into 12 outward triangles.
    fn cube() -> Surface {
        let positions = (0..8)
            .map(|i| {
                [
                    (i & 1) as f64 * 2.0,
                    ((i >> 1) & 1) as f64 * 2.0,
                    ((i >> 2) & 1) as f64 * 2.0,
                ]
            })
            .collect();
        let quads = [
            [0, 2, 3, 1],
            [4, 5, 7, 6],
            [0, 1, 5, 4],
            [2, 6, 7, 3],
            [0, 4, 6, 2],
            [1, 3, 7, 5],
        ];
        let mut triangles = Vec::new();
        for q in quads {
            triangles.push([q[0], q[1], q[2]]);
            triangles.push([q[0], q[2], q[3]]);
        }
        Surface {
            positions,
            triangles,
        }
    }

    #[test]
    fn interior_point_of_cube_sees_all_corners() {
        let s = cube();
        let m = compute(
            &s,
            &[[1.0, 1.0, 1.0], [0.5, 1.5, 0.25]],
            &Options::default(),
            &Progress::hidden(),
        );
        assert_eq!(m.seen_by(0), &[0, 1, 2, 3, 4, 5, 6, 7]);
        assert_eq!(m.seen_by(1), &[0, 1, 2, 3, 4, 5, 6, 7]);
        assert!(m.covers(&[0]));
    }

    #[test]
    fn points_on_the_surface() {
        let s = cube();
        let scene = Scene::new(&s);
        // From the centre of the bottom face to a bottom corner: along the face, blocked.
        assert!(!scene.sees_vertex(&[1.0, 1.0, 0.0], 0));
        // From the bottom-face centre to a top corner: through the interior, clear.
        assert!(scene.sees_vertex(&[1.0, 1.0, 0.0], 7));
        // Corner to corner along an edge: blocked; across the interior diagonal: clear.
        assert!(!scene.sees_vertex(&s.positions[0], 1));
        assert!(scene.sees_vertex(&s.positions[0], 7));
        // Along a face diagonal (the shared edge of the face's two triangles): blocked.
        assert!(!scene.sees_vertex(&s.positions[0], 3));
        // Interior targets.
        let v = scene.visible_points(&[1.0, 1.0, 1.0], &[[0.5, 0.5, 0.5], [1.0, 1.0, 3.0]]);
        assert_eq!(v, vec![true, false]);
    }
}
