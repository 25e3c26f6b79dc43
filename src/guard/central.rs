//! Deep guards among covers of the same size.
//!
//! What: a minimum cover is rarely unique (on a convex solid every inner candidate is one),
//! and the solvers break ties by candidate id, which follows the order of the skeleton's
//! nodes — so a translated or rescaled copy of a solid, whose skeleton differs by rounding,
//! gets a guard elsewhere, and with it other parts and other ball maps. [`prefer_deep`]
//! replaces each guard, in turn, by the deepest candidate (largest distance to the boundary
//! surface, [`depths`]) that still sees every vertex no other guard sees, until no guard
//! moves. Depth is a property of the solid, not of its coordinates, so the choice follows the
//! shape; deep guards also sit centrally in their parts, which is what the ball maps want.
//!
//! Guarantee: the cover keeps its size and stays a cover (each swap keeps every uniquely seen
//! vertex seen); each swap strictly deepens one guard, so it terminates; deterministic (ties
//! by lowest id, a fixed order of guards, depths computed per candidate).
//!
//! Cost: [`depths`] one nearest-triangle query per candidate on a BVH of the surface
//! (O(log n) in practice, parallel); [`prefer_deep`] per guard and pass O(Σ |column|) over
//! the seers of its rarest uniquely seen vertex, at most [`MAX_PASSES`] passes.

use crate::geometry::bvh::Bvh;
use crate::math::{point_triangle_distance_sq, Aabb, Csr, Point};
use crate::mesh::Surface;
use rayon::prelude::*;
use std::cell::Cell;
use std::ops::ControlFlow;

/// At most this many passes over the guards.
pub const MAX_PASSES: usize = 8;

/// Distance of each point to the closest point of `surface` (floating point).
pub fn depths(surface: &Surface, points: &[Point]) -> Vec<f64> {
    let corners = |t: &[u32; 3]| t.map(|v| &surface.positions[v as usize]);
    let boxes: Vec<Aabb> = surface
        .triangles
        .iter()
        .map(|t| Aabb::of_points(corners(t)))
        .collect();
    let bvh = Bvh::build(&boxes);
    points
        .par_iter()
        .map(|p| {
            let best = Cell::new(f64::INFINITY);
            let _ = bvh.traverse(
                |b| b.distance_sq(p) < best.get(),
                |t| {
                    let [a, b, c] = corners(&surface.triangles[t as usize]);
                    best.set(best.get().min(point_triangle_distance_sq(p, a, b, c)));
                    ControlFlow::Continue(())
                },
            );
            best.get().sqrt()
        })
        .collect()
}

/// Move each guard of the cover `guards` (columns of `by_candidate`; `by_vertex` the same
/// matrix by row) to the deepest candidate by `depth` that sees every vertex only it sees
/// among the guards; repeat until no guard moves. `guards` comes back sorted. Returns the
/// number of swaps.
pub fn prefer_deep(
    by_candidate: &Csr,
    by_vertex: &Csr,
    depth: &[f64],
    guards: &mut [u32],
) -> usize {
    let n_vertices = by_vertex.rows();
    let mut count = vec![0u32; n_vertices];
    for &g in guards.iter() {
        for &v in by_candidate.row(g as usize) {
            count[v as usize] += 1;
        }
    }
    // `mark[v] == stamp` for the vertices only the current guard sees.
    let mut mark = vec![0u32; n_vertices];
    let mut is_guard = vec![false; by_candidate.rows()];
    for &g in guards.iter() {
        is_guard[g as usize] = true;
    }
    let mut stamp = 0u32;
    let mut swaps = 0;
    for _ in 0..MAX_PASSES {
        let mut moved = false;
        for i in 0..guards.len() {
            let g = guards[i];
            stamp += 1;
            let mut unique = 0usize;
            let mut rarest: Option<u32> = None;
            for &v in by_candidate.row(g as usize) {
                if count[v as usize] == 1 {
                    mark[v as usize] = stamp;
                    unique += 1;
                    let fewer =
                        |r: u32| by_vertex.row(v as usize).len() < by_vertex.row(r as usize).len();
                    if rarest.map_or(true, fewer) {
                        rarest = Some(v);
                    }
                }
            }
            let Some(r) = rarest else {
                continue;
            };
            let mut best = g;
            for &c in by_vertex.row(r as usize) {
                // Ascending ids: on equal depth the lowest id stays.
                if is_guard[c as usize] || depth[c as usize] <= depth[best as usize] {
                    continue;
                }
                let sees = by_candidate
                    .row(c as usize)
                    .iter()
                    .filter(|&&v| mark[v as usize] == stamp)
                    .count();
                if sees == unique {
                    best = c;
                }
            }
            if best != g {
                is_guard[g as usize] = false;
                is_guard[best as usize] = true;
                for &v in by_candidate.row(g as usize) {
                    count[v as usize] -= 1;
                }
                for &v in by_candidate.row(best as usize) {
                    count[v as usize] += 1;
                }
                guards[i] = best;
                swaps += 1;
                moved = true;
            }
        }
        if !moved {
            break;
        }
    }
    guards.sort_unstable();
    swaps
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_convex_solid_gets_its_deepest_candidate() {
        let cube = crate::shapes::cube(1);
        let candidates = [
            [0.1, 0.2, 0.3],
            [0.5, 0.5, 0.5],
            [0.4, 0.5, 0.5],
            [0.9, 0.5, 0.5],
        ];
        let m = crate::visibility::compute(
            &cube,
            &candidates,
            &Default::default(),
            &crate::progress::Progress::hidden(),
        );
        let d = depths(&cube, &candidates);
        assert!((d[1] - 0.5).abs() < 1e-12 && (d[0] - 0.1).abs() < 1e-12);
        let mut guards = vec![0];
        assert_eq!(
            prefer_deep(&m.by_candidate, &m.by_vertex, &d, &mut guards),
            1
        );
        assert_eq!(guards, [1]);
    }
}
