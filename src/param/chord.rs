//! Chord scaling: the radius of the mapped polyhedral ball along each interior vertex's ray.
//!
//! What it computes: the image of the boundary is the polyhedron `P` of chord triangles
//! `(u_a, u_b, u_c)` (unit directions of a boundary face's vertices from the pole), not the
//! round ball. An interior vertex `v` with radial coordinate `w(v)` close to 1 near a large
//! boundary face would land outside `P` (beyond the chord), inverting its tets. So its radius
//! is `w(v)·ρ(u_v)`, where `ρ(u) ≤ 1` is the distance from the origin to `P` along `u`: `v`'s
//! ray from the pole is cast in the original space against the boundary (BVH segment
//! candidates), the face it crosses gives the chord plane, and `ρ = (n·u_a)/(n·u_v)`. Boundary
//! vertices keep `ρ = 1`. The scaling only proposes positions — the exact `orient3d` checks
//! decide — so the ray cast is in floating point; a ray that finds no face (rounding at an
//! edge) keeps `ρ = 1`.
//!
//! Cost: O(b log b) to build the BVH over `b` boundary faces, then O(log b + k) per interior
//! vertex (`k` candidate faces along its segment); in parallel, combined in vertex order.

use crate::geometry::bvh::{Bvh, SegmentRay};
use crate::mesh::{cross, dot, sub, Aabb, Point};
use rayon::prelude::*;
use std::ops::ControlFlow;

/// `ρ(u_v)` for every vertex (1 for the pole, boundary vertices and unresolved rays).
pub(crate) fn chord_factors(
    positions: &[Point],
    boundary_triangles: &[[u32; 3]],
    is_boundary: &[bool],
    pole: &Point,
    pole_vertex: u32,
) -> Vec<f64> {
    let dirs: Vec<Point> = positions
        .iter()
        .map(|p| super::direction(p, pole))
        .collect();
    let hits = ray_faces(
        positions,
        boundary_triangles,
        is_boundary,
        pole,
        pole_vertex,
    );
    (0..positions.len())
        .map(|v| {
            let Some(k) = hits[v] else {
                return 1.0;
            };
            let f = boundary_triangles[k];
            let (a, b, c) = (
                &dirs[f[0] as usize],
                &dirs[f[1] as usize],
                &dirs[f[2] as usize],
            );
            let n = cross(&sub(b, a), &sub(c, a));
            let rho = dot(&n, a) / dot(&n, &dirs[v]);
            if rho.is_finite() && rho > 0.0 {
                rho.min(1.0)
            } else {
                1.0
            }
        })
        .collect()
}

/// The cone map `Φ`: an interior vertex `v` in the cone `(g, a, b, c)` over the boundary face
/// its ray crosses, `v − g = α(a − g) + β(b − g) + γ(c − g)`, goes to `αu_a + βu_b + γu_c`;
/// boundary vertices to their directions, the pole to the origin. `Φ` is linear on every
/// cone, so it maps each cone onto its chord cone; `None` for a vertex whose ray found no
/// face or whose coefficients are not finite and positive-summing (the caller keeps its
/// radial position).
pub(crate) fn cone_map(
    positions: &[Point],
    boundary_triangles: &[[u32; 3]],
    is_boundary: &[bool],
    pole: &Point,
    pole_vertex: u32,
) -> Vec<Option<Point>> {
    let dirs: Vec<Point> = positions
        .iter()
        .map(|p| super::direction(p, pole))
        .collect();
    let hits = ray_faces(
        positions,
        boundary_triangles,
        is_boundary,
        pole,
        pole_vertex,
    );
    (0..positions.len())
        .map(|v| {
            let k = hits[v]?;
            let f = boundary_triangles[k];
            let e = |i: usize| sub(&positions[f[i] as usize], pole);
            let (e0, e1, e2) = (e(0), e(1), e(2));
            let d = sub(&positions[v], pole);
            let det = dot(&e0, &cross(&e1, &e2));
            if !(det.is_finite() && det != 0.0) {
                return None;
            }
            let al = dot(&d, &cross(&e1, &e2)) / det;
            let be = dot(&e0, &cross(&d, &e2)) / det;
            let ga = dot(&e0, &cross(&e1, &d)) / det;
            let sum = al + be + ga;
            if !(sum.is_finite() && sum > 0.0 && sum < 1.0) {
                return None;
            }
            let (a, b, c) = (
                &dirs[f[0] as usize],
                &dirs[f[1] as usize],
                &dirs[f[2] as usize],
            );
            Some([
                al * a[0] + be * b[0] + ga * c[0],
                al * a[1] + be * b[1] + ga * c[1],
                al * a[2] + be * b[2] + ga * c[2],
            ])
        })
        .collect()
}

/// The boundary face crossed by the ray from the pole through each interior vertex.
fn ray_faces(
    positions: &[Point],
    boundary_triangles: &[[u32; 3]],
    is_boundary: &[bool],
    pole: &Point,
    pole_vertex: u32,
) -> Vec<Option<usize>> {
    let boxes: Vec<Aabb> = boundary_triangles
        .iter()
        .map(|f| Aabb::of_points(f.iter().map(|&v| &positions[v as usize])))
        .collect();
    if boxes.is_empty() {
        return vec![None; positions.len()];
    }
    let bvh = Bvh::build(&boxes);
    let mut all = boxes[0];
    for b in &boxes[1..] {
        all.union(b);
    }
    let diag = norm(&sub(&all.max, &all.min));
    (0..positions.len())
        .into_par_iter()
        .map(|v| {
            if v as u32 == pole_vertex || is_boundary[v] {
                return None;
            }
            let u = super::direction(&positions[v], pole);
            if u == [0.0; 3] {
                return None;
            }
            // Segment from the pole, past the whole part.
            let far = [
                pole[0] + 2.0 * diag * u[0],
                pole[1] + 2.0 * diag * u[1],
                pole[2] + 2.0 * diag * u[2],
            ];
            let ray = SegmentRay::new(pole, &far);
            let mut hit: Option<(f64, usize)> = None;
            let _ = bvh.for_each_segment_candidate(&ray, |k| {
                if let Some(t) = crossing(positions, &boundary_triangles[k as usize], pole, &u) {
                    if hit.map_or(true, |h| t < h.0) {
                        hit = Some((t, k as usize));
                    }
                }
                ControlFlow::Continue(())
            });
            hit.map(|h| h.1)
        })
        .collect()
}
/// Parameter `t > 0` where the ray `pole + t·u` crosses triangle `f` (closed), if it does.
fn crossing(positions: &[Point], f: &[u32; 3], pole: &Point, u: &Point) -> Option<f64> {
    let p0 = &positions[f[0] as usize];
    let e1 = sub(&positions[f[1] as usize], p0);
    let e2 = sub(&positions[f[2] as usize], p0);
    let h = cross(u, &e2);
    let det = dot(&e1, &h);
    if det == 0.0 || !det.is_finite() {
        return None;
    }
    let s = sub(pole, p0);
    let inv = 1.0 / det;
    let b1 = dot(&s, &h) * inv;
    let q = cross(&s, &e1);
    let b2 = dot(u, &q) * inv;
    const SLACK: f64 = 1e-12;
    if b1 < -SLACK || b2 < -SLACK || b1 + b2 > 1.0 + SLACK {
        return None;
    }
    let t = dot(&e2, &q) * inv;
    (t > 0.0).then_some(t)
}

fn norm(a: &Point) -> f64 {
    dot(a, a).sqrt()
}
